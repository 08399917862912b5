"""The plant: conservation laws, RK4 order, zero-momentum start, perturbations."""
import numpy as np
import pytest

from ffsr.config import SimSettings
from ffsr.robot import EE_FRAME, build_model, ee_position, generalized_jacobian, load_params
from ffsr.sim import Simulator, joint_disturbance

THETA0 = np.array([np.pi, 0.67, 0.53, -2.23, 0.0, 0.0])


@pytest.fixture(scope="module")
def params():
    return load_params()


def smooth_torque(k: int, dt: float, phase: np.ndarray) -> np.ndarray:
    """Smooth, bounded, non-trivial torques [N m] scaled to each joint's inertia."""
    scale = np.array([1.0, 1.5, 1.0, 0.1, 0.07, 0.01])
    w = 0.7 * (1 + np.arange(6))
    return scale * (np.sin(w * k * dt + phase) - np.sin(phase))  # starts at 0: no velocity drift


def run(params, settings, steps, batch=1, seed=0, dtheta=None):
    sim = Simulator(params, settings, batch=batch)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0, 2 * np.pi, (batch, 6))
    dtheta = rng.uniform(-0.5, 0.5, (batch, 6)) if dtheta is None else dtheta
    state = sim.reset(THETA0 + rng.normal(0, 0.1, (batch, 6)), dtheta)
    for k in range(steps):
        state = sim.step(smooth_torque(k, settings.dt, phase))
    return sim, state


def test_reset_has_zero_momentum_and_world_at_base(params):
    sim = Simulator(params, SimSettings(), batch=3)
    state = sim.reset(THETA0, np.random.default_rng(0).normal(size=(3, 6)))
    assert np.abs(sim.momentum(state)).max() < 1e-12
    assert np.allclose(state.q[:, :6], 0.0) and np.allclose(state.q[:, 6], 1.0)


def test_momentum_drift_over_50s_of_random_motion(params):
    """<= 1e-6 in linear [N s] and angular [N m s] momentum over 50 s of the data-generation motion."""
    from ffsr.datagen import _simulate_chunk
    from tests.conftest import excitation

    res = _simulate_chunk(params, SimSettings(), excitation(steps=5000), 11, [0, 1])
    theta = res.columns["theta2"]
    assert theta.max() - theta.min() > 0.5  # it really moved
    assert res.max_linear_momentum <= 1e-6 and res.max_angular_momentum <= 1e-6


def test_rk4_order(params):
    """Halving the substep cuts the 1 s error ~16x (order 4), against a 64-substep reference."""
    ref = run(params, SimSettings(substeps=64), 100)[1]
    errs = []
    for n in (2, 4, 8):
        s = run(params, SimSettings(substeps=n), 100)[1]
        errs.append(max(np.abs(s.q - ref.q).max(), np.abs(s.v - ref.v).max()))
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 12) & (ratios < 20)), ratios


def test_kinetic_energy_conserved_without_torque(params):
    sim = Simulator(params, SimSettings(), batch=2)
    state = sim.reset(THETA0, np.random.default_rng(1).uniform(-1, 1, (2, 6)))
    e0 = sim.kinetic_energy(state)
    for _ in range(500):
        state = sim.step(np.zeros((2, 6)))
    assert np.abs(sim.kinetic_energy(state) / e0 - 1).max() < 1e-8


def test_momentum_zero_under_joint_disturbance(params):
    """Joint torques are internal: the paper's Delta_m(t) (and 10x it) leaves the momentum at zero."""
    from ffsr.datagen import _simulate_chunk
    from tests.conftest import excitation

    for amplitude in (0.01, 0.1):
        s = SimSettings(disturbance=True, disturbance_amplitude=amplitude)
        res = _simulate_chunk(params, s, excitation(steps=500), 3, [0, 1])
        assert np.abs(res.columns["dist1"][1:] - res.columns["dist1"][:-1]).max() > 0  # time-varying
        assert res.max_linear_momentum < 1e-9 and res.max_angular_momentum < 1e-9


def test_quaternion_stays_unit(params):
    _, state = run(params, SimSettings(substeps=2), 300, batch=2)
    assert np.allclose(np.linalg.norm(state.base_quat, axis=1), 1.0, atol=1e-14)


def test_single_and_batched_paths_agree(params):
    one = run(params, SimSettings(), 50, batch=1, seed=5)[1]
    sim = Simulator(params, SimSettings(), batch=3)
    rng = np.random.default_rng(5)
    phase = rng.uniform(0, 2 * np.pi, (1, 6))
    dtheta = rng.uniform(-0.5, 0.5, (1, 6))
    state = sim.reset(THETA0 + rng.normal(0, 0.1, (1, 6)), dtheta)
    for k in range(50):
        state = sim.step(smooth_torque(k, 0.01, phase))
    assert np.allclose(state.q, one.q, atol=1e-12) and np.allclose(state.v, one.v, atol=1e-12)


def test_torque_saturates(params):
    sim = Simulator(params, SimSettings(torque_limit=5.0))
    assert np.allclose(sim.saturate(np.array([[10.0, -7, 3, 0, 5, -5]])), [[5, -5, 3, 0, 5, -5]])


def test_generalized_jacobian_against_simulated_ee_motion(params):
    """Central finite difference of the simulated EE position matches J_g dtheta."""
    model = build_model(params)
    data = model.createData()
    s = SimSettings(dt=1e-4, substeps=1)
    sim = Simulator(params, s)
    state = sim.reset(THETA0, np.array([0.8, -0.5, 0.6, 1.0, -0.7, 0.4]))
    p_prev = ee_position(model, data, state.q[0])
    mid = sim.step(np.zeros((1, 6)))
    p_next = ee_position(model, data, sim.step(np.zeros((1, 6))).q[0])
    fd = (p_next - p_prev) / (2 * s.dt)
    pred = generalized_jacobian(model, data, mid.q[0]) @ mid.dtheta[0]
    assert np.linalg.norm(fd - pred) < 1e-6 * max(1.0, np.linalg.norm(pred))
    assert np.linalg.norm(pred) > 0.05


def test_mismatch_scales_the_plant(params):
    sim = Simulator(params, SimSettings(mass_scale=1.2, inertia_scale=1.2))
    total = sum(sim.model.inertias[i].mass for i in range(sim.model.njoints))
    assert total == pytest.approx(1.2 * params.total_mass)


def test_disturbance_formula():
    t = 0.3
    assert joint_disturbance(t, 0.01) == pytest.approx(0.01 * (np.sin(6.0) + np.cos(3.0) - np.exp(-0.03)))
