"""The Monte Carlo summary: means with bootstrap intervals, success rates with Wilson intervals, and
paired Wilcoxon signed-rank tests of the reference variant (``mc.reference``, TFO-MPC by default) against
each other variant (docs/monte_carlo.md).

Failed runs (``failed``) count as failures in the success rate and are left out of every mean, so a
NaN never reaches a mean; ``n_failed`` says how many were left out.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

SUMMARY_METRICS = ("rmse", "itse", "isci", "attitude_disturbance", "final_error")


def bootstrap_mean(x: np.ndarray, confidence: float, resamples: int, seed: int) -> tuple[float, float, float]:
    """Mean and its percentile-bootstrap interval; NaN when fewer than two values."""
    x = np.asarray(x, float)
    if len(x) == 0:
        return (np.nan, np.nan, np.nan)
    if len(x) < 2 or np.ptp(x) == 0:
        return (float(x.mean()), float(x.mean()), float(x.mean()))
    res = stats.bootstrap((x,), np.mean, confidence_level=confidence, n_resamples=resamples,
                          method="percentile", random_state=np.random.default_rng(seed))
    ci = res.confidence_interval
    return float(x.mean()), float(ci.low), float(ci.high)


def wilson(successes: int, n: int, confidence: float) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion."""
    if n == 0:
        return (np.nan, np.nan)
    z = stats.norm.ppf(0.5 + confidence / 2)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    # at p = 0 or 1 a bound equals p exactly in closed form; rounding may put it a few ulp on the wrong side
    return float(min(centre - half, p)), float(max(centre + half, p))


def paired_wilcoxon(a: np.ndarray, b: np.ndarray) -> float:
    """Two-sided Wilcoxon signed-rank p-value of paired samples; NaN with too few non-zero pairs."""
    d = np.asarray(a, float) - np.asarray(b, float)
    d = d[np.isfinite(d)]
    if np.count_nonzero(d) < 2:
        return float("nan")
    return float(stats.wilcoxon(d).pvalue)


def subsets(frame: pd.DataFrame, ablation_episodes: int) -> dict[str, pd.DataFrame]:
    """all, fixed, circle, and (with a model ablation) ablation: episodes 0 .. ablation_episodes - 1."""
    out = {"all": frame, "fixed": frame[frame.kind == "fixed"], "circle": frame[frame.kind == "circle"]}
    if ablation_episodes:
        out["ablation"] = frame[frame.episode < ablation_episodes]
    return out


def p_column(metric: str, reference: str) -> str:
    """The summary column of the paired test of ``metric`` against variant ``reference``."""
    return f"p_{metric}_vs_{reference}"


def base_of(variant: str) -> str:
    """The main variant an ablation variant ``<controller>@<model>`` changes the model of: ``<controller>``."""
    return variant.split("@", 1)[0]


def _paired_p(g_idx: pd.DataFrame, ref: pd.DataFrame, metric: str) -> float:
    """Wilcoxon p of ``metric`` between two variants on the episodes both ran and neither failed."""
    both = g_idx.index.intersection(ref.index)
    usable = both[~g_idx.loc[both, "failed"].to_numpy() & ~ref.loc[both, "failed"].to_numpy()]
    return paired_wilcoxon(ref.loc[usable, metric], g_idx.loc[usable, metric])


def summarize(frame: pd.DataFrame, confidence: float, resamples: int, seed: int, reference: str,
              ablation_episodes: int = 0) -> pd.DataFrame:
    """One row per (targets, variant), targets in :func:`subsets`; Wilcoxon p-values pair each variant
    with ``reference`` (``p_<m>_vs_<reference>``) and each ablation variant with the main variant of its
    controller (``p_<m>_vs_base``), on the episodes both ran and neither failed."""
    rows = []
    for targets, part in subsets(frame, ablation_episodes).items():
        ref = part[part.variant == reference].set_index("episode")
        by_variant = {v: g.set_index("episode") for v, g in part.groupby("variant", sort=False)}
        for variant, g in part.groupby("variant", sort=False):
            ok = g[~g.failed]
            row = {"targets": targets, "variant": variant, "method": g.method.iloc[0], "model": g.model.iloc[0],
                   "episodes": len(g), "n_failed": int(g.failed.sum()), "qp_failures": int(g.qp_failures.sum())}
            for m in SUMMARY_METRICS:
                row[f"{m}_mean"], row[f"{m}_ci_low"], row[f"{m}_ci_high"] = bootstrap_mean(
                    ok[m].to_numpy(), confidence, resamples, seed)
            k = int(g.success.sum())
            row["success_rate"] = k / len(g) if len(g) else np.nan
            row["success_ci_low"], row["success_ci_high"] = wilson(k, len(g), confidence)
            g_idx = by_variant[variant]
            base = by_variant.get(base_of(variant)) if "@" in variant else None
            for m in SUMMARY_METRICS:
                row[p_column(m, reference)] = np.nan if variant == reference else _paired_p(g_idx, ref, m)
            for m in SUMMARY_METRICS:
                row[f"p_{m}_vs_base"] = np.nan if base is None else _paired_p(g_idx, base, m)
            rows.append(row)
    return pd.DataFrame(rows)


def reasons(failed: pd.Series) -> str:
    """Failure reasons with their counts, most common first: 'NumericalFault: ... (3); ...'."""
    counts = failed[failed != ""].str.split(" at t = ").str[0].value_counts()
    return "; ".join(f"{r} ({n})" for r, n in counts.items())


def median_ci(x: np.ndarray, confidence: float, resamples: int, seed: int) -> tuple[float, float, float]:
    """Median and its percentile-bootstrap interval (inf values allowed: a run that never recovered)."""
    x = np.asarray(x, float)
    x = x[~np.isnan(x)]
    if len(x) == 0:
        return (np.nan, np.nan, np.nan)
    med = float(np.median(x))
    if len(x) < 2 or np.all(x == x[0]):
        return (med, med, med)
    rng = np.random.default_rng(seed)
    meds = np.median(x[rng.integers(0, len(x), (resamples, len(x)))], axis=1)
    lo, hi = np.quantile(meds, [(1 - confidence) / 2, (1 + confidence) / 2], method="inverted_cdf")
    return med, float(lo), float(hi)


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
