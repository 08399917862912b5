"""The Grunwald-Letnikov operator (eqs. 7-9) with finite memory, and the terminal fractional-order terms.

D^r y(k) = dT^(-r) sum_{j=0}^{L} w_j y(k - j),  w_0 = 1,  w_j = w_(j-1) (1 - (r + 1) / j)

(w_j = (-1)^j binom(r, j), eq. 8, by recurrence). The controllers use r = alpha - 1 = -0.5: a fractional
*integral* of order 0.5, whose weights decay like j^(-0.5) / Gamma(0.5) and never sum to a limit, so the
memory L sets how far back the error still counts (docs/control.md). Samples before the start are zero.
"""
from __future__ import annotations

import numpy as np

from ffsr.config import FractionalSettings


def gl_weights(r: float, memory: int) -> np.ndarray:
    """w_0 .. w_L (memory + 1 values) of the GL difference of order r, without the dT^(-r) factor."""
    j = np.arange(1, memory + 1, dtype=float)
    return np.concatenate([[1.0], np.cumprod(1.0 - (r + 1.0) / j)])


def signed_power(e: np.ndarray, lam: float) -> np.ndarray:
    """[e]^lambda = sign(e) |e|^lambda, element-wise (the paper's notation)."""
    return np.sign(e) * np.abs(e) ** lam


class FractionalMemory:
    """D^r of a vector signal over its last ``memory`` + 1 samples, pushed once per period dT [s].

    ``value(lag)`` is D^r y(k - lag) for the newest sample y(k) (lag 0) or the one before (lag 1), the
    D^(alpha-1)[e(k)] and D^(alpha-1)[e(k-1)] of eqs. 25 and 31. ``ahead(future)`` continues the sum over
    predicted samples y(k+1), ... (the fixed-point handling of the horizon).
    """

    def __init__(self, r: float, memory: int, dt: float, dim: int):
        self.weights = gl_weights(r, memory) * dt ** (-r)
        self._wr = self.weights[::-1].copy()        # oldest-first, to dot with a time-ordered window
        self.n = memory + 2                          # the window holds y(k - memory - 1) .. y(k)
        self.dim = dim
        self.reset()

    def reset(self) -> None:
        # every sample is written twice, at p and p + n, so the last n samples are always contiguous
        self._buf = np.zeros((2 * self.n, self.dim))
        self._p = self.n - 1

    def push(self, y: np.ndarray) -> None:
        self._p = (self._p + 1) % self.n
        self._buf[self._p] = y
        self._buf[self._p + self.n] = y

    def window(self) -> np.ndarray:
        """(memory + 2, dim) samples y(k - memory - 1) .. y(k), oldest first."""
        return self._buf[self._p + 1:self._p + 1 + self.n]

    def value(self, lag: int = 0) -> np.ndarray:
        """D^r y(k - lag), lag 0 or 1, (dim,)."""
        w = self.window()
        return self._wr @ (w[1:] if lag == 0 else w[:-1])

    def ahead(self, future: np.ndarray) -> np.ndarray:
        """D^r y(k + i) for i = 0 .. len(future), (len(future) + 1, dim), the samples after y(k) taken
        from ``future`` (len(future), dim)."""
        seq = np.vstack([self.window()[1:], future])
        L = len(self._wr)
        return np.stack([self._wr @ seq[i:i + L] for i in range(len(future) + 1)])


class TFOTerms:
    """The fractional terms xi D^(alpha-1)[e]^lambda of the TFO variable (eq. 25) and of eqs. 31-32.

    ``push(e)`` once per step with the newest error e(k) (12,); then ``current()`` is
    xi D^(alpha-1)[e(k)]^lambda and ``delayed()`` is xi D^(alpha-1)[e(k-1)]^lambda.
    """

    def __init__(self, s: FractionalSettings, dt: float):
        self.xi, self.lam = np.asarray(s.xi, float), s.lam
        self.memory = FractionalMemory(s.alpha - 1.0, s.gl_memory, dt, len(self.xi))

    def reset(self) -> None:
        self.memory.reset()

    def push(self, e: np.ndarray) -> None:
        self.memory.push(signed_power(e, self.lam))

    def current(self) -> np.ndarray:
        return self.xi * self.memory.value(0)

    def delayed(self) -> np.ndarray:
        return self.xi * self.memory.value(1)

    def ahead(self, e_future: np.ndarray) -> np.ndarray:
        """xi D^(alpha-1)[e(k + i)]^lambda for i = 0 .. len(e_future) from predicted errors e(k+1), ..."""
        return self.xi * self.memory.ahead(signed_power(e_future, self.lam))
