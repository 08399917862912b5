"""The closed-loop contract: who calls what, in which order, and what comes back."""
import numpy as np
import pytest

from ffsr.episode import SERIES, run_episode
from ffsr.interfaces import SENSORS, Measurement, NumericalFault, ReferenceSample
from ffsr.metrics import control_metrics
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
    """Commands a torque that exceeds the limit on joint 1 and logs what it was shown (one robot)."""

    def __init__(self):
        self.calls = []

    def reset(self, measurement, reference):
        self.calls.append(("reset", measurement.t))

    def step(self, measurement, reference):
        self.calls.append(("step", measurement.t, measurement.theta.shape))
        self.seen_p = reference.p
        return np.array([9.0, 0.1, 0, 0, 0, 0])


@pytest.fixture(scope="module")
def episode(robot, plant):
    sim = Simulator.of(robot, plant, batch=2)
    sim.reset()
    ctrls, refs = [Scripted(), Scripted()], [FixedPoint([0.5, 0.0, 0.5]), FixedPoint([0.4, 0.0, 0.5])]
    return run_episode(sim, ctrls, refs, 7), ctrls, refs, plant


def test_time_major_arrays(episode):
    res, _, _, plant = episode
    assert res.t.shape == (7,) and np.allclose(np.diff(res.t), plant.dt) and res.t[0] == 0.0
    for name, n in (("theta", 6), ("dtheta", 6), ("base_position", 3), ("base_quat", 4), ("base_velocity", 3),
                    ("base_omega", 3), ("ee", 3), ("p_ref", 3), ("u_cmd", 6), ("u", 6), ("momentum", 6),
                    ("disturbance", 6), ("dtheta_ref", 6)):
        assert getattr(res, name).shape == (7, 2, n), name
    assert res.controller_time.shape == (7, 2) and np.all(res.controller_time > 0)
    assert res.robot(1).theta.shape == (7, 1, 6) and res.q.shape == (7, 2, 13)
    assert all(np.array_equal(res.q_of(b), res.q[:, b]) for b in range(2))


def test_without_diagnostics_only_momentum_and_disturbance_are_left_out(robot, plant, episode):
    """``diagnostics=False`` (the lockstep studies) asks the plant for no ground truth: those two series are NaN and
    every other series is the same as with them."""
    full, _, _, _ = episode
    sim = Simulator.of(robot, plant, batch=2)
    sim.reset()
    lean = run_episode(sim, [Scripted(), Scripted()], [FixedPoint([0.5, 0.0, 0.5]), FixedPoint([0.4, 0.0, 0.5])], 7,
                       diagnostics=False)
    assert np.all(np.isnan(lean.momentum)) and np.all(np.isnan(lean.disturbance)) and lean.momentum.shape == (7, 2, 6)
    assert np.isfinite(full.momentum).all()
    for name in SERIES:
        if name not in ("momentum", "disturbance", "controller_time"):
            assert np.array_equal(getattr(lean, name), getattr(full, name), equal_nan=True), name


def test_one_robots_measurement_is_its_row_of_every_sensor():
    rng = np.random.default_rng(0)
    sizes = {"theta": 6, "dtheta": 6, "base_position": 3, "base_quat": 4, "base_velocity": 3, "base_omega": 3, "ee": 3}
    m = Measurement(1.5, **{name: rng.normal(size=(3, n)) for name, n in sizes.items()})
    one = m.robot(2)
    assert one.t == 1.5 and set(sizes) == set(SENSORS)
    for name in SENSORS:
        assert np.shares_memory(getattr(one, name), getattr(m, name))            # a view, no copy
        assert np.array_equal(getattr(one, name), getattr(m, name)[2]), name


def test_each_robot_gets_its_own_controller_reference_and_measurement(episode):
    res, ctrls, refs, _ = episode
    for c in ctrls:
        assert c.calls[0] == ("reset", 0.0) and [x[0] for x in c.calls[1:]] == ["step"] * 7
        assert all(x[2] == (6,) for x in c.calls[1:])   # one robot's arrays, no batch axis
    assert [r.resets for r in refs] == [1, 1]
    assert np.allclose(res.p_ref[:, 0], [0.5, 0.0, 0.5]) and np.allclose(res.p_ref[:, 1], [0.4, 0.0, 0.5])


def test_commanded_and_applied_torque_and_reference_logged(episode):
    res, ctrls, _, plant = episode
    assert np.all(res.u_cmd[..., 0] == 9.0) and np.all(res.u[..., 0] == plant.torque_limit)
    assert np.all(res.u[..., 1] == 0.1)
    assert np.all(np.isnan(res.dtheta_ref)) and np.allclose(ctrls[0].seen_p, [0.5, 0.0, 0.5])
    assert res.theta[-1, 0, 0] > res.theta[0, 0, 0]  # the torque moved joint 1


def test_isci_counts_the_applied_torque_of_a_saturated_episode(episode):
    """9 N m commanded on joint 1 against the 5 N m box: ISCI = sum ||u_applied||^2 = T (5^2 + 0.1^2)."""
    res, _, _, plant = episode
    m = control_metrics(res, plant.dt, b=1)
    assert m["isci"] == pytest.approx(7 * (plant.torque_limit ** 2 + 0.1 ** 2), rel=1e-12)
    assert m["isci"] < 7 * (9.0 ** 2)   # not the commanded one


