"""What every stage shares: typed settings from the composed config, one-line errors, exit code 2."""
from __future__ import annotations

import logging
import sys
from typing import Any, Callable

from omegaconf import DictConfig, OmegaConf

from ffsr.config import ConfigError, Settings, StageSettings, load
from ffsr.io import InputDataError, MissingInputError

log = logging.getLogger("ffsr")


def plain(cfg: DictConfig, key: str = "") -> Any:
    """Resolved plain-Python view of ``cfg`` (or of the node at dotted ``key``), the key named on failure."""
    node = OmegaConf.select(cfg, key) if key else cfg
    if node is None:
        raise ConfigError(f"{key}: missing")
    return OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node


def settings(cfg: DictConfig, *classes: type[Settings]):
    """The settings groups ``classes`` loaded from their nodes (``cls.KEY``) of the composed config."""
    out = tuple(load(cls, plain(cfg, cls.KEY)) for cls in classes)
    return out[0] if len(out) == 1 else out


def positional_to_override(key: str) -> None:
    """Let ``python -m pipelines.<stage> VALUE`` mean ``key=VALUE`` (Hydra only takes key=value)."""
    if len(sys.argv) > 1 and "=" not in sys.argv[1] and not sys.argv[1].startswith("-"):
        sys.argv[1] = f"{key}={sys.argv[1]}"


def stage_main(run: Callable[[DictConfig], Any], cfg: DictConfig) -> Any:
    """Check the keys every stage takes, call ``run(cfg)``; expected failures become one line on stderr
    and exit status 2."""
    try:
        settings(cfg, StageSettings)
        return run(cfg)
    except (ConfigError, MissingInputError, InputDataError) as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
