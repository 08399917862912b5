"""A lifted model's input-to-state matrix CB (12 x 6) read as the controllers read it: its position rows (rad per
N m) against its rate rows (rad/s per N m), which on the plant stand in the ratio dT / 2, and its conditioning
(DK-FOSMC inverts CB, eq. 31). With a reference CB (the least-squares fit's, or the nominal robot's), each block's
relative error against it."""
from __future__ import annotations

import numpy as np


def input_blocks(cb: np.ndarray, reference: np.ndarray | None = None) -> dict:
    """position_norm, rate_norm (Frobenius), position_to_rate, sigma_min, condition; with ``reference``,
    position_error and rate_error: ||block - reference's|| / ||reference's||."""
    n = cb.shape[0] // 2
    sv = np.linalg.svd(cb, compute_uv=False)
    out = {"position_norm": float(np.linalg.norm(cb[:n])), "rate_norm": float(np.linalg.norm(cb[n:])),
           "position_to_rate": float(np.linalg.norm(cb[:n]) / np.linalg.norm(cb[n:])),
           "sigma_min": float(sv[-1]), "condition": float(sv[0] / sv[-1])}
    if reference is not None:
        out |= {f"{name}_error": float(np.linalg.norm(cb[rows] - reference[rows]) / np.linalg.norm(reference[rows]))
                for name, rows in (("position", slice(0, n)), ("rate", slice(n, None)))}
    return out
