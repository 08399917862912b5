"""DKN (eqs. 17-19): deep Koopman model z = [x; Phi(x)], z(k+1) = A z(k) + B u(k), x = C z.

x = [theta (rad), dtheta (rad/s)] (12), u (6) [N m]. Inside the module the state part of z is x / x_scale
and u enters as u / u_scale (scale only, no centring), so the exported physical-unit model
A_phys = S A S^-1, B_phys = S B / u_scale with S = diag(x_scale, 1) is exactly linear and bias-free.
The encoder centres its input itself; it is a ReLU ResNet (residual blocks h <- h + ReLU(W h + b))
with a bias-free output layer, as eq. 17. A starts at the identity and B at zero.
"""
from __future__ import annotations

import lightning as L
import numpy as np
import torch
from torch import nn

from ffsr.learn.fit import adam

N_X, N_U = 12, 6


class ResidualBlock(nn.Module):
    def __init__(self, width: int):
        super().__init__()
        self.lin = nn.Linear(width, width)

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        return h + torch.relu(self.lin(h))


class Encoder(nn.Module):
    """Phi: R^12 -> R^(d-12)."""

    def __init__(self, n_out: int, blocks: int, width: int):
        super().__init__()
        self.inp = nn.Linear(N_X, width)
        self.blocks = nn.Sequential(*[ResidualBlock(width) for _ in range(blocks)])
        self.out = nn.Linear(width, n_out, bias=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(self.blocks(torch.relu(self.inp(x))))


class DKN(L.LightningModule):
    def __init__(self, *, d: int, blocks: int, width: int, horizon: int, alpha1: float, alpha2: float,
                 lr: float, x_mean: list[float], x_scale: list[float], u_scale: list[float], weight_decay: float):
        """x_mean, x_scale (12,) and u_scale (6,): train-split mean and std of x and std of u."""
        super().__init__()
        self.save_hyperparameters()
        self.encoder = Encoder(d - N_X, blocks, width)
        self.A = nn.Linear(d, d, bias=False)
        self.B = nn.Linear(N_U, d, bias=False)
        with torch.no_grad():
            self.A.weight.copy_(torch.eye(d))
            self.B.weight.zero_()
        self.register_buffer("x_mean", torch.tensor(x_mean, dtype=torch.float32))
        self.register_buffer("x_scale", torch.tensor(x_scale, dtype=torch.float32))
        self.register_buffer("u_scale", torch.tensor(u_scale, dtype=torch.float32))

    # -- model ----------------------------------------------------------------------------------
    def lift(self, x: torch.Tensor) -> torch.Tensor:
        """z (scaled) of physical states x (..., 12)."""
        return torch.cat([x / self.x_scale, self.encoder((x - self.x_mean) / self.x_scale)], dim=-1)

    def rollout(self, z0: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        """z_hat(k+1..k+S) (B, S, d) from z(k) (B, d) and physical u(k..k+S-1) (B, S, 6), eq. 18."""
        us = u / self.u_scale
        z, out = z0, []
        for i in range(u.shape[1]):
            z = self.A(z) + self.B(us[:, i])
            out.append(z)
        return torch.stack(out, dim=1)

    def predict_x(self, x0: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        """Physical x_hat(k+1..k+S) (B, S, 12) from x(k) and u(k..k+S-1)."""
        return self.rollout(self.lift(x0), u)[..., :N_X] * self.x_scale

    # -- training -------------------------------------------------------------------------------
    def _loss(self, batch) -> dict[str, torch.Tensor]:
        x, u = batch                                  # (B, S+1, 12), (B, S, 6)
        z = self.lift(x)                              # every state encoded once
        z_hat = self.rollout(z[:, 0], u)
        lifted = (z[:, 1:] - z_hat).pow(2).sum((-1, -2)).mean()
        state = (x[:, 1:] / self.x_scale - z_hat[..., :N_X]).pow(2).sum((-1, -2)).mean()
        return {"loss": self.hparams.alpha1 * lifted + self.hparams.alpha2 * state,
                "lifted": lifted, "state": state}

    def training_step(self, batch, batch_idx):
        parts = self._loss(batch)
        for k, v in parts.items():
            self.log(f"train/{k}", v, on_step=False, on_epoch=True, batch_size=len(batch[0]))
        return parts["loss"]

    def validation_step(self, batch, batch_idx):
        parts = self._loss(batch)
        for k, v in parts.items():
            self.log(f"val/{k}", v, batch_size=len(batch[0]))
        self.log("val/log_loss", parts["loss"].log(), batch_size=len(batch[0]))

    def configure_optimizers(self):
        return adam(self.parameters(), self.hparams.lr, self.hparams.weight_decay)

    # -- physical-unit matrices -----------------------------------------------------------------
    def physical_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A (d, d), B (d, 6) [per N m], C (12, d) for z = [x; Phi(x)] with x in rad, rad/s."""
        d = self.hparams.d
        S = np.ones(d)
        S[:N_X] = self.x_scale.numpy()
        A = self.A.weight.detach().double().numpy()
        B = self.B.weight.detach().double().numpy()
        A_phys = S[:, None] * A / S[None, :]
        B_phys = S[:, None] * B / self.u_scale.double().numpy()[None, :]
        C = np.zeros((N_X, d))
        C[:, :N_X] = np.eye(N_X)
        return A_phys, B_phys, C
