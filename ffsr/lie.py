"""Unit-quaternion and rotation-vector algebra written on components.

A 3-vector is a tuple ``(x, y, z)`` and a quaternion ``(x, y, z, w)`` (pinocchio's order) whose
entries are either Python floats (one robot) or equal-shape numpy arrays (a batch). Writing the
algebra on components keeps one code path for both and avoids ``np.cross``, whose call overhead
(~19 us on a 3-vector) dominated a substep.
"""
from __future__ import annotations

import math

import numpy as np

Vec = tuple
Quat = tuple


def cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def axpy(alpha, x: Vec, y: Vec) -> Vec:
    """y + alpha x."""
    return tuple(yi + alpha * xi for xi, yi in zip(x, y))


def quat_mul(a: Quat, b: Quat) -> Quat:
    """Hamilton product a * b."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + bw * ax + ay * bz - az * by,
            aw * by + bw * ay + az * bx - ax * bz,
            aw * bz + bw * az + ax * by - ay * bx,
            aw * bw - ax * bx - ay * by - az * bz)


def _half_angle_terms(angle):
    """(sin(angle/2)/angle, cos(angle/2)), exact at angle = 0."""
    if isinstance(angle, float):
        if angle < 1e-6:
            return 0.5 - angle * angle / 48.0, math.cos(0.5 * angle)
        return math.sin(0.5 * angle) / angle, math.cos(0.5 * angle)
    return 0.5 * np.sinc(angle / (2.0 * np.pi)), np.cos(0.5 * angle)


def quat_exp(theta: Vec) -> Quat:
    """Quaternion of the rotation vector theta [rad]."""
    sq = theta[0] * theta[0] + theta[1] * theta[1] + theta[2] * theta[2]
    angle = math.sqrt(sq) if isinstance(sq, float) else np.sqrt(sq)
    s, c = _half_angle_terms(angle)
    return (s * theta[0], s * theta[1], s * theta[2], c)


def quat_rotate(q: Quat, v: Vec) -> Vec:
    """Rotate v by the unit quaternion q."""
    u, w = q[:3], q[3]
    t = cross(u, v)
    t = (2.0 * t[0], 2.0 * t[1], 2.0 * t[2])
    c = cross(u, t)
    return (v[0] + w * t[0] + c[0], v[1] + w * t[1] + c[1], v[2] + w * t[2] + c[2])


def dexp_inv_body(theta: Vec, omega: Vec) -> Vec:
    """Rate of the rotation vector theta of R = R0 exp(theta) for body angular velocity omega.

    theta_dot = J_r(theta)^-1 omega = omega + theta x omega / 2 + theta x (theta x omega) / 12 + O(|theta|^3),
    the truncation a Runge-Kutta-Munthe-Kaas method of order 4 needs.
    """
    c = cross(theta, omega)
    cc = cross(theta, c)
    return tuple(o + 0.5 * ci + cci / 12.0 for o, ci, cci in zip(omega, c, cc))


def quat_rotate_array(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Array form of :func:`quat_rotate`: q (..., 4) xyzw, v (..., 3). One quaternion and one vector are rotated on
    Python floats: the same IEEE arithmetic as on numpy's scalars, at a fifth of the cost."""
    if q.ndim == 1 and v.ndim == 1:
        return np.array(quat_rotate(tuple(q.tolist()), tuple(v.tolist())))
    return np.stack(quat_rotate(tuple(np.moveaxis(q, -1, 0)), tuple(np.moveaxis(v, -1, 0))), axis=-1)
