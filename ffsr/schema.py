"""The settings machinery on pydantic v2: frozen models that refuse unknown keys, and one error type.

pydantic checks the structure (missing and unknown keys, nested groups), the types and the scalar ranges
(``gt``/``ge``/``lt``/``le`` of :func:`param`); :func:`array` fields are checked for shape, finiteness and range
by their own validator. Every failure becomes one :class:`ConfigError` whose message starts with the full
dotted key and states what is allowed: ``sim.dt: must lie in (0, inf) [s], got 0.0``.

A model's ``KEY`` is its dotted path in the composed config; a model used at several places (a per-case
table, the targets of two studies) learns its actual path from :func:`load`, which also runs every model's
cross-field :meth:`Settings.check` once the whole tree is built (so a check can name any key). A ``flat``
sub-group (``param(flat=True)``) keeps its keys in its parent's node: ``controller.lam``, not
``controller.fractional.lam``.
"""
from __future__ import annotations

import contextvars
import math
import typing
from typing import Annotated, Any, ClassVar, Literal, Mapping

import numpy as np
from pydantic import (
    AllowInfNan,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainSerializer,
    PrivateAttr,
    StrictBool,
    ValidationError,
    WithJsonSchema,
    model_validator,
)
from pydantic.fields import FieldInfo
from pydantic_core import PydanticCustomError


class ConfigError(ValueError):
    """A configuration value is missing, malformed or out of range. The message names the key."""


_VALIDATING: contextvars.ContextVar[bool] = contextvars.ContextVar("validating", default=False)


def _number(kind: str):
    """Refuse booleans (pydantic would take True for 1) and, for a float, non-finite values before its range."""
    def check(v):
        if isinstance(v, (bool, np.bool_)):
            raise PydanticCustomError(kind, "a boolean is not a number")
        v = v.item() if isinstance(v, np.generic) else v
        if kind == "float_type" and isinstance(v, (int, float)) and not math.isfinite(v):
            raise PydanticCustomError("finite_number", "not finite")
        return v
    return BeforeValidator(check)


Int = Annotated[int, _number("int_type")]
Real = Annotated[float, _number("float_type"), AllowInfNan(False)]
Bool = StrictBool


def ints(ge: int) -> type:
    """A list of integers, each at least ``ge``."""
    return tuple[Annotated[Int, Field(ge=ge)], ...]


def _as_array(v):
    try:
        a = np.array(v, dtype=float)
    except (TypeError, ValueError):
        raise PydanticCustomError("array_type", "not numbers") from None
    if not np.all(np.isfinite(a)):
        raise PydanticCustomError("array_finite", "not finite")
    return a


Array = Annotated[np.ndarray, BeforeValidator(_as_array), PlainSerializer(lambda a: a.tolist()),
                  WithJsonSchema({"type": "array", "items": {"type": "number"}})]
"""A float array; its shape and range are checked against its field's :func:`array` declaration."""


def search(low: float, high: float, log: bool = False) -> dict:
    """A gain's search range for the tuning stage (``ffsr.tuning.space``): a scalar field's value in [low, high]
    (an integer field's integers), an array field's scale factor on its configured value; ``log``: sampled
    uniformly in log."""
    return {"low": low, "high": high, "log": log}


def param(unit: str = "-", *, gt: float | None = None, ge: float | None = None, lt: float | None = None,
          le: float | None = None, doc: str = "", flat: bool = False, tune: dict | None = None) -> Any:
    """A scalar, string, list or sub-group field: its unit, range and one-line meaning. No default: defaults
    live in conf/. ``flat=True`` on a sub-group: its keys sit in the parent's node. ``tune``: its search range
    (:func:`search`) where it is a gain the tuning stage may change."""
    extra = {"unit": unit} | ({"flat": True} if flat else {}) | ({"search": tune} if tune else {})
    return Field(gt=gt, ge=ge, lt=lt, le=le, description=doc or None, json_schema_extra=extra)


