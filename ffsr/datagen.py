"""Random-motion training data (paper section 4): the random-rate reference tracked by the velocity
loop, run through :func:`ffsr.episode.run_episode` in parallel chunks of trajectories.

The velocity loop is the data-generation controller: u = H*(theta) (dtheta_d - dtheta) / time_constant, where
H* = Hm - Hbm^T Hb^-1 Hbm is the *nominal* free-floating joint-space inertia, so every joint has the same
closed-loop pole 1 - dt / time_constant at the zero-order hold whatever its inertia (0.01 to 1 kg m^2 here). A
uniform gain would not do: 10 N m s/rad puts joint 6 at pole -9 (docs/simulator.md).

Each trajectory draws from its own generator seeded by ``[seed, traj]`` and chunks are fixed by
``excitation.batch``, so the result does not depend on the number of worker processes.
"""
from __future__ import annotations

import logging
import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ffsr import data
from ffsr.config import ConfigError, DataGenSettings, PlantSettings, RobotParams, VelocityLoopSettings
from ffsr.episode import EpisodeResult, run_episode
from ffsr.interfaces import Measurement, ReferenceSample
from ffsr.references import RandomRates
from ffsr.robot import build_model, free_floating_inertia, generalized_jacobian
from ffsr.sim import Simulator, plant_robot

log = logging.getLogger(__name__)


class VelocityLoop:
    """Tracks the joint-rate reference ``reference.dtheta`` (6,) [rad/s] of one robot; stateless."""

    def __init__(self, nominal: RobotParams, settings: VelocityLoopSettings, dt: float):
        if settings.time_constant < 2 * dt:
            raise ConfigError(f"{settings.key('time_constant')}: must be >= 2 sim.dt ({2 * dt:g} s) for a "
                              f"stable loop at the zero-order hold, got {settings.time_constant}")
        self.time_constant = settings.time_constant
        self._model = build_model(nominal)
        self._data = self._model.createData()

    def reset(self, measurement: Measurement, reference: ReferenceSample) -> None:
        pass

    def step(self, measurement: Measurement, reference: ReferenceSample) -> np.ndarray:
        H = free_floating_inertia(self._model, self._data, measurement.q)
        return H @ (reference.dtheta - measurement.dtheta) / self.time_constant


@dataclass
class GenerationResult:
    """All trajectories (time-major rows) and the summary the simulate stage reports."""

    frame: pd.DataFrame
    momentum: np.ndarray            # (rows, 6) aligned with frame
    summary: dict


def simulate_trajectories(robot: RobotParams, plant: PlantSettings, gen: DataGenSettings, seed: int,
                          trajs: list[int]) -> EpisodeResult:
    """Trajectories ``trajs`` integrated together as one batch: robot b draws from ``[seed, trajs[b]]``."""
    sim = Simulator.of(robot, plant, batch=len(trajs))
    sim.reset()
    references = [RandomRates(gen.excitation, plant.theta0, plant.dt, np.random.default_rng([seed, t])) for t in trajs]
    loop = VelocityLoop(robot, gen.velocity_loop, plant.dt)   # stateless: one serves every robot
    return run_episode(sim, [loop] * len(trajs), references, gen.steps)


def to_columns(result: EpisodeResult, trajs: list[int]) -> dict[str, np.ndarray]:
    """Trajectory-schema columns (``ffsr.data``), rows ordered by trajectory then step."""
    T, B = result.steps, len(trajs)
    cols = {"traj": np.repeat(np.asarray(trajs, float), T), "step": np.tile(np.arange(T, dtype=float), B),
            "t": np.tile(result.t, B)}
    blocks = ((data.BASE_POS, result.base_position), (data.BASE_QUAT, result.base_quat), (data.BASE_VEL, result.base_velocity),
              (data.BASE_OMEGA, result.base_omega), (data.THETA, result.theta), (data.DTHETA, result.dtheta),
              (data.TORQUE, result.u), (data.DIST, result.disturbance), (data.EE, result.ee))
    for names, x in blocks:
        for c, xc in zip(names, np.moveaxis(x, -1, 0)):   # xc (T, B)
            cols[c] = xc.T.reshape(-1)
    return cols


