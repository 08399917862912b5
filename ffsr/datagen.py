"""Random-motion training data (paper section 4): desired joint rates drawn uniformly, tracked by a
proportional velocity loop on the nominal free-floating joint-space inertia.

The desired rate of joint j is re-drawn from U(-dtheta_max_j, dtheta_max_j) every ``redraw_interval``
and blended from the previous draw with a half-cosine over that interval, so it is C^1 and the loop
needs no torque spikes. Workspace: at each re-draw, a joint whose angle would end the next interval
outside ``theta0 +- theta_range`` gets its new rate pointed back toward ``theta0``.

Velocity loop: u = H*(theta) (dtheta_d - dtheta) / time_constant, where H* = Hm - Hbm^T Hb^-1 Hbm is
the nominal free-floating joint-space inertia, so every joint has the same closed-loop pole
1 - dt / time_constant at the zero-order hold whatever its inertia (0.01 to 1 kg m^2 here).
"""
from __future__ import annotations

import logging
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
import multiprocessing as mp

import numpy as np
import pandas as pd

from ffsr import data as D
from ffsr.config import ExcitationSettings, RobotParams, SimSettings
from ffsr.robot import N_JOINTS, build_model, ee_position, free_floating_inertia, generalized_jacobian
from ffsr.sim import Simulator

log = logging.getLogger(__name__)


@dataclass
class ChunkResult:
    """Columns of a chunk of trajectories and its diagnostics."""

    columns: dict[str, np.ndarray]
    momentum: np.ndarray            # (rows, 6) total momentum per row: linear [N s], angular [N m s], world
    max_linear_momentum: float
    max_angular_momentum: float
    jacobian_sq_err: float          # sum over transitions of ||p(k+1) - p(k) - J_g dtheta dt||^2 [m^2]
    jacobian_count: int
    saturated: np.ndarray = field(default_factory=lambda: np.zeros(N_JOINTS))   # steps per joint
    sign_flips: np.ndarray = field(default_factory=lambda: np.zeros(N_JOINTS))  # steps per joint


@dataclass
class GenerationResult:
    """All trajectories (time-major rows) and the summary the simulate stage reports."""

    frame: pd.DataFrame
    momentum: np.ndarray            # (rows, 6) aligned with frame
    summary: dict


def desired_rates(rng: np.random.Generator, ex: ExcitationSettings) -> np.ndarray:
    return rng.uniform(-ex.dtheta_max, ex.dtheta_max)


