"""One training routine for both networks: Lightning Trainer, early stopping, best checkpoint, CSV logs."""
from __future__ import annotations

import logging
import math
import os
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import lightning as L
import numpy as np
import torch
from lightning.pytorch.callbacks import Callback, EarlyStopping, ModelCheckpoint
from lightning.pytorch.loggers import CSVLogger
from threadpoolctl import threadpool_limits

from ffsr.config import TrainSettings

log = logging.getLogger(__name__)


class EpochHistory(Callback):
    """Keeps train/val metrics per epoch and reports progress on the log."""

    def __init__(self, name: str, max_epochs: int):
        self.name, self.max_epochs = name, max_epochs
        self.rows: list[dict] = []

    def on_train_epoch_end(self, trainer, module):  # runs after the epoch's validation
        row = {"epoch": trainer.current_epoch}
        row.update({k: float(v) for k, v in trainer.callback_metrics.items()})
        self.rows.append(row)
        if trainer.current_epoch % 5 == 0 or trainer.current_epoch + 1 == self.max_epochs:
            log.info("%s epoch %d/%d  train/loss %.4g  val/loss %.4g", self.name, trainer.current_epoch + 1,
                     self.max_epochs, row.get("train/loss", math.nan), row.get("val/loss", math.nan))


@dataclass
class FitResult:
    module: L.LightningModule          # the best (lowest val/loss) weights
    checkpoint: Path
    epochs: int
    wall_time_s: float
    history: list[dict] = field(default_factory=list)


def fit(module: L.LightningModule, datamodule: L.LightningDataModule, out: Path, s: TrainSettings,
        seed: int, name: str, concurrent_jobs: int = 1, monitor: str = "loss") -> FitResult:
    """Train with early stopping on a validation metric (``monitor``: ``val/loss``, or ``val/rmse``; relative
    ``min_delta`` via its log); reload the best checkpoint by that metric."""
    torch.set_num_threads(s.threads or max(1, (os.cpu_count() or 1) // concurrent_jobs))
    quiet_expected_warnings()
    history = EpochHistory(name, s.max_epochs)
    ckpt = ModelCheckpoint(dirpath=out, filename="model", monitor=f"val/{monitor}", mode="min", save_top_k=1,
                           enable_version_counter=False)
    trainer = L.Trainer(
        max_epochs=s.max_epochs, accelerator="cpu", devices=1, deterministic=True,
        logger=CSVLogger(out, name="logs", version=""),
        callbacks=[EarlyStopping(f"val/log_{monitor}", patience=s.patience, min_delta=s.min_delta, mode="min"),
                   ckpt, history],
        enable_progress_bar=False, enable_model_summary=False, num_sanity_val_steps=0,
        log_every_n_steps=10**9)
    t0 = time.perf_counter()
    with threadpool_limits(limits=s.blas_threads, user_api="blas"):   # the products' split: part of the model's bits
        trainer.fit(module, datamodule=datamodule)
    wall = time.perf_counter() - t0
    best_path = Path(ckpt.best_model_path)
    without_machine_paths(best_path, out)
    best = type(module).load_from_checkpoint(best_path, map_location="cpu", weights_only=True)
    best.eval()
    return FitResult(best, best_path, trainer.current_epoch, wall, history.rows)


def without_machine_paths(checkpoint: Path, root: Path) -> None:
    """Rewrite a Lightning checkpoint with every path under ``root`` made relative to it.

    ModelCheckpoint's saved state holds the absolute paths of the folder it wrote into (a stage's staging folder,
    whose name is random), so two runs with equal weights would differ in bytes. The weights and every other entry
    are left as they are; the file is rewritten by Lightning's own atomic save."""
    from lightning.fabric.utilities.cloud_io import _atomic_save

    root_text = str(Path(root).resolve())

    def relative(value):
        if isinstance(value, str) and (value == root_text or value.startswith(root_text + os.sep)):
            return os.path.relpath(value, root_text)
        if isinstance(value, dict):
            return {relative(k): relative(v) for k, v in value.items()}
        if isinstance(value, list):
            return [relative(v) for v in value]
        return value

    state = torch.load(checkpoint, map_location="cpu", weights_only=True)
    state["callbacks"] = relative(state.get("callbacks", {}))
    _atomic_save(state, checkpoint)


def quiet_expected_warnings() -> None:
    """Lightning's warnings that our in-memory batches and staging folders trigger by design."""
    for msg in (".*IterableDataset.*has `__len__`", ".*smaller than the logging interval",
                ".*isinstance\\(treespec, LeafSpec\\)", ".*Checkpoint directory .* exists and is not empty"):
        warnings.filterwarnings("ignore", message=msg)


def adam(params, lr: float, weight_decay: float) -> torch.optim.Optimizer:
    """Adam (the paper's), or AdamW when a decoupled weight decay is asked for; their square root correctly rounded,
    so that a step is the same bits on every CPU (``ffsr.learn.optim``)."""
    from ffsr.learn.optim import Adam

    return Adam(params, lr=lr, weight_decay=weight_decay, decoupled=weight_decay > 0)


def training_seed(stage_seed: int, train_seed: int) -> int:
    """The RNG seed of a training run: the stage's seed itself for training seed 0 (the pipeline's own models, as
    they always were), else one drawn from (stage seed, training seed), unrelated to any other pair's."""
    if train_seed == 0:
        return stage_seed
    return int(np.random.SeedSequence([stage_seed, train_seed]).generate_state(1)[0])


def seed_everything(seed: int) -> None:
    L.seed_everything(seed, workers=True, verbose=False)
