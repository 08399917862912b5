"""The closed loop, written once: plant + references + controllers -> time series.

Contract (do-mpc's roles, with the state explicit; the types are ``ffsr.interfaces``):

- the plant (any ``Plant``, e.g. :class:`ffsr.sim.Simulator`) is reset by the caller, then reports a
  ``Measurement`` of its B robots (``plant.measure()``) and applies a torque (``plant.step(u) -> applied u``);
- each robot has a ``Reference``, which turns its measurement into what to track now (a ``ReferenceSample``:
  an EE position and/or joint rates), and a ``Controller``, reset once with the first measurement and
  reference, then mapping each (measurement, reference) to a commanded torque (6,). Both are written for one
  robot: the loop hands robot b its own ``measurement.robot(b)``.

:func:`run_episode` returns an :class:`EpisodeResult` of time-major arrays and computes no metrics
(``ffsr.metrics`` does). Row k holds the measurement at t_k and the torque held over [t_k, t_k + dt).
Arrays are (T, B, n). Momentum and disturbance come from the plant's optional ``diagnostics()`` (NaN
for a plant without them, or where the caller asks for none: a study whose rows read neither).

The loop owns the events: ``events[k]`` are called with the plant at step k, after the controllers have
answered the measurement at t_k and before the plant is stepped (a grasp: the payload joins during that period).

A fault (a :class:`NumericalFault`, or an error a controller raises) stops the run; with
``isolate_faults`` (a batch of independent episodes, e.g. the Monte Carlo study's lockstep plants) it
stops only its robot: the plant retires it (``plant.retire(b)``), its series are NaN from that step on,
and ``faults[b]`` says what happened. The others go on.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, fields
from typing import Callable, Mapping, Sequence

import numpy as np

from ffsr.interfaces import SENSORS, Controller, Diagnosed, NumericalFault, Plant, Reference


@dataclass
class EpisodeResult:
    """Time series of one closed-loop run, time-major: T rows (control steps), B robots.

    t (T,) [s]; theta, dtheta (T, B, 6) [rad, rad/s]; base_position (T, B, 3) [m], base_quat (T, B, 4)
    (xyzw), base_velocity (T, B, 3) [m/s], base_omega (T, B, 3) [rad/s] (world frame); ee (T, B, 3) [m];
    p_ref (T, B, 3) [m] and dtheta_ref (T, B, 6) [rad/s] (NaN where the reference gives none);
    u_cmd (T, B, 6) commanded and u (T, B, 6) applied (saturated) torque [N m]; disturbance (T, B, 6)
    [N m] at t_k; momentum (T, B, 6) (linear [N s], angular [N m s], world); controller_time (T, B) [s]
    wall time of each robot's ``controller.step``.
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
    faults: tuple[str, ...] = ()   # per robot: '' or what stopped it (isolate_faults only)

    @property
    def steps(self) -> int:
        return len(self.t)

    @property
    def q(self) -> np.ndarray:
        """(T, B, 13) pinocchio configurations."""
        return np.concatenate([self.base_position, self.base_quat, self.theta], axis=-1)

    def q_of(self, b: int) -> np.ndarray:
        """(T, 13) robot b's pinocchio configurations (``q[:, b]`` without building every robot's)."""
        return self.robot(b).q[:, 0]

    def to_frame(self, b: int = 0):
        """Robot b's series as a pandas DataFrame, one row per step (column names of ``ffsr.data``)."""
        import pandas as pd

        from ffsr import data
        blocks = ((data.BASE_POS, self.base_position), (data.BASE_QUAT, self.base_quat), (data.BASE_VEL, self.base_velocity),
                  (data.BASE_OMEGA, self.base_omega), (data.THETA, self.theta), (data.DTHETA, self.dtheta),
                  (data.TORQUE, self.u), (data.TORQUE_CMD, self.u_cmd), (data.DIST, self.disturbance), (data.EE, self.ee),
                  (data.EE_REF, self.p_ref), (data.DTHETA_REF, self.dtheta_ref), (data.MOMENTUM, self.momentum))
        cols = {"step": np.arange(self.steps), "t": self.t}
        for names, x in blocks:
            cols.update(zip(names, x[:, b].T))
        cols["controller_time_s"] = self.controller_time[:, b]
        return pd.DataFrame(cols)

    def after(self, k: int) -> "EpisodeResult":
        """The series from step k on (every robot)."""
        return EpisodeResult(**{f.name: getattr(self, f.name)[k:] for f in fields(self) if f.name != "faults"},
                             faults=self.faults)

    def robots(self, order) -> "EpisodeResult":
        """The series of robots ``order`` (indices), in that order."""
        order = list(order)
        return EpisodeResult(**{f.name: getattr(self, f.name)[:, order] for f in fields(self)
                                if f.name not in ("t", "faults")}, t=self.t,
                             faults=tuple(self.faults[i] for i in order) if self.faults else ())

    def robot(self, b: int) -> "EpisodeResult":
        """The series of robot b alone (B = 1)."""
        return EpisodeResult(**{f.name: getattr(self, f.name)[:, b:b + 1] for f in fields(self)
                                if f.name not in ("t", "faults")}, t=self.t, faults=self.faults[b:b + 1])