def array(unit: str = "-", *, shape: tuple[int, ...] | None = None, gt: float | None = None, ge: float | None = None,
          lt: float | None = None, le: float | None = None, doc: str = "", tune: dict | None = None) -> Any:
    """An :data:`Array` field: its unit, shape (None: any length) and element range; ``tune``: the search range of
    its scale factor (:func:`search`)."""
    bounds = {k: v for k, v in (("gt", gt), ("ge", ge), ("lt", lt), ("le", le)) if v is not None}
    extra = ({"unit": unit, "bounds": bounds} | ({"shape": list(shape)} if shape is not None else {})
             | ({"search": tune} if tune else {}))
    return Field(description=doc or None, json_schema_extra=extra)


# -- ranges as text -----------------------------------------------------------------------------------

def _bounds_of(metadata) -> dict:
    out = {}
    for m in metadata:
        if isinstance(m, FieldInfo):
            out |= _bounds_of(m.metadata)
        for k in ("gt", "ge", "lt", "le"):
            if getattr(m, k, None) is not None:
                out[k] = getattr(m, k)
    return out


def allowed_range(bounds: Mapping[str, float]) -> str:
    """``(0, inf)``, ``[1, 10]``, ... from pydantic-style bounds."""
    lo = bounds.get("gt", bounds.get("ge"))
    hi = bounds.get("lt", bounds.get("le"))
    left = "(" if lo is None or "gt" in bounds else "["
    right = ")" if hi is None or "lt" in bounds else "]"
    return f"{left}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}{right}"


def unit_text(unit: str) -> str:
    return "" if unit in ("-", "") else f" [{unit}]"


def _in(a: np.ndarray, b: Mapping[str, float]) -> bool:
    ok = np.ones(a.shape, bool)
    for k, op in (("gt", np.greater), ("ge", np.greater_equal), ("lt", np.less), ("le", np.less_equal)):
        if k in b:
            ok &= op(a, b[k])
    return bool(ok.all())


def show(x) -> str:
    if isinstance(x, np.ndarray):
        return np.array2string(x, separator=", ", threshold=20)
    return repr(x)


def join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


# -- the base model ----------------------------------------------------------------------------------

class Settings(BaseModel):
    """Base of every settings group (module docstring)."""

    model_config = ConfigDict(frozen=True, extra="forbid", arbitrary_types_allowed=True)
    KEY: ClassVar[str] = ""
    SHARES_NODE: ClassVar[bool] = False   # the node also holds another group's keys (the root, ``sim``)
    _path: str = PrivateAttr(default="")

    def __init__(self, **data: Any) -> None:
        """Built in Python (a library user): the command line's checks and messages, at the class's KEY. pydantic
        also calls this for the groups nested in one being validated: those :func:`load` finishes."""
        if _VALIDATING.get():
            super().__init__(**data)
            return
        token = _VALIDATING.set(True)
        try:
            super().__init__(**data)
        except ValidationError as e:
            raise ConfigError(error_line(type(self), self.KEY, e)) from None
        finally:
            _VALIDATING.reset(token)
        _finish(self, self.KEY)

    @model_validator(mode="before")
    @classmethod
    def _nest_flat(cls, raw: Any) -> Any:
        """A flat sub-group's keys, from the parent's node into their own mapping."""
        flat = flat_fields(cls)
        if not flat or not isinstance(raw, Mapping):
            return raw
        raw = dict(raw)
        for name in flat:
            keys = node_keys(sub_model(cls, name))
            raw[name] = {k: raw.pop(k) for k in list(raw) if k in keys}
        return raw

    @model_validator(mode="after")
    def _arrays(self) -> "Settings":
        """Shape and range of every array field, as declared by :func:`array`."""
        for name, f in type(self).model_fields.items():
            extra = f.json_schema_extra or {}
            if "bounds" not in extra:
                continue
            a = getattr(self, name)
            shape = extra.get("shape")
            if shape is not None and a.shape != tuple(shape):
                raise PydanticCustomError("array_shape", "{field}", {"field": name, "got": str(a.shape)})
            if not _in(a, extra["bounds"]):
                raise PydanticCustomError("array_range", "{field}", {"field": name, "got": show(a)})
            a.setflags(write=False)
        return self

    @property
    def path(self) -> str:
        return self._path or self.KEY

    def key(self, name: str) -> str:
        """Full dotted key of field ``name``."""
        return join(self.path, name)

    def check(self) -> None:
        """Cross-field checks of this group; raise ConfigError naming the key (``self.key(...)``)."""

    def replace(self, **changes: Any):
        """A copy with fields changed, validated again; nested fields by dotted names (``**{"a.b": 1}``), a flat
        sub-group's keys by their own name."""
        raw = self.to_dict(flat=False)
        owner = flat_owner(type(self))
        for k, v in changes.items():
            parts = k.split(".")
            if parts[0] not in type(self).model_fields:
                if parts[0] not in owner:
                    raise TypeError(f"{type(self).__name__} has no field {parts[0]!r}")
                parts = [owner[parts[0]], *parts]
            node = raw
            for p in parts[:-1]:
                node = node[p]
            node[parts[-1]] = v
        return load(type(self), raw, self.path, flat=False)

    def to_dict(self, flat: bool = True) -> dict:
        """Plain nested dict (lists for arrays), the inverse of :func:`load`; flat sub-groups merged into their
        parent's node unless ``flat=False``."""
        out = {}
        for name in type(self).model_fields:
            v = getattr(self, name)
            if isinstance(v, Settings):
                d = v.to_dict(flat)
                if flat and name in flat_fields(type(self)):
                    out |= d
                    continue
                out[name] = d
            else:
                out[name] = (v.tolist() if isinstance(v, np.ndarray) else list(v) if isinstance(v, tuple)
                             else dict(v) if isinstance(v, dict) else v)
        return out


