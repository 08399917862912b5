"""A closed-loop variant: one controller on one lifted model, perhaps with one of its settings read otherwise.

Every closed-loop stage names its runs alike, so the tables stage can put one stage's variant in place of another's:
the controller's own name on ``controller.model``, ``<controller>@<model>`` on another lifted model, and
``<controller>[<key>=<value>]`` for a reading of its settings (``'<controller>:<key>=<value>'``, e.g.
``dk_fosmc:dk_form=discrete``: docs/control.md) on ``controller.model``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping

from ffsr.config import ConfigError, ControllerSettings, reading_change


@dataclass(frozen=True)
class Variant:
    """``changes``: the (key, value) settings a reading changes."""

    name: str
    method: str
    model: str
    changes: tuple[tuple[str, object], ...] = ()


def model_variants(methods: Iterable[str], models: Iterable[str]) -> list[Variant]:
    """Every controller of ``methods`` on every lifted model of ``models``."""
    return [Variant(f"{c}@{m}", c, m) for c in methods for m in models]


def gain_variants(readings: Iterable[str], model: str, key: str) -> list[Variant]:
    """One variant per reading ``'<controller>:<key>=<value>'`` of ``readings`` (the config list ``key``), on
    ``model``."""
    out = []
    for i, r in enumerate(readings):
        method, name, value = reading_change(r, f"{key}[{i}]")
        out.append(Variant(f"{method}[{name}={value}]", method, model, ((name, value),)))
    return out


def check_gain_variants(variants: list[Variant], methods: list[str], settings: ControllerSettings, key: str,
                        known: Mapping | None = None) -> None:
    """A ConfigError naming ``key[i]`` where a reading's controller is not run (or, with ``known``, not a controller at
    all: a reading of one not run is then left out by the caller) or its setting is not one of the controller's."""
    for i, v in enumerate(variants):
        if v.method not in (methods if known is None else known):
            raise ConfigError(f"{key}[{i}]: {v.method!r} is not among "
                              f"{'controller.methods ' + str(methods) if known is None else 'the controllers'}")
        try:
            settings.replace(**dict(v.changes))
        except (TypeError, ConfigError) as e:
            raise ConfigError(f"{key}[{i}]: {e}") from None
