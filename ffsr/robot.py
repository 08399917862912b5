"""The free-floating space robot of Table 2 as a pinocchio model, its URDF, and its kinematics.

Frames (pinocchio names): ``base`` is a free-flyer joint whose origin is the base CM; its velocity
``v[:6]`` is the base twist (linear, angular) in the *base* frame. Joint ``jointi`` rotates about
the z axis of standard-DH frame i-1; body frame ``linki`` coincides with that joint frame. ``ee`` is
the origin of DH frame 6. The world (inertial) frame is the initial base frame. See docs/robot.md.
"""
from __future__ import annotations

from functools import cache
from xml.sax.saxutils import quoteattr

import numpy as np
import pinocchio as pin

from ffsr.config import RobotParams
from ffsr.inertia import inertia_matrix

N_JOINTS = 6
N_BODIES = 7   # the base and six links
EE_FRAME = "ee"


# ----------------------------------------------------------------------------------------------
# the parameters' physics: inertias, masses, scalings, reach
# ----------------------------------------------------------------------------------------------

def body_masses(p: RobotParams) -> np.ndarray:
    """(7,) masses [kg], base first, then links 1-6."""
    return np.concatenate([[p.base.mass], p.links.mass])


def total_mass(p: RobotParams) -> float:
    return float(body_masses(p).sum())


def scaled(p: RobotParams, mass_scale, inertia_scale) -> RobotParams:
    """The same robot with its masses and inertias scaled: one scale for every body (the paper's parameter
    uncertainty), or one per body (7,), base first, then links 1-6 (the Monte Carlo plants)."""
    ms = np.broadcast_to(np.asarray(mass_scale, float), (N_BODIES,))
    js = np.broadcast_to(np.asarray(inertia_scale, float), (N_BODIES,))
    base = p.base.model_copy(update={"mass": p.base.mass * ms[0], "inertia": p.base.inertia * js[0]})
    links = p.links.model_copy(update={"mass": p.links.mass * ms[1:], "inertia": p.links.inertia * js[1:, None]})
    return p.model_copy(update={"base": base, "links": links})


def arm_reach(p: RobotParams) -> float:
    """Upper bound of the EE's distance from joint 1 [m]: every DH offset stretched in a line."""
    return float(np.sum(np.abs(p.dh.a)) + np.sum(np.abs(p.dh.d)))


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def dh_placement(p: RobotParams, i: int) -> pin.SE3:
    """Standard-DH frame i in the frame of joint i at zero joint angle (``jMdh``).

    Joint i turns about z_(i-1); frame i = Rz(theta_offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i).
    """
    R = _rot_z(p.dh.theta_offset[i]) @ _rot_x(p.dh.alpha[i])
    t = _rot_z(p.dh.theta_offset[i]) @ np.array([p.dh.a[i], 0.0, p.dh.d[i]])
    return pin.SE3(R, t)


def link_inertia(p: RobotParams, i: int) -> pin.Inertia:
    """Spatial inertia of link i expressed in its joint frame."""
    inertia_dh = pin.Inertia(float(p.links.mass[i]), p.links.com[i].copy(), inertia_matrix(p.links.inertia[i]))
    return dh_placement(p, i).act(inertia_dh)


def build_model(p: RobotParams) -> pin.Model:
    """The FFSR as a ``pinocchio.Model``: free-flyer ``base``, revolute ``joint1..6``, frame ``ee``.

    Gravity is zero. nq = 13 (position, quaternion xyzw, 6 angles), nv = 12.
    """
    model = pin.Model()
    model.name = p.name
    model.gravity = pin.Motion.Zero()
    parent = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    model.appendBodyToJoint(parent, pin.Inertia(p.base.mass, np.zeros(3), inertia_matrix(p.base.inertia)),
                            pin.SE3.Identity())
    model.addBodyFrame("base_link", parent, pin.SE3.Identity(), model.addJointFrame(parent, 0))
    placement = pin.SE3(np.eye(3), p.base.mount.copy())  # DH frame 0 is parallel to the base frame
    for i in range(N_JOINTS):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        model.appendBodyToJoint(jid, link_inertia(p, i), pin.SE3.Identity())
        model.addBodyFrame(f"link{i + 1}", jid, pin.SE3.Identity(), model.addJointFrame(jid, -1))
        placement = dh_placement(p, i)
        parent = jid
    model.addFrame(pin.Frame(EE_FRAME, parent, placement, pin.FrameType.OP_FRAME))
    return model


