"""DK-FOSMC (eq. 31): fractional-order sliding-mode control on the lifted model's one-step prediction.

u(k) = (CB)^+ [ e(k) + xi D^(alpha-1)[e(k)]^lambda - (I - K)(e(k) + xi D^(alpha-1)[e(k-1)]^lambda) ]

It asks for s(k+1) = (I - K) s(k) with s(k+1) ~ e(k) - CB u + xi D^(alpha-1)[e(k)]^lambda. (CB)^+ is the
least-squares inverse of the 12x6 CB; its position rows are about dT/2 times its rate rows, which is why
K's position block (200) is large. D^(alpha-1)[e(k)] sums the errors up to and including e(k),
D^(alpha-1)[e(k-1)] the same sum one step back (``TFOTerms.current`` / ``delayed``). A model with a
state-dependent input matrix gives B at the current state.
"""
from __future__ import annotations

import numpy as np

from ffsr.config import FractionalSettings, SlidingSettings
from ffsr.control.gl import TFOTerms
from ffsr.control.joint_reference import LearnedJacobianReference
from ffsr.interfaces import LiftedModel, Measurement, ReferenceSample


class DKFOSMC:
    def __init__(self, reference: LearnedJacobianReference, model: LiftedModel, fractional: FractionalSettings,
                 sliding: SlidingSettings, dt: float):
        self.reference, self.model = reference, model
        self.CB_pinv = np.linalg.pinv(model.C @ model.B)
        self.I_minus_K = 1.0 - sliding.K
        self.tfo = TFOTerms(fractional, dt)

    def reset(self, measurement: Measurement, reference: ReferenceSample) -> None:
        self.tfo.reset()

    def gain(self, x: np.ndarray) -> np.ndarray:
        """(CB)^+ at the measured state (a constant for a constant input matrix)."""
        if not self.model.state_dependent_input:
            return self.CB_pinv
        return np.linalg.pinv(self.model.C @ self.model.input_matrix(self.model.lift(x)))

    def step(self, measurement: Measurement, reference: ReferenceSample) -> np.ndarray:
        x = measurement.x
        e = self.reference.desired(measurement, reference.p) - x
        self.tfo.push(e)
        bracket = e + self.tfo.current() - self.I_minus_K * (e + self.tfo.delayed())
        return self.gain(x) @ bracket
