"""The controllers' step compiled with numba (``controller.backend=numba``): the numpy step's arithmetic operation by
operation, its matrix products made by the very BLAS functions numpy calls (numpy's OpenBLAS, through their
addresses) and its expm1, power and tanh by numpy's own inner loops (``ufunc_loop``), so the torques are numpy's
bit for bit on whatever SIMD code numpy dispatches to (tests/control/test_compiled.py; docs/control.md says why numba).

Compiled per step: the DEN's Psi (an ELU MLP), the ReLU DKN's lift, the reference layer of eqs. 22-23, the error,
the fractional memory and its GL sums, and the QP's linear term f for TFO-MPC and DK-MPC; with daqp the QP too, by
daqp's own C functions (``mpc_step``, ``ffsr.control.compiled_qp``), else the QP backend's Python solve; DK-FOSMC's whole
law. A model without a compiled lift (EDMDc, a SiLU encoder, a plug-in) is lifted by its
own numpy code and the rest compiled. The kernels see every array through an int64 table of addresses (``Table``),
so a call unboxes a few arguments, and make no Python object: every array is allocated once, with the controller.
They are cached on disk (numba ``cache=True``): a process after the first loads them instead of compiling.
"""
from __future__ import annotations

import ctypes
import math
from functools import cache

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from ffsr.config import ConfigError
from ffsr.control import compiled_qp

# daqp's struct layout (``ffsr.control.compiled_qp``) as the kernels' constants
QP_PROBLEM_WORDS, QP_WORK_WORDS, QP_RESULT_INTS = compiled_qp.PROBLEM_BYTES // 8, compiled_qp.WORK_BYTES // 8, compiled_qp.RESULT_BYTES // 4
QP_P_SENSE, QP_W_SENSE, QP_R_EXITFLAG = compiled_qp.P_SENSE, compiled_qp.W_SENSE // 8, compiled_qp.R_EXITFLAG // 4
QP_MASK_HESSIAN, QP_MASK_LINEAR = compiled_qp.MASK_HESSIAN, compiled_qp.MASK_LINEAR

ROW, TRANS, NOTRANS, UPPER = 101, 112, 111, 121     # cblas.h
_NAMES = ("cblas_sgemv", "cblas_dgemv", "cblas_dsyrk", "cblas_dgemm", "dgesv_")
_LOOPS = ((np.expm1, np.float32), (np.power, np.float64), (np.tanh, np.float32))   # the numpy loops the kernels call
# their slots at the head of a table: the BLAS functions, then the loops
SGEMV, DGEMV, DSYRK, DGEMM, DGESV = range(len(_NAMES))
EXPM1_F32, POWER_F64, TANH_F32 = range(len(_NAMES), len(_NAMES) + len(_LOOPS))


class CompiledBackendError(ConfigError):
    """The compiled backend cannot run here: numpy's BLAS is not the OpenBLAS it calls."""


@cache
def blas() -> tuple[int, ...]:
    """Addresses of numpy's own OpenBLAS functions (SGEMV, DGEMV, DSYRK, DGEMM and LAPACK's DGESV; the 64-bit interface
    of numpy's build): the kernels call what numpy's matmul and ``linalg.solve`` call, so their results are numpy's to
    the bit."""
    from threadpoolctl import threadpool_info

    libs = [i for i in threadpool_info() if i.get("internal_api") == "openblas" and "numpy" in i.get("filepath", "")]
    if not libs:
        raise CompiledBackendError("controller.backend: numba needs numpy's OpenBLAS, which this numpy does not load; "
                                   "controller.backend=numpy runs here")
    lib = ctypes.CDLL(libs[0]["filepath"])
    out = []
    for name in _NAMES:
        sym = next((getattr(lib, s) for s in (f"scipy_{name}64_", f"{name}64_") if hasattr(lib, s)), None)
        if sym is None:
            raise CompiledBackendError(f"controller.backend: numpy's OpenBLAS has no 64-bit {name}")
        out.append(ctypes.cast(sym, ctypes.c_void_p).value)
    return tuple(out)


class _UFuncHead(ctypes.Structure):
    """The head of numpy's PyUFuncObject (numpy/ufuncobject.h, the same in numpy 1.x and 2.x): its legacy loops, one
    per type signature."""

    _fields_ = [("ob_refcnt", ctypes.c_ssize_t), ("ob_type", ctypes.c_void_p), ("nin", ctypes.c_int),
                ("nout", ctypes.c_int), ("nargs", ctypes.c_int), ("identity", ctypes.c_int),
                ("functions", ctypes.POINTER(ctypes.c_void_p)), ("data", ctypes.POINTER(ctypes.c_void_p)),
                ("ntypes", ctypes.c_int), ("reserved1", ctypes.c_int), ("name", ctypes.c_char_p),
                ("types", ctypes.POINTER(ctypes.c_char))]


def ufunc_loop(ufunc: np.ufunc, dtype) -> int:
    """The address of ``ufunc``'s inner loop on ``dtype`` (every operand of that type): the function numpy runs for
    ``ufunc(x)`` on such arrays, chosen at import among its SIMD variants for this CPU (e.g. SVML's expm1 and pow
    on AVX-512 when the kernels are not pinned, libm's when they are). A kernel calling it gets numpy's values on
    any CPU."""
    head = _UFuncHead.from_address(id(ufunc))
    code = bytes([np.dtype(dtype).num])
    for i in range(head.ntypes):
        if all(head.types[i * head.nargs + k] == code for k in range(head.nargs)) and not head.data[i]:
            return int(head.functions[i])
    raise CompiledBackendError(f"controller.backend: numpy's {ufunc.__name__} has no plain {np.dtype(dtype)} loop")


@cache
def loops() -> tuple[int, ...]:
    """Addresses of numpy's loops of np.expm1 on float32 (the DEN's ELU), np.power on float64 ([e]^lambda) and
    np.tanh on float32 (B(z)'s input network)."""
    return tuple(ufunc_loop(u, dt) for u, dt in _LOOPS)


# -- the calls into BLAS and numpy's loops, and views of the tables' buffers ------------------------------

