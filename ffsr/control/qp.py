"""The condensed lifted-linear MPC (eqs. 26-28, 30) and the box-QP backends behind one call.

Prediction over the horizon Np from z_0 = z(k) with z_(i+1) = A z_i + B u_i and x_i = C z_i:

    X = Sx z_0 + Su U,   X = [x_1; ...; x_Np] (12 Np),   U = [u_0; ...; u_(Np-1)] (6 Np, the layout below)

Cost: sum_{i=1}^{Np} ||r_i - x_i||^2_{Q_i} + sum_{i=0}^{Np-1} ||u_i||^2_R, with Q_i = Qz for i < Np and
QN at i = Np (the i = 0 stage term does not depend on U). With Qbar, Rbar block-diagonal this is the QP

    min_U  1/2 U' H U + f' U   s.t.  -u_max <= U <= u_max,
    H = 2 (Su' Qbar Su + Rbar),   f = 2 Su' Qbar (Sx z_0 - r),   r = [r_1; ...; r_Np].

For a constant B, H, Sx, Su and the maps into f are built once; per step only f changes. When the target is
the same at every step (r_i = r_0), f = M [z_0; r_0] is one matrix-vector product. A model whose input matrix
depends on the state has B frozen at z(k) over the horizon: ``set_input`` rebuilds Su, H and the maps each
step from the powers of A kept from the set-up (`python -m pipelines.benchmark control` times it).
"""
from __future__ import annotations

import ctypes
import os
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

N_U, N_X = 6, 12


@dataclass(frozen=True)
class QPLayout:
    """Where u_i sits in the decision vector U: U[6 i : 6 (i + 1)], i = 0 .. Np - 1."""

    horizon: int

    @property
    def size(self) -> int:
        return N_U * self.horizon

    def plan(self, U: np.ndarray) -> np.ndarray:
        """(Np, 6) torques u_0 .. u_(Np-1) [N m]."""
        return U.reshape(self.horizon, N_U)

    def first(self, U: np.ndarray) -> np.ndarray:
        return U[:N_U]

    def shifted(self, U: np.ndarray) -> np.ndarray:
        """The plan one step later: u_1 .. u_(Np-1), then u_(Np-1) held."""
        return np.concatenate([U[N_U:], U[-N_U:]])


@dataclass
class QPResult:
    """One solve: the plan U (6 Np), whether it is optimal, the solver's status, iterations, time [s]."""

    U: np.ndarray
    ok: bool
    status: str
    iterations: int
    solve_time: float