def sub_model(cls: type[Settings], name: str) -> type[Settings] | None:
    """The settings class of field ``name`` if it is a sub-group."""
    t = cls.model_fields[name].annotation
    return t if isinstance(t, type) and issubclass(t, Settings) else None


def flat_fields(cls: type[Settings]) -> list[str]:
    return [n for n, f in cls.model_fields.items() if (f.json_schema_extra or {}).get("flat")]


def node_keys(cls: type[Settings]) -> set[str]:
    """The keys of ``cls``'s node: its fields, each flat sub-group replaced by that group's keys."""
    flat = flat_fields(cls)
    keys = set(cls.model_fields) - set(flat)
    for name in flat:
        keys |= node_keys(sub_model(cls, name))
    return keys


def flat_owner(cls: type[Settings]) -> dict[str, str]:
    """key -> the flat sub-group field of ``cls`` that owns it."""
    return {k: name for name in flat_fields(cls) for k in node_keys(sub_model(cls, name))}


def _finish(s: Settings, path: str) -> None:
    """Give every model of the tree its path, then run the checks, innermost first."""
    s._path = path
    flat = flat_fields(type(s))
    for name in type(s).model_fields:
        v = getattr(s, name)
        if isinstance(v, Settings):
            _finish(v, path if name in flat else join(path, name))
    s.check()


def load(cls: type[Settings], raw: Mapping[str, Any] | None, path: str | None = None, flat: bool = True):
    """Settings ``cls`` from a plain mapping at dotted ``path`` (default ``cls.KEY``); every field required.
    Unknown keys are refused too, unless the group shares its node with another group (``SHARES_NODE``).
    ``flat=False``: flat sub-groups come as their own mappings (``to_dict(flat=False)``)."""
    path = cls.KEY if path is None else path
    if not isinstance(raw, Mapping):
        raise ConfigError(f"{path or 'config'}: expected a group of keys, got {raw!r}")
    if cls.SHARES_NODE:
        raw = {k: v for k, v in raw.items() if k in node_keys(cls)}
    if not flat:
        for name in flat_fields(cls):
            raw = {**{k: v for k, v in raw.items() if k != name}, **raw[name]}
    token = _VALIDATING.set(True)
    try:
        s = cls.model_validate(raw)
    except ValidationError as e:
        raise ConfigError(error_line(cls, path, e)) from None
    finally:
        _VALIDATING.reset(token)
    _finish(s, path)
    return s


# -- one line per failure -------------------------------------------------------------------------------

