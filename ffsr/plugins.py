"""Controllers and models from outside the package, declared in the run's config (the ``plugins`` group).

Each entry is a name and a node in Hydra's ``_target_`` convention::

    plugins:
      lqr:                                  # the registry name
        _target_: examples.lqr.spec         # a callable: spec(name, **the other keys) -> ControllerSpec | ModelSpec
        q_theta: 20.0

The callable returns the part's declaration, the same object the built-ins are declared with
(``ffsr.control.registry.ControllerSpec``, ``ffsr.learn.registry.ModelSpec``), so a plug-in is a module
and a yaml file; ``hydra.searchpath=[file://<dir>] plugins=<yaml>`` brings it in with no edit of ffsr/,
pipelines/ or conf/ (docs/architecture.md). The module must be importable from the working directory
(or installed); its callables must be module-level, so the Monte Carlo workers can receive them.
"""
from __future__ import annotations

import importlib
import inspect
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ffsr.config import ConfigError
from ffsr.control.registry import BUILTIN, ControllerSpec
from ffsr.learn.registry import FAMILIES, FIXED, ModelSpec


@dataclass(frozen=True)
class Plugins:
    """The plug-ins of one run, by kind, and the source files they come from (the Monte Carlo store hashes them)."""

    controllers: dict[str, ControllerSpec] = field(default_factory=dict)
    models: dict[str, ModelSpec] = field(default_factory=dict)
    sources: tuple[Path, ...] = ()


def locate(dotted: str, key: str) -> Any:
    """The object ``package.module.name`` names (Hydra's ``_target_``), or a ConfigError naming ``key``."""
    module, _, name = dotted.rpartition(".")
    if not module:
        raise ConfigError(f"{key}: expected a dotted path module.name, got {dotted!r}")
    try:
        obj = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as e:
        raise ConfigError(f"{key}: cannot import {dotted!r} ({type(e).__name__}: {e})") from None
    return obj


def _taken(name: str) -> bool:
    return (name in {s.name for s in BUILTIN} or name in {s.name for s in FIXED}
            or any(re.fullmatch(f.pattern, name) for f in FAMILIES))


def load(raw: Mapping[str, Any] | None, key: str = "plugins") -> Plugins:
    """Instantiate every plug-in of the ``plugins`` node; one-line ConfigErrors naming ``plugins.<name>``."""
    controllers, models, sources = {}, {}, []
    for name, node in (raw or {}).items():
        k = f"{key}.{name}"
        if not isinstance(node, Mapping) or "_target_" not in node:
            raise ConfigError(f"{k}: expected a node with _target_ (a callable returning the part's spec), got {node!r}")
        if _taken(str(name)):
            raise ConfigError(f"{k}: a built-in controller or model has that name; choose another")
        factory = locate(str(node["_target_"]), f"{k}._target_")
        kwargs = {a: v for a, v in node.items() if a != "_target_"}
        try:
            spec = factory(name=str(name), **kwargs)
        except TypeError as e:
            raise ConfigError(f"{k}: {e}") from None
        except ValueError as e:   # the plug-in's own check of its settings
            raise ConfigError(f"{k}: {e}") from None
        if isinstance(spec, ControllerSpec):
            controllers[spec.name] = spec
        elif isinstance(spec, ModelSpec):
            models[spec.name] = spec
        else:
            raise ConfigError(f"{k}._target_: returned {type(spec).__name__}, not a ControllerSpec or ModelSpec")
        if spec.name != name:
            raise ConfigError(f"{k}: the spec is named {spec.name!r}; a plug-in's spec takes the name of its key")
        src = inspect.getsourcefile(factory)
        if src:
            sources.append(Path(src).resolve())
    return Plugins(controllers, models, tuple(sorted(set(sources))))