class CondensedMPC:
    """Prediction matrices and the QP data of the lifted-linear MPC.

    A (d, d), B (d, 6) [per N m], C (12, d): the physical-unit lifted model. Qz, QN (12,) and R (6,): the
    diagonals of the weights. u_max [N m]: the torque box. What depends on A and C alone (the powers of A,
    Sx) is built once; ``set_input(B)`` rebuilds what depends on B (Su, H and the maps into f): once for a
    constant input matrix, every step for a model whose B depends on the state (B frozen at z(k) over the
    horizon, so each step is still one QP).
    """

    def __init__(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, horizon: int, Qz: np.ndarray, QN: np.ndarray,
                 R: np.ndarray, u_max: float):
        self.C = C
        self.layout = QPLayout(horizon)
        Np = horizon
        self._blockC = np.kron(np.eye(Np), C)     # diag(C, .., C); C stays when A and B are adapted online
        self._set_dynamics(A)
        i, j = np.indices((Np, Np))
        self._toeplitz = np.where(i >= j, i - j, Np)                     # block (i, j) of Su: C A^(i-j) B, or 0
        self._q = np.concatenate([np.tile(Qz, Np - 1), QN])
        self._R = np.diag(np.tile(R, Np))
        self.lb = np.full(self.layout.size, -u_max)
        self.ub = np.full(self.layout.size, u_max)
        self.set_input(B)

    def _set_dynamics(self, A: np.ndarray) -> None:
        """What depends on A and C: the powers of A, Sx and C A^k."""
        Np, C = self.layout.horizon, self.C
        self.A = A
        self._powers = [np.eye(A.shape[0])]
        for _ in range(Np):
            self._powers.append(A @ self._powers[-1])
        self.Sx = self._blockC @ np.vstack(self._powers[1:])            # (Np 12, d): x_i = C A^i z_0 + ...
        self._CP = np.stack([C @ P for P in self._powers[:Np]])        # (Np, 12, d): C A^k

    def set_model(self, A: np.ndarray, B: np.ndarray) -> None:
        """A new (A, B), e.g. adapted online: every map rebuilt (the QP backend then needs the new H)."""
        self._set_dynamics(A)
        self.set_input(B)

    def set_input(self, B: np.ndarray) -> None:
        """The B-dependent QP data for input matrix B (d, 6): Su, H = 2 (Su' Qbar Su + Rbar), f's maps."""
        Np = self.layout.horizon
        self.B = B
        T = np.concatenate([self._CP @ B, np.zeros((1, N_X, N_U))])   # C A^k B, k = 0 .. Np-1, then a zero block
        self.Su = T[self._toeplitz].transpose(0, 2, 1, 3).reshape(Np * N_X, Np * N_U)
        SuQ = self.Su.T * self._q                               # Su' Qbar
        self.H = 2.0 * (SuQ @ self.Su + self._R)
        self.H = 0.5 * (self.H + self.H.T)
        self.F_z = 2.0 * SuQ @ self.Sx                          # f = F_z z_0 - F_r r
        self.F_r = 2.0 * SuQ
        self.G = self.F_r.reshape(-1, Np, N_X).sum(1)           # F_r applied to r_i = r_0 for all i
        self.M = np.hstack([self.F_z, -self.G])

    def linear_term(self, z0: np.ndarray, r0: np.ndarray) -> np.ndarray:
        """f for the same target r0 (12,) at every step: one matrix-vector product."""
        return self.M @ np.concatenate([z0, r0])

    def linear_term_stack(self, z0: np.ndarray, r: np.ndarray) -> np.ndarray:
        """f for per-step targets r (Np, 12)."""
        return self.F_z @ z0 - self.F_r @ r.ravel()

    def predict(self, z0: np.ndarray, U: np.ndarray) -> np.ndarray:
        """(Np, 12) predicted x_1 .. x_Np of plan U."""
        return (self.Sx @ z0 + self.Su @ U).reshape(self.layout.horizon, N_X)

    def cost(self, U: np.ndarray, f: np.ndarray) -> float:
        """1/2 U' H U + f' U (the QP objective, up to a constant)."""
        return float(0.5 * U @ self.H @ U + f @ U)


class DAQPBackend:
    """daqp's dual active-set solver: exact on this QP. One workspace, set up once; per step only f."""

    name = "daqp"

    def __init__(self, H: np.ndarray, lb: np.ndarray, ub: np.ndarray, iter_limit: int):
        import daqp

        self._model = daqp.Model()
        n = len(lb)
        self._model.setup(np.ascontiguousarray(H), np.zeros(n), np.zeros((0, n)), ub.copy(), lb.copy(),
                          np.zeros(n, dtype=np.int32))
        self._model.settings = {"iter_limit": iter_limit}

    def update_hessian(self, H: np.ndarray) -> None:
        """A new H of the same size (a state-dependent input matrix); the next solve warm-starts from the last."""
        self._model.update(H=np.ascontiguousarray(H))

    def solve(self, f: np.ndarray) -> QPResult:
        t0 = time.perf_counter()
        self._model.update(f=np.ascontiguousarray(f))
        x, _, exitflag, info = self._model.solve()
        return daqp_result(x, exitflag, info["iterations"], time.perf_counter() - t0)


def daqp_result(x: np.ndarray, exitflag: int, iterations: int, seconds: float) -> QPResult:
    """A daqp solve as a QPResult (x copied): optimal where daqp says so (exitflag >= 1) and x is finite."""
    ok = exitflag >= 1 and np.all(np.isfinite(x))
    return QPResult(np.array(x, float), bool(ok), f"daqp exitflag {exitflag}", int(iterations), seconds)


