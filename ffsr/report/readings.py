"""The paper's closed-loop claims (the cases' and the Monte Carlo's) under every fair reading the stages ran, and the
verdict that survives them.

A reading is one way of taking what the paper leaves open: the default (controller.model, each baseline's default
form of its gains), a lifted model that is another reading of the paper's DKN (``tables.model_readings``, i.e.
``readings.models``: the identity start, docs/learning.md) run by every controller that uses a model, or the other
reading of one controller's gains (``readings.gains``, docs/control.md), or a success threshold drawn elsewhere
(``tables.success_readings``, the Monte Carlo's claims only: ffsr/report/threshold.py), or a declared variant of
each case (``tables.case_variants``: the cases at the paper's scale, the cases' claims only), or every controller's
tuned gains (``controller.gains=tuned``: the cases and the Monte Carlo run again with them). Under a reading its
variants stand in for the main ones (in a case, in its ``readings.csv``; in the Monte Carlo, on the draws they ran),
and the claims are tested again, on every training seed; a source that did not run a reading is not tested under it.

The verdict: **reproduced** where a claim holds on every seed under every reading, **not reproduced** where it holds
on none under any, **depends on the seed** where under every reading some seeds hold it and some do not, and
**depends on the reading** otherwise, naming the readings that hold it on every seed ("holds"), on none ("on no
seed"), and on some ("by seed").
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

import pandas as pd

from ffsr.report.claims import Block, Section, claims_json
from ffsr.report.closed_loop import case_claims, mc_claims
from ffsr.report.tables import case_table, markdown
from ffsr.report.threshold import with_tolerance
from ffsr.study.stats import summarize

DEFAULT = "default"
WHERE = {"case1": "case 1", "case2": "case 2", "monte_carlo": "Monte Carlo"}   # a claim's source, by its section
READING_VARIANT = re.compile(r"([^@\[]+)\[(.+)\]")


@dataclass(frozen=True)
class Reading:
    """``swaps``: main variant -> the variant that stands in for it; ``tolerance``: the success threshold, where the
    reading draws it elsewhere (``tables.success_readings``: ffsr/report/threshold.py)."""

    name: str
    label: str
    swaps: dict[str, str] = field(default_factory=dict)
    tolerance: float | None = None   # [m] a success threshold read otherwise (the Monte Carlo's claims only)
    case_variant: str = ""           # the cases' claims on this declared variant of each case (paper_scale)
    gains: str = "paper"             # the stages' runs with these gains (controller.gains: tuned)


def tolerance_name(tolerance: float) -> str:
    return f"success<={tolerance * 100:g}cm"


def readings_of(variants: set[str], controllers: dict, model_readings: tuple[str, ...],
                tolerances: tuple[float, ...] = ()) -> list[Reading]:
    """The default, then every model reading every controller that runs on a lifted model ran (``controllers``: the
    provenance's, with ``uses_model``), then every gain reading, then every success threshold of ``tolerances`` [m]."""
    label = lambda c: controllers.get(c, {}).get("label", c)   # noqa: E731
    out = [Reading(DEFAULT, "the default reading")]
    users = [c for c, spec in controllers.items() if spec.get("uses_model", True)]
    for m in model_readings:
        swaps = {c: f"{c}@{m}" for c in users}
        if users and all(v in variants for v in swaps.values()):
            out.append(Reading(m, f"the lifted model {m}", swaps))
    for v in sorted(variants):
        match = READING_VARIANT.fullmatch(v)
        if match and match.group(1) in controllers:
            out.append(Reading(v, f"{label(match.group(1))} with {match.group(2)}", {match.group(1): v}))
    return out + [Reading(tolerance_name(t), f"success within {t * 100:g} cm", tolerance=t) for t in tolerances]


def under(episodes: pd.DataFrame, reading: Reading, main: list[str], draws: int) -> pd.DataFrame:
    """The main variants on draws 0 .. draws-1, each swapped variant in place of its main one (renamed to it)."""
    part = episodes[episodes.episode < draws]
    part = part[~part.variant.isin(reading.swaps)]
    back = {v: c for c, v in reading.swaps.items()}
    part = part.assign(variant=part.variant.map(lambda v: back.get(v, v)))
    return part[part.variant.isin(main)]


def claims_under(episodes: pd.DataFrame, provenance: dict, reading: Reading, significance: float) -> dict:
    """The Monte Carlo section's claims (``claims_json`` names) of one seed's episodes under ``reading``."""
    mc, controllers = provenance["mc"], provenance["controllers"]
    main = list(controllers)
    draws = int(mc["ablation"]["episodes"]) if reading.swaps else int(episodes.episode.max()) + 1
    frame = under(episodes, reading, main, draws)
    if reading.tolerance is not None:
        frame = with_tolerance(frame, reading.tolerance)
    summary = summarize(frame, float(mc["confidence"]), int(mc["bootstrap_resamples"]), int(provenance["seed"]),
                        mc["reference"])
    blocks = mc_claims(summary, frame, float(mc["confidence"]), controllers, mc["reference"], significance,
                       int(provenance["seed"]))
    return claims_json([Section("monte_carlo", "", blocks)])


def verdict(per_reading: dict[str, dict[int, bool]]) -> str:
    """reproduced / not reproduced / depends on the seed / depends on the reading (which readings hold it on every
    seed, on none, on some) from each reading's verdict per seed."""
    held = {r: (sum(v.values()), len(v)) for r, v in per_reading.items() if v}
    if not held:
        return "not tested"
    state = {r: "holds" if k == n else "on no seed" if k == 0 else "by seed" for r, (k, n) in held.items()}
    if set(state.values()) == {"holds"}:
        return "reproduced"
    if set(state.values()) == {"on no seed"}:
        return "not reproduced"
    if set(state.values()) == {"by seed"}:
        return "depends on the seed"
    parts = [f"{word}: {', '.join(r for r, st in state.items() if st == word)}"
             for word in ("holds", "on no seed", "by seed") if word in state.values()]
    return f"depends on the reading ({'; '.join(parts)})"


@dataclass(frozen=True)
class CaseOutputs:
    """One case of one training seed: metrics.csv, readings.csv, provenance.json, and the paper's table of it."""

    case: int
    metrics: pd.DataFrame
    readings: pd.DataFrame
    provenance: dict
    paper: object
    variant: str = ""   # a declared variant of the case (tables.case_variants: paper_scale): a reading of its own
    gains: str = "paper"   # the run's controller.gains (tuned: a reading of its own)

    @property
    def variants(self) -> set[str]:
        return set(self.metrics.method) | (set(self.readings.variant) if "variant" in self.readings else set())


@dataclass(frozen=True)
class MonteCarloOutputs:
    """The Monte Carlo study of one training seed: episodes.parquet and provenance.json."""

    episodes: pd.DataFrame
    provenance: dict
    gains: str = "paper"   # the run's controller.gains (tuned: a reading of its own)

    @property
    def variants(self) -> set[str]:
        return set(self.episodes.variant)


def case_under(c: CaseOutputs, reading: Reading) -> pd.DataFrame:
    """The case's metrics with each swapped controller's row replaced by its variant's (in the main order)."""
    if not reading.swaps:
        return c.metrics
    swapped = c.readings[c.readings.variant.isin(list(reading.swaps.values()))].drop(columns=["variant"])
    frame = pd.concat([c.metrics[~c.metrics.method.isin(list(reading.swaps))], swapped])
    order = {m: i for i, m in enumerate(c.metrics.method)}
    return frame.sort_values("method", key=lambda col: col.map(order)).reset_index(drop=True)


def case_claims_under(c: CaseOutputs, reading: Reading) -> dict:
    """The case's claims (``claims_json`` names, ``case<n>/...``) under ``reading``."""
    controllers = c.provenance["controllers"]
    claims, _ = case_claims(c.case, case_table(case_under(c, reading), c.paper, controllers), controllers)
    return claims_json([Section(f"case{c.case}", "", claims)])


def applies(reading: Reading, source) -> bool:
    """Whether ``source`` ran ``reading``: its variants; a success threshold only on the Monte Carlo; a case variant
    only on that variant of a case, and every other reading only on the cases themselves."""
    if source.gains != reading.gains:
        return False
    if reading.tolerance is not None and not isinstance(source, MonteCarloOutputs):
        return False
    if isinstance(source, CaseOutputs) and source.variant != reading.case_variant:
        return False
    if reading.case_variant and not isinstance(source, CaseOutputs):
        return False
    return set(reading.swaps.values()) <= source.variants


def over_readings(mc: dict[int, MonteCarloOutputs], cases: dict[int, list[CaseOutputs]],
                  model_readings: tuple[str, ...], significance: float,
                  tolerances: tuple[float, ...] = ()) -> tuple[pd.DataFrame, list[Block]]:
    """Per closed-loop claim of the paper: holds on k of S seeds under each reading, and the verdict. ``mc[k]`` and
    ``cases[k]``: seed k's outputs (the same seeds in both); ``tolerances``: success thresholds [m] read as readings."""
    seeds = sorted(mc)
    sources = {k: [mc[k], *cases.get(k, [])] for k in seeds}
    controllers = mc[seeds[0]].provenance["controllers"]
    variants = set.intersection(*(set.union(*(src.variants for src in sources[k])) for k in seeds))
    case_variants = sorted(set.intersection(*({src.variant for src in sources[k]
                                              if isinstance(src, CaseOutputs) and src.variant} for k in seeds)))
    gains = sorted(set.intersection(*({src.gains for src in sources[k]} for k in seeds)) - {"paper"})
    reads = readings_of(variants, controllers, model_readings, tolerances) + [
        Reading(v, f"the cases at {v.replace('_', ' ')}", case_variant=v) for v in case_variants] + [
        Reading(g, f"every controller's {g} gains (docs/tuning.md)", gains=g) for g in gains]
    verdicts: dict[str, dict[str, dict[int, bool]]] = {}
    texts: dict[str, str] = {}
    for r in reads:
        for k in seeds:
            found = {}
            for src in sources[k]:
                if not applies(r, src):
                    continue
                found |= (claims_under(src.episodes, src.provenance, r, significance)
                          if isinstance(src, MonteCarloOutputs) else case_claims_under(src, r))
            for name, c in found.items():
                texts.setdefault(name, c["text"])
                if c.get("holds") is not None:
                    verdicts.setdefault(name, {}).setdefault(r.name, {})[k] = bool(c["holds"])
    rows = []
    for name, text in texts.items():
        per = verdicts.get(name, {})
        rows.append({"claim": name, "where": WHERE.get(name.split("/")[0], name.split("/")[0]), "text": text,
                     **{r.name: (f"{sum(per[r.name].values())} of {len(per[r.name])}" if r.name in per else "-")
                        for r in reads},
                     "verdict": verdict(per)})
    table = pd.DataFrame(rows)
    lines: list[Block] = [
        f"Each of the paper's closed-loop claims (the cases' and the Monte Carlo's) on every training seed "
        f"({len(seeds)}) under every reading the stages ran: the default; "
        + "; ".join(f"`{r.name}` ({r.label})" for r in reads[1:]) + ". A reading's variants stand in for the main "
        "ones (in the Monte Carlo, on the draws they ran; \"-\": a reading no stage of the claim ran). A claim is "
        "**reproduced** where it holds on every seed under every reading, **not reproduced** where it holds on none "
        "under any, **depends on the seed** where under every reading only some seeds hold it, and **depends on the "
        "reading** otherwise. tables/claims_over_readings.csv has the table.", "",
        markdown(table.drop(columns=["claim"]))] if rows else ["No closed-loop claim was tested under any reading."]
    return table, lines
