"""The Monte Carlo pieces against independent computations: the draws and their bounds, per-body plant
scaling, the disturbance phase, the lighter integrator, failure rows and the statistics (the runner and its
store: tests/test_study.py)."""
import dataclasses

import numpy as np
import pandas as pd
import pinocchio as pin
import pytest

from ffsr.config import ConfigError, DataGenSettings, MCSettings, PlantSettings
from ffsr.robot import build_model, generalized_jacobian, neutral
from ffsr.sim import RobotVariation, Simulator, disturbance
from ffsr.studies.draws import is_fixed
from ffsr.studies.monte_carlo import METRICS, MonteCarlo
from ffsr.study.inference import bootstrap_mean, wilson
from ffsr.study.lockstep import ClosedLoop
from ffsr.study.stats import summarize
from ffsr.variants import Variant
from tests.stage_utils import group

SHORT = {"duration": 2.0, "success_window": 0.5, "ablation.episodes": 2, "ablation.models": ("linear",)}


@pytest.fixture(scope="module")
def mc():
    return group(MCSettings, "monte_carlo").replace(**SHORT)


@pytest.fixture(scope="module")
def mc_plant():
    return group(PlantSettings, "monte_carlo")


@pytest.fixture(scope="module")
def ctx(robot, mc_plant, mc, setup):
    theta_range = group(DataGenSettings, "monte_carlo").excitation.theta_range
    return MonteCarlo(ClosedLoop(robot, mc_plant, theta_range, 0, setup), mc)


def on_loop(study, **changes):
    """The study on another closed loop (plant, seed, setup ...), its targets drawn afresh."""
    return dataclasses.replace(study, loop=dataclasses.replace(study.loop, **changes), _sampler=None)


def alone(study, e):
    return study.rows_alone([e])[e]


def test_draw_depends_only_on_seed_and_episode(ctx, mc):
    a = ctx.draw(7)
    other = dataclasses.replace(ctx, mc=mc.replace(episodes=500), _sampler=None)
    b = other.draw(7)
    for f in dataclasses.fields(a):
        assert np.array_equal(getattr(a, f.name), getattr(b, f.name)), f.name
    assert not np.array_equal(ctx.draw(8).mass_scales, a.mass_scales)
    assert not np.array_equal(on_loop(ctx, seed=1).draw(7).mass_scales, a.mass_scales)


def test_draws_respect_their_ranges(ctx, robot, mc, mc_plant):
    model = build_model(robot)
    data = model.createData()
    draws = [ctx.draw(e) for e in range(12)]
    assert [d.kind for d in draws] == ["circle", "fixed"] * 6
    for d in draws:
        for s in (d.mass_scales, d.inertia_scales):
            assert s.shape == (7,) and np.all(np.abs(s - 1) <= mc.draws.mass_spread)
        assert np.all(np.abs(d.theta0 - mc_plant.theta0) <= mc.draws.theta0_spread)
        assert mc.draws.disturbance_amplitude[0] <= d.disturbance_amplitude <= mc.draws.disturbance_amplitude[1]
        sigma = np.linalg.svd(generalized_jacobian(model, data, neutral(model, d.target_theta)), compute_uv=False)
        assert sigma[-1] >= mc.targets.sigma_min and sigma[-1] == pytest.approx(d.sigma_min)
        pin.framesForwardKinematics(model, data, neutral(model, d.theta0))
        start = data.oMf[model.getFrameId("ee")].translation
        assert np.linalg.norm(d.path().at(0.0) - start) == pytest.approx(d.distance)
        assert mc.targets.distance[0] <= d.distance <= mc.targets.distance[1]
        if d.kind == "circle":
            r = np.linalg.norm(d.axis_a)
            assert mc.targets.radius[0] <= r <= mc.targets.radius[1]
            assert np.linalg.norm(d.axis_b) == pytest.approx(r) and abs(d.axis_a @ d.axis_b) < 1e-12
            assert d.omega == mc.targets.omega
        else:
            assert not d.axis_a.any() and d.omega == 0.0


def test_fixed_fraction_is_exact_and_spread():
    for f, n in ((0.5, 10), (0.3, 10), (0.0, 5), (1.0, 5)):
        kinds = [is_fixed(e, f) for e in range(n)]
        assert sum(kinds) == int(np.floor(n * f))


def test_impossible_targets_fail_with_the_key(ctx, mc):
    bad = dataclasses.replace(ctx, mc=mc.replace(**{"targets.sigma_min": 5.0, "targets.max_tries": 20}), _sampler=None)
    with pytest.raises(ConfigError, match=r"^mc\.targets: no .* reference in 20 tries"):
        bad.draw(0)


