"""Trajectory schema, parquet io, trajectory-wise splits and normalisation statistics.

Column names live here only. One row is the state at control step k of trajectory ``traj`` together
with the torque u(k) held over [t_k, t_k + dt) and the disturbance at t_k. Frames: base pose and
twist, and the EE position, in the world (inertial) frame.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ffsr.robot import N_JOINTS

_JOINT_IDS = range(1, N_JOINTS + 1)
BASE_POS = ["base_px", "base_py", "base_pz"]
BASE_QUAT = ["base_qx", "base_qy", "base_qz", "base_qw"]
BASE_VEL = ["base_vx", "base_vy", "base_vz"]
BASE_OMEGA = ["base_wx", "base_wy", "base_wz"]
THETA = [f"theta{i}" for i in _JOINT_IDS]
DTHETA = [f"dtheta{i}" for i in _JOINT_IDS]
TORQUE = [f"u{i}" for i in _JOINT_IDS]
DIST = [f"dist{i}" for i in _JOINT_IDS]
EE = ["ee_x", "ee_y", "ee_z"]
# closed-loop series only (EpisodeResult.to_frame)
TORQUE_CMD = [f"u_cmd{i}" for i in _JOINT_IDS]
EE_REF = ["p_ref_x", "p_ref_y", "p_ref_z"]
DTHETA_REF = [f"dtheta_ref{i}" for i in _JOINT_IDS]
MOMENTUM = ["momentum_lin_x", "momentum_lin_y", "momentum_lin_z", "momentum_ang_x", "momentum_ang_y",
            "momentum_ang_z"]
TRAJECTORY_COLUMNS = (["traj", "step", "t"] + BASE_POS + BASE_QUAT + BASE_VEL + BASE_OMEGA
                      + THETA + DTHETA + TORQUE + DIST + EE)
SPLITS = ("train", "val", "test")


def to_frame(arrays: dict[str, np.ndarray]) -> pd.DataFrame:
    """DataFrame with exactly TRAJECTORY_COLUMNS from named column blocks (time-major)."""
    df = pd.DataFrame({c: arrays[c] for c in TRAJECTORY_COLUMNS})
    return df.astype({"traj": "int32", "step": "int32"})


def read_trajectories(path: str | Path) -> pd.DataFrame:
    df = pd.read_parquet(path)
    missing = [c for c in TRAJECTORY_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"missing columns {missing} (the schema: ffsr.data.TRAJECTORY_COLUMNS, docs/learning.md)")
    if df.empty:
        raise ValueError("no rows")
    return df


def write_parquet(df: pd.DataFrame, path: str | Path) -> None:
    """Deterministic parquet (no pandas index, fixed compression) so equal data give equal bytes."""
    df.to_parquet(path, index=False, compression="zstd", engine="pyarrow")


def split_by_trajectory(traj_ids: np.ndarray, val_fraction: float, test_fraction: float,
                        seed: int) -> dict[str, np.ndarray]:
    """Assign whole trajectories to train/val/test (never a trajectory across splits).

    The ids are shuffled with ``seed``; val and test each get round(fraction * n) trajectories but at
    least one when the fraction is > 0 and at least one trajectory is left for training.
    """
    ids = np.unique(traj_ids)
    n = len(ids)
    perm = np.random.default_rng(seed).permutation(ids)
    n_val = max(1, round(val_fraction * n)) if val_fraction > 0 else 0
    n_test = max(1, round(test_fraction * n)) if test_fraction > 0 else 0
    if n - n_val - n_test < 1:
        raise ValueError(f"{n} trajectories cannot be split into train/val/test with "
                         f"val_fraction={val_fraction}, test_fraction={test_fraction}")
    return {"test": np.sort(perm[:n_test]), "val": np.sort(perm[n_test:n_test + n_val]),
            "train": np.sort(perm[n_test + n_val:])}


def control_period(df: pd.DataFrame) -> float:
    """dt [s] of the dataset, from the time column of one trajectory."""
    t = df.loc[df.traj == df.traj.iloc[0], "t"].to_numpy()
    return float(np.median(np.diff(t)))


def window_starts(traj: np.ndarray, length: int) -> np.ndarray:
    """Row indices s such that rows s .. s+length-1 are consecutive steps of one trajectory."""
    n = len(traj)
    if n < length:
        return np.zeros(0, dtype=np.int64)
    s = np.arange(n - length + 1)
    return s[traj[s] == traj[s + length - 1]]


def longest_trajectory(frame: pd.DataFrame) -> int:
    """Rows of the longest trajectory of ``frame``: windows of more rows have no start in it."""
    return int(frame.groupby("traj").size().max()) if len(frame) else 0


def split_units(traj: np.ndarray, step: np.ndarray, split: str, window: int) -> np.ndarray:
    """Per row, the unit that :func:`split_by_trajectory` shuffles: its trajectory (split="trajectory"),
    or the window of ``window`` consecutive steps of its trajectory it falls in (split="window"), numbered
    traj * (windows per trajectory) + k. Window units become the ``traj`` of the split parquet files, so
    every downstream window stays inside one unit."""
    traj = np.asarray(traj, np.int64)
    if split == "trajectory":
        return traj
    if split != "window":
        raise ValueError(f"unknown split {split!r}")
    step = np.asarray(step, np.int64)
    per_traj = int(step.max()) // window + 1
    return traj * per_traj + step // window


@dataclass(frozen=True)
class Normalization:
    """Per-column mean and standard deviation computed on the training split only."""

    mean: dict[str, float]
    std: dict[str, float]

    @classmethod
    def fit(cls, df: pd.DataFrame, columns: list[str]) -> "Normalization":
        std = df[columns].std(ddof=0)
        return cls(mean={c: float(df[c].mean()) for c in columns},
                   std={c: float(max(std[c], 1e-12)) for c in columns})

    def to_dict(self) -> dict:
        return {"mean": self.mean, "std": self.std}

    @classmethod
    def from_dict(cls, d: dict) -> "Normalization":
        return cls(mean=dict(d["mean"]), std=dict(d["std"]))

    def arrays(self, columns: list[str]) -> tuple[np.ndarray, np.ndarray]:
        return (np.array([self.mean[c] for c in columns]), np.array([self.std[c] for c in columns]))


NORMALIZED_COLUMNS = BASE_QUAT + THETA + DTHETA + TORQUE + EE
