"""The plant: conservation laws, RK4 order, zero-momentum start, perturbations, sensors."""
import dataclasses

import numpy as np
import pytest

from ffsr.datagen import VelocityLoop
from ffsr.episode import run_episode
from ffsr.references import RandomRates
from ffsr.robot import build_model, ee_position, free_floating_inertia, neutral
from ffsr.sim import Simulator, disturbance


def smooth_torque(k: int, dt: float, phase: np.ndarray) -> np.ndarray:
    """Smooth, bounded, non-trivial torques [N m] scaled to each joint's inertia."""
    scale = np.array([1.0, 1.5, 1.0, 0.1, 0.07, 0.01])
    w = 0.7 * (1 + np.arange(6))
    return scale * (np.sin(w * k * dt + phase) - np.sin(phase))  # starts at 0: no velocity drift


def run(robot, plant, steps, batch=1, seed=0):
    sim = Simulator.of(robot, plant, batch=batch)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0, 2 * np.pi, (batch, 6))
    sim.reset(plant.theta0 + rng.normal(0, 0.1, (batch, 6)), rng.uniform(-0.5, 0.5, (batch, 6)))
    for k in range(steps):
        sim.step(smooth_torque(k, plant.dt, phase))
    return sim, sim.state


def random_motion(robot, plant, datagen, steps, seed, batch=2):
    """The data-generation closed loop, through the public episode runner."""
    sim = Simulator.of(robot, plant, batch=batch)
    sim.reset()
    refs = [RandomRates(datagen.excitation, plant.theta0, plant.dt, np.random.default_rng([seed, b])) for b in range(batch)]
    return run_episode(sim, [VelocityLoop(robot, datagen.velocity_loop, plant.dt)] * batch, refs, steps)


def test_reset_has_zero_momentum_and_world_at_base(robot, plant):
    sim = Simulator.of(robot, plant, batch=3)
    sim.reset(dtheta=np.random.default_rng(0).normal(size=(3, 6)))
    state = sim.state
    assert np.abs(sim.momentum()).max() < 1e-12
    assert np.allclose(state.q[:, :6], 0.0) and np.allclose(state.q[:, 6], 1.0)
    assert np.array_equal(state.theta, np.broadcast_to(plant.theta0, (3, 6)))


def test_momentum_drift_over_50s_of_random_motion(robot, plant, datagen):
    """<= 1e-6 in linear [N s] and angular [N m s] momentum over 50 s of the data-generation motion
    (one robot: the batched path equals it, test_single_and_batched_paths_agree)."""
    res = random_motion(robot, plant, datagen, 5000, 11, batch=1)
    assert np.ptp(res.theta[:, :, 1]) > 0.5  # it really moved
    norms = np.linalg.norm(res.momentum.reshape(-1, 2, 3), axis=-1)
    assert norms.max() <= 1e-6


@pytest.mark.parametrize("disturbance", [0.0, 0.5], ids=["no-disturbance", "disturbance"])
def test_rk4_order(robot, plant, disturbance):
    """Halving the substep cuts the 1 s error ~16x (order 4), against a 64-substep reference; with Delta_m(t)
    on (0.5 N m, fast enough to matter at these steps) too, which needs its clock to advance at every RK stage."""
    plant = plant.replace(**{"disturbance.enabled": disturbance > 0, "disturbance.amplitude": disturbance})
    ref = run(robot, plant.replace(substeps=64), 100)[1]
    errs = []
    for n in (2, 4, 8):
        s = run(robot, plant.replace(substeps=n), 100)[1]
        errs.append(max(np.abs(s.q - ref.q).max(), np.abs(s.v - ref.v).max()))
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 12) & (ratios < 20)), ratios


