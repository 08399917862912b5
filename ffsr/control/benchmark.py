"""Latency of the controllers and of other ways to pose TFO-MPC's QP, measured side by side.

``controller_latency`` runs case 1 once per (controller, QP backend) with the garbage collector off and
reports the per-step controller time (DEN, lift, linear term and solve for the MPCs) beside the plant's
own time per simulated second. ``qp_formulations`` re-solves the QPs TFO-MPC met in that run with: our
condensed QP in daqp (the exact reference) and in OSQP at several tolerances, the same problem posed
naively in CVXPY (states and inputs as variables, dynamics as constraints, parameters for z_0 and r),
and the uncondensed sparse problem in OSQP directly (what OSQP's own MPC example does).
"""
from __future__ import annotations

import gc
import time

import numpy as np
import scipy.sparse as sp

from ffsr.control.qp import CondensedMPC, DAQPBackend, OSQPBackend, _silenced
from ffsr.episode import run_episode
from ffsr.references import EEPath
from ffsr.sim import Simulator


def stats_ms(seconds: np.ndarray) -> dict:
    ms = 1e3 * np.asarray(seconds)
    return {"mean_ms": float(ms.mean()), "p50_ms": float(np.percentile(ms, 50)),
            "p99_ms": float(np.percentile(ms, 99)), "max_ms": float(ms.max()), "n": int(len(ms))}


def controller_latency(robot, plant, case, build, variants, steps: int):
    """Per variant (label, controller name, settings): latency stats and the captured QP linear terms."""
    rows, captured = [], {}
    for label, name, s in variants:
        sim = Simulator(robot, plant)
        sim.reset(case.theta0)
        c = build(name, s)
        seen = []   # (z0, r0) of every QP, recorded as the MPC forms its linear term
        if hasattr(c, "mpc"):
            lin = c.mpc.linear_term
            c.mpc.linear_term = lambda z0, r0, _lin=lin, _seen=seen: (_seen.append((z0.copy(), r0.copy())),
                                                                      _lin(z0, r0))[1]
        gc.collect()
        gc.disable()
        try:
            t0 = time.perf_counter()
            res = run_episode(sim, c, EEPath.from_case(case), steps)
            wall = time.perf_counter() - t0
        finally:
            gc.enable()
        simulated = steps * plant.dt
        ctrl_total = float(res.controller_time.sum())
        rows.append({"variant": label, **stats_ms(res.controller_time),
                     "controller_s_per_sim_s": ctrl_total / simulated,
                     "plant_and_loop_s_per_sim_s": (wall - ctrl_total) / simulated,
                     "episode_wall_s_per_sim_s": wall / simulated,
                     "qp_failures": int(getattr(c, "qp_failures", 0))})
        if seen:
            captured[label] = (c, np.array([z for z, _ in seen]), np.array([r for _, r in seen]))
    return rows, captured


