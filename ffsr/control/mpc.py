"""What TFO-MPC and DK-MPC share: the reference layer, the lift, the condensed QP, the fallback.

Each step: z(k) = lift(x) from the measured x, x_d(k) from the reference layer, e(k) = x_d - C z(k)
(= x_d - x, C picks x), the per-step targets r_i = x_d + c_i of the predicted x_i (i = 1 .. Np), one QP.
x_d is held over the horizon: eq. 23 gives it at step k only. DK-MPC has c_i = 0 (eq. 30); TFO-MPC
has c_i = xi D^(alpha-1)[e(k+i-1)]^lambda, so that ||r_i - x_i|| = ||s(k+i|k)|| (eq. 25).

A model whose input matrix depends on the state (``state_dependent_input``) has B frozen at z(k) over the
horizon: the condensed maps and H are rebuilt from B(z(k)) each step, still one QP per step.

A QP that fails or hits its iteration limit falls back to the previous plan shifted by one step; it is
counted in ``qp_failures`` and never stops the run. Non-finite QP data (a NaN from a network or the
fractional term) is a :class:`NumericalFault`: it stops the episode. The data of the last QP (z_0, the
targets, f and the result) stay in ``last`` for whoever wants them (the control benchmark re-solves them).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffsr.config import MPCSettings
from ffsr.control.joint_reference import LearnedJacobianReference
from ffsr.control.qp import CondensedMPC, QPResult, make_backend
from ffsr.interfaces import LiftedModel, Measurement, NumericalFault, ReferenceSample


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
                 u_max: float):
        self.reference, self.model, self.s = reference, model, s
        self.varying_input = bool(model.state_dependent_input)
        self.mpc = CondensedMPC(model.A, model.B, model.C, s.horizon, s.Qz, s.terminal_scale * s.Qz, s.R, u_max)
        self.qp = make_backend(s.qp_solver, self.mpc, s, varying_hessian=self.varying_input)
        self.layout = self.mpc.layout
        self.reset(None, None)

    # -- state ----------------------------------------------------------------------------------
    def reset(self, measurement: Measurement | None, reference: ReferenceSample | None) -> None:
        self.plan = np.zeros(self.layout.size)     # the last applied plan U
        self.qp_failures = 0
        self.last: QPRecord | None = None

    # -- the targets r_i; DK-MPC: x_d itself --------------------------------------------------
    def targets(self, x_d: np.ndarray, e: np.ndarray, z0: np.ndarray) -> np.ndarray:
        """(12,) target held over the horizon, or (Np, 12) per step."""
        return x_d

    def solve(self, z0: np.ndarray, r: np.ndarray) -> np.ndarray:
        f = self.mpc.linear_term(z0, r) if r.ndim == 1 else self.mpc.linear_term_stack(z0, r)
        if not np.isfinite(f.sum()):      # one reduction: a NaN or an Inf anywhere reaches the sum
            raise NumericalFault("non-finite QP data (the lift, the reference layer or the fractional term)")
        res = self.qp.solve(f)
        self.last = QPRecord(z0, r, f, res)
        if res.ok:
            return res.U
        self.qp_failures += 1
        return self.layout.shifted(self.plan)

    def refine(self, z0: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """A further pass on the plan once targets depend on it; none here."""
        return self.plan

    def freeze_input(self, z0: np.ndarray) -> None:
        """B(z(k)) for the whole horizon: the condensed maps and the QP's H rebuilt at this state."""
        B = self.model.input_matrix(z0)
        if not np.all(np.isfinite(B)):
            raise NumericalFault("non-finite input matrix from the model")
        self.mpc.set_input(B)
        self.qp.update_hessian(self.mpc.H)

    def step(self, measurement: Measurement, reference: ReferenceSample) -> np.ndarray:
        z0 = self.model.lift(measurement.x)
        if self.varying_input:
            self.freeze_input(z0)
        x_d = self.reference.desired(measurement, reference.p)
        e = x_d - self.model.C @ z0
        self.plan = self.solve(z0, self.targets(x_d, e, z0))
        self.plan = self.refine(z0, x_d)
        return self.layout.first(self.plan)