def _gemv_codegen(real):
    """cblas_?gemv(RowMajor, trans, m, n, 1, A, lda, x, incx, 0, y, 1), from (fn, trans, m, n, a, x, y) with lda = n and
    incx = 1, or from (fn, trans, m, n, a, lda, x, incx, y)."""
    def codegen(context, builder, signature, args):
        i32, i64, i8p = ir.IntType(32), ir.IntType(64), ir.IntType(8).as_pointer()
        if len(args) == 7:
            fn, trans, m, n, a, x, y = args
            lda, incx = n, ir.Constant(i64, 1)
        else:
            fn, trans, m, n, a, lda, x, incx, y = args
        fnty = ir.FunctionType(ir.VoidType(), [i32, i32, i64, i64, real, i8p, i64, i8p, i64, real, i8p, i64])
        p = lambda v: builder.inttoptr(v, i8p)   # noqa: E731
        builder.call(builder.inttoptr(fn, fnty.as_pointer()),
                     [ir.Constant(i32, ROW), builder.trunc(trans, i32), m, n, ir.Constant(real, 1.0), p(a), lda, p(x),
                      incx, ir.Constant(real, 0.0), p(y), ir.Constant(i64, 1)])
        return context.get_dummy_value()
    return codegen


@intrinsic
def _sgemv(typingctx, fn, trans, m, n, a, x, y):
    """y = op(A) x, A (m, n) row-major float32: cblas_sgemv(RowMajor, trans, m, n, 1, A, n, x, 1, 0, y, 1)."""
    return types.void(fn, trans, m, n, a, x, y), _gemv_codegen(ir.FloatType())


@intrinsic
def _dgemv(typingctx, fn, trans, m, n, a, x, y):
    """y = op(A) x, A (m, n) row-major float64."""
    return types.void(fn, trans, m, n, a, x, y), _gemv_codegen(ir.DoubleType())


@intrinsic
def _dsyrk(typingctx, fn, n, k, a, c):
    """C (n, n; its upper triangle) = A A', A (n, k): cblas_dsyrk(RowMajor, Upper, NoTrans, ...), as numpy's A @ A.T."""
    def codegen(context, builder, signature, args):
        fn_, n_, k_, a_, c_ = args
        i32, i64, i8p, dbl = ir.IntType(32), ir.IntType(64), ir.IntType(8).as_pointer(), ir.DoubleType()
        fnty = ir.FunctionType(ir.VoidType(), [i32, i32, i32, i64, i64, dbl, i8p, i64, dbl, i8p, i64])
        builder.call(builder.inttoptr(fn_, fnty.as_pointer()),
                     [ir.Constant(i32, ROW), ir.Constant(i32, UPPER), ir.Constant(i32, NOTRANS), n_, k_,
                      ir.Constant(dbl, 1.0), builder.inttoptr(a_, i8p), k_, ir.Constant(dbl, 0.0),
                      builder.inttoptr(c_, i8p), n_])
        return context.get_dummy_value()
    return types.void(fn, n, k, a, c), codegen


@intrinsic
def _dgemm(typingctx, fn, transa, transb, m, n, k, a, lda, b, ldb, c):
    """C (m, n, row-major) = op(A) op(B), A and B read with leading dimensions lda, ldb: cblas_dgemm(RowMajor, ...), the
    call numpy's matmul makes (NoTrans and the row lengths for C-contiguous operands; a transpose flag and the parent's
    row length for a transposed or sliced one)."""
    def codegen(context, builder, signature, args):
        fn_, ta, tb, m_, n_, k_, a_, lda_, b_, ldb_, c_ = args
        i32, i64, i8p, dbl = ir.IntType(32), ir.IntType(64), ir.IntType(8).as_pointer(), ir.DoubleType()
        fnty = ir.FunctionType(ir.VoidType(), [i32, i32, i32, i64, i64, i64, dbl, i8p, i64, i8p, i64, dbl, i8p, i64])
        p = lambda v: builder.inttoptr(v, i8p)   # noqa: E731
        builder.call(builder.inttoptr(fn_, fnty.as_pointer()),
                     [ir.Constant(i32, ROW), builder.trunc(ta, i32), builder.trunc(tb, i32), m_, n_, k_,
                      ir.Constant(dbl, 1.0), p(a_), lda_, p(b_), ldb_, ir.Constant(dbl, 0.0), p(c_), n_])
        return context.get_dummy_value()
    return types.void(fn, transa, transb, m, n, k, a, lda, b, ldb, c), codegen


@intrinsic
def _dgemv_ld(typingctx, fn, trans, m, n, a, lda, x, incx, y):
    """y = op(A) x, A (m, n) row-major with leading dimension lda, x with stride incx: numpy's matmul of a transposed
    slice and a column."""
    return types.void(fn, trans, m, n, a, lda, x, incx, y), _gemv_codegen(ir.DoubleType())


@intrinsic
def _dgesv(typingctx, fn, ints, a, ipiv, b):
    """LAPACK dgesv_(n, nrhs, A, lda, ipiv, B, ldb, info), its integers read from and info written to ``ints`` (the
    address of [n, nrhs, lda, ldb, info], int64): what numpy's ``linalg.solve`` calls on column-major copies."""
    def codegen(context, builder, signature, args):
        fn_, ints_, a_, ipiv_, b_ = args
        i8p, i64 = ir.IntType(8).as_pointer(), ir.IntType(64)
        fnty = ir.FunctionType(ir.VoidType(), [i8p] * 8)
        at = lambda k: builder.inttoptr(builder.add(ints_, ir.Constant(i64, 8 * k)), i8p)   # noqa: E731
        p = lambda v: builder.inttoptr(v, i8p)   # noqa: E731
        builder.call(builder.inttoptr(fn_, fnty.as_pointer()),
                     [at(0), at(1), p(a_), at(2), p(ipiv_), p(b_), at(3), at(4)])
        return context.get_dummy_value()
    return types.void(fn, ints, a, ipiv, b), codegen


@intrinsic
def _ufunc_loop(typingctx, fn, args, dims, steps):
    """numpy's inner loop fn(char **args, npy_intp *dimensions, npy_intp *steps, NULL) on the operand addresses at
    ``args``, the length at ``dims`` and the strides at ``steps`` (int64 words)."""
    def codegen(context, builder, signature, args_):
        fn_, a_, d_, s_ = args_
        i8p = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [i8p, i8p, i8p, i8p])
        builder.call(builder.inttoptr(fn_, fnty.as_pointer()),
                     [builder.inttoptr(a_, i8p), builder.inttoptr(d_, i8p), builder.inttoptr(s_, i8p),
                      ir.Constant(i8p, None)])
        return context.get_dummy_value()
    return types.void(fn, args, dims, steps), codegen


