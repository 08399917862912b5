"""The closed loop, written once: plant + reference + controller -> time series.

Contract (do-mpc's roles, with the state explicit):

- the plant (:class:`ffsr.sim.Simulator`) is reset by the caller, then reports a :class:`Measurement`
  (``sim.measure()``) and applies a torque (``sim.step(u) -> applied u``);
- a :class:`Reference` turns the measurement into what to track now (:class:`ReferenceSample`: an EE
  position and/or joint rates);
- a :class:`Controller` is reset once with the first measurement and reference, then maps each
  (measurement, reference) to a commanded torque. It sees the nominal model and learned exports it was
  built with, never the plant.

:func:`run_episode` returns an :class:`EpisodeResult` of time-major arrays and computes no metrics
(``ffsr.metrics`` does). Row k holds the measurement at t_k and the torque held over [t_k, t_k + dt).
Arrays are (T, B, n) for a batch of B robots sharing one plant.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:
    from ffsr.sim import Simulator


class NumericalFault(ArithmeticError):
    """A NaN or Inf in the loop (plant state, a network output, QP data, a torque): the episode stops here."""


@dataclass(frozen=True)
class Measurement:
    """What a real robot's sensors report at time t [s], for a batch of B robots.

    theta (B, 6) [rad], dtheta (B, 6) [rad/s]: joint encoders.
    base_position (B, 3) [m], base_quat (B, 4) (xyzw, base to world): base pose in the world frame.
    base_velocity (B, 3) [m/s], base_omega (B, 3) [rad/s]: base CM twist in the world frame.
    ee (B, 3) [m]: end-effector position in the world frame.
    """

    t: float
    theta: np.ndarray
    dtheta: np.ndarray
    base_position: np.ndarray
    base_quat: np.ndarray
    base_velocity: np.ndarray
    base_omega: np.ndarray
    ee: np.ndarray

    @property
    def batch(self) -> int:
        return self.theta.shape[0]

    @property
    def q(self) -> np.ndarray:
        """(B, 13) pinocchio configurations [base position, quaternion xyzw, theta] for a nominal model."""
        return np.hstack([self.base_position, self.base_quat, self.theta])

    @property
    def x(self) -> np.ndarray:
        """(B, 12) joint state [theta (rad), dtheta (rad/s)], the DKN's x."""
        return np.hstack([self.theta, self.dtheta])


@dataclass(frozen=True)
class ReferenceSample:
    """What to track at one step: EE position p (B, 3) [m, world] and/or joint rates dtheta (B, 6) [rad/s]."""

    p: np.ndarray | None = None
    dtheta: np.ndarray | None = None


class Reference(Protocol):
    """A reference that may depend on the measurement (e.g. a workspace guard); sampled once per step."""

    def reset(self, measurement: Measurement) -> None: ...

    def sample(self, measurement: Measurement) -> ReferenceSample: ...


class Controller(Protocol):
    """``reset`` once with the first measurement and reference, then ``step`` once per control period."""

    def reset(self, measurement: Measurement, reference: ReferenceSample) -> None: ...

    def step(self, measurement: Measurement, reference: ReferenceSample) -> np.ndarray:
        """Commanded torque (B, 6) [N m]."""
        ...


