"""Exp-CTFOSMC (eqs. 32-33): a fractional-order sliding-mode acceleration law mapped to torque by
computed torque on the explicit *nominal* model.

    v(k) = G^+ [ K_v e(k) - [dT I; 0] theta_dot(k) + xi D[e(k)]^lambda - (I - K) xi D[e(k-1)]^lambda ]
    u    = H* v + c*,   H* = Hm - Hbm' Hb^-1 Hbm,   c* = cm - Hbm' Hb^-1 cb

with G = [0.5 dT^2 I; dT I], the one-step increment of x = [theta; theta_dot] under acceleration v.

``exp_form=literal`` applies eq. 32 as printed. G^+ ~ [0.5 I, I / dT] then divides the rate row by dT:
the rate loop's discrete pole is 1 - (K_v,rate + dT/2) / (1 + dT^2/4) ~ -19 at dT = 10 ms and the run
diverges. ``exp_form=discrete`` (default) keeps the structure and reads the bracket as a continuous-time
rate [unit/s] of x, held for one period: G v = dT [bracket], i.e. v = G_d^+ [bracket] with
G_d = G / dT = [0.5 dT I; I]. Its rate pole is 1 - dT (K_v,rate + dT/2) / (1 + dT^2/4) ~ 0.80
(docs/control.md derives both).
"""
from __future__ import annotations

from typing import Literal

import numpy as np
import pinocchio as pin

from ffsr.config import ControllerGroup, FractionalSettings, RobotParams, SlidingSettings
from ffsr.control.gl import TFOTerms
from ffsr.control.joint_reference import ExplicitJacobianReference, LearnedJacobianReference
from ffsr.interfaces import Measurement, ReferenceSample
from ffsr.lie import quat_rotate_array
from ffsr.robot import build_model, mass_matrix
from ffsr.schema import Array, array, param, search

N = 6
TO_BASE = np.array([-1.0, -1.0, -1.0, 1.0])     # a base-to-world quaternion (xyzw) times this: world to base


class ExpCTFOSMCSettings(ControllerGroup):
    """Exp-CTFOSMC's own (eqs. 32-33)."""

    Kv: Array = array(shape=(12,), ge=0, doc="diagonal of K_v (eq. 32)", tune=search(0.1, 10.0, log=True))
    exp_form: Literal["discrete", "literal"] = param(doc="eq. 32 with gains in continuous-time meaning, or read "
                                                         "literally")
    exp_reference: Literal["jacobian", "den"] = param(doc="its eq. 22: the explicit nominal J_g, or the learned "
                                                          "Jacobian model")


def acceleration_map(dt: float, form: str) -> np.ndarray:
    """The (6, 12) pseudo-inverse that maps the bracket of eq. 32 to v."""
    I = np.eye(N)
    G = np.vstack([0.5 * dt ** 2 * I, dt * I])
    return np.linalg.pinv(G if form == "literal" else G / dt)


def computed_torque_terms(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray, M: np.ndarray | None = None):
    """(H*, c*) of eq. 33 on ``model`` at configuration q (13,) and velocity v (12,), base twist in the
    base frame: the arm's joint-space inertia and bias under zero external wrench on the base. ``M``: the mass
    matrix at q, where the caller has it already."""
    M = mass_matrix(model, data, q) if M is None else M
    c = pin.nonLinearEffects(model, data, q, v)
    Hb, Hbm = M[:6, :6], M[:6, 6:]
    X = np.linalg.solve(Hb, np.column_stack([Hbm, c[:6]]))     # Hb^-1 [Hbm, cb]
    return M[6:, 6:] - Hbm.T @ X[:, :N], c[6:] - Hbm.T @ X[:, N]


class ExpCTFOSMC:
    def __init__(self, reference: LearnedJacobianReference, nominal: RobotParams, fractional: FractionalSettings,
                 sliding: SlidingSettings, own: ExpCTFOSMCSettings, dt: float, backend: str = "numpy"):
        self.reference, self.dt = reference, dt
        self.G_pinv = acceleration_map(dt, own.exp_form)
        self.drift = np.vstack([(dt if own.exp_form == "literal" else 1.0) * np.eye(N), np.zeros((N, N))])
        self.Kv, self.I_minus_K = own.Kv, 1.0 - sliding.K
        self.tfo = TFOTerms(fractional, dt)
        # the explicit reference layer has just computed the nominal mass matrix at this step's configuration
        self.shares_inertia = isinstance(reference, ExplicitJacobianReference) and reference.nominal is nominal
        self._model = reference.nominal_model if self.shares_inertia else build_model(nominal)
        self._data = self._model.createData()
        self.compiled = self.compile() if backend == "numba" else None

    def compile(self):
        """The compiled law's table (``ffsr.control.compiled.exp_torque``; pinocchio's crba, frame Jacobian and
        nonlinear effects stay calls from here), or None for a reference layer that is neither the explicit nominal
        one nor the DEN's."""
        from ffsr.control.backends import compiled

        kernels = compiled()
        learned = not self.shares_inertia
        if learned and not kernels.compilable_reference(self.reference):
            return None
        t = kernels.Table()
        t.reference(self.reference)
        if learned:
            t.den(self.reference.model)
        t.fractional(self.tfo)
        t.set(kernels.T_IMK, np.ascontiguousarray(self.I_minus_K, float))
        t.exp(np.asarray(self.Kv, float), self.drift, self.G_pinv, explicit=not learned)
        self._u, self._no_jacobian = np.zeros(N), np.zeros((6, 2 * N))
        self.kernel = kernels.exp_torque
        return t

    def reset(self, measurement: Measurement, reference: ReferenceSample) -> None:
        self.tfo.reset()
        if self.compiled is not None:
            self.compiled.ring(self.tfo)

    def base_frame_velocity(self, m: Measurement) -> np.ndarray:
        """v (12,) in pinocchio's convention: the base twist rotated into the base frame, then the joint rates."""
        quat_inv = m.base_quat * TO_BASE
        return np.concatenate([quat_rotate_array(quat_inv, m.base_velocity),
                               quat_rotate_array(quat_inv, m.base_omega), m.dtheta])

    def step(self, measurement: Measurement, reference: ReferenceSample) -> np.ndarray:
        m = measurement
        if self.compiled is not None:
            return self.compiled_step(m, reference)
        e = self.reference.desired(m, reference.p) - m.x
        self.tfo.push(e)
        bracket = self.Kv * e - self.drift @ m.dtheta + self.tfo.current() - self.I_minus_K * self.tfo.delayed()
        v_dot = self.G_pinv @ bracket
        q, M = (self.reference.configuration, self.reference.inertia) if self.shares_inertia else (m.q, None)
        H, c = computed_torque_terms(self._model, self._data, q, self.base_frame_velocity(m), M)
        return H @ v_dot + c

    def compiled_step(self, m: Measurement, reference: ReferenceSample) -> np.ndarray:
        """The numpy step's torque, bit for bit: the pinocchio calls here, the rest in one compiled call."""
        q = m.q
        if self.shares_inertia:
            M, J = self.reference.nominal_terms(q)
        else:
            M, J = mass_matrix(self._model, self._data, q), self._no_jacobian
        c = pin.nonLinearEffects(self._model, self._data, q, self.base_frame_velocity(m))
        status = self.kernel(self.compiled.slots, M, J, c, m.base_quat, m.theta, m.dtheta, m.ee, reference.p, self._u)
        self.compiled.sync(self.tfo)
        if status:
            raise np.linalg.LinAlgError("Singular matrix")
        return self._u