def _view(dtype):
    @intrinsic
    def view(typingctx, addr, n):
        """The 1-D array of ``n`` elements at ``addr`` (a buffer its table's owner allocated and keeps alive)."""
        arr = types.Array(dtype, 1, "C")

        def codegen(context, builder, signature, args):
            addr_, n_ = args
            ary = context.make_array(arr)(context, builder)
            size = context.get_constant(types.intp, context.get_abi_sizeof(context.get_data_type(dtype)))
            context.populate_array(ary, data=builder.inttoptr(addr_, context.get_data_type(dtype).as_pointer()),
                                   shape=cgutils.pack_array(builder, [n_]), strides=cgutils.pack_array(builder, [size]),
                                   itemsize=size, meminfo=None)
            return ary._getvalue()
        return arr(addr, n), codegen
    return view


_f32, _f64, _i32, _i64 = _view(types.float32), _view(types.float64), _view(types.int32), _view(types.int64)


@intrinsic
def _daqp_update(typingctx, fn, mask, work, problem):
    """daqp_update_ldp(mask, work, problem): what daqp.Model.update passes on."""
    def codegen(context, builder, signature, args):
        fn_, mask_, work_, problem_ = args
        i32, i8p = ir.IntType(32), ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(i32, [i32, i8p, i8p])
        builder.call(builder.inttoptr(fn_, fnty.as_pointer()),
                     [builder.trunc(mask_, i32), builder.inttoptr(work_, i8p), builder.inttoptr(problem_, i8p)])
        return context.get_dummy_value()
    return types.void(fn, mask, work, problem), codegen


@intrinsic
def _daqp_solve(typingctx, fn, result, work):
    """daqp_solve(result, work): what daqp.Model.solve calls."""
    def codegen(context, builder, signature, args):
        fn_, result_, work_ = args
        i8p = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [i8p, i8p])
        builder.call(builder.inttoptr(fn_, fnty.as_pointer()),
                     [builder.inttoptr(result_, i8p), builder.inttoptr(work_, i8p)])
        return context.get_dummy_value()
    return types.void(fn, result, work), codegen


# -- the kernels (each mirrors a numpy function, named beside it) --------------------------------------------

@njit(cache=True, nogil=True)
def _loop1(t, which, x, x_step, y, y_step, n):
    """y = ufunc(x) by numpy's loop in slot ``which``, n elements at byte strides x_step, y_step."""
    a = t[T_LOOP:T_LOOP + 6]
    a[0], a[1], a[2], a[3], a[4] = x, y, n, x_step, y_step
    base = t.ctypes.data + 8 * T_LOOP
    _ufunc_loop(t[which], base, base + 16, base + 24)


@njit(cache=True, nogil=True)
def _loop2(t, which, x, x_step, c, y, y_step, n):
    """y = ufunc(x, c) by numpy's loop in slot ``which``: c one element broadcast (stride 0), as numpy passes a scalar
    operand."""
    a = t[T_LOOP:T_LOOP + 7]
    a[0], a[1], a[2], a[3], a[4], a[5], a[6] = x, c, y, n, x_step, 0, y_step
    base = t.ctypes.data + 8 * T_LOOP
    _ufunc_loop(t[which], base, base + 24, base + 32)


@njit(cache=True, nogil=True)
def _bias(y_addr, b_addr, n):
    y, b = _f32(y_addr, n), _f32(b_addr, n)
    for j in range(n):
        y[j] = y[j] + b[j]


@njit(cache=True, nogil=True)
def _relu(addr, n):
    """np.maximum(h, 0, out=h): NaN propagates, -0.0 stays."""
    h = _f32(addr, n)
    for j in range(n):
        v = h[j]
        h[j] = v if (v >= 0 or v != v) else np.float32(0.0)


@njit(cache=True, nogil=True)
def _psi(t, o, quat, theta):
    """``ExportedDEN.psi``: [quat, theta] in float32, then per layer ELU of the previous output (max(h, 0) +
    expm1(min(h, 0))) and W h + b. ``t[o:]`` = [x, tmp, n_layers, (W, rows, cols, b, out) * n]; returns the address
    of the last output (Psi, 18 floats)."""
    x = _f32(t[o], 10)
    for j in range(4):
        x[j] = np.float32(quat[j])
    for j in range(6):
        x[4 + j] = np.float32(theta[j])
    tmp_addr, n = t[o + 1], t[o + 2]
    h_addr, h_len = t[o], 10
    for i in range(n):
        w, rows, cols, b, out = t[o + 3 + 5 * i], t[o + 4 + 5 * i], t[o + 5 + 5 * i], t[o + 6 + 5 * i], t[o + 7 + 5 * i]
        if i:
            h, tmp = _f32(h_addr, h_len), _f32(tmp_addr, h_len)
            for j in range(h_len):
                v = h[j]
                tmp[j] = v if (v <= 0 or v != v) else np.float32(0.0)
            _loop1(t, EXPM1_F32, tmp_addr, 4, tmp_addr, 4, h_len)
            for j in range(h_len):
                v = h[j]
                h[j] = (v if (v >= 0 or v != v) else np.float32(0.0)) + tmp[j]
        _sgemv(t[SGEMV], NOTRANS, rows, cols, w, h_addr, out)
        _bias(out, b, rows)
        h_addr, h_len = out, rows
    return h_addr


@njit(cache=True, nogil=True)
def _lift(t, o, theta, dtheta, z):
    """``ExportedDKN.lift`` of a ReLU encoder into z: x itself, then Phi(x) (``_phi_relu``: relu(W0 x + b0), the residual
    blocks h + relu(W h + b), W_out h). ``t[o:]`` = [x, t, n_blocks, (W0, rows, cols, b0, h), (W, rows, cols, b, -) *
    n_blocks, (W_out, rows, cols, -, out)]."""
    x = _f32(t[o], 12)
    for j in range(6):
        x[j], x[6 + j] = np.float32(theta[j]), np.float32(dtheta[j])
        z[j], z[6 + j] = theta[j], dtheta[j]
    tt, blocks = t[o + 1], t[o + 2]
    w, rows, cols, b, h = t[o + 3], t[o + 4], t[o + 5], t[o + 6], t[o + 7]
    _sgemv(t[SGEMV], NOTRANS, rows, cols, w, t[o], h)
    _bias(h, b, rows)
    _relu(h, rows)
    hv, tv = _f32(h, rows), _f32(tt, rows)
    for k in range(blocks):
        q = o + 8 + 5 * k
        _sgemv(t[SGEMV], NOTRANS, t[q + 1], t[q + 2], t[q], h, tt)
        _bias(tt, t[q + 3], rows)
        _relu(tt, rows)
        for j in range(rows):
            hv[j] = hv[j] + tv[j]
    q = o + 8 + 5 * blocks
    _sgemv(t[SGEMV], NOTRANS, t[q + 1], t[q + 2], t[q], h, t[q + 4])
    phi = _f32(t[q + 4], t[q + 1])
    for j in range(t[q + 1]):
        z[12 + j] = np.float64(phi[j])


