"""An example plug-in controller: a receding-horizon LQR on the lifted model, saturated to the torque box.

u(k) = sat(-K (z(k) - lift(x_d(k)))), K the first gain of the finite-horizon Riccati recursion on
(A, B) with stage cost ||C z - x_d||^2_Q + ||u||^2_R over ``horizon`` steps: the unconstrained DK-MPC,
solved once in closed form, with the box applied after. The reference layer (eqs. 22-23) is the paper's.
It shows what a researcher writes to compare a controller: this module and examples/conf/plugins/examples.yaml.
"""
from __future__ import annotations

from typing import ClassVar

import numpy as np

from ffsr.control.registry import ControlContext, ControllerSpec
from ffsr.interfaces import Measurement, ReferenceSample
from ffsr.schema import Int, Real, Settings, param, search


class LQRSettings(Settings):
    """The plug-in's settings (``plugins.lqr.*``), checked like a built-in's."""

    KEY: ClassVar[str] = "plugins.lqr"
    horizon: Int = param(ge=1, doc="Riccati steps", tune=search(5, 100, log=True))
    q_theta: Real = param(ge=0, doc="weight of the joint-angle error, as the MPCs' Q_z")
    q_rate: Real = param(ge=0, doc="weight of the joint-rate error", tune=search(0.001, 10.0, log=True))
    r: Real = param(gt=0, doc="input weight", tune=search(1e-4, 1.0, log=True))


def riccati_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, horizon: int) -> np.ndarray:
    """The first feedback gain K (6, d) of the finite-horizon LQR: P_N = Q, P_k = Q + A'P A - A'P B K."""
    P = Q.copy()
    K = np.zeros((B.shape[1], A.shape[0]))
    for _ in range(horizon):
        S = R + B.T @ P @ B
        K = np.linalg.solve(S, B.T @ P @ A)
        P = Q + A.T @ P @ (A - B @ K)
        P = 0.5 * (P + P.T)
    return K


class LiftedLQR:
    """One robot; stateless apart from its gain."""

    def __init__(self, context: ControlContext):
        model, s = context.model, context.own
        self.model, self.reference, self.u_max = model, context.learned_reference(), context.u_max
        q = np.concatenate([np.full(6, s.q_theta), np.full(6, s.q_rate)])
        Q = model.C.T @ (q[:, None] * model.C)
        self.K = riccati_gain(model.A, model.B, Q, np.eye(6) * s.r, s.horizon)

    def reset(self, measurement: Measurement, reference: ReferenceSample) -> None:
        pass

    def step(self, measurement: Measurement, reference: ReferenceSample) -> np.ndarray:
        x_d = self.reference.desired(measurement, reference.p)
        z = self.model.lift(measurement.x)
        return np.clip(-self.K @ (z - self.model.lift(x_d)), -self.u_max, self.u_max)


def spec(name: str) -> ControllerSpec:
    """The plug-in's declaration (``_target_`` of its yaml): the registry name comes from the yaml key, the settings
    from the yaml node (validated by ``LQRSettings``)."""
    return ControllerSpec(name, "LQR on the lifted model (plug-in)", LiftedLQR, settings=LQRSettings)
