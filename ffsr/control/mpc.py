"""What TFO-MPC and DK-MPC share: the reference layer, the lift, the condensed QP, the fallback.

Each step: z(k) = lift(x) from the measured x, x_d(k) from the reference layer, e(k) = x_d - C z(k)
(= x_d - x, C picks x), the per-step targets r_i = x_d + c_i of the predicted x_i (i = 1 .. Np), one QP.
x_d is held over the horizon: eq. 23 gives it at step k only. DK-MPC has c_i = 0 (eq. 30); TFO-MPC
has c_i = xi D^(alpha-1)[e(k+i-1)]^lambda, so that ||r_i - x_i|| = ||s(k+i|k)|| (eq. 25).

A model whose input matrix depends on the state (``state_dependent_input``) has B frozen at z(k) over the
horizon: the condensed maps and H are rebuilt from B(z(k)) each step, still one QP per step.

With ``controller.adapt=rls`` the model's [A B] is learned online from the measured transitions
(``ffsr.learn.adaptive.RLSModel``, docs/adaptation.md); every ``adapt_every`` updates a candidate that passes the
stability check replaces the QP's model (maps and H rebuilt). ``adapt=none`` (the paper) never touches them.

A QP that fails or hits its iteration limit falls back to the previous plan shifted by one step; it is
counted in ``qp_failures`` and never stops the run. Non-finite QP data (a NaN from a network or the
fractional term) is a :class:`NumericalFault`: it stops the episode. The data of the last QP (z_0, the
targets, f and the result) stay in ``last`` for whoever wants them (the control benchmark re-solves them).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffsr.config import AdaptSettings, MPCSettings
from ffsr.control import compiled_qp
from ffsr.control.joint_reference import LearnedJacobianReference
from ffsr.control.qp import CondensedMPC, QPResult, make_backend
from ffsr.interfaces import LiftedModel, Measurement, NumericalFault, ReferenceSample
from ffsr.learn.adaptive import RLSModel

NONFINITE_INPUT = "non-finite input matrix from the model"
NONFINITE_QP = "non-finite QP data (the lift, the reference layer or the fractional term)"


@dataclass(frozen=True)
class QPRecord:
    """One step's QP: lifted state z_0 (d,), targets r ((12,) held or (Np, 12) per step), linear term f and
    the solver's result."""

    z0: np.ndarray
    r: np.ndarray
    f: np.ndarray
    result: QPResult


