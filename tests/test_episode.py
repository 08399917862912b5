"""The closed-loop contract: who calls what, in which order, and what comes back."""
import numpy as np
import pytest

from ffsr.episode import ReferenceSample, run_episode
from ffsr.sim import Simulator


class FixedPoint:
    def __init__(self, p):
        self.p = np.asarray(p, float)
        self.resets = 0

    def reset(self, measurement):
        self.resets += 1

    def sample(self, measurement):
        return ReferenceSample(p=self.p)


class Scripted:
    """Commands a torque that exceeds the limit on joint 1 and logs what it was shown."""

    def __init__(self):
        self.calls = []

    def reset(self, measurement, reference):
        self.calls.append(("reset", measurement.t))

    def step(self, measurement, reference):
        self.calls.append(("step", measurement.t))
        self.seen_p = reference.p
        return np.array([[9.0, 0.1, 0, 0, 0, 0]] * measurement.batch)


@pytest.fixture(scope="module")
def episode(robot, plant):
    sim = Simulator(robot, plant, batch=2)
    sim.reset()
    ctrl, ref = Scripted(), FixedPoint([0.5, 0.0, 0.5])
    return run_episode(sim, ctrl, ref, 7), ctrl, ref, plant


def test_time_major_arrays(episode):
    res, _, _, plant = episode
    assert res.t.shape == (7,) and np.allclose(np.diff(res.t), plant.dt) and res.t[0] == 0.0
    for name, n in (("theta", 6), ("dtheta", 6), ("base_position", 3), ("base_quat", 4), ("base_velocity", 3),
                    ("base_omega", 3), ("ee", 3), ("p_ref", 3), ("u_cmd", 6), ("u", 6), ("momentum", 6),
                    ("disturbance", 6), ("dtheta_ref", 6)):
        assert getattr(res, name).shape == (7, 2, n), name
    assert res.controller_time.shape == (7,) and np.all(res.controller_time > 0)
    assert res.robot(1).theta.shape == (7, 1, 6) and res.q.shape == (7, 2, 13)


def test_reset_once_then_one_step_per_period(episode):
    _, ctrl, ref, _ = episode
    assert ctrl.calls[0] == ("reset", 0.0) and [c[0] for c in ctrl.calls[1:]] == ["step"] * 7
    assert ref.resets == 1


def test_commanded_and_applied_torque_and_reference_logged(episode):
    res, ctrl, _, plant = episode
    assert np.all(res.u_cmd[..., 0] == 9.0) and np.all(res.u[..., 0] == plant.torque_limit)
    assert np.all(res.u[..., 1] == 0.1)
    assert np.allclose(res.p_ref, [0.5, 0.0, 0.5]) and np.all(np.isnan(res.dtheta_ref))
    assert np.allclose(ctrl.seen_p, [0.5, 0.0, 0.5])
    assert res.theta[-1, 0, 0] > res.theta[0, 0, 0]  # the torque moved joint 1


def test_steps_must_be_positive(robot, plant):
    sim = Simulator(robot, plant)
    sim.reset()
    with pytest.raises(ValueError):
        run_episode(sim, Scripted(), FixedPoint([0, 0, 0]), 0)
