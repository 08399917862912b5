"""The plant's integrator with its arithmetic compiled (numba): :func:`ffsr.sim.rkmk4_step_numpy`, operation by
operation and in its order, so the states are the numpy step's bit for bit (tests/test_sim.py).

The numpy step spends most of a substep's glue on some sixty numpy calls on (B,) columns. Here three calls per RK
stage do the same: its rates (the base's world-frame velocity, the rotation vector's rate), the next stage's rotation
increment, and the next stage's state (``combine`` makes the RK4 weights once per step). What numpy computes with
its own SIMD code stays numpy's: for a batch, the sine and cosine of the rotation's half angle (``np.sinc``'s sine,
``np.cos``) are numpy calls between ``rotation`` and ``stage``; a single robot, which
the numpy step integrates on Python floats with ``math.sin`` and ``math.cos`` (libm), takes libm's from the kernel.

Arrays: q (B, 13), v (B, 12) in pinocchio's convention; per-stage rates dp (B, 3) (world), drot (B, 3) (the rotation
vector's rate); theta (B, 3) the rotation vector of the next stage's increment; y, half (B,) its sinc argument and
half angle.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

EPS = float(np.finfo(float).eps)    # np.sinc's stand-in for a zero argument
TWO_PI, PI = 2.0 * np.pi, float(np.pi)


@njit(cache=True, nogil=True, inline="always")
def _rotate(q, b, v, col, out, row):
    """out[row, :3] = quat_rotate(q[b, 3:7], v[b, col:col + 3]), ``lie.quat_rotate``'s operations in its order."""
    ux, uy, uz, w = q[b, 3], q[b, 4], q[b, 5], q[b, 6]
    vx, vy, vz = v[b, col], v[b, col + 1], v[b, col + 2]
    tx, ty, tz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    tx, ty, tz = 2.0 * tx, 2.0 * ty, 2.0 * tz
    cx, cy, cz = uy * tz - uz * ty, uz * tx - ux * tz, ux * ty - uy * tx
    out[row, 0], out[row, 1], out[row, 2] = vx + w * tx + cx, vy + w * ty + cy, vz + w * tz + cz


@njit(cache=True, nogil=True)
def rates(q, v, rot, dp, drot):
    """``ffsr.sim._rates`` without the dynamics: dp = quat_rotate(quat, v_lin), drot = dexp_inv_body(rot, omega)."""
    for b in range(q.shape[0]):
        _rotate(q, b, v, 0, dp, b)
        rx, ry, rz = rot[b, 0], rot[b, 1], rot[b, 2]
        ox, oy, oz = v[b, 3], v[b, 4], v[b, 5]
        cx, cy, cz = ry * oz - rz * oy, rz * ox - rx * oz, rx * oy - ry * ox
        ccx, ccy, ccz = ry * cz - rz * cy, rz * cx - rx * cz, rx * cy - ry * cx
        drot[b, 0] = ox + 0.5 * cx + ccx / 12.0
        drot[b, 1] = oy + 0.5 * cy + ccy / 12.0
        drot[b, 2] = oz + 0.5 * cz + ccz / 12.0


@njit(cache=True, nogil=True)
def twist_world(q, v, lin, ang):
    """``State.base_twist_world``: the base twist v[:, :6] (base frame) rotated into the world frame by each robot's
    quaternion."""
    for b in range(q.shape[0]):
        _rotate(q, b, v, 0, lin, b)
        _rotate(q, b, v, 3, ang, b)


@njit(cache=True, nogil=True)
def rotation(c, drot, theta, y, half):
    """theta = c drot (the next stage's rotation increment), its sinc argument y = pi (angle / 2 pi) (EPS for 0)
    and half angle, as ``quat_exp`` and ``np.sinc`` compute them."""
    for b in range(drot.shape[0]):
        t0, t1, t2 = c * drot[b, 0], c * drot[b, 1], c * drot[b, 2]
        theta[b, 0], theta[b, 1], theta[b, 2] = t0, t1, t2
        angle = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
        x = PI * (angle / TWO_PI)
        y[b] = x if x != 0.0 else EPS
        half[b] = 0.5 * angle


