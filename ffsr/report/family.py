"""The paired tests that one section's claims rest on, adjusted together (Holm) and phrased alike.

A section names its tests up front (:meth:`Family.of`); each test is a :class:`ffsr.study.stats.Comparison` of two
variants on one metric over the section's episodes, computed once however many claims use it, and the family's
p-values are Holm-adjusted together. A claim then asks :meth:`Family.state` of "a better than b" (holds,
contradicted, tied, not shown: ``ffsr.report.claims``) or :meth:`Family.better` (the first of them as a bool) and
quotes :meth:`Family.evidence`.

The margin of a tie (docs/statistics.md, "Four states"): a difference of means within ``TIE_MARGIN`` of the two
variants' mean, a difference of success rates within ``RATE_MARGIN``, shown by the difference's whole interval
lying inside it (a tie outranks significance: a significant difference inside the margin is still too small to
matter). ``TIE_MARGIN`` is 1 %, below the smallest difference the paper ranks two methods by (case 1's
RMSE, DK-FOSMC 0.122 m against TFO-MPC 0.124 m: 1.6 %), so a tie never hides a difference of the size the paper
reads as one. ``RATE_MARGIN`` is one point, one draw in a hundred: the resolution of one seed's success rate.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

from ffsr.report.claims import CONTRADICTED, HOLDS, NOT_SHOWN, TIED
from ffsr.report.numbers import signed
from ffsr.study.inference import Estimate, holm
from ffsr.study.stats import Comparison, Grids, compare, seeds_floor, seeds_needed

Test = tuple[str, str, str]   # (a, b, metric): a against b
TIE_MARGIN = 0.01    # a difference of means within 1 % of their mean is a tie (the module's docstring says why)
RATE_MARGIN = 0.01   # a difference of success rates within one point is a tie


def resamples_for(tests: int, significance: float) -> int:
    """Bootstrap and sign-flip replicates enough that the smallest p a random sign flip can give (2 / (R + 1)) is a
    tenth of the smallest Holm threshold, significance / tests."""
    return max(2000, math.ceil(20 * tests / significance))


@dataclass
class Family:
    name: str
    significance: float
    results: dict[Test, Comparison]
    adjusted: dict[Test, float]
    one_run: bool
    extra: dict[str, float]            # a margin test's Holm p, by its name
    computed_alike: Callable[[Test], Comparison] | None = field(default=None, repr=False)   # on the same episodes
    described: dict[Test, Comparison] = field(default_factory=dict)   # comparisons quoted, not tested
    scale: dict[Test, float] = field(default_factory=dict)   # a test's mean of both variants over its finished pairs
    asked: dict[Test, Test] = field(default_factory=dict)     # a test as a section first named it (a against b)
    confidence: float = 0.95                                  # the level of the intervals a tie is read from

    @classmethod
    def of(cls, name: str, grids: Grids, tests: list[Test], confidence: float, significance: float, seed: int,
           extra: dict[str, float] | None = None) -> "Family":
        """The tests ``tests`` on ``grids``, a test and its mirror (b against a) counted once, adjusted together with
        the p-values of ``extra`` (tests a section computes itself: a margin's one-sided test)."""
        unique = list(dict.fromkeys(_key(t) for t in tests))
        extra = dict(extra or {})
        r = resamples_for(len(unique) + len(extra), significance)
        results = {t: compare(grids, *t, confidence, r, seed) for t in unique}
        adjusted = holm([results[t].p for t in unique] + list(extra.values()))
        return cls(name, significance, results, dict(zip(unique, adjusted)), len(grids.seeds) == 1,
                   dict(zip(extra, adjusted[len(unique):])), lambda t: compare(grids, *t, confidence, r, seed),
                   scale={t: _scale(grids, t) for t in unique},
                   asked={_key(t): t for t in reversed(tests)}, confidence=confidence)

    def improvement(self, a: str, b: str, metric: str) -> Estimate:
        """The probability that ``a`` is better than ``b`` on a random pair (:class:`Comparison`'s ``improvement``):
        the family's own comparison where it holds one, else one computed alike and kept, outside the family's
        adjustment (a description, not a test)."""
        key = _key((a, b, metric))
        if key not in self.results and key not in self.described:
            self.described[key] = self.computed_alike(key)
        c = self.results.get(key) or self.described[key]
        return c.improvement if key[0] == a else c.improvement.complement()

    def adjusted_extra(self, name: str) -> float:
        return self.extra[name]

    def _get(self, a: str, b: str, metric: str) -> tuple[Comparison, float, float]:
        """The comparison, adjusted p and the sign that turns it into ``a`` against ``b``."""
        key = _key((a, b, metric))
        return self.results[key], self.adjusted[key], 1.0 if key[0] == a else -1.0

    def difference(self, a: str, b: str, metric: str) -> float:
        c, _, sign = self._get(a, b, metric)
        return sign * c.difference.value

    def better(self, a: str, b: str, metric: str) -> bool:
        """``a`` better than ``b`` (lower mean of a metric over the pairs both finished; higher success rate), the
        Holm-adjusted p below the level, and not a tie (:meth:`state` holds)."""
        return self.state(a, b, metric) == HOLDS

    def state(self, a: str, b: str, metric: str) -> str:
        """The state of "``a`` better than ``b`` on ``metric``": tied where the difference's whole interval lies inside
        the tie's margin (an equivalence, significant or not: a difference too small to matter), else holds or
        contradicted where the Holm-adjusted p is below the level (by the difference's sign), else not shown."""
        c, adj, sign = self._get(a, b, metric)
        half = RATE_MARGIN if metric == "success" else TIE_MARGIN * abs(self.scale.get(_key((a, b, metric)), np.nan))
        low, high = self._tie_interval(c)
        if -half <= low and high <= half:
            return TIED
        d = sign * c.difference.value
        if d != 0 and adj < self.significance:
            return HOLDS if (d > 0 if metric == "success" else d < 0) else CONTRADICTED
        return NOT_SHOWN

    def _tie_interval(self, c: Comparison) -> tuple[float, float]:
        """The interval a tie is read from: within one run the difference's bootstrap interval; over several seeds,
        with the seed the unit, Student's t interval of the seeds' own mean differences at S - 1 degrees of freedom
        (the two-stage bootstrap's is too narrow over a handful of seeds: docs/statistics.md)."""
        d = c.difference
        if self.one_run:
            return min(d.low, d.high), max(d.low, d.high)
        x = np.asarray([v for v in d.per_seed if np.isfinite(v)], float)
        if len(x) < 2:
            return -np.inf, np.inf
        half = stats.t.ppf(0.5 + self.confidence / 2, len(x) - 1) * x.std(ddof=1) / np.sqrt(len(x))
        return float(x.mean() - half), float(x.mean() + half)

    @staticmethod
    def margin(metric: str) -> str:
        """The tie's margin of a metric, as a sentence says it."""
        return f"{RATE_MARGIN * 100:g} point" if metric == "success" else f"{TIE_MARGIN:.0%}"

    def evidence(self, a: str, b: str, metric: str, fmt: str = ".3g") -> str:
        """"D [lo, hi]": the difference of ``a`` against ``b`` with its interval (its p, Holm p and pairs are in
        :meth:`table`, once per family)."""
        c, _, sign = self._get(a, b, metric)
        lo, hi = sorted((sign * c.difference.low, sign * c.difference.high))
        return f"{signed(sign * c.difference.value, fmt)} [{signed(lo, fmt)}, {signed(hi, fmt)}]"

    def table(self, label: Callable[[str], str] = str) -> list[str]:
        """The family's tests once, as a markdown table: each test's difference [interval], p, Holm p, the pairs it
        ran on (a success test: the pairs both ran; a metric: the pairs both finished) and its state."""
        rows = [f"**The tests of {self.name}** ({self.describe()}):", "",
                "| a | against | metric | a - b [interval] | p | Holm p | pairs | state |", "|---|---|---|---|---|---|---|---|"]
        for key, c in self.results.items():
            a, b, m = self.asked.get(key, key)
            rows.append(f"| {label(a)} | {label(b)} | {m.upper()} | {self.evidence(a, b, m)} | {c.p:.2g} | "
                        f"{self.adjusted[key]:.2g} | {c.pairs if m == 'success' else c.finished} | "
                        f"{self.state(a, b, m)} |")
        rows += [f"| {name} | - | margin test | - | - | {p:.2g} | - | - |" for name, p in self.extra.items()]
        return rows + [""]

    @property
    def tests(self) -> int:
        return len(self.results) + len(self.extra)

    @property
    def seeds(self) -> int:
        """Training seeds the family's tests run over (1 within one run)."""
        c = next(iter(self.results.values()), None)
        return 1 if self.one_run or c is None else len(c.difference.per_seed)

    def resolves(self) -> bool:
        """Whether the family's tests can reach its strictest Holm threshold at all: within one run always (the draws
        are many), over S seeds only where the exact floor 2 / 2^S lies below significance / tests."""
        return self.one_run or seeds_floor(self.seeds) < self.significance / max(self.tests, 1)

    def describe(self) -> str:
        test = ("the sign-flip permutation test of the mean difference, McNemar's of the success difference" if
                self.one_run else "the exact sign-flip test over the training seeds' mean differences")
        text = (f"{self.tests} paired tests ({test}), Holm-adjusted together as the family '{self.name}'; "
                f"'significantly' means a Holm p below {self.significance:g}")
        if not self.one_run:
            text += (f". Over {self.seeds} seeds no p goes below {seeds_floor(self.seeds):.3g}, so "
                     + ("every comparison can be decided" if self.resolves() else
                        f"none can be significant: {seeds_needed(self.tests, self.significance)} seeds would "
                        "decide them"))
        return text


def _scale(grids: Grids, t: Test) -> float:
    """The mean of both variants of ``t`` over the pairs both finished (a success test: their mean rate)."""
    a, b, metric = t
    xa, xb = grids(a, metric), grids(b, metric)
    both = np.isfinite(xa) & np.isfinite(xb)
    return float((xa[both].mean() + xb[both].mean()) / 2) if both.any() else float("nan")


def _key(t: Test) -> Test:
    a, b, m = t
    return (a, b, m) if a <= b else (b, a, m)


def strict_best(values: dict[str, float], lowest: bool = True) -> tuple[str | None, list[str]]:
    """The strictly best key of ``values`` (NaN ranked worst) and the keys tied at the best value; the first is None
    on a tie."""
    clean = {k: (v if np.isfinite(v) else (np.inf if lowest else -np.inf)) for k, v in values.items()}
    best = min(clean.values()) if lowest else max(clean.values())
    tied = [k for k, v in clean.items() if v == best]
    return (tied[0] if len(tied) == 1 else None), tied
