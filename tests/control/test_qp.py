"""The condensed MPC against a step-by-step rollout, every QP backend against an exact solution."""
import numpy as np
import pytest
from scipy.optimize import lsq_linear

from ffsr.control.qp import CondensedMPC, make_backend


def exact_box_qp(H, f, lb, ub):
    """min 1/2 U'HU + f'U on a box, by bounded-variable least squares (an exact active-set method) on
    ||L'U + L^-1 f||^2 with H = L L'."""
    L = np.linalg.cholesky(H)
    res = lsq_linear(L.T, -np.linalg.solve(L, f), bounds=(lb, ub), method="bvls", tol=1e-14, lsmr_tol=None)
    return res.x


@pytest.fixture(scope="module")
def s(ctrl):
    return ctrl.mpc


@pytest.fixture(scope="module")
def mpc(linear_dkn, s, plant):
    return CondensedMPC(linear_dkn.A, linear_dkn.B, linear_dkn.C, s.horizon, s.Qz, s.terminal_scale * s.Qz, s.R,
                        plant.torque_limit)


def test_prediction_matrices_match_a_rollout():
    rng = np.random.default_rng(0)
    d, Np = 20, 7
    A = rng.normal(size=(d, d)) / np.sqrt(d)
    B, C = rng.normal(size=(d, 6)), rng.normal(size=(12, d))
    m = CondensedMPC(A, B, C, Np, np.ones(12), np.ones(12), np.ones(6), 5.0)
    z0, U = rng.normal(size=d), rng.normal(size=6 * Np)
    z, X = z0, []
    for u in m.layout.plan(U):
        z = A @ z + B @ u
        X.append(C @ z)
    assert np.allclose(m.predict(z0, U), X, rtol=1e-12, atol=1e-12)


def test_qp_objective_is_the_mpc_cost(mpc, s):
    """1/2 U'HU + f'U equals sum_i ||r_i - x_i||^2_Qi + ||u_i||^2_R up to a U-independent constant."""
    rng = np.random.default_rng(1)
    z0, r = rng.normal(size=12), rng.normal(size=12)
    q = np.vstack([np.tile(s.Qz, (s.horizon - 1, 1)), s.terminal_scale * s.Qz])

    def direct(U):
        X = mpc.predict(z0, U)
        return np.sum(q * (r - X) ** 2) + np.sum(s.R * mpc.layout.plan(U) ** 2)

    f = mpc.linear_term(z0, r)
    assert np.allclose(f, mpc.linear_term_stack(z0, np.tile(r, (s.horizon, 1))))
    U1, U2 = rng.uniform(-5, 5, (2, mpc.layout.size))
    assert direct(U1) - direct(U2) == pytest.approx(mpc.cost(U1, f) - mpc.cost(U2, f), rel=1e-9)


def random_problems(mpc, n, seed):
    """Linear terms at random states near the data and targets a step ahead: many hit the box."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        x = np.concatenate([rng.normal(0, 0.5, 6), rng.normal(0, 0.5, 6)])
        yield mpc.linear_term(x, x + rng.normal(0, [0.05] * 6 + [1.0] * 6))


@pytest.mark.parametrize("backend", ["daqp", "osqp"])
def test_backend_matches_the_exact_solution(mpc, s, backend):
    """At the configured tolerance (controller.osqp_eps) and iteration limit."""
    qp = make_backend(backend, mpc, s)
    active = 0
    for f in random_problems(mpc, 60, 2):
        res = qp.solve(f)
        exact = exact_box_qp(mpc.H, f, mpc.lb, mpc.ub)
        assert res.ok, res.status
        assert np.abs(res.U - exact).max() < 1e-5, (res.status, np.abs(res.U - exact).max())
        active += np.sum(np.isclose(np.abs(exact), 5.0))
    assert active > 50  # the box was active in these problems
