"""An example plug-in controller: a receding-horizon LQR on the lifted model, saturated to the torque box.

u(k) = sat(-K (z(k) - lift(x_d(k)))), K the first gain of the finite-horizon Riccati recursion on
(A, B) with stage cost ||C z - x_d||^2_Q + ||u||^2_R over ``horizon`` steps: the unconstrained DK-MPC,
solved once in closed form, with the box applied after. The reference layer (eqs. 22-23) is the paper's.
It shows what a researcher writes to compare a controller: this module and examples/conf/plugins/examples.yaml.
"""
from __future__ import annotations

from functools import partial

import numpy as np

from ffsr.control.registry import ControlContext, ControllerSpec
from ffsr.interfaces import Measurement, ReferenceSample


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

    def __init__(self, context: ControlContext, horizon: int, q_theta: float, q_rate: float, r: float):
        model = context.model
        self.model, self.reference, self.u_max = model, context.learned_reference(), context.u_max
        q = np.concatenate([np.full(6, q_theta), np.full(6, q_rate)])
        Q = model.C.T @ (q[:, None] * model.C)
        self.K = riccati_gain(model.A, model.B, Q, np.eye(6) * r, horizon)

    def reset(self, measurement: Measurement, reference: ReferenceSample) -> None:
        pass

    def step(self, measurement: Measurement, reference: ReferenceSample) -> np.ndarray:
        x_d = self.reference.desired(measurement, reference.p)
        z = self.model.lift(measurement.x)
        return np.clip(-self.K @ (z - self.model.lift(x_d)), -self.u_max, self.u_max)


def build(context: ControlContext, horizon: int, q_theta: float, q_rate: float, r: float) -> LiftedLQR:
    return LiftedLQR(context, horizon, q_theta, q_rate, r)


def spec(name: str, horizon: int = 50, q_theta: float = 20.0, q_rate: float = 0.2, r: float = 0.01) -> ControllerSpec:
    """The plug-in's declaration (``_target_`` of its yaml): the registry name comes from the yaml key."""
    if horizon < 1 or min(q_theta, q_rate) < 0 or r <= 0:
        raise ValueError(f"need horizon >= 1, q >= 0, r > 0; got horizon={horizon}, q_theta={q_theta}, "
                         f"q_rate={q_rate}, r={r}")
    return ControllerSpec(name, "LQR on the lifted model (plug-in)",
                          partial(build, horizon=int(horizon), q_theta=float(q_theta), q_rate=float(q_rate),
                                  r=float(r)))
