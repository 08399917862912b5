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


def test_a_run_that_grows_after_it_settled_is_lost_and_one_saturated_at_the_end_is_not_at_rest():
    """Reach time, the peak after it, the share of torques at the limit, and the outcome each implies (1 cm
    tolerance)."""
    from ffsr.metrics import outcome

    dt = 0.1
    err = np.r_[np.linspace(0.2, 0.005, 20), np.full(30, 0.005), np.linspace(0.005, 0.3, 30), np.full(20, 0.3)]
    res = fake_episode(err, dt)
    res.u_cmd[70:, 0, 0] = 9.0                         # joint 1 commanded beyond a 5 N m limit from step 70 on
    res.u[70:, 0, 0] = 5.0
    res.u[60:70, 0, 1] = -4.9                          # near the limit, not at it
    m = control_metrics(res, dt, final_window=1.0, torque_limit=5.0)
    assert m["reach_time"] == pytest.approx(1.9) and m["peak_after_reach"] == pytest.approx(0.3)
    assert m["saturation_first_second"] == 0.0 and m["saturation_final"] == pytest.approx(1 / 6)
    assert outcome(False, m["final_error"], m["peak_after_reach"], m["saturation_final"], 0.01) == "lost"
    never = control_metrics(fake_episode(np.full(50, 0.2), dt), dt)
    assert never["reach_time"] == float("inf") and np.isnan(never["peak_after_reach"])
    assert outcome(False, never["final_error"], never["peak_after_reach"], never["saturation_final"], 0.01) == "far"
    assert outcome(False, 0.004, 0.006, 0.1, 0.01) == "saturated"       # at the target, a joint at its limit
    assert outcome(False, 0.012, 0.02, 0.0, 0.01) == "offset"
    assert outcome(False, 0.01, 0.02, 0.0, 0.01) == "success"           # at the tolerance: in
    assert outcome(True, np.nan, np.nan, np.nan, 0.01) == "faulted"