_LIBC = ctypes.CDLL(None)
_DEVNULL = os.open(os.devnull, os.O_WRONLY)


def stdout_silenced(fn):
    """Call fn with the process's stdout (fd 1) sent to /dev/null. OSQP 1.x prints "Polishing not
    needed" on every solve without an active constraint, verbose or not (osqp/osqp#785)."""
    saved = os.dup(1)
    try:
        os.dup2(_DEVNULL, 1)
        try:
            return fn()
        finally:
            _LIBC.fflush(None)          # what C stdio buffered goes to /dev/null, not to the restored fd
    finally:
        os.dup2(saved, 1)
        os.close(saved)


class OSQPBackend:
    """OSQP (ADMM) set up once on the sparse H and the identity constraint; per step ``update(q=f)``,
    warm-started from the last solution, with polishing (re-solving the KKT system on the detected active
    set). ``python -m pipelines.benchmark control`` measures its error against daqp per tolerance."""

    name = "osqp"

    def __init__(self, H: np.ndarray, lb: np.ndarray, ub: np.ndarray, eps: float, max_iter: int,
                 polishing: bool = True, dense_pattern: bool = False):
        """``dense_pattern``: store every upper-triangle entry of H, zeros too, so that ``update_hessian`` can
        change any of them (OSQP keeps the sparsity pattern of its setup)."""
        import osqp

        self._osqp = osqp
        self._prob = osqp.OSQP()
        n = len(lb)
        self._triu = np.triu_indices(n) if dense_pattern else None
        self._prob.setup(self._upper(H), np.zeros(n), sp.identity(n, format="csc"),
                         lb.copy(), ub.copy(), eps_abs=eps, eps_rel=eps, polishing=polishing, warm_starting=True,
                         max_iter=max_iter, verbose=False)

    def _upper(self, H: np.ndarray) -> sp.csc_matrix:
        if self._triu is None:
            return sp.triu(sp.csc_matrix(H), format="csc")
        n = H.shape[0]
        return sp.csc_matrix((H[self._triu], self._triu), shape=(n, n))

    def update_hessian(self, H: np.ndarray) -> None:
        """A new H of the same size; needs ``dense_pattern`` (the setup's pattern holds every upper entry)."""
        if self._triu is None:
            raise RuntimeError("OSQPBackend set up with H's sparsity pattern; pass dense_pattern=True to update H")
        self._prob.update(Px=self._upper(H).data)

    def solve(self, f: np.ndarray) -> QPResult:
        t0 = time.perf_counter()
        self._prob.update(q=f)
        res = stdout_silenced(lambda: self._prob.solve(raise_error=False))
        dt = time.perf_counter() - t0
        status = res.info.status_val
        ok = status == self._osqp.SolverStatus.OSQP_SOLVED and res.x is not None and np.all(np.isfinite(res.x))
        x = np.array(res.x, float) if res.x is not None else np.full(len(f), np.nan)
        return QPResult(x, bool(ok), f"osqp {res.info.status}", int(res.info.iter), dt)


def make_backend(name: str, mpc: CondensedMPC, s, varying_hessian: bool = False):
    """The QP backend ``name`` (osqp or daqp) on the MPC's Hessian and box, with the tolerance and
    iteration limit of the MPC settings ``s`` (``ffsr.config.MPCSettings``); ``varying_hessian`` when H will be
    updated between solves."""
    if name == "osqp":
        return OSQPBackend(mpc.H, mpc.lb, mpc.ub, eps=s.osqp_eps, max_iter=s.qp_max_iter, dense_pattern=varying_hessian)
    if name == "daqp":
        return DAQPBackend(mpc.H, mpc.lb, mpc.ub, iter_limit=s.qp_max_iter)
    raise ValueError(f"unknown QP backend {name!r}")
