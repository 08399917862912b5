"""Error and effort metrics, numpy only (no torch): the learning tables and, later, the closed loop.

Every function takes arrays whose last axis is the vector whose norm is taken, time (or samples) on
the leading axes.
"""
from __future__ import annotations

import numpy as np


def rmse(err: np.ndarray) -> float:
    """Eq. 29: sqrt(mean_k ||eps(k)||^2) over all leading axes, eps the last axis."""
    err = np.asarray(err, float)
    return float(np.sqrt(np.mean(np.sum(err ** 2, axis=-1))))


# -- closed loop (Tables 5-6): functions of an EpisodeResult, robot b ------------------------------

def ee_error(result, b: int = 0) -> np.ndarray:
    """||p_ref(t_k) - p_e(t_k)|| (T,) [m]."""
    return np.linalg.norm(result.p_ref[:, b] - result.ee[:, b], axis=-1)


def saturated(result, torque_limit: float, b: int = 0) -> np.ndarray:
    """(T, 6) whether each joint's applied torque is at the limit ``torque_limit`` [N m] at each step (clipped by the
    plant, or held there by the controller's own bound)."""
    return np.abs(result.u[:, b]) >= torque_limit * (1.0 - 1e-9)


OUTCOMES = ("success", "offset", "far", "saturated", "lost", "faulted")
GOOD_OUTCOMES = ("success", "offset")                 # the run is at rest near the target
BAD_OUTCOMES = ("lost", "saturated", "far", "faulted")
COUNTED_OUTCOMES = ("lost", "saturated", "far")       # counted beside the faulted runs (n_<outcome>)
LOST_FACTOR = 5.0   # an error this many tolerances above the target is far from it


def outcome(failed: bool, final_error: float, peak_after_reach: float, saturation_final: float,
            tolerance: float) -> str:
    """What a closed-loop run did against the success ``tolerance`` [m] (the first that applies): ``faulted`` (a
    numerical fault stopped it), ``lost`` (it reached the settle band, then its error grew beyond LOST_FACTOR
    tolerances), ``saturated`` (a torque at the limit in the final window: the loop is not at rest),
    ``far`` (it ends beyond LOST_FACTOR tolerances), ``offset`` (it ends above the tolerance, within LOST_FACTOR),
    ``success``."""
    if failed:
        return "faulted"
    if np.isfinite(peak_after_reach) and peak_after_reach > LOST_FACTOR * tolerance:
        return "lost"
    if saturation_final > 0.0:
        return "saturated"
    if not final_error <= LOST_FACTOR * tolerance:
        return "far"
    return "success" if bool(reached(final_error, tolerance)) else "offset"


def outcome_of(metrics: dict, tolerance: float) -> str:
    """:func:`outcome` of a finished run's :func:`control_metrics`."""
    return outcome(False, metrics["final_error"], metrics["peak_after_reach"], metrics["saturation_final"], tolerance)


def box_excursion(theta: np.ndarray, centre: np.ndarray, half_range: np.ndarray) -> np.ndarray:
    """The largest |theta_j - centre_j| / half_range_j over the joints (last axis): 1 = the edge of the box."""
    return np.max(np.abs((np.asarray(theta, float) - centre) / half_range), axis=-1)


def reached(final_error, tolerance: float):
    """Success: the mean EE error over the final window at or below ``tolerance`` [m] (NaN, a failed run: never)."""
    return np.asarray(final_error) <= tolerance


SETTLE_BAND = 0.01   # [m] settling_time's band, and the cases' success tolerance for their outcome


