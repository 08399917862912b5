"""Plain-numpy exports of the trained networks for the controllers: no torch, no Lightning at run time.

Batch-1 float32 inference (measured by ``python -m pipelines.benchmark learn``). Files: ``den.npz`` /
``dkn.npz`` beside ``model.ckpt``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ffsr import artifacts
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
        self._layers = [(self._W0, self._b0), *zip(self.weights[1:], self.biases[1:])]
        self._bufs = _buffers(self._layers)

    @classmethod
    def from_module(cls, den) -> "ExportedDEN":
        lins = _linears(den.net)
        return cls([l.weight.detach().numpy().astype(np.float32) for l in lins],
                   [l.bias.detach().numpy().astype(np.float32) for l in lins],
                   den.in_mean.numpy().astype(np.float32), den.in_std.numpy().astype(np.float32),
                   float(den.hparams.dt))

    def psi(self, quat: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Psi for base quaternion quat (4, xyzw) and joint angles theta (6,) [rad]."""
        x, hidden, tmp = self._bufs
        x[:4], x[4:] = quat, theta                       # cast to float32 in place
        h = x
        for i, (W, b) in enumerate(self._layers):
            if i:   # ELU of the previous hidden layer, max(h, 0) + expm1(min(h, 0)): no temporaries
                np.minimum(h, 0, out=tmp)
                np.expm1(tmp, out=tmp)
                np.maximum(h, 0, out=h)
                np.add(h, tmp, out=h)
            h = np.matmul(W, h, out=hidden[i])
            np.add(h, b, out=h)
        return h.astype(np.float64).reshape(3, 6)

    def save(self, path: Path) -> None:
        np.savez(path, kind="den", n=len(self.weights), in_mean=self.in_mean, in_std=self.in_std, dt=self.dt,
                 **{f"W{i}": W for i, W in enumerate(self.weights)},
                 **{f"b{i}": b for i, b in enumerate(self.biases)})

    @classmethod
    def load(cls, path: Path) -> "ExportedDEN":
        z = np.load(path, allow_pickle=False)
        n = int(z["n"])
        return cls([z[f"W{i}"] for i in range(n)], [z[f"b{i}"] for i in range(n)], z["in_mean"], z["in_std"],
                   float(z["dt"]))


def _buffers(layers) -> tuple[np.ndarray, list[np.ndarray], np.ndarray]:
    """float32 work arrays of a batch-1 MLP: its input, each layer's output, one temporary of the widest
    hidden layer. Inference writes into them instead of allocating (the closed loop's working set stays
    small; an export is used by one thread at a time)."""
    return (np.empty(layers[0][0].shape[1], np.float32), [np.empty(W.shape[0], np.float32) for W, _ in layers],
            np.empty(max(W.shape[0] for W, _ in layers), np.float32))


def _mlp_np(x: np.ndarray, weights, biases, act) -> np.ndarray:
    """float32 MLP on one input (n,) or a batch (N, n): act after every layer but the last."""
    h = x.astype(np.float32)
    for i, (W, b) in enumerate(zip(weights, biases)):
        h = (W @ h if h.ndim == 1 else h @ W.T) + b
        if i < len(weights) - 1:
            h = act(h)
    return h


def _relu(h: np.ndarray) -> np.ndarray:
    return np.maximum(h, 0)


def _silu(h: np.ndarray) -> np.ndarray:
    return h / (1.0 + np.exp(-h))


# module-level functions, not lambdas: an export travels to the Monte Carlo workers by pickle
_NP_ACT = {"relu": _relu, "tanh": np.tanh, "silu": _silu}


