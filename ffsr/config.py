"""One config schema: nested frozen dataclasses shaped exactly like the yaml groups in ``conf/``.

Every field says its unit and its allowed range or shape in its metadata (:func:`param`); the checks
run in ``__post_init__``, so ``PlantSettings(dt=-1, ...)`` fails as surely as ``sim.dt=-1`` on the
command line. :func:`load` builds a settings tree from a plain mapping (a resolved Hydra node): it
names a missing or unknown key, and nested groups are built from nested mappings. Every error is a
:class:`ConfigError` whose message starts with the full key (``sim.mismatch.mass_scale: ...``) and
states the allowed range. Defaults live only in ``conf/``: no field here has one.

Cross-field checks of one group go in :meth:`Settings.validate`.
"""
from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import math
import typing
from dataclasses import dataclass, field
from typing import Any, ClassVar, Mapping

import numpy as np

from ffsr.robot import inertia_problem


class ConfigError(ValueError):
    """A configuration value is missing, malformed or out of range. The message names the key."""


def param(unit: str = "-", *, lo: float | None = None, hi: float | None = None, lo_open: bool = False,
          hi_open: bool = False, shape: tuple[int, ...] | None = None,
          choices: tuple[str, ...] | None = None, doc: str = "", flat: bool = False) -> Any:
    """A settings field: its unit, allowed range [lo, hi] (open ends with lo_open / hi_open), array
    shape or string choices, and a one-line meaning. No default: defaults live in conf/.

    ``flat=True`` on a field that is itself a settings group means its keys sit in the parent's node
    (``controller.lam``, not ``controller.fractional.lam``): a sub-group that one constructor receives
    whole, while the user's keys stay where they were."""
    return field(metadata={"unit": unit, "lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open,
                           "shape": shape, "choices": choices, "doc": doc, "flat": flat})


def allowed_range(meta: Mapping[str, Any]) -> str:
    """Human form of a field's range, e.g. ``(0, inf)`` or ``[1, 10]``."""
    lo = "-inf" if meta["lo"] is None else f"{meta['lo']:g}"
    hi = "inf" if meta["hi"] is None else f"{meta['hi']:g}"
    left = "(" if meta["lo"] is None or meta["lo_open"] else "["
    right = ")" if meta["hi"] is None or meta["hi_open"] else "]"
    return f"{left}{lo}, {hi}{right}"


def _in_range(x: np.ndarray, meta: Mapping[str, Any]) -> bool:
    lo, hi = meta["lo"], meta["hi"]
    ok = np.ones(np.shape(x), bool)
    if lo is not None:
        ok &= (x > lo) if meta["lo_open"] else (x >= lo)
    if hi is not None:
        ok &= (x < hi) if meta["hi_open"] else (x <= hi)
    return bool(np.all(ok))


def _unit(meta: Mapping[str, Any]) -> str:
    return "" if meta["unit"] == "-" else f" [{meta['unit']}]"


def _check_range(key: str, x, meta: Mapping[str, Any]) -> None:
    if not _in_range(np.asarray(x, float), meta):
        raise ConfigError(f"{key}: must lie in {allowed_range(meta)}{_unit(meta)}, got {_show(x)}")


def _show(x) -> str:
    if isinstance(x, np.ndarray):
        return np.array2string(x, separator=", ", threshold=20)
    return repr(x)


def _to_float(key: str, raw, meta) -> float:
    if isinstance(raw, bool):
        raise ConfigError(f"{key}: expected a number in {allowed_range(meta)}{_unit(meta)}, got {raw!r}")
    try:
        x = float(raw)
    except (TypeError, ValueError):
        raise ConfigError(f"{key}: expected a number in {allowed_range(meta)}{_unit(meta)}, got {raw!r}") from None
    if not math.isfinite(x):
        raise ConfigError(f"{key}: must be finite, in {allowed_range(meta)}{_unit(meta)}, got {raw!r}")
    _check_range(key, x, meta)
    return x


def _to_int(key: str, raw, meta) -> int:
    if isinstance(raw, float) and raw.is_integer():
        raw = int(raw)
    if isinstance(raw, bool) or not isinstance(raw, (int, np.integer)):
        raise ConfigError(f"{key}: expected an integer in {allowed_range(meta)}, got {raw!r}")
    x = int(raw)
    _check_range(key, x, meta)
    return x


