"""Online self-learning (docs/adaptation.md): recursive least squares against systems whose answer is known,
each guard with an injected fault, the MPC's rebuilt maps against a fresh build, and the study's stage."""
import numpy as np
import pandas as pd
import pytest

from ffsr import artifacts
from ffsr.config import AdaptSettings
from ffsr.control.qp import CondensedMPC
from ffsr.control.registry import ControllerSettings
from ffsr.learn.adaptive import JacobianCorrection, RLSModel, spectral_radius
from ffsr.record import entity_paths, verify
from tests.stage_utils import group

U_MAX = 5.0


@pytest.fixture(scope="module")
def s() -> AdaptSettings:
    return group(ControllerSettings, "control_case1").adaptation.replace(adapt="rls")


def stable_system(d: int, rho: float, seed: int):
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.normal(size=(d, d)))
    A = Q @ np.diag(rng.uniform(-rho, rho, d)) @ Q.T
    A *= rho / spectral_radius(A)
    return A, rng.normal(size=(d, 6)) * 0.1


def feed(learner: RLSModel, A: np.ndarray, B: np.ndarray, n: int, seed: int, u_scale: float = 1.0):
    rng = np.random.default_rng(seed)
    published = []
    for _ in range(n):
        z, u = rng.normal(size=A.shape[0]), rng.uniform(-u_scale, u_scale, 6)
        learner.observe(z, u, A @ z + B @ u)
        c = learner.candidate()
        if c is not None:
            published.append(c)
    return published


def test_rls_equals_the_batch_regularised_least_squares_and_learns_a_known_system(s):
    """Noise-free transitions of (A, B) from a wrong start: [A B] equals the batch least squares with the same
    exponential weights and the prior's weight R_0 (computed here independently), and lies near the truth."""
    A, B = stable_system(8, 0.95, 0)
    A0, B0 = stable_system(8, 0.9, 1)
    learner = RLSModel(A0, B0, s, U_MAX)
    rng = np.random.default_rng(2)
    rs, ys = [], []
    for _ in range(2000):
        z, u = rng.normal(size=8), rng.uniform(-1, 1, 6)
        learner.observe(z, u, A @ z + B @ u)
        rs.append(np.r_[z, u])
        ys.append(A @ z + B @ u)
        learner.candidate()
    learner.rls.refresh()
    r, y = np.array(rs), np.array(ys)
    w = s.forgetting ** np.arange(len(r))[::-1]
    R0 = np.eye(14) / s.covariance_init
    theta0 = np.hstack([A0, B0]).T
    batch = np.linalg.solve(R0 + (r * w[:, None]).T @ r, R0 @ theta0 + (r * w[:, None]).T @ y)
    assert np.allclose(learner.theta, batch, atol=1e-9)
    assert np.abs(learner.A - A).max() < 1e-2 and np.abs(learner.B - B).max() < 1e-2   # the prior still pulls
    assert learner.counts.published > 0


def test_b_alone_adapts_with_a_kept(s):
    A, B = stable_system(8, 0.95, 30)
    learner = RLSModel(A, B * 0.5, s.replace(adapt="rls_input"), U_MAX)
    feed(learner, A, B, 2000, 31)
    assert learner.A is learner.A0 and np.abs(learner.B - B).max() < 1e-2


def test_rls_stays_at_the_model_that_explains_the_data(s):
    A, B = stable_system(8, 0.95, 3)
    learner = RLSModel(A, B, s, U_MAX)
    feed(learner, A, B, 200, 4)
    assert np.allclose(learner.A, A, atol=1e-12) and np.allclose(learner.B, B, atol=1e-12)


def test_no_excitation_keeps_the_covariance_bounded(s):
    """A robot holding still: the same regressor over and over. Plain exponential forgetting would grow P as
    P / lambda along every unexcited direction (0.995^-5000 ~ 7e10); forgetting toward the prior keeps P at
    P_0 there and below P_0 / (1 - lambda) everywhere, and Theta at the model the data agree with."""
    A, B = stable_system(8, 0.95, 5)
    learner = RLSModel(A, B, s, U_MAX)
    z, u = np.ones(8), np.zeros(6)
    for _ in range(5000):
        learner.observe(z, u, A @ z)
    assert learner.counts.updates == 5000
    P = learner.P
    unexcited = np.linalg.svd(np.r_[z, u][None, :])[2][1:]        # directions orthogonal to the regressor
    assert np.allclose(unexcited @ P @ unexcited.T, s.covariance_init * np.eye(13), atol=1e-9)
    assert np.trace(P) <= np.trace(np.eye(14) * s.covariance_init) / (1 - s.forgetting)
    assert np.allclose(learner.rls.refresh(), np.hstack([A, B]).T, atol=1e-12)


