"""Error and effort metrics, numpy only (no torch): the learning tables and, later, the closed loop.

Every function takes arrays whose last axis is the vector whose norm is taken, time (or samples) on
the leading axes.
"""
from __future__ import annotations

import numpy as np


def rmse(err: np.ndarray) -> float:
    """Eq. 29: sqrt(mean_k ||eps(k)||^2) over all leading axes, eps the last axis."""
    err = np.asarray(err, float)
    return float(np.sqrt(np.mean(np.sum(err ** 2, axis=-1))))
