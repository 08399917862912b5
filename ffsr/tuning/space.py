"""A controller's search space: the gains it declares, their ranges, and the settings a point of the space sets.

The ranges live with the settings (``ffsr.schema.search`` on a field's declaration), so a plug-in controller is
tunable by declaring its own. A controller's gains are the shared keys its spec lists (``ControllerSpec.tunes``) and
every field of its own settings that declares a range. A scalar gain is searched by its value (an integer field by
its integers); an array gain (a diagonal weight such as R or K) by one scale factor on its configured value, so the
paper's structure of the weight is kept (docs/tuning.md). The point 'every gain at its configured value' (factor 1)
is the paper's gains: the first trial of every study.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ffsr.config import ConfigError
from ffsr.schema import Settings, flat_owner, sub_model


@dataclass(frozen=True)
class Gain:
    """One dimension: ``name`` (the field's), ``key`` the setting it changes (a controller key such as ``kp``, or
    ``plugins.<name>.<field>`` for a plug-in's own), its range and scale, and ``base`` the configured value."""

    name: str
    key: str
    low: float
    high: float
    log: bool
    kind: str          # value | integer | scale
    base: Any

    @property
    def start(self) -> float:
        """The parameter at the configured value (the paper's trial)."""
        return 1.0 if self.kind == "scale" else self.base

    def distribution(self):
        import optuna

        if self.kind == "integer":
            return optuna.distributions.IntDistribution(int(self.low), int(self.high), log=self.log)
        return optuna.distributions.FloatDistribution(self.low, self.high, log=self.log)

    def setting(self, x: float) -> Any:
        """The setting's value at parameter ``x``."""
        if self.kind == "scale":
            return (float(x) * np.asarray(self.base, float)).tolist()
        return int(x) if self.kind == "integer" else float(x)


def _field(cls: type[Settings], name: str):
    """The field declaration of key ``name`` in ``cls``'s node (a flat sub-group's key found in its group)."""
    if name in cls.model_fields:
        return cls.model_fields[name]
    owner = flat_owner(cls).get(name)
    return None if owner is None else _field(sub_model(cls, owner), name)


def _range(name: str, where: str, declared: Mapping, override) -> tuple[float, float, bool]:
    low, high, log = declared["low"], declared["high"], bool(declared["log"])
    if override is not None:
        if not (isinstance(override, (list, tuple)) and len(override) == 2
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in override)):
            raise ConfigError(f"{where}: a range is [low, high], got {override!r}")
        low, high = float(override[0]), float(override[1])
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise ConfigError(f"{where}: the range [{low:g}, {high:g}] is empty (need low < high)")
    if log and low <= 0:
        raise ConfigError(f"{where}: a log-scaled range needs low > 0, got [{low:g}, {high:g}]")
    return low, high, log


def gains(spec, settings: Settings, own: Settings | None, ranges: Mapping[str, Any] | None = None,
          ranges_key: str = "tune.ranges") -> list[Gain]:
    """The search space of controller ``spec`` under ``settings`` (the controller node) and ``own`` (a plug-in's own
    settings, None for a built-in, whose own group sits in the node); ``ranges``: field name -> [low, high] in place of
    the declared range. A ConfigError naming the key for a range that makes no sense: empty, log through zero,
    outside the field's own bounds, or leaving out the configured value (the paper's trial must lie inside)."""
    ranges = dict(ranges or {})
    node = settings.to_dict(flat=True)
    fields = [(k, _field(type(settings), k), k, node[k]) for k in spec.tunes]
    if own is not None:
        values = own.to_dict()
        fields += [(n, f, f"{own.path}.{n}", values[n]) for n, f in type(own).model_fields.items()]
    elif spec.settings is not None:
        fields += [(n, f, n, node[n]) for n, f in spec.settings.model_fields.items() if n not in spec.tunes]
    out, names = [], set()
    for name, info, key, base in fields:
        declared = (info.json_schema_extra or {}).get("search") if info is not None else None
        if declared is None:
            if name in spec.tunes:
                raise ConfigError(f"{spec.name}: its gain {name!r} declares no search range (ffsr.schema.search)")
            continue
        where = f"{ranges_key}.{name}" if name in ranges else f"{key} (its declared search range)"
        low, high, log = _range(name, where, declared, ranges.pop(name, None))
        kind = "scale" if isinstance(base, list) else "integer" if isinstance(base, int) else "value"
        g = Gain(name, key, low, high, log, kind, base)
        if name in names:
            raise ConfigError(f"{key}: {spec.name} declares the gain {name!r} twice (a shared key and a field of its "
                              "own settings): rename one")
        if kind == "integer":
            low, high = float(math.ceil(low)), float(math.floor(high))
            if low >= high or (log and low < 1):
                raise ConfigError(f"{where}: an integer range needs two integers low < high (and low >= 1 on a log "
                                  f"scale), got [{low:g}, {high:g}]")
            g = Gain(name, key, low, high, log, kind, base)
        if not low <= g.start <= high:
            raise ConfigError(f"{where}: [{low:g}, {high:g}] leaves out the configured "
                              f"{'scale 1' if kind == 'scale' else f'value {base:g}'} (the first trial is the "
                              "configured gains)")
        out.append(g)
        names.add(name)
    if ranges:
        raise ConfigError(f"{ranges_key}.{next(iter(ranges))}: not a gain of {spec.name} "
                          f"(its gains: {', '.join(g.name for g in out) or 'none'})")
    if not out:
        raise ConfigError(f"{spec.name}: declares no gain to tune (ControllerSpec.tunes, or a search range on a field "
                          "of its settings: ffsr.schema.search)")
    return out


def changes(space: list[Gain], params: Mapping[str, float]) -> tuple[tuple[str, Any], ...]:
    """The (key, value) settings of the point ``params`` (parameter name -> value)."""
    return tuple((g.key, g.setting(params[g.name])) for g in space)


def check_bounds(space: list[Gain], build) -> None:
    """Both ends of every range must be a valid setting: ``build(changes)`` raises a ConfigError otherwise (e.g. lam
    at 1, where the field requires lam < 1)."""
    for g in space:
        for end in (g.low, g.high):
            try:
                build(((g.key, g.setting(end)),))
            except ConfigError as e:
                raise ConfigError(f"the search range of {g.key} [{g.low:g}, {g.high:g}]: its end {end:g} is not a "
                                  f"valid setting ({e})") from None
