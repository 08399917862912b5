"""The studies' summaries: per group, means with bootstrap intervals and success rates with their intervals, and
paired comparisons of the reference variant (``mc.reference``, TFO-MPC by default) against each other variant
(docs/statistics.md, docs/monte_carlo.md). The estimators are ``ffsr.study.inference``'s.

A frame of one training run (no ``train_seed`` column, or one value in it) is summarised over its draws: Wilson
intervals of success, bootstrap intervals of means, the sign-flip permutation test of the paired mean difference and
McNemar's test of the paired success difference. A frame over several training runs (``train_seed`` and ``draw``
columns: ``ffsr.studies.seeds.pooled_episodes``) is summarised over runs, then draws: every interval and p-value
from the two-stage bootstrap, the per-seed values beside them.

Failed runs (``failed``) count as failures in the success rate and are left out of every mean; a comparison of means
is over the draws both variants finished (``pairs_vs_<ref>``), and the probability of improvement ranks a failed run
worst.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ffsr.metrics import COUNTED_OUTCOMES
from ffsr.study.inference import (
    Estimate,
    bootstrap_mean,
    iqm,
    mcnemar_p,
    mean_difference,
    mean_of,
    median_ci,
    relative_change,
    sign_flip_p,
    two_stage,
    wilson,
    win_scores,
)

SUMMARY_METRICS = ("rmse", "itse", "isci", "attitude_disturbance", "final_error")


COMPARED = ("rmse", "itse", "isci")    # the metrics whose paired difference and probability of improvement are kept


def with_draws(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with ``train_seed`` and ``draw`` columns: one training run's study is seed 0, its episode the draw."""
    out = frame if "draw" in frame else frame.assign(draw=frame.episode)
    return out if "train_seed" in out else out.assign(train_seed=0)


def subsets(frame: pd.DataFrame, ablation_draws: int) -> dict[str, pd.DataFrame]:
    """all, fixed, circle, and (with a model ablation) ablation: draws 0 .. ablation_draws - 1."""
    frame = with_draws(frame)
    out = {"all": frame, "fixed": frame[frame.kind == "fixed"], "circle": frame[frame.kind == "circle"]}
    if ablation_draws:
        out["ablation"] = frame[frame.draw < ablation_draws]
    return out


def p_column(metric: str, reference: str) -> str:
    """The summary column of the paired test of ``metric`` against variant ``reference``."""
    return f"p_{metric}_vs_{reference}"


def base_of(variant: str) -> str:
    """The main variant an ablation variant changes: ``<controller>`` of ``<controller>@<model>`` (another model) and of
    ``<controller>[<key>=<value>]`` (a reading of its settings); a main variant itself."""
    return variant.split("@", 1)[0].split("[", 1)[0]


class Grids:
    """One subset's variants as seeds x draws grids, on the subset's seeds and draws (NaN where a variant did not run
    a draw); a metric's grid is NaN where the run failed."""

    def __init__(self, part: pd.DataFrame):
        self.seeds = sorted(part.train_seed.unique())
        self.draws = sorted(part.draw.unique())
        self.by_variant = {v: g for v, g in part.groupby("variant", sort=False)}

    def __call__(self, variant: str, column: str) -> np.ndarray:
        g = self.by_variant[variant]
        values = g[column].to_numpy(float)
        if column != "success":
            values = np.where(g.failed.to_numpy(bool), np.nan, values)
        s = pd.Series(values, index=pd.MultiIndex.from_arrays([g.train_seed.to_numpy(), g.draw.to_numpy()]))
        return s.unstack().reindex(index=self.seeds, columns=self.draws).to_numpy(float)

    def ran(self, variant: str) -> np.ndarray:
        """Where the variant ran a draw (seeds x draws, bool)."""
        return np.isfinite(self(variant, "success"))


def _seeds_text(values) -> str:
    return " ".join(f"{v:.6g}" for v in values)


@dataclass(frozen=True)
class Comparison:
    """``a`` against ``b`` on ``metric``, paired by (seed, draw). For a metric, ``difference`` is mean(a) - mean(b) over
    the pairs both finished and ``improvement`` the probability that ``a`` is lower (a failed run ranked worst); for
    ``success``, ``difference`` is rate(a) - rate(b) over the pairs both ran and ``improvement`` the probability that
    ``a`` succeeds where ``b`` does not, ties half. ``p`` is two-sided, of a zero difference: within one training run
    the sign-flip test over the draws (a metric) or McNemar's (success), over several the exact sign-flip test over
    the seeds' mean differences (the seed the unit; the interval is the two-stage bootstrap's)."""

    a: str
    b: str
    metric: str
    difference: Estimate
    p: float
    pairs: int
    finished: int
    improvement: Estimate


