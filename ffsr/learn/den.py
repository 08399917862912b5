"""DEN (eqs. 15-16): an ELU MLP from [base quaternion, joint angles] to the 3x6 EE Jacobian Psi.

Loss (eq. 16) divided by dt^2, which has the same minimiser and better-scaled gradients:
mean ||(p(k+1) - p(k)) / dt - Psi(k) dtheta(k)||^2 [m^2/s^2]. Input normalisation (train-split mean/std)
lives in buffers, so a checkpoint predicts on its own.
"""
from __future__ import annotations

import lightning as L
import torch
from torch import nn

from ffsr.learn import exact
from ffsr.learn.fit import adam


def mlp(n_in: int, n_out: int, hidden_layers: int, width: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(hidden_layers):
        layers += [exact.Linear(n_in if i == 0 else width, width), nn.ELU()]
    layers.append(exact.Linear(width, n_out))
    return nn.Sequential(*layers)


class DEN(L.LightningModule):
    """Psi(Q, theta) [m/rad], world frame. ``forward(inp (B, 10)) -> (B, 3, 6)``."""

    def __init__(self, *, hidden_layers: int, width: int, lr: float, dt: float, in_mean: list[float],
                 in_std: list[float], weight_decay: float):
        """in_mean, in_std (10,): train-split statistics of [Q, theta]; dt [s]: the control period."""
        super().__init__()
        self.save_hyperparameters()
        self.net = mlp(10, 18, hidden_layers, width)
        self.register_buffer("in_mean", torch.tensor(in_mean, dtype=torch.float32))
        self.register_buffer("in_std", torch.tensor(in_std, dtype=torch.float32))

    def forward(self, inp: torch.Tensor) -> torch.Tensor:
        return self.net((inp - self.in_mean) / self.in_std).view(-1, 3, 6)

    def predict_dp(self, inp: torch.Tensor, dtheta: torch.Tensor) -> torch.Tensor:
        """One-step EE displacement Psi dtheta dt [m]."""
        return exact.matvec(self(inp), dtheta) * self.hparams.dt

    def _loss(self, batch) -> tuple[torch.Tensor, torch.Tensor]:
        inp, dtheta, dp = batch
        err = self.predict_dp(inp, dtheta) - dp
        sq = err.pow(2).sum(-1)
        return sq.mean() / self.hparams.dt ** 2, exact.sqrt(sq.mean())

    def training_step(self, batch, batch_idx):
        loss, _ = self._loss(batch)
        self.log("train/loss", loss, on_step=False, on_epoch=True, batch_size=len(batch[0]))
        return loss

    def validation_step(self, batch, batch_idx):
        loss, rmse = self._loss(batch)
        self.log("val/loss", loss, batch_size=len(batch[0]))
        self.log("val/log_loss", exact.log(loss), batch_size=len(batch[0]))
        self.log("val/rmse_one_step", rmse, batch_size=len(batch[0]))

    def configure_optimizers(self):
        return adam(self.parameters(), self.hparams.lr, self.hparams.weight_decay)
