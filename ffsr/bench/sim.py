"""Simulator cost per robot and RK4 substep, and the real-time factor per core at the configured substep,
beside the bare pinocchio calls one substep needs (4 aba + 1 integrate, called from Python) and the
batched aba alone; for a batch of identical robots (one ``abaInParallel`` over a ModelPool) and for one of
robots that each differ (the Monte Carlo draws: one ``aba`` per robot on its own model). One process, one
thread."""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from ffsr.bench.result import BenchResult, best_of
from ffsr.config import PlantSettings, RobotParams
from ffsr.robot import build_model, neutral
from ffsr.sim import RobotVariation, Simulator


def bench_sim(robot: RobotParams, plant: PlantSettings, seconds: float, batches: tuple[int, ...]) -> BenchResult:
    h = plant.dt / plant.substeps
    steps = max(1, int(round(seconds / plant.dt)))
    model = build_model(robot)
    data = model.createData()
    rng = np.random.default_rng(0)
    q, v, tau = neutral(model, plant.theta0), rng.normal(size=12) * 0.1, rng.normal(size=12)
    n_sub = steps * plant.substeps

    def bare():
        for _ in range(n_sub):
            for _ in range(4):
                pin.aba(model, data, q, v, tau)
            pin.integrate(model, q, v * h)

    t_bare = best_of(bare) / n_sub
    rows = []
    for B in batches:
        sim = Simulator.of(robot, plant, batch=B)
        sim.reset(dtheta=rng.uniform(-1, 1, (B, 6)))
        u = rng.uniform(-1, 1, (B, 6))

        def ours(sim=sim):
            for _ in range(steps):
                sim.step(u)

        t_ours = best_of(ours) / (n_sub * B)
        draws = [RobotVariation(rng.uniform(0.8, 1.2, 7), rng.uniform(0.8, 1.2, 7), 0.01, rng.uniform(0, 0.6))
                 for _ in range(B)]
        sim = Simulator.of(robot, plant, draws)
        sim.reset(dtheta=rng.uniform(-1, 1, (B, 6)))
        t_distinct = best_of(lambda: ours(sim)) / (n_sub * B)
        pool = pin.ModelPool(model, B)
        Q, V, T = np.tile(q[:, None], (1, B)), np.tile(v[:, None], (1, B)), np.tile(tau[:, None], (1, B))
        t_aba = best_of(lambda: [pin.abaInParallel(1, pool, Q, V, T) for _ in range(4 * 200)]) / (200 * B)
        rows.append({"batch": B, "us_per_robot_substep": t_ours * 1e6, "realtime_factor": h / t_ours,
                     "distinct_us_per_robot_substep": t_distinct * 1e6, "distinct_rtf": h / t_distinct,
                     "bare_python_us": t_bare * 1e6, "bare_rtf": h / t_bare,
                     "batched_aba_us": t_aba * 1e6, "ours_over_bare": t_ours / t_bare})
    return BenchResult(f"simulator, RK4 substep {h * 1e3:g} ms, one core (real-time factor = simulated / wall time)",
                       rows, "batch")
