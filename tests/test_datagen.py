"""Random-motion data: a stable velocity loop at the 10 ms hold, reproducible, in the workspace, unchanged."""
import numpy as np
import pytest

from ffsr.control.velocity_loop import VelocityLoop
from ffsr.datagen import diagnostics, generate, simulate_trajectories, to_columns
from ffsr.episode import run_episode
from ffsr.interfaces import ReferenceSample
from ffsr.robot import build_model, free_floating_inertia, neutral
from ffsr.sim import Simulator
from tests.stage_utils import TINY_SIM, compose_stage


@pytest.fixture(scope="module")
def episode(robot, plant, datagen):
    return simulate_trajectories(robot, plant, datagen.replace(steps=1000), 0, [0, 1])


@pytest.fixture(scope="module")
def diag(episode, robot, plant):
    return diagnostics(episode, build_model(robot), plant.dt, plant.torque_limit)


def test_velocity_loop_neither_chatters_nor_saturates(diag):
    steps = 2 * 1000
    assert np.all(diag.sign_flips / steps < 0.05), diag.sign_flips / steps
    assert np.all(diag.saturated / steps < 0.05), diag.saturated / steps


def test_rates_follow_the_paper_ranges(episode):
    dth = episode.dtheta.reshape(-1, 6)
    assert np.abs(dth[:, :3]).max() <= 1.2 and np.abs(dth[:, 3:]).max() <= 0.6
    assert np.abs(dth[:, :3]).max() > 0.5  # and the range is used


def test_rates_track_the_reference(episode):
    """After the first second, the measured rates follow the random-rate reference (a 50 ms lag: ~11 %)."""
    err = episode.dtheta[100:] - episode.dtheta_ref[100:]
    assert np.sqrt(np.mean(err ** 2)) < 0.2 * np.sqrt(np.mean(episode.dtheta_ref[100:] ** 2))
    assert np.all(np.isnan(episode.p_ref))  # a joint-rate reference only


def test_jacobian_floor_is_small(diag):
    rmse = np.sqrt(diag.jacobian_sq_err / diag.jacobian_count)
    assert 1e-7 < rmse < 1e-4


def test_uniform_gain_would_chatter(robot, plant, datagen):
    """Why the gain is scaled: u = 10 (dtheta_d - dtheta) on joint 6 (0.01 kg m^2) flips sign every step."""
    m = build_model(robot)
    H = free_floating_inertia(m, m.createData(), neutral(m, plant.theta0))
    pole = 1 - 10.0 * plant.dt / H[5, 5]
    assert pole < -1  # discrete loop unstable at the hold
    assert abs(1 - plant.dt / datagen.velocity_loop.time_constant) < 1  # ours: same stable pole on every joint


class ConstantRates:
    def __init__(self, dtheta):
        self.dtheta = np.asarray(dtheta, float)

    def reset(self, measurement):
        pass

    def sample(self, measurement):
        return ReferenceSample(dtheta=self.dtheta)


def test_the_loop_uses_the_nominal_model(robot, plant, datagen):
    """A rate step from rest: the error decays by 1 - dt/tau = 0.8 per step on the nominal plant and by
    1 - dt/(1.2 tau) on a plant 1.2x heavier (H* scales by 1.2): the controller never sees the plant."""
    tau = datagen.velocity_loop.time_constant
    for scale in (1.0, 1.2):
        p = plant.replace(**{"mismatch.mass_scale": scale, "mismatch.inertia_scale": scale})
        sim = Simulator(robot, p)
        sim.reset()
        res = run_episode(sim, VelocityLoop(robot, datagen.velocity_loop, p.dt), ConstantRates(np.full(6, 0.02)), 8)
        e = res.dtheta_ref[:, 0] - res.dtheta[:, 0]
        assert np.allclose(e[1:] / e[:-1], 1 - p.dt / (scale * tau), atol=2e-3)


def test_independent_of_worker_count(robot, plant, datagen):
    gen = datagen.replace(steps=60, num_trajectories=3, **{"excitation.batch": 2, "excitation.workers": 1})
    a = generate(robot, plant, gen, 5).frame
    b = generate(robot, plant, gen.replace(**{"excitation.workers": 2}), 5).frame
    assert a.equals(b)
    c = generate(robot, plant, gen, 6).frame
    assert not a.equals(c)


def test_columns_are_trajectory_major(episode):
    cols = to_columns(episode, [7, 9])
    assert list(cols["traj"][:3]) == [7, 7, 7] and cols["traj"][1000] == 9
    assert cols["theta2"][1000 + 4] == episode.theta[4, 1, 1] and cols["step"][1001] == 1


# Column sums of the default simulate stage on TINY_SIM, as written by the code before the episode runner
# existed (commit be2dfed). The parquet was byte-identical then; this keeps the behaviour from drifting.
GOLDEN_SUMS = {"theta1": 1531.139169647297, "theta2": 326.28479500847675, "dtheta1": 63.97115487420457,
               "u2": 0.4621030560117987, "u6": -0.15734227887717747, "ee_x": 282.3924124771944,
               "base_wz": -24.138576617054483}


def test_simulate_output_matches_the_pre_refactor_golden(tmp_path):
    import pandas as pd

    from pipelines import simulate
    simulate.run(compose_stage("simulate", tmp_path, [*TINY_SIM, "record.enabled=false"]))
    df = pd.read_parquet(tmp_path / "sim" / "trajectories.parquet")
    for col, ref in GOLDEN_SUMS.items():
        assert df[col].sum() == pytest.approx(ref, rel=1e-12, abs=1e-13), col