@njit(cache=True, nogil=True)
def _desired(t, w, quat, theta, ee, p_ref, x_d):
    """``joint_reference.desired_state`` on J = Psi (``_desired_at``)."""
    psi = _f32(_psi(t, t[T_DEN], quat, theta), 18)
    jac = w[W_JAC:W_JAC + 18]
    for j in range(18):
        jac[j] = np.float64(psi[j])
    _desired_at(t, w, theta, ee, p_ref, x_d)


@njit(cache=True, nogil=True)
def _desired_at(t, w, theta, ee, p_ref, x_d):
    """``joint_reference.desired_state`` on the Jacobian J (3, 6) in w[W_JAC:]: G = J J' (syrk, as numpy's J @ J.T),
    G^-1 (p_ref - p_e) by the adjugate, dtheta_d = k_p J' w, x_d = [theta + dtheta_d dT; dtheta_d]. ``w`` = the
    float64 work array."""
    jac = w[W_JAC:W_JAC + 18]
    g = w[W_G:W_G + 9]
    _dsyrk(t[DSYRK], 3, 6, jac.ctypes.data, g.ctypes.data)
    a, b, c, d, e, f = g[0], g[1], g[2], g[4], g[5], g[8]
    x, y, zz = p_ref[0] - ee[0], p_ref[1] - ee[1], p_ref[2] - ee[2]
    A, B, C, D, E, F = d * f - e * e, c * e - b * f, b * e - c * d, a * f - c * c, b * c - a * e, a * d - b * b
    det = a * A + b * B + c * C
    w3, dth = w[W_W3:W_W3 + 3], w[W_DTH:W_DTH + 6]
    w3[0], w3[1], w3[2] = (A * x + B * y + C * zz) / det, (B * x + D * y + E * zz) / det, (C * x + E * y + F * zz) / det
    _dgemv(t[DGEMV], TRANS, 3, 6, jac.ctypes.data, w3.ctypes.data, dth.ctypes.data)
    kp, dt = w[W_KP], w[W_DT]
    for j in range(6):
        dth[j] = kp * dth[j]
    for j in range(6):
        x_d[j] = theta[j] + dth[j] * dt
        x_d[6 + j] = dth[j]


@njit(cache=True, nogil=True)
def _push_and_sum(t, w, e, lag, out):
    """``TFOTerms.push(e)`` (FractionalMemory.push of sign(e) |e|^lambda, numpy's power fast paths kept) when lag is
    0, then ``current()`` (lag 0) or ``delayed()`` (lag 1): xi (w_r . window)."""
    n, lam = t[T_RING], w[W_LAM]
    mem = _f64(t[T_MEM], 2 * n * 12)
    if lag == 0:
        p = (t[T_POS] + 1) % n
        t[T_POS] = p
        a, pw = w[W_ABS:W_ABS + 12], w[W_POW:W_POW + 12]
        for j in range(12):
            a[j] = abs(e[j])
        if lam == 0.5 or lam == 1.0 or lam == 2.0:      # numpy's fast paths of array ** scalar
            for j in range(12):
                pw[j] = math.sqrt(a[j]) if lam == 0.5 else a[j] if lam == 1.0 else a[j] * a[j]
        else:
            _loop2(t, POWER_F64, a.ctypes.data, 8, t[T_WORK] + 8 * W_LAM, pw.ctypes.data, 8, 12)
        for j in range(12):
            v = np.sign(e[j]) * pw[j]
            mem[12 * p + j] = v
            mem[12 * (p + n) + j] = v
    start = t[T_POS] + 1 + (1 - lag)
    _dgemv(t[DGEMV], TRANS, n - 1, 12, t[T_MEM] + 8 * 12 * start, t[T_WR], out.ctypes.data)
    xi = _f64(t[T_XI], 12)
    for j in range(12):
        out[j] = xi[j] * out[j]


@njit(cache=True, nogil=True)
def mpc_linear_term(t, theta, dtheta, quat, ee, p_ref):
    """``KoopmanMPC.step`` up to the QP: z0 (lifted here when t[T_LIFTED], else already in the zr buffer), x_d (on the
    DEN's Psi, or on the J already in the work array when t[T_JAC_GIVEN]: Psi + Delta of an adapting reference layer),
    e = x_d - C z0, the targets (TFO-MPC, t[T_TFO]: x_d + xi D^(alpha-1)[e]^lambda; DK-MPC: x_d) and f = M [z0; r] into
    the f buffer. False where f is not finite (the step's NumericalFault)."""
    w = _f64(t[T_WORK], W_SIZE)
    d = t[T_D]
    zr = _f64(t[T_ZR], d + 12)
    z, r = zr[:d], zr[d:]
    if t[T_LIFTED]:
        _lift(t, t[T_LIFT], theta, dtheta, z)
    if t[T_JAC_GIVEN]:
        _desired_at(t, w, theta, ee, p_ref, r)
    else:
        _desired(t, w, quat, theta, ee, p_ref, r)
    e = w[W_E:W_E + 12]
    _dgemv(t[DGEMV], NOTRANS, 12, d, t[T_C], zr.ctypes.data, e.ctypes.data)
    for j in range(12):
        e[j] = r[j] - e[j]
    if t[T_TFO]:
        cur = w[W_CUR:W_CUR + 12]
        _push_and_sum(t, w, e, 0, cur)
        for j in range(12):
            r[j] = r[j] + cur[j]
    nf = t[T_NF]
    _dgemv(t[DGEMV], NOTRANS, nf, d + 12, t[T_M], zr.ctypes.data, t[T_F])
    f = _f64(t[T_F], nf)
    total = 0.0
    for j in range(nf):
        total += f[j]
    return math.isfinite(total)


