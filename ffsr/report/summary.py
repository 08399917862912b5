"""The report's first screen: every claim the paper makes with its verdict, then the reproduction's own claims.

A paper claim is one of the sections ``PAPER`` (Tables 3-4, the two cases, the Monte Carlo re-test of the cases'
rankings, on seed 0's models and over every seed's pooled). Its verdict is the readings' rule
(``ffsr.report.readings``) where the claim was tested under readings, else the seeds': **reproduced** where it holds
on every seed that tested it, **not reproduced** on none (with the seeds' states: contradicted, tied, not shown),
**depends on the seed** otherwise, and **seed 0 only** where only seed 0's outputs can test it (Table 4's open-loop
column). A claim tested once over every seed together (``Section.pooled``) is reproduced where that test holds.
The note says what decides a verdict that is not "reproduced": the readings that hold it and those that do not, or
the claim's own reason on seed 0.
"""
from __future__ import annotations

import re

import pandas as pd

from ffsr.report.claims import seeds_word, state_of
from ffsr.report.tables import markdown

PAPER = {"learning": "Tables 3-4", "prediction": "Table 4", "case1": "case 1", "case2": "case 2",
         "monte_carlo": "Monte Carlo, per seed", "monte_carlo_seeds": "Monte Carlo, seeds pooled"}
NOTE_WORDS = 18   # a note longer than this is cut, its claim's full numbers are in claims.json


def _short(text: str, words: int = NOTE_WORDS) -> str:
    parts = text.split()
    return " ".join(parts[:words]) + (" ..." if len(parts) > words else "")


def _cell(text: str) -> str:
    """``text`` safe in a markdown table cell (a norm's bars would end the cell)."""
    return text.replace("|", "\\|")


def seeds_verdict(row) -> tuple[str, str]:
    """(verdict, 'k of S') of a claim from tables/claims_over_seeds.csv's row (None: not over seeds)."""
    if row is None:
        return "", ""
    k, n = int(row.holds), int(row.evaluated)
    if n <= 1:
        return f"seed 0 only: {row.states}", f"{k} of {n}"
    return seeds_word(k, n, row.states), f"{k} of {n}"


def one_test_verdict(claim: dict) -> tuple[str, str]:
    """(verdict, seeds) of a claim tested once over several seeds together, or on seed 0 alone."""
    state = state_of(claim)
    if claim.get("counted"):
        k, n = claim["counted"]
        return seeds_word(k, n, state), f"{k} of {n}"
    pooled = claim.get("pooled", 0)
    if not pooled:
        return f"seed 0 only: {state}", "1 of 1"
    return ("reproduced" if state == "holds" else f"not reproduced: {state}"), f"{pooled} pooled"


def split_verdict(verdict: str) -> tuple[str, str]:
    """("depends on the reading", "holds: a; on no seed: b") from the readings' verdict string."""
    m = re.fullmatch(r"depends on the reading \((.*)\)", verdict)
    return ("depends on the reading", m.group(1)) if m else (verdict, "")


def claim_rows(claims: dict, over_seeds: pd.DataFrame | None, paper: bool) -> pd.DataFrame:
    """One row per claim of the paper's sections (``paper``) or of every other section: where, the claim, its verdict,
    the seeds holding it under the default reading, and a note."""
    seeds = {} if over_seeds is None else {r.claim: r for r in over_seeds.itertuples()}
    rows = []
    for name, c in claims.items():
        section = name.split("/")[0]
        if (section in PAPER) != paper or c.get("holds") is None and not c.get("verdict") and not c.get("skipped"):
            continue
        where = PAPER.get(section, section.replace("_", " "))
        if c.get("skipped"):
            rows.append({"where": where, "claim": c["text"], "verdict": "not tested", "seeds": "-",
                         "note": _cell(_short(c["skipped"]))})
            continue
        row = seeds.get(name)
        verdict, count = ("", "") if c.get("pooled") or c.get("counted") else seeds_verdict(row)
        note = ""
        if c.get("verdict") and c["verdict"] != "not tested":
            verdict, note = split_verdict(c["verdict"])
            count = c.get("readings", {}).get("default", count)
            if verdict == "not reproduced":
                verdict += f": {row.states if row is not None and int(row.evaluated) > 1 else state_of(c)}"
        if not verdict:
            verdict, count = one_test_verdict(c)
        if not note and verdict not in ("reproduced", "seed 0 only: holds"):
            note = _short(c.get("why") or c.get("numbers", ""))
        rows.append({"where": where, "claim": _cell(c["text"]), "verdict": verdict, "seeds": count,
                     "note": _cell(note)})
    return pd.DataFrame(rows, columns=["where", "claim", "verdict", "seeds", "note"])


def counts(table: pd.DataFrame) -> str:
    """'N claims: a reproduced, b not reproduced, ...' in the verdicts' order of first appearance (the states after
    "not reproduced:" are the table's, not the count's)."""
    by = table.verdict.map(lambda v: "not reproduced" if v.startswith("not reproduced") else v).value_counts(sort=False)
    return f"{len(table)} claims: " + ", ".join(f"{n} {v}" for v, n in by.items())


def first_screen(claims: dict, over_seeds: pd.DataFrame | None, seeds: int, readings: list[str]) -> list[str]:
    """The summary's lines: the paper's claims, then ours, each a table with a one-line reading guide."""
    paper, ours = claim_rows(claims, over_seeds, True), claim_rows(claims, over_seeds, False)
    lines = [f"Every claim the paper makes, tested on {seeds} training seed{'s' * (seeds != 1)} and under every reading "
             "the stages ran "
             f"({', '.join(f'`{r}`' for r in readings) or 'the default only'}). A claim is **reproduced** where it "
             "holds on every seed under every reading. \"Seeds\" counts the seeds that hold it under the default "
             "reading. The sections below hold the numbers.", "",
             "On one seed a claim **holds**, is **contradicted** (the numbers go the other way, significantly where "
             "tested), is **tied** (equal, or inside a 1 % margin) or is **not shown** (docs/statistics.md).", "",
             f"**The paper's claims** ({counts(paper)}):", "", markdown(paper), ""]
    if len(ours):
        lines += [f"**The reproduction's own claims**, beyond the paper ({counts(ours)}):", "",
                  markdown(ours.drop(columns=["note"])), ""]
    return lines
