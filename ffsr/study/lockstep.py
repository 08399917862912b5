"""Many episodes' plants stepped in lockstep as one batch, each robot with its own controller, reference and events;
a fault stops only its robot. And the columns every study's row ends with.

Inside a batch the robots are grouped by controller and model, so that consecutive controller steps share their
networks' weights in cache; results are indexed as the robots were given. A robot's numbers do not depend on
its batch-mates (``tests/study/test_lockstep.py``).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ffsr.config import PlantSettings, RobotParams
from ffsr.episode import EpisodeResult, run_episode
from ffsr.interfaces import Reference
from ffsr.metrics import control_metrics
from ffsr.sim import RobotVariation, Simulator


@dataclass(frozen=True)
class Grasp:
    """At step ``step`` the robot's end effector grasps a payload at rest: a solid sphere of ``mass`` [kg] and
    ``radius`` [m] (``ffsr.sim.Simulator.grasp``)."""

    step: int
    mass: float
    radius: float


@dataclass(frozen=True)
class LockstepRobot:
    """One robot of a lockstep batch: its plant, start [rad], reference, the controller on a lifted model, its
    ``controller.adapt`` (None: the run's) and the payload it grasps (None: none)."""

    variation: RobotVariation
    theta0: np.ndarray
    reference: Reference
    method: str
    model: str
    adapt: str | None = None
    grasp: Grasp | None = None
    changes: tuple[tuple[str, object], ...] = ()   # controller settings changed for this robot (a reading)


@dataclass
class Lockstep:
    """A lockstep batch's outcome: the series (robot i = ``robots[i]``), each robot's controller, and the batch's
    wall time per robot [s]."""

    result: EpisodeResult
    controllers: list
    wall_per_robot: float
    torque_limit: float = np.inf   # [N m] (the share of torques at it is a metric)

    def metrics(self, i: int, dt: float, final_window: float, start: int = 0) -> tuple[dict, str]:
        """Robot i's control metrics (over steps start..end) and its fault ('' if none)."""
        reason = self.result.faults[i]
        if reason:
            return {}, reason
        res = self.result if start == 0 else self.result.after(start)
        m = control_metrics(res, dt, b=i, final_window=final_window, torque_limit=self.torque_limit)
        m["qp_failures"] = qp_failures(self.controllers[i])
        return m, ""


def qp_failures(controller) -> int:
    return int(getattr(controller, "qp_failures", 0))


def _grasp_event(b: int, g: Grasp) -> Callable:
    return lambda plant: plant.grasp(b, g.mass, g.radius)


@dataclass
class ClosedLoop:
    """What every closed-loop study runs on: the nominal robot, the plant settings, the data's box of joint angles
    (``sim.excitation.theta_range`` [rad], where targets are placed), the stage's seed, and the controllers and
    models (``ffsr.cases.ControlSetup``)."""

    robot: RobotParams
    plant: PlantSettings
    theta_range: np.ndarray
    seed: int
    setup: object

    def lockstep(self, robots: list[LockstepRobot], duration: float) -> Lockstep:
        return run_lockstep(self.setup, self.plant, robots, duration)


def run_lockstep(setup, plant: PlantSettings, robots: list[LockstepRobot], duration: float) -> Lockstep:
    """Every robot for ``duration`` [s], their plants stepped as one batch, each with its own controller built by
    ``setup`` (``ffsr.cases.ControlSetup``) from the nominal robot (faults isolated per robot). The series hold no
    momentum and disturbance (NaN): no study's row reads them, nor a closed-loop recording."""
    order = sorted(range(len(robots)), key=lambda i: (robots[i].method, robots[i].model, robots[i].adapt or "",
                                                      repr(robots[i].changes)))
    inner = [robots[i] for i in order]
    sim = Simulator.of(setup.nominal, plant, [r.variation for r in inner])
    sim.reset(np.stack([r.theta0 for r in inner]))
    controllers = [setup.build(r.method, plant, r.model, r.adapt, r.changes) for r in inner]
    events: dict[int, list] = {}
    for b, r in enumerate(inner):
        if r.grasp is not None:
            events.setdefault(r.grasp.step, []).append(_grasp_event(b, r.grasp))
    steps = int(round(duration / plant.dt))
    t0 = time.perf_counter()
    with np.errstate(all="ignore"):
        res = run_episode(sim, controllers, [r.reference for r in inner], steps, isolate_faults=True, events=events,
                          diagnostics=False)
    wall = (time.perf_counter() - t0) / len(robots)
    back = np.argsort(order)
    return Lockstep(res.robots(back), [controllers[i] for i in back], wall, plant.torque_limit)


def outcome(metrics: dict, names: tuple[str, ...], flag: str, reached: bool, reason: str, wall: float) -> dict:
    """The columns a study's row ends with: the metrics ``names`` (NaN where missing: a failed run), its success
    ``flag`` (``reached`` and no fault), the QP failures, whether and why it failed, the wall time [s] (a clock:
    left out of every equality check)."""
    row = {m: float(metrics.get(m, np.nan)) for m in names}
    return row | {flag: bool(not reason and reached), "qp_failures": int(metrics.get("qp_failures", 0)),
                  "failed": bool(reason), "reason": reason, "wall_s": wall}