def test_per_body_scales_reach_the_plant_model(robot, mc_plant):
    ms = np.linspace(0.8, 1.2, 7)
    js = np.linspace(1.15, 0.85, 7)
    sim = Simulator.of(robot, mc_plant, RobotVariation(ms, js))
    nominal = build_model(robot)
    for j in range(1, 8):  # pinocchio joint 1 is the free flyer (the base), 2..7 the arm joints
        true, nom = sim.model.robot(0).inertias[j], nominal.inertias[j]
        assert true.mass == pytest.approx(nom.mass * ms[j - 1], rel=1e-12)
        assert np.allclose(true.inertia, nom.inertia * js[j - 1], rtol=1e-12)
        assert np.allclose(true.lever, nom.lever)


def test_disturbance_phase_is_a_time_shift(robot, mc_plant):
    on = mc_plant.replace(**{"disturbance.enabled": True, "disturbance.amplitude": 0.02})
    shifted = Simulator.of(robot, on.replace(**{"disturbance.phase": 0.3}))
    plain = Simulator.of(robot, on)
    for t in (0.0, 0.7, 3.1):
        assert np.allclose(disturbance(shifted.model, t), disturbance(plain.model, t + 0.3), rtol=0, atol=1e-15)


def test_two_substeps_give_the_metrics_of_ten(ctx, mc_plant):
    """The study's lighter integrator (conf/monte_carlo.yaml) against the plant's default 10 substeps."""
    draw = ctx.draw(1)
    v = Variant("tfo_mpc", "tfo_mpc", ctx.loop.setup.settings.model)
    fine = on_loop(ctx, plant=mc_plant.replace(substeps=10))
    m2 = ctx.run(draw, v).metrics
    m10 = fine.run(draw, v).metrics
    for k in ("rmse", "itse", "isci", "final_error", "attitude_disturbance"):
        assert m2[k] == pytest.approx(m10[k], rel=1e-6), k


def test_episode_rows_pair_every_variant_with_the_same_draw(ctx):
    rows = alone(ctx, 1)
    assert [r["variant"] for r in rows] == ["tfo_mpc", "dk_mpc", "dk_fosmc", "exp_ctfosmc", "tfo_mpc@linear",
                                                "dk_mpc@linear", "dk_fosmc@linear", "dk_fosmc[dk_form=discrete]",
                                                "exp_ctfosmc[exp_form=literal]"]
    assert len({(r["target_x"], r["mass_scale_3"], r["disturbance_phase"]) for r in rows}) == 1
    assert not any(r["failed"] for r in rows) and all(np.isfinite(r["rmse"]) for r in rows)
    assert all(r["success"] == (r["final_error"] <= 0.01) for r in rows)
    assert len(alone(ctx, 2)) == 4   # episode 2 is outside mc.ablation.episodes


def test_a_failing_or_diverging_variant_is_a_failed_row(ctx, monkeypatch):
    def boom(self, draw, v):
        raise FloatingPointError("QP data overflow")
    monkeypatch.setattr(MonteCarlo, "run", boom)
    rows = alone(ctx, 3)
    assert all(r["failed"] and "QP data overflow" in r["reason"] and np.isnan(r["rmse"]) and not r["success"]
               for r in rows)


def test_wilson_interval_contains_the_rate_at_its_ends():
    """All or none succeeded: the interval still contains the rate (rounding put 30 / 30's upper bound at
    0.9999999999999999, a negative error bar)."""
    for n in range(1, 200):
        assert wilson(n, n, 0.95)[1] >= 1.0 and wilson(0, n, 0.95)[0] <= 0.0


def test_wilson_interval_matches_the_closed_form():
    lo, hi = wilson(7, 10, 0.95)
    assert (lo, hi) == pytest.approx((0.3967781, 0.8922087), abs=1e-6)  # Wilson (1927), z = 1.959964
    assert wilson(0, 20, 0.95)[0] == pytest.approx(0.0, abs=1e-12) and wilson(20, 20, 0.95)[1] == pytest.approx(1.0)


