"""Which network carries a training run's closed-loop result (docs/seeds.md): the Monte Carlo draws run with the
Jacobian model of eq. 22 (the DEN) of one training seed and the lifted model (the DKN) of another.

A pairing (den_seed, dkn_seed) is the Monte Carlo study of the main controllers on those two models, on the same
draws, plants, starts and targets as every seed's own study (common random numbers): the pairing (k, k) is seed k's
own study again. Each row adds what the per-draw split reads: ``torque_limit_share``, the share of control steps
at which some joint's commanded torque reaches the limit, and ``psi_error``, the DEN's mean ||Psi - J_g|| / ||J_g||
along the run against the episode's own plant (every ``psi_every`` steps).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ffsr.episode import EpisodeResult
from ffsr.learn.input_blocks import input_blocks
from ffsr.robot import build_model
from ffsr.sim import plant_robot
from ffsr.studies.draws import EpisodeDraw
from ffsr.studies.monte_carlo import MonteCarlo
from ffsr.studies.robustness import psi_errors

SWAP_COLUMNS = ("torque_limit_share", "psi_error")


def pairing_name(den_seed: int, dkn_seed: int) -> str:
    return f"den_seed{den_seed}_dkn_seed{dkn_seed}"


@dataclass
class SwapMonteCarlo(MonteCarlo):
    """One pairing's Monte Carlo study (``loop.setup`` holds its two models), with the columns of
    :data:`SWAP_COLUMNS`."""

    psi_every: int = 50
    name: ClassVar[str] = "model_swap"

    def more_columns(self, result: EpisodeResult | None, b: int, draw: EpisodeDraw) -> dict:
        if result is None:
            return dict.fromkeys(SWAP_COLUMNS, float("nan"))
        limit = self.loop.plant.torque_limit
        at_limit = np.any(np.abs(result.u_cmd[:, b]) >= limit, axis=-1)
        plant_model = build_model(plant_robot(self.loop.robot, self.loop.plant, draw.variation().body_scales()))
        psi, _ = psi_errors(self.loop.setup, plant_model, result.q_of(b), self.psi_every)
        return {"torque_limit_share": float(at_limit.mean()), "psi_error": psi}


def lifted_properties(model) -> dict:
    """What of a lifted model (A, B, C: ``ffsr.interfaces.LiftedModel``) a controller on it depends on: the largest
    |eigenvalue| of A, and of its input-to-state block CB (12 x 6) the ratio of its position rows to its rate rows
    (the plant's: dT / 2), its smallest singular value and its condition number (DK-FOSMC inverts CB: eq. 31)."""
    cb = input_blocks(model.C @ model.B)
    return {"rho_A": float(np.abs(np.linalg.eigvals(model.A)).max()),
            **{f"cb_{k}": cb[k] for k in ("position_to_rate", "sigma_min", "condition")}}
