"""daqp called from the compiled step: the solver's own C functions (``daqp_update_ldp``, ``daqp_solve``), found in
daqp's Python extension, on a workspace set up the way ``daqp.Model.setup`` sets up its own. The kernel then solves
the QP in the same call that built it: no Python between the linear term and the torque. Same library, same calls
in the same order as ``ffsr.control.qp.DAQPBackend`` -> the same plan bit for bit (tests/control/test_compiled_qp.py,
tests/control/test_compiled.py).

The workspace, problem and result structs are daqp's C structs; their layout is that of the daqp release named in
``ABI`` (read off its ``csrc/include/types.h`` and ``api.h``). Another release is not guessed at: ``available()``
says no, and the compiled step hands f to ``DAQPBackend``.
"""
from __future__ import annotations

import ctypes
import time
from functools import cache
from importlib import metadata

import numpy as np

from ffsr.control.qp import QPResult, daqp_result

ABI = "0.11.0"
WORK_BYTES, PROBLEM_BYTES, RESULT_BYTES = 328, 80, 64      # sizeof(DAQPWorkspace), (DAQPProblem), (DAQPResult)
# int64 words of DAQPProblem: H, f, bupper, blower, sense (n, m, ms are int32s in words 0-1; A and break_points
# stay NULL as in daqp.Model for a box-only QP, nh and problem_type 0)
P_H, P_F, P_BUPPER, P_BLOWER, P_SENSE = 2, 3, 5, 6, 7
W_N, W_SENSE, W_SETTINGS = 8, 64, 224                      # byte offsets in DAQPWorkspace: n (int), sense, settings
SETTINGS_ITER_LIMIT = 44                                   # byte offset of DAQPSettings.iter_limit (int)
R_X, R_LAM, R_EXITFLAG, R_ITER, R_SOLVE_TIME = 0, 8, 32, 36, 48   # byte offsets in DAQPResult
UPDATE_RINV, UPDATE_V, UPDATE_SENSE = 1, 4, 16            # constants.h: DAQP_UPDATE_*
# what update(H=...) and update(f=...) of daqp.Model pass to daqp_update_ldp
MASK_HESSIAN, MASK_LINEAR = UPDATE_RINV | UPDATE_SENSE, UPDATE_V


@cache
def _library():
    """(update_ldp, solve, setup, allocate_settings, free_workspace, free_ldp) of daqp's extension, or None where the
    installed daqp is not the release whose structs ``ABI`` describes (or exports no such functions)."""
    try:
        if metadata.version("daqp") != ABI:
            return None
        import daqp
    except (metadata.PackageNotFoundError, ImportError):
        return None
    lib = ctypes.CDLL(daqp.__file__)
    try:
        fns = [getattr(lib, n) for n in ("daqp_update_ldp", "daqp_solve", "setup_daqp_main", "allocate_daqp_settings",
                                         "free_daqp_workspace", "free_daqp_ldp")]
    except AttributeError:
        return None
    p = ctypes.c_void_p
    for fn, args, res in zip(fns, ((ctypes.c_int, p, p), (p, p), (p, p, p, ctypes.c_int), (p,), (p,), (p,)),
                             (ctypes.c_int, None, ctypes.c_int, None, None, None)):
        fn.argtypes, fn.restype = args, res
    return fns


def available() -> bool:
    return _library() is not None