@dataclass
class ExportedDKN:
    """Lift z = [x; Phi(x)] (d,) of x = [theta, dtheta] (rad, rad/s) and the physical A, B, C: an
    ``ffsr.interfaces.LiftedModel``. With an input network (``g_weights``) the input matrix depends on the
    state, B(z) = B + G(theta); its standardisation and the physical units are folded into the first and last
    layers. d = 12 has no encoder (``w_in`` empty). ``lift``/``input_matrix`` take one state or a batch."""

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
    activation: str = "relu"
    g_weights: list[np.ndarray] = field(default_factory=list)
    g_biases: list[np.ndarray] = field(default_factory=list)

    def __post_init__(self):
        scaled = self.w_in.astype(np.float64) / self.x_scale.astype(np.float64)
        self._W0 = scaled.astype(np.float32)
        self._b0 = (self.b_in - scaled @ self.x_mean.astype(np.float64)).astype(np.float32)
        self._act = _NP_ACT[self.activation]
        if len(self.w_in):
            self._bufs = _buffers([(self._W0, self._b0), *zip(self.w_blocks, self.b_blocks),
                                   (self.w_out, None)])

    @property
    def state_dependent_input(self) -> bool:
        return bool(self.g_weights)

    @classmethod
    def from_module(cls, dkn) -> "ExportedDKN":
        import torch

        f32 = lambda t: t.detach().numpy().astype(np.float32)  # noqa: E731
        enc = dkn.encoder
        A, B, C = dkn.physical_matrices()
        x_mean, x_scale = dkn.x_mean.numpy().astype(np.float32), dkn.x_scale.numpy().astype(np.float32)
        if enc is None:
            none = np.zeros((0, 12), np.float32)
            parts = (none, np.zeros(0, np.float32), [], [], np.zeros((0, 0), np.float32))
        else:
            parts = (f32(enc.inp.weight), f32(enc.inp.bias), [f32(b.lin.weight) for b in enc.blocks],
                     [f32(b.lin.bias) for b in enc.blocks], f32(enc.out.weight))
        g_w, g_b = [], []
        if dkn.G is not None:
            lins = [m for m in dkn.G.net if isinstance(m, torch.nn.Linear)]
            g_w = [l.weight.detach().double().numpy() for l in lins]
            g_b = [l.bias.detach().double().numpy() for l in lins]
            m, s = x_mean[:6].astype(np.float64), x_scale[:6].astype(np.float64)
            g_b[0] = g_b[0] - g_w[0] @ (m / s)              # theta_std = (theta - m) / s, folded in
            g_w[0] = g_w[0] / s[None, :]
            S = np.ones(dkn.hparams.d)
            S[:12] = x_scale
            fold = (S[:, None] / dkn.u_scale.double().numpy()[None, :]).ravel()   # to physical rows, per N m
            g_w[-1], g_b[-1] = g_w[-1] * fold[:, None], g_b[-1] * fold
            g_w, g_b = [w.astype(np.float32) for w in g_w], [b.astype(np.float32) for b in g_b]
        return cls(*parts, x_mean, x_scale, A, B, C, dkn.hparams.activation, g_w, g_b)

    @property
    def d(self) -> int:
        return self.A.shape[0]

    def phi(self, x: np.ndarray) -> np.ndarray:
        """Phi(x) (d - 12,) float32, or (N, d - 12) for a batch (N, 12)."""
        x32 = x.astype(np.float32)
        if x32.ndim > 1:
            h = self._act(x32 @ self._W0.T + self._b0)
            for W, b in zip(self.w_blocks, self.b_blocks):
                h = h + self._act(h @ W.T + b)
            return h @ self.w_out.T
        if self.activation != "relu":
            h = self._act(self._W0 @ x32 + self._b0)
            for W, b in zip(self.w_blocks, self.b_blocks):
                h = h + self._act(W @ h + b)
            return self.w_out @ h
        return self._phi_relu(x32).copy()

    def _phi_relu(self, x: np.ndarray) -> np.ndarray:
        """Phi(x) of one state with ReLU into the work arrays (the returned array is one of them)."""
        _, out, tmp = self._bufs
        h = np.matmul(self._W0, x, out=out[0])
        np.add(h, self._b0, out=h)
        np.maximum(h, 0, out=h)
        t = tmp[:len(h)]
        for W, b in zip(self.w_blocks, self.b_blocks):     # residual blocks h + relu(W h + b)
            np.matmul(W, h, out=t)
            np.add(t, b, out=t)
            np.maximum(t, 0, out=t)
            np.add(h, t, out=h)
        return np.matmul(self.w_out, h, out=out[-1])

    def lift(self, x: np.ndarray) -> np.ndarray:
        """z (d,) float64 in physical units: x itself, then Phi(x); (N, d) for a batch (N, 12)."""
        if not len(self.w_in):
            return np.asarray(x, float)
        if np.ndim(x) > 1:
            return np.hstack([x, self.phi(x).astype(np.float64)])
        if self.activation != "relu":
            return np.concatenate([x, self.phi(x).astype(np.float64)])
        xb = self._bufs[0]
        xb[:] = x
        z = np.empty(self.d)
        z[:12] = x
        z[12:] = self._phi_relu(xb)
        return z

    def input_matrix(self, z: np.ndarray) -> np.ndarray:
        """B(z) (d, 6) [per N m], or (N, d, 6) for a batch of states; B itself without an input network."""
        if not self.g_weights:
            return self.B
        g = _mlp_np(np.asarray(z)[..., :6], self.g_weights, self.g_biases, np.tanh)
        return self.B + g.reshape(*np.shape(z)[:-1], self.d, 6)

    def save(self, path: Path) -> None:
        np.savez(path, kind="dkn", activation=self.activation, w_in=self.w_in, b_in=self.b_in, w_out=self.w_out,
                 x_mean=self.x_mean, x_scale=self.x_scale, A=self.A, B=self.B, C=self.C, n=len(self.w_blocks),
                 n_g=len(self.g_weights),
                 **{f"W{i}": W for i, W in enumerate(self.w_blocks)},
                 **{f"b{i}": b for i, b in enumerate(self.b_blocks)},
                 **{f"gW{i}": W for i, W in enumerate(self.g_weights)},
                 **{f"gb{i}": b for i, b in enumerate(self.g_biases)})

    @classmethod
    def load(cls, path: Path) -> "ExportedDKN":
        z = np.load(path, allow_pickle=False)
        n, n_g = int(z["n"]), int(z["n_g"]) if "n_g" in z else 0
        return cls(z["w_in"], z["b_in"], [z[f"W{i}"] for i in range(n)], [z[f"b{i}"] for i in range(n)],
                   z["w_out"], z["x_mean"], z["x_scale"], z["A"], z["B"], z["C"],
                   str(z["activation"]) if "activation" in z else "relu",
                   [z[f"gW{i}"] for i in range(n_g)], [z[f"gb{i}"] for i in range(n_g)])


