"""Wall time of Lightning DEN training epochs on out_dir/dataset with our in-memory ``ShuffledBatches``
beside a per-sample ``TensorDataset`` DataLoader (shuffle=True): same model, batch size, threads and seed."""
from __future__ import annotations

import time
from pathlib import Path

from ffsr import artifacts
from ffsr.bench.result import BenchResult
from ffsr.config import DENSettings


def bench_train(den_s: DENSettings, out: Path, epochs: int, seed: int) -> BenchResult:
    import lightning as L
    import torch
    from torch.utils.data import DataLoader, TensorDataset

    from ffsr import data
    from ffsr.learn.data import DENData, control_period
    from ffsr.learn.den import DEN
    from ffsr.learn.fit import quiet_expected_warnings

    quiet_expected_warnings()
    splits, norm = artifacts.load_dataset(out)
    mean, std = norm.arrays(data.BASE_QUAT + data.THETA)
    ours = DENData(splits, den_s.batch_size, seed)

    class PerSample(L.LightningDataModule):
        def train_dataloader(self):
            return DataLoader(TensorDataset(*ours.arrays["train"].all()), batch_size=den_s.batch_size,
                              shuffle=True, generator=torch.Generator().manual_seed(seed))

        def val_dataloader(self):
            return ours.val_dataloader()

    torch.set_num_threads(den_s.threads or 1)
    rows = []
    for name, dm in (("in-memory slices (ours)", ours), ("per-sample TensorDataset", PerSample())):
        L.seed_everything(seed, verbose=False)
        den = DEN(hidden_layers=den_s.hidden_layers, width=den_s.width, lr=den_s.lr,
                  dt=control_period(splits["train"]), in_mean=mean.tolist(), in_std=std.tolist(),
                  weight_decay=den_s.weight_decay)
        trainer = L.Trainer(max_epochs=epochs, accelerator="cpu", devices=1, logger=False,
                            enable_checkpointing=False, enable_progress_bar=False, enable_model_summary=False,
                            num_sanity_val_steps=0)
        t = time.perf_counter()
        trainer.fit(den, datamodule=dm)
        rows.append({"loader": name, "s_per_epoch": (time.perf_counter() - t) / epochs})
    for r in rows:
        r["ratio_to_ours"] = r["s_per_epoch"] / rows[0]["s_per_epoch"]
    return BenchResult(f"DEN training (Lightning), {epochs} epochs each, seconds per epoch", rows, "loader")