class KernelDAQP:
    """daqp on the box QP min 1/2 U'HU + f'U, lb <= U <= ub, with the buffers the kernel reads: f (the kernel writes
    it), x (daqp's solution), H (``point_hessian``: the buffer a kernel rebuilds). Also a QP backend for Python callers
    (``solve``, ``update_hessian``), on the same workspace."""

    name = "daqp"

    def __init__(self, H: np.ndarray, lb: np.ndarray, ub: np.ndarray, iter_limit: int):
        fns = _library()
        assert fns is not None, "KernelDAQP needs the daqp release of ABI"
        self._update, self._solve, setup, allocate_settings, self._free_ws, self._free_ldp = fns
        n = len(lb)
        self.n = n
        self.work = np.zeros(WORK_BYTES // 8, np.int64)
        self.problem = np.zeros(PROBLEM_BYTES // 8, np.int64)
        self.result = np.zeros(RESULT_BYTES // 8, np.int64)
        self.H, self.f = np.array(H, float, order="C"), np.zeros(n)
        self.x, self.lam = np.zeros(n), np.zeros(n)
        self._ub, self._lb, self.setup_sense = ub.astype(float).copy(), lb.astype(float).copy(), np.zeros(n, np.int32)
        self.solved = np.zeros(1, np.int64)       # daqp.Model's _has_solved, shared with the kernel
        self.problem.view(np.int32)[:3] = (n, n, n)
        for word, a in ((P_H, self.H), (P_F, self.f), (P_BUPPER, self._ub), (P_BLOWER, self._lb),
                        (P_SENSE, self.setup_sense)):
            self.problem[word] = a.ctypes.data
        self.result[0], self.result[1] = self.x.ctypes.data, self.lam.ctypes.data
        allocate_settings(self.work.ctypes.data)
        setup_time = ctypes.c_double(0.0)
        if setup(self.problem.ctypes.data, self.work.ctypes.data, ctypes.byref(setup_time), 0) < 0:
            raise RuntimeError("daqp: setup failed on the MPC's Hessian")
        if int(self.work.view(np.int32)[W_N // 4]) != n:
            raise RuntimeError(f"daqp {ABI}'s workspace layout does not match the installed library")
        ctypes.c_int.from_address(int(self.work[W_SETTINGS // 8]) + SETTINGS_ITER_LIMIT).value = iter_limit
        self._work_address = self.work.ctypes.data     # for __del__, which may run while Python shuts down

    def __del__(self):
        address = getattr(self, "_work_address", None)
        if address is not None:
            self._free_ws(address)
            self._free_ldp(address)
            self._work_address = None

    # -- what a kernel reads ----------------------------------------------------------------------
    def function_addresses(self) -> tuple[int, int]:
        """(daqp_update_ldp, daqp_solve) as addresses a kernel calls."""
        return tuple(ctypes.cast(fn, ctypes.c_void_p).value for fn in (self._update, self._solve))

    def point_hessian(self, H: np.ndarray) -> None:
        """The problem's H is ``H`` (a buffer a kernel writes; C-contiguous float64 (n, n)) from now on."""
        assert H.flags.c_contiguous and H.dtype == np.float64 and H.shape == (self.n, self.n)
        self.H = H
        self.problem[P_H] = H.ctypes.data

    def sense_for_hessian_update(self) -> int:
        """The sense daqp.Model.update(H=...) hands daqp_update_ldp: the workspace's once solved, else the setup's."""
        return int(self.work[W_SENSE // 8]) if self.solved[0] else self.setup_sense.ctypes.data

    # -- the QP backend for Python callers (``DAQPBackend``'s contract) ---------------------------
    def update_hessian(self, H: np.ndarray) -> None:
        if H is not self.H:
            self.H[...] = H
        self.problem[P_SENSE] = self.sense_for_hessian_update()
        self._update(MASK_HESSIAN, self.work.ctypes.data, self.problem.ctypes.data)

    def solve(self, f: np.ndarray) -> QPResult:
        t0 = time.perf_counter()
        if f is not self.f:
            self.f[:] = f
        self._update(MASK_LINEAR, self.work.ctypes.data, self.problem.ctypes.data)
        self._solve(self.result.ctypes.data, self.work.ctypes.data)
        self.solved[0] = 1
        flags = self.result.view(np.int32)
        return daqp_result(self.x, int(flags[R_EXITFLAG // 4]), int(flags[R_ITER // 4]), time.perf_counter() - t0)
