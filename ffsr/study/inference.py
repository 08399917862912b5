"""The report's estimators and tests, in one place (docs/statistics.md).

The unit of replication is the training run (``train.seed``), then the plant draw. A quantity measured over seeds
and draws is a grid, seeds by draws, NaN where a cell is missing; the draws are common random numbers, the same
plants on every seed, so the grid is crossed, not nested. Its interval comes from a two-stage bootstrap
(:func:`two_stage`): each replicate resamples the seeds, then the draws, and takes every chosen seed on every chosen
draw, so a hard draw stays hard on every seed as it is in the design, and the seeds' own spread enters as often as
there are seeds, not as often as there are rows. With one seed it is the bootstrap over draws.

Tests say what their sentence says: a "mean" claim is tested on the mean difference (:func:`sign_flip_p` within a
training run, the two-stage bootstrap over runs), a "succeeds" claim on the success difference (:func:`mcnemar_p`
within a run, the two-stage bootstrap over runs), a claim with a margin against the margin (:meth:`Estimate.p_above`,
:meth:`Estimate.p_within`: one-sided and two one-sided tests), and every section's family of p-values is adjusted by
Holm's step-down method (:func:`holm`). :func:`win_scores` and :func:`iqm` are rliable's probability of improvement
and interquartile mean, on paired episodes, with a failed episode ranked worst.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import pandas as pd
from scipy import stats

Statistic = Callable[..., np.ndarray]   # replicate rows (R x N arrays, one per grid) -> R values


@dataclass(frozen=True)
class Estimate:
    """A point estimate, its percentile interval, the bootstrap replicates it came from, and its value per seed."""

    value: float
    low: float
    high: float
    replicates: np.ndarray = field(repr=False, compare=False)
    per_seed: tuple[float, ...] = ()

    def _share(self, mask: np.ndarray) -> float:
        """(count + 1) / (R + 1): a bootstrap tail probability that is never 0."""
        r = self.replicates[np.isfinite(self.replicates)]
        return float((np.count_nonzero(mask[np.isfinite(self.replicates)]) + 1) / (len(r) + 1)) if len(r) else np.nan

    def p_zero(self) -> float:
        """Two-sided p of "the quantity is 0": twice the smaller tail of the replicates at 0 (the percentile interval
        inverted), at most 1."""
        if not np.isfinite(self.value):
            return np.nan
        return min(1.0, 2 * min(self._share(self.replicates <= 0), self._share(self.replicates >= 0)))

    def p_above(self, margin: float) -> float:
        """One-sided p of "the quantity is at most ``margin``" against "above it" (a claim that it exceeds a margin)."""
        return self._share(self.replicates <= margin) if np.isfinite(self.value) else np.nan

    def p_below(self, margin: float) -> float:
        """One-sided p of "the quantity is at least ``margin``" against "below it"."""
        return self._share(self.replicates >= margin) if np.isfinite(self.value) else np.nan

    def p_within(self, margin: float) -> float:
        """Two one-sided tests (TOST) of "|quantity| >= margin" against "within +- margin": the larger of the two."""
        return max(self.p_above(-margin), self.p_below(margin))

    def complement(self) -> "Estimate":
        """The estimate of 1 - the quantity (a probability's complement), from the same replicates: its interval is
        this one's bounds mirrored."""
        return Estimate(1 - self.value, 1 - self.high, 1 - self.low, 1 - self.replicates,
                        tuple(1 - v for v in self.per_seed))


def grid(frame: pd.DataFrame, value: str, seed: str = "train_seed", draw: str = "draw") -> np.ndarray:
    """``frame[value]`` as a seeds x draws array (rows by ascending seed, columns by ascending draw), NaN where a
    (seed, draw) has no row. A frame without a ``seed`` column is one seed."""
    if seed not in frame:
        frame = frame.assign(**{seed: 0})
    return frame.pivot_table(index=seed, columns=draw, values=value, aggfunc="first", dropna=False).to_numpy(float)


def resample_indices(n_seeds: int, n_draws: int, resamples: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Seed indices (R x S) and draw indices (R x D) of ``resamples`` two-stage replicates."""
    rng = np.random.default_rng(seed)
    return rng.integers(0, n_seeds, (resamples, n_seeds)), rng.integers(0, n_draws, (resamples, n_draws))


def nanmean_rows(x: np.ndarray) -> np.ndarray:
    """Each row's mean over its finite entries (NaN where none)."""
    ok = np.isfinite(x)
    n = ok.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, np.where(ok, x, 0.0).sum(axis=-1) / n, np.nan)


def iqm(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """The interquartile mean (rliable): the mean of the middle 50 % (``scipy.stats.trim_mean`` at 25 %). +inf (a
    failed episode ranked worst) is allowed: it is trimmed while failures are under a quarter of the values."""
    with np.errstate(invalid="ignore"):
        return stats.trim_mean(x, 0.25, axis=axis)


def mean_of(*xs: np.ndarray) -> np.ndarray:
    """The statistic of one grid: the mean of its finite cells."""
    return nanmean_rows(xs[0])


def mean_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """mean(a) - mean(b) over the cells where both are finite (the pairs both finished)."""
    both = np.isfinite(a) & np.isfinite(b)
    return nanmean_rows(np.where(both, a - b, np.nan))


def relative_change(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """mean(a) / mean(b) - 1 over the cells where both are finite."""
    both = np.isfinite(a) & np.isfinite(b)
    with np.errstate(invalid="ignore", divide="ignore"):
        return nanmean_rows(np.where(both, a, np.nan)) / nanmean_rows(np.where(both, b, np.nan)) - 1.0


def two_stage(grids: np.ndarray | Sequence[np.ndarray], statistic: Statistic = mean_of, confidence: float = 0.95,
              resamples: int = 2000, seed: int = 0) -> Estimate:
    """``statistic`` over one or more seeds x draws grids of the same shape (paired cell by cell), with its two-stage
    bootstrap interval: each replicate draws S seeds and D draws with replacement and keeps every chosen seed on
    every chosen draw. ``per_seed`` is the statistic on each seed's row alone."""
    gs = [np.asarray(grids, float)] if isinstance(grids, np.ndarray) else [np.asarray(g, float) for g in grids]
    if gs[0].ndim == 1:
        gs = [g[None, :] for g in gs]
    n_seeds, n_draws = gs[0].shape
    value = float(statistic(*(g.reshape(1, -1) for g in gs))[0])
    per_seed = tuple(float(statistic(*(g[k:k + 1] for g in gs))[0]) for k in range(n_seeds))
    if n_draws == 0 or not np.isfinite(value):
        return Estimate(value, np.nan, np.nan, np.array([]), per_seed)
    si, di = resample_indices(n_seeds, n_draws, resamples, seed)
    cells = [g[si[:, :, None], di[:, None, :]].reshape(resamples, -1) for g in gs]
    reps = np.asarray(statistic(*cells), float)
    finite = reps[np.isfinite(reps)]
    if len(finite) == 0:
        return Estimate(value, np.nan, np.nan, reps, per_seed)
    lo, hi = np.quantile(finite, [(1 - confidence) / 2, (1 + confidence) / 2])
    return Estimate(value, float(min(lo, value)), float(max(hi, value)), reps, per_seed)


def _flipped_means(d: np.ndarray, resamples: int, seed: int) -> tuple[np.ndarray, bool]:
    """The means of ``d`` under sign flips: every flip for up to 16 values (exact), else ``resamples`` random ones."""
    if len(d) <= 16:
        signs = 1 - 2 * ((np.arange(2 ** len(d))[:, None] >> np.arange(len(d))) & 1)
        return (signs * d).mean(1), True
    rng = np.random.default_rng(seed)
    return (rng.choice(np.array([-1.0, 1.0]), (resamples, len(d))) * d).mean(1), False


def _tail(extreme: np.ndarray, exact: bool) -> float:
    """The share of flips as extreme as the observed: exact over every flip, (count + 1) / (R + 1) over random ones."""
    return float(np.mean(extreme)) if exact else float((np.count_nonzero(extreme) + 1) / (len(extreme) + 1))


def sign_flip_p(d: np.ndarray, resamples: int = 9999, seed: int = 0) -> float:
    """Two-sided p of "the paired differences ``d`` have mean 0" by flipping their signs (a permutation test of the
    mean, exact over every flip for up to 16 pairs, random flips beyond); NaN entries (a pair not both finished)
    out. NaN with fewer than two pairs."""
    d = np.asarray(d, float)
    d = d[np.isfinite(d)]
    if len(d) < 2:
        return float("nan")
    means, exact = _flipped_means(d, resamples, seed)
    return _tail(np.abs(means) >= abs(d.mean()) * (1 - 1e-12), exact)


def sign_flip_one_sided(d: np.ndarray, alternative: str, resamples: int = 9999, seed: int = 0) -> float:
    """One-sided p of the sign-flip test of the mean of ``d``: against "mean >= 0" for ``alternative="less"``, against
    "mean <= 0" for ``"greater"``; NaN entries out, NaN with fewer than two."""
    d = np.asarray(d, float)
    d = d[np.isfinite(d)]
    if len(d) < 2:
        return float("nan")
    means, exact = _flipped_means(d, resamples, seed)
    slack = 1e-12 * np.abs(d).mean()
    return _tail(means <= d.mean() + slack if alternative == "less" else means >= d.mean() - slack, exact)


def ratio_margin_p(a: np.ndarray, b: np.ndarray, ratio: float, alternative: str, resamples: int = 9999,
                   seed: int = 0) -> float:
    """One training run's test of a relative margin, paired: "mean(a) < ratio mean(b)" (``alternative="less"``) or
    "> ratio mean(b)" (``"greater"``) as the one-sided sign-flip test of a - ratio b over the pairs both finished;
    unlike a bootstrap of the ratio it stays valid for a handful of pairs (two pairs give p >= 1/4)."""
    return sign_flip_one_sided(np.asarray(a, float) - ratio * np.asarray(b, float), alternative, resamples, seed)


def mcnemar_p(a: np.ndarray, b: np.ndarray) -> float:
    """Exact two-sided McNemar p of paired successes (booleans, pair by pair): the binomial test of the discordant
    pairs; 1 when there are none."""
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    only_a, only_b = int(np.sum(a & ~b)), int(np.sum(~a & b))
    if only_a + only_b == 0:
        return 1.0
    return float(stats.binomtest(only_a, only_a + only_b, 0.5).pvalue)


def holm(p: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values of one family (NaN entries are not in the family and stay NaN)."""
    p = np.asarray(p, float)
    out = np.full(p.shape, np.nan)
    idx = np.flatnonzero(np.isfinite(p))
    m = len(idx)
    if m == 0:
        return out
    order = idx[np.argsort(p[idx], kind="stable")]
    adjusted = np.maximum.accumulate((m - np.arange(m)) * p[order])
    out[order] = np.minimum(adjusted, 1.0)
    return out


def win_scores(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per pair, 1 where ``a`` is lower (better) than ``b``, 0.5 on a tie, 0 where higher; a failed episode (NaN or
    +inf) ranks worst, two failed ones tie. The mean of the scores is rliable's probability of improvement, paired."""
    a = np.where(np.isfinite(a), a, np.inf)
    b = np.where(np.isfinite(b), b, np.inf)
    return np.where(a < b, 1.0, np.where(a == b, 0.5, 0.0))


def clopper_pearson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The exact two-sided interval of a binomial share (k of n): for "holds in k of S", the share of training runs
    where a claim holds."""
    if n == 0:
        return (np.nan, np.nan)
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=confidence, method="exact")
    return float(ci.low), float(ci.high)


def prediction_interval(x: Sequence[float], level: float) -> tuple[float, float]:
    """Where one more draw of what gave ``x`` lies with probability ``level``, for normal draws: mean +- t s sqrt(1 +
    1/n) with Student's t at n - 1 degrees of freedom; a single point where the values are equal (or n = 1)."""
    x = np.asarray(x, float)
    n = len(x)
    if n < 2 or np.ptp(x) == 0:
        return float(x.mean()), float(x.mean())
    half = stats.t.ppf(0.5 + level / 2, n - 1) * x.std(ddof=1) * np.sqrt(1 + 1 / n)
    return float(x.mean() - half), float(x.mean() + half)


def wilson(successes: int, n: int, confidence: float) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (one training run's episodes, independent given the run)."""
    if n == 0:
        return (np.nan, np.nan)
    z = stats.norm.ppf(0.5 + confidence / 2)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    # at p = 0 or 1 a bound equals p exactly in closed form; rounding may put it a few ulp on the wrong side
    return float(min(centre - half, p)), float(max(centre + half, p))


def bootstrap_mean(x: np.ndarray, confidence: float, resamples: int, seed: int) -> tuple[float, float, float]:
    """Mean and its percentile-bootstrap interval over independent values (one training run's draws)."""
    x = np.asarray(x, float)
    if len(x) == 0:
        return (np.nan, np.nan, np.nan)
    if len(x) < 2 or np.ptp(x) == 0:
        return (float(x.mean()), float(x.mean()), float(x.mean()))
    res = stats.bootstrap((x,), np.mean, confidence_level=confidence, n_resamples=resamples,
                          method="percentile", random_state=np.random.default_rng(seed))
    ci = res.confidence_interval
    return float(x.mean()), float(ci.low), float(ci.high)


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