def control_metrics(result, dt: float, b: int = 0, settle_band: float = SETTLE_BAND, final_window: float = 1.0,
                    torque_limit: float = np.inf) -> dict:
    """The case metrics of robot b (docs/control.md):

    rmse [m] (eq. 29 over every step); itse = sum_k k ||e_k||^2 (eq. 34, time counted in steps, the
    paper's scale) and itse_seconds = sum_k t_k ||e_k||^2 dT [m^2 s^2]; isci = sum_k ||u_k||^2 of the
    applied torque [N^2 m^2]; attitude_disturbance = sum_k ||omega_0(k)||^2 [rad^2/s^2]; initial_error
    ||e_0|| [m]; final_error:
    mean ||e|| over the last ``final_window`` s [m]; settling_time: the time after which ||e|| stays
    below ``settle_band`` [s] (inf if it never does); isci_first_second: ISCI over the first second (the
    early effort the paper compares); reach_time: the first time ||e|| is below ``settle_band`` [s] (inf if never)
    and peak_after_reach the largest ||e|| from then on [m] (NaN if never): a run that grows after it settled;
    saturation_first_second and saturation_final: the share of the joint torques at the limit ``torque_limit``
    [N m] in the first second and in the final window [-]; controller time per step [ms].
    """
    e = ee_error(result, b)
    k = np.arange(len(e))
    t = result.t - result.t[0]
    below = e < settle_band
    if below[-1]:
        first_bad = np.flatnonzero(~below)
        settling = float(t[first_bad[-1] + 1]) if len(first_bad) else 0.0
    else:
        settling = float("inf")
    n_final = max(1, int(round(final_window / dt)))
    n_first = max(1, int(round(1.0 / dt)))
    ms = 1e3 * result.controller_time[:, b]
    reached_at = np.flatnonzero(below)
    at_limit = saturated(result, torque_limit, b)
    return {"rmse": rmse(e[:, None]), "itse": float(np.sum(k * e ** 2)),
            "itse_seconds": float(np.sum(t * e ** 2) * dt),
            "isci": float(np.sum(result.u[:, b] ** 2)),
            "isci_first_second": float(np.sum(result.u[:n_first, b] ** 2)),
            "attitude_disturbance": float(np.sum(result.base_omega[:, b] ** 2)),
            "initial_error": float(e[0]), "final_error": float(np.mean(e[-n_final:])), "settling_time": settling,
            "reach_time": float(t[reached_at[0]]) if len(reached_at) else float("inf"),
            "peak_after_reach": float(np.max(e[reached_at[0]:])) if len(reached_at) else float("nan"),
            "saturation_first_second": float(np.mean(at_limit[:n_first])),
            "saturation_final": float(np.mean(at_limit[-n_final:])),
            "solve_ms_mean": float(np.mean(ms)), "solve_ms_p99": float(np.percentile(ms, 99)),
            "solve_ms_max": float(np.max(ms))}


def capture_metrics(result, dt: float, b: int, k_capture: int, band: float) -> dict:
    """After a grasp at step ``k_capture`` (the reference then holds the grasp point): peak_error [m] (largest
    EE error from then on), recovery_time [s] (from the grasp until the error stays below ``band``; inf if it
    never does), rmse_after [m], isci_after [N^2 m^2] (the applied torque from the grasp on),
    attitude_disturbance_after [rad^2/s^2] (sum ||omega_0||^2 from the grasp on), base_rotation [rad] (the
    largest rotation of the base from its attitude at the grasp), final_error [m] (the last step's)."""
    e = ee_error(result, b)[k_capture:]
    t = result.t[k_capture:] - result.t[k_capture]
    above = np.flatnonzero(e >= band)
    if not len(above):
        recovery = 0.0
    elif above[-1] == len(e) - 1:
        recovery = float("inf")
    else:
        recovery = float(t[above[-1] + 1])
    q = result.base_quat[k_capture:, b]
    cos_half = np.clip(np.abs(q @ q[0]), 0.0, 1.0)   # |<q_k, q_c>| = cos(angle / 2) of the relative rotation
    return {"peak_error": float(e.max()), "recovery_time": recovery, "rmse_after": rmse(e[:, None]),
            "isci_after": float(np.sum(result.u[k_capture:, b] ** 2)),
            "attitude_disturbance_after": float(np.sum(result.base_omega[k_capture:, b] ** 2)),
            "base_rotation": float(2.0 * np.arccos(cos_half).max()), "final_error": float(e[-1])}
