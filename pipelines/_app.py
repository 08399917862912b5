"""What every stage shares: config to plain containers, one-line errors, exit code 2."""
from __future__ import annotations

import logging
import sys
from typing import Any, Callable

from omegaconf import DictConfig, OmegaConf

from ffsr.config import ConfigError
from ffsr.io import MissingInputError

log = logging.getLogger("ffsr")


class InputDataError(ValueError):
    """An upstream file exists but cannot be used (corrupt, wrong schema)."""


def plain(cfg: DictConfig, key: str | None = None) -> Any:
    """Resolved plain-Python view of ``cfg`` (or of ``cfg[key]``), with the key named on failure."""
    try:
        node = cfg if key is None else cfg[key]
    except Exception:  # omegaconf raises several types for a missing key
        raise ConfigError(f"{key}: missing") from None
    return OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node


def positional_to_override(key: str) -> None:
    """Let ``python -m pipelines.<stage> VALUE`` mean ``key=VALUE`` (Hydra only takes key=value)."""
    if len(sys.argv) > 1 and "=" not in sys.argv[1] and not sys.argv[1].startswith("-"):
        sys.argv[1] = f"{key}={sys.argv[1]}"


def stage_main(run: Callable[[DictConfig], Any], cfg: DictConfig) -> Any:
    """Call ``run(cfg)``; turn expected failures into one line on stderr and exit status 2."""
    try:
        return run(cfg)
    except (ConfigError, MissingInputError, InputDataError) as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
