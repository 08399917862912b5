"""The paper's Monte Carlo claims under every fair reading the study ran, and the verdict that survives them.

A reading is one way of taking what the paper leaves open: the default (controller.model, each baseline's default
form of its gains), a lifted model that is another reading of the paper's DKN (``tables.model_readings``: the
identity start, docs/learning.md) run by every controller that uses a model, or the other reading of one
controller's gains (the Monte Carlo's ``mc.ablation.readings``, docs/control.md). Under a reading its variants stand
in for the main ones on the draws they ran, and the section's claims are tested again, on every training seed.

The verdict: **reproduced** where a claim holds on every seed under every reading, **not reproduced** where it holds
on none under any, **depends on the seed** where under every reading some seeds hold it and some do not, and
**depends on the reading** otherwise, naming the readings that hold it on every seed, on none, and on some.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

import pandas as pd

from ffsr.report.claims import Block, Section, claims_json
from ffsr.report.closed_loop import mc_claims
from ffsr.report.tables import markdown
from ffsr.study.stats import summarize

DEFAULT = "default"
READING_VARIANT = re.compile(r"([^@\[]+)\[(.+)\]")


@dataclass(frozen=True)
class Reading:
    """``swaps``: main variant -> the variant that stands in for it."""

    name: str
    label: str
    swaps: dict[str, str] = field(default_factory=dict)


def readings_of(variants: set[str], controllers: dict, model_readings: tuple[str, ...]) -> list[Reading]:
    """The default, then every model reading every controller that runs on a lifted model ran (``controllers``: the
    provenance's, with ``uses_model``), then every gain reading."""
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
    return out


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
    state = {r: "holds" if k == n else "fails" if k == 0 else "by seed" for r, (k, n) in held.items()}
    if set(state.values()) == {"holds"}:
        return "reproduced"
    if set(state.values()) == {"fails"}:
        return "not reproduced"
    if set(state.values()) == {"by seed"}:
        return "depends on the seed"
    parts = [f"{word}: {', '.join(r for r, st in state.items() if st == word)}"
             for word in ("holds", "fails", "by seed") if word in state.values()]
    return f"depends on the reading ({'; '.join(parts)})"


def over_readings(episodes: dict[int, pd.DataFrame], provenance: dict[int, dict], model_readings: tuple[str, ...],
                  significance: float) -> tuple[pd.DataFrame, list[Block]]:
    """Per Monte Carlo claim: holds on k of S seeds under each reading, and the verdict. ``episodes[k]`` and
    ``provenance[k]``: seed k's Monte Carlo outputs."""
    seeds = sorted(episodes)
    controllers = provenance[seeds[0]]["controllers"]
    variants = set.intersection(*(set(episodes[k].variant) for k in seeds))
    reads = readings_of(variants, controllers, model_readings)
    verdicts: dict[str, dict[str, dict[int, bool]]] = {}
    texts: dict[str, str] = {}
    for r in reads:
        for k in seeds:
            for name, c in claims_under(episodes[k], provenance[k], r, significance).items():
                texts.setdefault(name, c["text"])
                if c.get("holds") is not None:
                    verdicts.setdefault(name, {}).setdefault(r.name, {})[k] = bool(c["holds"])
    rows = []
    for name, text in texts.items():
        per = verdicts.get(name, {})
        rows.append({"claim": name, "text": text,
                     **{r.name: (f"{sum(per[r.name].values())} of {len(per[r.name])}" if r.name in per else "-")
                        for r in reads},
                     "verdict": verdict(per)})
    table = pd.DataFrame(rows)
    lines: list[Block] = [
        f"Each of the paper's Monte Carlo claims on every training seed ({len(seeds)}) under every reading the study "
        "ran: the default; " + "; ".join(f"`{r.name}` ({r.label})" for r in reads[1:]) + ". A reading's variants "
        "stand in for the main ones on the draws they ran. A claim is **reproduced** where it holds on every seed "
        "under every reading, **not reproduced** where it holds on none under any, **depends on the seed** where "
        "under every reading only some seeds hold it, and **depends on the reading** otherwise. "
        "tables/claims_over_readings.csv has the table.", "",
        markdown(table.drop(columns=["claim"]))] if rows else ["No Monte Carlo claim was tested under any reading."]
    return table, lines
