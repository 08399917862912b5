"""The paper's tracking experiments: one plant, one EE reference, each controller in turn.

Every controller starts from the same state (``case.theta0`` at rest, zero momentum) on a fresh plant
and sees only the measurements, the nominal robot and the learned exports.
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffsr.config import CaseSettings, ConfigError, ControllerSettings, PlantSettings, RobotParams
from ffsr.control.factory import ControlModels, build_controller
from ffsr.episode import EpisodeResult, run_episode
from ffsr.metrics import control_metrics
from ffsr.references import EEPath
from ffsr.robot import build_model, neutral
from ffsr.sim import Simulator

log = logging.getLogger(__name__)


def arm_reach(robot: RobotParams) -> float:
    """Upper bound of the EE's distance from joint 1 [m]: every DH offset stretched in a line."""
    return float(np.sum(np.abs(robot.dh.a)) + np.sum(np.abs(robot.dh.d)))


def shoulder_position(model: pin.Model, data: pin.Data, theta0: np.ndarray) -> np.ndarray:
    """Joint 1's position [m, world] with the robot at rest at ``theta0`` (base at the origin)."""
    pin.forwardKinematics(model, data, neutral(model, theta0))
    return data.oMi[model.getJointId("joint1")].translation.copy()


def check_reachable(robot: RobotParams, case: CaseSettings, steps: int = 400) -> None:
    """ConfigError (naming case.target) when the reference leaves the sphere the stretched arm spans
    around joint 1 at the start. The base drifts a few cm at most, so this is a loose necessary test."""
    path = EEPath.from_case(case).at(np.linspace(0.0, case.duration, steps))
    model = build_model(robot)
    shoulder = shoulder_position(model, model.createData(), case.theta0)
    far = float(np.max(np.linalg.norm(path - shoulder, axis=1)))
    reach = arm_reach(robot)
    if far > reach:
        raise ConfigError(f"{case.key('target')}: the reference comes {far:.2f} m from joint 1, beyond the "
                          f"arm's reach {reach:.2f} m (allowed: within {reach:.2f} m of "
                          f"{np.round(shoulder, 3).tolist()})")


@dataclass
class CaseRun:
    """One controller on one case: the time series, the metrics (``ffsr.metrics``) and the wall time [s]."""

    result: EpisodeResult
    metrics: dict
    wall_time_s: float


def run_controller(robot: RobotParams, plant: PlantSettings, path: EEPath, theta0: np.ndarray, duration: float,
                   ctrl: ControllerSettings, models: ControlModels, method: str,
                   body_scales: tuple[np.ndarray, np.ndarray] | None = None, final_window: float = 1.0) -> CaseRun:
    """One controller from rest at ``theta0`` [rad] tracking ``path`` for ``duration`` [s] on a fresh plant
    (``sim.*``, times per-body scales when given); metrics with their final window [s]."""
    steps = int(round(duration / plant.dt))
    sim = Simulator(robot, plant, body_scales=body_scales)
    sim.reset(theta0)
    controller = build_controller(method, models, ctrl, plant)
    t0 = time.perf_counter()
    res = run_episode(sim, controller, path, steps)
    wall = time.perf_counter() - t0
    metrics = control_metrics(res, plant.dt, final_window=final_window)
    metrics["qp_failures"] = int(getattr(controller, "qp_failures", 0))
    metrics["wall_s_per_simulated_s"] = wall / duration
    return CaseRun(res, metrics, wall)


def run_case(robot: RobotParams, plant: PlantSettings, case: CaseSettings, ctrl: ControllerSettings,
             models: ControlModels, method: str) -> CaseRun:
    run = run_controller(robot, plant, EEPath.from_case(case), case.theta0, case.duration, ctrl, models, method)
    m = run.metrics
    log.info("case %d %s: RMSE %.4g m, ITSE %.4g, ISCI %.4g, final %.2e m, %.1f s wall", case.id, method,
             m["rmse"], m["itse"], m["isci"], m["final_error"], run.wall_time_s)
    return run
