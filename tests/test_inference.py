"""The estimators and tests of ffsr.study.inference against independent computations: enumeration, closed forms,
a published example, and synthetic studies where the truth is known."""
import itertools

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from ffsr.study import inference
from ffsr.study.stats import Grids, compare, seeds_floor, seeds_needed, summarize, with_draws


def _study(seed_effects, draws: int = 100, noise: float = 0.3, rng_seed: int = 1) -> pd.DataFrame:
    """Two variants on the same draws of S training runs: b = a + seed effect + noise. The effect of a training run
    is all the difference there is."""
    rng = np.random.default_rng(rng_seed)
    rows = []
    for k, u in enumerate(seed_effects):
        base = rng.uniform(1.0, 2.0, draws)            # the draw's difficulty, shared by both variants and every seed
        for d in range(draws):
            for v, x in (("a", base[d]), ("b", base[d] + u + noise * rng.standard_normal())):
                rows.append({"train_seed": k, "draw": d, "episode": d * len(seed_effects) + k, "variant": v,
                             "method": v, "model": "m", "kind": "fixed", "rmse": x, "itse": x, "isci": x,
                             "attitude_disturbance": x, "final_error": x, "failed": False, "success": True,
                             "qp_failures": 0})
    return pd.DataFrame(rows)


def test_pooled_rows_find_a_difference_that_training_runs_do_not_have():
    """Three training runs whose effects average near zero: the 300 pooled pairs reject (p < 0.01), the
    two-stage bootstrap over runs and draws does not; with effects that agree in sign its interval excludes zero,
    and the exact test over the three seeds gives its floor, 2 / 2^3, not less (the seed is the unit)."""
    frame = _study([1.0, 0.8, -1.2])
    pairs = frame.pivot_table(index=["train_seed", "draw"], columns="variant", values="rmse")
    d = (pairs.b - pairs.a).to_numpy()
    assert stats.ttest_1samp(d, 0).pvalue < 0.01                  # the pooled rows as if independent
    assert inference.sign_flip_p(d, 4999, 0) < 0.01
    grids = Grids(with_draws(frame))
    c = compare(grids, "b", "a", "rmse", 0.95, 4000, 0)
    assert c.difference.low < 0 < c.difference.high and c.p > 0.2
    assert c.difference.per_seed == pytest.approx((1.0, 0.8, -1.2), abs=0.1)
    real = compare(Grids(with_draws(_study([1.0, 0.8, 1.2]))), "b", "a", "rmse", 0.95, 4000, 0)
    assert real.difference.low > 0.5 and real.p == pytest.approx(seeds_floor(3)) == 0.25
    assert seeds_needed(1, 0.05) == 6 and seeds_needed(3, 0.05) == 7 and seeds_floor(5) == 1 / 16


def test_two_stage_with_one_seed_is_the_bootstrap_over_draws():
    x = np.random.default_rng(3).exponential(size=200)
    est = inference.two_stage(x[None, :], inference.mean_of, 0.95, 20000, 0)
    ref = stats.bootstrap((x,), np.mean, n_resamples=20000, method="percentile", random_state=1).confidence_interval
    assert est.value == pytest.approx(x.mean()) and est.low == pytest.approx(ref.low, abs=0.01)
    assert est.high == pytest.approx(ref.high, abs=0.01)


def test_two_stage_resamples_the_draws_alike_on_every_seed():
    """A cell of the replicate is (chosen seed, chosen draw): the same draws for every chosen seed (crossed)."""
    si, di = inference.resample_indices(3, 5, 7, 0)
    g = np.arange(15.0).reshape(3, 5)
    cells = g[si[:, :, None], di[:, None, :]]
    for r in range(7):
        for i in range(3):
            assert list(cells[r, i]) == [g[si[r, i], j] for j in di[r]]