def _per_robot(parts, batch: int, what: str) -> list:
    parts = list(parts) if isinstance(parts, Sequence) else [parts]
    if len(parts) != batch:
        raise ValueError(f"{len(parts)} {what} for a plant of {batch} robots: give one per robot")
    return parts


# what a controller may raise that ends its episode, not the study (a solver error, a singular matrix, a NaN)
FAULTS = (ArithmeticError, ValueError, np.linalg.LinAlgError, RuntimeError)
SERIES = tuple(f.name for f in fields(EpisodeResult) if f.name != "faults")


def run_episode(plant: Plant, controllers: Controller | Sequence[Controller],
                references: Reference | Sequence[Reference], steps: int, isolate_faults: bool = False,
                events: Mapping[int, Sequence[Callable[[Plant], None]]] | None = None,
                diagnostics: bool = True) -> EpisodeResult:
    """Run ``steps`` control periods from the plant's current (reset) state, robot b under ``controllers[b]``
    tracking ``references[b]`` (a single controller and reference for a plant of one robot). A non-finite
    torque or plant state raises :class:`ffsr.interfaces.NumericalFault` naming what and when; nothing
    non-finite is ever stepped. With ``isolate_faults`` a fault retires only its robot; ``events`` (module
    docstring) change the plant at given steps; ``diagnostics=False`` leaves momentum and disturbance NaN
    without asking the plant (ground truth only records read)."""
    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    if isolate_faults and not hasattr(plant, "retire"):
        raise TypeError(f"{type(plant).__name__} cannot retire a robot; isolate_faults needs plant.retire(b)")
    m = plant.measure()
    B = m.batch
    ctrls, refs = _per_robot(controllers, B, "controllers"), _per_robot(references, B, "references")
    nan3, nan6 = np.full(3, np.nan), np.full(6, np.nan)
    diagnosed = diagnostics and isinstance(plant, Diagnosed)
    rows: dict[str, list] = {name: [] for name in SERIES}
    faults, failed_at = [""] * B, np.full(B, steps)

    def fail(b: int, k: int, reason: str) -> None:
        if not isolate_faults:
            raise NumericalFault(reason)
        faults[b], failed_at[b] = reason, k
        plant.retire(b)

    for b, ref in enumerate(refs):
        ref.reset(m.robot(b))
    u_cmd, p_ref, dth_ref, clock = np.empty((B, 6)), np.empty((B, 3)), np.empty((B, 6)), np.empty(B)
    for k in range(steps):
        for b in range(B):
            if faults[b]:
                u_cmd[b], p_ref[b], dth_ref[b], clock[b] = 0.0, nan3, nan6, np.nan
                continue
            mb = m.robot(b)
            try:
                r = refs[b].sample(mb)
                if k == 0:
                    ctrls[b].reset(mb, r)
                t0 = time.perf_counter()
                u_cmd[b] = ctrls[b].step(mb, r)
                clock[b] = time.perf_counter() - t0
            except FAULTS as e:
                if not isolate_faults:
                    raise
                fail(b, k, f"{type(e).__name__}: {e}")
                u_cmd[b], p_ref[b], dth_ref[b] = 0.0, nan3, nan6
                continue
            p_ref[b] = nan3 if r.p is None else r.p
            dth_ref[b] = nan6 if r.dtheta is None else r.dtheta
            if not np.isfinite(u_cmd[b]).all():
                fail(b, k, f"NumericalFault: non-finite torque from the controller at t = {m.t:.2f} s"
                     if isolate_faults else f"non-finite torque from the controller at t = {m.t:.2f} s")
                u_cmd[b] = 0.0
        for name in SENSORS:
            rows[name].append(getattr(m, name))
        rows["t"].append(m.t)
        rows["p_ref"].append(p_ref.copy())
        rows["dtheta_ref"].append(dth_ref.copy())
        rows["controller_time"].append(clock.copy())
        if diagnosed:
            diag = plant.diagnostics()
            rows["momentum"].append(diag.momentum)
            rows["disturbance"].append(diag.disturbance)
        rows["u_cmd"].append(u_cmd.copy())
        for event in (events or {}).get(k, ()):
            event(plant)
        rows["u"].append(plant.step(u_cmd))
        m = plant.measure()
        finite = np.isfinite(m.theta).all(1) & np.isfinite(m.dtheta).all(1) & np.isfinite(m.ee).all(1)
        for b in np.flatnonzero(~finite):
            if not faults[b]:
                fail(b, k + 1, f"NumericalFault: non-finite plant state at t = {m.t:.2f} s" if isolate_faults
                     else f"non-finite plant state at t = {m.t:.2f} s")
        if isolate_faults and not finite.all():
            m = plant.measure()   # the retired robots' held state
    out = {k: np.array(v, dtype=float) for k, v in rows.items()}
    if not diagnosed:
        out["momentum"], out["disturbance"] = np.full((steps, B, 6), np.nan), np.full((steps, B, 6), np.nan)
    for b in np.flatnonzero(failed_at < steps):   # a retired robot's series end at its fault
        for name in SERIES:
            if name != "t":
                out[name][failed_at[b]:, b] = np.nan
    return EpisodeResult(**out, faults=tuple(faults))
