"""The four control laws: each step against an independent evaluation of its equation, convergence, and how
they fail safely."""
import numpy as np
import pinocchio as pin
import pytest
from scipy.special import binom

from ffsr.control.exp_ctfosmc import acceleration_map, computed_torque_terms
from ffsr.episode import run_episode
from ffsr.interfaces import NumericalFault
from ffsr.lie import quat_rotate_array
from ffsr.references import EEPath
from ffsr.robot import build_model, neutral
from ffsr.sim import Simulator


def start(name, setup, ctrl, plant, case):
    """A plant reset at the case's start, a fresh controller and the case's reference."""
    sim = Simulator.of(setup.nominal, plant)
    sim.reset(case.theta0)
    return sim, setup.with_settings(ctrl).build(name, plant), EEPath.from_case(case)


def episode(name, setup, ctrl, plant, case, seconds, **changes):
    sim, c, ref = start(name, setup, ctrl.replace(**changes), plant, case)
    res = run_episode(sim, c, ref, int(round(seconds / plant.dt)))
    return res, c, np.linalg.norm(res.ee[:, 0] - res.p_ref[:, 0], axis=1)


def gl_sum(history, alpha, lam, memory, dt, lag):
    """D^(alpha-1)[e(k - lag)]^lambda straight from eqs. 7-9: sum_j (-1)^j binom(alpha - 1, j) [e]^lambda / dt^(alpha-1)."""
    r = alpha - 1.0
    past = history[:len(history) - lag][::-1][:memory + 1]          # e(k-lag), e(k-lag-1), ...
    w = np.array([(-1.0) ** j * binom(r, j) for j in range(len(past))]) * dt ** (-r)
    return sum(wj * np.sign(e) * np.abs(e) ** lam for wj, e in zip(w, past)) if past else 0.0


@pytest.mark.parametrize("name", ["tfo_mpc", "dk_mpc", "dk_fosmc", "exp_ctfosmc"])
def test_converges_on_case1_under_mismatch_and_disturbance(name, setup, ctrl, uncertain_plant, case1):
    _, c, e = episode(name, setup, ctrl, uncertain_plant, case1, 12.0)
    assert e[0] > 0.15 and np.mean(e[-100:]) < 0.01, (name, e[0], np.mean(e[-100:]))
    assert getattr(c, "qp_failures", 0) == 0


def test_tfo_mpc_is_faster_than_dk_mpc(setup, ctrl, uncertain_plant, case1):
    """The paper's claim for the TFO variable (Fig. 13): the same MPC on s converges sooner than on e."""
    e_tfo = episode("tfo_mpc", setup, ctrl, uncertain_plant, case1, 5.0)[2]
    e_dk = episode("dk_mpc", setup, ctrl, uncertain_plant, case1, 5.0)[2]
    assert np.sum(e_tfo ** 2) < np.sum(e_dk ** 2) and e_tfo[-1] < e_dk[-1]


def laws_along_a_run(name, setup, ctrl, plant, case, steps, law):
    """Run ``name`` for ``steps``; at every step compare its torque with ``law(m, x_d, history)``, an
    independent evaluation of its equation from the errors e(0..k) seen so far."""
    sim, c, ref = start(name, setup, ctrl, plant, case)
    history, worst = [], 0.0
    for k in range(steps):
        m = sim.measure().robot(0)
        r = ref.sample(m)
        if k == 0:
            c.reset(m, r)
        x_d = c.reference.desired(m, r.p)
        history.append(x_d - m.x)
        u = c.step(m, r)
        expect = law(m, x_d, history)
        worst = max(worst, float(np.abs(u - expect).max() / (1e-9 + np.abs(expect).max())))
        sim.step(u)
    return worst


def test_dk_fosmc_is_eq_31_at_every_step(setup, ctrl, plant, case1):
    """u(k) = (CB)^+ [e(k) + xi D[e(k)]^lambda - (I - K)(e(k) + xi D[e(k-1)]^lambda)], the GL sums written out."""
    f, K, model = ctrl.fractional, ctrl.sliding.K, setup.lifted[ctrl.model]
    CB_pinv = np.linalg.pinv(model.C @ model.B)

    def law(m, x_d, hist):
        e = hist[-1]
        now = f.xi * gl_sum(hist, f.alpha, f.lam, f.gl_memory, plant.dt, 0)
        before = f.xi * gl_sum(hist, f.alpha, f.lam, f.gl_memory, plant.dt, 1)
        return CB_pinv @ (e + now - (1.0 - K) * (e + before))

    assert laws_along_a_run("dk_fosmc", setup, ctrl, plant, case1, 40, law) < 1e-9
    # the two sums differ (a law that used D[e(k)] twice, or lambda = 1, would not pass)
    assert laws_along_a_run("dk_fosmc", setup, ctrl.replace(lam=0.9), plant, case1, 5, law) > 1e-3
    # dk_form=discrete: the same bracket read as a continuous-time rate, times dT
    discrete = ctrl.replace(dk_form="discrete")
    assert laws_along_a_run("dk_fosmc", setup, discrete, plant, case1, 40,
                            lambda m, x_d, hist: plant.dt * law(m, x_d, hist)) < 1e-9
    assert laws_along_a_run("dk_fosmc", setup, discrete, plant, case1, 5, law) > 0.5