def test_sign_flip_is_exact_for_few_pairs_and_close_to_enumeration_beyond():
    assert inference.sign_flip_p(np.array([1.0, 2.0, 3.0])) == 0.25      # 2 of the 8 flips are as extreme
    d = np.random.default_rng(5).normal(0.3, 1.0, 18)
    flips = np.array(list(itertools.product((-1.0, 1.0), repeat=len(d))))
    exact = np.mean(np.abs((flips * d).mean(1)) >= abs(d.mean()) * (1 - 1e-12))
    assert inference.sign_flip_p(d, 40000, 0) == pytest.approx(exact, abs=0.006)
    assert np.isnan(inference.sign_flip_p(np.array([1.0, np.nan])))


def test_mcnemar_is_the_binomial_test_of_the_discordant_pairs():
    a = np.array([True] * 10 + [False] * 5 + [True] * 20)
    b = np.array([False] * 10 + [False] * 5 + [True] * 20)
    assert inference.mcnemar_p(a, b) == pytest.approx(2 * 0.5 ** 10)
    assert inference.mcnemar_p(a, a) == 1.0


def test_holm_matches_the_step_down_by_hand_and_leaves_nan_out_of_the_family():
    p = [0.01, 0.04, 0.03, 0.005]
    # sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1: 0.02, 0.03, 0.06, 0.04; running maximum 0.02, 0.03, 0.06, 0.06
    assert inference.holm(p) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    out = inference.holm([0.01, np.nan, 0.02])
    assert out[0] == pytest.approx(0.02) and np.isnan(out[1]) and out[2] == pytest.approx(0.02)
    assert inference.holm([0.6, 0.9]) == pytest.approx([1.0, 1.0])


def test_holm_matches_statsmodels():
    multitest = pytest.importorskip("statsmodels.stats.multitest")
    p = np.random.default_rng(2).uniform(0, 0.1, 12)
    assert inference.holm(p) == pytest.approx(multitest.multipletests(p, method="holm")[1])


def _estimate(replicates, value=None) -> inference.Estimate:
    r = np.asarray(replicates, float)
    return inference.Estimate(float(np.mean(r)) if value is None else value, *np.quantile(r, [0.025, 0.975]), r)


def test_a_margin_claim_is_tested_against_the_margin_not_against_zero():
    """A 32 % speed-up measured with +-5 % of noise clears 30 % on the point estimate and is far from zero,
    but the one-sided test against 30 % does not reject; a 50 % one does."""
    rng = np.random.default_rng(0)
    near = _estimate(-0.32 + 0.05 * rng.standard_normal(20000))
    assert near.value <= -0.3 and near.p_zero() < 0.001
    assert near.p_below(-0.3) > 0.2
    far = _estimate(-0.5 + 0.05 * rng.standard_normal(20000))
    assert far.p_below(-0.3) < 0.001


def test_tost_says_within_only_when_the_whole_interval_is():
    rng = np.random.default_rng(0)
    assert _estimate(0.01 * rng.standard_normal(20000)).p_within(0.05) < 0.001
    inside_point = _estimate(0.03 + 0.03 * rng.standard_normal(20000))     # |point| < 5 %, interval crosses it
    assert abs(inside_point.value) < 0.05 and inside_point.p_within(0.05) > 0.1


def test_win_scores_rank_a_failure_worst_and_a_tie_half():
    a = np.array([1.0, 2.0, np.nan, 1.0, np.nan])
    b = np.array([2.0, 1.0, 1.0, np.inf, np.nan])
    assert list(inference.win_scores(a, b)) == [1.0, 0.0, 0.0, 1.0, 0.5]


def test_iqm_trims_a_quarter_each_side_and_survives_a_few_failures():
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, np.inf])
    assert inference.iqm(x) == pytest.approx(np.mean([3.0, 4.0, 5.0, 6.0]))
    assert inference.iqm(np.array([1.0, np.inf, np.inf, np.inf])) == np.inf


def test_clopper_pearson_bounds_holds_in_s_of_s():
    """The sentence of docs/seeds.md: S of S bounds the share from below by 0.29 (S = 3) and 0.48 (S = 5)."""
    assert inference.clopper_pearson(3, 3)[0] == pytest.approx(0.025 ** (1 / 3))
    assert round(inference.clopper_pearson(3, 3)[0], 2) == 0.29 and round(inference.clopper_pearson(5, 5)[0], 2) == 0.48


