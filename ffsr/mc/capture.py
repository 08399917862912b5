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
from pathlib import Path

import numpy as np

from ffsr.cases import ControlSetup
from ffsr.config import CaptureSettings, MCSettings, PlantSettings, RobotParams
from ffsr.mc.draws import EpisodeDraw, TargetSampler, draw_episode
from ffsr.mc.episodes import LockstepRobot, run_lockstep
from ffsr.metrics import capture_metrics, ee_error, rmse
from ffsr.references import HoldAfter
from ffsr.sim import Payload

log = logging.getLogger(__name__)
CAPTURE_STREAM = 0x4341   # "CA"
METRICS = ("peak_error", "recovery_time", "rmse_after", "isci_after", "attitude_disturbance_after", "base_rotation",
           "final_error", "rmse_before", "error_at_grasp", "ee_speed_at_grasp")


@dataclass
class CaptureContext:
    """Everything a unit needs; picklable, handed to each worker once. ``mc`` gives the draws and targets."""

    robot: RobotParams
    plant: PlantSettings
    mc: MCSettings
    s: CaptureSettings
    theta_range: np.ndarray
    seed: int
    setup: ControlSetup
    store: Path | None = None
    _sampler: TargetSampler | None = field(default=None, repr=False)

    @property
    def units(self) -> list[tuple[int, float]]:
        """(episode, payload mass [kg]) of every unit, episode-major."""
        return [(e, float(m)) for e in range(self.s.episodes) for m in self.s.masses]

    @property
    def approach(self) -> MCSettings:
        return self.mc.replace(**{"targets.fixed_fraction": 1.0 if self.s.kind == "fixed" else 0.0})

    def draw(self, episode: int) -> EpisodeDraw:
        if self._sampler is None:
            t = self.mc.targets
            self._sampler = TargetSampler(self.robot, self.plant, self.theta_range, t, (0.0, t.box_fraction))
        return draw_episode(self._sampler, self.plant, self.approach, self.seed, episode, CAPTURE_STREAM)

    @property
    def grasp_step(self) -> int:
        """The first control step at or after capture.time."""
        return int(np.ceil(self.s.time / self.plant.dt - 1e-9))


def robot(ctx: CaptureContext, draw: EpisodeDraw, mass: float, method: str, adapt: str | None = None) -> LockstepRobot:
    v = draw.variation()
    payload = Payload(ctx.grasp_step * ctx.plant.dt, mass, ctx.s.radius)
    variation = type(v)(v.mass_scales, v.inertia_scales, v.disturbance_amplitude, v.disturbance_phase, payload)
    return LockstepRobot(variation, draw.theta0, HoldAfter(draw.path(), payload.time), method,
                         ctx.setup.settings.model, adapt)


def payload_centres(result, k: int) -> np.ndarray:
    """(T, 3) where robot 0's payload is [m]: at rest at the grasp point until step k, then with the EE."""
    return np.where((np.arange(result.steps) < k)[:, None], result.ee[k, 0], result.ee[:, 0])


def run_capture_rows(ctx: CaptureContext, chunk: list[int], keep: bool = False,
                     variants: list[tuple[str, str | None]] | None = None):
    """Rows of every controller on each unit of ``chunk``, all plants in lockstep; with ``keep``, also the
    lockstep run and its jobs (unit, controller, adapt) (for recordings). ``variants``: (controller, controller.adapt) pairs instead of every
    controller with the run's adaptation (rows then carry ``adapt``)."""
    pairs = variants or [(m, None) for m in ctx.setup.specs]
    draws = {e: ctx.draw(e) for e in {ctx.units[u][0] for u in chunk}}
    jobs = [(u, m, a) for u in chunk for m, a in pairs]
    run = run_lockstep(ctx.setup, ctx.plant, [robot(ctx, draws[ctx.units[u][0]], ctx.units[u][1], m, a)
                                              for u, m, a in jobs], ctx.s.duration)
    k = ctx.grasp_step
    rows: dict[int, list[dict]] = {u: [] for u in chunk}
    for i, (u, method, adapt) in enumerate(jobs):
        e, mass = ctx.units[u]
        reason = run.result.faults[i]
        metrics = {}
        if not reason:
            metrics = capture_metrics(run.result, ctx.plant.dt, i, k, ctx.s.recovery_band)
            before = ee_error(run.result, i)[:k]
            ee = run.result.ee[:, i]
            metrics |= {"rmse_before": rmse(before[:, None]), "error_at_grasp": float(ee_error(run.result, i)[k]),
                        "ee_speed_at_grasp": float(np.linalg.norm(ee[k] - ee[k - 1]) / ctx.plant.dt) if k else 0.0}
        else:
            log.warning("capture episode %d, %g kg, %s failed: %s", e, mass, method, reason)
        d = draws[e]
        row = {"unit": u, "episode": e, "mass": mass, "kind": d.kind, "method": method, **({"adapt": adapt} if variants else {}),
               "total_mass_scale": d.total_mass_scale(ctx.robot), "disturbance_amplitude": d.disturbance_amplitude}
        row |= {m: float(metrics.get(m, np.nan)) for m in METRICS}
        row |= {"recovered": bool(not reason and np.isfinite(metrics["recovery_time"])), "failed": bool(reason),
                "reason": reason, "qp_failures": int(getattr(run.controllers[i], "qp_failures", 0)),
                "wall_s": run.wall_per_robot}
        rows[u].append(row)
    return (rows, run, jobs) if keep else rows
