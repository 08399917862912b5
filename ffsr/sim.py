"""The plant: a batch of free-floating space robots integrated with RK4 on the Lie group.

State per robot: q = [p (3, world, m), quat (4, xyzw, base-to-world), theta (6, rad)] and
v = [v_base (3, base frame, m/s), w_base (3, base frame, rad/s), dtheta (6, rad/s)], pinocchio's
free-flyer convention. The torque u is held over each control period ``dt`` (zero-order hold),
saturated to +-``torque_limit``, and integrated with ``substeps`` steps of a Runge-Kutta-Munthe-Kaas
method of order 4 on SO(3) x R^3 x R^6 (no re-normalisation needed; the quaternion stays unit).
The joint disturbance Delta_m(t) is evaluated at every RK stage time.

The robots of a batch may differ (:class:`RobotVariation`: per-body mass and inertia scales, the
disturbance's amplitude and time shift): the Monte Carlo study steps many episodes' plants in lockstep.
Robots that share one set of parameters are stepped by one ``pin.abaInParallel`` over a ``ModelPool`` (whose
models are per thread, not per robot: a pool of distinct models would need a thread per robot); robots
that differ by one ``pin.aba`` each on their own model. Everything else of the RK4 step is vectorised
over the batch either way.

A robot can grasp a payload at rest (:meth:`Simulator.grasp`, a perfectly inelastic impact that conserves
momentum) and can be retired from the run (:meth:`Simulator.retire`: held at rest, its torque ignored), so
that one robot's numerical fault does not stop the others.

The plant's (possibly perturbed) model is private: a closed loop sees the robot only through
:meth:`Simulator.measure` (and, for the records, :meth:`Simulator.diagnostics`); controllers build their
own nominal model. It implements ``ffsr.interfaces.Plant``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import pinocchio as pin

from ffsr.config import PlantSettings, RobotParams
from ffsr.interfaces import Measurement, PlantDiagnostics
from ffsr.lie import axpy, dexp_inv_body, quat_exp, quat_mul, quat_rotate, quat_rotate_array
from ffsr.robot import (N_BODIES, N_JOINTS, build_model, ee_position, grasp, momentum, payload_inertia, scaled,
                        zero_momentum_base_twist)

NQ, NV = 7 + N_JOINTS, 6 + N_JOINTS


def joint_disturbance(t: float, amplitude: float, phase: float = 0.0) -> float:
    """Delta_m(t + phase) with Delta_m(t) = amplitude (sin 20t + cos 10t - exp(-0.1 t)) [N m], the same
    on every joint; ``phase`` [s] shifts it in time (the Monte Carlo study draws it)."""
    t = t + phase
    return amplitude * (np.sin(20.0 * t) + np.cos(10.0 * t) - np.exp(-0.1 * t))


def plant_robot(robot: RobotParams, settings: PlantSettings,
                body_scales: tuple[np.ndarray, np.ndarray] | None = None) -> RobotParams:
    """The true robot: nominal x ``settings.mismatch`` (x per-body scales, base first, when given)."""
    mm = settings.mismatch
    ms, js = (1.0, 1.0) if body_scales is None else body_scales
    return scaled(robot, mm.mass_scale * np.asarray(ms), mm.inertia_scale * np.asarray(js))


@dataclass(frozen=True)
class Payload:
    """A payload at rest in the inertial frame where the EE is at ``time`` [s]: a solid sphere of ``mass`` [kg]
    and ``radius`` [m] that the EE grasps at the first control step at or after ``time``."""

    time: float
    mass: float
    radius: float


@dataclass(frozen=True)
class RobotVariation:
    """One robot of a batch against the batch's plant settings: per-body mass and inertia scales (7,), base
    first, on top of ``settings.mismatch``; its joint disturbance's amplitude [N m] and time shift [s] (None:
    ``settings.disturbance``; an amplitude switches the disturbance on for this robot); a payload it grasps."""

    mass_scales: np.ndarray = field(default_factory=lambda: np.ones(N_BODIES))
    inertia_scales: np.ndarray = field(default_factory=lambda: np.ones(N_BODIES))
    disturbance_amplitude: float | None = None
    disturbance_phase: float | None = None
    payload: Payload | None = None

    def body_scales(self) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(self.mass_scales, float), np.asarray(self.inertia_scales, float)


@dataclass
class State:
    """Batch of robot states at time t [s]: q (B, 13) and v (B, 12) in pinocchio's convention."""

    t: float
    q: np.ndarray
    v: np.ndarray

    @property
    def theta(self) -> np.ndarray:
        return self.q[:, 7:]

    @property
    def dtheta(self) -> np.ndarray:
        return self.v[:, 6:]

    @property
    def base_quat(self) -> np.ndarray:
        return self.q[:, 3:7]

    def base_twist_world(self) -> tuple[np.ndarray, np.ndarray]:
        """Base CM linear [m/s] and angular [rad/s] velocity in the world frame, (B, 3) each."""
        Q = self.base_quat
        return quat_rotate_array(Q, self.v[:, :3]), quat_rotate_array(Q, self.v[:, 3:6])

    def copy(self) -> "State":
        return State(self.t, self.q.copy(), self.v.copy())