def _time_solves(solve, fs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    out, times = [], []
    gc.disable()
    try:
        for f in fs:
            t0 = time.perf_counter()
            out.append(solve(f))
            times.append(time.perf_counter() - t0)
    finally:
        gc.enable()
    return np.array(out), np.array(times)


def uncondensed_osqp(mpc: CondensedMPC, Qz, QN, R, eps: float, max_iter: int):
    """The sparse MPC QP over w = [z_1 .. z_Np, u_0 .. u_(Np-1)]: dynamics as equality rows, box on u.
    Returns solve(z0, r) -> U."""
    import osqp

    A, B, C = mpc.A, mpc.B, mpc.C
    d, Np, nu = A.shape[0], mpc.layout.horizon, 6
    q_x = np.concatenate([np.tile(Qz, Np - 1), QN])
    Qz_lift = sp.kron(sp.eye(Np), sp.csc_matrix(C)).T @ sp.diags(q_x) @ sp.kron(sp.eye(Np), sp.csc_matrix(C))
    P = sp.block_diag([2 * Qz_lift, 2 * sp.diags(np.tile(R, Np))], format="csc")
    Ax = sp.kron(sp.eye(Np), -sp.eye(d)) + sp.kron(sp.eye(Np, k=-1), sp.csc_matrix(A))
    Bu = sp.kron(sp.eye(Np), sp.csc_matrix(B))
    Aeq = sp.hstack([Ax, Bu])
    Aineq = sp.hstack([sp.csc_matrix((Np * nu, Np * d)), sp.eye(Np * nu)])
    Acon = sp.vstack([Aeq, Aineq], format="csc")
    CtQ = sp.kron(sp.eye(Np), sp.csc_matrix(C)).T @ sp.diags(q_x)
    prob = osqp.OSQP()
    n_eq = Np * d
    lo = np.concatenate([np.zeros(n_eq), mpc.lb])
    hi = np.concatenate([np.zeros(n_eq), mpc.ub])
    prob.setup(sp.triu(P, format="csc"), np.zeros(P.shape[0]), Acon, lo, hi, eps_abs=eps, eps_rel=eps,
               polishing=True, warm_starting=True, max_iter=max_iter, verbose=False)

    def solve(z0, r):
        beq = np.zeros(n_eq)
        beq[:d] = -A @ z0
        lo[:n_eq], hi[:n_eq] = beq, beq
        q = np.concatenate([-2 * CtQ @ np.tile(r, Np), np.zeros(Np * nu)])
        prob.update(q=q, l=lo, u=hi)
        res = _silenced(lambda: prob.solve(raise_error=False))
        return res.x[Np * d:]
    return solve


def cvxpy_naive(mpc: CondensedMPC, Qz, QN, R, eps: float):
    """The QP as a modeller writes it: variables z, u; dynamics constraints; parameters z_0 and r."""
    import cvxpy as cp

    A, B, C = mpc.A, mpc.B, mpc.C
    d, Np = A.shape[0], mpc.layout.horizon
    z = cp.Variable((Np + 1, d))
    u = cp.Variable((Np, 6))
    z0, r = cp.Parameter(d), cp.Parameter(12)
    cost, cons = 0, [z[0] == z0]
    for i in range(Np):
        cons += [z[i + 1] == A @ z[i] + B @ u[i], cp.abs(u[i]) <= mpc.ub[0]]
        cost += cp.sum(cp.multiply(R, cp.square(u[i])))
        cost += cp.sum(cp.multiply(Qz if i + 1 < Np else QN, cp.square(r - C @ z[i + 1])))
    prob = cp.Problem(cp.Minimize(cost), cons)

    def solve(z0_val, r_val):
        z0.value, r.value = z0_val, r_val
        prob.solve(solver=cp.OSQP, eps_abs=eps, eps_rel=eps, polish=True, warm_start=True, max_iter=20000)
        return u.value.ravel()
    return solve


def random_states(dkn, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(z_0, r_0) at unrelated random joint states and targets a step away: no warm start helps, and
    many of these QPs have active torque bounds."""
    rng = np.random.default_rng(seed)
    x = np.hstack([rng.normal(np.pi / 4, 0.5, (n, 6)), rng.normal(0, 0.5, (n, 6))])
    r = x + rng.normal(0, [0.05] * 6 + [1.0] * 6, (n, 12))
    return np.array([dkn.lift(xi) for xi in x]), r


def osqp_accuracy(mpc, s, fs: np.ndarray, exact: np.ndarray, label: str) -> list[dict]:
    rows = []
    for eps, polish in ((1e-3, False), (1e-3, True), (1e-5, True), (s.osqp_eps, True)):
        res, t = _time_solves(OSQPBackend(mpc.H, mpc.lb, mpc.ub, eps=eps, max_iter=s.qp_max_iter,
                                          polishing=polish).solve, fs)
        U = np.array([r.U for r in res])
        rows.append({"formulation": f"{label}OSQP eps {eps:g}{' + polish' if polish else ''}", **stats_ms(t),
                     "max_err_Nm": float(np.abs(U - exact).max()),
                     "not_solved": int(sum(not r.ok for r in res))})
    return rows


def qp_formulations(c, z0s: np.ndarray, rs: np.ndarray, n_cvxpy: int) -> list[dict]:
    """Every formulation on the same QPs (z_0, r_0 of a run), with its worst torque error against daqp's
    exact solution; then OSQP's tolerances again on QPs at random states."""
    mpc, s = c.mpc, c.s
    fs = np.array([CondensedMPC.linear_term(mpc, z, r) for z, r in zip(z0s, rs)])
    H, lb, ub = mpc.H, mpc.lb, mpc.ub
    exact, t_daqp = _time_solves(DAQPBackend(H, lb, ub, iter_limit=s.qp_max_iter).solve, fs)
    exact = np.array([r.U for r in exact])
    rows = [{"formulation": "condensed, daqp (exact reference)", **stats_ms(t_daqp), "max_err_Nm": 0.0}]
    rows += osqp_accuracy(mpc, s, fs, exact, "condensed, ")
    rz, rr = random_states(c.dkn, 500, 0)
    f_rand = np.array([CondensedMPC.linear_term(mpc, z, r) for z, r in zip(rz, rr)])
    ex_rand, t = _time_solves(DAQPBackend(H, lb, ub, iter_limit=s.qp_max_iter).solve, f_rand)
    ex_rand = np.array([r.U for r in ex_rand])
    rows.append({"formulation": "random states: condensed, daqp", **stats_ms(t), "max_err_Nm": 0.0,
                 "active_bounds": int(np.sum(np.isclose(np.abs(ex_rand), ub[0])))})
    rows += osqp_accuracy(mpc, s, f_rand, ex_rand, "random states: ")
    Qz, QN, R = s.Qz, s.terminal_scale * s.Qz, s.R
    sparse = uncondensed_osqp(mpc, Qz, QN, R, s.osqp_eps, s.qp_max_iter)
    U, t = _time_solves(lambda zr: sparse(*zr), list(zip(z0s, rs)))
    rows.append({"formulation": f"uncondensed sparse, OSQP eps {s.osqp_eps:g} + polish", **stats_ms(t),
                 "max_err_Nm": float(np.abs(U - exact).max())})
    try:
        naive = cvxpy_naive(mpc, Qz, QN, R, s.osqp_eps)
    except ImportError:
        rows.append({"formulation": "CVXPY (not installed: pip install cvxpy)"})
        return rows
    idx = np.linspace(0, len(fs) - 1, min(n_cvxpy, len(fs))).astype(int)
    U, t = _time_solves(lambda zr: naive(*zr), [(z0s[i], rs[i]) for i in idx])
    rows.append({"formulation": "naive CVXPY -> OSQP, same tolerance", **stats_ms(t),
                 "max_err_Nm": float(np.abs(U - exact[idx]).max())})
    return rows