def test_the_integrator_alone_is_order_four(robot, plant):
    """``rkmk4_step`` as a free function on an immutable plant model and its scratch data, one step of length h from
    a moving state under a constant torque: the local error against 256 steps of h/256 falls ~32x per halving of h
    (order 5 per step: a method of order 4)."""
    from ffsr.sim import PlantData, PlantModel, rest_state, rkmk4_step
    model = PlantModel.build(robot, plant)
    data = PlantData.of(model)
    x0 = rest_state(model, data, plant.theta0, np.array([[0.4, -0.3, 0.5, 0.6, -0.7, 0.8]]))
    u = np.array([[1.0, -2.0, 0.5, 0.3, -0.2, 0.1]])

    def integrate(h, n):
        q, v = x0.q, x0.v
        for i in range(n):
            q, v = rkmk4_step(model, data, q, v, u, i * h, h)
        return np.concatenate([q[0], v[0]])

    errs = []
    for h in (0.04, 0.02, 0.01):
        ref = integrate(h / 256, 256)
        errs.append(np.abs(integrate(h, 1) - ref).max())
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 24) & (ratios < 40)), ratios


@pytest.mark.parametrize("batch", [1, 3])
def test_the_compiled_integrator_is_the_numpy_one_to_the_bit(robot, plant, batch):
    """``rkmk4_step`` (its arithmetic compiled) against ``rkmk4_step_numpy`` (``ffsr.lie`` on numpy columns, or on Python
    floats for one robot) from fast, tumbling states: every state of 300 steps byte-equal, with a disturbance, distinct
    models, a step size where the small-angle branch of one robot's quat_exp is taken, and a retired robot."""
    from ffsr.sim import PlantData, PlantModel, RobotVariation, rest_state, rkmk4_step, rkmk4_step_numpy
    rng = np.random.default_rng(7)
    variations = [RobotVariation(rng.uniform(0.7, 1.3, 7), rng.uniform(0.7, 1.3, 7), 0.05 * (b + 1), 0.1 * b)
                  for b in range(batch)]
    model = PlantModel.build(robot, plant, variations)
    data_c, data_n = PlantData.of(model), PlantData.of(model)
    x0 = rest_state(model, data_c, plant.theta0 + rng.normal(0, 0.3, (batch, 6)), rng.uniform(-3, 3, (batch, 6)))
    active = np.ones(batch, bool)
    for h, steps in ((5e-3, 300), (1e-9, 3)):
        qc, vc, qn, vn = x0.q, x0.v, x0.q, x0.v
        for k in range(steps):
            if batch > 1 and k == 150:
                active[1] = False
            u = rng.uniform(-5, 5, (batch, 6))
            on = None if active.all() else active
            qc, vc = rkmk4_step(model, data_c, qc, vc, u, k * h, h, on)
            qn, vn = rkmk4_step_numpy(model, data_n, qn, vn, u, k * h, h, on)
            assert qc.tobytes() == qn.tobytes() and vc.tobytes() == vn.tobytes(), (h, k)
        assert np.abs(qc[:, 3:7] - x0.q[:, 3:7]).max() > (0.05 if h > 1e-6 else 0.0)   # the base has turned


def test_a_grasp_returns_a_new_plant_model(robot, plant):
    """The plant model is immutable: a grasp gives a new one whose robot b carries the payload (link 6 heavier by the
    payload's mass), and leaves the model it came from and the other robots as they were."""
    from ffsr.sim import PlantModel
    model = PlantModel.build(robot, plant, batch=3)
    last = model.robot(0).njoints - 1
    m0 = model.robot(1).inertias[last].mass
    grasped = model.grasp(1, 5.0, 0.1)
    assert model.shared and not grasped.shared
    assert grasped.robot(1).inertias[last].mass == pytest.approx(m0 + 5.0)
    assert model.robot(1).inertias[last].mass == m0 and grasped.robot(0).inertias[last].mass == m0


def test_kinetic_energy_conserved_without_torque(robot, plant):
    sim = Simulator.of(robot, plant, batch=2)
    sim.reset(dtheta=np.random.default_rng(1).uniform(-1, 1, (2, 6)))
    e0 = sim.kinetic_energy()
    for _ in range(500):
        sim.step(np.zeros((2, 6)))
    assert np.abs(sim.kinetic_energy() / e0 - 1).max() < 1e-8


