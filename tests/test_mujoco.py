"""The simulator against an independent engine: MuJoCo loads the simulate stage's own URDF with a free base (zero
gravity; no damping, armature, friction, contacts or limits; RK4 at the same substep) and reproduces, body by
body, the masses, centres of mass and inertias, then one control step from every recorded state of a simulated
trajectory, to 1e-12; and it finds the recorded states' total momentum zero (docs/simulator.md)."""
import numpy as np
import pandas as pd
import pinocchio as pin
import pytest

from ffsr import artifacts, data
from ffsr.config import PlantSettings
from tests.stage_utils import group

mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (it is in the dev extra: pip install -e .[dev])")
TOL = 1e-12
COLUMNS = {"p": data.BASE_POS, "q": data.BASE_QUAT, "theta": data.THETA, "v": data.BASE_VEL, "w": data.BASE_OMEGA,
           "dtheta": data.DTHETA, "u": data.TORQUE, "ee": data.EE}


def engine(urdf: str, h: float):
    """The URDF in MuJoCo (from memory, so nothing is rounded), a free joint on the base, the test's options."""
    head = urdf.index(">", urdf.index("<robot ")) + 1
    urdf = urdf[:head] + ('<mujoco><compiler fusestatic="false" discardvisual="true" balanceinertia="false"/>'
                          '</mujoco>') + urdf[head:]
    spec = mujoco.MjSpec.from_string(urdf)
    spec.worldbody.first_body().add_freejoint()
    m = spec.compile()
    m.opt.gravity[:] = 0.0
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    m.opt.timestep = h
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    m.jnt_limited[:] = 0
    assert not m.dof_damping.any() and not m.dof_armature.any() and not m.dof_frictionloss.any() and m.nu == 0
    return m, mujoco.MjData(m)


def wxyz(q: np.ndarray) -> np.ndarray:
    return np.array([q[3], q[0], q[1], q[2]])


def rotation(q_wxyz: np.ndarray) -> np.ndarray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, q_wxyz)
    return R.reshape(3, 3)


def load(d, s: dict) -> None:
    """A recorded state into MuJoCo: its free joint takes the quaternion wxyz, the linear velocity in the world frame
    and the angular one in the body frame (ours records both in the world frame)."""
    q = wxyz(s["q"])
    d.qpos[:] = np.r_[s["p"], q, s["theta"]]
    d.qvel[:] = np.r_[s["v"], rotation(q).T @ s["w"], s["dtheta"]]


def momentum(m, d) -> tuple[float, float]:
    """MuJoCo's total linear momentum [N s] and angular momentum about the CM [N m s] at the loaded state."""
    mujoco.mj_forward(m, d)
    mujoco.mj_subtreeVel(m, d)
    return (float(np.linalg.norm(m.body_subtreemass[1] * d.subtree_linvel[1])),
            float(np.linalg.norm(d.subtree_angmom[1])))


@pytest.fixture(scope="module")
def stage(data_out):
    """The tiny pipeline's simulate stage: its URDF, its plant settings, its trajectories (state rows by trajectory)."""
    frame = pd.read_parquet(artifacts.trajectories_path(data_out))
    trajs = [{k: g[cols].to_numpy(float) for k, cols in COLUMNS.items()} for _, g in frame.groupby("traj")]
    return artifacts.urdf_path(data_out, "ffsr6").read_text(), group(PlantSettings), trajs


def test_mujoco_has_the_urdfs_masses_centres_and_inertias(stage, tmp_path):
    urdf, plant, _ = stage
    m, _ = engine(urdf, plant.dt / plant.substeps)
    (tmp_path / "r.urdf").write_text(urdf)
    ours = pin.buildModelFromUrdf(str(tmp_path / "r.urdf"), pin.JointModelFreeFlyer())
    assert m.nbody == ours.njoints + 1          # the world, the base and links 1-6 (pinocchio: universe, joints), the EE
    for j in range(1, ours.njoints):            # the base, link1 .. link6, in the same tree order
        body = m.body(j)
        I = ours.inertias[j]
        R = rotation(m.body_iquat[j])
        assert m.body_mass[j] == pytest.approx(I.mass, rel=TOL), body.name
        assert np.allclose(m.body_ipos[j], I.lever, rtol=0, atol=TOL), body.name
        assert np.allclose(R @ np.diag(m.body_inertia[j]) @ R.T, I.inertia, rtol=0, atol=TOL), body.name


def test_one_control_step_from_every_recorded_state_matches_to_1e_12(stage):
    """MuJoCo's RK4 over the recorded torque's period from each recorded state lands on the next recorded state:
    joint angles and rates, base pose and twist, EE position (its free-joint RK4 and our Munthe-Kaas RK4 agree to
    round-off at this step)."""
    urdf, plant, trajs = stage
    m, d = engine(urdf, plant.dt / plant.substeps)
    ee = m.body("ee").id
    worst = dict.fromkeys(("theta", "dtheta", "p", "q", "v", "w", "ee"), 0.0)
    steps = 0
    for tr in trajs:
        for k in range(len(tr["p"]) - 1):
            load(d, {key: x[k] for key, x in tr.items()})
            d.qfrc_applied[:] = 0.0
            d.qfrc_applied[6:] = tr["u"][k]              # the torque held over the period (the disturbance is off)
            for _ in range(plant.substeps):
                mujoco.mj_step(m, d)
            mujoco.mj_kinematics(m, d)
            q = d.qpos[3:7] * np.sign(d.qpos[3:7] @ wxyz(tr["q"][k + 1]))
            got = {"theta": d.qpos[7:], "dtheta": d.qvel[6:], "p": d.qpos[:3], "q": q, "v": d.qvel[:3],
                   "w": rotation(d.qpos[3:7]) @ d.qvel[3:6], "ee": d.xpos[ee]}
            want = {key: tr[key][k + 1] for key in got} | {"q": wxyz(tr["q"][k + 1])}
            for key in worst:
                worst[key] = max(worst[key], float(np.abs(got[key] - want[key]).max()))
            steps += 1
    assert steps > 500 and max(worst.values()) < TOL, worst
    print(f"{steps} steps; worst |MuJoCo - ffsr|: " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))


def test_mujoco_finds_the_recorded_momentum_zero(stage):
    urdf, plant, trajs = stage
    m, d = engine(urdf, plant.dt / plant.substeps)
    linear = angular = 0.0
    for tr in trajs:
        for k in range(len(tr["p"])):
            load(d, {key: x[k] for key, x in tr.items()})
            lin, ang = momentum(m, d)
            linear, angular = max(linear, lin), max(angular, ang)
    assert linear < 1e-10 and angular < 1e-10, (linear, angular)
    print(f"MuJoCo's momentum over the recorded states: linear {linear:.1e} N s, angular {angular:.1e} N m s")
