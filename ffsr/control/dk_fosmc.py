"""DK-FOSMC (eq. 31): fractional-order sliding-mode control on the DKN's one-step model.

u(k) = (CB)^+ [ e(k) + xi D^(alpha-1)[e(k)]^lambda - (I - K)(e(k) + xi D^(alpha-1)[e(k-1)]^lambda) ]

It asks for s(k+1) = (I - K) s(k) with s(k+1) ~ e(k) - CB u + xi D^(alpha-1)[e(k)]^lambda. (CB)^+ is the
least-squares inverse of the 12x6 CB; its position rows are about dT/2 times its rate rows, which is why
K's position block (200) is large. D^(alpha-1)[e(k)] sums the errors up to and including e(k),
D^(alpha-1)[e(k-1)] the same sum one step back (``TFOTerms.current`` / ``delayed``).
"""
from __future__ import annotations

import numpy as np

from ffsr.config import ControllerSettings
from ffsr.control.gl import TFOTerms
from ffsr.control.joint_reference import DENReference
from ffsr.episode import Measurement, ReferenceSample


class DKFOSMC:
    def __init__(self, reference: DENReference, dkn, s: ControllerSettings, dt: float):
        self.reference, self.dkn = reference, dkn
        self.CB_pinv = np.linalg.pinv(dkn.C @ dkn.B)
        self.I_minus_K = 1.0 - s.K
        self.tfo = TFOTerms(s.xi, s.alpha, s.lam, s.gl_memory, dt)

    def reset(self, measurement: Measurement, reference: ReferenceSample) -> None:
        self.tfo.reset()

    def step(self, measurement: Measurement, reference: ReferenceSample) -> np.ndarray:
        x = measurement.x[0]
        e = self.reference.desired(measurement, np.atleast_2d(reference.p)[0]) - x
        self.tfo.push(e)
        bracket = e + self.tfo.current() - self.I_minus_K * (e + self.tfo.delayed())
        return (self.CB_pinv @ bracket)[None, :]
