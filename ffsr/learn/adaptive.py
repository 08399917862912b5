"""Online self-learning of a lifted model in closed loop (docs/adaptation.md; the paper's future work).

Recursive least squares with a forgetting factor on the lifted model's [A B]: after each step the
measured transition (z_k, u_k, z_(k+1) = lift(x_(k+1))) updates

    Theta' = [A B]  (d, d + 6),   y_k = Theta r_k + e_k,   r_k = [z_k; u_k],   y_k = z_(k+1) - G(z_k) u_k,

where G(z) = B(z) - B is the state-dependent part of a model's input matrix (zero for the paper's DKN; for a
B(z) model the constant part B is adapted and G kept), 
with one information matrix R = P^-1 ((d + 6) x (d + 6)) shared by the d outputs (the same regressor for
every row), forgotten toward the prior (stabilised forgetting, :class:`RecursiveLeastSquares`). It starts at
the trained model (Theta_0, P_0 = covariance_init I), so that with no new information it stays there.

Guards against what makes recursive least squares fail in closed loop (each counted):
- **covariance wind-up**: with plain exponential forgetting P grows as P / lambda along the directions the
  motion does not excite (a robot holding still excites none), and a later burst of excitation then kicks
  Theta far. Stabilised forgetting forgets toward the prior instead: P stays below P_0 / (1 - lambda), and an
  unexcited direction of Theta relaxes to the trained model;
- **a wrong update**: a step whose data are not finite (``faults``), whose torque touched the box (the
  applied torque may differ from the commanded one; ``saturated``), or whose prediction error is an outlier
  (more than ``outlier_factor`` times the running RMS error, e.g. the impulse of a grasp; ``outliers``) is
  not used;
- **a model that loses stability**: a candidate is published only every ``adapt_every`` updates, after its A's
  spectral radius is checked against max(rho(A_0), 1) + ``spectral_margin``; a candidate that fails is
  rejected and Theta and R fall back to the last published ones (``rejected``).

The Jacobian side (:class:`JacobianCorrection`): the reference layer's Psi(Q, theta) is corrected the same way,
J = Psi + Delta, Delta (3, 6) learned from the measured EE motion, v_ee = (p_e(k) - p_e(k-1)) / dT against
Delta dtheta + Psi dtheta (dtheta the mean of the two steps' rates; with zero total momentum the EE velocity
of a free-floating arm is exactly J_g dtheta). A payload changes J_g by 7 / 27 / 56 % at 1 / 5 / 20 kg, and the
DEN cannot know it (docs/adaptation.md).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ffsr.config import AdaptSettings

N_U = 6


def spectral_radius(A: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(A))))


@dataclass
class AdaptationCounts:
    updates: int = 0
    saturated: int = 0
    faults: int = 0
    outliers: int = 0
    published: int = 0
    rejected: int = 0
    errors: list = field(default_factory=list, repr=False)    # (step, ||y - Theta r||) of every finite transition
    changes: list = field(default_factory=list, repr=False)   # (step, ||Theta - Theta_published||_F) per publish

    def as_dict(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if not isinstance(v, list)}


class RecursiveLeastSquares:
    """y = theta' r by recursive least squares with stabilised (regularised) forgetting (Kulhavy and Zarrop):
    the information matrix and vector forget toward the prior instead of toward nothing,

        R_k = lambda R_(k-1) + (1 - lambda) R_0 + r r',   b_k = lambda b_(k-1) + (1 - lambda) R_0 theta_0 + r y',
        theta_k = R_k^-1 b_k,   R_0 = I / covariance_init,

    so that along a direction the motion does not excite, theta relaxes to the trained model and the covariance
    P = R^-1 to P_0 (it can never exceed P_0 / (1 - lambda): no wind-up), while an excited direction follows the
    last ~1 / (1 - lambda) steps. ``theta`` is solved from (R, b) on ``refresh()`` only (the learners refresh
    when a candidate is due): predictions and the outlier test use the model last refreshed, and a step costs
    two rank-one updates instead of a (d + 6)-square solve. A transition is not
    used when it is not finite (``faults``), when the caller says so (``saturated``), or when its error exceeds
    ``outlier_factor`` x the running RMS (``outliers``)."""

    def __init__(self, theta0: np.ndarray, s: AdaptSettings, counts: AdaptationCounts):
        self.theta0 = np.array(theta0, float)              # (n_r, n_y)
        n = self.theta0.shape[0]
        self.R0 = np.eye(n) / s.covariance_init
        self.R, self.b = self.R0.copy(), self.R0 @ self.theta0
        self.theta = self.theta0.copy()
        self.lam, self.outlier_factor = s.forgetting, s.outlier_factor
        self._prior = (1.0 - self.lam) * self.R0, (1.0 - self.lam) * (self.R0 @ self.theta0)
        self.counts = counts
        self._err_ms = None                               # running mean square error
        self._pending = False

    @property
    def P(self) -> np.ndarray:
        return np.linalg.inv(self.R)

    def refresh(self) -> np.ndarray:
        """theta = R^-1 b from everything observed so far."""
        if self._pending:
            self.theta = np.linalg.solve(self.R, self.b)
            self._pending = False
        return self.theta

    def state(self) -> tuple:
        self.refresh()
        return self.theta.copy(), self.R.copy(), self.b.copy()

    def restore(self, state: tuple) -> None:
        self.theta, self.R, self.b = (x.copy() for x in state)
        self._pending = False

    def update(self, r: np.ndarray, y: np.ndarray, usable: bool = True, step: int = 0) -> bool:
        """One observation (at control step ``step``, for the record); False when it was not used (faulty,
        ``usable`` False, or an outlier)."""
        if not (np.isfinite(r).all() and np.isfinite(y).all()):
            self.counts.faults += 1
            return False
        err = y - r @ self.theta
        e2 = float(err @ err)
        self.counts.errors.append((step, np.sqrt(e2)))
        if not usable:
            self.counts.saturated += 1
            return False
        f2 = self.outlier_factor ** 2
        outlier = self._err_ms is not None and e2 > f2 * self._err_ms
        # the running scale follows every finite error, an outlier clipped to the threshold: one impulse moves
        # it little, a lasting change of regime within a few steps
        self._err_ms = e2 if self._err_ms is None else 0.99 * self._err_ms + 0.01 * min(e2, f2 * self._err_ms)
        if outlier:
            self.counts.outliers += 1
            return False
        R0, b0 = self._prior
        self.R *= self.lam
        self.R += R0
        self.R += np.outer(r, r)
        self.b *= self.lam
        self.b += b0
        self.b += np.outer(r, y)
        self._pending = True
        self.counts.updates += 1
        return True


class RLSModel:
    """[A B] of a lifted model, learned online by recursive least squares with the guards above.

    ``observe(z, u, y)`` takes one measured transition (y = z_next - G(z) u); ``candidate()`` is due every
    ``adapt_every`` updates and returns the new (A, B) when it passes the stability check (None otherwise).
    """

    def __init__(self, A: np.ndarray, B: np.ndarray, s: AdaptSettings, u_max: float):
        self.d = A.shape[0]
        self.counts = AdaptationCounts()
        self.input_only = s.adapt == "rls_input"          # B alone, A kept: y - A z = B u
        self.A0 = A
        theta0 = B.T if self.input_only else np.hstack([A, B]).T
        self.rls = RecursiveLeastSquares(theta0, s, self.counts)   # (d + 6, d) or (6, d): y' = r' theta
        self.adapt_every, self.u_max = s.adapt_every, u_max
        self.rho_max = max(spectral_radius(A), 1.0) + s.spectral_margin
        self._good = self.rls.state()
        self._since = 0
        self._seen = 0

    @property
    def theta(self) -> np.ndarray:
        return self.rls.theta

    @property
    def P(self) -> np.ndarray:
        return self.rls.P

    @property
    def A(self) -> np.ndarray:
        return self.A0 if self.input_only else self.rls.theta[:self.d].T

    @property
    def B(self) -> np.ndarray:
        return self.rls.theta.T if self.input_only else self.rls.theta[self.d:].T

    def observe(self, z: np.ndarray, u: np.ndarray, y: np.ndarray) -> None:
        self._seen += 1
        unsaturated = not np.any(np.abs(u) >= self.u_max * (1.0 - 1e-9))
        if self.input_only:
            r, y = u, y - self.A0 @ z
        else:
            r = np.concatenate([z, u])
        if self.rls.update(r, y, unsaturated, self._seen):
            self._since += 1

    def candidate(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The model to publish, when ``adapt_every`` updates have accumulated and it is stable; a rejected
        candidate restores the last published Theta and P."""
        if self._since < self.adapt_every:
            return None
        self._since = 0
        self.rls.refresh()
        if not np.isfinite(self.rls.theta).all() or spectral_radius(self.A) > self.rho_max:
            self.counts.rejected += 1
            self.rls.restore(self._good)
            return None
        self.counts.changes.append((self._seen, float(np.linalg.norm(self.rls.theta - self._good[0]))))
        self._good = self.rls.state()
        self.counts.published += 1
        return self.A.copy(), self.B.copy()


class JacobianCorrection:
    """Delta (3, 6) of J = Psi + Delta, learned from the measured EE motion (the module docstring)."""

    def __init__(self, s: AdaptSettings, dt: float):
        self.counts = AdaptationCounts()
        self.rls = RecursiveLeastSquares(np.zeros((6, 3)), s, self.counts)
        self.every = s.adapt_every
        self.dt = dt
        self._previous = None                     # (ee, dtheta, Psi) of the last step
        self._seen = 0

    @property
    def delta(self) -> np.ndarray:
        return self.rls.theta.T

    def observe(self, ee: np.ndarray, dtheta: np.ndarray, psi: np.ndarray) -> None:
        """The motion since the last call updates Delta; ``psi`` is this step's Psi (kept for the next)."""
        if self._previous is not None:
            ee0, dtheta0, psi0 = self._previous
            rate = 0.5 * (dtheta0 + dtheta)
            self._seen += 1
            self.rls.update(rate, (ee - ee0) / self.dt - psi0 @ rate, step=self._seen)
            if self.counts.updates % self.every == 0:
                self.rls.refresh()
        self._previous = (ee, dtheta, psi)
