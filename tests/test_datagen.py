"""Random-motion data: a stable velocity loop at the 10 ms hold, reproducible, in the workspace."""
import numpy as np
import pytest

from ffsr.config import SimSettings
from ffsr.datagen import _simulate_chunk, generate
from ffsr.robot import load_params
from tests.conftest import excitation


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def chunk(params):
    return _simulate_chunk(params, SimSettings(), excitation(steps=1500), 0, [0, 1])


def test_velocity_loop_neither_chatters_nor_saturates(chunk):
    steps = 2 * 1500
    assert np.all(chunk.sign_flips / steps < 0.05), chunk.sign_flips / steps
    assert np.all(chunk.saturated / steps < 0.05), chunk.saturated / steps


def test_rates_follow_the_paper_ranges(chunk):
    dth = np.stack([chunk.columns[f"dtheta{i}"] for i in range(1, 7)], 1)
    assert np.abs(dth[:, :3]).max() <= 1.2 and np.abs(dth[:, 3:]).max() <= 0.6
    assert np.abs(dth[:, :3]).max() > 0.5  # and the range is used


def test_jacobian_floor_is_small(chunk):
    rmse = np.sqrt(chunk.jacobian_sq_err / chunk.jacobian_count)
    assert 1e-7 < rmse < 1e-4


def test_uniform_gain_would_chatter(params):
    """Why the gain is scaled: u = 10 (dtheta_d - dtheta) on joint 6 (0.01 kg m^2) flips sign every step."""
    from ffsr.robot import build_model, free_floating_inertia, neutral

    m = build_model(params)
    H = free_floating_inertia(m, m.createData(), neutral(m, excitation().theta0))
    pole = 1 - 10.0 * 0.01 / H[5, 5]
    assert pole < -1  # discrete loop unstable at the hold
    assert abs(1 - 0.01 / excitation().time_constant) < 1  # ours: same stable pole on every joint


def test_independent_of_worker_count(params):
    ex1 = excitation(steps=60, num_trajectories=3, batch=2)
    a = generate(params, SimSettings(), ex1, 5).frame
    from dataclasses import replace
    b = generate(params, SimSettings(), replace(ex1, workers=2), 5).frame
    assert a.equals(b)
    c = generate(params, SimSettings(), ex1, 6).frame
    assert not a.equals(c)
