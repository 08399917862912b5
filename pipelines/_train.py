"""What the two training stages share: reading the dataset, evaluate-only mode, recording losses."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from ffsr import data as D
from ffsr.config import ConfigError
from ffsr.io import require_file
from ffsr.learn.data import read_splits
from ffsr.record import Recorder
from pipelines._app import InputDataError


def concurrent_jobs() -> int:
    """Jobs Hydra runs at once: the launcher's n_jobs in a multirun sweep, else 1."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not HydraConfig.initialized() or HydraConfig.get().mode != RunMode.MULTIRUN:
        return 1
    return int(HydraConfig.get().launcher.get("n_jobs", 1) or 1)


def mode(cfg: DictConfig) -> str:
    m = str(cfg.get("mode", "train"))
    if m not in ("train", "evaluate"):
        raise ConfigError(f"mode: expected 'train' or 'evaluate', got {m!r}")
    return m


def load_dataset(out: Path) -> tuple[dict, D.Normalization]:
    """Splits and train-split normalisation from out/dataset, with one-line errors."""
    ds = out / "dataset"
    for name in D.SPLITS:
        require_file(ds / f"{name}.parquet", "dataset")
    stats_path = require_file(ds / "stats.json", "dataset")
    try:
        splits = read_splits(ds)
        norm = D.Normalization.from_dict(json.loads(stats_path.read_text())["normalization"])
    except Exception as e:
        raise InputDataError(f"{ds}: {e}") from None
    for name, df in splits.items():
        if len(df) < 20:
            raise InputDataError(f"{ds / (name + '.parquet')}: too few rows ({len(df)})")
    return splits, norm


def load_checkpoint(cls, path: Path):
    require_file(path, "train")
    try:
        module = cls.load_from_checkpoint(path, map_location="cpu")
    except Exception as e:
        raise InputDataError(f"{path}: not a readable checkpoint ({type(e).__name__})") from None
    module.eval()
    return module


def record_history(rec: Recorder, history: list[dict]) -> None:
    """Per-epoch train/val curves on the ``epoch`` timeline, one entity per metric."""
    keys = sorted({k for row in history for k in row if k != "epoch"})
    for k in keys:
        rows = [r for r in history if k in r]
        rec.log_series(k.replace("/", "_"), np.array([r["epoch"] for r in rows]), np.array([r[k] for r in rows]),
                       [k], timeline="epoch")
