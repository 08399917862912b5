"""The Monte Carlo study (docs/monte_carlo.md): every variant (controller x lifted model) on the same draw of
plant, disturbance, start and reference, one row each; a unit is one episode.

Variants: every controller of ``controller.methods`` on ``controller.model`` (named after the controller), then,
on the first ``mc.ablation.episodes`` draws, every controller of ``mc.ablation.controllers`` on every model of
``mc.ablation.models`` (named ``<controller>@<model>``), and every reading of ``mc.ablation.readings``: a controller
with one of its settings changed, on ``controller.model`` (named ``<controller>[<key>=<value>]``).

A variant that raises (a solver error, or :class:`ffsr.interfaces.NumericalFault`: a NaN or Inf in the plant
state, a network output, the QP data or the torque) is a row with ``failed`` set and its ``reason``; its metrics
are NaN and it counts as no success. With ``mc.batch`` > 1 the plants of several episodes' variants step in
lockstep (``ffsr.study.lockstep``); ``mc.batch=1`` runs each variant alone, the reference path (the same rows
within 1e-9).
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ffsr.cases import run_controller
from ffsr.config import ConfigError, MCSettings
from ffsr.episode import FAULTS, EpisodeResult
from ffsr.metrics import outcome_of as run_outcome
from ffsr.metrics import reached as success_reached
from ffsr.studies.draws import EpisodeDraw, TargetSampler, draw_episode
from ffsr.study.lockstep import ClosedLoop, LockstepRobot, outcome
from ffsr.variants import Variant, check_gain_variants, gain_variants, model_variants

log = logging.getLogger(__name__)
METRICS = ("rmse", "itse", "itse_seconds", "isci", "isci_first_second", "attitude_disturbance", "initial_error",
           "final_error", "settling_time", "reach_time", "peak_after_reach", "saturation_first_second",
           "saturation_final", "solve_ms_mean", "solve_ms_p99", "solve_ms_max")


@dataclass
class MonteCarlo:
    """The study's declaration (``ffsr.study.runner.Study``)."""

    loop: ClosedLoop
    mc: MCSettings
    name: ClassVar[str] = "monte_carlo"
    not_hashed: ClassVar[tuple[str, ...]] = ("record", "reference", "diagnose")
    _sampler: TargetSampler | None = field(default=None, repr=False)

    def __post_init__(self):
        methods = list(self.loop.setup.specs)
        if self.mc.reference not in methods:
            raise ConfigError(f"mc.reference: {self.mc.reference!r} is not among controller.methods {methods} "
                              "(every variant is paired against it)")
        missing = [c for c in self.mc.ablation.controllers if c not in methods] if self.mc.ablation.episodes else []
        if missing:
            raise ConfigError(f"mc.ablation.controllers: {missing} not among controller.methods {methods} "
                              "(set mc.ablation.episodes=0, or run them)")
        if self.mc.ablation.episodes:
            check_gain_variants(self.reading_variants(), methods, self.loop.setup.settings, "mc.ablation.readings")

    @property
    def units(self) -> int:
        return self.mc.episodes

    @property
    def sampler(self) -> TargetSampler:
        if self._sampler is None:
            t, lp = self.mc.targets, self.loop
            self._sampler = TargetSampler(lp.robot, lp.plant, lp.theta_range, t, (0.0, t.box_fraction))
        return self._sampler

    def draw(self, episode: int) -> EpisodeDraw:
        return draw_episode(self.sampler, self.loop.plant, self.mc, self.loop.seed, episode)

    # -- the variants --------------------------------------------------------------------------------
    def main_variants(self) -> list[Variant]:
        return [Variant(m, m, self.loop.setup.settings.model) for m in self.loop.setup.specs]

    def reading_variants(self) -> list[Variant]:
        """Every reading of ``mc.ablation.readings``, on ``controller.model``."""
        return gain_variants(self.mc.ablation.readings, self.loop.setup.settings.model, "mc.ablation.readings")

    def ablation_variants(self) -> list[Variant]:
        a = self.mc.ablation
        return model_variants(a.controllers, a.models) + self.reading_variants()

    def variants(self, episode: int) -> list[Variant]:
        return self.main_variants() + (self.ablation_variants() if episode < self.mc.ablation.episodes else [])

    def labels(self) -> dict[str, str]:
        specs, models = self.loop.setup.specs, self.loop.setup.model_specs
        labels = {v.name: specs[v.method].label for v in self.main_variants()}
        if self.mc.ablation.episodes:   # without it, the ablation's models are not loaded
            labels |= {v.name: f"{specs[v.method].label}, " + (", ".join(f"{k}={x}" for k, x in v.changes) if v.changes
                                                                 else models[v.model].label)
                       for v in self.ablation_variants()}
        return labels

    # -- the rows ------------------------------------------------------------------------------------
    def run(self, draw: EpisodeDraw, v: Variant):
        """Variant ``v`` alone on ``draw`` (the reference path; a recording reruns it)."""
        lp = self.loop
        return run_controller(lp.setup, lp.plant, draw.path(), draw.theta0, self.mc.duration, v.method, v.model,
                              draw.variation(), self.mc.success_window, v.changes)

    def _row(self, cols: dict, v: Variant, metrics: dict, reason: str, wall: float) -> dict:
        if reason:
            log.warning("episode %d %s failed: %s", cols["episode"], v.name, reason)
        reached = not reason and bool(success_reached(metrics["final_error"], self.mc.success_tolerance))
        row = outcome(metrics, METRICS, "success", reached, reason, wall)
        what = "faulted" if reason else run_outcome(metrics, self.mc.success_tolerance)
        return {**cols, "variant": v.name, "method": v.method, "model": v.model, **row, "outcome": what}

    def more_columns(self, result: EpisodeResult | None, b: int, draw: EpisodeDraw) -> dict:
        """Columns a study built on this one adds to robot ``b`` of ``result`` (None: the run failed); none here."""
        return {}

    def rows(self, chunk: list[int]) -> dict[int, list[dict]]:
        return self.rows_alone(chunk) if self.mc.batch == 1 else self.rows_lockstep(chunk)

    def rows_alone(self, chunk: list[int]) -> dict[int, list[dict]]:
        """Each variant of each episode run alone (the reference path)."""
        out = {}
        for e in chunk:
            draw = self.draw(e)
            cols, rows = draw.columns(self.loop.robot), []
            for v in self.variants(e):
                run, reason = None, ""
                try:
                    with np.errstate(all="ignore"):
                        run = self.run(draw, v)
                except FAULTS as e_:
                    reason = f"{type(e_).__name__}: {e_}"
                rows.append(self._row(cols, v, run.metrics if run else {}, reason,
                                      run.wall_time_s if run else float("nan"))
                            | self.more_columns(run.result if run else None, 0, draw))
            out[e] = rows
        return out

    def rows_lockstep(self, chunk: list[int]) -> dict[int, list[dict]]:
        """Robot i is one (episode, variant), with that episode's plant, start and reference and its own controller;
        ``wall_s`` is the batch's wall time shared equally among its robots."""
        draws = {e: self.draw(e) for e in chunk}
        jobs = [(draws[e], v) for e in chunk for v in self.variants(e)]
        run = self.loop.lockstep([LockstepRobot(d.variation(), d.theta0, d.path(), v.method, v.model, changes=v.changes)
                                  for d, v in jobs], self.mc.duration)
        rows: dict[int, list[dict]] = {e: [] for e in chunk}
        cols = {e: d.columns(self.loop.robot) for e, d in draws.items()}
        for i, (d, v) in enumerate(jobs):
            metrics, reason = run.metrics(i, self.loop.plant.dt, self.mc.success_window)
            rows[d.episode].append(self._row(cols[d.episode], v, metrics, reason, run.wall_per_robot)
                                   | self.more_columns(None if reason else run.result, i, d))
        return rows
