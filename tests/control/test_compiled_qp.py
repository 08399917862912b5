"""The daqp the kernels call (``ffsr.control.compiled_qp``) against daqp's own Python model (``DAQPBackend``): the
same solutions, iterations and failures, bit for bit, on random box QPs of the MPC's size, H changed on the way."""
import numpy as np
import pytest

from ffsr.control import compiled_qp
from ffsr.control.qp import DAQPBackend

pytestmark = pytest.mark.skipif(not compiled_qp.available(), reason=f"daqp {compiled_qp.ABI} (the known layout)")


def spd(rng, n):
    M = rng.standard_normal((n, n))
    return M @ M.T + n * np.eye(n)


@pytest.mark.parametrize("iter_limit", [20000, 3])
def test_the_kernel_daqp_is_daqps_own_model(iter_limit):
    rng = np.random.default_rng(7)
    n = 54
    H = spd(rng, n)
    lb, ub = -np.ones(n), np.ones(n)
    ours, theirs = compiled_qp.KernelDAQP(H, lb, ub, iter_limit), DAQPBackend(H, lb, ub, iter_limit)
    active, failed = 0, 0
    for k in range(200):
        if k % 40 == 20:
            H = spd(rng, n)
            ours.update_hessian(H)
            theirs.update_hessian(H)
        f = 40 * rng.standard_normal(n)
        a, b = ours.solve(f), theirs.solve(f)
        assert (a.ok, a.status, a.iterations) == (b.ok, b.status, b.iterations), k
        assert np.array_equal(a.U, b.U), k
        active += int(np.isclose(np.abs(a.U), 1).any())
        failed += int(not a.ok)
    assert active > 10                           # the box binds: the active set is exercised
    assert (failed > 0) == (iter_limit == 3)     # and the iteration limit, where it is low