def test_a_nan_measurement_is_counted_and_changes_nothing(s):
    A, B = stable_system(8, 0.95, 6)
    learner = RLSModel(A, B, s, U_MAX)
    feed(learner, A * 0.99, B, 20, 7)
    theta, P = learner.theta.copy(), learner.P.copy()
    z = np.ones(8)
    learner.observe(z, np.zeros(6), np.r_[np.nan, np.zeros(7)])
    learner.observe(np.r_[z[:-1], np.inf], np.zeros(6), z)
    assert learner.counts.faults == 2 and learner.counts.updates == 20
    assert np.array_equal(learner.theta, theta) and np.array_equal(learner.P, P)


def test_a_saturated_step_is_not_learned_from(s):
    A, B = stable_system(8, 0.95, 8)
    learner = RLSModel(A, B, s, U_MAX)
    learner.observe(np.ones(8), np.r_[U_MAX, np.zeros(5)], np.zeros(8))      # what was applied is unknown
    assert learner.counts.saturated == 1 and learner.counts.updates == 0
    assert np.array_equal(learner.A, A)


def test_an_update_that_would_make_a_unstable_is_rejected(s):
    """Transitions of an unstable system (rho 1.3): no candidate beyond the spectral bound is ever published;
    each rejected one restores [A B] and P to the last published model."""
    A, B = stable_system(8, 0.95, 9)
    learner = RLSModel(A, B, s, U_MAX)
    good = learner.theta.copy(), learner.P.copy()
    A_bad, _ = stable_system(8, 1.3, 10)
    rng = np.random.default_rng(11)
    for _ in range(300):
        z, u = rng.normal(size=8), rng.uniform(-1, 1, 6)
        learner.observe(z, u, A_bad @ z + B @ u)
        rejected = learner.counts.rejected
        c = learner.candidate()
        if c is not None:
            assert spectral_radius(c[0]) <= learner.rho_max
            good = learner.theta.copy(), learner.P.copy()
        elif learner.counts.rejected > rejected:
            assert np.array_equal(learner.theta, good[0]) and np.array_equal(learner.P, good[1])
    assert learner.counts.rejected > 0


def test_an_outlier_transition_is_skipped(s):
    """The grasp's impulse: one transition far off the running error is not used."""
    A, B = stable_system(8, 0.95, 12)
    learner = RLSModel(A, B, s, U_MAX)
    rng = np.random.default_rng(13)
    for _ in range(50):
        z, u = rng.normal(size=8), rng.uniform(-1, 1, 6)
        learner.observe(z, u, A @ z + B @ u + rng.normal(size=8) * 1e-3)
    R = learner.rls.R.copy()
    learner.observe(np.ones(8), np.zeros(6), A @ np.ones(8) + 10.0)
    assert learner.counts.outliers == 1 and np.array_equal(learner.rls.R, R)


def test_the_jacobian_correction_learns_a_constant_offset(s):
    """EE motion generated by J = Psi + Delta: the correction equals the exponentially weighted least squares
    of the EE velocity residual on the mean rates with the prior Delta = 0 (independently here), near Delta."""
    rng = np.random.default_rng(14)
    delta = rng.normal(size=(3, 6)) * 0.1
    psi = rng.normal(size=(3, 6)) * 0.5
    dt = 0.01
    learner = JacobianCorrection(s, dt)
    ee, rate = np.zeros(3), rng.normal(size=6)
    learner.observe(ee, rate, psi)
    rs, ys = [], []
    for _ in range(2000):
        new_rate = rng.normal(size=6)
        mean_rate = 0.5 * (rate + new_rate)
        ee_next = ee + dt * (psi + delta) @ mean_rate
        rs.append(mean_rate)
        ys.append((ee_next - ee) / dt - psi @ mean_rate)
        ee, rate = ee_next, new_rate
        learner.observe(ee, rate, psi)
    learner.rls.refresh()
    r, y = np.array(rs), np.array(ys)
    w = s.forgetting ** np.arange(len(r))[::-1]
    batch = np.linalg.solve(np.eye(6) / s.covariance_init + (r * w[:, None]).T @ r, (r * w[:, None]).T @ y)
    assert np.allclose(learner.delta, batch.T, atol=1e-9)
    assert np.abs(learner.delta - delta).max() < 0.05 * np.abs(delta).max()


def test_rebuilt_maps_equal_a_fresh_build():
    A, B = stable_system(10, 0.97, 15)
    A2, B2 = stable_system(10, 0.9, 16)
    C = np.random.default_rng(17).normal(size=(12, 10))
    q, R = np.full(12, 2.0), np.full(6, 0.01)
    m = CondensedMPC(A, B, C, 5, q, 10 * q, R, U_MAX)
    m.set_model(A2, B2)
    fresh = CondensedMPC(A2, B2, C, 5, q, 10 * q, R, U_MAX)
    for name in ("Sx", "Su", "H", "M", "F_z", "G"):
        assert np.allclose(getattr(m, name), getattr(fresh, name), rtol=1e-12, atol=1e-12), name


