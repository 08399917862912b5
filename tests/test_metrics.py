"""Control metrics on hand-made episodes whose values are known in closed form."""
import numpy as np
import pytest

from ffsr.episode import EpisodeResult
from ffsr.metrics import control_metrics, rmse


def fake_episode(err: np.ndarray, dt: float, u: float = 0.0, omega: float = 0.0) -> EpisodeResult:
    """An episode whose EE error along x is err (T,), constant torque u and base rate omega."""
    T = len(err)
    z = lambda n: np.zeros((T, 1, n))  # noqa: E731
    ee = z(3)
    ee[:, 0, 0] = err
    return EpisodeResult(t=np.arange(T) * dt, theta=z(6), dtheta=z(6), base_position=z(3), base_quat=z(4),
                         base_velocity=z(3), base_omega=np.full((T, 1, 3), omega), ee=ee, p_ref=z(3),
                         dtheta_ref=z(6), u_cmd=np.full((T, 1, 6), u), u=np.full((T, 1, 6), u), disturbance=z(6),
                         momentum=z(6), controller_time=np.full((T, 1), 2e-4))


def test_exponential_decay():
    dt, tau, e0 = 0.01, 0.5, 0.2
    t = np.arange(2000) * dt
    m = control_metrics(fake_episode(e0 * np.exp(-t / tau), dt, u=1.0, omega=0.1), dt)
    # sum_k k dt e0^2 exp(-2 k dt / tau) dt ~ e0^2 tau^2 / 4 for a long run
    assert m["itse_seconds"] == pytest.approx(e0 ** 2 * tau ** 2 / 4, rel=0.02)
    assert m["itse"] == pytest.approx(m["itse_seconds"] / dt ** 2, rel=1e-9)
    assert m["settling_time"] == pytest.approx(tau * np.log(e0 / 0.01), abs=dt)
    assert m["isci"] == pytest.approx(2000 * 6.0) and m["attitude_disturbance"] == pytest.approx(2000 * 3 * 0.01)
    assert m["rmse"] == pytest.approx(e0 * np.sqrt(tau / (2 * 20.0)), rel=0.02)
    assert m["final_error"] < 1e-15 and m["solve_ms_mean"] == pytest.approx(0.2)


def test_never_settling_and_rmse_of_constant():
    m = control_metrics(fake_episode(np.full(300, 0.05), 0.01), 0.01)
    assert m["settling_time"] == float("inf") and m["rmse"] == pytest.approx(0.05)
    assert rmse(np.array([[3.0, 4.0]])) == 5.0


def test_settles_after_the_last_excursion():
    err = np.r_[np.full(10, 0.1), np.full(10, 0.0), np.full(5, 0.02), np.zeros(100)]
    assert control_metrics(fake_episode(err, 0.1), 0.1)["settling_time"] == pytest.approx(2.5)
