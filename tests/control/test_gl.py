"""GL weights against the binomial closed form, the operator against the closed-form fractional integral."""
import numpy as np
import pytest
from scipy.special import binom, gamma

from ffsr.control.gl import FractionalMemory, TFOTerms, gl_weights, signed_power


@pytest.mark.parametrize("r", [-0.5, 0.5, 1.0, -1.3])
def test_weights_are_the_signed_binomials(r):
    j = np.arange(40)
    assert np.allclose(gl_weights(r, 39), (-1.0) ** j * binom(r, j), rtol=1e-12, atol=1e-15)


def test_order_one_is_the_backward_difference():
    assert np.allclose(gl_weights(1.0, 5), [1, -1, 0, 0, 0, 0])


@pytest.mark.parametrize("n", [0, 1, 2])
def test_fractional_integral_of_t_power_n(n):
    """D^-0.5 t^n = Gamma(n + 1) / Gamma(n + 1.5) t^(n + 0.5); GL converges at first order in dT."""
    r, t_end = -0.5, 1.0
    errs = []
    for dt in (4e-3, 2e-3, 1e-3):
        steps = int(round(t_end / dt))
        mem = FractionalMemory(r, steps, dt, 1)
        for k in range(steps + 1):
            mem.push(np.array([(k * dt) ** n]))
        exact = gamma(n + 1) / gamma(n + 1 - r) * t_end ** (n - r)
        errs.append(abs(mem.value(0)[0] - exact) / exact)
    assert errs[-1] < 2e-2
    assert 1.6 < errs[0] / errs[1] < 2.5 and 1.6 < errs[1] / errs[2] < 2.5  # first order


def test_lag_one_is_the_previous_sample_and_memory_is_finite():
    mem = FractionalMemory(-0.5, 3, 0.01, 2)
    w = gl_weights(-0.5, 3) * 0.01 ** 0.5
    ys = [np.array([k + 1.0, -(k + 1.0)]) for k in range(6)]
    for y in ys:
        mem.push(y)
    newest_first = np.array(ys[::-1])
    assert np.allclose(mem.value(0), w @ newest_first[:4])
    assert np.allclose(mem.value(1), w @ newest_first[1:5])  # y(k-1) .. y(k-4): memory 3, one step back


def test_zero_before_the_start():
    mem = FractionalMemory(-0.5, 100, 0.01, 1)
    mem.push(np.array([2.0]))
    assert mem.value(0)[0] == pytest.approx(2.0 * 0.1) and mem.value(1)[0] == 0.0


def test_ahead_continues_the_same_sum():
    rng = np.random.default_rng(0)
    a, b = FractionalMemory(-0.5, 20, 0.01, 3), FractionalMemory(-0.5, 20, 0.01, 3)
    past, future = rng.normal(size=(30, 3)), rng.normal(size=(4, 3))
    for y in past:
        a.push(y), b.push(y)
    ahead = a.ahead(future)
    expect = [b.value(0)]
    for y in future:
        b.push(y)
        expect.append(b.value(0))
    assert np.allclose(ahead, expect)


def test_signed_power_and_tfo_terms(ctrl):
    assert np.allclose(signed_power(np.array([-8.0, 0.0, 8.0]), 1 / 3), [-2.0, 0.0, 2.0])
    xi = np.r_[np.full(6, 5.0), np.full(6, 0.05)]
    t = TFOTerms(ctrl.fractional.replace(xi=xi, alpha=0.5, lam=0.6, gl_memory=10), 0.01)
    e = np.linspace(-1, 1, 12)
    t.push(e)
    assert np.allclose(t.current(), xi * 0.1 * signed_power(e, 0.6)) and np.allclose(t.delayed(), 0.0)
