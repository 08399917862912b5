"""Plain-numpy exports of the trained networks for the controllers: no torch, no Lightning at run time.

Batch-1 float32 inference (measured by ``python -m pipelines.benchmark learn``). Files: ``den.npz`` /
``dkn.npz`` beside ``model.ckpt``.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ffsr import artifacts as A
from ffsr.io import InputDataError, require_file


def _linears(seq) -> list:
    import torch

    return [m for m in seq.modules() if isinstance(m, torch.nn.Linear)]


@dataclass
class ExportedDEN:
    """Psi(Q, theta) (3, 6) [m/rad], world frame, from float32 weights."""

    weights: list[np.ndarray]
    biases: list[np.ndarray]
    in_mean: np.ndarray
    in_std: np.ndarray
    dt: float

    def __post_init__(self):
        # fold the input normalisation into the first layer: W (x - m) / s + b = (W / s) x + (b - W m / s)
        W0 = self.weights[0].astype(np.float64)
        scaled = W0 / self.in_std.astype(np.float64)
        self._W0 = scaled.astype(np.float32)
        self._b0 = (self.biases[0] - scaled @ self.in_mean.astype(np.float64)).astype(np.float32)

    @classmethod
    def from_module(cls, den) -> "ExportedDEN":
        lins = _linears(den.net)
        return cls([l.weight.detach().numpy().astype(np.float32) for l in lins],
                   [l.bias.detach().numpy().astype(np.float32) for l in lins],
                   den.in_mean.numpy().astype(np.float32), den.in_std.numpy().astype(np.float32),
                   float(den.hparams.dt))

    def psi(self, quat: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Psi for base quaternion quat (4, xyzw) and joint angles theta (6,) [rad]."""
        h = self._W0 @ np.concatenate([quat, theta]).astype(np.float32) + self._b0
        for W, b in zip(self.weights[1:], self.biases[1:]):
            np.expm1(h, out=h, where=h < 0)  # ELU of the previous hidden layer
            h = W @ h + b
        return h.astype(np.float64).reshape(3, 6)

    def save(self, path: Path) -> None:
        np.savez(path, n=len(self.weights), in_mean=self.in_mean, in_std=self.in_std, dt=self.dt,
                 **{f"W{i}": W for i, W in enumerate(self.weights)},
                 **{f"b{i}": b for i, b in enumerate(self.biases)})

    @classmethod
    def load(cls, path: Path) -> "ExportedDEN":
        z = np.load(path, allow_pickle=False)
        n = int(z["n"])
        return cls([z[f"W{i}"] for i in range(n)], [z[f"b{i}"] for i in range(n)], z["in_mean"], z["in_std"],
                   float(z["dt"]))


@dataclass
class ExportedDKN:
    """Lift z = [x; Phi(x)] (d,) of x = [theta, dtheta] (rad, rad/s) and the physical A, B, C
    (a constant-input ``ffsr.interfaces.LiftedModel``)."""

    state_dependent_input = False

    w_in: np.ndarray
    b_in: np.ndarray
    w_blocks: list[np.ndarray]
    b_blocks: list[np.ndarray]
    w_out: np.ndarray
    x_mean: np.ndarray
    x_scale: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray

    def __post_init__(self):
        scaled = self.w_in.astype(np.float64) / self.x_scale.astype(np.float64)
        self._W0 = scaled.astype(np.float32)
        self._b0 = (self.b_in - scaled @ self.x_mean.astype(np.float64)).astype(np.float32)

    @classmethod
    def from_module(cls, dkn) -> "ExportedDKN":
        f32 = lambda t: t.detach().numpy().astype(np.float32)  # noqa: E731
        enc = dkn.encoder
        A, B, C = dkn.physical_matrices()
        return cls(f32(enc.inp.weight), f32(enc.inp.bias), [f32(b.lin.weight) for b in enc.blocks],
                   [f32(b.lin.bias) for b in enc.blocks], f32(enc.out.weight),
                   dkn.x_mean.numpy().astype(np.float32), dkn.x_scale.numpy().astype(np.float32), A, B, C)

    @property
    def d(self) -> int:
        return self.A.shape[0]

    def phi(self, x: np.ndarray) -> np.ndarray:
        h = self._W0 @ x.astype(np.float32) + self._b0
        np.maximum(h, 0, out=h)
        for W, b in zip(self.w_blocks, self.b_blocks):
            g = W @ h + b
            np.maximum(g, 0, out=g)
            h += g
        return self.w_out @ h

    def lift(self, x: np.ndarray) -> np.ndarray:
        """z (d,) float64 in physical units: x itself, then Phi(x)."""
        return np.concatenate([x, self.phi(x).astype(np.float64)])

    def input_matrix(self, z: np.ndarray) -> np.ndarray:
        return self.B

    def save(self, path: Path) -> None:
        np.savez(path, w_in=self.w_in, b_in=self.b_in, w_out=self.w_out, x_mean=self.x_mean,
                 x_scale=self.x_scale, A=self.A, B=self.B, C=self.C, n=len(self.w_blocks),
                 **{f"W{i}": W for i, W in enumerate(self.w_blocks)},
                 **{f"b{i}": b for i, b in enumerate(self.b_blocks)})

    @classmethod
    def load(cls, path: Path) -> "ExportedDKN":
        z = np.load(path, allow_pickle=False)
        n = int(z["n"])
        return cls(z["w_in"], z["b_in"], [z[f"W{i}"] for i in range(n)], [z[f"b{i}"] for i in range(n)],
                   z["w_out"], z["x_mean"], z["x_scale"], z["A"], z["B"], z["C"])


def _load(cls, path: Path, what: str):
    try:
        return cls.load(path)
    except Exception as e:
        raise InputDataError(f"{path}: not a readable {what} export ({type(e).__name__}: {e})") from None


def load_den(out: A.PathLike, layers: int) -> ExportedDEN:
    """The DEN export of ``train_den den.hidden_layers=<layers>`` under ``out``; one-line errors."""
    return _load(ExportedDEN, require_file(A.den_dir(out, layers) / "den.npz", f"train_den den.hidden_layers={layers}"),
                 "DEN")


def load_dkn(out: A.PathLike, d: int) -> ExportedDKN:
    """The DKN export (lift, physical A, B, C) of ``train_dkn dkn.d=<d>`` under ``out``; one-line errors."""
    return _load(ExportedDKN, require_file(A.dkn_dir(out, d) / "dkn.npz", f"train_dkn dkn.d={d}"), "DKN")
