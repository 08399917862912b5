"""The no-lifting model x(k+1) = A x(k) + B u(k), fitted by least squares on the training split.

It is Table 4's reference row (d = 12: no Koopman lifting) and the model ``linear`` of the registry (the
Monte Carlo study's closed-loop model ablation). It is a ``ffsr.interfaces.LiftedModel`` whose lift is the
identity, so every controller takes it. numpy only.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ffsr import data


@dataclass(frozen=True)
class LinearModel:
    """x = [theta (rad), dtheta (rad/s)], u [N m]; A (12, 12), B (12, 6); the lift is the identity."""

    A: np.ndarray
    B: np.ndarray
    state_dependent_input = False

    def input_matrix(self, z: np.ndarray) -> np.ndarray:
        return self.B

    @property
    def C(self) -> np.ndarray:
        return np.eye(self.A.shape[0])

    @property
    def d(self) -> int:
        return self.A.shape[0]

    def lift(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x, float)

    @classmethod
    def fit(cls, frame: pd.DataFrame) -> "LinearModel":
        """Least squares over every pair of consecutive steps of one trajectory in ``frame``."""
        s = data.window_starts(frame.traj.to_numpy(), 2)
        x = frame[data.THETA + data.DTHETA].to_numpy(float)
        u = frame[data.TORQUE].to_numpy(float)
        Z = np.hstack([x[s], u[s]])
        K = np.linalg.lstsq(Z, x[s + 1], rcond=None)[0]
        n = x.shape[1]
        return cls(np.ascontiguousarray(K[:n].T), np.ascontiguousarray(K[n:].T))
