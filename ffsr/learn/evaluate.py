"""Test metrics of the trained networks (Tables 3-4), recomputable from a checkpoint.

DEN: RMSE (eq. 29) of the one-step EE prediction p(k) + Psi dtheta dt against p(k+1) [m]; the same for the
analytic generalized Jacobian of the simulator (the floor); mean relative Frobenius error of Psi.
DKN: RMSE of x over an ``eval_steps``-step open-loop prediction from each test window start, with eps(k) the
12-vector error at every predicted step 1..steps, in physical units (rad and rad/s mixed, as the paper's
x) and normalised (each component divided by its train-split std); also the angle and rate parts alone.
The step count is stored beside the value as ``eval_steps`` (keys say ``multistep``, Table 4 uses 10).
"""
from __future__ import annotations

import numpy as np
import pandas as pd
import pinocchio as pin
import torch

from ffsr.learn.data import DENArrays, DKNWindows
from ffsr.learn.linear import LinearModel
from ffsr.metrics import rmse
from ffsr.robot import generalized_jacobian


def analytic_jacobians(model: pin.Model, q: np.ndarray) -> np.ndarray:
    data = model.createData()
    return np.stack([generalized_jacobian(model, data, qi) for qi in q])


def analytic_dp(model: pin.Model, q: np.ndarray, dtheta: np.ndarray, dt: float) -> np.ndarray:
    """One-step EE displacement J_g(q) dtheta dt [m] of the exact generalized Jacobian (the floor)."""
    return np.einsum("bij,bj->bi", analytic_jacobians(model, q), dtheta) * dt


@torch.no_grad()
def den_metrics(den, arrays: DENArrays, model: pin.Model) -> dict:
    inp, dtheta, dp = arrays.all()
    psi = den(inp).double().numpy()
    dt = float(den.hparams.dt)
    dth, dpn = dtheta.double().numpy(), dp.double().numpy()
    J = analytic_jacobians(model, arrays.q)
    pred = np.einsum("bij,bj->bi", psi, dth) * dt
    floor = np.einsum("bij,bj->bi", J, dth) * dt  # = analytic_dp, reusing J for the Frobenius error
    rel = np.linalg.norm(psi - J, axis=(1, 2)) / np.linalg.norm(J, axis=(1, 2))
    return {"test_rmse_one_step": rmse(pred - dpn), "analytic_rmse_one_step": rmse(floor - dpn),
            "psi_rel_frobenius_error": float(rel.mean()), "test_samples": int(len(dpn))}


@torch.no_grad()
def dkn_predictions(dkn, windows: DKNWindows) -> tuple[np.ndarray, np.ndarray]:
    """(predicted, true) x over each window's steps 1..length-1, (M, steps, 12) physical units."""
    preds, trues = [], []
    for i in range(0, len(windows), 4096):
        x, u = windows.batch(torch.arange(i, min(i + 4096, len(windows))))
        preds.append(dkn.predict_x(x[:, 0], u).double().numpy())
        trues.append(x[:, 1:].double().numpy())
    return np.concatenate(preds), np.concatenate(trues)


def dkn_metrics(dkn, windows: DKNWindows, x_std: np.ndarray) -> dict:
    pred, true = dkn_predictions(dkn, windows)
    err = pred - true
    return {"test_rmse_multistep": rmse(err), "test_rmse_multistep_normalized": rmse(err / x_std),
            "test_rmse_multistep_theta_rad": rmse(err[..., :6]),
            "test_rmse_multistep_dtheta_rad_s": rmse(err[..., 6:]),
            "test_rmse_last_step": rmse(err[:, -1]), "test_windows": int(len(err)),
            "eval_steps": int(err.shape[1])}


def dmdc_baseline(train: pd.DataFrame, test: DKNWindows, x_std: np.ndarray) -> dict:
    """Reference for Table 4: x(k+1) = A x + B u fitted by least squares on x alone (no lifting, d = 12;
    :class:`ffsr.learn.linear.LinearModel`, the same model the Monte Carlo ablation controls with)."""
    model = LinearModel.fit(train)
    xt, ut = (a.double().numpy() for a in test.all())
    z, errs = xt[:, 0], []
    for i in range(ut.shape[1]):
        z = z @ model.A.T + ut[:, i] @ model.B.T
        errs.append(z - xt[:, i + 1])
    err = np.stack(errs, 1)
    return {"test_rmse_multistep": rmse(err), "test_rmse_multistep_normalized": rmse(err / x_std),
            "eval_steps": int(err.shape[1])}
