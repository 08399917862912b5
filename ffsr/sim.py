"""The plant: a batch of free-floating space robots integrated with RK4 on the Lie group, in pinocchio's shape.

- :class:`PlantModel` is immutable: the true robots of a batch (their pinocchio models), the disturbance on
  each, the control period, the substeps and the torque limit. A grasp returns a new one.
- :class:`PlantData` is the scratch space one process uses with a model (pinocchio ``Data``, the thread pool).
- Free functions do the work: :func:`accelerations` (the dynamics), :func:`rkmk4_step` (the integrator),
  :func:`measure` (the sensors), :func:`momentum` and :func:`disturbance` (ground truth for the records).
- :class:`Simulator` holds one state and steps it: the ``ffsr.interfaces.Plant`` the closed loop runs. The
  loop (``ffsr.episode.run_episode``) owns the events, e.g. a grasp at a given step.

State per robot: q = [p (3, world, m), quat (4, xyzw, base-to-world), theta (6, rad)] and
v = [v_base (3, base frame, m/s), w_base (3, base frame, rad/s), dtheta (6, rad/s)], pinocchio's
free-flyer convention. The torque u is held over each control period ``dt`` (zero-order hold),
saturated to +-``torque_limit``, and integrated with ``substeps`` steps of a Runge-Kutta-Munthe-Kaas
method of order 4 on SO(3) x R^3 x R^6 (no re-normalisation needed; the quaternion stays unit).
The joint disturbance Delta_m(t) is evaluated at every RK stage time.

Robots built from one :class:`RobotVariation` share one model and are stepped by one ``pin.abaInParallel``
over a ``ModelPool`` (whose models are per thread, not per robot); robots built from a list of variations
(the studies' lockstep batches) have a model each and one ``pin.aba`` each. Everything else of the RK4 step
is vectorised over the batch either way; a batch of one robot runs on Python floats.

The plant's (possibly perturbed) model is private to the loop's plant: a controller sees the robot only through
:func:`measure`; controllers build their own nominal model.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property
from typing import Sequence

import numpy as np
import pinocchio as pin

from ffsr import sim_compiled
from ffsr.config import PlantSettings, RobotParams
from ffsr.interfaces import Measurement, PlantDiagnostics
from ffsr.lie import axpy, dexp_inv_body, quat_exp, quat_mul, quat_rotate
from ffsr.robot import (
    EE_FRAME,
    N_JOINTS,
    build_model,
    ee_position,
    grasp,
    payload_inertia,
    scaled,
    zero_momentum_base_twist,
)
from ffsr.robot import momentum as robot_momentum
from ffsr.sim_compiled import Work as RKWork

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
class RobotVariation:
    """One robot against the batch's plant settings: per-body mass and inertia scales (7,), base first, on top
    of ``settings.mismatch`` (None: none); its joint disturbance's amplitude [N m] and time shift [s] (None:
    ``settings.disturbance``; an amplitude switches the disturbance on for this robot)."""

    mass_scales: np.ndarray | None = None
    inertia_scales: np.ndarray | None = None
    disturbance_amplitude: float | None = None
    disturbance_phase: float | None = None

    def body_scales(self) -> tuple[np.ndarray, np.ndarray] | None:
        if self.mass_scales is None:
            return None
        return np.asarray(self.mass_scales, float), np.asarray(self.inertia_scales, float)


@dataclass(frozen=True)
class PlantModel:
    """The true robots of a batch, immutable. ``models`` has one pinocchio model shared by every robot, or one per
    robot; ``amplitude`` and ``phase`` (B,) the joint disturbance on each [N m, s]."""

    models: tuple[pin.Model, ...]
    amplitude: np.ndarray
    phase: np.ndarray
    dt: float                 # control period [s]
    substeps: int
    torque_limit: float       # [N m]
    theta0: np.ndarray        # default start [rad]

    @classmethod
    def build(cls, robot: RobotParams, settings: PlantSettings,
              robots: RobotVariation | Sequence[RobotVariation] = RobotVariation(), batch: int = 1) -> "PlantModel":
        """``batch`` identical robots from one variation (one shared model), or one robot per variation of a list
        (a model each): the nominal ``robot`` scaled by ``settings.mismatch`` and each variation."""
        many = not isinstance(robots, RobotVariation)
        variations = list(robots) if many else [robots] * batch
        shared = variations[:1] if not many else variations
        d = settings.disturbance
        default = d.amplitude if d.enabled else 0.0
        return cls(tuple(build_model(plant_robot(robot, settings, v.body_scales())) for v in shared),
                   np.array([default if v.disturbance_amplitude is None else v.disturbance_amplitude
                             for v in variations], float),
                   np.array([d.phase if v.disturbance_phase is None else v.disturbance_phase for v in variations],
                            float),
                   settings.dt, settings.substeps, settings.torque_limit, settings.theta0)

    @property
    def batch(self) -> int:
        return len(self.amplitude)

    @property
    def shared(self) -> bool:
        """One model for every robot of a batch of several."""
        return len(self.models) == 1 and self.batch > 1

    def robot(self, b: int) -> pin.Model:
        return self.models[0 if len(self.models) == 1 else b]

    @cached_property
    def ee_frames(self) -> tuple[int, ...]:
        """The EE frame's id in each robot's model."""
        return tuple(self.robot(b).getFrameId(EE_FRAME) for b in range(self.batch))

    def grasp(self, b: int, mass: float, radius: float) -> "PlantModel":
        """The same batch with robot b's link 6 carrying a solid sphere of ``mass`` [kg] and ``radius`` [m] centred on
        the EE point (every robot then has a model of its own)."""
        models = list(self.models) * (self.batch if len(self.models) == 1 else 1)
        grasped = models[b].copy()
        last = grasped.njoints - 1
        grasped.inertias[last] = grasped.inertias[last] + payload_inertia(grasped, mass, radius)
        models[b] = grasped
        return replace(self, models=tuple(models))

    @cached_property
    def uniform_disturbance(self) -> bool:
        """Every robot feels the same disturbance (one evaluation serves the batch)."""
        return bool(np.all(self.amplitude == self.amplitude[0]) and np.all(self.phase == self.phase[0]))


@dataclass
class PlantData:
    """Per-process scratch of a :class:`PlantModel`: a pinocchio Data per model, the thread pool of a shared model,
    the torque buffer, the RK4 step's buffers."""

    datas: list
    pool: object
    tau: np.ndarray
    rk: RKWork

    @classmethod
    def of(cls, model: PlantModel) -> "PlantData":
        pool = pin.ModelPool(model.models[0], model.batch) if len(model.models) == 1 else None
        return cls([m.createData() for m in model.models], pool, np.zeros((model.batch, NV)), RKWork(model.batch))

    def robot(self, b: int):
        return self.datas[0 if len(self.datas) == 1 else b]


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
        """Base CM linear [m/s] and angular [rad/s] velocity in the world frame, (B, 3) each (compiled:
        ``quat_rotate_array``'s numbers bit for bit, tests/test_sim.py)."""
        lin, ang = np.empty((len(self.q), 3)), np.empty((len(self.q), 3))
        sim_compiled.twist_world(self.q, self.v, lin, ang)
        return lin, ang

    def copy(self) -> "State":
        return State(self.t, self.q.copy(), self.v.copy())