def test_bootstrap_interval_covers_the_mean_and_shrinks():
    rng = np.random.default_rng(0)
    small, large = rng.normal(1.0, 1.0, 30), rng.normal(1.0, 1.0, 3000)
    m, lo, hi = bootstrap_mean(small, 0.95, 2000, 0)
    assert lo < m < hi and m == pytest.approx(small.mean())
    half = 1.96 * small.std(ddof=1) / np.sqrt(len(small))   # the normal-theory half-width
    assert (hi - lo) / 2 == pytest.approx(half, rel=0.25)
    _, lo2, hi2 = bootstrap_mean(large, 0.95, 2000, 0)
    assert hi2 - lo2 < (hi - lo) / 5


def test_summary_leaves_failed_runs_out_of_means_but_counts_them_as_failures():
    rows = []
    for e in range(6):
        for v, rmse in (("tfo_mpc", 0.01 * (e + 1)), ("dk_mpc", 0.02 * (e + 1))):
            failed = v == "dk_mpc" and e == 5
            rows.append({"episode": e, "kind": "fixed" if e % 2 else "circle", "variant": v, "method": v,
                         "model": "m", "failed": failed, "qp_failures": 0, "success": not failed and e < 3,
                         **{m: np.nan if failed else rmse for m in ("rmse", "itse", "isci", "attitude_disturbance",
                                                                     "final_error")}})
    s = summarize(pd.DataFrame(rows), 0.95, 500, 0, "tfo_mpc").set_index(["targets", "variant"])
    dk = s.loc[("all", "dk_mpc")]
    assert dk.n_failed == 1 and dk.rmse_mean == pytest.approx(np.mean([0.02, 0.04, 0.06, 0.08, 0.1]))
    assert dk.success_rate == pytest.approx(3 / 6)
    assert s.loc[("fixed", "tfo_mpc")].episodes == 3
    assert np.isfinite(dk.p_rmse_vs_tfo_mpc) and np.isnan(s.loc[("all", "tfo_mpc")].p_rmse_vs_tfo_mpc)


def test_mc_settings_check_shard_and_ablation(mc):
    with pytest.raises(ConfigError, match=r"^mc\.shard: must lie in \[-1, 3\]"):
        mc.replace(shard=4)
    with pytest.raises(ConfigError, match=r"^mc\.ablation\.episodes: must lie in \[0, 100\]"):
        mc.replace(episodes=100, **{"ablation.episodes": 101})
    with pytest.raises(ConfigError, match=r"^mc\.draws\.disturbance_amplitude: expected \[low, high\]"):
        mc.replace(**{"draws.disturbance_amplitude": np.array([0.02, 0.01])})


class _NaNAfter:
    """Wraps a learned model; its output turns NaN after ``n`` calls (a network fault)."""

    def __init__(self, inner, n, method):
        self.inner, self.n, self.method, self.calls = inner, n, method, 0

    def __getattr__(self, name):
        attr = getattr(self.inner, name)
        if name != self.method:
            return attr

        def faulty(*a):
            self.calls += 1
            out = attr(*a)
            return out * np.nan if self.calls > self.n else out
        return faulty


@pytest.mark.parametrize("where, method, reason", [
    ("den", "psi", "non-finite QP data"),            # the DEN reference feeds the QP
    ("dkn", "lift", "non-finite QP data"),           # the Koopman lift feeds the QP
])
def test_an_injected_network_fault_fails_the_episode_with_its_reason(ctx, where, method, reason):
    """Episode 1 with a network that turns NaN after 30 calls, episode 3 with a healthy one: the faulty run is
    a failed row with its reason, and the summary's mean is the healthy episode's alone."""
    setup, model = ctx.loop.setup, ctx.loop.setup.settings.model
    bad = dataclasses.replace(setup, jacobian=_NaNAfter(setup.jacobian, 30, "psi") if where == "den" else setup.jacobian,
                              lifted={model: _NaNAfter(setup.lifted[model], 30, "lift") if where == "dkn"
                                      else setup.lifted[model]})
    plain = dataclasses.replace(ctx, mc=ctx.mc.replace(**{"ablation.episodes": 0}), _sampler=None)
    faulty = alone(on_loop(plain, setup=bad), 1)[0]
    healthy = alone(plain, 3)[0]
    assert faulty["failed"] and reason in faulty["reason"] and np.isnan(faulty["rmse"]) and not faulty["success"]
    assert not healthy["failed"] and np.isfinite(healthy["rmse"])
    s = summarize(pd.DataFrame([faulty, healthy]), 0.95, 200, 0, "tfo_mpc")
    row = s[(s.targets == "all") & (s.variant == "tfo_mpc")].iloc[0]
    assert row.n_failed == 1 and row.rmse_mean == pytest.approx(healthy["rmse"]) and row.success_rate <= 0.5


