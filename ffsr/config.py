"""Typed, validated settings for every config group.

`pipelines/` turns a Hydra ``DictConfig`` into plain dicts and calls the ``from_dict`` constructors
here; nothing else in ``ffsr`` reads a config. Every check raises :class:`ConfigError` whose message
starts with the offending key, so a stage can print one line and exit.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np


class ConfigError(ValueError):
    """A configuration value is missing, malformed or out of range. The message names the key."""


def _get(d: Mapping[str, Any], key: str, prefix: str) -> Any:
    if d is None or key not in d:
        raise ConfigError(f"{prefix}{key}: missing")
    return d[key]


def _float(d: Mapping[str, Any], key: str, prefix: str, *, lo: float | None = None,
           lo_open: bool = False, hi: float | None = None) -> float:
    raw = _get(d, key, prefix)
    try:
        x = float(raw)
    except (TypeError, ValueError):
        raise ConfigError(f"{prefix}{key}: expected a number, got {raw!r}") from None
    if not math.isfinite(x):
        raise ConfigError(f"{prefix}{key}: must be finite, got {raw!r}")
    if lo is not None and (x <= lo if lo_open else x < lo):
        raise ConfigError(f"{prefix}{key}: must be {'>' if lo_open else '>='} {lo}, got {x}")
    if hi is not None and x > hi:
        raise ConfigError(f"{prefix}{key}: must be <= {hi}, got {x}")
    return x


def _int(d: Mapping[str, Any], key: str, prefix: str, *, lo: int | None = None) -> int:
    raw = _get(d, key, prefix)
    if isinstance(raw, bool) or not isinstance(raw, (int, np.integer)):
        if isinstance(raw, float) and raw.is_integer():
            raw = int(raw)
        else:
            raise ConfigError(f"{prefix}{key}: expected an integer, got {raw!r}")
    x = int(raw)
    if lo is not None and x < lo:
        raise ConfigError(f"{prefix}{key}: must be >= {lo}, got {x}")
    return x


def _array(d: Mapping[str, Any], key: str, prefix: str, shape: tuple[int, ...], *,
           nonneg: bool = False, positive: bool = False) -> np.ndarray:
    raw = _get(d, key, prefix)
    try:
        a = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{prefix}{key}: expected numbers of shape {shape}, got {raw!r}") from None
    if a.shape != shape:
        raise ConfigError(f"{prefix}{key}: expected shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"{prefix}{key}: must be finite, got {raw!r}")
    if positive and np.any(a <= 0):
        raise ConfigError(f"{prefix}{key}: must be > 0, got {raw!r}")
    if nonneg and np.any(a < 0):
        raise ConfigError(f"{prefix}{key}: must be >= 0, got {raw!r}")
    return a


def _bool(d: Mapping[str, Any], key: str, prefix: str) -> bool:
    raw = _get(d, key, prefix)
    if not isinstance(raw, bool):
        raise ConfigError(f"{prefix}{key}: expected true/false, got {raw!r}")
    return raw


def _check_inertia(name: str, I6: np.ndarray) -> None:
    """Raise unless [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] is a physical (positive-definite) inertia."""
    I = inertia_matrix(I6)
    eig = np.linalg.eigvalsh(I)
    if eig.min() <= 0:
        raise ConfigError(f"{name}: inertia must be positive definite, eigenvalues {eig}")
    if eig.max() > eig.sum() - eig.max() + 1e-12:  # triangle inequality of principal moments
        raise ConfigError(f"{name}: principal moments {eig} violate the triangle inequality")


def inertia_matrix(I6: Sequence[float]) -> np.ndarray:
    """3x3 inertia tensor [kg m^2] from [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]."""
    ixx, iyy, izz, ixy, ixz, iyz = (float(x) for x in I6)
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


@dataclass(frozen=True)
class RobotParams:
    """Table 2 of the paper. Arrays are per link (6 rows), SI units.

    Attributes
    ----------
    base_mass : float, kg.  base_inertia : (6,), kg m^2 about the base CM, base frame.
    mount : (3,), m, joint 1 position from the base CM in the base frame (b0).
    link_mass : (6,), kg.  link_inertia : (6, 6), kg m^2 about each link CM in its DH frame.
    link_com : (6, 3), m, CM of link i in standard-DH frame i (b_i).
    dh_d, dh_a : (6,), m.  dh_alpha, dh_theta_offset : (6,), rad.
    """

    name: str
    base_mass: float
    base_inertia: np.ndarray
    mount: np.ndarray
    link_mass: np.ndarray
    link_inertia: np.ndarray
    link_com: np.ndarray
    dh_d: np.ndarray
    dh_alpha: np.ndarray
    dh_a: np.ndarray
    dh_theta_offset: np.ndarray

    @property
    def total_mass(self) -> float:
        return float(self.base_mass + self.link_mass.sum())

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], prefix: str = "robot.") -> "RobotParams":
        base = _get(d, "base", prefix)
        links = _get(d, "links", prefix)
        dh = _get(d, "dh", prefix)
        p = cls(
            name=str(d.get("name", "ffsr6")),
            base_mass=_float(base, "mass", prefix + "base.", lo=0.0, lo_open=True),
            base_inertia=_array(base, "inertia", prefix + "base.", (6,)),
            mount=_array(base, "mount", prefix + "base.", (3,)),
            link_mass=_array(links, "mass", prefix + "links.", (6,), positive=True),
            link_inertia=_array(links, "inertia", prefix + "links.", (6, 6)),
            link_com=_array(links, "com", prefix + "links.", (6, 3)),
            dh_d=_array(dh, "d", prefix + "dh.", (6,)),
            dh_alpha=_array(dh, "alpha", prefix + "dh.", (6,)),
            dh_a=_array(dh, "a", prefix + "dh.", (6,)),
            dh_theta_offset=_array(dh, "theta_offset", prefix + "dh.", (6,)),
        )
        _check_inertia(prefix + "base.inertia", p.base_inertia)
        for i in range(6):
            _check_inertia(f"{prefix}links.inertia[{i}]", p.link_inertia[i])
        return p

    def scaled(self, mass_scale: float, inertia_scale: float) -> "RobotParams":
        """The same robot with every mass and inertia scaled (the paper's parameter uncertainty)."""
        from dataclasses import replace

        return replace(self, base_mass=self.base_mass * mass_scale,
                       base_inertia=self.base_inertia * inertia_scale,
                       link_mass=self.link_mass * mass_scale,
                       link_inertia=self.link_inertia * inertia_scale)


@dataclass(frozen=True)
class SimSettings:
    """Plant integration and perturbations.

    dt : control period [s] (zero-order hold of the torque).  substeps : RK4 steps per period.
    torque_limit : |u| saturation [N m].  mass_scale, inertia_scale : plant = nominal x scale.
    disturbance : add Delta_m(t) = amplitude (sin 20t + cos 10t - exp(-0.1 t)) [N m] on every joint.
    """

    dt: float = 0.01
    substeps: int = 10
    torque_limit: float = 5.0
    mass_scale: float = 1.0
    inertia_scale: float = 1.0
    disturbance: bool = False
    disturbance_amplitude: float = 0.01

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], prefix: str = "sim.") -> "SimSettings":
        mm = _get(d, "mismatch", prefix)
        dist = _get(d, "disturbance", prefix)
        return cls(
            dt=_float(d, "dt", prefix, lo=0.0, lo_open=True),
            substeps=_int(d, "substeps", prefix, lo=1),
            torque_limit=_float(d, "torque_limit", prefix, lo=0.0, lo_open=True),
            mass_scale=_float(mm, "mass_scale", prefix + "mismatch.", lo=0.0, lo_open=True),
            inertia_scale=_float(mm, "inertia_scale", prefix + "mismatch.", lo=0.0, lo_open=True),
            disturbance=_bool(dist, "enabled", prefix + "disturbance."),
            disturbance_amplitude=_float(dist, "amplitude", prefix + "disturbance.", lo=0.0),
        )