@dataclass
class ChunkDiagnostics:
    """What the summary reports about a chunk, computed from its EpisodeResult."""

    max_linear_momentum: float      # [N s]
    max_angular_momentum: float     # [N m s]
    jacobian_sq_err: float          # sum over transitions of ||p(k+1) - p(k) - J_g dtheta dt||^2 [m^2]
    jacobian_count: int
    saturated: np.ndarray           # steps per joint at the torque limit
    sign_flips: np.ndarray          # steps per joint where the applied torque changed sign


def diagnostics(result: EpisodeResult, true_model, dt: float, torque_limit: float) -> ChunkDiagnostics:
    """Momentum drift, the exact-Jacobian floor of the one-step EE prediction, saturation and chatter.

    ``true_model`` is the plant's own (perturbed) model: the floor is what the exact generalized
    Jacobian achieves, a diagnostic of the data, never something a controller sees.
    """
    norms = np.linalg.norm(result.momentum.reshape(-1, 2, 3), axis=2)
    true_data = true_model.createData()
    q, dth, ee = result.q, result.dtheta, result.ee
    T, B = result.steps, q.shape[1]
    pred = np.array([[generalized_jacobian(true_model, true_data, q[k, b]) @ dth[k, b] for b in range(B)]
                     for k in range(T - 1)]) * dt
    u, cmd = result.u, result.u_cmd
    return ChunkDiagnostics(float(norms[:, 0].max()), float(norms[:, 1].max()),
                            float(np.sum((ee[1:] - ee[:-1] - pred) ** 2)), (T - 1) * B,
                            np.sum(np.abs(cmd) >= torque_limit, axis=(0, 1)).astype(float),
                            np.sum(np.sign(u[1:]) * np.sign(u[:-1]) < 0, axis=(0, 1)).astype(float))


def _chunk_job(args) -> tuple[dict, np.ndarray, ChunkDiagnostics]:
    robot, plant, gen, seed, trajs = args
    res = simulate_trajectories(robot, plant, gen, seed, trajs)
    true_model = build_model(plant_robot(robot, plant))
    momentum = np.moveaxis(res.momentum, 1, 0).reshape(-1, 6)   # rows ordered like to_columns
    return to_columns(res, trajs), momentum, diagnostics(res, true_model, plant.dt, plant.torque_limit)


def generate(robot: RobotParams, plant: PlantSettings, gen: DataGenSettings, seed: int) -> GenerationResult:
    """Simulate ``gen.num_trajectories`` random-motion runs, in chunks of ``excitation.batch`` across processes."""
    ex = gen.excitation
    ids = list(range(gen.num_trajectories))
    chunks = [ids[i:i + ex.batch] for i in range(0, len(ids), ex.batch)]
    workers = min(len(chunks), ex.workers or os.cpu_count() or 1)
    jobs = [(robot, plant, gen, seed, c) for c in chunks]
    if workers <= 1:
        results = []
        for i, j in enumerate(jobs):
            results.append(_chunk_job(j))
            log.info("simulated trajectories %d-%d (%d/%d chunks)", j[-1][0], j[-1][-1], i + 1, len(jobs))
    else:
        with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
            results = list(pool.map(_chunk_job, jobs))
    cols = {c: np.concatenate([r[0][c] for r in results]) for c in data.TRAJECTORY_COLUMNS}
    frame = data.to_frame(cols)
    momentum = np.concatenate([r[1] for r in results])
    diag = [r[2] for r in results]
    steps = gen.num_trajectories * gen.steps
    jac_n = sum(d.jacobian_count for d in diag)
    summary = {
        "num_trajectories": gen.num_trajectories,
        "steps": gen.steps,
        "rows": len(frame),
        "max_linear_momentum_Ns": max(d.max_linear_momentum for d in diag),
        "max_angular_momentum_Nms": max(d.max_angular_momentum for d in diag),
        "jacobian_floor_rmse_m": float(np.sqrt(sum(d.jacobian_sq_err for d in diag) / max(jac_n, 1))),
        "saturation_fraction": (sum(d.saturated for d in diag) / steps).tolist(),
        "sign_flip_fraction": (sum(d.sign_flips for d in diag) / steps).tolist(),
    }   # no worker count: the data do not depend on it (the same bytes from one process or several)
    return GenerationResult(frame, momentum, summary)