def neutral(model: pin.Model, theta: np.ndarray | None = None) -> np.ndarray:
    """Configuration with the base at the world origin and the given joint angles [rad]."""
    q = pin.neutral(model)
    if theta is not None:
        q[7:] = theta
    return q


def shoulder_position(model: pin.Model, data: pin.Data, theta: np.ndarray) -> np.ndarray:
    """Joint 1's position [m, world] with the base at the origin and the joint angles theta [rad]."""
    pin.forwardKinematics(model, data, neutral(model, theta))
    return data.oMi[model.getJointId("joint1")].translation.copy()


@cache
def _upper(n: int) -> np.ndarray:
    return np.triu(np.ones((n, n), bool))


def mass_matrix(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Full 12x12 joint-space inertia (crba fills only the upper triangle), its upper triangle mirrored. The same
    numbers as ``np.triu(M) + np.triu(M, 1).T`` (every entry plus 0.0), at a fifth of its cost."""
    M = pin.crba(model, data, q)
    return np.where(_upper(M.shape[0]), M, M.T) + 0.0


def zero_momentum_base_twist(model: pin.Model, data: pin.Data, q: np.ndarray,
                             dtheta: np.ndarray) -> np.ndarray:
    """Base twist (linear, angular; base frame) that makes the total momentum zero: -Hb^-1 Hbm dtheta."""
    M = mass_matrix(model, data, q)
    return -np.linalg.solve(M[:6, :6], M[:6, 6:] @ dtheta)


def free_floating_inertia(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Joint-space inertia of the arm under zero momentum, Hm - Hbm^T Hb^-1 Hbm [kg m^2]."""
    M = mass_matrix(model, data, q)
    return M[6:, 6:] - M[:6, 6:].T @ np.linalg.solve(M[:6, :6], M[:6, 6:])


def ee_position(model: pin.Model, data: pin.Data, q: np.ndarray, frame: int | None = None) -> np.ndarray:
    """End-effector position in the world frame [m]; ``frame``: the EE frame's id in ``model``, where the caller
    has it (its lookup by name costs as much as the kinematics)."""
    pin.forwardKinematics(model, data, q)
    frame = model.getFrameId(EE_FRAME) if frame is None else frame
    return pin.updateFramePlacement(model, data, frame).translation.copy()


def generalized_jacobian(model: pin.Model, data: pin.Data, q: np.ndarray, M: np.ndarray | None = None) -> np.ndarray:
    """Generalized Jacobian J_g (3x6, eq. 12): joint rates [rad/s] to EE linear velocity [m/s], world frame.

    J_g = J_me - J_be Hb^-1 Hbm, with the base twist eliminated by zero total momentum. ``M``: the mass matrix at q,
    where the caller has it already.
    """
    M = mass_matrix(model, data, q) if M is None else M
    J_ee_world = ee_jacobian(model, data, q)[:3]
    return J_ee_world[:, 6:] - J_ee_world[:, :6] @ np.linalg.solve(M[:6, :6], M[:6, 6:])


def ee_jacobian(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """The EE point's Jacobian (6, 12) in the world-aligned frame: rows linear [m] then angular, columns base twist
    (base frame) then joints."""
    return pin.computeFrameJacobian(model, data, q, model.getFrameId(EE_FRAME), pin.LOCAL_WORLD_ALIGNED)


def momentum(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Total momentum (linear [N s], angular about the system CM [N m s]) in the world frame."""
    return pin.computeCentroidalMomentum(model, data, q, v).vector.copy()   # [linear; angular], pinocchio's order


def payload_inertia(model: pin.Model, mass: float, radius: float) -> pin.Inertia:
    """A solid sphere of ``mass`` [kg] and ``radius`` [m] centred on the EE point, as an inertia of the last
    joint's body (link 6's frame): what a grasped payload adds to link 6."""
    ee = model.frames[model.getFrameId(EE_FRAME)]
    sphere = pin.Inertia(mass, np.zeros(3), 0.4 * mass * radius ** 2 * np.eye(3))
    return ee.placement.act(sphere)


def grasp(before: pin.Model, after: pin.Model, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The velocity v+ right after a perfectly inelastic grasp of a payload at rest in the inertial frame, which
    turns the robot ``before`` into ``after`` (link 6 carrying the payload, e.g. :func:`payload_inertia` added):
    the generalised momentum is conserved, H_after(q) v+ = H_before(q) v- (the payload's own momentum before is
    zero)."""
    H_old = mass_matrix(before, before.createData(), q)
    return np.linalg.solve(mass_matrix(after, after.createData(), q), H_old @ v)


# ----------------------------------------------------------------------------------------------
# URDF
# ----------------------------------------------------------------------------------------------

def _fmt(x: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in np.asarray(x).ravel())


def _origin(M: pin.SE3) -> str:
    return f'<origin xyz="{_fmt(M.translation)}" rpy="{_fmt(pin.rpy.matrixToRpy(M.rotation))}"/>'


def _inertial(I: pin.Inertia) -> str:
    c = I.inertia  # about the CM, axes of the link frame
    return (f'<inertial><origin xyz="{_fmt(I.lever)}" rpy="0 0 0"/><mass value="{float(I.mass)!r}"/>'
            f'<inertia ixx="{float(c[0, 0])!r}" ixy="{float(c[0, 1])!r}" ixz="{float(c[0, 2])!r}" '
            f'iyy="{float(c[1, 1])!r}" '
            f'iyz="{float(c[1, 2])!r}" izz="{float(c[2, 2])!r}"/></inertial>')


def _segment_visual(t: np.ndarray, radius: float, rgba: str) -> str:
    """A cylinder from the frame origin to point t (URDF cylinders lie along their local z)."""
    length = float(np.linalg.norm(t))
    z = t / length
    axis = np.cross([0.0, 0.0, 1.0], z)
    angle = np.arccos(np.clip(z[2], -1.0, 1.0))
    R = pin.exp3(axis / np.linalg.norm(axis) * angle) if np.linalg.norm(axis) > 1e-12 else (
        np.eye(3) if z[2] > 0 else _rot_x(np.pi))
    M = pin.SE3(R, t / 2)
    return (f'<visual>{_origin(M)}<geometry><cylinder radius="{radius}" length="{length!r}"/></geometry>'
            f'<material name="{rgba}"><color rgba="{rgba}"/></material></visual>')


def _base_box(p: RobotParams) -> np.ndarray:
    """Edge lengths of the uniform box with the base's mass and principal inertias [m]."""
    ixx, iyy, izz = p.base.inertia[:3]
    s = 12.0 / p.base.mass
    sq = np.array([iyy + izz - ixx, ixx + izz - iyy, ixx + iyy - izz]) * s / 2.0
    return np.sqrt(np.maximum(sq, 1e-6))


def urdf_text(p: RobotParams) -> str:
    """URDF of the same robot as :func:`build_model`: links ``base``, ``link1..6``, ``ee``.

    Load it with ``pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())``. Visuals: the base is
    the uniform box of equal inertia plus a pedestal to the mount, links are cylinders between joints.
    """
    box = _base_box(p)
    grey, blue, orange = "0.7 0.7 0.75 1", "0.2 0.4 0.8 1", "0.9 0.5 0.1 1"
    base_inertial = pin.Inertia(p.base.mass, np.zeros(3), inertia_matrix(p.base.inertia))
    out = [f'<?xml version="1.0"?>\n<robot name={quoteattr(p.name)}>',
           f'<link name="base">{_inertial(base_inertial)}'
           f'<visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="{_fmt(box)}"/></geometry>'
           f'<material name="{grey}"><color rgba="{grey}"/></material></visual>'
           f'{_segment_visual(p.base.mount, 0.05, grey)}</link>']
    parent, placement = "base", pin.SE3(np.eye(3), p.base.mount.copy())
    for i in range(N_JOINTS):
        child = f"link{i + 1}"
        seg = dh_placement(p, i).translation
        out.append(f'<link name="{child}">{_inertial(link_inertia(p, i))}'
                   f'{_segment_visual(np.array([0.0, 0.0, 0.06]), 0.05, orange)}'
                   f'{_segment_visual(seg, 0.035, blue)}</link>')
        out.append(f'<joint name="joint{i + 1}" type="revolute"><parent link="{parent}"/>'
                   f'<child link="{child}"/>{_origin(placement)}<axis xyz="0 0 1"/>'
                   f'<limit lower="-100" upper="100" effort="5" velocity="10"/></joint>')
        parent, placement = child, dh_placement(p, i)
    out.append(f'<link name="{EE_FRAME}"/>')
    out.append(f'<joint name="ee_joint" type="fixed"><parent link="{parent}"/><child link="{EE_FRAME}"/>'
               f'{_origin(placement)}</joint>')
    out.append("</robot>\n")
    return "\n".join(out)
