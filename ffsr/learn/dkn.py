"""DKN (eqs. 17-19): deep Koopman model z = [x; Phi(x)], z(k+1) = A z(k) + B(z) u(k), x = C z.

x = [theta (rad), dtheta (rad/s)] (12), u (6) [N m]. Inside the module the state part of z is x / x_scale
and u enters as u / u_scale (scale only, no centring), so the exported physical-unit model
A_phys = S A S^-1, B_phys = S B / u_scale with S = diag(x_scale, 1) is exactly linear and bias-free.
The encoder centres its input itself; it is a ResNet (residual blocks h <- h + act(W h + b), ReLU as eq. 17
by default) with a bias-free output layer. A starts at the identity and B at zero, or their x-block at the
least-squares DMDc fit (``init_from``); B's rows are trained in the scaled units, or in units of the fit's rows
(``rows_from``: B = diag(B_rows) B~, so that one Adam step moves every row by the same share of its size).
d = 12 is no lifting: no encoder, A and B alone.

The input matrix is the paper's constant B (``input="constant"``), or state-dependent,
B(z) = B + G(theta) (``input="network"``): G a tanh MLP of the standardised joint angles, (d, 6), zero at
the start. The joints accelerate by H*(theta)^-1 u, and H* varies several-fold over the workspace: a
constant B cannot carry that at any d (docs/learning.md).

Objectives (``objective``), over S = ``horizon`` predicted steps from each window start:
- ``paper``: eq. 19, alpha1 sum_i ||z(k+i) - z_hat(k+i)||^2 + alpha2 sum_i ||x(k+i) - C z_hat(k+i)||^2;
- ``state``: sum_i gamma^(i-1) ||x(k+i) - C z_hat(k+i)||^2, the predicted state only (``discount`` gamma);
- ``relative``: eq. 19 with the Phi part of the lifted term divided by the lifted state's energy
  sum_i ||Phi(x(k+i))||^2, so that shrinking Phi no longer lowers the loss.
The lifted term of ``paper`` is quadratic in Phi's scale, so a Phi that shrinks lowers it: the paper's
objective drifts to the no-lifting model (the metrics report Phi's RMS and the x-rows' coupling to Phi).
"""
from __future__ import annotations

import lightning as L
import numpy as np
import torch
from torch import nn

from ffsr.learn import exact
from ffsr.learn.fit import adam

N_X, N_U = 12, 6
ACTIVATIONS = {"relu": torch.relu, "silu": nn.functional.silu, "tanh": torch.tanh}
OBJECTIVES = ("paper", "state", "relative")


class ResidualBlock(nn.Module):
    def __init__(self, width: int, activation: str = "relu"):
        super().__init__()
        self.lin = exact.Linear(width, width)
        self.act = ACTIVATIONS[activation]

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        return h + self.act(self.lin(h))


class Encoder(nn.Module):
    """Phi: R^12 -> R^(d-12)."""

    def __init__(self, n_out: int, blocks: int, width: int, activation: str = "relu"):
        super().__init__()
        self.inp = exact.Linear(N_X, width)
        self.blocks = nn.Sequential(*[ResidualBlock(width, activation) for _ in range(blocks)])
        self.out = exact.Linear(width, n_out, bias=False)
        self.act = ACTIVATIONS[activation]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(self.blocks(self.act(self.inp(x))))


class InputNetwork(nn.Module):
    """G(theta): the state-dependent part of the input matrix, (d, 6) in the module's scaled units; a tanh
    MLP of the standardised joint angles whose last layer starts at zero (B(z) = B at the start)."""

    def __init__(self, d: int, width: int):
        super().__init__()
        self.d = d
        self.net = nn.Sequential(exact.Linear(6, width), nn.Tanh(), exact.Linear(width, width), nn.Tanh(),
                                 exact.Linear(width, d * N_U))
        with torch.no_grad():
            self.net[-1].weight.zero_()
            self.net[-1].bias.zero_()

    def forward(self, theta_std: torch.Tensor) -> torch.Tensor:
        return self.net(theta_std).view(*theta_std.shape[:-1], self.d, N_U)


