"""Wall time of Lightning DEN training epochs on out_dir/dataset with our in-memory ``ShuffledBatches``
beside a per-sample ``TensorDataset`` DataLoader (shuffle=True): same model, batch size, threads and seed; and
where the epoch stands against the machine: its achieved GFLOP/s (the weight matrices' multiply-adds, 2 flops
each forward and twice that backward) beside a plain product of one layer's shapes (batch x width by width x
width) on the same kernels and threads (numpy's OpenBLAS at ``den.blas_threads``, what training's products run on)."""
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
    from ffsr.data import control_period
    from ffsr.learn.data import DENData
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

    from threadpoolctl import threadpool_limits

    torch.set_num_threads(den_s.threads or 1)
    rows = []
    samples = len(ours.arrays["train"].all()[0])
    with threadpool_limits(den_s.blas_threads):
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
            seconds = (time.perf_counter() - t) / epochs
            rows.append({"loader": name, "s_per_epoch": seconds, "GFLOP/s": epoch_flops(den, samples) / seconds / 1e9})
        plain = plain_product(den_s.batch_size, den_s.width)
    for r in rows:
        r["ratio_to_ours"] = r["s_per_epoch"] / rows[0]["s_per_epoch"]
        r["share_of_plain_product"] = r["GFLOP/s"] / plain["GFLOP/s"]
    return BenchResult(f"DEN training (Lightning), {epochs} epochs each, seconds per epoch", rows, "loader",
                       [BenchResult(f"a plain product of one hidden layer's shapes, numpy's OpenBLAS, "
                                    f"{den_s.blas_threads} threads", [plain], "product")])


def epoch_flops(module, samples: int) -> float:
    """An epoch's flops in its weight matrices: 2 per multiply-add forward, twice that backward (the gradients of
    the inputs and of the weights)."""
    macs = sum(p.numel() for p in module.parameters() if p.dim() == 2)
    return 6.0 * macs * samples


def plain_product(batch: int, width: int, seconds: float = 0.5) -> dict:
    """(batch x width) @ (width x width) in float32 by numpy, repeated for about ``seconds``: its GFLOP/s."""
    import numpy as np

    rng = np.random.default_rng(0)
    x, w = rng.standard_normal((batch, width), np.float32), rng.standard_normal((width, width), np.float32)
    x @ w
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        x @ w
        n += 1
    each = (time.perf_counter() - t0) / n
    return {"product": f"{batch}x{width} @ {width}x{width}", "s_per_product": each,
            "GFLOP/s": 2.0 * batch * width * width / each / 1e9}