@pytest.mark.parametrize("form, pole", [("literal", 0.80), ("discrete", 0.998)])
def test_dk_fosmc_rate_pole_on_the_nominal_input_matrix(robot, ctrl, plant, form, pole):
    """theta_dot(k+1) = theta_dot + dT H*^-1 u with u = g (CB)^+ K e, e = [0; -theta_dot] (theta_dot_d = 0), CB the
    nominal robot's [dT^2/2 I; dT I] H*^-1: d/d theta_dot = I - g K_rate / (1 + dT^2/4), g = 1 or dT."""
    from ffsr.control.dk_fosmc import bracket_scale
    from ffsr.learn.nominal import NominalInputModel

    dt = plant.dt
    B = NominalInputModel(robot, dt, plant.theta0).B
    gain = bracket_scale(dt, form) * np.linalg.pinv(B)
    K = ctrl.sliding.K
    dbracket = np.concatenate([np.zeros((6, 6)), -np.diag(K[6:])])   # K e, e's rate part -theta_dot
    jac = np.eye(6) + B[6:] @ gain @ dbracket
    assert np.allclose(jac, np.diag(np.diag(jac)), atol=1e-9)           # the joints decouple: B's H*^-1 cancels
    assert np.allclose(np.diag(jac), pole, atol=5e-4)


def test_exp_ctfosmc_is_eqs_32_33_at_every_step(setup, ctrl, plant, case1):
    """v = G_d^+ [K_v e - [I; 0] theta_dot + xi D[e(k)]^lambda - (I - K) xi D[e(k-1)]^lambda], u = H* v + c*."""
    f, K, own = ctrl.fractional, ctrl.sliding.K, ctrl.exp_ctfosmc
    dt = plant.dt
    G_pinv = np.linalg.pinv(np.vstack([0.5 * dt * np.eye(6), np.eye(6)]))   # discrete form: G / dT
    model = build_model(setup.nominal)
    data = model.createData()

    def law(m, x_d, hist):
        e = hist[-1]
        bracket = (own.Kv * e - np.concatenate([m.dtheta, np.zeros(6)])
                   + f.xi * gl_sum(hist, f.alpha, f.lam, f.gl_memory, dt, 0)
                   - (1.0 - K) * f.xi * gl_sum(hist, f.alpha, f.lam, f.gl_memory, dt, 1))
        inv = m.base_quat * np.array([-1.0, -1.0, -1.0, 1.0])
        v = np.concatenate([quat_rotate_array(inv, m.base_velocity), quat_rotate_array(inv, m.base_omega), m.dtheta])
        H, c = computed_torque_terms(model, data, m.q, v)
        return H @ (G_pinv @ bracket) + c

    assert laws_along_a_run("exp_ctfosmc", setup, ctrl, plant, case1, 40, law) < 1e-9


def test_frozen_fractional_term_is_the_known_one_held(setup, ctrl, plant, case1):
    """frozen: every r_i = x_d + xi D^(a-1)[e(k)]^lam, computed from e(k), e(k-1), ... only."""
    f = ctrl.fractional
    sim, c, ref = start("tfo_mpc", setup, ctrl, plant, case1)
    history = []
    for _ in range(5):
        m = sim.measure().robot(0)
        x_d = c.reference.desired(m, ref.at(m.t))
        e = x_d - m.x
        history.append(e)
        r = c.targets(x_d, e, m.x)
        expect = x_d + f.xi * gl_sum(history, f.alpha, f.lam, f.gl_memory, plant.dt, 0)
        assert r.shape == (12,) and np.allclose(r, expect, rtol=1e-12, atol=1e-14)
        c.plan = c.solve(m.x, r)
        sim.step(c.layout.first(c.plan))
    assert np.abs(expect - x_d).max() > 0.01  # the term is not negligible


def test_fixed_point_uses_the_predicted_errors_of_the_plan(setup, ctrl, plant, case1):
    """fixed_point: r_i = x_d + xi D^(a-1)[e(k+i-1)]^lam, the GL sum run on over the errors the shifted previous
    plan predicts (its rollout through A, B, C written out here)."""
    f, model = ctrl.fractional, setup.lifted[ctrl.model]
    sim, c, ref = start("tfo_mpc", setup, ctrl.replace(fractional_horizon="fixed_point"), plant, case1)
    history = []
    for _ in range(3):
        m = sim.measure().robot(0)
        history.append(c.reference.desired(m, ref.at(m.t)) - m.x)
        sim.step(c.step(m, ref.sample(m)))
    m = sim.measure().robot(0)
    x_d = c.reference.desired(m, ref.at(m.t))
    e = x_d - m.x
    plan = c.layout.shifted(c.plan).reshape(-1, 6)
    r = c.targets(x_d, e, m.x)                          # pushes e(k)
    history.append(e)
    z, predicted = model.lift(m.x), []
    for u in plan[:-1]:
        z = model.A @ z + model.B @ u
        predicted.append(x_d - model.C @ z)              # e(k+1|k) .. e(k+Np-1|k)
    expect = [x_d + f.xi * gl_sum(history + predicted[:i], f.alpha, f.lam, f.gl_memory, plant.dt, 0)
              for i in range(ctrl.mpc.horizon)]
    assert r.shape == (ctrl.mpc.horizon, 12) and np.allclose(r, expect, rtol=1e-10, atol=1e-12)
    assert not np.allclose(r[-1], r[0])