class DKN(L.LightningModule):
    def __init__(self, *, d: int, blocks: int, width: int, horizon: int, alpha1: float, alpha2: float,
                 lr: float, x_mean: list[float], x_scale: list[float], u_scale: list[float], weight_decay: float,
                 objective: str = "paper", discount: float = 1.0, activation: str = "relu",
                 input: str = "constant", input_width: int = 128, schedule: str = "constant",
                 max_epochs: int = 1):
        """x_mean, x_scale (12,) and u_scale (6,): train-split mean and std of x and std of u."""
        super().__init__()
        self.save_hyperparameters()
        self.encoder = Encoder(d - N_X, blocks, width, activation) if d > N_X else None
        self.A = exact.Linear(d, d, bias=False)
        self.B = exact.Linear(N_U, d, bias=False)
        with torch.no_grad():
            self.A.weight.copy_(torch.eye(d))
            self.B.weight.zero_()
        self.G = InputNetwork(d, input_width) if input == "network" else None
        self.register_buffer("x_mean", torch.tensor(x_mean, dtype=torch.float32))
        self.register_buffer("x_scale", torch.tensor(x_scale, dtype=torch.float32))
        self.register_buffer("u_scale", torch.tensor(u_scale, dtype=torch.float32))
        self.register_buffer("B_rows", torch.ones(d, dtype=torch.float32))
        self.register_buffer("discounts", torch.tensor([discount ** i for i in range(horizon)], dtype=torch.float32))

    def scaled_input(self, B_x: np.ndarray) -> np.ndarray:
        """The x-rows (12, 6) of the module's input matrix (scaled units) of a physical-unit B_x [per N m]."""
        s = self.x_scale.double().numpy()
        return B_x * self.u_scale.double().numpy()[None, :] / s[:, None]

    def init_from(self, A_x: np.ndarray, B_x: np.ndarray) -> None:
        """Start the x-block of A and B at a physical-unit linear model x+ = A_x x + B_x u (the DMDc fit)."""
        s = self.x_scale.double().numpy()
        with torch.no_grad():
            self.A.weight[:N_X, :N_X] = torch.as_tensor(A_x * s[None, :] / s[:, None], dtype=torch.float32)
            self.B.weight[:N_X] = torch.as_tensor(self.scaled_input(B_x) / self.B_rows[:N_X, None].double().numpy(),
                                                  dtype=torch.float32)

    def rows_from(self, B_x: np.ndarray) -> None:
        """Train B's x-rows in units of the RMS of a physical-unit B_x's rows (the DMDc fit): B = diag(r) B~, B~ the
        parameter. Adam moves every entry by about its learning rate a step, whatever the entry's size; B's position
        rows are about dT/2 times its rate rows, 1e-4 in the scaled units against Adam's 1e-3 steps, so in the
        scaled units they are noise. In these units a step is the same share of every row."""
        rms = np.sqrt((self.scaled_input(B_x) ** 2).mean(1))
        with torch.no_grad():
            self.B_rows[:N_X] = torch.as_tensor(rms, dtype=torch.float32)

    def on_load_checkpoint(self, checkpoint: dict) -> None:
        """A checkpoint without ``B_rows`` holds a B trained in the scaled units: its rows' units are ones."""
        checkpoint["state_dict"].setdefault("B_rows", torch.ones(self.hparams.d, dtype=torch.float32))

    # -- model ----------------------------------------------------------------------------------
    def lift(self, x: torch.Tensor) -> torch.Tensor:
        """z (scaled) of physical states x (..., 12)."""
        xs = x / self.x_scale
        if self.encoder is None:
            return xs
        return torch.cat([xs, self.encoder((x - self.x_mean) / self.x_scale)], dim=-1)

    def step(self, z: torch.Tensor, us: torch.Tensor) -> torch.Tensor:
        """z(k+1) from z(k) and the scaled input u / u_scale (eq. 18 one step at a time, B at z(k))."""
        zn = self.A(z) + self.B(us) * self.B_rows
        if self.G is not None:
            theta_std = (z[..., :6] * self.x_scale[:6] - self.x_mean[:6]) / self.x_scale[:6]
            zn = zn + exact.matvec(self.G(theta_std), us)
        return zn

    def rollout(self, z0: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        """z_hat(k+1..k+S) (B, S, d) from z(k) (B, d) and physical u(k..k+S-1) (B, S, 6), eq. 18."""
        us = u / self.u_scale
        z, out = z0, []
        for i in range(u.shape[1]):
            z = self.step(z, us[:, i])
            out.append(z)
        return torch.stack(out, dim=1)

    def predict_x(self, x0: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        """Physical x_hat(k+1..k+S) (B, S, 12) from x(k) and u(k..k+S-1)."""
        return self.rollout(self.lift(x0), u)[..., :N_X] * self.x_scale

    # -- training -------------------------------------------------------------------------------
    def _loss(self, batch) -> dict[str, torch.Tensor]:
        x, u = batch                                  # (B, S+1, 12), (B, S, 6)
        hp = self.hparams
        if hp.objective == "state":                   # only the start is encoded
            z_hat = self.rollout(self.lift(x[:, 0]), u)
            err_x = (x[:, 1:] / self.x_scale - z_hat[..., :N_X]).pow(2)
            state = (err_x.sum(-1) * self.discounts).sum(-1).mean()
            return {"loss": state, "state": state, "rmse": self._rmse(err_x)}
        z = self.lift(x)                              # every state encoded once
        z_hat = self.rollout(z[:, 0], u)
        err_x = (x[:, 1:] / self.x_scale - z_hat[..., :N_X]).pow(2)
        rmse = self._rmse(err_x)
        lifted = (z[:, 1:] - z_hat).pow(2).sum((-1, -2)).mean()
        state = err_x.sum((-1, -2)).mean()
        if hp.objective == "relative":
            phi = z[:, 1:, N_X:]
            lifted = (phi - z_hat[..., N_X:]).pow(2).sum((-1, -2)).mean() / phi.pow(2).sum((-1, -2)).mean()
        return {"loss": hp.alpha1 * lifted + hp.alpha2 * state, "lifted": lifted, "state": state, "rmse": rmse}

    def _rmse(self, err_x_scaled_sq: torch.Tensor) -> torch.Tensor:
        """RMSE of x in physical units over the predicted steps (Table 4's metric), no gradient."""
        with torch.no_grad():
            return exact.sqrt((err_x_scaled_sq * self.x_scale.pow(2)).sum(-1).mean())

    def training_step(self, batch, batch_idx):
        parts = self._loss(batch)
        for k, v in parts.items():
            self.log(f"train/{k}", v, on_step=False, on_epoch=True, batch_size=len(batch[0]))
        return parts["loss"]

    def validation_step(self, batch, batch_idx):
        parts = self._loss(batch)
        for k, v in parts.items():
            self.log(f"val/{k}", v, batch_size=len(batch[0]))
        self.log("val/log_loss", exact.log(parts["loss"]), batch_size=len(batch[0]))
        self.log("val/log_rmse", exact.log(parts["rmse"]), batch_size=len(batch[0]))

    def configure_optimizers(self):
        opt = adam(self.parameters(), self.hparams.lr, self.hparams.weight_decay)
        if self.hparams.schedule != "cosine":
            return opt
        return {"optimizer": opt,
                "lr_scheduler": torch.optim.lr_scheduler.CosineAnnealingLR(opt, self.hparams.max_epochs)}

    # -- physical-unit matrices -----------------------------------------------------------------
    def physical_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A (d, d), B (d, 6) [per N m], C (12, d) for z = [x; Phi(x)] with x in rad, rad/s."""
        d = self.hparams.d
        S = np.ones(d)
        S[:N_X] = self.x_scale.numpy()
        A = self.A.weight.detach().double().numpy()
        B = self.B.weight.detach().double().numpy() * self.B_rows.double().numpy()[:, None]
        A_phys = S[:, None] * A / S[None, :]
        B_phys = S[:, None] * B / self.u_scale.double().numpy()[None, :]
        C = np.zeros((N_X, d))
        C[:, :N_X] = np.eye(N_X)
        return A_phys, B_phys, C

    @torch.no_grad()
    def lift_diagnostics(self, x: torch.Tensor) -> dict:
        """Whether the lifting is used: Phi's RMS beside the scaled state's (x / x_scale) over states x, and the
        Frobenius norm of the block of A that feeds Phi into the x-rows (scaled units)."""
        z = self.lift(x)
        out = {"x_scaled_rms": float(exact.sqrt(z[..., :N_X].pow(2).mean()))}
        if self.encoder is not None:
            out |= {"phi_rms": float(exact.sqrt(z[..., N_X:].pow(2).mean())),
                    "coupling_norm": float(exact.sqrt(self.A.weight[:N_X, N_X:].pow(2).sum()))}
        return out