def _locate(cls: type[Settings], path: str, loc: tuple) -> tuple[str, type[Settings] | None, Any, Any]:
    """The dotted key of ``loc`` under ``cls`` at ``path``; the model owning the last field, the field's info and
    its (element) annotation."""
    key, owner, info, ann = path, cls, None, None
    for part in loc:
        if isinstance(part, int):
            key, ann = f"{key}[{part}]", (typing.get_args(ann) or (ann,))[0]
            continue
        if owner is not None and part in owner.model_fields:
            info = owner.model_fields[part]
            ann = info.annotation
            if part not in flat_fields(owner):
                key = join(key, part)
            owner = ann if isinstance(ann, type) and issubclass(ann, Settings) else None
        else:
            key = join(key, str(part))
            owner = None
    return key, owner, info, ann


def _meta(info, ann) -> tuple[dict, str]:
    """(bounds, unit) of a field or of a list's element annotation."""
    unit = ((info.json_schema_extra or {}).get("unit", "-") if info is not None else "-")
    meta = list(info.metadata) if info is not None else []
    if typing.get_origin(ann) is Annotated:
        meta += list(typing.get_args(ann)[1:])
    return _bounds_of(meta), unit


def _choices(ann) -> list[str]:
    while typing.get_origin(ann) in (tuple, Annotated):
        ann = typing.get_args(ann)[0]
    return list(typing.get_args(ann)) if typing.get_origin(ann) is Literal else []


def error_line(cls: type[Settings], path: str, e: ValidationError) -> str:
    """The first failure of ``e`` as one line ``<key>: <what is wrong> (what is allowed)``."""
    err = e.errors(include_url=False)[0]
    t, raw, ctx = err["type"], err.get("input"), err.get("ctx") or {}
    loc = tuple(err["loc"])
    if t in ("array_shape", "array_range"):
        loc = loc + (ctx["field"],)
    key, owner, info, ann = _locate(cls, path, loc)
    bounds, unit = _meta(info, ann)
    if info is not None and "bounds" in (info.json_schema_extra or {}):
        bounds = info.json_schema_extra["bounds"]
    rng, u = allowed_range(bounds), unit_text(unit)
    if t == "missing":
        return f"{key}: missing"
    if t == "extra_forbidden":
        holder = _locate(cls, path, loc[:-1])[1] if loc[:-1] else cls
        allowed = ", ".join(sorted(node_keys(holder))) if holder is not None else ""
        return f"{key}: unknown key (allowed: {allowed})"
    if t in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        return f"{key}: must lie in {rng}{u}, got {show(raw)}"
    if t.startswith("int_"):
        return f"{key}: expected an integer in {rng}, got {raw!r}"
    if t == "finite_number":
        return f"{key}: must be finite, in {rng}{u}, got {raw!r}"
    if t.startswith("float_"):
        return f"{key}: expected a number in {rng}{u}, got {raw!r}"
    if t.startswith("bool"):
        return f"{key}: expected true or false, got {raw!r}"
    if t == "literal_error":
        return f"{key}: must be one of {', '.join(map(str, _choices(ann)))}, got {raw!r}"
    if t == "string_type":
        return f"{key}: expected a string, got {raw!r}"
    if t in ("tuple_type", "list_type", "iterable_type"):
        names = _choices(ann)
        return (f"{key}: expected a list of names from {', '.join(names)}, got {raw!r}" if names else
                f"{key}: expected a list, got {raw!r}")
    if t in ("model_type", "dict_type", "model_attributes_type"):
        keys = sorted(node_keys(owner)) if owner is not None else []
        return f"{key}: expected a group of keys {keys}, got {raw!r}"
    shape = (info.json_schema_extra or {}).get("shape") if info is not None else None
    if t == "array_type":
        return f"{key}: expected numbers of shape {tuple(shape) if shape else '(n,)'}, got {raw!r}"
    if t == "array_finite":
        return f"{key}: must be finite, got {show(np.array(raw, dtype=float))}"
    if t == "array_shape":
        return f"{key}: expected shape {tuple(shape)}, got {ctx['got']}"
    if t == "array_range":
        return f"{key}: must lie in {rng}{u}, got {ctx['got']}"
    if t == "value_error" and isinstance(ctx.get("error"), ConfigError):
        return str(ctx["error"])
    return f"{key}: {err['msg']}"

