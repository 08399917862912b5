"""Shared fixtures: the real default settings from conf/, composed once per test session; stand-ins for the
learned models, so the control laws are tested without training:
- the DEN's Psi replaced by the exact generalized Jacobian of the nominal robot;
- the DKN replaced by a least-squares linear model x+ = A x + B u (no lifting) fitted on random motion.
  With less data than 3 x 15 s the fit is poor enough that the learned-model controllers diverge.
And a tiny trained pipeline (simulate -> dataset -> DEN l=3 -> DKN d=16), shared by the stage tests.

The kernels are pinned first, as every stage does (``ffsr.kernels``): what the tests compute in-process is what
the stages they start compute."""
from ffsr.kernels import pin

pin()

import os  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from ffsr import data  # noqa: E402
from ffsr.cases import ControlSetup  # noqa: E402
from ffsr.config import CaseSettings, DataGenSettings, PlantSettings, RobotParams  # noqa: E402
from ffsr.control import registry  # noqa: E402
from ffsr.control.registry import ControllerSettings  # noqa: E402
from ffsr.datagen import simulate_trajectories, to_columns  # noqa: E402
from ffsr.learn.linear import LinearModel  # noqa: E402
from ffsr.robot import build_model, generalized_jacobian  # noqa: E402
from tests.stage_utils import TINY_SIM, compose_stage, group  # noqa: E402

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


class JacobianDEN:
    """psi(quat, theta) = J_g of the nominal robot (base at the origin; J_g does not depend on it)."""

    def __init__(self, robot):
        self.model = build_model(robot)
        self.data = self.model.createData()

    def psi(self, quat, theta):
        return generalized_jacobian(self.model, self.data, np.concatenate([np.zeros(3), quat, theta]))


@pytest.fixture(scope="session")
def linear_dkn(robot, plant, datagen):
    frames = []
    for traj in (0, 1, 2):  # one robot at a time: the simulator's fast path (same data as a batch)
        res = simulate_trajectories(robot, plant, datagen.replace(steps=1500), 3, [traj])
        frames.append(data.to_frame(to_columns(res, [traj])))
    return LinearModel.fit(pd.concat(frames, ignore_index=True))


@pytest.fixture(scope="session")
def jacobian_den(robot):
    return JacobianDEN(robot)


@pytest.fixture(scope="session")
def ctrl():
    return group(ControllerSettings, "control_case1")


@pytest.fixture(scope="session")
def setup(robot, ctrl, jacobian_den, linear_dkn):
    """The four controllers on the stand-in models (``controller.model`` and ``linear`` both the linear fit)."""
    return ControlSetup(robot, ctrl, registry.resolve(ctrl.methods), jacobian_den,
                        {ctrl.model: linear_dkn, "linear": linear_dkn})


@pytest.fixture(scope="session")
def uncertain_plant():
    return group(PlantSettings, "control_case1")


@pytest.fixture(scope="session")
def case1():
    return group(CaseSettings, "control_case1")


# -- a tiny trained pipeline (simulate -> dataset -> DEN l=3 -> DKN d=16), shared by the stage tests --

TINY_DATA = ["sim.steps=200", "record.enabled=false"]   # the session's data (with TINY_SIM)
# one torch and one BLAS thread: the suite runs a worker per core (pyproject's addopts), and a second thread per
# worker would spin-wait against the other worker
TINY_DEN = ["den.width=32", "den.max_epochs=6", "den.batch_size=64", "den.patience=50", "den.threads=1",
            "den.blas_threads=1"]
TINY_DKN = ["dkn.width=32", "dkn.max_epochs=4", "dkn.batch_size=32", "dkn.patience=50", "dkn.d=16", "dkn.threads=1",
            "dkn.blas_threads=1"]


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


@pytest.fixture(scope="session")
def tiny_setup(data_out, den_out, dkn_out, robot):
    """Case 1's controllers on the tiny pipeline's DEN (l = 3) and ReLU DKN (d = 16), the linear model beside."""
    from ffsr.cases import load_setup
    from ffsr.plugins import Plugins

    ctrl = group(ControllerSettings, "control_case1").replace(model="dkn_d16", jacobian="den_l3")
    return load_setup(data_out, robot, ctrl, Plugins(), extra_models=("linear",))


TINY_DKN_MULTISTEP = ["dkn=multistep", *TINY_DKN, "dkn.max_epochs=3"]   # Table 4's second column, tiny: dkn_d16_multistep