@pytest.mark.parametrize("solver, status", [("osqp", "maximum iterations"), ("daqp", "daqp exitflag -4")])
def test_a_failed_qp_falls_back_to_the_shifted_plan(setup, ctrl, plant, case1, solver, status):
    ctrl = ctrl.replace(qp_solver=solver)
    sim, good, ref = start("tfo_mpc", setup, ctrl, plant, case1)
    m = sim.measure().robot(0)
    u0 = good.step(m, ref.sample(m))
    plan = good.plan.copy()
    sim.step(u0)
    failing = setup.with_settings(ctrl.replace(qp_max_iter=1)).build("tfo_mpc", plant)  # the iteration limit
    failing.plan = plan
    m = sim.measure().robot(0)
    u1 = failing.step(m, ref.sample(m))
    assert failing.qp_failures == 1 and status in failing.last.result.status
    assert np.array_equal(u1, plan[6:12])
    res, c, _ = episode("tfo_mpc", setup, ctrl, plant, case1, 0.5, qp_max_iter=1)
    assert c.qp_failures == len(res.t) and np.all(np.isfinite(res.u))  # never crashes the run


def test_non_finite_qp_data_stops_the_episode_with_a_reason(setup, ctrl, plant):
    c = setup.with_settings(ctrl.replace(qp_solver="daqp")).build("dk_mpc", plant)
    with pytest.raises(NumericalFault, match="non-finite QP data"):
        c.solve(np.full(12, np.nan), np.zeros(12))


def test_computed_torque_gives_the_asked_acceleration(robot):
    """u = H* v + c* on the nominal model makes the free-floating arm accelerate at v (pinocchio's aba)."""
    model = build_model(robot)
    data = model.createData()
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = neutral(model, rng.uniform(-2, 2, 6))
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        v = rng.normal(size=12) * 0.5
        v_dot = rng.normal(size=6)
        H, c = computed_torque_terms(model, data, q, v)
        a = pin.aba(model, data, q, v, np.concatenate([np.zeros(6), H @ v_dot + c]))
        assert np.allclose(a[6:], v_dot, atol=1e-10)


@pytest.mark.parametrize("form, pole", [("literal", -19.0), ("discrete", 0.80)])
def test_exp_ctfosmc_rate_pole(ctrl, plant, form, pole):
    """theta_dot(k+1) = theta_dot + dT v: d/d theta_dot of the rate loop, fractional terms aside."""
    dt = plant.dt
    drift = (dt if form == "literal" else 1.0)
    # bracket = Kv e - drift [theta_dot; 0] with e = [0; -theta_dot] (theta_dot_d = 0)
    dbracket = np.concatenate([-drift * np.eye(6), -np.diag(ctrl.exp_ctfosmc.Kv[6:])])
    dv = acceleration_map(dt, form) @ dbracket
    assert np.allclose(np.diag(np.eye(6) + dt * dv), pole, atol=0.02)


def test_exp_ctfosmc_converges_on_the_nominal_plant_and_literal_does_not(setup, ctrl, plant, case1):
    e = episode("exp_ctfosmc", setup, ctrl, plant, case1, 8.0)[2]
    assert np.mean(e[-100:]) < 0.005
    res, _, e_lit = episode("exp_ctfosmc", setup, ctrl, plant, case1, 5.0, exp_form="literal")
    saturated = np.mean(np.abs(res.u[50:]) >= plant.torque_limit)
    assert saturated > 0.5 and np.mean(e_lit[-100:]) > 0.01  # bang-bang chatter held only by the box


def test_reference_layer_is_eqs_22_23(jacobian_den, robot, plant):
    """theta_dot_d = kp J^+ (p_ref - p_e) with the Moore-Penrose inverse; x_d = [theta + theta_dot_d dT; theta_dot_d]."""
    from ffsr.control.joint_reference import desired_state
    rng = np.random.default_rng(3)
    theta = plant.theta0 + rng.normal(0, 0.2, 6)
    J = jacobian_den.psi(np.array([0, 0, 0, 1.0]), theta)
    err = rng.normal(0, 0.1, 3)
    x_d = desired_state(theta, J, err, 1.5, 0.01)
    dth = 1.5 * np.linalg.pinv(J) @ err
    assert np.allclose(x_d, np.concatenate([theta + dth * 0.01, dth]), rtol=1e-10, atol=1e-13)
    assert np.allclose(J @ x_d[6:], 1.5 * err)  # the EE moves toward the target at rate kp