def test_momentum_zero_under_joint_disturbance(robot, plant, datagen):
    """Joint torques are internal: the paper's Delta_m(t) (and 10x it) leaves the momentum at zero."""
    for amplitude in (0.01, 0.1):
        p = plant.replace(**{"disturbance.enabled": True, "disturbance.amplitude": amplitude})
        res = random_motion(robot, p, datagen, 500, 3)
        assert np.ptp(res.disturbance[:, 0, 0]) > amplitude  # time-varying and applied
        assert np.abs(res.momentum).max() < 1e-9


def test_disturbance_enters_as_a_joint_torque(robot, plant):
    """From rest with u = 0, the rate after a short hold is h H*^-1 Delta_m(t): an external joint torque
    on the arm, not a force on the base."""
    p = plant.replace(dt=1e-4, substeps=1, **{"disturbance.enabled": True, "disturbance.amplitude": 0.5})
    sim = Simulator.of(robot, p)
    t0 = 1.3
    sim.reset(t0=t0)
    sim.step(np.zeros(6))
    model = build_model(robot)
    H = free_floating_inertia(model, model.createData(), neutral(model, plant.theta0))
    d_mid = disturbance(sim.model, t0 + p.dt / 2)[0]
    expect = p.dt * np.linalg.solve(H, d_mid)
    assert np.linalg.norm(sim.state.dtheta[0] - expect) < 1e-3 * np.linalg.norm(expect)
    assert np.abs(d_mid).min() > 0.1


def test_quaternion_stays_unit(robot, plant):
    _, state = run(robot, plant.replace(substeps=2), 300, batch=2)
    assert np.allclose(np.linalg.norm(state.base_quat, axis=1), 1.0, atol=1e-14)


def test_single_and_batched_paths_agree(robot, plant):
    one = run(robot, plant, 50, batch=1, seed=5)[1]
    sim = Simulator.of(robot, plant, batch=3)
    rng = np.random.default_rng(5)
    phase = rng.uniform(0, 2 * np.pi, (1, 6))
    sim.reset(plant.theta0 + rng.normal(0, 0.1, (1, 6)), rng.uniform(-0.5, 0.5, (1, 6)))
    for k in range(50):
        sim.step(smooth_torque(k, 0.01, phase))
    state = sim.state
    assert np.allclose(state.q, one.q, atol=1e-12) and np.allclose(state.v, one.v, atol=1e-12)


def test_torque_beyond_the_limit_acts_as_the_limit(robot, plant):
    """The plant cannot tell a 10x command from the limit itself, and step() reports what it applied."""
    lim = plant.torque_limit
    cmd = np.array([[10.0, -7.0, 3.0, 0.0, 5.0, -50.0]]) * lim / 5.0
    a, b = Simulator.of(robot, plant), Simulator.of(robot, plant)
    a.reset(), b.reset()
    applied = a.step(cmd)
    b.step(applied)
    assert np.abs(applied).max() == lim and np.array_equal(applied[0, 2:4], cmd[0, 2:4])
    assert np.array_equal(a.state.v, b.state.v)


def test_mismatch_makes_the_plant_heavier(robot, plant):
    """Every mass and inertia x 1.2: from rest, the same torque gives 1/1.2 the joint acceleration."""
    u = np.array([[0.5, 1.0, 0.5, 0.05, 0.03, 0.01]])
    rates = []
    for scale in (1.0, 1.2):
        sim = Simulator.of(robot, plant.replace(dt=1e-4, substeps=1, **{"mismatch.mass_scale": scale,
                                                                       "mismatch.inertia_scale": scale}))
        sim.reset()
        sim.step(u)
        rates.append(sim.state.dtheta[0])
    assert np.allclose(rates[1], rates[0] / 1.2, rtol=1e-6)