# -- the dynamics and the integrator -------------------------------------------------------------------

def accelerations(model: PlantModel, data: PlantData, q: np.ndarray, v: np.ndarray, u: np.ndarray, t: float,
                  active: np.ndarray | None = None) -> np.ndarray:
    """Generalised accelerations (B, 12) under joint torques u (B, 6) [N m] and the disturbance at time t [s];
    robots not ``active`` feel neither (their rows are zero for a batch of distinct models)."""
    tau = data.tau
    tau[:, 6:] = u
    if model.uniform_disturbance:
        if model.amplitude[0] != 0.0:
            tau[:, 6:] += joint_disturbance(t, float(model.amplitude[0]), float(model.phase[0]))
    else:
        tau[:, 6:] += joint_disturbance(t, model.amplitude, model.phase)[:, None]
    if active is not None:
        tau[~active] = 0.0
    if model.batch == 1:
        return pin.aba(model.models[0], data.datas[0], q[0], v[0], tau[0])[None, :].copy()
    if data.pool is not None:
        return pin.abaInParallel(1, data.pool, q.T, v.T, tau.T).T
    a = np.zeros((model.batch, NV))
    for b in (range(model.batch) if active is None else np.flatnonzero(active)):
        a[b] = pin.aba(model.models[b], data.datas[b], q[b], v[b], tau[b])
    return a


