"""The paper's figures as PNG files (matplotlib, headless)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def den_prediction(path: Path, t: np.ndarray, p_next: np.ndarray, p_pred: np.ndarray,
                   p_floor: np.ndarray, title: str) -> None:
    """Fig. 7 analogue: true p_e(k+1) and its one-step DEN prediction, with errors of DEN and J_g."""
    fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    for i, c in enumerate("xyz"):
        ax[i].plot(t, p_next[:, i], "k", lw=1.5, label="simulator")
        ax[i].plot(t, p_pred[:, i], "--", color="tab:orange", lw=1.2, label="DEN one-step")
        ax[i].set_ylabel(f"$p_{c}$ [m]")
    ax[3].semilogy(t, np.linalg.norm(p_pred - p_next, axis=1), color="tab:orange", lw=0.8, label="DEN")
    ax[3].semilogy(t, np.linalg.norm(p_floor - p_next, axis=1), color="tab:blue", lw=0.8,
                   label="analytic $J_g$ (floor)")
    ax[3].set_ylabel("|error| [m]")
    ax[3].set_xlabel("t [s]")
    ax[0].legend(loc="upper right")
    ax[3].legend(loc="upper right")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def dkn_rollout(path: Path, t: np.ndarray, x_true: np.ndarray, x_ahead: np.ndarray, x_open: np.ndarray,
                steps: int, title: str) -> None:
    """Fig. 8 analogue: theta and dtheta, truth vs steps-ahead predictions vs one open-loop rollout."""
    fig, ax = plt.subplots(6, 2, figsize=(11, 11), sharex=True)
    for j in range(6):
        for col, (off, unit) in enumerate(((0, "rad"), (6, "rad/s"))):
            a = ax[j, col]
            a.plot(t, x_true[:, off + j], "k", lw=1.5, label="simulator")
            a.plot(t, x_ahead[:, off + j], "--", color="tab:orange", lw=1.2, label=f"{steps}-step-ahead")
            a.plot(t, x_open[:, off + j], ":", color="tab:blue", lw=1.2, label="open-loop rollout")
            a.set_ylabel(("$\\theta_%d$" if col == 0 else "$\\dot\\theta_%d$") % (j + 1) + f" [{unit}]")
    ax[0, 0].legend(loc="upper right", fontsize=7)
    ax[-1, 0].set_xlabel("t [s]")
    ax[-1, 1].set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def ablation(path: Path, x: list[int], ours: list[float], paper: list[float], xlabel: str,
             ylabel: str, title: str) -> None:
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(x, ours, "o-", label="ffsr (this run)")
    ax.plot(x, paper, "s--", label="paper")
    ax.set_yscale("log")
    ax.set_xticks(x)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