@njit(cache=True, nogil=True)
def _qp_hessian(t):
    """``DAQPBackend.update_hessian(H)`` on the kernel's daqp (``ffsr.control.compiled_qp``): the H buffer the maps
    kernel wrote, the sense daqp.Model passes with it."""
    prob, work = _i64(t[T_QP_PROB], QP_PROBLEM_WORDS), _i64(t[T_QP_WORK], QP_WORK_WORDS)
    prob[QP_P_SENSE] = work[QP_W_SENSE] if _i64(t[T_QP_SOLVED], 1)[0] else t[T_QP_SENSE0]
    _daqp_update(t[T_QP_UPDATE], QP_MASK_HESSIAN, t[T_QP_WORK], t[T_QP_PROB])


@njit(cache=True, nogil=True)
def _qp_plan(t):
    """``DAQPBackend.solve(f)`` then ``KoopmanMPC``'s plan: daqp's solution if optimal and finite (1), else the last
    plan shifted by one step (0)."""
    _daqp_update(t[T_QP_UPDATE], QP_MASK_LINEAR, t[T_QP_WORK], t[T_QP_PROB])
    _daqp_solve(t[T_QP_SOLVE], t[T_QP_RES], t[T_QP_WORK])
    _i64(t[T_QP_SOLVED], 1)[0] = 1
    n = t[T_NF]
    x, plan = _f64(t[T_QP_X], n), _f64(t[T_PLAN], n)
    ok = _i32(t[T_QP_RES], QP_RESULT_INTS)[QP_R_EXITFLAG] >= 1
    for j in range(n):
        ok = ok and math.isfinite(x[j])
    if ok:
        for j in range(n):
            plan[j] = x[j]
        return 1
    for j in range(n - 6):
        plan[j] = plan[j + 6]
    return 0


@njit(cache=True, nogil=True)
def mpc_step(t, theta, dtheta, quat, ee, p_ref):
    """``KoopmanMPC.step`` whole, the QP solved by daqp in the same call: 1 the plan is the QP's, 0 the QP failed (the
    plan shifted), -1 non-finite QP data (nothing solved). The torque is the plan's first 6."""
    if not mpc_linear_term(t, theta, dtheta, quat, ee, p_ref):
        return -1
    return _qp_plan(t)


@njit(cache=True, nogil=True)
def mpc_step_input(t, B, theta, dtheta, quat, ee, p_ref):
    """:func:`mpc_step` for B = B(z(k)) (d, 6) of the lifted z already in the z buffer: the maps and H (-2 where B is
    not finite), daqp's new H, then the step."""
    if not input_maps(t, B):
        return -2
    _qp_hessian(t)
    return mpc_step(t, theta, dtheta, quat, ee, p_ref)


@njit(cache=True, nogil=True)
def _sliding_terms(t, w, theta, dtheta):
    """The sliding laws' shared start: e = x_d - x (x_d in the work array), pushed, then xi D[e(k)] and xi D[e(k-1)]
    (``TFOTerms.push``, ``current``, ``delayed``). Returns the work array's e, current, delayed and bracket views."""
    x_d, e = w[W_XD:W_XD + 12], w[W_E:W_E + 12]
    for j in range(6):
        e[j] = x_d[j] - theta[j]
        e[6 + j] = x_d[6 + j] - dtheta[j]
    cur, dly = w[W_CUR:W_CUR + 12], w[W_DLY:W_DLY + 12]
    _push_and_sum(t, w, e, 0, cur)
    _push_and_sum(t, w, e, 1, dly)
    return e, cur, dly, w[W_BR:W_BR + 12]


@njit(cache=True, nogil=True)
def fosmc_torque(t, theta, dtheta, quat, ee, p_ref, u):
    """``DKFOSMC.step``: e = x_d - x, push, bracket = e + xi D[e(k)] - (I - K)(e + xi D[e(k-1)]), u = (CB)^+ bracket."""
    w = _f64(t[T_WORK], W_SIZE)
    _desired(t, w, quat, theta, ee, p_ref, w[W_XD:W_XD + 12])
    e, cur, dly, br = _sliding_terms(t, w, theta, dtheta)
    imk = _f64(t[T_IMK], 12)
    for j in range(12):
        br[j] = (e[j] + cur[j]) - imk[j] * (e[j] + dly[j])
    _dgemv(t[DGEMV], NOTRANS, 6, 12, t[T_GAIN], br.ctypes.data, u.ctypes.data)


@njit(cache=True, nogil=True)
def _solve_base(t, M, c, nrhs, ex, ints):
    """``np.linalg.solve(M[:6, :6], B)`` for B = M[:6, 6:] (nrhs 6) or [M[:6, 6:], c[:6]] (nrhs 7), as numpy solves it:
    dgesv on column-major copies; the solution (6, nrhs) row-major into ex[E_X:]. Returns dgesv's info (> 0:
    singular)."""
    a, b, x = ex[E_A:E_A + 36], ex[E_B:E_B + 42], ex[E_X:E_X + 42]
    for j in range(6):
        for i in range(6):
            a[i + 6 * j] = M[i, j]
            b[i + 6 * j] = M[i, 6 + j]
    if nrhs == 7:
        for i in range(6):
            b[36 + i] = c[i]
    ints[0], ints[1], ints[2], ints[3], ints[4] = 6, nrhs, 6, 6, 0
    _dgesv(t[DGESV], ints.ctypes.data, a.ctypes.data, ints.ctypes.data + 40, b.ctypes.data)
    for i in range(6):
        for j in range(nrhs):
            x[nrhs * i + j] = b[i + 6 * j]
    return ints[4]