def _cols(a: np.ndarray) -> tuple:
    """Components of a (B, n) block: Python floats for one robot, (B,) columns for a batch."""
    return tuple(a[0].tolist()) if len(a) == 1 else tuple(a.T)


def _stage(p0, quat0, q0, v0, c, k):
    """State at q0 (+) c k, with k = (dp world, dtheta_rot, djoint, dv) tangent rates."""
    dp, drot, dj, dv = k
    p = axpy(c, dp, p0)
    quat = quat_mul(quat0, quat_exp(tuple(c * x for x in drot)))
    joints = q0[:, 7:] + c * dj
    if len(q0) == 1:
        q = np.array([[*p, *quat, *joints[0].tolist()]])
    else:
        q = np.column_stack((*p, *quat, joints))
    return q, v0 + c * dv


def _rates(model, data, q, v, rot, u, t, active):
    """Tangent rates (dp world, dtheta_rot, djoint, dv) at a stage whose rotation increment is rot."""
    a = accelerations(model, data, q, v, u, t, active)
    twist = _cols(v[:, :6])
    dp = quat_rotate(_cols(q[:, 3:7]), twist[:3])
    drot = dexp_inv_body(rot, twist[3:])
    return dp, drot, v[:, 6:], a


def rkmk4_step(model: PlantModel, data: PlantData, q0: np.ndarray, v0: np.ndarray, u: np.ndarray, t: float,
               h: float, active: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """One Runge-Kutta-Munthe-Kaas step of order 4 and length h [s] from (q0, v0) (B, 13), (B, 12) with constant
    torque u (B, 6) [N m]: the base's rotation integrated in its Lie algebra, everything else in R^n. The arithmetic
    between the dynamics' calls is compiled (``ffsr.sim_compiled``): :func:`rkmk4_step_numpy`'s states bit for bit."""
    w, single = data.rk, len(q0) == 1
    qs, vs, accs = [q0, *w.q], [v0, *w.v], []
    cs, times = (0.5 * h, 0.5 * h, h), (t, t + 0.5 * h, t + 0.5 * h, t + h)
    for i in range(4):
        accs.append(accelerations(model, data, qs[i], vs[i], u, times[i], active))
        sim_compiled.rates(qs[i], vs[i], w.rot[i], w.dp[i], w.drot[i])
        if i < 3:
            sim_compiled.rotation(cs[i], w.drot[i], w.rot[i + 1], w.y, w.half)
            _half_angle_trig(w, single)
            sim_compiled.stage(q0, v0, cs[i], w.dp[i], w.rot[i + 1], w.sin_y, w.y, w.cos_half, vs[i], 6, accs[i], single,
                    qs[i + 1], vs[i + 1])
    sim_compiled.combine(w.dp, w.drot, *vs, *accs, w.dp_c, w.drot_c, w.dj_c, w.dv_c)
    sim_compiled.rotation(h, w.drot_c, w.theta_c, w.y, w.half)
    _half_angle_trig(w, single)
    q, v = np.empty_like(q0), np.empty_like(v0)
    sim_compiled.stage(q0, v0, h, w.dp_c, w.theta_c, w.sin_y, w.y, w.cos_half, w.dj_c, 0, w.dv_c, single, q, v)
    return q, v


def _half_angle_trig(w, single: bool) -> None:
    """numpy's sine of the sinc argument and cosine of the half angle, for a batch (``lie._half_angle_terms``)."""
    if not single:
        np.sin(w.y, out=w.sin_y)
        np.cos(w.half, out=w.cos_half)


def rkmk4_step_numpy(model: PlantModel, data: PlantData, q0: np.ndarray, v0: np.ndarray, u: np.ndarray, t: float,
                     h: float, active: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`rkmk4_step` written on ``ffsr.lie``'s components (numpy columns for a batch, Python floats for one robot):
    the reference the compiled step is tested against."""
    base0 = _cols(q0[:, :7])
    p0, quat0 = base0[:3], base0[3:]
    k1 = _rates(model, data, q0, v0, (0.0, 0.0, 0.0), u, t, active)
    k2 = _rates(model, data, *_stage(p0, quat0, q0, v0, 0.5 * h, k1), tuple(0.5 * h * x for x in k1[1]), u,
                t + 0.5 * h, active)
    k3 = _rates(model, data, *_stage(p0, quat0, q0, v0, 0.5 * h, k2), tuple(0.5 * h * x for x in k2[1]), u,
                t + 0.5 * h, active)
    k4 = _rates(model, data, *_stage(p0, quat0, q0, v0, h, k3), tuple(h * x for x in k3[1]), u, t + h, active)
    dp = tuple((a + 2.0 * b + 2.0 * c + d) / 6.0 for a, b, c, d in zip(k1[0], k2[0], k3[0], k4[0]))
    drot = tuple((a + 2.0 * b + 2.0 * c + d) / 6.0 for a, b, c, d in zip(k1[1], k2[1], k3[1], k4[1]))
    dj = (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]) / 6.0
    dv = (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]) / 6.0
    return _stage(p0, quat0, q0, v0, h, (dp, drot, dj, dv))


def saturate(model: PlantModel, u: np.ndarray) -> np.ndarray:
    """u clipped to +-torque_limit [N m], the torque the plant actually receives."""
    return np.clip(u, -model.torque_limit, model.torque_limit)


# -- sensors and ground truth ---------------------------------------------------------------------------

def measure(model: PlantModel, data: PlantData, st: State) -> Measurement:
    """What the robots' sensors report: joint encoders, base pose and twist (world frame), EE position (world
    frame). Arrays are (B, n)."""
    v_world, w_world = st.base_twist_world()
    ee = np.empty((model.batch, 3))
    for b, frame in enumerate(model.ee_frames):
        ee[b] = ee_position(model.robot(b), data.robot(b), st.q[b], frame)
    return Measurement(t=st.t, theta=st.theta.copy(), dtheta=st.dtheta.copy(), base_position=st.q[:, :3].copy(),
                       base_quat=st.base_quat.copy(), base_velocity=v_world, base_omega=w_world, ee=ee)


def momentum(model: PlantModel, data: PlantData, st: State) -> np.ndarray:
    """Total momentum (B, 6): linear [N s], angular about the CM [N m s], world frame."""
    return np.stack([robot_momentum(model.robot(b), data.robot(b), st.q[b], st.v[b]) for b in range(model.batch)])


def disturbance(model: PlantModel, t: float, active: np.ndarray | None = None) -> np.ndarray:
    """The joint disturbance (B, 6) [N m] applied at time t (zeros where off or not ``active``)."""
    d = np.where(model.amplitude != 0.0, joint_disturbance(t, model.amplitude, model.phase), 0.0)
    if active is not None:
        d = d * active
    return np.repeat(d[:, None], N_JOINTS, axis=1)


def rest_state(model: PlantModel, data: PlantData, theta: np.ndarray, dtheta: np.ndarray | None = None,
               t0: float = 0.0) -> State:
    """Every robot at joint angles theta (B, 6) [rad] and rates dtheta (default rest), the base at the world
    origin, with the base twist that makes the total momentum zero."""
    B = model.batch
    theta = np.broadcast_to(np.asarray(theta, float), (B, N_JOINTS))
    dtheta = np.zeros_like(theta) if dtheta is None else np.broadcast_to(np.asarray(dtheta, float), (B, N_JOINTS))
    q = np.zeros((B, NQ))
    v = np.zeros((B, NV))
    q[:, 6] = 1.0
    q[:, 7:] = theta
    v[:, 6:] = dtheta
    for b in range(B):
        v[b, :6] = zero_momentum_base_twist(model.robot(b), data.robot(b), q[b], v[b, 6:])
    return State(t0, q, v)


class Simulator:
    """The ground-truth plant of a closed loop (``ffsr.interfaces.Plant``): a :class:`PlantModel`, its scratch
    data and one state. ``reset()`` starts every robot at rest (or at given rates) with zero total momentum;
    ``step(u)`` advances one control period and returns the torque actually applied; ``measure()`` is what the
    sensors report; ``grasp`` and ``retire`` are the events the loop applies."""

    def __init__(self, model: PlantModel):
        self.model = model
        self.data = PlantData.of(model)
        self._active = np.ones(model.batch, bool)
        self._retired = False
        self._state: State | None = None

    @classmethod
    def of(cls, robot: RobotParams, settings: PlantSettings,
           robots: RobotVariation | Sequence[RobotVariation] = RobotVariation(), batch: int = 1) -> "Simulator":
        """A simulator of :meth:`PlantModel.build`."""
        return cls(PlantModel.build(robot, settings, robots, batch))

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self.model.dt

    @property
    def batch(self) -> int:
        return self.model.batch

    @property
    def state(self) -> State:
        """A copy of the full plant state (for diagnostics and tests; controllers use measure())."""
        return self._require_state().copy()

    def _require_state(self) -> State:
        if self._state is None:
            raise RuntimeError("Simulator used before reset()")
        return self._state

    def reset(self, theta: np.ndarray | None = None, dtheta: np.ndarray | None = None, t0: float = 0.0) -> None:
        """Start at joint angles theta (B, 6) [rad] (default the settings' theta0) and rates dtheta (B, 6) [rad/s]
        (default rest), with zero total momentum."""
        self._state = rest_state(self.model, self.data, self.model.theta0 if theta is None else theta, dtheta, t0)
        self._active[:] = True
        self._retired = False

    def grasp(self, b: int, mass: float, radius: float) -> None:
        """Robot b's end effector grasps a payload at rest in the inertial frame (a solid sphere of ``mass`` [kg] and
        ``radius`` [m] centred on the EE point) in a perfectly inelastic impact: the plant model becomes
        :meth:`PlantModel.grasp`'s and the velocity jumps so that the generalised momentum, hence the total
        momentum, is conserved (``ffsr.robot.grasp``). A retired robot grasps nothing."""
        state = self._require_state()
        if not self._active[b]:
            return
        grasped = self.model.grasp(b, mass, radius)
        before = self.model.robot(b)
        state.v[b] = grasp(before, grasped.robot(b), state.q[b], state.v[b])
        self.model = grasped
        self.data = PlantData.of(grasped)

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

    def step(self, u: np.ndarray) -> np.ndarray:
        """Hold torque u (B, 6) [N m] for one control period; return the torque applied (saturated)."""
        state = self._require_state()
        m = self.model
        applied = saturate(m, np.broadcast_to(np.asarray(u, float), (m.batch, N_JOINTS)))
        h = m.dt / m.substeps
        active = self._active if self._retired else None
        q, v, t = state.q, state.v, state.t
        for i in range(m.substeps):
            q, v = rkmk4_step(m, self.data, q, v, applied, t + i * h, h, active)
        self._state = State(t + m.dt, q, v)
        return applied

    def measure(self) -> Measurement:
        return measure(self.model, self.data, self._require_state())

    def diagnostics(self) -> PlantDiagnostics:
        """Momentum and the joint disturbance now (ground truth for the records, never for a controller)."""
        st = self._require_state()
        return PlantDiagnostics(momentum(self.model, self.data, st), disturbance(self.model, st.t, self._active))

    def momentum(self) -> np.ndarray:
        return momentum(self.model, self.data, self._require_state())

    def kinetic_energy(self) -> np.ndarray:
        """Kinetic energy (B,) [J]."""
        st = self._require_state()
        return np.array([pin.computeKineticEnergy(self.model.robot(b), self.data.robot(b), st.q[b], st.v[b])
                         for b in range(self.batch)])