class DoubleIntegrator:
    """A plant that is not the simulator: six unit-inertia joints, no base, no diagnostics."""

    dt, batch = 0.01, 1

    def __init__(self):
        self.t, self.theta, self.dtheta = 0.0, np.zeros((1, 6)), np.zeros((1, 6))

    def measure(self):
        z3 = np.zeros((1, 3))
        return Measurement(self.t, self.theta.copy(), self.dtheta.copy(), z3, np.array([[0, 0, 0, 1.0]]), z3, z3,
                           self.theta[:, :3].copy())

    def step(self, u):
        self.dtheta = self.dtheta + self.dt * u
        self.theta = self.theta + self.dt * self.dtheta
        self.t += self.dt
        return u


def test_the_loop_drives_any_plant_and_leaves_missing_diagnostics_nan():
    res = run_episode(DoubleIntegrator(), Scripted(), FixedPoint([0.0, 0.0, 0.0]), 5)
    assert np.allclose(res.dtheta[-1, 0, 0], 4 * 0.01 * 9.0) and np.all(np.isnan(res.momentum))


def test_steps_must_be_positive_and_one_controller_per_robot(robot, plant):
    sim = Simulator.of(robot, plant, batch=2)
    sim.reset()
    with pytest.raises(ValueError, match="steps must be >= 1"):
        run_episode(sim, [Scripted()] * 2, [FixedPoint([0, 0, 0])] * 2, 0)
    with pytest.raises(ValueError, match="1 controllers for a plant of 2 robots"):
        run_episode(sim, Scripted(), [FixedPoint([0, 0, 0])] * 2, 3)


class NaNAfter(Scripted):
    def __init__(self, steps):
        super().__init__()
        self.steps = steps

    def step(self, measurement, reference):
        u = super().step(measurement, reference)
        return u * np.nan if len(self.calls) > self.steps + 1 else u


def test_a_non_finite_torque_stops_the_loop_before_it_is_applied(robot, plant):
    sim = Simulator.of(robot, plant)
    sim.reset()
    with pytest.raises(NumericalFault, match=r"^non-finite torque from the controller at t = 0.03 s"):
        run_episode(sim, NaNAfter(3), FixedPoint([0.5, 0.0, 0.5]), 10)
    assert np.isfinite(sim.state.v).all() and sim.state.t == pytest.approx(0.03)   # the NaN never reached the plant


class FailsAt:
    """A controller that raises at step ``k`` (a solver's error, say), and otherwise commands a small torque."""

    def __init__(self, k):
        self.k, self.n = k, 0

    def reset(self, measurement, reference):
        pass

    def step(self, measurement, reference):
        self.n += 1
        if self.n > self.k:
            raise np.linalg.LinAlgError("singular matrix")
        return np.full(6, 0.05)


def test_an_isolated_fault_retires_only_its_robot(robot, plant):
    """Two robots in lockstep, the second's controller fails at step 3: it is retired with the reason, its
    series are NaN from there, and the first robot's run is the one it has alone. Without isolation the same
    fault stops the run."""
    sim, alone = Simulator.of(robot, plant, batch=2), Simulator.of(robot, plant)
    sim.reset()
    alone.reset()
    ref = [FixedPoint([0.5, 0.0, 0.5]), FixedPoint([0.5, 0.0, 0.5])]
    res = run_episode(sim, [FailsAt(99), FailsAt(3)], ref, 8, isolate_faults=True)
    solo = run_episode(alone, FailsAt(99), FixedPoint([0.5, 0.0, 0.5]), 8)
    assert res.faults == ("", "LinAlgError: singular matrix")
    assert np.all(np.isnan(res.theta[3:, 1])) and np.all(np.isfinite(res.theta[:3, 1]))
    assert np.allclose(res.theta[:, 0], solo.theta[:, 0], atol=1e-13) and np.allclose(res.u[:, 0], solo.u[:, 0])
    assert res.robot(1).faults == ("LinAlgError: singular matrix",)
    sim.reset()
    with pytest.raises(np.linalg.LinAlgError):
        run_episode(sim, [FailsAt(99), FailsAt(3)], ref, 8)


class NaNAt(FailsAt):
    def step(self, measurement, reference):
        self.n += 1
        return np.full(6, np.nan if self.n > self.k else 0.05)


def test_an_isolated_non_finite_torque_is_a_numerical_fault_of_its_robot(robot, plant):
    sim = Simulator.of(robot, plant, batch=2)
    sim.reset()
    res = run_episode(sim, [NaNAt(99), NaNAt(2)], [FixedPoint([0.5, 0.0, 0.5])] * 2, 5, isolate_faults=True)
    assert res.faults[0] == "" and res.faults[1].startswith("NumericalFault: non-finite torque")
    assert np.all(np.isfinite(res.u[:, 0])) and np.all(np.isnan(res.u[2:, 1]))