@njit(cache=True, nogil=True)
def combine(dp, drot, v1, v2, v3, v4, a1, a2, a3, a4, dp_out, drot_out, dj_out, dv_out):
    """The RK4 weights (k1 + 2 k2 + 2 k3 + k4) / 6 of every rate; dp, drot (4, B, 3) stage by stage."""
    for b in range(dp.shape[1]):
        for j in range(3):
            dp_out[b, j] = (dp[0, b, j] + 2.0 * dp[1, b, j] + 2.0 * dp[2, b, j] + dp[3, b, j]) / 6.0
            drot_out[b, j] = (drot[0, b, j] + 2.0 * drot[1, b, j] + 2.0 * drot[2, b, j] + drot[3, b, j]) / 6.0
        for j in range(6):
            dj_out[b, j] = (v1[b, 6 + j] + 2.0 * v2[b, 6 + j] + 2.0 * v3[b, 6 + j] + v4[b, 6 + j]) / 6.0
        for j in range(12):
            dv_out[b, j] = (a1[b, j] + 2.0 * a2[b, j] + 2.0 * a3[b, j] + a4[b, j]) / 6.0


@njit(cache=True, nogil=True)
def stage(q0, v0, c, dp, theta, sin_y, y, cos_half, dj, dj_col, dv, single, q, v):
    """``ffsr.sim._stage``: q = [p0 + c dp, quat0 * quat_exp(theta), joints0 + c dj], v = v0 + c dv. The joint rates
    are dj[:, dj_col:dj_col + 6] (a stage's v, or the combined rates at column 0). A batch takes the half-angle
    terms from numpy's sin_y and cos_half; a single robot (``single``) computes them as ``lie._half_angle_terms``
    does on floats."""
    for b in range(q0.shape[0]):
        t0, t1, t2 = theta[b, 0], theta[b, 1], theta[b, 2]
        if single:
            angle = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
            if angle < 1e-6:
                s, cw = 0.5 - angle * angle / 48.0, math.cos(0.5 * angle)
            else:
                s, cw = math.sin(0.5 * angle) / angle, math.cos(0.5 * angle)
        else:
            s, cw = 0.5 * (sin_y[b] / y[b]), cos_half[b]
        bx, by, bz, bw = s * t0, s * t1, s * t2, cw
        ax, ay, az, aw = q0[b, 3], q0[b, 4], q0[b, 5], q0[b, 6]
        q[b, 0], q[b, 1], q[b, 2] = q0[b, 0] + c * dp[b, 0], q0[b, 1] + c * dp[b, 1], q0[b, 2] + c * dp[b, 2]
        q[b, 3] = aw * bx + bw * ax + ay * bz - az * by
        q[b, 4] = aw * by + bw * ay + az * bx - ax * bz
        q[b, 5] = aw * bz + bw * az + ax * by - ay * bx
        q[b, 6] = aw * bw - ax * bx - ay * by - az * bz
        for j in range(6):
            q[b, 7 + j] = q0[b, 7 + j] + c * dj[b, dj_col + j]
        for j in range(12):
            v[b, j] = v0[b, j] + c * dv[b, j]


class Work:
    """The buffers of one batch's RK4 step, allocated once with the plant's scratch data."""

    def __init__(self, batch: int):
        self.q, self.v = np.zeros((3, batch, 13)), np.zeros((3, batch, 12))      # stages 2-4
        self.rot = np.zeros((4, batch, 3))          # each stage's rotation increment (stage 1: none)
        self.dp, self.drot = np.zeros((4, batch, 3)), np.zeros((4, batch, 3))
        self.y, self.half, self.sin_y, self.cos_half = (np.zeros(batch) for _ in range(4))
        self.dp_c, self.drot_c, self.theta_c = np.zeros((batch, 3)), np.zeros((batch, 3)), np.zeros((batch, 3))
        self.dj_c, self.dv_c = np.zeros((batch, 6)), np.zeros((batch, 12))


def warm() -> None:
    """The kernels compiled, or loaded from numba's cache, for the types a step passes (a process pays this once)."""
    from numba import types

    v1, v2, v3, f = types.float64[::1], types.float64[:, ::1], types.float64[:, :, ::1], types.float64
    rates.compile((v2, v2, v2, v2, v2))
    twist_world.compile((v2, v2, v2, v2))
    rotation.compile((f, v2, v2, v1, v1))
    combine.compile((v3, v3, *(v2,) * 8, v2, v2, v2, v2))
    stage.compile((v2, v2, f, v2, v2, v1, v1, v1, v2, types.int64, v2, types.boolean, v2, v2))
