"""Robot model: Table 2 reading, URDF round trip, kinematics against independent computations."""
import numpy as np
import pinocchio as pin
import pytest

from ffsr.config import ConfigError, RobotParams, load
from ffsr.robot import (
    EE_FRAME,
    build_model,
    ee_position,
    free_floating_inertia,
    generalized_jacobian,
    mass_matrix,
    momentum,
    neutral,
    urdf_text,
    zero_momentum_base_twist,
)


@pytest.fixture(scope="module")
def params(robot):
    return robot


@pytest.fixture(scope="module")
def model(params):
    return build_model(params)


def random_q(model, rng):
    q = neutral(model, rng.uniform(-np.pi, np.pi, 6))
    q[:3] = rng.normal(size=3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    return q


def test_masses_and_structure(model):
    total = sum(model.inertias[i].mass for i in range(model.njoints))
    assert total == pytest.approx(58.9939, abs=1e-9)
    assert (model.nq, model.nv) == (13, 12)
    assert [model.names[i] for i in range(1, model.njoints)] == ["base"] + [f"joint{i}" for i in range(1, 7)]
    assert model.existFrame(EE_FRAME)
    assert np.allclose(model.gravity.vector, 0.0)


def test_link_com_matches_dh_reading(params, model):
    """CM of link i = o_i + R_i b_i with DH frame i placed by the chain (docs/robot.md)."""
    data = model.createData()
    rng = np.random.default_rng(3)
    q = random_q(model, rng)
    oMdh = dh_chain(params, q)
    pin.forwardKinematics(model, data, q)
    for i in range(6):
        com_world = data.oMi[i + 2].act(model.inertias[i + 2].lever)
        expect = oMdh[i + 1][:3, :3] @ params.links.com[i] + oMdh[i + 1][:3, 3]
        assert np.allclose(com_world, expect, atol=1e-12)


def dh_chain(p: RobotParams, q: np.ndarray) -> list[np.ndarray]:
    """Independent standard-DH chain as 4x4 matrices: [frame 0, frame 1, ..., frame 6] in the world."""
    def T(theta, d, a, alpha):
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                         [0, sa, ca, d], [0, 0, 0, 1.0]])
    x, y, z, w = q[3:7]
    R = pin.Quaternion(w, x, y, z).toRotationMatrix()
    oMb = np.eye(4)
    oMb[:3, :3], oMb[:3, 3] = R, q[:3]
    bM0 = np.eye(4)
    bM0[:3, 3] = p.base.mount
    frames = [oMb @ bM0]
    for i in range(6):
        frames.append(frames[-1] @ T(q[7 + i] + p.dh.theta_offset[i], p.dh.d[i], p.dh.a[i], p.dh.alpha[i]))
    return frames


def test_ee_matches_independent_dh_chain(params, model):
    data = model.createData()
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = random_q(model, rng)
        assert np.allclose(ee_position(model, data, q), dh_chain(params, q)[-1][:3, 3], atol=1e-12)


def test_urdf_round_trip(tmp_path, params, model):
    path = tmp_path / "ffsr6.urdf"
    path.write_text(urdf_text(params))
    m2 = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    m2.gravity = pin.Motion.Zero()  # URDF has no gravity field; pinocchio defaults to -9.81 z
    d1, d2 = model.createData(), m2.createData()
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = random_q(model, rng)
        v, tau = rng.normal(size=12), rng.normal(size=12)
        assert np.allclose(mass_matrix(model, d1, q), mass_matrix(m2, d2, q), atol=1e-12)
        assert np.allclose(pin.aba(model, d1, q, v, tau), pin.aba(m2, d2, q, v, tau), atol=1e-9)
        pin.framesForwardKinematics(m2, d2, q)
        assert np.allclose(ee_position(model, d1, q), d2.oMf[m2.getFrameId(EE_FRAME)].translation, atol=1e-12)


def test_zero_momentum_twist_gives_zero_momentum(model):
    data = model.createData()
    rng = np.random.default_rng(2)
    q = random_q(model, rng)
    v = np.zeros(12)
    v[6:] = rng.normal(size=6)
    v[:6] = zero_momentum_base_twist(model, data, q, v[6:])
    assert np.abs(momentum(model, data, q, v)).max() < 1e-12
    assert np.abs(v[:6]).max() > 1e-3  # the base does move


