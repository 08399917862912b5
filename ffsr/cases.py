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


def check_reachable(robot: RobotParams, case: CaseSettings, steps: int = 400) -> None:
    """ConfigError (naming case.target) when the reference leaves the sphere the stretched arm spans
    around joint 1 at the start. The base drifts a few cm at most, so this is a loose necessary test."""
    model = build_model(robot)
    data = model.createData()
    pin.forwardKinematics(model, data, neutral(model, case.theta0))
    shoulder = data.oMi[model.getJointId("joint1")].translation
    path = EEPath.from_case(case).at(np.linspace(0.0, case.duration, steps))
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


def run_case(robot: RobotParams, plant: PlantSettings, case: CaseSettings, ctrl: ControllerSettings,
             models: ControlModels, method: str) -> CaseRun:
    steps = int(round(case.duration / plant.dt))
    sim = Simulator(robot, plant)
    sim.reset(case.theta0)
    controller = build_controller(method, models, ctrl, plant)
    t0 = time.perf_counter()
    res = run_episode(sim, controller, EEPath.from_case(case), steps)
    wall = time.perf_counter() - t0
    metrics = control_metrics(res, plant.dt)
    metrics["qp_failures"] = int(getattr(controller, "qp_failures", 0))
    metrics["wall_s_per_simulated_s"] = wall / case.duration
    log.info("case %d %s: RMSE %.4g m, ITSE %.4g, ISCI %.4g, final %.2e m, %.1f s wall", case.id, method,
             metrics["rmse"], metrics["itse"], metrics["isci"], metrics["final_error"], wall)
    return CaseRun(res, metrics, wall)
