"""The satellite-capture scenario (docs/robustness.md): at ``capture.time`` the end effector grasps a payload
at rest in the inertial frame (a solid sphere of ``capture.radius``, each mass of ``capture.masses``), a
perfectly inelastic impact that conserves momentum (``ffsr.robot.grasp``); the payload becomes part of
link 6, and the reference switches to holding the grasp point (stop the payload where it was caught). The
controllers keep their nominal model and never learn of the payload.

Episodes draw the plant, start, disturbance and approach like the Monte Carlo study (``mc.draws``,
``mc.targets``; its own stream [seed, CAPTURE_STREAM, episode]), every approach of ``capture.kind``. A unit
is one (episode, mass); every controller of ``controller.methods`` runs it (paired), the plants of
``capture.batch`` units in lockstep.

Metrics after the grasp (``ffsr.metrics.capture_metrics``): the peak error, the recovery time to
``capture.recovery_band``, RMSE and ISCI from the grasp on, the base's attitude disturbance and rotation;
and the approach's own RMSE before it.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ffsr.config import CaptureSettings, MCSettings
from ffsr.metrics import capture_metrics, ee_error, rmse
from ffsr.references import HoldAfter
from ffsr.studies.draws import EpisodeDraw, TargetSampler, draw_episode
from ffsr.study.lockstep import ClosedLoop, Grasp, LockstepRobot, outcome

log = logging.getLogger(__name__)
CAPTURE_STREAM = 0x4341   # "CA"
METRICS = ("peak_error", "recovery_time", "rmse_after", "isci_after", "attitude_disturbance_after", "base_rotation",
           "final_error", "rmse_before", "error_at_grasp", "ee_speed_at_grasp")


@dataclass
class Capture:
    """The study's declaration (``ffsr.study.runner.Study``): a unit is one (episode, payload mass); ``mc`` gives the
    draws and targets."""

    loop: ClosedLoop
    mc: MCSettings
    s: CaptureSettings
    name: ClassVar[str] = "capture"
    not_hashed: ClassVar[tuple[str, ...]] = ("record_episode",)
    _sampler: TargetSampler | None = field(default=None, repr=False)

    @property
    def pairs(self) -> list[tuple[int, float]]:
        """(episode, payload mass [kg]) of every unit, episode-major."""
        return [(e, float(m)) for e in range(self.s.episodes) for m in self.s.masses]

    @property
    def units(self) -> int:
        return len(self.pairs)

    @property
    def approach(self) -> MCSettings:
        return self.mc.replace(**{"targets.fixed_fraction": 1.0 if self.s.kind == "fixed" else 0.0})

    def episode(self, episode: int) -> EpisodeDraw:
        if self._sampler is None:
            t, lp = self.mc.targets, self.loop
            self._sampler = TargetSampler(lp.robot, lp.plant, lp.theta_range, t, (0.0, t.box_fraction))
        return draw_episode(self._sampler, self.loop.plant, self.approach, self.loop.seed, episode, CAPTURE_STREAM)

    def draw(self, unit: int) -> EpisodeDraw:
        return self.episode(self.pairs[unit][0])

    @property
    def grasp_step(self) -> int:
        """The first control step at or after capture.time."""
        return int(np.ceil(self.s.time / self.loop.plant.dt - 1e-9))

    def robot(self, draw: EpisodeDraw, mass: float, method: str, adapt: str | None = None) -> LockstepRobot:
        grasp = Grasp(self.grasp_step, mass, self.s.radius)
        return LockstepRobot(draw.variation(), draw.theta0, HoldAfter(draw.path(), grasp.step * self.loop.plant.dt),
                             method, self.loop.setup.settings.model, adapt, grasp)

    def rows(self, chunk: list[int]) -> dict[int, list[dict]]:
        return self.run_rows(chunk)[0]

    def run_rows(self, chunk: list[int], variants: list[tuple[str, str | None]] | None = None):
        """Rows of every controller on each unit of ``chunk``, all plants in lockstep, with the lockstep run and its
        jobs (unit, controller, adapt); ``variants``: (controller, controller.adapt) pairs instead of every
        controller with the run's adaptation (rows then carry ``adapt``)."""
        lp = self.loop
        pairs = variants or [(m, None) for m in lp.setup.specs]
        draws = {e: self.episode(e) for e in {self.pairs[u][0] for u in chunk}}
        jobs = [(u, m, a) for u in chunk for m, a in pairs]
        run = lp.lockstep([self.robot(draws[self.pairs[u][0]], self.pairs[u][1], m, a) for u, m, a in jobs],
                          self.s.duration)
        k, dt = self.grasp_step, lp.plant.dt
        rows: dict[int, list[dict]] = {u: [] for u in chunk}
        for i, (u, method, adapt) in enumerate(jobs):
            e, mass = self.pairs[u]
            reason = run.result.faults[i]
            metrics = {"qp_failures": int(getattr(run.controllers[i], "qp_failures", 0))}
            if not reason:
                metrics |= capture_metrics(run.result, dt, i, k, self.s.recovery_band)
                error = ee_error(run.result, i)
                ee = run.result.ee[:, i]
                metrics |= {"rmse_before": rmse(error[:k, None]), "error_at_grasp": float(error[k]),
                            "ee_speed_at_grasp": float(np.linalg.norm(ee[k] - ee[k - 1]) / dt) if k else 0.0}
            else:
                log.warning("capture episode %d, %g kg, %s failed: %s", e, mass, method, reason)
            d = draws[e]
            row = {"unit": u, "episode": e, "mass": mass, "kind": d.kind, "method": method,
                   **({"adapt": adapt} if variants else {}), "total_mass_scale": d.total_mass_scale(lp.robot),
                   "disturbance_amplitude": d.disturbance_amplitude}
            reached = not reason and bool(np.isfinite(metrics.get("recovery_time", np.nan)))
            rows[u].append(row | outcome(metrics, METRICS, "recovered", reached, reason, run.wall_per_robot))
        return rows, run, jobs


def payload_centres(result, k: int) -> np.ndarray:
    """(T, 3) where robot 0's payload is [m]: at rest at the grasp point until step k, then with the EE."""
    return np.where((np.arange(result.steps) < k)[:, None], result.ee[k, 0], result.ee[:, 0])