class Simulator:
    """Ground-truth plant for a batch of ``batch`` robots.

    ``robot`` is the nominal robot; the plant uses it scaled by ``settings.mismatch`` and, when given, by
    per-body scales ``body_scales = (mass (7,), inertia (7,))``, base first, for every robot, or per robot by
    ``variations`` (one :class:`RobotVariation` each; the batch is their number). ``reset()`` starts every robot
    at rest (or at given rates) with zero total momentum and the base at the world origin; ``step(u)``
    advances one control period and returns the torque actually applied; ``measure()`` is what the robot's
    sensors report.
    """

    def __init__(self, robot: RobotParams, settings: PlantSettings, batch: int = 1,
                 body_scales: tuple[np.ndarray, np.ndarray] | None = None,
                 variations: Sequence[RobotVariation] | None = None):
        self.settings = settings
        if variations is not None:
            batch = len(variations)
        self.batch = batch
        d = settings.disturbance
        if variations is None:
            self._models = [build_model(plant_robot(robot, settings, body_scales))]
            amp = np.full(batch, d.amplitude if d.enabled else 0.0)
            phase = np.full(batch, d.phase)
        else:
            self._models = [build_model(plant_robot(robot, settings, v.body_scales())) for v in variations]
            amp = np.array([(d.amplitude if d.enabled else 0.0) if v.disturbance_amplitude is None
                            else v.disturbance_amplitude for v in variations], float)
            phase = np.array([d.phase if v.disturbance_phase is None else v.disturbance_phase for v in variations])
        self._datas = [m.createData() for m in self._models]
        self._payloads = [None] * batch if variations is None else [v.payload for v in variations]
        self._grasped = np.zeros(batch, bool)
        self._uniform_disturbance = bool(np.all(amp == amp[0]) and np.all(phase == phase[0]))
        self._amplitude, self._phase = amp, phase
        self._pool = pin.ModelPool(self._models[0], batch) if len(self._models) == 1 else None
        self._active = np.ones(batch, bool)
        self._retired = False
        self._tau = np.zeros((batch, NV))
        self._state: State | None = None

    def _model(self, b: int) -> tuple[pin.Model, pin.Data]:
        i = 0 if len(self._models) == 1 else b
        return self._models[i], self._datas[i]

    def _split_models(self) -> None:
        """Give every robot its own model (before one robot's parameters change, e.g. a grasp)."""
        if len(self._models) == 1 and self.batch > 1:
            self._models = [self._models[0].copy() for _ in range(self.batch)]
            self._datas = [m.createData() for m in self._models]
            self._pool = None

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self.settings.dt

    @property
    def state(self) -> State:
        """A copy of the full plant state (for diagnostics and tests; controllers use measure())."""
        return self._require_state().copy()

    def _require_state(self) -> State:
        if self._state is None:
            raise RuntimeError("Simulator used before reset()")
        return self._state

    # -- set-up -------------------------------------------------------------------------------
    def reset(self, theta: np.ndarray | None = None, dtheta: np.ndarray | None = None, t0: float = 0.0) -> None:
        """Start at joint angles theta (B, 6) [rad] (default ``settings.theta0``) and rates dtheta
        (B, 6) [rad/s] (default rest), with zero total momentum."""
        theta = self.settings.theta0 if theta is None else theta
        theta = np.broadcast_to(np.asarray(theta, float), (self.batch, N_JOINTS))
        dtheta = np.zeros_like(theta) if dtheta is None else np.broadcast_to(
            np.asarray(dtheta, float), (self.batch, N_JOINTS))
        q = np.zeros((self.batch, NQ))
        v = np.zeros((self.batch, NV))
        q[:, 6] = 1.0
        q[:, 7:] = theta
        v[:, 6:] = dtheta
        for b in range(self.batch):
            v[b, :6] = zero_momentum_base_twist(*self._model(b), q[b], v[b, 6:])
        self._active[:] = True
        self._retired = False
        if self._grasped.any():
            raise RuntimeError("reset() after a grasp: build a new Simulator (the grasp changed the plant's model)")
        self._state = State(t0, q, v)

    def grasp(self, b: int, mass: float, radius: float) -> None:
        """Robot b's end effector grasps a payload at rest in the inertial frame: a solid sphere of ``mass``
        [kg] and ``radius`` [m] centred on the EE point becomes part of link 6, in a perfectly inelastic impact
        (``ffsr.robot.grasp``: generalised momentum, hence total momentum, conserved)."""
        state = self._require_state()
        self._split_models()
        model, data = self._model(b)
        state.v[b] = grasp(model, data, state.q[b], state.v[b], payload_inertia(model, mass, radius))

    def retire(self, b: int) -> None:
        """Robot b leaves the run: from now on it is held at rest at a finite configuration with no torque
        and no disturbance (its series are the caller's to discard); the other robots go on."""
        state = self._require_state()
        self._active[b] = False
        self._retired = True
        if not np.all(np.isfinite(state.q[b])):
            state.q[b] = 0.0
            state.q[b, 6] = 1.0
        state.v[b] = 0.0

    # -- dynamics -----------------------------------------------------------------------------
    def _accel(self, q: np.ndarray, v: np.ndarray, u: np.ndarray, t: float) -> np.ndarray:
        tau = self._tau
        tau[:, 6:] = u
        if self._uniform_disturbance:
            if self._amplitude[0] != 0.0:
                tau[:, 6:] += joint_disturbance(t, float(self._amplitude[0]), float(self._phase[0]))
        else:
            tau[:, 6:] += joint_disturbance(t, self._amplitude, self._phase)[:, None]
        if self._retired:
            tau[~self._active] = 0.0
        if self.batch == 1:
            return pin.aba(self._models[0], self._datas[0], q[0], v[0], tau[0])[None, :].copy()
        if self._pool is not None:
            return pin.abaInParallel(1, self._pool, q.T, v.T, tau.T).T
        a = np.zeros((self.batch, NV))
        for b in np.flatnonzero(self._active):
            a[b] = pin.aba(*self._model(b), q[b], v[b], tau[b])
        return a

    def _cols(self, a: np.ndarray) -> tuple:
        """Components of a (B, n) block: Python floats for one robot, (B,) columns for a batch."""
        return tuple(a[0].tolist()) if self.batch == 1 else tuple(a.T)

    def _stage(self, p0, quat0, q0, v0, c, k):
        """State at q0 (+) c k, with k = (dp world, dtheta_rot, djoint, dv) tangent rates."""
        dp, drot, dj, dv = k
        p = axpy(c, dp, p0)
        quat = quat_mul(quat0, quat_exp(tuple(c * x for x in drot)))
        joints = q0[:, 7:] + c * dj
        if self.batch == 1:
            q = np.array([[*p, *quat, *joints[0].tolist()]])
        else:
            q = np.column_stack((*p, *quat, joints))
        return q, v0 + c * dv

    def _deriv(self, q, v, rot, u, t):
        """Tangent rates (dp world, dtheta_rot, djoint, dv) at a stage whose rotation increment is rot."""
        a = self._accel(q, v, u, t)
        twist = self._cols(v[:, :6])
        dp = quat_rotate(self._cols(q[:, 3:7]), twist[:3])
        drot = dexp_inv_body(rot, twist[3:])
        return dp, drot, v[:, 6:], a

    def rk4_step(self, q0: np.ndarray, v0: np.ndarray, u: np.ndarray, t: float, h: float):
        """One RKMK4 step of length h [s] from (q0, v0) with constant torque u (B, 6) [N m]."""
        base0 = self._cols(q0[:, :7])
        p0, quat0 = base0[:3], base0[3:]
        k1 = self._deriv(q0, v0, (0.0, 0.0, 0.0), u, t)
        k2 = self._deriv(*self._stage(p0, quat0, q0, v0, 0.5 * h, k1), tuple(0.5 * h * x for x in k1[1]),
                         u, t + 0.5 * h)
        k3 = self._deriv(*self._stage(p0, quat0, q0, v0, 0.5 * h, k2), tuple(0.5 * h * x for x in k2[1]),
                         u, t + 0.5 * h)
        k4 = self._deriv(*self._stage(p0, quat0, q0, v0, h, k3), tuple(h * x for x in k3[1]), u, t + h)
        dp = tuple((a + 2.0 * b + 2.0 * c + d) / 6.0 for a, b, c, d in zip(k1[0], k2[0], k3[0], k4[0]))
        drot = tuple((a + 2.0 * b + 2.0 * c + d) / 6.0 for a, b, c, d in zip(k1[1], k2[1], k3[1], k4[1]))
        dj = (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]) / 6.0
        dv = (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]) / 6.0
        return self._stage(p0, quat0, q0, v0, h, (dp, drot, dj, dv))

    def step(self, u: np.ndarray) -> np.ndarray:
        """Hold torque u (B, 6) [N m] for one control period; return the torque applied (saturated). A payload
        whose time has come is grasped first (the measurement at this step was taken just before)."""
        state = self._require_state()
        for b, p in enumerate(self._payloads):
            if p is not None and not self._grasped[b] and self._active[b] and state.t >= p.time - 1e-9:
                self.grasp(b, p.mass, p.radius)
                self._grasped[b] = True
        s = self.settings
        applied = self.saturate(np.broadcast_to(np.asarray(u, float), (self.batch, N_JOINTS)))
        h = s.dt / s.substeps
        q, v, t = state.q, state.v, state.t
        for i in range(s.substeps):
            q, v = self.rk4_step(q, v, applied, t + i * h, h)
        self._state = State(t + s.dt, q, v)
        return applied

    def saturate(self, u: np.ndarray) -> np.ndarray:
        """u clipped to +-torque_limit [N m], the torque the plant actually receives."""
        lim = self.settings.torque_limit
        return np.clip(u, -lim, lim)

    def disturbance(self, t: float) -> np.ndarray:
        """The joint disturbance (B, 6) [N m] applied at time t (zeros where off or retired)."""
        d = np.where(self._amplitude != 0.0, joint_disturbance(t, self._amplitude, self._phase), 0.0)
        return np.repeat((d * self._active)[:, None], N_JOINTS, axis=1)

    # -- sensors and diagnostics --------------------------------------------------------------
    def measure(self) -> Measurement:
        """What the robot's sensors report now: joint encoders, base pose and twist (world frame),
        EE position (world frame). Arrays are (B, n)."""
        st = self._require_state()
        v_world, w_world = st.base_twist_world()
        ee = np.stack([ee_position(*self._model(b), st.q[b]) for b in range(self.batch)])
        return Measurement(t=st.t, theta=st.theta.copy(), dtheta=st.dtheta.copy(), base_position=st.q[:, :3].copy(),
                           base_quat=st.base_quat.copy(), base_velocity=v_world, base_omega=w_world, ee=ee)

    def diagnostics(self) -> PlantDiagnostics:
        """Momentum and the joint disturbance now (ground truth for the records, never for a controller)."""
        return PlantDiagnostics(self.momentum(), self.disturbance(self._require_state().t))

    def momentum(self) -> np.ndarray:
        """Total momentum (B, 6): linear [N s], angular about the CM [N m s], world frame."""
        st = self._require_state()
        return np.stack([momentum(*self._model(b), st.q[b], st.v[b]) for b in range(self.batch)])

    def kinetic_energy(self) -> np.ndarray:
        """Kinetic energy (B,) [J]."""
        st = self._require_state()
        return np.array([pin.computeKineticEnergy(*self._model(b), st.q[b], st.v[b]) for b in range(self.batch)])
