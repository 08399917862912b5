"""Shared fixtures: the real default settings from conf/, composed once per test session."""
import os

import pytest

from ffsr.config import DataGenSettings, PlantSettings, RobotParams
from tests.stage_utils import TINY_SIM, compose_stage, group

os.environ.setdefault("RERUN_ANALYTICS", "off")


@pytest.fixture(scope="session")
def robot() -> RobotParams:
    return group(RobotParams)


@pytest.fixture(scope="session")
def plant() -> PlantSettings:
    return group(PlantSettings)


@pytest.fixture(scope="session")
def datagen() -> DataGenSettings:
    return group(DataGenSettings)


# -- a tiny trained pipeline (simulate -> dataset -> DEN l=3 -> DKN d=16), shared by the stage tests --

TINY_DATA = ["sim.steps=200", "record.enabled=false"]   # the session's data (with TINY_SIM)
TINY_DEN = ["den.width=32", "den.max_epochs=6", "den.batch_size=64", "den.patience=50"]
TINY_DKN = ["dkn.width=32", "dkn.max_epochs=4", "dkn.batch_size=32", "dkn.patience=50", "dkn.d=16"]


@pytest.fixture(scope="session")
def data_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("learn")
    from pipelines import dataset, simulate

    simulate.run(compose_stage("simulate", out, [*TINY_SIM, *TINY_DATA]))
    dataset.run(compose_stage("dataset", out))
    return out


@pytest.fixture(scope="session")
def den_out(data_out):
    from pipelines import train_den

    metrics = train_den.run(compose_stage("train_den", data_out, TINY_DEN))
    return data_out / "models" / "den_l3", metrics


@pytest.fixture(scope="session")
def dkn_out(data_out):
    from pipelines import train_dkn

    metrics = train_dkn.run(compose_stage("train_dkn", data_out, TINY_DKN))
    return data_out / "models" / "dkn_d16", metrics


TINY_MC = ["controller.dkn_d=16", "mc.episodes=4", "mc.duration=0.5", "mc.success_window=0.2", "mc.ablation.episodes=2",
           "mc.ablation.dkn_dims=[]", "mc.workers=1", "mc.bootstrap_resamples=200", "record.every=10"]


@pytest.fixture(scope="session")
def mc_out(data_out, den_out, dkn_out):
    """The Monte Carlo stage on the tiny models: 4 episodes x 4 controllers + 2 no-lifting ablation runs."""
    from pipelines import monte_carlo

    return data_out, monte_carlo.run(compose_stage("monte_carlo", data_out, TINY_MC))


TINY_CASE = ["controller.den_layers=3", "controller.dkn_d=16", "case.duration=1.0", "record.every=20"]


@pytest.fixture(scope="session")
def cases_out(data_out, den_out, dkn_out):
    """Case 1 with all four controllers, case 2 with DK-FOSMC only, on the tiny models (1 s each)."""
    from pipelines import control_case1, control_case2

    t1 = control_case1.run(compose_stage("control_case1", data_out, TINY_CASE))
    t2 = control_case2.run(compose_stage("control_case2", data_out, [*TINY_CASE, "controller=dk_fosmc",
                                                                     "record.enabled=false"]))
    return data_out, t1, t2
