"""The paired tests that one section's claims rest on, adjusted together (Holm) and phrased alike.

A section names its tests up front (:meth:`Family.of`); each test is a :class:`ffsr.study.stats.Comparison` of two
variants on one metric over the section's episodes, computed once however many claims use it, and the family's
p-values are Holm-adjusted together. A claim then asks :meth:`Family.better` ("a's mean below b's", or "a succeeds
more often", with the adjusted p below the level) and quotes :meth:`Family.evidence`.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ffsr.report.numbers import signed
from ffsr.study.inference import Estimate, holm
from ffsr.study.stats import Comparison, Grids, compare, seeds_floor, seeds_needed

Test = tuple[str, str, str]   # (a, b, metric): a against b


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
                   dict(zip(extra, adjusted[len(unique):])), lambda t: compare(grids, *t, confidence, r, seed))

    def improvement(self, a: str, b: str, metric: str) -> Estimate:
        """The probability that ``a`` is better than ``b`` on a random pair (:class:`Comparison`'s ``improvement``):
        the family's own comparison where it holds one, else one computed alike and kept, outside the family's
        adjustment (a description, not a test)."""
        key = _key((a, b, metric))
        if key not in self.results and key not in self.described:
            self.described[key] = self.computed_alike(key)
        c = self.results.get(key) or self.described[key]
        return c.improvement if key[0] == a else c.improvement.complement()

    def adjusted_p(self, a: str, b: str, metric: str) -> float:
        return self._get(a, b, metric)[1]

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
        """``a`` better than ``b`` (lower mean of a metric over the pairs both finished; higher success rate) and the
        Holm-adjusted p below the level."""
        d = self.difference(a, b, metric)
        good = d > 0 if metric == "success" else d < 0
        return bool(good and self._get(a, b, metric)[1] < self.significance)

    def evidence(self, a: str, b: str, metric: str, fmt: str = ".3g") -> str:
        """"diff D [lo, hi], p = .., Holm p = .., n pairs" of a against b."""
        c, adj, sign = self._get(a, b, metric)
        lo, hi = sorted((sign * c.difference.low, sign * c.difference.high))
        n = c.pairs if metric == "success" else c.finished
        what = "pairs" if metric == "success" else "pairs both finished"
        return (f"{signed(sign * c.difference.value, fmt)} [{signed(lo, fmt)}, {signed(hi, fmt)}], p = {c.p:.2g}, "
                f"Holm p = {adj:.2g}, "
                f"{n} {what}")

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
