"""Open-loop prediction error of any lifted model against the horizon, on held-out trajectories. numpy only.

From every start k of a trajectory with h steps after it, z(k) = lift(x(k)) and h steps of
z(i+1) = A z(i) + B(z(i)) u(i) with the measured torques, x_hat = C z: the model's own prediction, never
re-lifted. ``rmse_h`` is eq. 29 over the predicted steps 1..h of every window (h = 10 is Table 4's metric),
in physical units (rad and rad/s mixed, as the paper's x) and normalised (each component over its train-split
std). ``per_step`` is the RMSE at step i alone, i = 1..h, for the curves.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ffsr import data
from ffsr.interfaces import LiftedModel

X_COLS = data.THETA + data.DTHETA


@dataclass(frozen=True)
class Horizon:
    """The errors of one model on one split: rmse[h] and normalised[h] over steps 1..h, per_step (H,)."""

    rmse: dict[int, float]
    normalized: dict[int, float]
    per_step: np.ndarray


def rollout_errors(model: LiftedModel, frame: pd.DataFrame, steps: int) -> np.ndarray:
    """(windows, steps, 12) prediction errors x_hat - x over every window of steps + 1 rows of one trajectory."""
    x = frame[X_COLS].to_numpy(float)
    u = frame[data.TORQUE].to_numpy(float)
    starts = data.window_starts(frame.traj.to_numpy(), steps + 1)
    z = model.lift(x[starts])
    errors = np.empty((len(starts), steps, len(X_COLS)))
    for i in range(steps):
        Bz = model.input_matrix(z)
        inc = u[starts + i] @ Bz.T if np.ndim(Bz) == 2 else np.einsum("nij,nj->ni", Bz, u[starts + i])
        z = z @ model.A.T + inc
        errors[:, i] = z @ model.C.T - x[starts + i + 1]
    return errors


def horizon_errors(model: LiftedModel, frame: pd.DataFrame, horizons: tuple[int, ...],
                   x_std: np.ndarray) -> Horizon:
    """rmse_h and its normalised form for each h of ``horizons`` (each on its own windows, all starts), and the
    per-step curve of the longest."""
    rmse, normalized, per_step = {}, {}, None
    for h in sorted(horizons):
        e = rollout_errors(model, frame, h)
        rmse[h] = float(np.sqrt(np.mean(np.sum(e ** 2, -1))))
        normalized[h] = float(np.sqrt(np.mean(np.sum((e / x_std) ** 2, -1))))
        if h == max(horizons):
            per_step = np.sqrt(np.mean(np.sum(e ** 2, -1), axis=0))
    return Horizon(rmse, normalized, per_step)