@dataclass(frozen=True)
class ExcitationSettings:
    """Random-motion data generation (paper section 4).

    num_trajectories, steps : runs and control steps per run.
    dtheta_max : (6,) bound of the uniformly drawn desired joint rates [rad/s].
    redraw_interval : time between new draws of the desired rates [s].
    time_constant : closed-loop time constant of the velocity loop [s]; the gain is the nominal
        free-floating joint-space inertia divided by it, so every joint gets the same bandwidth.
    theta0 : (6,) initial joint angles [rad].  theta_range : (6,) half-width of the box around theta0
        that a desired rate may not push a joint out of [rad].
    batch : trajectories integrated together in one process; workers : processes (0 = all cores).
    """

    num_trajectories: int
    steps: int
    dtheta_max: np.ndarray
    redraw_interval: float
    time_constant: float
    theta0: np.ndarray
    theta_range: np.ndarray
    batch: int
    workers: int

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], dt: float, prefix: str = "sim.") -> "ExcitationSettings":
        ex = _get(d, "excitation", prefix)
        p = prefix + "excitation."
        s = cls(
            num_trajectories=_int(d, "num_trajectories", prefix, lo=1),
            steps=_int(d, "steps", prefix, lo=2),
            dtheta_max=_array(ex, "dtheta_max", p, (6,), nonneg=True),
            redraw_interval=_float(ex, "redraw_interval", p, lo=0.0, lo_open=True),
            time_constant=_float(ex, "time_constant", p, lo=0.0, lo_open=True),
            theta0=_array(ex, "theta0", p, (6,)),
            theta_range=_array(ex, "theta_range", p, (6,), positive=True),
            batch=_int(ex, "batch", p, lo=1),
            workers=_int(ex, "workers", p, lo=0),
        )
        if s.time_constant < 2 * dt:
            raise ConfigError(f"{p}time_constant: must be >= 2 sim.dt ({2 * dt}) for a stable "
                              f"velocity loop at the zero-order hold, got {s.time_constant}")
        return s


