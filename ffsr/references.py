"""References: what one robot tracks (``ffsr.interfaces.Reference``).

RandomRates is the excitation of paper section 4: desired joint rates drawn uniformly, re-drawn every
``redraw_interval`` and blended from the previous draw with a half-cosine over that interval, so they
are C^1 and the velocity loop needs no torque spikes. Workspace guard: at each re-draw, a joint whose
angle would end the next interval outside ``centre +- theta_range`` gets its new rate pointed back
toward the centre.
"""
from __future__ import annotations

import numpy as np

from ffsr.config import ExcitationSettings
from ffsr.interfaces import Measurement, ReferenceSample


class RandomRates:
    """Joint-rate reference of one robot, drawing from ``rng``.

    centre (6,) [rad]: the middle of the workspace box; dt [s]: the control period (one sample per step).
    """

    def __init__(self, settings: ExcitationSettings, centre: np.ndarray, dt: float, rng: np.random.Generator):
        self.s, self.centre, self.rng = settings, np.asarray(centre, float), rng
        self.dt = dt
        self.n_redraw = max(1, int(round(settings.redraw_interval / dt)))
        self.reset(None)

    def reset(self, measurement: Measurement | None) -> None:
        self.k = 0
        self.v_prev = np.zeros(6)
        self.v_next = np.zeros(6)

    def _draw(self) -> np.ndarray:
        return self.rng.uniform(-self.s.dtheta_max, self.s.dtheta_max)

    def sample(self, measurement: Measurement) -> ReferenceSample:
        k, n = self.k, self.n_redraw
        if k % n == 0:
            theta = measurement.theta
            self.v_prev = self.v_next
            v_next = self._draw()
            end = theta + n * self.dt * 0.5 * (self.v_prev + v_next)
            out = np.abs(end - self.centre) > self.s.theta_range
            inward = -np.sign(theta - self.centre)
            self.v_next = np.where(out, inward * np.abs(v_next), v_next)
        s = (k % n) / n
        self.k += 1
        v_d = self.v_prev + (self.v_next - self.v_prev) * 0.5 * (1.0 - np.cos(np.pi * s))
        return ReferenceSample(dtheta=v_d)


class EEPath:
    """p_ref(t) = target + axis_a cos(omega t) + axis_b sin(omega t) [m], world frame: a fixed point
    (axis_a = axis_b = 0, case 1) or the moving point of eq. 35 (case 2)."""

    def __init__(self, target: np.ndarray, axis_a: np.ndarray, axis_b: np.ndarray, omega: float):
        self.target, self.a, self.b, self.omega = (np.asarray(target, float), np.asarray(axis_a, float),
                                                   np.asarray(axis_b, float), float(omega))
        self._rows = tuple(zip(self.target.tolist(), self.a.tolist(), self.b.tolist()))

    @classmethod
    def from_case(cls, case) -> "EEPath":
        if case.reference == "fixed":
            return cls(case.target, np.zeros(3), np.zeros(3), 0.0)
        return cls(case.target, case.axis_a, case.axis_b, case.omega)

    def at(self, t: np.ndarray | float) -> np.ndarray:
        """p_ref at time(s) t [s]: (3,) or (T, 3). One time is summed on Python floats (numpy's cosine and sine):
        the same IEEE operations in the same order as on the arrays, at a fraction of their calls' cost."""
        if np.ndim(t) == 0:
            w = self.omega * float(t)
            c, s = float(np.cos(w)), float(np.sin(w))
            return np.array([p + a * c + b * s for p, a, b in self._rows])
        w = self.omega * np.asarray(t, float)[..., None]
        return self.target + self.a * np.cos(w) + self.b * np.sin(w)

    def reset(self, measurement: Measurement) -> None:
        pass

    def sample(self, measurement: Measurement) -> ReferenceSample:
        return ReferenceSample(p=self.at(measurement.t))


class HoldAfter:
    """``path`` until ``time`` [s]; from the first step at or after it, hold the EE position measured there (the
    grasp point of the capture scenario: stop the payload where it was caught)."""

    def __init__(self, path: EEPath, time: float):
        self.path, self.time = path, float(time)
        self.held: np.ndarray | None = None

    def reset(self, measurement: Measurement) -> None:
        self.held = None
        self.path.reset(measurement)

    def sample(self, measurement: Measurement) -> ReferenceSample:
        if self.held is None and measurement.t >= self.time - 1e-9:
            self.held = np.array(measurement.ee, float)
        return ReferenceSample(p=self.held) if self.held is not None else self.path.sample(measurement)