def test_a_programming_error_in_a_controller_is_not_swallowed(ctx, monkeypatch):
    """Only numerical and solver failures become failed rows; a TypeError (a bug) stops the study."""
    def broken(self, draw, v):
        raise TypeError("unsupported operand")
    monkeypatch.setattr(MonteCarlo, "run", broken)
    with pytest.raises(TypeError, match="unsupported operand"):
        alone(ctx, 3)


def test_an_injected_plant_fault_stops_the_loop(ctx, monkeypatch):
    real = Simulator.step

    def step(self, u):
        out = real(self, u)
        if self._state.t > 0.5:
            self._state.v[:] = np.inf
        return out
    monkeypatch.setattr(Simulator, "step", step)
    row = alone(dataclasses.replace(ctx, mc=ctx.mc.replace(**{"ablation.episodes": 0}), _sampler=None), 1)[2]
    assert row["failed"] and row["reason"].startswith("NumericalFault: non-finite plant state at t = 0.5")


COMPARED = [m for m in METRICS if not m.startswith("solve_ms")] + ["success", "outcome", "failed", "reason",
                                                                   "qp_failures"]


def test_lockstep_batches_give_the_rows_each_episode_gives_alone(ctx):
    """Episodes 0-2 (the first two with the ablation variant) stepped as one batch of 11 plants: every row's
    metrics equal the episode run variant by variant (relative 1e-9), and an episode's rows do not depend
    on which episodes share its batch (bit for bit)."""
    solo = {e: alone(ctx, e) for e in (0, 1, 2)}
    batch = ctx.rows_lockstep([0, 1, 2])
    for e in (0, 1, 2):
        assert [r["variant"] for r in batch[e]] == [r["variant"] for r in solo[e]]
        for a, b in zip(solo[e], batch[e]):
            for k in COMPARED:
                if isinstance(a[k], float):
                    assert b[k] == pytest.approx(a[k], rel=1e-9, abs=1e-15, nan_ok=True), (e, a["variant"], k)
                else:
                    assert b[k] == a[k], (e, a["variant"], k)
    other = ctx.rows_lockstep([2])[2]
    assert all(a[k] == b[k] or (a[k] != a[k] and b[k] != b[k]) for a, b in zip(batch[2], other) for k in COMPARED)


class _Flipped:
    """A Jacobian model pointing every EE velocity the wrong way: a DEN that is wrong everywhere."""

    def __init__(self, den):
        self.den = den

    def psi(self, quat, theta):
        return -self.den.psi(quat, theta)


def test_a_bad_episode_is_diagnosed_and_its_cause_is_the_model_whose_nominal_twin_repairs_it(ctx):
    """TFO-MPC on a DEN whose sign is flipped runs away from the target; rerun on the nominal Jacobian it reaches it,
    on the nominal input matrix (the same flipped DEN) it does not: the diagnosis names the DEN, and its numbers are
    the run's (the DEN's error against J_g is 2: -J against J)."""
    from ffsr.learn.nominal import NominalInputModel
    from ffsr.metrics import BAD_OUTCOMES, GOOD_OUTCOMES
    from ffsr.studies import diagnose

    setup = dataclasses.replace(ctx.loop.setup, jacobian=_Flipped(ctx.loop.setup.jacobian))
    study = on_loop(ctx, setup=setup)
    nominal = NominalInputModel(setup.nominal, study.loop.plant.dt, study.loop.plant.theta0)
    row = diagnose.diagnose(study, 0, "tfo_mpc", diagnose.counterfactuals(study, nominal))
    assert row["outcome"] in BAD_OUTCOMES and row["nominal_input_outcome"] in BAD_OUTCOMES
    assert row["nominal_jacobian_outcome"] in GOOD_OUTCOMES and row["cause"] == "the DEN"
    assert row["den_error_max"] == pytest.approx(2.0, rel=0.2)
    assert np.isnan(row["onset_time"]) == (row["outcome"] == "far") and row["box_excursion_max"] > 0
    assert row["target_box_excursion"] <= study.mc.targets.box_fraction + 1e-9
    alone_row = next(r for r in alone(study, 0) if r["variant"] == "tfo_mpc")
    assert row["final_error"] == pytest.approx(alone_row["final_error"], rel=1e-9)
    assert diagnose.cause(False, True, True) == "the method" and diagnose.cause(True, True, True) == "either model"
    assert diagnose.cause(True, False, True) == "the lifted model" and diagnose.cause(True, False, False) == "the method"
