"""The reference layer of eqs. 22-23: from an EE target to the desired joint state.

theta_dot_d = k_p J^+ (p_ref - p_e),   x_d = [theta + theta_dot_d dT; theta_dot_d]

J is a learned Jacobian model's Psi(Q, theta) (the DEN: the paper's method and its learned baselines) or
the explicit generalized Jacobian J_g of the *nominal* model (the explicit baseline). J^+ is the
Moore-Penrose pseudo-inverse (minimum-norm joint rates). Assumption 2 (J has full row rank in the
workspace used) makes it J' (J J')^-1, applied here through the adjugate of the symmetric 3x3 J J': 3 us,
against 6 us for ``np.linalg.solve`` and 16 us for an SVD-based pinv (a singular J J' gives a non-finite
x_d, which the loop reports as a numerical fault).
"""
from __future__ import annotations

import numpy as np

from ffsr.config import AdaptSettings, JointReferenceSettings, RobotParams
from ffsr.interfaces import JacobianModel, Measurement
from ffsr.learn.adaptive import JacobianCorrection
from ffsr.robot import build_model, ee_jacobian, generalized_jacobian, mass_matrix


def desired_state(theta: np.ndarray, J: np.ndarray, p_err: np.ndarray, kp: float, dt: float) -> np.ndarray:
    """x_d (12,) of eqs. 22-23 for joint angles theta (6,) [rad], Jacobian J (3, 6) [m/rad] and EE
    error p_ref - p_e (3,) [m]."""
    (a, b, c), (_, d, e), (_, _, f) = (J @ J.T).tolist()     # G = J J', symmetric
    x, y, z = p_err.tolist()
    A, B, C, D, E, F = d * f - e * e, c * e - b * f, b * e - c * d, a * f - c * c, b * c - a * e, a * d - b * b
    det = a * A + b * B + c * C
    w = np.array([A * x + B * y + C * z, B * x + D * y + E * z, C * x + E * y + F * z]) / det   # G^-1 p_err
    dtheta_d = kp * (J.T @ w)
    return np.concatenate([theta + dtheta_d * dt, dtheta_d])


class LearnedJacobianReference:
    """x_d from a learned Jacobian model's Psi (the DEN export), for one robot; with ``adapt`` (controller.adapt
    = rls) Psi + Delta, Delta learned online from the measured EE motion (``ffsr.learn.adaptive``)."""

    def __init__(self, model: JacobianModel, s: JointReferenceSettings, dt: float, adapt: AdaptSettings | None = None):
        self.model, self.kp, self.dt = model, s.kp, dt
        self.adapt = adapt if adapt is not None and adapt.jacobian else None
        self.reset()

    def reset(self) -> None:
        """Every episode starts from the trained Psi."""
        self.correction = JacobianCorrection(self.adapt, self.dt) if self.adapt is not None else None

    def jacobian(self, m: Measurement) -> np.ndarray:
        return self.corrected(m, self.model.psi(m.base_quat, m.theta))

    def corrected(self, m: Measurement, psi: np.ndarray) -> np.ndarray:
        """J from this step's Psi (3, 6): Psi itself, or with ``adapt`` Psi + Delta, the correction having observed
        the motion since the last step first (the compiled step hands its kernel's Psi here)."""
        if self.correction is None:
            return psi
        self.correction.observe(m.ee, m.dtheta, psi)
        return psi + self.correction.delta

    def desired(self, m: Measurement, p_ref: np.ndarray) -> np.ndarray:
        return desired_state(m.theta, self.jacobian(m), p_ref - m.ee, self.kp, self.dt)


class ExplicitJacobianReference(LearnedJacobianReference):
    """x_d from the explicit generalized Jacobian of the nominal robot (``nominal_model``). ``configuration`` and
    ``inertia`` keep the last measurement's q (13,) and the nominal mass matrix there, which Exp-CTFOSMC's computed
    torque takes at the same configuration."""

    def __init__(self, nominal: RobotParams, s: JointReferenceSettings, dt: float):
        super().__init__(None, s, dt)
        self.nominal = nominal
        self.nominal_model = build_model(nominal)
        self._data = self.nominal_model.createData()
        self.configuration: np.ndarray | None = None
        self.inertia: np.ndarray | None = None

    def nominal_terms(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The nominal mass matrix and the EE Jacobian (6, 12) at q: what J_g is made of
        (``robot.generalized_jacobian``)."""
        return mass_matrix(self.nominal_model, self._data, q), ee_jacobian(self.nominal_model, self._data, q)

    def jacobian(self, m: Measurement) -> np.ndarray:
        self.configuration = q = m.q
        self.inertia = mass_matrix(self.nominal_model, self._data, q)
        return generalized_jacobian(self.nominal_model, self._data, q, self.inertia)
