"""Latency of the controllers and of other ways to pose TFO-MPC's QP, measured side by side.

``controller_latency`` runs case 1 once per (controller, QP backend) with the garbage collector off and
reports the per-step controller time (reference layer, lift, linear term and solve for the MPCs) beside the
plant's own time per simulated second. ``qp_formulations`` re-solves the QPs TFO-MPC met in that run (the
MPC keeps each step's QP in ``last``) with: our condensed QP in daqp (the exact reference) and in OSQP at
several tolerances, the same problem posed naively in CVXPY (states and inputs as variables, dynamics as
constraints, parameters for z_0 and r), and the uncondensed sparse problem in OSQP directly (what OSQP's
own MPC example does).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ffsr.bench.result import BenchResult, stats_ms, timed, timed_episode
from ffsr.cases import ControlSetup
from ffsr.config import CaseSettings, PlantSettings
from ffsr.control.mpc import QPRecord
from ffsr.control.qp import CondensedMPC, DAQPBackend, OSQPBackend, stdout_silenced


@dataclass
class QPLog:
    """Wraps a controller and keeps the QP (``last``) of every step it takes, if it solves one."""

    inner: object
    records: list[QPRecord] = field(default_factory=list)

    def reset(self, measurement, reference) -> None:
        self.inner.reset(measurement, reference)

    def step(self, measurement, reference) -> np.ndarray:
        u = self.inner.step(measurement, reference)
        last = getattr(self.inner, "last", None)
        if last is not None:
            self.records.append(last)
        return u


def controller_latency(setup: ControlSetup, plant: PlantSettings, case: CaseSettings, variants, steps: int):
    """Per variant (label, controller name, controller settings, lifted model or None for controller.model):
    latency stats; and per variant the controller and its QPs."""
    rows, captured = [], {}
    for label, name, ctrl, model in variants:
        c = QPLog(setup.with_settings(ctrl or setup.settings).build(name, plant, model))
        res, wall = timed_episode(setup.nominal, plant, case, c, steps)
        simulated = steps * plant.dt
        ctrl_total = float(res.controller_time.sum())
        rows.append({"variant": label, **stats_ms(res.controller_time[:, 0]),
                     "controller_s_per_sim_s": ctrl_total / simulated,
                     "plant_and_loop_s_per_sim_s": (wall - ctrl_total) / simulated,
                     "episode_wall_s_per_sim_s": wall / simulated,
                     "qp_failures": int(getattr(c.inner, "qp_failures", 0))})
        if c.records:
            captured[label] = (c.inner, c.records)
    return rows, captured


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
    Acon = sp.vstack([sp.hstack([Ax, Bu]), sp.hstack([sp.csc_matrix((Np * nu, Np * d)), sp.eye(Np * nu)])],
                     format="csc")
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
        return stdout_silenced(lambda: prob.solve(raise_error=False)).x[Np * d:]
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


def random_states(model, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(z_0, r_0) at unrelated random joint states and targets a step away: no warm start helps, and
    many of these QPs have active torque bounds."""
    rng = np.random.default_rng(seed)
    x = np.hstack([rng.normal(np.pi / 4, 0.5, (n, 6)), rng.normal(0, 0.5, (n, 6))])
    r = x + rng.normal(0, [0.05] * 6 + [1.0] * 6, (n, 12))
    return np.array([model.lift(xi) for xi in x]), r


def osqp_accuracy(mpc, s, fs: np.ndarray, exact: np.ndarray, label: str) -> list[dict]:
    rows = []
    for eps, polish in ((1e-3, False), (1e-3, True), (1e-5, True), (s.osqp_eps, True)):
        res, t = timed(OSQPBackend(mpc.H, mpc.lb, mpc.ub, eps=eps, max_iter=s.qp_max_iter, polishing=polish).solve, fs)
        U = np.array([r.U for r in res])
        rows.append({"formulation": f"{label}OSQP eps {eps:g}{' + polish' if polish else ''}", **stats_ms(t),
                     "max_err_Nm": float(np.abs(U - exact).max()),
                     "not_solved": int(sum(not r.ok for r in res))})
    return rows