def _load(cls, path: Path, what: str):
    try:
        with np.load(path, allow_pickle=False) as z:
            kind = str(z["kind"]) if "kind" in z else what.lower()
    except Exception as e:
        raise InputDataError(f"{path}: not a readable {what} export ({type(e).__name__}: {e})") from None
    if kind != what.lower():
        raise InputDataError(f"{path}: a {kind.upper()} export, not a {what} one (rerun the stage that writes it)")
    try:
        return cls.load(path)
    except Exception as e:
        raise InputDataError(f"{path}: not a readable {what} export ({type(e).__name__}: {e})") from None


def load_den(out: artifacts.PathLike, layers: int, seed: int = 0) -> ExportedDEN:
    """The DEN export of ``train_den den.hidden_layers=<layers> train.seed=<seed>`` under ``out``; one-line errors."""
    producer = f"train_den den.hidden_layers={layers}" + (f" train.seed={seed}" if seed else "")
    path = artifacts.model_dir(out, artifacts.seeded(artifacts.den_name(layers), seed)) / "den.npz"
    return _load(ExportedDEN, require_file(path, producer), "DEN")


def load_dkn(out: artifacts.PathLike, d: int, name: str | None = None, producer: str | None = None) -> ExportedDKN:
    """The DKN export (lift, physical A, B(z), C) of ``train_dkn dkn.d=<d>`` (or of the variant ``name``, written
    by ``producer``) under ``out``; one-line errors."""
    path = (artifacts.model_dir(out, name) if name else artifacts.dkn_dir(out, d)) / "dkn.npz"
    return _load(ExportedDKN, require_file(path, producer or f"train_dkn dkn.d={d}"), "DKN")