def test_measurement_is_the_sensors(robot, plant):
    """EE from the plant's kinematics, base twist in the world frame, joint state; no access to the model."""
    sim = Simulator.of(robot, plant.replace(**{"mismatch.mass_scale": 1.2}), batch=2)
    sim.reset(dtheta=np.full((2, 6), 0.3))
    m = sim.measure()
    model = build_model(robot)  # kinematics do not depend on the masses
    assert np.allclose(m.ee[1], ee_position(model, model.createData(), sim.state.q[1]), atol=1e-14)
    plant_model = sim.model.robot(1)    # the frame id the plant keeps gives what the lookup by name gives
    assert np.array_equal(m.ee[1], ee_position(plant_model, plant_model.createData(), sim.state.q[1]))
    assert m.q.shape == (2, 13) and m.x.shape == (2, 12) and np.allclose(m.dtheta, 0.3)
    assert np.linalg.norm(m.base_omega) > 0  # the base reacts
    # what a controller is shown is the sensors and nothing else: no mass, inertia or model in a Measurement
    assert [f.name for f in dataclasses.fields(m)] == ["t", "theta", "dtheta", "base_position", "base_quat",
                                                      "base_velocity", "base_omega", "ee"]


def test_robots_that_differ_step_as_each_alone(robot, plant):
    """A batch of three different plants (per-body scales, disturbance amplitude and phase) in lockstep gives
    what each plant gives alone (its own aba, the disturbance of its own settings)."""
    from ffsr.sim import RobotVariation
    rng = np.random.default_rng(2)
    variations = [RobotVariation(rng.uniform(0.7, 1.3, 7), rng.uniform(0.7, 1.3, 7), a, ph)
                  for a, ph in ((0.0, 0.0), (0.02, 0.1), (0.5, 0.4))]
    theta0 = plant.theta0 + rng.normal(0, 0.1, (3, 6))
    phase = rng.uniform(0, 2 * np.pi, (3, 6))
    batch = Simulator.of(robot, plant, variations)
    batch.reset(theta0)
    alone = []
    for b, v in enumerate(variations):
        on = plant.replace(**{"disturbance.enabled": v.disturbance_amplitude > 0,
                              "disturbance.amplitude": v.disturbance_amplitude, "disturbance.phase": v.disturbance_phase})
        sim = Simulator.of(robot, on, RobotVariation(v.mass_scales, v.inertia_scales))
        sim.reset(theta0[b])
        alone.append(sim)
    for k in range(40):
        u = smooth_torque(k, plant.dt, phase)
        batch.step(u)
        for b, sim in enumerate(alone):
            sim.step(u[b:b + 1])
    for b, sim in enumerate(alone):
        assert np.allclose(batch.state.q[b], sim.state.q[0], rtol=0, atol=1e-12), b
        assert np.allclose(batch.state.v[b], sim.state.v[0], rtol=0, atol=1e-12), b
        assert np.allclose(batch.diagnostics().disturbance[b], sim.diagnostics().disturbance[0], atol=1e-15)
    assert not np.allclose(batch.state.v[0], batch.state.v[2])


def world_momentum(model, q, v):
    """Linear momentum [N s] and angular momentum about the world origin [N m s] of ``model`` at (q, v)."""
    import pinocchio as pin
    data = model.createData()
    pin.computeCentroidalMomentum(model, data, q, v)
    P = data.hg.linear.copy()
    return P, data.hg.angular + np.cross(data.com[0], P)