@dataclass
class EpisodeResult:
    """Time series of one closed-loop run, time-major: T rows (control steps), B robots.

    t (T,) [s]; theta, dtheta (T, B, 6) [rad, rad/s]; base_position (T, B, 3) [m], base_quat (T, B, 4)
    (xyzw), base_velocity (T, B, 3) [m/s], base_omega (T, B, 3) [rad/s] (world frame); ee (T, B, 3) [m];
    p_ref (T, B, 3) [m] and dtheta_ref (T, B, 6) [rad/s] (NaN where the reference gives none);
    u_cmd (T, B, 6) commanded and u (T, B, 6) applied (saturated) torque [N m]; disturbance (T, B, 6)
    [N m] at t_k; momentum (T, B, 6) (linear [N s], angular [N m s], world); controller_time (T,) [s]
    wall time of each ``controller.step`` (the whole batch).
    """

    t: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    base_position: np.ndarray
    base_quat: np.ndarray
    base_velocity: np.ndarray
    base_omega: np.ndarray
    ee: np.ndarray
    p_ref: np.ndarray
    dtheta_ref: np.ndarray
    u_cmd: np.ndarray
    u: np.ndarray
    disturbance: np.ndarray
    momentum: np.ndarray
    controller_time: np.ndarray

    @property
    def steps(self) -> int:
        return len(self.t)

    @property
    def q(self) -> np.ndarray:
        """(T, B, 13) pinocchio configurations."""
        return np.concatenate([self.base_position, self.base_quat, self.theta], axis=-1)

    def to_frame(self, b: int = 0):
        """Robot b's series as a pandas DataFrame, one row per step (column names of ``ffsr.data``)."""
        import pandas as pd

        from ffsr import data as D
        blocks = ((D.BASE_POS, self.base_position), (D.BASE_QUAT, self.base_quat), (D.BASE_VEL, self.base_velocity),
                  (D.BASE_OMEGA, self.base_omega), (D.THETA, self.theta), (D.DTHETA, self.dtheta),
                  (D.TORQUE, self.u), (D.TORQUE_CMD, self.u_cmd), (D.DIST, self.disturbance), (D.EE, self.ee),
                  (D.EE_REF, self.p_ref), (D.DTHETA_REF, self.dtheta_ref), (D.MOMENTUM, self.momentum))
        cols = {"step": np.arange(self.steps), "t": self.t}
        for names, x in blocks:
            cols.update(zip(names, x[:, b].T))
        cols["controller_time_s"] = self.controller_time
        return pd.DataFrame(cols)

    def robot(self, b: int) -> "EpisodeResult":
        """The series of robot b alone (B = 1)."""
        return EpisodeResult(**{f.name: (getattr(self, f.name) if f.name in ("t", "controller_time")
                                         else getattr(self, f.name)[:, b:b + 1]) for f in fields(self)})


_SENSORS = tuple(f.name for f in fields(Measurement) if f.name != "t")   # stacked into EpisodeResult as is


def run_episode(sim: "Simulator", controller: Controller, reference: Reference, steps: int) -> EpisodeResult:
    """Run ``steps`` control periods from the simulator's current (reset) state. A non-finite torque or
    plant state raises :class:`NumericalFault` naming what and when; nothing non-finite is ever stepped."""
    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    m = sim.measure()
    B = m.batch
    nan3, nan6 = np.full((B, 3), np.nan), np.full((B, 6), np.nan)
    rows: dict[str, list] = {f.name: [] for f in fields(EpisodeResult)}
    reference.reset(m)
    for k in range(steps):
        r = reference.sample(m)
        if k == 0:
            controller.reset(m, r)
        t0 = time.perf_counter()
        u_cmd = np.asarray(controller.step(m, r), float)
        rows["controller_time"].append(time.perf_counter() - t0)
        if not np.isfinite(u_cmd).all():
            raise NumericalFault(f"non-finite torque from the controller at t = {m.t:.2f} s")
        for name in _SENSORS:
            rows[name].append(getattr(m, name))
        rows["t"].append(m.t)
        rows["p_ref"].append(nan3 if r.p is None else np.broadcast_to(r.p, (B, 3)))
        rows["dtheta_ref"].append(nan6 if r.dtheta is None else np.broadcast_to(r.dtheta, (B, 6)))
        rows["momentum"].append(sim.momentum())
        rows["disturbance"].append(np.broadcast_to(sim.disturbance(m.t), (B, 6)))
        rows["u_cmd"].append(np.broadcast_to(u_cmd, (B, 6)))
        rows["u"].append(sim.step(u_cmd))
        m = sim.measure()
        if not (np.isfinite(m.theta).all() and np.isfinite(m.dtheta).all() and np.isfinite(m.ee).all()):
            raise NumericalFault(f"non-finite plant state at t = {m.t:.2f} s")
    return EpisodeResult(**{k: np.array(v, dtype=float) for k, v in rows.items()})
