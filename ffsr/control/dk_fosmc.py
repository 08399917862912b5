"""DK-FOSMC (eq. 31): fractional-order sliding-mode control on the lifted model's one-step prediction.

u(k) = (CB)^+ [ e(k) + xi D^(alpha-1)[e(k)]^lambda - (I - K)(e(k) + xi D^(alpha-1)[e(k-1)]^lambda) ]

``dk_form=literal`` (default) applies eq. 31 as printed; ``dk_form=discrete`` reads the bracket as a continuous-time
rate of x held over one period, u = (CB)^+ dT [bracket], the reading Exp-CTFOSMC's ``exp_form=discrete`` gives eq. 32
(docs/control.md derives the poles of both readings of both laws).

It asks for s(k+1) = (I - K) s(k) with s(k+1) ~ e(k) - CB u + xi D^(alpha-1)[e(k)]^lambda. (CB)^+ is the
least-squares inverse of the 12x6 CB; its position rows are about dT/2 times its rate rows, which is why
K's position block (200) is large. D^(alpha-1)[e(k)] sums the errors up to and including e(k),
D^(alpha-1)[e(k-1)] the same sum one step back (``TFOTerms.current`` / ``delayed``). A model with a
state-dependent input matrix gives B at the current state.
"""
from __future__ import annotations

from typing import Literal

import numpy as np

from ffsr.config import ControllerGroup, FractionalSettings, SlidingSettings
from ffsr.control.gl import TFOTerms
from ffsr.control.joint_reference import LearnedJacobianReference
from ffsr.interfaces import LiftedModel, Measurement, ReferenceSample
from ffsr.schema import param


class DKFOSMCSettings(ControllerGroup):
    """DK-FOSMC's own (eq. 31)."""

    dk_form: Literal["literal", "discrete"] = param(doc="eq. 31 read literally, or its bracket as a continuous-time "
                                                        "rate of x held over one period (times dT)")


def bracket_scale(dt: float, form: str) -> float:
    """The factor of eq. 31's bracket: 1 read literally, dT read as a continuous-time rate."""
    return dt if form == "discrete" else 1.0


class DKFOSMC:
    def __init__(self, reference: LearnedJacobianReference, model: LiftedModel, fractional: FractionalSettings,
                 sliding: SlidingSettings, own: DKFOSMCSettings, dt: float, backend: str = "numpy"):
        self.reference, self.model = reference, model
        self.scale = bracket_scale(dt, own.dk_form)
        self.CB_pinv = self.scale * np.linalg.pinv(model.C @ model.B)
        self.I_minus_K = 1.0 - sliding.K
        self.tfo = TFOTerms(fractional, dt)
        self.compiled = self.compile() if backend == "numba" else None

    def compile(self):
        """The compiled law's table (``ffsr.control.compiled.fosmc_torque``); None for a state-dependent input matrix
        (its gain is a pseudo-inverse per step) or a reference layer that is not the DEN's."""
        from ffsr.control.backends import compiled

        kernels = compiled()

        if self.model.state_dependent_input or not kernels.compilable_reference(self.reference):
            return None
        t = kernels.Table()
        t.reference(self.reference)
        t.den(self.reference.model)
        t.fractional(self.tfo)
        self._u = np.zeros(6)
        t.set(kernels.T_IMK, np.ascontiguousarray(self.I_minus_K, float))
        t.set(kernels.T_GAIN, np.ascontiguousarray(self.CB_pinv))
        self.kernel = kernels.fosmc_torque
        return t

    def reset(self, measurement: Measurement, reference: ReferenceSample) -> None:
        self.tfo.reset()
        if self.compiled is not None:
            self.compiled.ring(self.tfo)

    def gain(self, x: np.ndarray) -> np.ndarray:
        """(CB)^+ at the measured state (a constant for a constant input matrix), times the bracket's factor."""
        if not self.model.state_dependent_input:
            return self.CB_pinv
        return self.scale * np.linalg.pinv(self.model.C @ self.model.input_matrix(self.model.lift(x)))

    def step(self, measurement: Measurement, reference: ReferenceSample) -> np.ndarray:
        if self.compiled is not None:
            m = measurement
            self.kernel(self.compiled.slots, m.theta, m.dtheta, m.base_quat, m.ee, reference.p, self._u)
            self.compiled.sync(self.tfo)
            return self._u
        x = measurement.x
        e = self.reference.desired(measurement, reference.p) - x
        self.tfo.push(e)
        bracket = e + self.tfo.current() - self.I_minus_K * (e + self.tfo.delayed())
        return self.gain(x) @ bracket