@njit(cache=True, nogil=True)
def exp_torque(t, M, J, c, quat, theta, dtheta, ee, p_ref, u):
    """``ExpCTFOSMC.step`` after its pinocchio calls (M: the nominal mass matrix, J: the EE frame's Jacobian (6, 12),
    world-aligned, c: the nonlinear effects at the measured v): x_d from the explicit J_g
    (``robot.generalized_jacobian``: J[:3, 6:] - J[:3, :6] Hb^-1 Hbm) where t[T_EXPLICIT], else from the DEN's Psi;
    e = x_d - x; the fractional terms; v_dot = G^+ [K_v e - drift theta_dot + xi D[e(k)] - (I - K) xi D[e(k-1)]];
    (H*, c*) of eq. 33 (``computed_torque_terms``); u = H* v_dot + c*. Returns 0, or 1 / 2 where the J_g / the
    torque's Hb was singular."""
    w, ex, ints = _f64(t[T_WORK], W_SIZE), _f64(t[T_EXP], E_SIZE), _i64(t[T_EXP_INT], 11)
    x, C, x_d = ex[E_X:E_X + 42], ex[E_C:E_C + 36], w[W_XD:W_XD + 12]
    if t[T_EXPLICIT]:
        if _solve_base(t, M, c, 6, ex, ints) != 0:
            return 1
        _dgemm(t[DGEMM], NOTRANS, NOTRANS, 3, 6, 6, J.ctypes.data, 12, x.ctypes.data, 6, C.ctypes.data)
        jac = w[W_JAC:W_JAC + 18]
        for i in range(3):
            for j in range(6):
                jac[6 * i + j] = J[i, 6 + j] - C[6 * i + j]
        _desired_at(t, w, theta, ee, p_ref, x_d)
    else:
        _desired(t, w, quat, theta, ee, p_ref, x_d)
    e, cur, dly, br = _sliding_terms(t, w, theta, dtheta)
    drift, vdot = ex[E_T12:E_T12 + 12], ex[E_VDOT:E_VDOT + 6]
    _dgemv(t[DGEMV], NOTRANS, 12, 6, t[T_DRIFT], dtheta.ctypes.data, drift.ctypes.data)
    kv, imk = _f64(t[T_KV], 12), _f64(t[T_IMK], 12)
    for j in range(12):
        br[j] = kv[j] * e[j] - drift[j] + cur[j] - imk[j] * dly[j]
    _dgemv(t[DGEMV], NOTRANS, 6, 12, t[T_GAIN], br.ctypes.data, vdot.ctypes.data)
    if _solve_base(t, M, c, 7, ex, ints) != 0:
        return 2
    hbm = M.ctypes.data + 6 * 8                 # M[:6, 6:] (6 float64s in), row stride 12
    _dgemm(t[DGEMM], TRANS, NOTRANS, 6, 6, 6, hbm, 12, x.ctypes.data, 7, C.ctypes.data)
    H, cv, hv = ex[E_H:E_H + 36], ex[E_CV:E_CV + 6], ex[E_HV:E_HV + 6]
    for i in range(6):
        for j in range(6):
            H[6 * i + j] = M[6 + i, 6 + j] - C[6 * i + j]
    _dgemv_ld(t[DGEMV], TRANS, 6, 6, hbm, 12, x.ctypes.data + 6 * 8, 7, cv.ctypes.data)   # x[:, 6]
    for j in range(6):
        cv[j] = c[6 + j] - cv[j]
    _dgemv(t[DGEMV], NOTRANS, 6, 6, H.ctypes.data, vdot.ctypes.data, hv.ctypes.data)
    for j in range(6):
        u[j] = hv[j] + cv[j]
    return 0


@njit(cache=True, nogil=True)
def lift(t, theta, dtheta):
    """``ExportedDKN.lift`` into the z buffer (a model whose input matrix is taken at z before the targets)."""
    _lift(t, t[T_LIFT], theta, dtheta, _f64(t[T_ZR], t[T_D]))


@njit(cache=True, nogil=True)
def _input_matrix(t, o, z, B):
    """``ExportedDKN.input_matrix``: B(z) = B + G(theta), G the float32 tanh MLP of z[:6] (``_mlp_np``: W h + b, numpy's
    tanh after every layer but the last), added to the float64 B. ``t[o:]`` = [x, n_layers, (W, rows, cols, b, out) *
    n]."""
    x = _f32(t[o], 6)
    for j in range(6):
        x[j] = np.float32(z[j])
    n, h = t[o + 1], t[o]
    for i in range(n):
        w, rows, cols, b, out = t[o + 2 + 5 * i], t[o + 3 + 5 * i], t[o + 4 + 5 * i], t[o + 5 + 5 * i], t[o + 6 + 5 * i]
        _sgemv(t[SGEMV], NOTRANS, rows, cols, w, h, out)
        _bias(out, b, rows)
        if i < n - 1:
            _loop1(t, TANH_F32, out, 4, out, 4, rows)
        h = out
    d = t[T_D]
    g, b0 = _f32(h, 6 * d), _f64(t[T_B0], 6 * d)
    for i in range(d):
        for j in range(6):
            B[i, j] = b0[6 * i + j] + np.float64(g[6 * i + j])


@njit(cache=True, nogil=True)
def input_maps(t, B):
    """``CondensedMPC.set_input(B)`` for B = B(z(k)) (d, 6): the blocks C A^k B, Su, H = 2 (Su' Qbar Su + Rbar) made
    symmetric into the H buffer, the map M = [F_z, -G] into the M buffer. False where B is not finite. Where the table
    has the model's input network (t[T_GNET]), B is first written here: B(z) of the z in the z buffer."""
    d, hz = t[T_D], t[T_NP]
    if t[T_GNET]:
        _input_matrix(t, t[T_GNET], _f64(t[T_ZR], d), B)
    total = 0.0
    for i in range(d):
        for j in range(6):
            total += B[i, j]
    if not math.isfinite(total):
        return False
    blocks = _f64(t[T_BLOCKS], (hz + 1) * 72)          # C A^k B (12, 6) for k < Np, then the zero block
    for k in range(hz):
        _dgemm(t[DGEMM], NOTRANS, NOTRANS, 12, 6, d, t[T_CP] + 8 * 12 * d * k, d, B.ctypes.data, 6,
               t[T_BLOCKS] + 8 * 72 * k)
    rows, cols = 12 * hz, 6 * hz
    su, suq, q = _f64(t[T_SU], rows * cols), _f64(t[T_SUQ], cols * rows), _f64(t[T_Q], rows)
    for i in range(hz):
        for j in range(hz):
            blk = 72 * (i - j if i >= j else hz)
            for a in range(12):
                for b in range(6):
                    su[(12 * i + a) * cols + 6 * j + b] = blocks[blk + 6 * a + b]
    for c in range(cols):
        for r in range(rows):
            suq[c * rows + r] = su[r * cols + c] * q[r]
    h, hs, rbar = _f64(t[T_HRAW], cols * cols), _f64(t[T_H], cols * cols), _f64(t[T_RBAR], cols * cols)
    _dgemm(t[DGEMM], NOTRANS, NOTRANS, cols, cols, rows, t[T_SUQ], rows, t[T_SU], cols, t[T_HRAW])
    for j in range(cols * cols):
        h[j] = 2.0 * (h[j] + rbar[j])
    for i in range(cols):
        for j in range(cols):
            hs[i * cols + j] = 0.5 * (h[i * cols + j] + h[j * cols + i])
    fr = _f64(t[T_FR], cols * rows)
    for j in range(cols * rows):
        fr[j] = 2.0 * suq[j]
    fz = _f64(t[T_FZ], cols * d)
    _dgemm(t[DGEMM], NOTRANS, NOTRANS, cols, d, rows, t[T_FR], rows, t[T_SX], d, t[T_FZ])
    m = _f64(t[T_M], cols * (d + 12))
    for c in range(cols):
        for j in range(d):
            m[c * (d + 12) + j] = fz[c * d + j]
        for a in range(12):
            g = fr[c * rows + a]
            for i in range(1, hz):
                g += fr[c * rows + 12 * i + a]
            m[c * (d + 12) + d + a] = -g
    return True