def test_a_grasp_conserves_momentum_and_the_base_velocity_jumps(robot, plant):
    """Robot moving, payload at rest; after the grasp: the robot's momentum (its old model at v+) plus the
    payload's (a sphere moving with link 6: m v_ee, and r_ee x m v_ee + I omega_6 about the origin) equal the
    robot's before, to 1e-9; the generalised momentum H_new v+ = H_old v-; the base twist changes."""
    import pinocchio as pin

    from ffsr.robot import EE_FRAME
    sim = Simulator.of(robot, plant)
    sim.reset(dtheta=np.array([0.3, -0.4, 0.5, 0.6, -0.7, 0.8]))
    for k in range(20):
        sim.step(smooth_torque(k, plant.dt, np.zeros((1, 6))))
    before = sim.state
    model = build_model(robot)
    mass, radius = 20.0, 0.15
    sim.grasp(0, mass, radius)
    after = sim.state
    q, v_minus, v_plus = before.q[0], before.v[0], after.v[0]
    P0, L0 = world_momentum(model, q, v_minus)
    P_robot, L_robot = world_momentum(model, q, v_plus)
    data = model.createData()
    pin.forwardKinematics(model, data, q, v_plus)
    pin.updateFramePlacements(model, data)
    fid = model.getFrameId(EE_FRAME)
    r_ee = data.oMf[fid].translation
    vel = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    p_payload = mass * vel.linear
    l_payload = np.cross(r_ee, p_payload) + 0.4 * mass * radius ** 2 * vel.angular
    assert np.allclose(P_robot + p_payload, P0, rtol=0, atol=1e-9)
    assert np.allclose(L_robot + l_payload, L0, rtol=0, atol=1e-9)
    assert np.linalg.norm(v_plus[:6] - v_minus[:6]) > 1e-3                  # the base velocity jumps
    assert np.linalg.norm(p_payload) > 1e-3                                  # and the payload moves with the EE
    assert np.array_equal(after.q, before.q)                                 # an impact: no time passes
    assert np.allclose(sim.momentum()[0, :3], P0, atol=1e-9)                 # the plant's own model now holds it


def test_a_retired_robot_is_held_and_the_others_go_on(robot, plant):
    sim, ref = Simulator.of(robot, plant, batch=2), Simulator.of(robot, plant)
    sim.reset(dtheta=np.full((2, 6), 0.2))
    ref.reset(dtheta=np.full(6, 0.2))
    sim.step(np.ones((2, 6)))
    ref.step(np.ones((1, 6)))
    sim.retire(1)
    held = sim.state.q[1].copy()
    for _ in range(5):
        sim.step(np.full((2, 6), 3.0))
        ref.step(np.full((1, 6), 3.0))
    assert np.array_equal(sim.state.q[1], held) and np.all(sim.state.v[1] == 0)
    assert np.allclose(sim.state.q[0], ref.state.q[0], atol=1e-13)


def test_one_rotation_on_floats_is_the_batched_rotation_to_the_bit():
    """``quat_rotate_array`` rotates one vector on Python floats and a batch on numpy arrays: the same IEEE
    operations, so the same bits; and both are the rotation matrix's product to round-off (an independent route)."""
    from scipy.spatial.transform import Rotation

    from ffsr.lie import quat_rotate_array

    rng = np.random.default_rng(5)
    q = rng.normal(size=(50, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    v = rng.normal(size=(50, 3))
    batched = quat_rotate_array(q, v)
    one = np.array([quat_rotate_array(q[i], v[i]) for i in range(50)])
    assert np.array_equal(one, batched)
    assert np.allclose(one, Rotation.from_quat(q).apply(v), rtol=0, atol=1e-14)


def test_the_compiled_base_twist_is_the_rotation_on_numpy_to_the_bit():
    """``State.base_twist_world`` (compiled, ``sim_compiled.twist_world``) gives ``quat_rotate_array``'s bits for the
    linear and the angular part of every robot's base twist."""
    from ffsr.lie import quat_rotate_array
    from ffsr.sim import State

    rng = np.random.default_rng(6)
    q, v = rng.normal(size=(40, 13)), rng.normal(size=(40, 12))
    q[:, 3:7] /= np.linalg.norm(q[:, 3:7], axis=1, keepdims=True)
    lin, ang = State(0.0, q, v).base_twist_world()
    assert np.array_equal(lin, quat_rotate_array(q[:, 3:7], v[:, :3]))
    assert np.array_equal(ang, quat_rotate_array(q[:, 3:7], v[:, 3:6]))
