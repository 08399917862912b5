"""In-memory training data: arrays cut from the dataset splits, batches by slicing shuffled indices.

No per-sample DataLoader: an epoch is a permutation of row indices, a batch is one fancy-index of the
tensors (a per-sample ``TensorDataset`` loader was ~2x slower end to end).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import lightning as L
import numpy as np
import pandas as pd
import torch
from torch.utils.data import DataLoader, IterableDataset

from ffsr import data
from ffsr.data import window_starts


class ShuffledBatches(IterableDataset):
    """Yields ``fetch(idx)`` for consecutive slices of a permutation of range(n); new order each epoch."""

    def __init__(self, n: int, batch_size: int, fetch: Callable[[torch.Tensor], tuple], seed: int,
                 shuffle: bool = True):
        self.n, self.batch_size, self.fetch, self.seed, self.shuffle = n, batch_size, fetch, seed, shuffle
        self.epoch = 0

    def __len__(self) -> int:
        return -(-self.n // self.batch_size)

    def __iter__(self):
        if self.shuffle:
            g = torch.Generator().manual_seed(self.seed + self.epoch)
            order = torch.randperm(self.n, generator=g)
        else:
            order = torch.arange(self.n)
        self.epoch += 1
        for i in range(0, self.n, self.batch_size):
            yield self.fetch(order[i:i + self.batch_size])


def _loader(ds: IterableDataset) -> DataLoader:
    return DataLoader(ds, batch_size=None, num_workers=0)


class SplitData(L.LightningDataModule):
    """Datamodule over per-split sample sets with ``__len__`` and ``batch(idx)``.

    Train batches are reshuffled every epoch; validation runs in fixed order in batches of ``val_batch``.
    """

    def __init__(self, parts: dict, batch_size: int, seed: int, val_batch: int):
        super().__init__()
        self.parts, self.batch_size, self.seed, self.val_batch = parts, batch_size, seed, val_batch

    def train_dataloader(self):
        a = self.parts["train"]
        return _loader(ShuffledBatches(len(a), self.batch_size, a.batch, self.seed))

    def val_dataloader(self):
        a = self.parts["val"]
        return _loader(ShuffledBatches(len(a), self.val_batch or len(a), a.batch, self.seed, shuffle=False))


# -- DEN ------------------------------------------------------------------------------------------

@dataclass
class DENArrays:
    """One-step samples k -> k+1 within a trajectory.

    inp (N, 10): [Q (xyzw), theta (rad)] at k.  dtheta (N, 6) [rad/s] at k.  dp (N, 3): p(k+1) - p(k) [m].
    q (N, 13): pinocchio configuration at k (for the analytic Jacobian).  p (N, 3): EE at k [m].
    traj (N,), t (N,) [s].
    """

    inp: torch.Tensor
    dtheta: torch.Tensor
    dp: torch.Tensor
    q: np.ndarray
    p: np.ndarray
    traj: np.ndarray
    t: np.ndarray

    @classmethod
    def from_frame(cls, df: pd.DataFrame) -> "DENArrays":
        s = window_starts(df.traj.to_numpy(), 2)
        cur = df.iloc[s]
        nxt = df.iloc[s + 1]
        t = lambda a: torch.as_tensor(np.ascontiguousarray(a), dtype=torch.float32)  # noqa: E731
        return cls(inp=t(cur[data.BASE_QUAT + data.THETA].to_numpy()), dtheta=t(cur[data.DTHETA].to_numpy()),
                   dp=t(nxt[data.EE].to_numpy() - cur[data.EE].to_numpy()),
                   q=cur[data.BASE_POS + data.BASE_QUAT + data.THETA].to_numpy(), p=cur[data.EE].to_numpy(),
                   traj=cur.traj.to_numpy(), t=cur.t.to_numpy())

    def __len__(self) -> int:
        return len(self.dp)

    def batch(self, idx: torch.Tensor) -> tuple[torch.Tensor, ...]:
        return self.inp[idx], self.dtheta[idx], self.dp[idx]

    def all(self) -> tuple[torch.Tensor, ...]:
        return self.inp, self.dtheta, self.dp


class DENData(SplitData):
    """One-step samples of every split; validation as one full batch."""

    def __init__(self, splits: dict[str, pd.DataFrame], batch_size: int, seed: int):
        super().__init__({k: DENArrays.from_frame(v) for k, v in splits.items()}, batch_size, seed, val_batch=0)

    @property
    def arrays(self) -> dict[str, DENArrays]:
        return self.parts


# -- DKN ------------------------------------------------------------------------------------------

@dataclass
class DKNWindows:
    """Windows of ``length`` consecutive states of one trajectory.

    x (N, 12): [theta (rad), dtheta (rad/s)] per row.  u (N, 6) [N m] per row.  starts (M,) window starts.
    A batch is (x (B, length, 12), u (B, length - 1, 6)).
    """

    x: torch.Tensor
    u: torch.Tensor
    starts: torch.Tensor
    length: int

    @classmethod
    def from_frame(cls, df: pd.DataFrame, length: int) -> "DKNWindows":
        t = lambda a: torch.as_tensor(np.ascontiguousarray(a), dtype=torch.float32)  # noqa: E731
        return cls(x=t(df[data.THETA + data.DTHETA].to_numpy()), u=t(df[data.TORQUE].to_numpy()),
                   starts=torch.as_tensor(window_starts(df.traj.to_numpy(), length)), length=length)

    def __len__(self) -> int:
        return len(self.starts)

    def batch(self, idx: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        rows = self.starts[idx, None] + torch.arange(self.length)
        return self.x[rows], self.u[rows[:, :-1]]

    def all(self) -> tuple[torch.Tensor, torch.Tensor]:
        return self.batch(torch.arange(len(self)))


class DKNData(SplitData):
    """Windows of horizon + 1 states of every split; validation in batches of 4096 windows."""

    def __init__(self, splits: dict[str, pd.DataFrame], horizon: int, batch_size: int, seed: int):
        super().__init__({k: DKNWindows.from_frame(v, horizon + 1) for k, v in splits.items()}, batch_size, seed,
                         val_batch=4096)

    @property
    def windows(self) -> dict[str, DKNWindows]:
        return self.parts