class LinearModel:
    """A lifted model without lifting: z = x (12), z+ = A z + B u."""

    state_dependent_input = False

    def __init__(self, A, B):
        self.A, self.B, self.C = A, B, np.eye(12)

    @property
    def d(self) -> int:
        return 12

    def lift(self, x):
        return np.asarray(x, float)

    def input_matrix(self, z):
        return self.B


class ConstantJacobian:
    def __init__(self, J):
        self.J = J

    def psi(self, quat, theta):
        return self.J


def joint_plant(dt: float, scale: float):
    """Six decoupled double integrators of inertia ``scale`` kg m^2: x = [theta, dtheta]."""
    A = np.block([[np.eye(6), dt * np.eye(6)], [np.zeros((6, 6)), np.eye(6)]])
    B = np.vstack([0.5 * dt * dt * np.eye(6), dt * np.eye(6)]) / scale
    return A, B


def test_the_adaptive_mpc_publishes_stable_models_and_restarts_from_the_trained_one(s):
    """TFO-MPC with controller.adapt=rls, its model 1 kg m^2 double integrators, on a plant twice as heavy:
    it publishes updates within the spectral bound, its input matrix moves toward the plant's, the Jacobian
    learner sees every step; reset() returns to the trained model."""
    from ffsr.control.joint_reference import LearnedJacobianReference
    from ffsr.control.tfo_mpc import TFOMPC
    from ffsr.interfaces import Measurement, ReferenceSample
    ctrl = group(ControllerSettings, "control_case1").replace(qp_solver="daqp", adapt="rls")
    dt = 0.01
    A, B = joint_plant(dt, 1.0)
    A_true, B_true = joint_plant(dt, 2.0)
    J = np.random.default_rng(18).normal(size=(3, 6)) * 0.3
    ref = LearnedJacobianReference(ConstantJacobian(J), ctrl.reference, dt, ctrl.adaptation)
    c = TFOMPC(ref, LinearModel(A, B), ctrl.mpc, ctrl.fractional, ctrl.tfo_mpc, dt, U_MAX, ctrl.adaptation)
    x = np.zeros(12)
    target = np.array([0.02, -0.01, 0.015])
    for k in range(600):
        m = Measurement(k * dt, x[:6], x[6:], np.zeros(3), np.array([0, 0, 0, 1.0]), np.zeros(3), np.zeros(3),
                        J @ x[:6])
        u = c.step(m, ReferenceSample(target, None))
        x = A_true @ x + B_true @ u
    counts = c.learner.counts
    assert counts.published > 0 and counts.updates > 300
    assert spectral_radius(c.mpc.A) <= c.learner.rho_max and c.mpc.A is not c.model.A
    gain = lambda Bm: np.abs(np.diag(Bm[6:])).mean()                     # noqa: E731
    assert abs(gain(c.mpc.B) - gain(B_true)) < abs(gain(B) - gain(B_true))
    assert len(c.reference.correction.counts.errors) == 599
    c.reset(None, None)
    assert c.mpc.A is c.model.A and c.learner.counts.updates == 0 and c.reference.correction.counts.updates == 0


def test_the_study_pairs_the_arms_on_the_capture_stages_draws(adaptation_out, capture_out):
    """The fixed arm's capture rows are the capture stage's rows of the same units (the same draws and
    code); every adaptive row has learned."""
    out, r = adaptation_out
    frame = r["frame"]
    cap = pd.read_parquet(artifacts.capture_dir(capture_out[0]) / "units.parquet")
    fixed = frame[(frame.scenario == "capture") & (frame.arm == "fixed")]
    merged = fixed.merge(cap, on=["episode", "mass", "method"], suffixes=("", "_capture"))
    assert len(merged) == len(fixed) == 2 * 2 * 2
    for m in ("recovery_time", "rmse_after", "peak_error", "base_rotation"):
        assert np.array_equal(merged[m].to_numpy(), merged[f"{m}_capture"].to_numpy(), equal_nan=True), m
    adaptive = frame[frame.arm == "adaptive"]
    assert (adaptive.model_updates > 0).all() and fixed.model_updates.isna().all()
    table = pd.read_csv(artifacts.adaptation_dir(out) / "paired.csv")
    row = table[(table.scenario == "capture") & (table.condition == "20.0") & (table.method == "tfo_mpc") &
                (table.metric == "recovery_time")].iloc[0]
    assert row.pairs == 2
    from ffsr.report.adaptation import section
    text = "\n".join(section(artifacts.adaptation_dir(out), 0.01).lines())   # the report's sentences, from the stage's data
    assert "With the 20 kg payload adaptive TFO-MPC recovers" in text and "2x heavier" in text
    rec = artifacts.recordings_dir(out, "adaptation") / "tfo_mpc_adaptive.rrd"
    verify(rec)
    assert {"/signals/adaptation/error/model", "/signals/adaptation/change/model", "/world/payload"} <= entity_paths(rec)
