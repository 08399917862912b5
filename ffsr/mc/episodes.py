"""One Monte Carlo episode: every variant (controller x lifted model) on the same draw, one row each.

Variants: every controller of ``controller.methods`` on ``controller.model`` (named after the controller),
then, on the first ``mc.ablation.episodes`` draws, every controller of ``mc.ablation.controllers`` on every
model of ``mc.ablation.models`` (named ``<controller>@<model>``).

A variant that raises (a solver error, or :class:`ffsr.interfaces.NumericalFault`: a NaN or Inf in the
plant state, a network output, the QP data or the torque) is a row with ``failed`` set and its
``reason``; its metrics are NaN and it counts as no success. It never stops the study.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ffsr.cases import CaseRun, ControlSetup, run_controller
from ffsr.config import MCSettings, PlantSettings, RobotParams
from ffsr.mc.draws import EpisodeDraw, TargetSampler, draw_episode

log = logging.getLogger(__name__)
METRICS = ("rmse", "itse", "itse_seconds", "isci", "isci_first_second", "attitude_disturbance", "initial_error",
           "final_error", "settling_time", "solve_ms_mean", "solve_ms_p99", "solve_ms_max")


@dataclass(frozen=True)
class Variant:
    """``name`` = the controller, or ``<controller>@<model>`` in the model ablation."""

    name: str
    method: str
    model: str


def main_variants(setup: ControlSetup) -> list[Variant]:
    return [Variant(m, m, setup.settings.model) for m in setup.specs]


def ablation_variants(mc: MCSettings) -> list[Variant]:
    return [Variant(f"{c}@{m}", c, m) for c in mc.ablation.controllers for m in mc.ablation.models]


def episode_variants(episode: int, mc: MCSettings, setup: ControlSetup) -> list[Variant]:
    return main_variants(setup) + (ablation_variants(mc) if episode < mc.ablation.episodes else [])


@dataclass
class MCContext:
    """Everything an episode needs; picklable, handed to each worker once."""

    robot: RobotParams
    plant: PlantSettings
    mc: MCSettings
    theta_range: np.ndarray
    seed: int
    setup: ControlSetup
    store: Path | None = None   # where finished episodes go (ffsr.mc.store)
    _sampler: TargetSampler | None = field(default=None, repr=False)

    @property
    def sampler(self) -> TargetSampler:
        if self._sampler is None:
            self._sampler = TargetSampler(self.robot, self.plant, self.theta_range, self.mc)
        return self._sampler

    def draw(self, episode: int) -> EpisodeDraw:
        return draw_episode(self.sampler, self.plant, self.mc, self.seed, episode)

    def run(self, draw: EpisodeDraw, v: Variant) -> CaseRun:
        return run_controller(self.setup, draw.plant(self.plant), draw.path(), draw.theta0, self.mc.duration,
                              v.method, v.model, draw.body_scales, self.mc.success_window)


def run_episode_rows(ctx: MCContext, episode: int) -> list[dict]:
    """The rows of every variant of episode ``episode``."""
    draw = ctx.draw(episode)
    cols = draw.columns(ctx.robot)
    rows = []
    for v in episode_variants(episode, ctx.mc, ctx.setup):
        row = {**cols, "variant": v.name, "method": v.method, "model": v.model}
        reason, metrics, qp_failures, wall = "", {}, 0, float("nan")
        try:
            with np.errstate(all="ignore"):
                run = ctx.run(draw, v)
            metrics, wall = run.metrics, run.wall_time_s
            qp_failures = run.metrics["qp_failures"]
        except (ArithmeticError, ValueError, np.linalg.LinAlgError, RuntimeError) as e:
            reason = f"{type(e).__name__}: {e}"
        if reason:
            log.warning("episode %d %s failed: %s", episode, v.name, reason)
        row |= {m: float(metrics.get(m, np.nan)) for m in METRICS}
        row |= {"success": bool(not reason and metrics["final_error"] <= ctx.mc.success_tolerance),
                "qp_failures": int(qp_failures), "failed": bool(reason), "reason": reason, "wall_s": wall}
        rows.append(row)
    return rows