def test_momentum_is_the_bodies_momenta_summed_linear_first(model):
    """[sum m_i v_ci; sum (R_i I_i R_i' w_i + m_i (c_i - c) x v_ci)] over the bodies, each body's velocity from the
    forward kinematics: linear first, angular about the system CM, world frame."""
    data = model.createData()
    rng = np.random.default_rng(5)
    q, v = random_q(model, rng), rng.normal(size=12)
    pin.forwardKinematics(model, data, q, v)
    masses, centres, velocities, spins = [], [], [], []
    for i in range(1, model.njoints):
        body, pose = model.inertias[i], data.oMi[i]
        twist = pose.act(data.v[i])                 # spatial velocity, world frame, at the world origin
        c = pose.act(body.lever)
        masses.append(body.mass)
        centres.append(c)
        velocities.append(twist.linear + np.cross(twist.angular, c))
        spins.append(pose.rotation @ body.inertia @ pose.rotation.T @ twist.angular)
    m, c, vc = np.array(masses), np.array(centres), np.array(velocities)
    cm = m @ c / m.sum()
    linear = m @ vc
    angular = np.sum(spins, axis=0) + np.sum(m[:, None] * np.cross(c - cm, vc), axis=0)
    assert np.allclose(momentum(model, data, q, v), np.concatenate([linear, angular]), rtol=1e-12, atol=1e-12)


def test_generalized_jacobian_is_ee_velocity_under_zero_momentum(model):
    data = model.createData()
    rng = np.random.default_rng(4)
    q = random_q(model, rng)
    dtheta = rng.normal(size=6)
    v = np.concatenate([zero_momentum_base_twist(model, data, q, dtheta), dtheta])
    pin.forwardKinematics(model, data, q, v)
    vel = pin.getFrameVelocity(model, data, model.getFrameId(EE_FRAME), pin.LOCAL_WORLD_ALIGNED).linear
    assert np.allclose(generalized_jacobian(model, data, q) @ dtheta, vel, atol=1e-12)


def test_free_floating_inertia_is_spd_and_spans_joints(model, plant):
    data = model.createData()
    H = free_floating_inertia(model, data, neutral(model, plant.theta0))
    assert np.allclose(H, H.T)
    assert np.linalg.eigvalsh(H).min() > 0
    d = np.diag(H)
    assert d.max() / d.min() > 30  # why one gain for all joints fails (docs/simulator.md)


@pytest.mark.parametrize("I6, problem", [
    ([1, 1, 1, 0, 0, 0], None), ([0.04, 0.04, 0.01, 0, 0, 0.0], None),
    ([1, 1, -1, 0, 0, 0], "positive definite"), ([1, 1, 1, 2, 0, 0], "positive definite"),
    ([1, 1, 2.5, 0, 0, 0], "triangle inequality"), ([1, 1, 2.0, 0, 0, 0], None),   # a flat plate: the limit
])
def test_inertia_validity_is_a_real_mass_distribution(I6, problem):
    """inertia_problem against the closed forms: PD, and each principal moment at most the sum of the others
    (equality for a plate); the link table's, the robot's and its scalings pass (ffsr/inertia.py)."""
    from ffsr.inertia import inertia_problem
    got = inertia_problem(I6)
    assert (got is None) if problem is None else (problem in got), got


def test_bad_link_inertia_is_named_with_its_index(params):
    bad = params.to_dict()
    bad["links"]["inertia"][2] = [1, 1, 5, 0, 0, 0]
    with pytest.raises(ConfigError, match=r"^robot\.links\.inertia\[2\]: principal moments"):
        load(RobotParams, bad)


def test_mass_matrix_is_crbas_upper_triangle_mirrored_to_the_bit(model):
    """``mass_matrix`` fills the lower triangle with one ``np.where``: the same numbers as the two-``np.triu`` sum it
    replaced, symmetric, and J_g given that matrix is J_g computing its own."""
    rng = np.random.default_rng(3)
    data = model.createData()
    for _ in range(20):
        q = random_q(model, rng)
        upper = pin.crba(model, data, q).copy()
        M = mass_matrix(model, data, q)
        assert np.array_equal(M, np.triu(upper) + np.triu(upper, 1).T) and np.array_equal(M, M.T)
        assert np.array_equal(generalized_jacobian(model, data, q, M), generalized_jacobian(model, data, q))
