"""The model-based upper reference of the closed-loop ablation (``nominal_input``): its input matrix against the
simulator's own one-step response (an independent computation: the RK4 plant on the nominal robot)."""
import pickle

import numpy as np
import pytest

from ffsr.config import ConfigError
from ffsr.learn import registry
from ffsr.learn.nominal import NominalInputModel
from ffsr.sim import Simulator


def plant_input_matrix(robot, plant, theta, h=1e-3):
    """d x(k+1) / d u at rest at ``theta`` by central differences of one plant step (an additive disturbance
    cancels)."""
    sim = Simulator.of(robot, plant, batch=1)

    def step(u):
        sim.reset(theta)
        sim.step(np.asarray(u)[None])
        return np.concatenate([sim.state.theta.ravel(), sim.state.dtheta.ravel()])
    return np.stack([(step(h * e) - step(-h * e)) / (2 * h) for e in np.eye(6)], 1)


@pytest.mark.parametrize("offset", [0.0, 0.3])
def test_the_input_matrix_is_the_plants_one_step_response(robot, plant, offset):
    theta = plant.theta0 + offset * np.array([1, -1, 1, -1, 1, -1])
    model = NominalInputModel(robot, plant.dt, plant.theta0)
    B = model.input_matrix(np.concatenate([theta, np.zeros(6)]))
    expect = plant_input_matrix(robot, plant, theta)
    assert np.abs(B - expect).max() <= 1e-6 * np.abs(expect).max()
    # position rows are dT/2 times the rate rows: what a learned CB should show
    assert np.allclose(B[:6], 0.5 * plant.dt * B[6:], rtol=1e-12)
    if offset:   # the input matrix depends on the state
        assert np.abs(B - model.B).max() > 0.02 * np.abs(model.B).max()


def test_it_is_a_lifted_model_that_pickles(robot, plant):
    model = NominalInputModel(robot, plant.dt, plant.theta0)
    x = np.concatenate([plant.theta0 + 0.1, np.full(6, 0.2)])
    assert model.d == 12 and model.state_dependent_input and np.array_equal(model.lift(x), x)
    assert np.array_equal(model.C, np.eye(12)) and np.allclose(model.A[:6, 6:], plant.dt * np.eye(6))
    other = pickle.loads(pickle.dumps(model))
    assert np.array_equal(other.input_matrix(x), model.input_matrix(x))


def test_the_registry_names_it_and_a_stage_without_the_robot_refuses_it(tmp_path):
    spec = registry.resolve("nominal_input", "lifted")
    assert spec.takes_robot and spec.for_seed(3) is spec
    with pytest.raises(ConfigError, match="nominal robot"):
        spec.load_from(tmp_path)
