"""What the stages that build controllers share with Hydra: the run's plug-ins (the ``plugins`` group)."""
from __future__ import annotations

from omegaconf import DictConfig, OmegaConf

from ffsr import plugins
from pipelines._app import plain


def run_plugins(cfg: DictConfig) -> plugins.Plugins:
    """The plug-ins the run declares (ffsr/plugins.py), loaded; one-line errors naming ``plugins.<name>``."""
    return plugins.load(plain(cfg, "plugins") if OmegaConf.select(cfg, "plugins") is not None else {})
