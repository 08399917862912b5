"""Stand-ins for the learned models, so the control laws are tested without training:
- the DEN's Psi replaced by the exact generalized Jacobian of the nominal robot;
- the DKN replaced by a least-squares linear model x+ = A x + B u (no lifting) fitted on random motion.
  With less data than 3 x 15 s the fit is poor enough that the learned-model controllers diverge.
"""
import numpy as np
import pytest

from ffsr.config import CaseSettings, ControllerSettings, PlantSettings
from ffsr.datagen import simulate_trajectories
from ffsr.robot import build_model, generalized_jacobian
from tests.stage_utils import group


class JacobianDEN:
    """psi(quat, theta) = J_g of the nominal robot (base at the origin; J_g does not depend on it)."""

    def __init__(self, robot):
        self.model = build_model(robot)
        self.data = self.model.createData()

    def psi(self, quat, theta):
        return generalized_jacobian(self.model, self.data, np.concatenate([np.zeros(3), quat, theta]))


class LinearModel:
    """A DKN-shaped model with the identity lift: z = x, C = I."""

    def __init__(self, A, B):
        self.A, self.B, self.C = A, B, np.eye(12)

    def lift(self, x):
        return np.asarray(x, float).copy()


@pytest.fixture(scope="session")
def linear_dkn(robot, plant, datagen):
    Z, Y = [], []
    for traj in (0, 1, 2):  # one robot at a time: the simulator's fast path (same data as a batch)
        res = simulate_trajectories(robot, plant, datagen.replace(steps=1500), 3, [traj])
        x = np.concatenate([res.theta, res.dtheta], axis=-1)[:, 0]
        Z.append(np.concatenate([x[:-1], res.u[:-1, 0]], axis=-1))
        Y.append(x[1:])
    K = np.linalg.lstsq(np.vstack(Z), np.vstack(Y), rcond=None)[0]
    return LinearModel(K[:12].T, K[12:].T)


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
