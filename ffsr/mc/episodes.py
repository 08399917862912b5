"""One Monte Carlo episode: every variant (controller x lifted model) on the same draw, one row each.

Variants: every controller of ``controller.methods`` on ``controller.model`` (named after the controller),
then, on the first ``mc.ablation.episodes`` draws, every controller of ``mc.ablation.controllers`` on every
model of ``mc.ablation.models`` (named ``<controller>@<model>``).

A variant that raises (a solver error, or :class:`ffsr.interfaces.NumericalFault`: a NaN or Inf in the
plant state, a network output, the QP data or the torque) is a row with ``failed`` set and its
``reason``; its metrics are NaN and it counts as no success. It never stops the study.

:func:`run_episode_rows` runs one episode's variants one after another (the reference path);
:func:`run_batch_rows` steps the plants of several episodes' variants in lockstep as one batch
(``ffsr.sim.Simulator`` with a :class:`ffsr.sim.RobotVariation` each, faults isolated per robot): the same
rows, faster (docs/monte_carlo.md).
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ffsr.cases import CaseRun, ControlSetup, run_controller
from ffsr.config import MCSettings, PlantSettings, RobotParams
from ffsr.episode import FAULTS, EpisodeResult, run_episode
from ffsr.interfaces import Reference
from ffsr.mc.draws import EpisodeDraw, TargetSampler, draw_episode
from ffsr.metrics import control_metrics
from ffsr.sim import RobotVariation, Simulator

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
            t = self.mc.targets
            self._sampler = TargetSampler(self.robot, self.plant, self.theta_range, t, (0.0, t.box_fraction))
        return self._sampler

    def draw(self, episode: int) -> EpisodeDraw:
        return draw_episode(self.sampler, self.plant, self.mc, self.seed, episode)

    def run(self, draw: EpisodeDraw, v: Variant) -> CaseRun:
        return run_controller(self.setup, draw.plant(self.plant), draw.path(), draw.theta0, self.mc.duration,
                              v.method, v.model, draw.body_scales, self.mc.success_window)


def _row(ctx: MCContext, cols: dict, v: Variant, metrics: dict, reason: str, wall: float) -> dict:
    if reason:
        log.warning("episode %d %s failed: %s", cols["episode"], v.name, reason)
    row = {**cols, "variant": v.name, "method": v.method, "model": v.model}
    row |= {m: float(metrics.get(m, np.nan)) for m in METRICS}
    row |= {"success": bool(not reason and metrics["final_error"] <= ctx.mc.success_tolerance),
            "qp_failures": int(metrics.get("qp_failures", 0)), "failed": bool(reason), "reason": reason,
            "wall_s": wall}
    return row


def run_episode_rows(ctx: MCContext, episode: int) -> list[dict]:
    """The rows of every variant of episode ``episode``, each variant run alone."""
    draw = ctx.draw(episode)
    cols = draw.columns(ctx.robot)
    rows = []
    for v in episode_variants(episode, ctx.mc, ctx.setup):
        reason, metrics, wall = "", {}, float("nan")
        try:
            with np.errstate(all="ignore"):
                run = ctx.run(draw, v)
            metrics, wall = run.metrics, run.wall_time_s
        except FAULTS as e:
            reason = f"{type(e).__name__}: {e}"
        rows.append(_row(ctx, cols, v, metrics, reason, wall))
    return rows


@dataclass(frozen=True)
class LockstepRobot:
    """One robot of a lockstep batch: its plant, start [rad], reference, and the controller on a lifted model."""

    variation: RobotVariation
    theta0: np.ndarray
    reference: Reference
    method: str
    model: str
    adapt: str | None = None     # controller.adapt for this robot (None: the run's)


@dataclass
class Lockstep:
    """A lockstep batch's outcome: the series (robot i = ``robots[i]``), each robot's controller, and the
    batch's wall time per robot [s]."""

    result: EpisodeResult
    controllers: list
    wall_per_robot: float

    def metrics(self, i: int, dt: float, final_window: float, start: int = 0) -> tuple[dict, str]:
        """Robot i's control metrics (over steps start..end) and its fault ('' if none)."""
        reason = self.result.faults[i]
        if reason:
            return {}, reason
        res = self.result if start == 0 else self.result.after(start)
        m = control_metrics(res, dt, b=i, final_window=final_window)
        m["qp_failures"] = int(getattr(self.controllers[i], "qp_failures", 0))
        return m, ""


def run_lockstep(setup: ControlSetup, plant: PlantSettings, robots: list[LockstepRobot], duration: float) -> Lockstep:
    """Every robot for ``duration`` [s], their plants stepped as one batch, each with its own controller built
    from the nominal robot (faults isolated per robot). Inside the batch the robots are grouped by controller
    and model, so that consecutive controller steps share their networks' weights in cache; the result is
    indexed as ``robots``."""
    order = sorted(range(len(robots)), key=lambda i: (robots[i].method, robots[i].model, robots[i].adapt or ""))
    inner = [robots[i] for i in order]
    sim = Simulator(setup.nominal, plant, variations=[r.variation for r in inner])
    sim.reset(np.stack([r.theta0 for r in inner]))
    controllers = [setup.build(r.method, plant, r.model, r.adapt) for r in inner]
    steps = int(round(duration / plant.dt))
    t0 = time.perf_counter()
    with np.errstate(all="ignore"):
        res = run_episode(sim, controllers, [r.reference for r in inner], steps, isolate_faults=True)
    wall = (time.perf_counter() - t0) / len(robots)
    back = np.argsort(order)
    return Lockstep(res.robots(back), [controllers[i] for i in back], wall)


def run_batch_rows(ctx: MCContext, episodes: list[int]) -> dict[int, list[dict]]:
    """The rows of every variant of each of ``episodes``, all of them stepped in lockstep as one batch of
    plants: robot i is one (episode, variant), with that episode's plant, start and reference and its own
    controller. ``wall_s`` is the batch's wall time shared equally among its robots."""
    draws = {e: ctx.draw(e) for e in episodes}
    jobs = [(draws[e], v) for e in episodes for v in episode_variants(e, ctx.mc, ctx.setup)]
    run = run_lockstep(ctx.setup, ctx.plant, [LockstepRobot(d.variation(), d.theta0, d.path(), v.method, v.model)
                                              for d, v in jobs], ctx.mc.duration)
    rows: dict[int, list[dict]] = {e: [] for e in episodes}
    cols = {e: d.columns(ctx.robot) for e, d in draws.items()}
    for i, (d, v) in enumerate(jobs):
        metrics, reason = run.metrics(i, ctx.plant.dt, ctx.mc.success_window)
        rows[d.episode].append(_row(ctx, cols[d.episode], v, metrics, reason, run.wall_per_robot))
    return rows