@njit(cache=True, nogil=True)
def psi(t, quat, theta, out):
    """``ExportedDEN.psi`` into ``out`` (18,): Psi (3, 6) row by row, in float64 as the export returns it."""
    p = _f32(_psi(t, t[T_DEN], quat, theta), 18)
    for j in range(18):
        out[j] = np.float64(p[j])


@njit(cache=True, nogil=True)
def _psi_of(t, quat, theta):
    """Psi alone (the loop benchmark's split of a kernel)."""
    return _psi(t, t[T_DEN], quat, theta)


@njit(cache=True, nogil=True)
def _lift_of(t, theta, dtheta, z):
    """The lift alone into ``z`` (the loop benchmark's split)."""
    _lift(t, t[T_LIFT], theta, dtheta, z)


def warm() -> None:
    """Every kernel compiled, or loaded from numba's cache, for the argument types a controller's step passes
    (contiguous float64 vectors; a process pays this once, at its first compiled controller)."""
    vec, tab = types.float64[::1], types.int64[::1]
    for kernel, sig in ((mpc_linear_term, (tab, vec, vec, vec, vec, vec)),
                        (fosmc_torque, (tab, vec, vec, vec, vec, vec, vec)), (lift, (tab, vec, vec)),
                        (input_maps, (tab, types.float64[:, ::1])), (mpc_step, (tab, vec, vec, vec, vec, vec)),
                        (mpc_step_input, (tab, types.float64[:, ::1], vec, vec, vec, vec, vec)),
                        (exp_torque, (tab, types.float64[:, ::1], types.float64[:, ::1], vec, vec, vec, vec, vec, vec,
                                      vec)),
                        (psi, (tab, vec, vec, vec)), (_psi_of, (tab, vec, vec)),
                        (_lift_of, (tab, vec, vec, vec))):
        kernel.compile(sig)


def _offsets(*sizes: int) -> tuple[int, ...]:
    """Where each of consecutive blocks of ``sizes`` starts, and the total (the last entry)."""
    return tuple(int(v) for v in np.concatenate([[0], np.cumsum(sizes)]))


# the table's slots, one int64 each, after the BLAS addresses and numpy's loops (the unpacking fails at import if a
# name is added without its slot)
_SLOTS_AT = len(_NAMES) + len(_LOOPS)
(T_WORK, T_D, T_ZR, T_LIFTED, T_LIFT, T_DEN, T_TFO, T_C, T_M, T_F, T_NF, T_MEM, T_RING, T_POS, T_WR, T_XI, T_IMK,
 T_GAIN, T_NP, T_CP, T_BLOCKS, T_SU, T_SUQ, T_Q, T_HRAW, T_H, T_RBAR, T_FR, T_FZ, T_SX,
 T_QP_UPDATE, T_QP_SOLVE, T_QP_WORK, T_QP_PROB, T_QP_RES, T_QP_X, T_QP_SOLVED, T_QP_SENSE0, T_PLAN,
 T_EXP, T_EXP_INT, T_KV, T_DRIFT, T_EXPLICIT, T_GNET, T_B0, T_JAC_GIVEN,
 T_LOOP) = range(_SLOTS_AT, _SLOTS_AT + 48)
T_HEAD = T_LOOP + 7              # T_LOOP: a numpy loop's operand addresses, length and strides (``_loop1``, ``_loop2``)
# the float64 work array: kp, dT, lambda, J (3 x 6), the reference layer's G = J J' (3 x 3), G^-1 (p_ref - p_e) (3)
# and theta_dot_d (6), and
# the 12-vectors e, D[e(k)], D[e(k-1)], the bracket, x_d, |e| and |e|^lambda
W_KP, W_DT, W_LAM, W_JAC, W_G, W_W3, W_DTH, W_E, W_CUR, W_DLY, W_BR, W_XD, W_ABS, W_POW, W_SIZE = _offsets(
    1, 1, 1, 18, 9, 3, 6, 12, 12, 12, 12, 12, 12, 12)
# Exp-CTFOSMC's float64 work (``exp_torque``): dgesv's A (6 x 6) and B (6 x 7), the solution (6 x 7), a product
# (6 x 6), the drift term (12), v_dot (6), H* (6 x 6), c* (6) and H* v (6)
E_A, E_B, E_X, E_C, E_T12, E_VDOT, E_H, E_CV, E_HV, E_SIZE = _offsets(36, 42, 42, 36, 12, 6, 36, 6, 6)


# -- the Python side: a controller's table, built once from its own numpy objects ------------------------------

def _addr(a: np.ndarray) -> int:
    assert a.flags.c_contiguous, "a compiled step reads C-contiguous buffers"
    return a.ctypes.data


