"""Random-motion data: a stable velocity loop at the 10 ms hold, reproducible, in the workspace, unchanged."""
import numpy as np
import pytest

from ffsr.datagen import VelocityLoop, diagnostics, generate, simulate_trajectories, to_columns
from ffsr.episode import run_episode
from ffsr.interfaces import ReferenceSample
from ffsr.robot import build_model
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
        sim = Simulator.of(robot, p)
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


# Sums of every column of the simulate stage on TINY_SIM, each row weighted by (1 + step)(1 + traj) so that a
# reordered, mislabelled or shifted row changes them too. Recorded from the data generation as it stands (its
# full-size parquet compared byte for byte across refactors of the episode runner and the plug-ins); a change of
# the physics or of the data generation moves them.
GOLDEN = {
    "base_px": 199.20377285246013, "base_py": -3.1688838861920043, "base_pz": 176.4784345130771, "base_qx": 428.25069076989985,
    "base_qy": -432.7688907697292, "base_qz": -1059.1128699483847, "base_qw": 72460.54558173238, "base_vx": 605.7939278734857,
    "base_vy": 21.05224381005144, "base_vz": 551.0912050283663, "base_wx": 2554.515545700225, "base_wy": -1222.008826297733,
    "base_wz": -5639.852284371055, "theta1": 233419.09007366464, "theta2": 53249.54262298927, "theta3": 37071.33554385041,
    "theta4": -164716.4894053152, "theta5": -5622.703189946038, "theta6": 519.8499449145597, "dtheta1": 13108.450164634347,
    "dtheta2": 11269.694885107803, "dtheta3": -3574.145454158649, "dtheta4": -6788.664334369874, "dtheta5": -13887.748680285884,
    "dtheta6": 1538.3057070727245, "u1": 9173.69851680639, "u2": 8800.80022400428, "u3": 12333.573770100484,
    "u4": -3190.925425362223, "u5": 161.0965917777163, "u6": -60.72453874563436, "ee_x": 42252.150415763084,
    "ee_y": 6571.42106587077, "ee_z": 42435.42640155996,
}


def test_simulate_output_matches_the_pre_refactor_golden(tmp_path):
    import pandas as pd

    from pipelines import simulate
    simulate.run(compose_stage("simulate", tmp_path, [*TINY_SIM, "record.enabled=false"]))
    df = pd.read_parquet(tmp_path / "sim" / "trajectories.parquet")
    w = (1.0 + df.step.to_numpy()) * (1.0 + df.traj.to_numpy())
    assert set(GOLDEN) == {c for c in df.columns if c not in ("traj", "step", "t") and not c.startswith("dist")}
    assert not df[[c for c in df.columns if c.startswith("dist")]].to_numpy().any()   # no disturbance by default
    for col, ref in GOLDEN.items():
        assert np.sum(w * df[col].to_numpy(float)) == pytest.approx(ref, rel=1e-11, abs=1e-12), col