@dataclass(frozen=True)
class DatasetSettings:
    """Split by whole trajectories: fractions of trajectories for validation and test [-]."""

    val_fraction: float = 0.15
    test_fraction: float = 0.15

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], prefix: str = "dataset.") -> "DatasetSettings":
        s = cls(val_fraction=_float(d, "val_fraction", prefix, lo=0.0, hi=1.0),
                test_fraction=_float(d, "test_fraction", prefix, lo=0.0, hi=1.0))
        if s.val_fraction + s.test_fraction >= 1.0:
            raise ConfigError(f"{prefix}val_fraction + test_fraction: must be < 1, got "
                              f"{s.val_fraction + s.test_fraction}")
        return s


@dataclass(frozen=True)
class RecordSettings:
    """Rerun recording: which trajectories to record and every how many control steps [-]."""

    enabled: bool = True
    trajectories: tuple[int, ...] = field(default=(0,))
    every: int = 5

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], prefix: str = "record.") -> "RecordSettings":
        raw = _get(d, "trajectories", prefix)
        try:
            trajs = tuple(int(t) for t in raw)
        except (TypeError, ValueError):
            raise ConfigError(f"{prefix}trajectories: expected a list of integers, got {raw!r}") from None
        if any(t < 0 for t in trajs):
            raise ConfigError(f"{prefix}trajectories: must be >= 0, got {list(trajs)}")
        return cls(enabled=_bool(d, "enabled", prefix), trajectories=trajs,
                   every=_int(d, "every", prefix, lo=1))


@dataclass(frozen=True)
class TrainSettings:
    """Optimisation budget shared by DEN and DKN training.

    max_epochs, patience (early stopping on val/loss), batch_size : [-].  lr : Adam learning rate [-].
    weight_decay : decoupled weight decay (AdamW) [-]; 0 = plain Adam, as the paper.
    min_delta : smallest relative val improvement that resets patience [-].
    threads : torch threads; 0 = the cores divided among the jobs running at once.
    """

    max_epochs: int
    patience: int
    batch_size: int
    lr: float
    min_delta: float
    threads: int
    weight_decay: float = 0.0

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], prefix: str) -> "TrainSettings":
        return cls(max_epochs=_int(d, "max_epochs", prefix, lo=1), patience=_int(d, "patience", prefix, lo=1),
                   batch_size=_int(d, "batch_size", prefix, lo=1),
                   lr=_float(d, "lr", prefix, lo=0.0, lo_open=True),
                   min_delta=_float(d, "min_delta", prefix, lo=0.0),
                   threads=_int(d, "threads", prefix, lo=0),
                   weight_decay=_float(d, "weight_decay", prefix, lo=0.0))


@dataclass(frozen=True)
class DENSettings:
    """Deep estimation network (eq. 15): [Q (4), theta (6)] -> Psi (3 x 6) [m/rad].

    hidden_layers : l, ELU layers of ``width`` neurons.  train : optimisation budget.
    """

    hidden_layers: int
    width: int
    train: TrainSettings

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], prefix: str = "den.") -> "DENSettings":
        return cls(hidden_layers=_int(d, "hidden_layers", prefix, lo=1), width=_int(d, "width", prefix, lo=1),
                   train=TrainSettings.from_dict(d, prefix))


@dataclass(frozen=True)
class DKNSettings:
    """Deep Koopman network (eqs. 17-19): z = [x; Phi(x)] of dimension d, z+ = A z + B u, x = C z.

    d : lifted dimension (> 12, the state size).  blocks, width : residual blocks of the encoder.
    horizon : S, prediction steps in the loss.  alpha1, alpha2 : weights of the lifted-space and
    state-space terms of eq. 19.  eval_steps : prediction length of the test metric (Table 4: 10).
    """

    d: int
    blocks: int
    width: int
    horizon: int
    alpha1: float
    alpha2: float
    eval_steps: int
    train: TrainSettings

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], prefix: str = "dkn.") -> "DKNSettings":
        s = cls(d=_int(d, "d", prefix, lo=1), blocks=_int(d, "blocks", prefix, lo=1),
                width=_int(d, "width", prefix, lo=1), horizon=_int(d, "horizon", prefix, lo=1),
                alpha1=_float(d, "alpha1", prefix, lo=0.0), alpha2=_float(d, "alpha2", prefix, lo=0.0),
                eval_steps=_int(d, "eval_steps", prefix, lo=1), train=TrainSettings.from_dict(d, prefix))
        if s.d <= 12:
            raise ConfigError(f"{prefix}d: the lifted dimension must exceed the state size 12, got {s.d}")
        return s