def _to_array(key: str, raw, meta) -> np.ndarray:
    shape = meta["shape"]
    try:
        a = np.array(raw, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{key}: expected numbers of shape {shape}, got {raw!r}") from None
    if shape is not None and a.shape != tuple(shape):
        raise ConfigError(f"{key}: expected shape {tuple(shape)}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"{key}: must be finite, got {_show(a)}")
    _check_range(key, a, meta)
    a.setflags(write=False)
    return a


def _to_int_tuple(key: str, raw, meta) -> tuple[int, ...]:
    if isinstance(raw, (str, bytes, Mapping)) or not hasattr(raw, "__iter__"):
        raise ConfigError(f"{key}: expected a list of integers in {allowed_range(meta)}, got {raw!r}")
    return tuple(_to_int(f"{key}[{i}]", v, meta) for i, v in enumerate(raw))


def _to_str_tuple(key: str, raw, meta) -> tuple[str, ...]:
    if isinstance(raw, (str, bytes, Mapping)) or not hasattr(raw, "__iter__"):
        raise ConfigError(f"{key}: expected a list of names from {', '.join(meta['choices'] or ())}, got {raw!r}")
    return tuple(_to_str(f"{key}[{i}]", v, meta) for i, v in enumerate(raw))


def _to_float_map(key: str, raw, meta) -> dict[int, float]:
    if not isinstance(raw, Mapping):
        raise ConfigError(f"{key}: expected a mapping of integer keys to numbers, got {raw!r}")
    out = {}
    for k, v in raw.items():
        try:
            ik = int(k)
        except (TypeError, ValueError):
            raise ConfigError(f"{key}: keys must be integers, got {k!r}") from None
        out[ik] = _to_float(f"{key}.{k}", v, meta)
    return out


def _to_str(key: str, raw, meta) -> str:
    if not isinstance(raw, str):
        raise ConfigError(f"{key}: expected a string, got {raw!r}")
    if meta["choices"] is not None and raw not in meta["choices"]:
        raise ConfigError(f"{key}: must be one of {', '.join(meta['choices'])}, got {raw!r}")
    return raw


def _to_bool(key: str, raw, meta) -> bool:
    if not isinstance(raw, (bool, np.bool_)):
        raise ConfigError(f"{key}: expected true or false, got {raw!r}")
    return bool(raw)


_COERCE = {float: _to_float, int: _to_int, bool: _to_bool, str: _to_str, np.ndarray: _to_array,
           tuple[int, ...]: _to_int_tuple, tuple[str, ...]: _to_str_tuple, dict[int, float]: _to_float_map}


_PATH: contextvars.ContextVar[str | None] = contextvars.ContextVar("settings_path", default=None)


@contextlib.contextmanager
def _at(path: str | None):
    token = _PATH.set(path)
    try:
        yield
    finally:
        _PATH.reset(token)


@dataclass(frozen=True)
class Settings:
    """Base of every settings group. ``KEY`` is the group's dotted path in the composed config; a group
    class nested at more than one place gets its actual path from its parent (``path``)."""

    KEY: ClassVar[str] = ""
    SHARES_NODE: ClassVar[bool] = False   # the node also holds another group's keys (the root, ``sim``)

    @property
    def path(self) -> str:
        return self.__dict__.get("_path", self.KEY)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_path", _PATH.get() or self.KEY)
        hints = _hints(type(self))
        for f in dataclasses.fields(self):
            key = _join(self.path, f.name)
            typ, raw = hints[f.name], getattr(self, f.name)
            if isinstance(typ, type) and issubclass(typ, Settings):
                if isinstance(raw, Mapping):
                    raw = load(typ, raw, key)
                elif not isinstance(raw, typ):
                    raise ConfigError(f"{key}: expected a group of keys {sorted(field_names(typ))}, got {raw!r}")
                object.__setattr__(self, f.name, raw)
                continue
            object.__setattr__(self, f.name, _COERCE[typ](key, raw, f.metadata))
        self.validate()

    def validate(self) -> None:
        """Cross-field checks of this group; raise ConfigError naming the key."""

    def key(self, name: str) -> str:
        """Full dotted key of field ``name``."""
        return _join(self.path, name)

    def replace(self: SettingsT, **changes: Any) -> SettingsT:
        """A copy with fields changed, validated again; nested fields by dotted names passed as a mapping,
        e.g. ``plant.replace(substeps=64, **{"mismatch.mass_scale": 1.2})``."""
        own = field_names(type(self))
        flat = _flat_owner(type(self))
        direct = {k: v for k, v in changes.items() if "." not in k and k in own}
        nested: dict[str, dict] = {}
        for k, v in changes.items():
            if "." in k:
                head, rest = k.split(".", 1)
                nested.setdefault(head, {})[rest] = v
            elif k not in own:
                if k not in flat:
                    raise TypeError(f"{type(self).__name__} has no field {k!r}")
                nested.setdefault(flat[k], {})[k] = v
        for head, sub in nested.items():
            direct[head] = getattr(self, head).replace(**sub)
        with _at(self.path):
            return dataclasses.replace(self, **direct)

    def to_dict(self) -> dict:
        """Plain nested dict (lists for arrays), the inverse of :func:`load`."""
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.metadata.get("flat"):
                out |= v.to_dict()
                continue
            out[f.name] = (v.to_dict() if isinstance(v, Settings) else v.tolist() if isinstance(v, np.ndarray)
                           else list(v) if isinstance(v, tuple) else v)
        return out


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


_HINTS: dict[type, dict[str, Any]] = {}


def _hints(cls: type) -> dict[str, Any]:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def field_names(cls: type[Settings]) -> set[str]:
    return {f.name for f in dataclasses.fields(cls)}


def _flat_fields(cls: type[Settings]) -> list[dataclasses.Field]:
    return [f for f in dataclasses.fields(cls) if f.metadata.get("flat")]


def node_keys(cls: type[Settings]) -> set[str]:
    """The keys of ``cls``'s node: its own fields, with each flat sub-group replaced by that group's keys."""
    hints = _hints(cls)
    keys = field_names(cls) - {f.name for f in _flat_fields(cls)}
    for f in _flat_fields(cls):
        keys |= node_keys(hints[f.name])
    return keys


def _flat_owner(cls: type[Settings]) -> dict[str, str]:
    """key -> the flat sub-group field of ``cls`` that owns it."""
    hints = _hints(cls)
    return {k: f.name for f in _flat_fields(cls) for k in node_keys(hints[f.name])}


SettingsT = typing.TypeVar("SettingsT", bound=Settings)


def load(cls: type[SettingsT], raw: Mapping[str, Any] | None, path: str | None = None) -> SettingsT:
    """Settings ``cls`` from a plain mapping at dotted ``path`` (default ``cls.KEY``); every field
    required. Unknown keys are refused too, unless the group shares its node with another group
    (``SHARES_NODE``: the root, ``sim``)."""
    path = cls.KEY if path is None else path
    if not isinstance(raw, Mapping):
        raise ConfigError(f"{path or 'config'}: expected a group of keys, got {raw!r}")
    hints = _hints(cls)
    flat = {f.name for f in _flat_fields(cls)}
    names = field_names(cls) - flat
    missing = sorted(names - set(raw))
    if missing:
        raise ConfigError(f"{_join(path, missing[0])}: missing")
    allowed = node_keys(cls)
    unknown = sorted(set(raw) - allowed)
    if unknown and not cls.SHARES_NODE:
        raise ConfigError(f"{_join(path, str(unknown[0]))}: unknown key (allowed: {', '.join(sorted(allowed))})")
    values = {n: raw[n] for n in names}
    for n in flat:   # built from the same node, on its own keys
        values[n] = load(hints[n], {k: raw[k] for k in node_keys(hints[n]) if k in raw}, path)
    with _at(path):
        return cls(**values)


# ----------------------------------------------------------------------------------------------
# stage keys (conf/stage.yaml)
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class StageSettings(Settings):
    """Keys every stage takes (the config root)."""

    SHARES_NODE: ClassVar[bool] = True
    out_dir: str = param(doc="every input is read from and every output written under this folder")
    seed: int = param(lo=0, doc="seed of every random draw of the stage")


@dataclass(frozen=True)
class TrainModeSettings(Settings):
    SHARES_NODE: ClassVar[bool] = True
    mode: str = param(choices=("train", "evaluate"),
                      doc="train, or recompute the test metrics from model.ckpt and write nothing")


@dataclass(frozen=True)
class BenchmarkSettings(Settings):
    SHARES_NODE: ClassVar[bool] = True
    what: str = param(choices=("sim", "learn", "train", "control"), doc="which benchmark")
    seconds: float = param("s", lo=0, lo_open=True, doc="simulated time per measurement")
    batches: tuple[int, ...] = param(lo=1, doc="batch sizes to time")
    epochs: int = param(lo=1, doc="training epochs per data-loading variant")
    steps: int = param(lo=1, doc="control steps per controller (control)")
    models: tuple[str, ...] = param(doc="lifted models timed per call (learn) and run by both MPCs beside "
                                        "controller.model (control), from out_dir")

    def validate(self) -> None:
        if not self.batches:
            raise ConfigError(f"{self.key('batches')}: need at least one batch size >= 1")


# ----------------------------------------------------------------------------------------------
# robot (conf/robot/ffsr6.yaml): Table 2
# ----------------------------------------------------------------------------------------------

def _check_inertia(key: str, I6: np.ndarray) -> None:
    problem = inertia_problem(I6)
    if problem:
        raise ConfigError(f"{key}: {problem}")


@dataclass(frozen=True)
class BaseParams(Settings):
    KEY: ClassVar[str] = "robot.base"
    mass: float = param("kg", lo=0, lo_open=True)
    inertia: np.ndarray = param("kg m^2", shape=(6,), doc="[Ixx, Iyy, Izz, Ixy, Ixz, Iyz] about the CM, base frame")
    mount: np.ndarray = param("m", shape=(3,), doc="b0: joint 1 position from the base CM, base frame")

    def validate(self) -> None:
        _check_inertia(self.key("inertia"), self.inertia)


@dataclass(frozen=True)
class LinkParams(Settings):
    KEY: ClassVar[str] = "robot.links"
    mass: np.ndarray = param("kg", shape=(6,), lo=0, lo_open=True)
    inertia: np.ndarray = param("kg m^2", shape=(6, 6), doc="per link, about its CM in DH frame i")
    com: np.ndarray = param("m", shape=(6, 3), doc="b_i: CM of link i in standard-DH frame i")

    def validate(self) -> None:
        for i in range(6):
            _check_inertia(f"{self.key('inertia')}[{i}]", self.inertia[i])


@dataclass(frozen=True)
class DHParams(Settings):
    KEY: ClassVar[str] = "robot.dh"
    d: np.ndarray = param("m", shape=(6,))
    alpha: np.ndarray = param("rad", shape=(6,))
    a: np.ndarray = param("m", shape=(6,))
    theta_offset: np.ndarray = param("rad", shape=(6,))


@dataclass(frozen=True)
class RobotParams(Settings):
    """Table 2 of the paper, SI units (docs/robot.md). Its physics (masses, scalings, reach) is ffsr/robot.py."""

    KEY: ClassVar[str] = "robot"
    name: str = param()
    base: BaseParams = param()
    links: LinkParams = param()
    dh: DHParams = param()


# ----------------------------------------------------------------------------------------------
# plant (conf/plant/default.yaml, at package sim): what every closed loop needs
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class MismatchSettings(Settings):
    KEY: ClassVar[str] = "sim.mismatch"
    mass_scale: float = param(lo=0, lo_open=True, doc="plant masses = nominal x scale")
    inertia_scale: float = param(lo=0, lo_open=True, doc="plant inertias = nominal x scale")


@dataclass(frozen=True)
class DisturbanceSettings(Settings):
    KEY: ClassVar[str] = "sim.disturbance"
    enabled: bool = param(doc="add Delta_m(t) on every joint")
    amplitude: float = param("N m", lo=0, doc="Delta_m(t) = amplitude (sin 20t + cos 10t - exp(-0.1 t))")
    phase: float = param("s", lo=0, doc="time shift: the plant at time t feels Delta_m(t + phase)")


@dataclass(frozen=True)
class PlantSettings(Settings):
    """The ground-truth plant: integration, torque hold and limit, perturbations, start configuration."""

    KEY: ClassVar[str] = "sim"
    SHARES_NODE: ClassVar[bool] = True
    dt: float = param("s", lo=0, lo_open=True, doc="control period, zero-order hold of the torque")
    substeps: int = param(lo=1, doc="RK4 (Munthe-Kaas) steps per control period")
    torque_limit: float = param("N m", lo=0, lo_open=True, doc="|u| saturation per joint")
    theta0: np.ndarray = param("rad", shape=(6,), doc="initial joint angles (at rest, zero momentum)")
    mismatch: MismatchSettings = param()
    disturbance: DisturbanceSettings = param()


# ----------------------------------------------------------------------------------------------
# data generation (conf/sim/default.yaml, at package sim)
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ExcitationSettings(Settings):
    """The random-rate reference of paper section 4 and how its runs are spread over processes."""

    KEY: ClassVar[str] = "sim.excitation"
    dtheta_max: np.ndarray = param("rad/s", shape=(6,), lo=0, doc="desired joint rates ~ U(-max, max)")
    redraw_interval: float = param("s", lo=0, lo_open=True, doc="new desired rates every ..., half-cosine blended")
    theta_range: np.ndarray = param("rad", shape=(6,), lo=0, lo_open=True,
                                    doc="workspace box half-width around sim.theta0")
    batch: int = param(lo=1, doc="trajectories integrated together in one process")
    workers: int = param(lo=0, doc="processes; 0 = one per core")


@dataclass(frozen=True)
class VelocityLoopSettings(Settings):
    KEY: ClassVar[str] = "sim.velocity_loop"
    time_constant: float = param("s", lo=0, lo_open=True,
                                 doc="closed-loop time constant; gain = H*(theta) / time_constant")


@dataclass(frozen=True)
class DataGenSettings(Settings):
    KEY: ClassVar[str] = "sim"
    SHARES_NODE: ClassVar[bool] = True
    num_trajectories: int = param(lo=1, doc="random-motion runs")
    steps: int = param(lo=2, doc="control steps per run")
    excitation: ExcitationSettings = param()
    velocity_loop: VelocityLoopSettings = param()


# ----------------------------------------------------------------------------------------------
# dataset, recordings
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class DatasetSettings(Settings):
    """Split by whole trajectories (default), or by windows of ``window`` steps cut from them."""

    KEY: ClassVar[str] = "dataset"
    source: str = param(doc="trajectory parquet to split (data/TRAJECTORY_COLUMNS schema, e.g. a real robot's "
                            "logs); empty = out_dir/sim/trajectories.parquet")
    split: str = param(choices=("trajectory", "window"),
                       doc="unit shuffled into train/val/test: whole trajectories, or windows of them")
    window: int = param("steps", lo=2, doc="split=window: length of the windows cut from each trajectory")
    val_fraction: float = param(lo=0, hi=1, hi_open=True, doc="of the split units")
    test_fraction: float = param(lo=0, hi=1, hi_open=True, doc="of the split units")

    def validate(self) -> None:
        if self.val_fraction + self.test_fraction >= 1.0:
            raise ConfigError(f"dataset.val_fraction + dataset.test_fraction: must be < 1, got "
                              f"{self.val_fraction + self.test_fraction}")


@dataclass(frozen=True)
class RecordSettings(Settings):
    KEY: ClassVar[str] = "record"
    enabled: bool = param(doc="write rerun recordings")
    trajectories: tuple[int, ...] = param(lo=0, doc="which simulated trajectories get a recording")
    every: int = param(lo=1, doc="log the 3-D robot every ... control steps")


# ----------------------------------------------------------------------------------------------
# learning (conf/den/default.yaml, conf/dkn/default.yaml)
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class TrainSettings(Settings):
    """Optimisation budget shared by DEN and DKN training (flat in each group's yaml)."""

    max_epochs: int = param(lo=1)
    patience: int = param(lo=1, doc="epochs without val/loss improvement before stopping")
    batch_size: int = param(lo=1, doc="samples per step")
    lr: float = param(lo=0, lo_open=True, doc="Adam learning rate")
    min_delta: float = param(lo=0, doc="smallest relative val improvement that resets patience")
    threads: int = param(lo=0, doc="torch threads; 0 = the cores divided among the jobs running at once")
    weight_decay: float = param(lo=0, doc="AdamW decoupled weight decay; 0 = plain Adam, as the paper")


@dataclass(frozen=True)
class DENSettings(TrainSettings):
    """Deep estimation network (eq. 15): [Q (4), theta (6)] -> Psi (3 x 6) [m/rad]."""

    KEY: ClassVar[str] = "den"
    hidden_layers: int = param(lo=1, doc="l, ELU layers of `width` neurons")
    width: int = param(lo=1, doc="neurons per hidden layer")


@dataclass(frozen=True)
class DKNSettings(TrainSettings):
    """Deep Koopman network (eqs. 17-19): z = [x; Phi(x)] of dimension d, z+ = A z + B(z) u, x = C z
    (ffsr/learn/dkn.py); the paper's model with the defaults, other objectives and an input network beside."""

    KEY: ClassVar[str] = "dkn"
    d: int = param(lo=12, doc="lifted dimension; 12 = no lifting (no encoder)")
    blocks: int = param(lo=1, doc="residual blocks of the encoder")
    width: int = param(lo=1, doc="neurons per layer")
    activation: str = param(choices=("relu", "silu", "tanh"), doc="the encoder's activation (eq. 17: ReLU)")
    horizon: int = param(lo=1, doc="S, prediction steps in the loss")
    objective: str = param(choices=("paper", "state", "relative"),
                           doc="eq. 19 as printed, the predicted state only, or eq. 19 with a scale-free lifted term")
    discount: float = param(lo=0, hi=1, lo_open=True, doc="state objective: weight gamma^(i-1) of predicted step i")
    alpha1: float = param(lo=0, doc="weight of the lifted-space term of eq. 19")
    alpha2: float = param(lo=0, doc="weight of the state term of eq. 19")
    init: str = param(choices=("identity", "dmdc"), doc="x-block of A and B at the start: I and 0, or the DMDc fit")
    input: str = param(choices=("constant", "network"), doc="input matrix: the paper's constant B, or B + G(theta)")
    input_width: int = param(lo=1, doc="neurons per layer of G (input=network)")
    schedule: str = param(choices=("constant", "cosine"), doc="learning rate over the epochs")
    monitor: str = param(choices=("loss", "rmse"),
                         doc="early stopping and the kept checkpoint: the validation loss, or the validation "
                             "multi-step RMSE of x (Table 4's metric over the loss horizon)")
    tag: str = param(doc="the variant's name: models/dkn_d<d>_<tag> ('' = the paper's models/dkn_d<d>)")
    eval_steps: int = param(lo=1, doc="prediction length of the test metric (Table 4: 10)")

    @property
    def name(self) -> str:
        """The model's registry name and folder: dkn_d<d>, or dkn_d<d>_<tag> for a variant."""
        return f"dkn_d{self.d}_{self.tag}" if self.tag else f"dkn_d{self.d}"

    def validate(self) -> None:
        if self.tag and not self.tag.replace("-", "").isalnum():
            raise ConfigError(f"{self.key('tag')}: letters, digits and '-' only, got {self.tag!r}")
        if not self.tag and (self.objective != "paper" or self.input != "constant" or self.init != "identity"):
            raise ConfigError(f"{self.key('tag')}: a DKN other than the paper's needs a name, so that it does not "
                              f"replace models/dkn_d{self.d} (e.g. dkn.tag=multistep; conf/dkn/*.yaml set one)")
        if self.objective != "state" and self.d == 12:
            raise ConfigError(f"{self.key('objective')}: d = 12 has no lifted term; use dkn.objective=state")


@dataclass(frozen=True)
class PredictionSettings(Settings):
    """Every model's open-loop prediction error against the horizon (stage `prediction`)."""

    KEY: ClassVar[str] = "prediction"
    models: tuple[str, ...] = param(doc="lifted models (ffsr/learn/registry.py names, or plug-ins) to evaluate")
    horizons: tuple[int, ...] = param(lo=1, doc="prediction lengths of the table; the longest also gives the curve")
    split: str = param(choices=("test", "val"), doc="held-out trajectories to evaluate on")

    def validate(self) -> None:
        if not self.models:
            raise ConfigError(f"{self.key('models')}: need at least one model")
        if not self.horizons:
            raise ConfigError(f"{self.key('horizons')}: need at least one horizon")


# ----------------------------------------------------------------------------------------------
# tables (conf/tables/default.yaml)
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class PaperCaseTable(Settings):
    """A closed-loop table of the paper (Tables 5, 6), one value per paper column: TFO-MPC, DK-MPC, DK-FOSMC,
    Exp-CTFOSMC (a controller's ``paper_column`` in ffsr/control/registry.py indexes these)."""

    rmse: np.ndarray = param("m", shape=(4,), lo=0, lo_open=True)
    itse: np.ndarray = param(shape=(4,), lo=0, lo_open=True)
    isci: np.ndarray = param("N^2 m^2", shape=(4,), lo=0, lo_open=True)


@dataclass(frozen=True)
class TablesSettings(Settings):
    KEY: ClassVar[str] = "tables"
    den_layers: tuple[int, ...] = param(lo=1, doc="l of the DEN models to collect")
    dkn_dims: tuple[int, ...] = param(lo=13, doc="d of the DKN models to collect")
    paper_table3: dict[int, float] = param("m", lo=0, lo_open=True, doc="the paper's one-step RMSE of p_e")
    paper_table4: dict[int, float] = param(lo=0, lo_open=True, doc="the paper's ten-step RMSE of x")
    dkn_second: str = param(doc="Table 4's second column: the DKN variants dkn_d<d>_<tag> of this tag ('' = none)")
    flat_tolerance: float = param(lo=0, lo_open=True, doc="relative change below which the DKN curve is flat")
    cases: tuple[int, ...] = param(lo=1, doc="which control cases get a table (Table 5 = case 1, 6 = case 2)")
    paper_table5: PaperCaseTable = param(doc="case 1, the fixed point")
    paper_table6: PaperCaseTable = param(doc="case 2, the circle")

    def validate(self) -> None:
        for key, wanted, table in (("paper_table3", self.den_layers, self.paper_table3),
                                   ("paper_table4", self.dkn_dims, self.paper_table4)):
            missing = [k for k in wanted if k not in table]
            if missing:
                raise ConfigError(f"{self.key(key)}: no paper value for {missing}")
        unknown = [c for c in self.cases if c not in (1, 2)]
        if unknown:
            raise ConfigError(f"{self.key('cases')}: the paper has cases 1 and 2 (Tables 5, 6), got {unknown}")


# ----------------------------------------------------------------------------------------------
# control (conf/controller/, conf/case/): paper sections 4.3, 6.3, 6.4
# ----------------------------------------------------------------------------------------------

class _ControllerGroup(Settings):
    """A sub-group of the controller node: its keys sit flat in ``controller`` (the keys users script),
    and each constructor receives the sub-groups it reads, whole."""

    KEY: ClassVar[str] = "controller"
    SHARES_NODE: ClassVar[bool] = True


@dataclass(frozen=True)
class JointReferenceSettings(_ControllerGroup):
    """The reference layer of eqs. 22-23, shared by the four controllers."""

    kp: float = param("1/s", lo=0, lo_open=True, doc="k_p of eq. 22")


@dataclass(frozen=True)
class MPCSettings(_ControllerGroup):
    """The lifted-linear MPC of eqs. 26-28 and 30 (TFO-MPC and DK-MPC). Diagonal weights per component of
    x = [theta (6), dtheta (6)] or of u (6)."""

    horizon: int = param(lo=1, doc="N_p, prediction steps")
    Qz: np.ndarray = param(shape=(12,), lo=0, doc="diagonal of the stage weight Q_z (eq. 26)")
    terminal_scale: float = param(lo=0, doc="Q_N = terminal_scale Q_z (eq. 27)")
    R: np.ndarray = param(shape=(6,), lo=0, lo_open=True, doc="diagonal of the input weight R")
    qp_solver: str = param(choices=("osqp", "daqp"), doc="QP backend")
    osqp_eps: float = param(lo=0, hi=1e-3, lo_open=True, doc="OSQP absolute and relative tolerance")
    qp_max_iter: int = param(lo=1, doc="iteration limit of the QP backend")


@dataclass(frozen=True)
class FractionalSettings(_ControllerGroup):
    """The TFO variable's fractional term xi D^(alpha-1)[e]^lambda (eqs. 25, 31, 32), shared by TFO-MPC and
    the two sliding-mode laws ("all other hyperparameters identical")."""

    alpha: float = param(lo=0, lo_open=True, doc="order alpha of D^(alpha-1) in eq. 25")
    lam: float = param(lo=0, hi=1, lo_open=True, hi_open=True, doc="lambda of [e]^lambda in eq. 25")
    xi: np.ndarray = param(shape=(12,), lo=0, doc="diagonal of xi (eq. 25)")
    gl_memory: int = param("steps", lo=1, doc="L of eq. 9, samples of the fractional memory")


@dataclass(frozen=True)
class SlidingSettings(_ControllerGroup):
    """The reaching law s(k+1) = (I - K) s(k) of DK-FOSMC (eq. 31), shared by Exp-CTFOSMC (eq. 32)."""

    K: np.ndarray = param(shape=(12,), lo=0, doc="diagonal of K")


@dataclass(frozen=True)
class TFOMPCSettings(_ControllerGroup):
    """TFO-MPC's own: how the fractional term enters the QP over the horizon (docs/control.md)."""

    fractional_horizon: str = param(choices=("frozen", "fixed_point"),
                                    doc="fractional term over the horizon frozen at its known value, or "
                                        "re-evaluated on the previous plan's predicted errors")
    fixed_point_iterations: int = param(lo=1, doc="QP solves per step with fractional_horizon=fixed_point")


@dataclass(frozen=True)
class AdaptSettings(_ControllerGroup):
    """Online self-learning in the MPCs (``ffsr.learn.adaptive``, docs/adaptation.md): recursive least squares on
    the lifted model's [A, B] from the measured transitions and on a correction of the DEN's Psi from the measured
    EE motion, with their guards."""

    @property
    def model(self) -> bool:
        return self.adapt in ("rls", "rls_model", "rls_input")

    @property
    def jacobian(self) -> bool:
        return self.adapt in ("rls", "rls_jacobian")

    adapt: str = param(choices=("none", "rls", "rls_model", "rls_input", "rls_jacobian"),
                       doc="none: the trained models, fixed (the paper); rls: the lifted model's [A B] and the reference "
                           "layer's Jacobian adapted online; rls_model: [A B] only; rls_input: B only (A kept); "
                           "rls_jacobian: the Jacobian only")
    adapt_every: int = param(lo=1, doc="updates between publishing the adapted model to the QP (its maps rebuilt)")
    forgetting: float = param(lo=0, hi=1, lo_open=True, doc="RLS forgetting factor lambda")
    covariance_init: float = param(lo=0, lo_open=True, doc="P_0 = this x I: the prior's weight is its inverse")
    outlier_factor: float = param(lo=1, lo_open=True, doc="skip a transition whose error exceeds this x the running RMS")
    spectral_margin: float = param(lo=0, doc="publish only if rho(A) <= max(rho(A_0), 1) + this")


@dataclass(frozen=True)
class ExpCTFOSMCSettings(_ControllerGroup):
    """Exp-CTFOSMC's own (eqs. 32-33)."""

    Kv: np.ndarray = param(shape=(12,), lo=0, doc="diagonal of K_v (eq. 32)")
    exp_form: str = param(choices=("discrete", "literal"),
                          doc="eq. 32 with gains in continuous-time meaning, or read literally")
    exp_reference: str = param(choices=("jacobian", "den"),
                               doc="its eq. 22: the explicit nominal J_g, or the learned Jacobian model")


@dataclass(frozen=True)
class ControllerSettings(Settings):
    """Which controllers run, on which learned models, with which hyperparameters. The paper's "all other
    hyperparameters remaining identical to those in the proposed method" is kept by sub-groups that
    several constructors share (reference, mpc, fractional, sliding); a controller's own keys are its own
    sub-group. All keys are flat in ``controller`` (conf/controller/paper.yaml)."""

    KEY: ClassVar[str] = "controller"
    methods: tuple[str, ...] = param(doc="controllers to run: names of ffsr/control/registry.py or of a plug-in")
    model: str = param(doc="the lifted model of the learned-model controllers: dkn_d<d>, linear, or a "
                           "plug-in (ffsr/learn/registry.py)")
    jacobian: str = param(doc="the Jacobian model of the reference layer: den_l<l> (ffsr/learn/registry.py)")
    reference: JointReferenceSettings = param(flat=True)
    mpc: MPCSettings = param(flat=True)
    fractional: FractionalSettings = param(flat=True)
    sliding: SlidingSettings = param(flat=True)
    tfo_mpc: TFOMPCSettings = param(flat=True)
    exp_ctfosmc: ExpCTFOSMCSettings = param(flat=True)
    adaptation: AdaptSettings = param(flat=True)

    def validate(self) -> None:
        if not self.methods:
            raise ConfigError(f"{self.key('methods')}: need at least one controller")


@dataclass(frozen=True)
class CaseSettings(Settings):
    """A tracking case: a fixed EE target (case 1) or the moving point of eq. 35 (case 2),
    p_ref(t) = target + axis_a cos(omega t) + axis_b sin(omega t) [m], world frame."""

    KEY: ClassVar[str] = "case"
    id: int = param(lo=1, doc="case number, names out_dir/control/case{id}")
    reference: str = param(choices=("fixed", "circle"), doc="kind of EE reference")
    target: np.ndarray = param("m", shape=(3,), doc="the fixed point, or the centre of the circle")
    axis_a: np.ndarray = param("m", shape=(3,), doc="circle: offset multiplying cos(omega t)")
    axis_b: np.ndarray = param("m", shape=(3,), doc="circle: offset multiplying sin(omega t)")
    omega: float = param("rad/s", lo=0, doc="circle: angular rate")
    duration: float = param("s", lo=0, lo_open=True, doc="simulated time")
    theta0: np.ndarray = param("rad", shape=(6,), doc="initial joint angles, at rest")


# ----------------------------------------------------------------------------------------------
# Monte Carlo study (conf/mc/default.yaml): docs/monte_carlo.md
# ----------------------------------------------------------------------------------------------

def _check_intervals(s: Settings, *names: str) -> None:
    """Each field of ``names`` is a [low, high] range."""
    for name in names:
        lo, hi = getattr(s, name)
        if lo > hi:
            raise ConfigError(f"{s.key(name)}: expected [low, high] with low <= high, got [{lo:g}, {hi:g}]")


@dataclass(frozen=True)
class MCDrawSettings(Settings):
    """What each episode draws, uniformly, from its own generator [seed, episode]."""

    KEY: ClassVar[str] = "mc.draws"
    mass_spread: float = param(lo=0, hi=1, hi_open=True, doc="each body's mass x U(1 - s, 1 + s), independently")
    inertia_spread: float = param(lo=0, hi=1, hi_open=True, doc="each body's inertia x U(1 - s, 1 + s)")
    disturbance_amplitude: np.ndarray = param("N m", shape=(2,), lo=0, doc="range of Delta_m's amplitude")
    disturbance_phase: np.ndarray = param("s", shape=(2,), lo=0, doc="range of Delta_m's time shift")
    theta0_spread: np.ndarray = param("rad", shape=(6,), lo=0,
                                      doc="initial joint angles = sim.theta0 + U(-s, s), per joint")

    def validate(self) -> None:
        _check_intervals(self, "disturbance_amplitude", "disturbance_phase")


@dataclass(frozen=True)
class TargetSettings(Settings):
    """The EE references: fixed points (like case 1) and eq.-35-like circles (like case 2), placed at target
    configurations drawn in (or around) the data's box of joint angles."""

    KEY: ClassVar[str] = "mc.targets"
    fixed_fraction: float = param(lo=0, hi=1, doc="share of episodes with a fixed point (every 1/f-th, by index)")
    sigma_min: float = param("m/rad", lo=0, doc="smallest singular value of J_g allowed at a target configuration")
    distance: np.ndarray = param("m", shape=(2,), lo=0, doc="range of the reference's start distance from the EE")
    radius: np.ndarray = param("m", shape=(2,), lo=0, lo_open=True, doc="range of the circles' radius")
    omega: float = param("rad/s", lo=0, doc="the circles' angular rate (eq. 35: pi / 20)")
    max_tries: int = param(lo=1, doc="rejection-sampling attempts per target before the stage fails")

    def validate(self) -> None:
        _check_intervals(self, "distance", "radius")


@dataclass(frozen=True)
class MCTargetSettings(TargetSettings):
    box_fraction: float = param(lo=0, hi=1, lo_open=True,
                                doc="target configurations ~ sim.theta0 + U(-f, f) sim.excitation.theta_range")


@dataclass(frozen=True)
class MCAblationSettings(Settings):
    """Closed-loop model ablation: controllers run with other lifted models on the first ``episodes`` draws."""

    KEY: ClassVar[str] = "mc.ablation"
    episodes: int = param(lo=0, doc="episodes 0 .. n-1 also run the ablation variants (0 = none)")
    controllers: tuple[str, ...] = param(doc="controllers that run every ablation model (variant <controller>@<model>)")
    models: tuple[str, ...] = param(doc="lifted models (ffsr/learn/registry.py): dkn_d<d>, linear, or a plug-in")


@dataclass(frozen=True)
class MCSettings(Settings):
    KEY: ClassVar[str] = "mc"
    episodes: int = param(lo=1, doc="episodes; every controller of controller.methods runs each (paired design)")
    duration: float = param("s", lo=0, lo_open=True, doc="simulated time per episode")
    shard: int = param(lo=-1, doc="run only the episodes e with e % num_shards == shard; -1 = all, then merge")
    num_shards: int = param(lo=1, doc="shards the episodes are dealt into")
    workers: int = param(lo=0, doc="processes of this run; 0 = one per core for shard=-1, one for a single shard")
    batch: int = param(lo=1, doc="episodes whose plants step in lockstep as one batch; 1 = each variant alone "
                                 "(the reference path; the same rows)")
    success_tolerance: float = param("m", lo=0, lo_open=True, doc="success: mean EE error over the last window below")
    success_window: float = param("s", lo=0, lo_open=True, doc="the final window of success and final_error")
    confidence: float = param(lo=0, hi=1, lo_open=True, hi_open=True, doc="level of every interval")
    bootstrap_resamples: int = param(lo=100, doc="resamples of each bootstrap interval")
    record: bool = param(doc="rerun recordings of the reference controller's best, median and worst episode "
                             "(by RMSE), and of every controller on the median one")
    reference: str = param(doc="the controller every other variant is paired against (Wilcoxon tests)")
    draws: MCDrawSettings = param()
    targets: MCTargetSettings = param()
    ablation: MCAblationSettings = param()

    def validate(self) -> None:
        if self.shard >= self.num_shards:
            raise ConfigError(f"{self.key('shard')}: must lie in [-1, {self.num_shards - 1}] "
                              f"(mc.num_shards={self.num_shards}), got {self.shard}")
        if self.ablation.episodes > self.episodes:
            raise ConfigError(f"{self.key('ablation.episodes')}: must lie in [0, {self.episodes}] "
                              f"(mc.episodes), got {self.ablation.episodes}")
        if self.success_window > self.duration:
            raise ConfigError(f"{self.key('success_window')}: must lie in (0, {self.duration:g}] [s] "
                              f"(mc.duration), got {self.success_window:g}")


# ----------------------------------------------------------------------------------------------
# robustness map (conf/robustness/default.yaml) and the capture scenario (conf/capture/default.yaml):
# docs/robustness.md
# ----------------------------------------------------------------------------------------------

DISTANCES = ("inside", "edge", "beyond")
MAP_AXES = ("spread", "heavier", "disturbance", "distance")


@dataclass(frozen=True)
class MapCellSettings(Settings):
    """One point of the map: per-body uncertainty, a systematically heavier plant, the disturbance, the targets."""

    KEY: ClassVar[str] = "robustness.nominal"
    spread: float = param(lo=0, hi=1, hi_open=True, doc="each body's mass and inertia x U(1 - s, 1 + s)")
    heavier: float = param(lo=0, lo_open=True, doc="every body's mass and inertia x this, on top")
    disturbance: float = param(lo=0, doc="Delta_m's amplitude in units of robustness.disturbance_amplitude")
    distance: str = param(choices=DISTANCES, doc="where the target configurations lie against the data's box")


@dataclass(frozen=True)
class MapAxesSettings(Settings):
    """The values of each axis; a one-axis sweep varies one of them with the others at robustness.nominal."""

    KEY: ClassVar[str] = "robustness.axes"
    spread: np.ndarray = param(lo=0, hi=1, hi_open=True, doc="per-body uncertainty half-widths")
    heavier: np.ndarray = param(lo=0, lo_open=True, doc="heavier-plant factors")
    disturbance: np.ndarray = param(lo=0, doc="disturbance amplitudes, in units of robustness.disturbance_amplitude")
    distance: tuple[str, ...] = param(choices=DISTANCES, doc="target placements (robustness.bands)")

    def validate(self) -> None:
        for name in MAP_AXES:
            values = getattr(self, name)
            if len(values) == 0:
                raise ConfigError(f"{self.key(name)}: need at least one value (an empty axis has no cell)")
            if len(set(np.asarray(values).tolist())) != len(values):
                raise ConfigError(f"{self.key(name)}: values repeat, got {list(np.asarray(values).tolist())}")


@dataclass(frozen=True)
class MapBandSettings(Settings):
    """Target configurations by their largest joint offset from sim.theta0, in units of the data's half-range
    sim.excitation.theta_range: [low, high] per placement."""

    KEY: ClassVar[str] = "robustness.bands"
    inside: np.ndarray = param(shape=(2,), lo=0, doc="inside the data's box (0 = uniform in the box of the high end)")
    edge: np.ndarray = param(shape=(2,), lo=0, doc="at the data's edge")
    beyond: np.ndarray = param(shape=(2,), lo=0, doc="beyond it")

    def validate(self) -> None:
        _check_intervals(self, *DISTANCES)


@dataclass(frozen=True)
class HeatmapSettings(Settings):
    KEY: ClassVar[str] = "robustness.heatmap"
    axes: tuple[str, ...] = param(choices=MAP_AXES, doc="the two axes of the success heat map")
    episodes: int = param(lo=0, doc="episodes per heat-map cell (0 = no heat map)")

    def validate(self) -> None:
        if len(self.axes) != 2 or self.axes[0] == self.axes[1]:
            raise ConfigError(f"{self.key('axes')}: need two different axes of {', '.join(MAP_AXES)}, "
                              f"got {list(self.axes)}")


@dataclass(frozen=True)
class RobustnessSettings(Settings):
    KEY: ClassVar[str] = "robustness"
    episodes: int = param(lo=1, doc="episodes per cell of the one-axis sweeps; every controller runs each")
    duration: float = param("s", lo=0, lo_open=True, doc="simulated time per episode")
    disturbance_amplitude: float = param("N m", lo=0, doc="Delta_m's amplitude at disturbance = 1 (the paper's)")
    disturbance_phase: np.ndarray = param("s", shape=(2,), lo=0, doc="range of Delta_m's time shift")
    theta0_spread: np.ndarray = param("rad", shape=(6,), lo=0, doc="start = sim.theta0 + U(-s, s), per joint")
    success_tolerance: float = param("m", lo=0, lo_open=True, doc="success: mean EE error over the last window below")
    success_window: float = param("s", lo=0, lo_open=True, doc="the final window of success and final_error")
    success_level: float = param(lo=0, hi=1, doc="the success rate a controller 'holds' at (the sentences)")
    psi_every: int = param(lo=1, doc="the DEN's Psi against the plant's J_g every this many steps")
    confidence: float = param(lo=0, hi=1, lo_open=True, hi_open=True, doc="level of every interval")
    bootstrap_resamples: int = param(lo=100, doc="resamples of each bootstrap interval")
    batch: int = param(lo=1, doc="episodes whose plants step in lockstep as one batch")
    workers: int = param(lo=0, doc="processes of this run; 0 = one per core for shard=-1, one for a single shard")
    shard: int = param(lo=-1, doc="run only the units u with u % num_shards == shard; -1 = all, then merge")
    num_shards: int = param(lo=1, doc="shards the units (cell x episode) are dealt into")
    nominal: MapCellSettings = param()
    axes: MapAxesSettings = param()
    bands: MapBandSettings = param()
    heatmap: HeatmapSettings = param()
    targets: TargetSettings = param()

    def validate(self) -> None:
        if self.shard >= self.num_shards:
            raise ConfigError(f"{self.key('shard')}: must lie in [-1, {self.num_shards - 1}] "
                              f"(robustness.num_shards={self.num_shards}), got {self.shard}")
        if self.success_window > self.duration:
            raise ConfigError(f"{self.key('success_window')}: must lie in (0, {self.duration:g}] [s] "
                              f"(robustness.duration), got {self.success_window:g}")
        if self.heatmap.episodes > self.episodes:
            raise ConfigError(f"{self.key('heatmap.episodes')}: must lie in [0, {self.episodes}] "
                              f"(robustness.episodes), got {self.heatmap.episodes}")
        _check_intervals(self, "disturbance_phase")


@dataclass(frozen=True)
class CaptureSettings(Settings):
    """The satellite-capture scenario: the EE grasps a payload at rest (a solid sphere) at ``time``, then holds
    the grasp point; the controllers keep their nominal model."""

    KEY: ClassVar[str] = "capture"
    time: float = param("s", lo=0, lo_open=True, doc="when the EE grasps the payload")
    duration: float = param("s", lo=0, lo_open=True, doc="simulated time per episode")
    masses: np.ndarray = param("kg", lo=0, lo_open=True, doc="payload masses, one run of every controller each")
    radius: float = param("m", lo=0, lo_open=True, doc="the payload sphere's radius (its inertia 2/5 m r^2)")
    kind: str = param(choices=("fixed", "circle"), doc="the approach: a fixed point or a circle (moving at the grasp)")
    episodes: int = param(lo=1, doc="episodes (Monte Carlo draws of plant, start and path) per mass")
    recovery_band: float = param("m", lo=0, lo_open=True, doc="recovered: the error stays below this after the grasp")
    batch: int = param(lo=1, doc="episodes whose plants step in lockstep as one batch")
    workers: int = param(lo=0, doc="processes; 0 = one per core")
    confidence: float = param(lo=0, hi=1, lo_open=True, hi_open=True, doc="level of every interval")
    bootstrap_resamples: int = param(lo=100, doc="resamples of each bootstrap interval")
    record_episode: int = param(lo=-1, doc="the episode recorded for every controller and mass (-1 = none)")

    def validate(self) -> None:
        if self.time >= self.duration:
            raise ConfigError(f"{self.key('time')}: must lie in (0, {self.duration:g}) [s] (capture.duration: the "
                              f"grasp must happen inside the episode), got {self.time:g}")
        if len(self.masses) == 0:
            raise ConfigError(f"{self.key('masses')}: need at least one payload mass")
        if self.record_episode >= self.episodes:
            raise ConfigError(f"{self.key('record_episode')}: must lie in [-1, {self.episodes - 1}] "
                              f"(capture.episodes), got {self.record_episode}")


@dataclass(frozen=True)
class AdaptationStudySettings(Settings):
    """What online self-learning buys (stage adaptation, docs/adaptation.md): each controller of ``methods``
    fixed (controller.adapt=none) and adaptive (``adaptive``) on the same draws: the capture scenario at every
    mass of capture.masses, and map cells around robustness.nominal (heavier plants, a wider spread, the nominal
    plant itself)."""

    KEY: ClassVar[str] = "adaptation"
    methods: tuple[str, ...] = param(doc="the controllers compared fixed against adaptive")
    adaptive: str = param(choices=("rls", "rls_model", "rls_input", "rls_jacobian"), doc="the adaptive arm's controller.adapt")
    capture_episodes: int = param(lo=0, doc="capture episodes per payload mass (the capture stage's first draws)")
    map_episodes: int = param(lo=0, doc="episodes per map cell (the robustness stage's first draws of the cell)")
    heavier: np.ndarray = param(lo=0, lo_open=True, doc="map cells: robustness.nominal made this much heavier")
    spread: np.ndarray = param(lo=0, hi=1, hi_open=True, doc="map cells: robustness.nominal with this spread")
    nominal_plant: bool = param(doc="also the nominal plant itself (spread 0, heavier 1)")
    speedup_target: float = param(lo=0, hi=1, lo_open=True, hi_open=True,
                                  doc="the recovery speed-up the sentences test for (1 - adaptive / fixed)")
    nominal_tolerance: float = param(lo=0, lo_open=True, doc="adaptive RMSE within this of the fixed on the nominal plant")
    batch: int = param(lo=1, doc="units whose plants step in lockstep as one batch")
    workers: int = param(lo=0, doc="processes; 0 = one per core")
    confidence: float = param(lo=0, hi=1, lo_open=True, hi_open=True, doc="level of every interval")
    bootstrap_resamples: int = param(lo=100, doc="resamples of each bootstrap interval")
    record_episode: int = param(lo=-1, doc="the capture episode recorded at the largest mass, both arms (-1 = none)")

    def validate(self) -> None:
        if not self.methods:
            raise ConfigError(f"{self.key('methods')}: need at least one controller")
        if not self.capture_episodes and not self.map_episodes:
            raise ConfigError(f"{self.key('capture_episodes')}: no episodes at all (capture_episodes and "
                              "map_episodes are both 0)")
        if self.record_episode >= self.capture_episodes:
            raise ConfigError(f"{self.key('record_episode')}: must lie in [-1, {self.capture_episodes - 1}] "
                              f"(adaptation.capture_episodes), got {self.record_episode}")