class Table:
    """The int64 table a kernel reads (BLAS addresses, sizes, the addresses of the arrays it works on) and the arrays
    themselves, kept alive here."""

    def __init__(self):
        self.slots = np.zeros(T_HEAD, np.int64)
        self.slots[:len(_NAMES)] = blas()
        self.slots[len(_NAMES):len(_NAMES) + len(_LOOPS)] = loops()
        self.lifts = False
        self.keep: list[np.ndarray] = []
        self.work = np.zeros(W_SIZE)
        self.set(T_WORK, self.work)

    def set(self, slot: int, value) -> None:
        if isinstance(value, np.ndarray):
            self.keep.append(value)
            value = _addr(value)
        self.slots[slot] = int(value)

    def extend(self, values: list) -> int:
        """Append a section (arrays become their addresses); its offset."""
        at = len(self.slots)
        self.keep += [v for v in values if isinstance(v, np.ndarray)]
        self.slots = np.concatenate([self.slots, np.array([_addr(v) if isinstance(v, np.ndarray) else int(v)
                                                           for v in values], np.int64)])
        return at

    def den(self, den) -> None:
        """The DEN export's section (its folded first layer, its layers and work arrays)."""
        x, hidden, tmp = den._bufs
        layers = [v for (W, b), out in zip(den._layers, hidden) for v in (W, W.shape[0], W.shape[1], b, out)]
        self.set(T_DEN, self.extend([x, tmp, len(den._layers), *layers]))

    def lift(self, dkn) -> bool:
        """The ReLU DKN's section; False for a model the kernels cannot lift (it lifts itself)."""
        from ffsr.learn.export import ExportedDKN

        if not isinstance(dkn, ExportedDKN) or dkn.activation != "relu" or not len(dkn.w_in):
            return False
        x, outs, tmp = dkn._bufs
        blocks = [v for W, b in zip(dkn.w_blocks, dkn.b_blocks) for v in (W, W.shape[0], W.shape[1], b, 0)]
        self.set(T_LIFT, self.extend([x, tmp, len(dkn.w_blocks), dkn._W0, dkn._W0.shape[0], dkn._W0.shape[1], dkn._b0,
                                      outs[0], *blocks, dkn.w_out, dkn.w_out.shape[0], dkn.w_out.shape[1], 0, outs[-1]]))
        return True

    def input_network(self, dkn) -> np.ndarray | None:
        """B(z)'s section: its input network (float32 layers) and B, and the (d, 6) buffer the kernels write B(z)
        into (returned); None where the model has no such network (its B(z) comes from its own numpy code)."""
        from ffsr.learn.export import ExportedDKN

        if not isinstance(dkn, ExportedDKN) or not dkn.g_weights or any(
                W.dtype != np.float32 or b.dtype != np.float32 for W, b in zip(dkn.g_weights, dkn.g_biases)):
            return None
        layers = [v for W, b in zip(dkn.g_weights, dkn.g_biases)
                  for v in (np.ascontiguousarray(W), W.shape[0], W.shape[1], np.ascontiguousarray(b),
                            np.zeros(W.shape[0], np.float32))]
        self.set(T_GNET, self.extend([np.zeros(6, np.float32), len(dkn.g_weights), *layers]))
        self.set(T_B0, np.ascontiguousarray(dkn.B, float))
        out = np.zeros((dkn.d, 6))
        self.keep.append(out)
        return out

    def reference(self, reference) -> None:
        self.work[W_KP], self.work[W_DT] = reference.kp, reference.dt

    def fractional(self, tfo) -> None:
        """The fractional memory's ring (refreshed by :meth:`ring` after each reset) and its weights."""
        self.work[W_LAM] = tfo.lam
        m = tfo.memory
        self.set(T_WR, m._wr)
        self.set(T_XI, np.ascontiguousarray(tfo.xi, float))
        self.set(T_RING, m.n)
        self.ring(tfo)

    def input_maps(self, mpc) -> np.ndarray:
        """The buffers of ``CondensedMPC.set_input`` for a state-dependent input matrix: what depends on A and C
        (C A^k, Sx, the weights) read from ``mpc``, what depends on B written by :func:`input_maps`; returns
        the H buffer (the QP takes it each step) and points the f map at the M buffer."""
        hz, d = mpc.layout.horizon, mpc.A.shape[0]
        rows, cols = 12 * hz, 6 * hz
        self.set(T_NP, hz)
        for slot, a in ((T_CP, np.ascontiguousarray(mpc._CP)), (T_Q, np.ascontiguousarray(mpc._q, float)),
                        (T_RBAR, np.ascontiguousarray(mpc._R, float)), (T_SX, np.ascontiguousarray(mpc.Sx)),
                        (T_BLOCKS, np.zeros((hz + 1) * 72)), (T_SU, np.zeros(rows * cols)),
                        (T_SUQ, np.zeros(cols * rows)), (T_HRAW, np.zeros(cols * cols)), (T_FR, np.zeros(cols * rows)),
                        (T_FZ, np.zeros(cols * d)), (T_M, np.zeros(cols * (d + 12)))):
            self.set(slot, a)
        H = np.zeros((cols, cols))
        self.set(T_H, H)
        return H

    def daqp(self, qp, plan: np.ndarray) -> None:
        """The QP solved in the kernel (``mpc_step``) by ``qp`` (a ``compiled_qp.KernelDAQP``): the kernel writes f into
        its f buffer, reads its solution and keeps the plan in ``plan``."""
        update, solve = qp.function_addresses()
        for slot, value in ((T_QP_UPDATE, update), (T_QP_SOLVE, solve), (T_QP_WORK, qp.work), (T_QP_PROB, qp.problem),
                            (T_QP_RES, qp.result), (T_QP_X, qp.x), (T_QP_SOLVED, qp.solved),
                            (T_QP_SENSE0, qp.setup_sense), (T_F, qp.f), (T_PLAN, plan)):
            self.set(slot, value)

    def exp(self, own_kv: np.ndarray, drift: np.ndarray, gain: np.ndarray, explicit: bool) -> None:
        """Exp-CTFOSMC's gains and buffers (``exp_torque``); ``explicit``: J_g from the nominal model, else the DEN's
        Psi."""
        for slot, a in ((T_KV, own_kv), (T_DRIFT, drift), (T_GAIN, gain)):
            self.set(slot, np.ascontiguousarray(a, float))
        self.set(T_EXP, np.zeros(E_SIZE))
        self.set(T_EXP_INT, np.zeros(11, np.int64))
        self.set(T_EXPLICIT, int(explicit))

    def sync(self, tfo) -> None:
        """The numpy memory's position after a compiled push (its buffer is the one the kernel wrote)."""
        tfo.memory._p = int(self.slots[T_POS])

    def ring(self, tfo) -> None:
        """The memory's buffer after a reset (``FractionalMemory.reset`` makes a new one) and its position."""
        self.mem = tfo.memory._buf
        self.slots[T_MEM] = _addr(self.mem)
        self.slots[T_POS] = tfo.memory._p


def compilable_reference(reference, corrected: bool = False) -> bool:
    """The reference layer's Jacobian model is a DEN export (the kernels compute its Psi) and it adapts nothing, or
    the caller applies its correction (``corrected``: the MPCs hand the kernel Psi + Delta)."""
    from ffsr.learn.export import ExportedDEN

    return isinstance(reference.model, ExportedDEN) and (corrected or reference.correction is None)
