"""Controllers and models from outside the package, declared in the run's config (the ``plugins`` group).

Each entry is a name and a node in Hydra's ``_target_`` convention::

    plugins:
      lqr:                                  # the registry name
        _target_: examples.lqr.spec         # a callable: spec(name) -> ControllerSpec | ModelSpec
        q_theta: 20.0                       # its settings: validated by the spec's ``settings`` model

The callable (found by ``hydra.utils.get_method``) returns the part's declaration, the same object the built-ins
are declared with (``ffsr.control.registry.ControllerSpec``, ``ffsr.learn.registry.ModelSpec``). The node's other
keys are its settings, checked like a built-in's (``ffsr.schema``: one line naming ``plugins.<name>.<key>``): a
controller receives them as ``context.own``, a model's ``load`` as the keyword ``settings``. So a plug-in is a
module and a yaml file; ``hydra.searchpath=[file://<dir>] plugins=<yaml>`` brings it in with no edit of ffsr/,
pipelines/ or conf/ (docs/architecture.md). The module must be importable from the working directory (or
installed); its callables must be module-level, so the study workers can receive them.
"""
from __future__ import annotations

import inspect
import re
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Any, Mapping

from ffsr.config import ConfigError
from ffsr.control.registry import BUILTIN, ControllerSpec
from ffsr.learn.registry import FAMILIES, FIXED, ModelSpec
from ffsr.schema import load as load_settings


@dataclass(frozen=True)
class Plugins:
    """The plug-ins of one run, by kind, their validated settings, and the source files they come from (a study's
    store hashes them)."""

    controllers: dict[str, ControllerSpec] = field(default_factory=dict)
    models: dict[str, ModelSpec] = field(default_factory=dict)
    sources: tuple[Path, ...] = ()
    settings: dict[str, Any] = field(default_factory=dict)


def locate(dotted: str, key: str) -> Any:
    """The callable ``package.module.name`` names (Hydra's ``_target_``), or a ConfigError naming ``key``."""
    from hydra.utils import get_method

    if "." not in dotted:
        raise ConfigError(f"{key}: expected a dotted path module.name, got {dotted!r}")
    try:
        return get_method(dotted)
    except (ImportError, ValueError) as e:
        raise ConfigError(f"{key}: cannot import {dotted!r} ({str(e).splitlines()[0]})") from None


def _taken(name: str) -> bool:
    return (name in {s.name for s in BUILTIN} or name in {s.name for s in FIXED}
            or any(re.fullmatch(f.pattern, name) for f in FAMILIES))


def _settings(spec, values: dict, key: str):
    if spec.settings is None:
        if values:
            raise ConfigError(f"{key}.{next(iter(values))}: unknown key (the plug-in declares no settings)")
        return None
    return load_settings(spec.settings, values, key)


def load(raw: Mapping[str, Any] | None, key: str = "plugins") -> Plugins:
    """Instantiate every plug-in of the ``plugins`` node; one-line ConfigErrors naming ``plugins.<name>``."""
    controllers, models, sources, settings = {}, {}, [], {}
    for name, node in (raw or {}).items():
        k = f"{key}.{name}"
        if not isinstance(node, Mapping) or "_target_" not in node:
            raise ConfigError(f"{k}: expected a node with _target_ (a callable returning the part's spec), got {node!r}")
        if _taken(str(name)):
            raise ConfigError(f"{k}: a built-in controller or model has that name; choose another")
        factory = locate(str(node["_target_"]), f"{k}._target_")
        try:
            spec = factory(name=str(name))
        except (TypeError, ValueError) as e:
            raise ConfigError(f"{k}: {e}") from None
        if not isinstance(spec, (ControllerSpec, ModelSpec)):
            raise ConfigError(f"{k}._target_: returned {type(spec).__name__}, not a ControllerSpec or ModelSpec")
        if spec.name != name:
            raise ConfigError(f"{k}: the spec is named {spec.name!r}; a plug-in's spec takes the name of its key")
        own = _settings(spec, {a: v for a, v in node.items() if a != "_target_"}, k)
        if isinstance(spec, ControllerSpec):
            controllers[spec.name], settings[spec.name] = spec, own
        else:
            models[spec.name] = spec if own is None else replace(spec, load=partial(spec.load, settings=own))
        src = inspect.getsourcefile(factory)
        if src:
            sources.append(Path(src).resolve())
    return Plugins(controllers, models, tuple(sorted(set(sources))), settings)