def compare(grids: Grids, a: str, b: str, metric: str, confidence: float, resamples: int, seed: int) -> Comparison:
    """:class:`Comparison` of variants ``a`` and ``b`` of ``grids`` on ``metric`` (or ``"success"``)."""
    one_run = len(grids.seeds) == 1
    both = grids.ran(a) & grids.ran(b)
    xa, xb = grids(a, metric), grids(b, metric)
    fa, fb = grids(a, "rmse"), grids(b, "rmse")
    finished = int((both & np.isfinite(fa) & np.isfinite(fb)).sum())
    diff = two_stage((xa, xb), mean_difference, confidence, resamples, seed)   # over the pairs both have a value
    if metric == "success":
        p = mcnemar_p(xa[both] > 0, xb[both] > 0) if one_run else seeds_p(diff)
        scores = np.where(both, 0.5 + 0.5 * (xa - xb), np.nan)
    else:
        p = sign_flip_p((xa - xb).ravel(), resamples, seed) if one_run else seeds_p(diff)
        scores = np.where(both, win_scores(xa, xb), np.nan)   # a failed run ranked worst
    return Comparison(a, b, metric, diff, p, int(both.sum()), finished,
                      two_stage(scores, mean_of, confidence, resamples, seed))


def seeds_p(difference: Estimate) -> float:
    """Over several training seeds the unit is the seed: the exact two-sided sign-flip test of the seeds' own mean
    differences (``Estimate.per_seed``), which over S seeds cannot give a p below 2 / 2^S (:func:`seeds_floor`)."""
    return sign_flip_p(np.asarray(difference.per_seed, float))


def seeds_floor(seeds: int) -> float:
    """The smallest two-sided p of the exact sign-flip test over ``seeds`` seeds: every seed agreeing."""
    return 2.0 / 2 ** seeds if seeds >= 1 else float("nan")


def seeds_needed(tests: int, significance: float) -> int:
    """The fewest seeds whose exact sign-flip floor lies below a Holm threshold of ``significance / tests`` (the family's
    strictest): 2 / 2^S < significance / tests."""
    return int(np.floor(np.log2(2 * tests / significance))) + 1


def relative(grids: Grids, a: str, b: str, metric: str, confidence: float, resamples: int, seed: int) -> Estimate:
    """mean(a) / mean(b) - 1 of ``metric`` over the pairs both finished, with its two-stage interval."""
    return two_stage((grids(a, metric), grids(b, metric)), relative_change, confidence, resamples, seed)


def _compare(row: dict, grids: Grids, variant: str, other: str, suffix: str, settings: tuple) -> None:
    """The comparisons of ``variant`` against ``other`` (:func:`compare`) as summary columns ``*_vs_<suffix>``: per
    metric the mean difference variant - other and its p, with its interval for :data:`COMPARED`; the success
    difference and its p; for :data:`COMPARED` the probability that ``other`` is better on a random pair."""
    for m in (*SUMMARY_METRICS, "success"):
        c = compare(grids, variant, other, m, *settings)
        row[f"diff_{m}_vs_{suffix}"], row[f"p_{m}_vs_{suffix}"] = c.difference.value, c.p
        if m in COMPARED:
            row[f"diff_{m}_vs_{suffix}_ci_low"], row[f"diff_{m}_vs_{suffix}_ci_high"] = c.difference.low, c.difference.high
            poi = c.improvement.complement()   # the chance that other is better: the scores are antisymmetric
            row[f"poi_{m}_vs_{suffix}"] = poi.value
            row[f"poi_{m}_vs_{suffix}_ci_low"], row[f"poi_{m}_vs_{suffix}_ci_high"] = poi.low, poi.high
    row[f"pairs_vs_{suffix}"], row[f"finished_pairs_vs_{suffix}"] = c.pairs, c.finished