def qp_formulations(c, records: list[QPRecord], n_cvxpy: int) -> list[dict]:
    """Every formulation on the same QPs (those of a run), with its worst torque error against daqp's exact
    solution; then OSQP's tolerances again on QPs at random states."""
    mpc, s = c.mpc, c.s
    fs = np.array([r.f for r in records])
    z0s, rs = np.array([r.z0 for r in records]), np.array([r.r for r in records])
    H, lb, ub = mpc.H, mpc.lb, mpc.ub
    exact, t_daqp = timed(DAQPBackend(H, lb, ub, iter_limit=s.qp_max_iter).solve, fs)
    exact = np.array([r.U for r in exact])
    rows = [{"formulation": "condensed, daqp (exact reference)", **stats_ms(t_daqp), "max_err_Nm": 0.0}]
    rows += osqp_accuracy(mpc, s, fs, exact, "condensed, ")
    rz, rr = random_states(c.model, 500, 0)
    f_rand = np.array([mpc.linear_term(z, r) for z, r in zip(rz, rr)])
    ex_rand, t = timed(DAQPBackend(H, lb, ub, iter_limit=s.qp_max_iter).solve, f_rand)
    ex_rand = np.array([r.U for r in ex_rand])
    rows.append({"formulation": "random states: condensed, daqp", **stats_ms(t), "max_err_Nm": 0.0,
                 "active_bounds": int(np.sum(np.isclose(np.abs(ex_rand), ub[0])))})
    rows += osqp_accuracy(mpc, s, f_rand, ex_rand, "random states: ")
    Qz, QN, R = s.Qz, s.terminal_scale * s.Qz, s.R
    sparse = uncondensed_osqp(mpc, Qz, QN, R, s.osqp_eps, s.qp_max_iter)
    U, t = timed(lambda zr: sparse(*zr), list(zip(z0s, rs)))
    rows.append({"formulation": f"uncondensed sparse, OSQP eps {s.osqp_eps:g} + polish", **stats_ms(t),
                 "max_err_Nm": float(np.abs(np.array(U) - exact).max())})
    try:
        naive = cvxpy_naive(mpc, Qz, QN, R, s.osqp_eps)
    except ImportError:
        rows.append({"formulation": "CVXPY (not installed: pip install cvxpy)"})
        return rows
    idx = np.linspace(0, len(fs) - 1, min(n_cvxpy, len(fs))).astype(int)
    U, t = timed(lambda zr: naive(*zr), [(z0s[i], rs[i]) for i in idx])
    rows.append({"formulation": "naive CVXPY -> OSQP, same tolerance", **stats_ms(t),
                 "max_err_Nm": float(np.abs(np.array(U) - exact[idx]).max())})
    return rows


MPCS = ("tfo_mpc", "dk_mpc")


def bench_control(setup: ControlSetup, plant: PlantSettings, case: CaseSettings, steps: int,
                  n_cvxpy: int = 300) -> BenchResult:
    """Every controller of the setup (the two MPCs under each QP backend, fixed and adapted online), the two
    MPCs with daqp on every
    other lifted model of the setup (a state-dependent B(z) rebuilds the condensed QP each step), then
    TFO-MPC's QPs re-solved."""
    variants = []
    for name in setup.specs:
        if name in MPCS:
            variants += [(f"{name} / {qp}", name, setup.settings.replace(qp_solver=qp), None) for qp in ("osqp", "daqp")]
        else:
            variants.append((name, name, None, None))
    daqp = setup.settings.replace(qp_solver="daqp")
    variants += [(f"{name} / {qp} / adapt={a}", name, setup.settings.replace(qp_solver=qp, adapt=a), None)
                 for name in setup.specs if name in MPCS for qp in ("daqp", "osqp") for a in ("rls",)]
    variants += [(f"{name} / daqp @ {model}", name, daqp, model) for model in setup.lifted
                 if model != setup.settings.model for name in setup.specs if name in MPCS]
    rows, captured = controller_latency(setup, plant, case, variants, steps)
    result = BenchResult(f"controller step on case {case.id}, {steps} steps, gc off [ms per step; s per simulated s]",
                         rows, "variant")
    if "tfo_mpc / daqp" in captured:
        c, records = captured["tfo_mpc / daqp"]
        result.more.append(BenchResult(f"TFO-MPC's {len(records)} QPs of that run ({c.mpc.layout.size} variables), "
                                       "then 500 at random states; per solve [ms]; max |U - exact| [N m]",
                                       qp_formulations(c, records, min(n_cvxpy, len(records))), "formulation"))
    return result