def test_summarize_one_seed_uses_exact_tests_and_several_the_two_stage_bootstrap():
    frame = _study([1.0, 0.8, -1.2])
    pooled = summarize(frame, 0.95, 2000, 0, "a").set_index(["targets", "variant"]).loc[("all", "b")]
    assert pooled.seeds == 3 and pooled.p_rmse_vs_a > 0.2 and pooled.pairs_vs_a == 300
    assert [float(v) for v in pooled.rmse_seeds.split()] == pytest.approx(
        frame[frame.variant == "b"].groupby("train_seed").rmse.mean().to_numpy(), rel=1e-5)
    one = summarize(frame[frame.train_seed == 0].drop(columns=["train_seed", "draw"]), 0.95, 2000, 0, "a")
    row = one.set_index(["targets", "variant"]).loc[("all", "b")]
    assert row.seeds == 1 and row.p_rmse_vs_a < 0.001 and row.poi_rmse_vs_a > 0.95


def test_a_failed_run_is_out_of_the_means_and_worst_in_the_probability_of_improvement():
    frame = _study([0.0], draws=20, noise=0.0)
    frame.loc[(frame.variant == "b") & (frame.draw < 5), ["failed", "success"]] = [True, False]
    grids = Grids(with_draws(frame))
    c = compare(grids, "a", "b", "rmse", 0.95, 1000, 0)
    assert c.finished == 15 and c.pairs == 20 and c.difference.value == pytest.approx(0.0)
    assert c.improvement.value == pytest.approx((5 * 1.0 + 15 * 0.5) / 20)
    s = compare(grids, "a", "b", "success", 0.95, 1000, 0)
    assert s.difference.value == pytest.approx(0.25) and s.p == pytest.approx(2 * 0.5 ** 5)


def test_the_other_way_round_is_the_complement_of_the_probability_of_improvement():
    """The summary reads "b better than a" as 1 - "a better than b" (bounds mirrored): the comparison computed the
    other way round, over training seeds and with failed runs and ties, gives the same estimate."""
    frame = _study([0.1, -0.05, 0.2], draws=30, noise=0.2)
    frame.loc[(frame.variant == "b") & (frame.draw < 4), ["failed", "success"]] = [True, False]
    frame.loc[(frame.variant == "a") & (frame.draw == 7), ["failed", "success"]] = [True, False]
    grids = Grids(frame)
    one, other = (compare(grids, *ab, "rmse", 0.95, 1000, 3).improvement for ab in (("a", "b"), ("b", "a")))
    mirrored = one.complement()
    assert (mirrored.value, mirrored.low, mirrored.high) == pytest.approx((other.value, other.low, other.high), abs=1e-12)
    assert mirrored.per_seed == pytest.approx(other.per_seed, abs=1e-12) and other.low < other.value < other.high


def test_a_margin_within_one_run_is_a_permutation_test_valid_for_a_handful_of_pairs():
    """Two pairs both 10 % better than the margin's 5 %: a bootstrap of the ratio would call it certain (every
    replicate beyond the margin); the one-sided sign-flip test of a - 0.95 b gives 1/4, the smallest two pairs can."""
    a, b = np.array([0.9, 1.8]), np.array([1.0, 2.0])
    assert inference.ratio_margin_p(a, b, 0.95, "less") == 0.25
    est = inference.two_stage((a[None], b[None]), inference.relative_change, 0.95, 2000, 0)
    assert est.p_below(-0.05) < 0.001                        # the bootstrap's verdict on two pairs
    rng = np.random.default_rng(1)
    b = rng.uniform(1, 2, 200)
    assert inference.ratio_margin_p(0.85 * b, b, 0.95, "less") < 0.001        # 15 % better: beyond 5 %
    assert inference.ratio_margin_p(0.97 * b, b, 0.95, "less") > 0.5          # 3 % better: not beyond 5 %
    assert inference.ratio_margin_p(1.2 * b, b, 1.05, "greater") < 0.001      # more than 5 % worse