def summarize(frame: pd.DataFrame, confidence: float, resamples: int, seed: int, reference: str,
              ablation_draws: int = 0) -> pd.DataFrame:
    """One row per (targets, variant), targets in :func:`subsets`: means over the finished runs and the success rate
    with their intervals (two-stage over seeds and draws; with one seed, over draws, and Wilson's for the rate) and
    the per-seed values; each variant paired with ``reference`` (``*_vs_<reference>``) and each ablation variant with
    the main variant of its controller (``*_vs_base``): mean and success differences with their p (one seed: sign-flip
    permutation and McNemar; several: two-stage bootstrap) and the probability that the other one is better."""
    settings = (confidence, resamples, seed)
    rows = []
    for targets, part in subsets(frame, ablation_draws).items():
        grids = Grids(part)
        for variant, g in grids.by_variant.items():
            row = {"targets": targets, "variant": variant, "method": g.method.iloc[0], "model": g.model.iloc[0],
                   "seeds": g.train_seed.nunique(), "episodes": len(g), "n_failed": int(g.failed.sum()),
                   "qp_failures": int(g.qp_failures.sum()),
                   **({f"n_{o}": int((g.outcome == o).sum()) for o in COUNTED_OUTCOMES} if "outcome" in g else {})}
            for m in SUMMARY_METRICS:
                est = two_stage(grids(variant, m), mean_of, *settings)
                row[f"{m}_mean"], row[f"{m}_ci_low"], row[f"{m}_ci_high"] = est.value, est.low, est.high
                row[f"{m}_seeds"] = _seeds_text(est.per_seed)
            rmse = np.where(grids.ran(variant) & ~np.isfinite(grids(variant, "rmse")), np.inf, grids(variant, "rmse"))
            est = two_stage(rmse, iqm_rows, *settings)
            row["rmse_iqm"], row["rmse_iqm_ci_low"], row["rmse_iqm_ci_high"] = est.value, est.low, est.high
            success = grids(variant, "success")
            est = two_stage(success, mean_of, *settings)
            row["success_rate"] = est.value
            if len(grids.seeds) == 1:
                row["success_ci_low"], row["success_ci_high"] = wilson(int(g.success.sum()), len(g), confidence)
            else:
                row["success_ci_low"], row["success_ci_high"] = est.low, est.high
            row["success_seeds"] = _seeds_text(est.per_seed)
            if variant != reference and reference in grids.by_variant:
                _compare(row, grids, variant, reference, reference, settings)
            if base_of(variant) != variant and base_of(variant) in grids.by_variant:
                _compare(row, grids, variant, base_of(variant), "base", settings)
            rows.append(row)
    return pd.DataFrame(rows)


def iqm_rows(x: np.ndarray) -> np.ndarray:
    """Each row's interquartile mean over the draws it ran (NaN cells out, +inf a failure kept)."""
    if not np.isnan(x).any():
        return iqm(x, axis=-1)
    return np.array([iqm(r[~np.isnan(r)]) if (~np.isnan(r)).any() else np.nan for r in x])


def reasons(failed: pd.Series) -> str:
    """Failure reasons with their counts, most common first: 'NumericalFault: ... (3); ...'."""
    counts = failed[failed != ""].str.split(" at t = ").str[0].value_counts()
    return "; ".join(f"{r} ({n})" for r, n in counts.items())


def group_summary(frame: pd.DataFrame, by: list[str], flag: str, means: tuple[str, ...], medians: tuple[str, ...],
                  confidence: float, resamples: int, seed: int) -> pd.DataFrame:
    """One row per group of ``by``: runs, failures (with reasons), the rate of ``flag`` with its Wilson interval,
    means (bootstrap interval) of ``means`` and medians (bootstrap interval) of ``medians``, failed runs out."""
    rows = []
    for key, g in frame.groupby(by, sort=False):
        ok = g[~g.failed]
        n, wins = len(g), int(g[flag].sum())
        row = dict(zip(by, key if isinstance(key, tuple) else (key,)))
        row |= {"runs": n, "n_failed": int(g.failed.sum()), "failure_reasons": reasons(g.reason),
                f"{flag}_rate": wins / n}
        row[f"{flag}_ci_low"], row[f"{flag}_ci_high"] = wilson(wins, n, confidence)
        for m in means:
            x = ok[m].to_numpy(float)
            row[f"{m}_mean"], row[f"{m}_ci_low"], row[f"{m}_ci_high"] = bootstrap_mean(x[np.isfinite(x)], confidence,
                                                                                       resamples, seed)
        for m in medians:
            row[f"{m}_median"], row[f"{m}_ci_low"], row[f"{m}_ci_high"] = median_ci(ok[m].to_numpy(float), confidence,
                                                                                    resamples, seed)
        rows.append(row)
    return pd.DataFrame(rows)
