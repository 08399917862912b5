"""The reference layer of eqs. 22-23: from an EE target to the desired joint state.

theta_dot_d = k_p J^+ (p_ref - p_e),   x_d = [theta + theta_dot_d dT; theta_dot_d]

J is the DEN's learned Psi(Q, theta) (the paper's method and its learned baselines) or the explicit
generalized Jacobian J_g of the *nominal* model (the explicit baseline). J^+ is the Moore-Penrose
pseudo-inverse (minimum-norm joint rates). Assumption 2 (J has full row rank in the workspace used)
makes it J' (J J')^-1, applied here as one 3x3 solve: 6 us against 16 us for an SVD-based pinv.
"""
from __future__ import annotations

import numpy as np

from ffsr.config import RobotParams
from ffsr.episode import Measurement
from ffsr.robot import build_model, generalized_jacobian


def desired_state(theta: np.ndarray, J: np.ndarray, p_err: np.ndarray, kp: float, dt: float) -> np.ndarray:
    """x_d (12,) of eqs. 22-23 for joint angles theta (6,) [rad], Jacobian J (3, 6) [m/rad] and EE
    error p_ref - p_e (3,) [m]."""
    dtheta_d = kp * (J.T @ np.linalg.solve(J @ J.T, p_err))
    return np.concatenate([theta + dtheta_d * dt, dtheta_d])


class DENReference:
    """x_d from the learned Psi of the DEN export (batch of one robot)."""

    def __init__(self, den, kp: float, dt: float):
        self.den, self.kp, self.dt = den, kp, dt

    def jacobian(self, m: Measurement) -> np.ndarray:
        return self.den.psi(m.base_quat[0], m.theta[0])

    def desired(self, m: Measurement, p_ref: np.ndarray) -> np.ndarray:
        return desired_state(m.theta[0], self.jacobian(m), p_ref - m.ee[0], self.kp, self.dt)


class JacobianReference(DENReference):
    """x_d from the explicit generalized Jacobian of the nominal robot."""

    def __init__(self, nominal: RobotParams, kp: float, dt: float):
        super().__init__(None, kp, dt)
        self._model = build_model(nominal)
        self._data = self._model.createData()

    def jacobian(self, m: Measurement) -> np.ndarray:
        return generalized_jacobian(self._model, self._data, m.q[0])