@pytest.fixture(scope="session")
def dkn_multistep_out(data_out):
    from pipelines import train_dkn

    metrics = train_dkn.run(compose_stage("train_dkn", data_out, TINY_DKN_MULTISTEP))
    return data_out / "models" / "dkn_d16_multistep", metrics


TINY_PREDICTION = ["prediction.models=[linear,edmdc_poly2,dkn_d16,dkn_d16_multistep]", "prediction.horizons=[1,10,30]"]


@pytest.fixture(scope="session")
def prediction_out(data_out, dkn_out, dkn_multistep_out):
    from pipelines import prediction

    return data_out, prediction.run(compose_stage("prediction", data_out, TINY_PREDICTION))


# what `tables` collects from the tiny pipeline: DEN l=3, DKN d=16 and its multi-step variant
TINY_TABLES = ["tables.den_layers=[3]", "tables.dkn_dims=[16]", "+tables.paper_table4.16=0.1", "train.seeds=[]",
               "readings.models=[linear]"]


TINY_MC = ["controller.model=dkn_d16", "mc.episodes=4", "mc.duration=0.5", "mc.success_window=0.2",
           "mc.ablation.episodes=2", "mc.ablation.models=[linear]", "mc.ablation.controllers=[tfo_mpc,dk_mpc]",
           'mc.ablation.readings=["dk_fosmc:dk_form=discrete"]', "mc.workers=1", "mc.bootstrap_resamples=200",
           "record.every=10"]


@pytest.fixture(scope="session")
def mc_out(data_out, den_out, dkn_out):
    """The Monte Carlo stage on the tiny models: 4 episodes x 4 controllers, and on 2 of them 2 no-lifting ablation
    runs and DK-FOSMC's other reading."""
    from pipelines import monte_carlo

    return data_out, monte_carlo.run(compose_stage("monte_carlo", data_out, TINY_MC))


TINY_CASE = ["controller.jacobian=den_l3", "controller.model=dkn_d16", "case.duration=1.0", "record.every=20",
             "readings.models=[linear]"]


@pytest.fixture(scope="session")
def cases_out(data_out, den_out, dkn_out):
    """Case 1 with all four controllers, case 2 with DK-FOSMC only, on the tiny models (1 s each)."""
    from pipelines import control_case1, control_case2

    t1 = control_case1.run(compose_stage("control_case1", data_out, TINY_CASE))
    t2 = control_case2.run(compose_stage("control_case2", data_out, [*TINY_CASE, "controller=dk_fosmc",
                                                                     "record.enabled=false"]))
    return data_out, t1, t2


# the robustness map and the capture scenario on the tiny models: two values per axis, 2 episodes per cell
TINY_MAP = ["controller.model=dkn_d16", "robustness.episodes=2", "robustness.duration=0.5",
            "robustness.success_window=0.2", "robustness.axes.spread=[0.0,0.2]", "robustness.axes.heavier=[1.0,2.0]",
            "robustness.axes.disturbance=[1.0,20.0]", "robustness.axes.distance=[inside,beyond]",
            "robustness.heatmap.episodes=1", "robustness.workers=1", "robustness.bootstrap_resamples=200",
            "robustness.batch=4"]
TINY_ADAPT = ["controller.model=dkn_d16", "capture.episodes=2", "capture.duration=1.0", "capture.time=0.3",
              "capture.masses=[1.0,20.0]", "adaptation.capture_episodes=2", "adaptation.map_episodes=1",
              "adaptation.heavier=[2.0]", "adaptation.spread=[]", "robustness.duration=0.5", "robustness.success_window=0.2", "adaptation.workers=1",
              "adaptation.bootstrap_resamples=200", "record.every=10"]
TINY_CAPTURE = ["controller.model=dkn_d16", "capture.episodes=2", "capture.duration=1.0", "capture.time=0.3",
                "capture.masses=[1.0,20.0]", "capture.workers=1", "capture.bootstrap_resamples=200",
                "record.every=10"]


@pytest.fixture(scope="session")
def map_out(data_out, den_out, dkn_out):
    from pipelines import robustness

    return data_out, robustness.run(compose_stage("robustness", data_out, TINY_MAP))


@pytest.fixture(scope="session")
def capture_out(data_out, den_out, dkn_out):
    from pipelines import capture

    return data_out, capture.run(compose_stage("capture", data_out, TINY_CAPTURE))


@pytest.fixture(scope="session")
def adaptation_out(data_out, den_out, dkn_out):
    from pipelines import adaptation

    return data_out, adaptation.run(compose_stage("adaptation", data_out, TINY_ADAPT))