class KoopmanMPC:
    """Lifted-linear MPC on a :class:`ffsr.interfaces.LiftedModel` (lift, physical A, B, C); one robot."""

    def __init__(self, reference: LearnedJacobianReference, model: LiftedModel, s: MPCSettings, dt: float,
                 u_max: float, adapt: AdaptSettings | None = None, backend: str = "numpy"):
        self.reference, self.model, self.s = reference, model, s
        self.varying_input = bool(model.state_dependent_input)
        self.adapt = adapt if adapt is not None and adapt.model else None
        self.u_max = u_max
        self.mpc = CondensedMPC(model.A, model.B, model.C, s.horizon, s.Qz, s.terminal_scale * s.Qz, s.R, u_max)
        self.qp = make_backend(s.qp_solver, self.mpc, s, varying_hessian=self.varying_input or bool(self.adapt))
        self.layout = self.mpc.layout
        self.solves_in_kernel = False
        self.compiled = self.compile() if backend == "numba" else None
        self.reset(None, None)

    def compile(self):
        """The compiled step's table (``ffsr.control.compiled``), or None where this configuration has none: a
        reference layer that is not the DEN's, online adaptation of a B(z) model. B(z)'s input network is compiled too
        (its tanh by numpy's own loop), and the maps it feeds. With online adaptation the learners stay numpy's,
        between the kernels: the lift, then the learner (``learn``), then Psi and its correction, then the rest."""
        from ffsr.control.backends import compiled

        kernels = compiled()
        adapts_bz = self.adapt is not None and self.varying_input
        if adapts_bz or not kernels.compilable_reference(self.reference, corrected=True):
            return None
        t = kernels.Table()
        t.reference(self.reference)
        t.den(self.reference.model)
        t.lifts = t.lift(self.model)
        t.set(kernels.T_LIFTED, t.lifts)
        d = self.model.d
        self._zr, self._f, self._C = np.zeros(d + 12), np.zeros(self.layout.size), np.ascontiguousarray(self.model.C, float)
        for slot, a in ((kernels.T_ZR, self._zr), (kernels.T_F, self._f), (kernels.T_C, self._C)):
            t.set(slot, a)
        self.lift_kernel, self.psi_kernel = kernels.lift, kernels.psi
        if self.varying_input:           # z first, then B(z) and the QP's H, then f (the numpy step's order)
            self._H = t.input_maps(self.mpc)
            self._B = t.input_network(self.model)      # None: B(z) from the model's numpy code
            t.set(kernels.T_LIFTED, 0)
            self.maps_kernel = kernels.input_maps
        elif self.adapt is not None:     # z first (the learner takes it), then the rest; M refreshed by ``publish``
            self._M = np.array(self.mpc.M, order="C")
            t.set(kernels.T_M, self._M)
            t.set(kernels.T_LIFTED, 0)
        else:
            t.set(kernels.T_M, self.mpc.M)
        if self.reference.correction is not None:     # J = Psi + Delta, made between the kernels
            t.set(kernels.T_JAC_GIVEN, 1)
            self._jac = t.work[kernels.W_JAC:kernels.W_JAC + 18]
        t.set(kernels.T_D, d)
        t.set(kernels.T_NF, self.layout.size)
        self.kernel = kernels.mpc_linear_term
        self.solves_in_kernel = self.s.qp_solver == "daqp" and compiled_qp.available()
        if self.solves_in_kernel:        # daqp called from the kernel: f, the solve and the plan in one call
            self.qp = compiled_qp.KernelDAQP(self.mpc.H, self.mpc.lb, self.mpc.ub, iter_limit=self.s.qp_max_iter)
            self._f = self.qp.f
            self._plan = np.zeros(self.layout.size)
            t.daqp(self.qp, self._plan)
            if self.varying_input:
                self.qp.point_hessian(self._H)
            self.kernel = kernels.mpc_step_input if self.varying_input else kernels.mpc_step
        return t

    # -- state ----------------------------------------------------------------------------------
    def reset(self, measurement: Measurement | None, reference: ReferenceSample | None) -> None:
        self.plan = np.zeros(self.layout.size)     # the last applied plan U
        if self.compiled is not None and self.solves_in_kernel:
            self._plan[:] = 0.0
            self.plan = self._plan                 # the kernel's: it updates the plan in place
        self.qp_failures = 0
        self.last: QPRecord | None = None
        self.reference.reset()
        if self.adapt is not None:                  # every episode starts from the trained model
            self.learner = RLSModel(self.model.A, self.model.B, self.adapt, self.u_max)
            self.B_const = self.model.B
            self._previous = None                  # (z_k, u_k, G(z_k) u_k) of the last step
            if self.mpc.A is not self.model.A:
                self.publish(self.model.A, self.model.B)

    # -- the targets r_i; DK-MPC: x_d itself --------------------------------------------------
    def targets(self, x_d: np.ndarray, e: np.ndarray, z0: np.ndarray) -> np.ndarray:
        """(12,) target held over the horizon, or (Np, 12) per step."""
        return x_d

    def solve(self, z0: np.ndarray, r: np.ndarray) -> np.ndarray:
        f = self.mpc.linear_term(z0, r) if r.ndim == 1 else self.mpc.linear_term_stack(z0, r)
        if not np.isfinite(f.sum()):      # one reduction: a NaN or an Inf anywhere reaches the sum
            raise NumericalFault(NONFINITE_QP)
        res = self.qp.solve(f)
        self.last = QPRecord(z0, r, f, res)
        if res.ok:
            return res.U
        self.qp_failures += 1
        return self.layout.shifted(self.plan)

    def refine(self, z0: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """A further pass on the plan once targets depend on it; none here."""
        return self.plan

    def freeze_input(self, z0: np.ndarray) -> np.ndarray:
        """B(z(k)) for the whole horizon: the condensed maps and the QP's H rebuilt at this state. With
        adaptation, the adapted constant part replaces the trained one. Returns B(z(k))."""
        B = self.model.input_matrix(z0)
        if not np.all(np.isfinite(B)):
            raise NumericalFault(NONFINITE_INPUT)
        if self.adapt is not None:
            B = B - self.model.B + self.B_const
        self.mpc.set_input(B)
        self.qp.update_hessian(self.mpc.H)
        return B

    # -- online self-learning ------------------------------------------------------------------
    def publish(self, A: np.ndarray, B: np.ndarray) -> None:
        """The QP's model becomes (A, B): every map and H rebuilt."""
        self.B_const = B
        self.mpc.set_model(A, B)
        self.qp.update_hessian(self.mpc.H)
        if self.compiled is not None:
            self._M[...] = self.mpc.M

    def learn(self, z0: np.ndarray) -> None:
        """The transition from the last step to z0 updates the learner; a due, stable candidate is published."""
        if self._previous is not None:
            z, u, Gu = self._previous
            self.learner.observe(z, u, z0 - Gu)
            candidate = self.learner.candidate()
            if candidate is not None:
                self.publish(*candidate)

    def step(self, measurement: Measurement, reference: ReferenceSample) -> np.ndarray:
        if self.compiled is not None:
            return self.compiled_step(measurement, reference)
        z0 = self.model.lift(measurement.x)
        if self.adapt is not None:
            self.learn(z0)
        if self.varying_input:
            B = self.freeze_input(z0)
        x_d = self.reference.desired(measurement, reference.p)
        e = x_d - self.model.C @ z0
        self.plan = self.solve(z0, self.targets(x_d, e, z0))
        self.plan = self.refine(z0, x_d)
        u = self.layout.first(self.plan)
        if self.adapt is not None:
            self.remember(z0, u, B if self.varying_input else None)
        return u

    def remember(self, z0: np.ndarray, u: np.ndarray, B: np.ndarray | None = None) -> None:
        """The start of this step's transition, for the learner at the next step: (z_k, u_k, G(z_k) u_k), G = B(z_k)
        - B the state-dependent part of the input matrix (B(z_k) given for such a model)."""
        Gu = (B - self.B_const) @ u if B is not None else 0.0
        self._previous = (z0, u.copy(), Gu)

    def compiled_step(self, m: Measurement, reference: ReferenceSample) -> np.ndarray:
        """:meth:`step` with the compiled kernels (``ffsr.control.compiled``), the learners of online adaptation
        between them in the numpy step's order: the same torques, bit for bit."""
        t = self.compiled
        if not t.lifts:
            self._zr[:self.model.d] = self.model.lift(m.x)
        elif self.varying_input or self.adapt is not None:
            self.lift_kernel(t.slots, m.theta, m.dtheta)
        if self.adapt is not None:
            z0 = self._zr[:self.model.d].copy()
            self.learn(z0)
        if self.reference.correction is not None:
            psi = np.empty((3, 6))
            self.psi_kernel(t.slots, m.base_quat, m.theta, psi.reshape(18))
            self._jac[:] = self.reference.corrected(m, psi).reshape(18)
        u = self.compiled_plan(m, reference)
        if self.adapt is not None:
            self.remember(z0, u)
        return u

    def compiled_plan(self, m: Measurement, reference: ReferenceSample) -> np.ndarray:
        """The kernel's part of :meth:`compiled_step`, from the lifted z (or the lift) to the torque."""
        t = self.compiled
        if self.solves_in_kernel:
            if self.varying_input:
                status = self.kernel(t.slots, self.input_matrix(), m.theta, m.dtheta, m.base_quat, m.ee, reference.p)
            else:
                status = self.kernel(t.slots, m.theta, m.dtheta, m.base_quat, m.ee, reference.p)
            if status < 1:
                self.fault_or_failure(status)
            return self._plan[:6].copy()
        if self.varying_input:
            if not self.maps_kernel(t.slots, self.input_matrix()):
                raise NumericalFault(NONFINITE_INPUT)
            self.qp.update_hessian(self._H)
        if not self.kernel(t.slots, m.theta, m.dtheta, m.base_quat, m.ee, reference.p):
            raise NumericalFault(NONFINITE_QP)
        res = self.qp.solve(self._f)
        if res.ok:
            self.plan = res.U
        else:
            self.qp_failures += 1
            self.plan = self.layout.shifted(self.plan)
        return self.layout.first(self.plan)

    def input_matrix(self) -> np.ndarray:
        """What the compiled step hands its maps kernel: the buffer it writes B(z) into itself, or B(z) of the z buffer
        from the model's numpy code."""
        return self._B if self._B is not None else self.model.input_matrix(self._zr[:self.model.d])

    def fault_or_failure(self, status: int) -> None:
        """A kernel step's status below 1 (``ffsr.control.compiled.mpc_step``): a QP failure is counted (the kernel
        shifted the plan), non-finite data is the numpy step's NumericalFault."""
        if status == 0:
            self.qp_failures += 1
        elif status == -2:
            raise NumericalFault(NONFINITE_INPUT)
        else:
            raise NumericalFault(NONFINITE_QP)
