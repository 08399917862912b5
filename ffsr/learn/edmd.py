"""EDMDc (Korda and Mezic 2018): a fixed dictionary of observables, A and B by least squares. numpy only.

z = g(x) = [x; psi(x)], z+ = A z + B u, x = C z (C picks x): the same lifted-linear form as the DKN, with
psi chosen by hand instead of learned. Dictionaries, on the train-split-standardised state s = (x - m) / sd:
- ``poly<k>``: every monomial of s of degree 2..k, and a constant (degree 2: 78 + 1 observables);
- ``rbf<n>``: n Gaussian bumps exp(-||s - c_j||^2 / (2 w^2)) at centres c_j drawn from the training states
  (seeded), w the median distance between centres, and a constant.
The constant observable lets A carry an affine drift. A, B minimise sum_k ||g(x_k+1) - A g(x_k) - B u_k||^2
over the training pairs (``numpy.linalg.lstsq``, a small cut-off on singular values).

pykoopman 1.2.1 provides the same (``EDMDc`` with polynomial and RBF observables), but it pins
numpy==1.26.0, scipy==1.11.2, scikit-learn==1.1.3, lightning==2.0.9 and torch==2.1.2 (a CUDA build), so it
cannot sit beside the pinned environment (docs/learning.md); the least squares is written once here.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ffsr import data

N_X = 12


@dataclass(frozen=True)
class Dictionary:
    """psi(x) of a batch x (N, 12) -> (N, n_psi), on the standardised state."""

    kind: str                      # "poly" or "rbf"
    mean: np.ndarray
    std: np.ndarray
    degree: int = 2
    centres: np.ndarray | None = None
    width: float = 1.0

    def __post_init__(self):
        # the monomials' factor indices, one (n_k, k) array per degree k: one fancy index per degree at call time
        terms = [np.array(list(itertools.combinations_with_replacement(range(N_X), k)))
                 for k in range(2, self.degree + 1)] if self.kind == "poly" else []
        object.__setattr__(self, "_terms", terms)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        s = (np.atleast_2d(x) - self.mean) / self.std
        ones = np.ones((len(s), 1))
        if self.kind == "poly":
            cols = []
            for t in self._terms:
                acc = s[:, t[:, 0]]
                for j in range(1, t.shape[1]):
                    acc = acc * s[:, t[:, j]]
                cols.append(acc)
            return np.hstack(cols + [ones])
        d2 = ((s[:, None, :] - self.centres[None]) ** 2).sum(-1)
        return np.hstack([np.exp(-d2 / (2.0 * self.width ** 2)), ones])


@dataclass(frozen=True)
class EDMDc:
    """A (d, d), B (d, 6) [per N m], C (12, d) in physical units; constant input matrix."""

    A: np.ndarray
    B: np.ndarray
    dictionary: Dictionary
    state_dependent_input = False

    @property
    def d(self) -> int:
        return self.A.shape[0]

    @property
    def C(self) -> np.ndarray:
        C = np.zeros((N_X, self.d))
        C[:, :N_X] = np.eye(N_X)
        return C

    def lift(self, x: np.ndarray) -> np.ndarray:
        """z = [x; psi(x)] for one state (12,) or a batch (N, 12)."""
        x = np.asarray(x, float)
        z = np.hstack([np.atleast_2d(x), self.dictionary(x)])
        return z[0] if x.ndim == 1 else z

    def input_matrix(self, z: np.ndarray) -> np.ndarray:
        return self.B

    @classmethod
    def fit(cls, train: pd.DataFrame, kind: str, size: int, seed: int = 0, rcond: float = 1e-10) -> "EDMDc":
        """Least squares over every pair of consecutive steps of one trajectory in ``train``; ``size`` is the
        polynomial degree (poly) or the number of centres (rbf)."""
        x = train[data.THETA + data.DTHETA].to_numpy(float)
        u = train[data.TORQUE].to_numpy(float)
        mean, std = x.mean(0), np.maximum(x.std(0), 1e-12)
        if kind == "poly":
            dictionary = Dictionary("poly", mean, std, degree=size)
        else:
            rng = np.random.default_rng(seed)
            centres = ((x[rng.choice(len(x), size, replace=False)] - mean) / std)
            dist = np.sqrt(((centres[:, None] - centres[None]) ** 2).sum(-1))
            dictionary = Dictionary("rbf", mean, std, centres=centres, width=float(np.median(dist[dist > 0])))
        s = data.window_starts(train.traj.to_numpy(), 2)
        g = np.hstack([x, dictionary(x)])
        K = np.linalg.lstsq(np.hstack([g[s], u[s]]), g[s + 1], rcond=rcond)[0]
        d = g.shape[1]
        return cls(np.ascontiguousarray(K[:d].T), np.ascontiguousarray(K[d:].T), dictionary)
