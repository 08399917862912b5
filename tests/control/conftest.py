"""Stand-ins for the learned models, so the control laws are tested without training:
- the DEN's Psi replaced by the exact generalized Jacobian of the nominal robot;
- the DKN replaced by a least-squares linear model x+ = A x + B u (no lifting) fitted on random motion.
  With less data than 3 x 15 s the fit is poor enough that the learned-model controllers diverge.
"""
import numpy as np
import pandas as pd
import pytest

from ffsr.config import CaseSettings, ControllerSettings, PlantSettings
from ffsr import data as D
from ffsr.datagen import simulate_trajectories, to_columns
from ffsr.learn.linear import LinearModel
from ffsr.robot import build_model, generalized_jacobian
from tests.stage_utils import group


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
        frames.append(D.to_frame(to_columns(res, [traj])))
    return LinearModel.fit(pd.concat(frames, ignore_index=True))


@pytest.fixture(scope="session")
def jacobian_den(robot):
    return JacobianDEN(robot)


@pytest.fixture(scope="session")
def ctrl():
    return group(ControllerSettings, "control_case1")


@pytest.fixture(scope="session")
def uncertain_plant():
    return group(PlantSettings, "control_case1")


@pytest.fixture(scope="session")
def case1():
    return group(CaseSettings, "control_case1")