def _simulate_chunk(params: RobotParams, sim_s: SimSettings, ex: ExcitationSettings, seed: int,
                    trajs: list[int]) -> ChunkResult:
    B, n, dt = len(trajs), ex.steps, sim_s.dt
    rngs = [np.random.default_rng([seed, t]) for t in trajs]
    sim = Simulator(params, sim_s, batch=B)
    nominal = build_model(params)
    nd = nominal.createData()
    state = sim.reset(np.broadcast_to(ex.theta0, (B, N_JOINTS)))
    n_redraw = max(1, int(round(ex.redraw_interval / dt)))

    cols = {c: np.zeros((B, n)) for c in D.TRAJECTORY_COLUMNS}
    mom = np.zeros((B, n, 6))
    v_prev = np.zeros((B, N_JOINTS))
    v_next = np.zeros((B, N_JOINTS))
    jac_sq, jac_n = 0.0, 0
    prev_p, prev_pred = None, None
    sat = np.zeros(N_JOINTS)
    flips = np.zeros(N_JOINTS)
    prev_u = np.zeros((B, N_JOINTS))
    u = np.zeros((B, N_JOINTS))
    ee = np.empty((B, 3))
    pred = np.empty((B, 3))
    for k in range(n):
        if k % n_redraw == 0:
            v_prev = v_next
            v_next = np.stack([desired_rates(r, ex) for r in rngs])
            end = state.theta + n_redraw * dt * 0.5 * (v_prev + v_next)
            out = np.abs(end - ex.theta0) > ex.theta_range
            inward = -np.sign(state.theta - ex.theta0)
            v_next = np.where(out, inward * np.abs(v_next), v_next)
        s = (k % n_redraw) / n_redraw
        v_d = v_prev + (v_next - v_prev) * 0.5 * (1.0 - np.cos(np.pi * s))
        mom[:, k] = sim.momentum(state)
        for b in range(B):
            q = state.q[b]
            u[b] = free_floating_inertia(nominal, nd, q) @ (v_d[b] - state.dtheta[b]) / ex.time_constant
            ee[b] = ee_position(sim.model, sim.data, q)
            pred[b] = generalized_jacobian(sim.model, sim.data, q) @ state.dtheta[b] * dt
        if prev_p is not None:
            jac_sq += float(np.sum((ee - prev_p - prev_pred) ** 2))
            jac_n += B
        prev_p, prev_pred = ee.copy(), pred.copy()
        u_applied = sim.saturate(u)
        sat += np.sum(np.abs(u) >= sim_s.torque_limit, axis=0)
        if k > 0:
            flips += np.sum(np.sign(u_applied) * np.sign(prev_u) < 0, axis=0)
        prev_u = u_applied.copy()

        w_lin, w_ang = state.base_twist_world()
        blocks = ((D.BASE_POS + D.BASE_QUAT, state.q[:, :7]), (D.BASE_VEL, w_lin), (D.BASE_OMEGA, w_ang),
                  (D.THETA, state.theta), (D.DTHETA, state.dtheta), (D.TORQUE, u_applied),
                  (D.DIST, np.broadcast_to(sim.disturbance(state.t), (B, N_JOINTS))), (D.EE, ee))
        cols["traj"][:, k], cols["step"][:, k], cols["t"][:, k] = trajs, k, state.t
        for names, x in blocks:
            for c, xc in zip(names, x.T):
                cols[c][:, k] = xc
        state = sim.step(u_applied)
    norms = np.linalg.norm(mom.reshape(-1, 2, 3), axis=2)
    return ChunkResult({c: v.reshape(-1) for c, v in cols.items()}, mom.reshape(-1, 6),
                       float(norms[:, 0].max()), float(norms[:, 1].max()), jac_sq, jac_n, sat, flips)


def _chunk_job(args):
    return _simulate_chunk(*args)


def generate(params: RobotParams, sim_s: SimSettings, ex: ExcitationSettings, seed: int) -> GenerationResult:
    """Simulate ``ex.num_trajectories`` random-motion runs, in chunks of ``ex.batch`` across processes.

    Each trajectory draws from its own generator seeded by (seed, traj) and chunks are fixed by
    ``ex.batch``, so the result does not depend on the number of worker processes.
    """
    t0 = time.perf_counter()
    ids = list(range(ex.num_trajectories))
    chunks = [ids[i:i + ex.batch] for i in range(0, len(ids), ex.batch)]
    workers = min(len(chunks), ex.workers or os.cpu_count() or 1)
    jobs = [(params, sim_s, ex, seed, c) for c in chunks]
    results: list[ChunkResult] = []
    if workers <= 1:
        for i, j in enumerate(jobs):
            results.append(_chunk_job(j))
            log.info("simulated trajectories %d-%d (%d/%d chunks)", j[-1][0], j[-1][-1], i + 1, len(jobs))
    else:
        with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
            for i, r in enumerate(pool.map(_chunk_job, jobs)):
                results.append(r)
                log.info("simulated chunk %d/%d", i + 1, len(jobs))
    cols = {c: np.concatenate([r.columns[c] for r in results]) for c in D.TRAJECTORY_COLUMNS}
    frame = D.to_frame(cols)
    momentum = np.concatenate([r.momentum for r in results])
    steps = ex.num_trajectories * ex.steps
    jac_n = sum(r.jacobian_count for r in results)
    summary = {
        "num_trajectories": ex.num_trajectories,
        "steps": ex.steps,
        "rows": len(frame),
        "max_linear_momentum_Ns": max(r.max_linear_momentum for r in results),
        "max_angular_momentum_Nms": max(r.max_angular_momentum for r in results),
        "jacobian_floor_rmse_m": float(np.sqrt(sum(r.jacobian_sq_err for r in results) / max(jac_n, 1))),
        "saturation_fraction": (sum(r.saturated for r in results) / steps).tolist(),
        "sign_flip_fraction": (sum(r.sign_flips for r in results) / steps).tolist(),
        "wall_time_s": time.perf_counter() - t0,
        "workers": workers,
    }
    return GenerationResult(frame, momentum, summary)
