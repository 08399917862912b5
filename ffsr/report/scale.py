"""The cases at the paper's scale: the reconstruction of their start and length (``ffsr.scale``, the paper_scale
stage), the check that the declared variants run there, and Tables 5-6 at both scales beside the paper's.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ffsr.report.claims import HOLDS, Claim, Skipped, state_of
from ffsr.report.tables import markdown

VARIANT = "paper_scale"
THETA_TOLERANCE = 1e-5    # [rad] the conf's start against the reconstruction's (the conf keeps 6 decimals)


def _start(entry: dict) -> tuple[list[float], float] | None:
    """The start [rad] and run length [s] a case's variant should have: the one found, or the fallback."""
    if entry.get("found"):
        return entry["theta0"], entry["duration_s"]
    fb = entry.get("fallback")
    return (fb["theta0"], fb["duration_s"]) if fb else None


def check(entry: dict, provenance: dict | None) -> str:
    """'' where the variant's provenance runs at the reconstruction's start and length, else what differs."""
    want = _start(entry)
    if provenance is None or want is None:
        return "" if want is None else "the variant did not run"
    theta, duration = np.asarray(provenance["case"]["theta0"], float), float(provenance["case"]["duration"])
    far = float(np.max(np.abs(theta - np.asarray(want[0])))) if len(theta) == len(want[0]) else np.inf
    if far <= THETA_TOLERANCE and abs(duration - want[1]) <= 1e-6:
        return ""
    return (f"it runs from a start {far:.2g} rad and {abs(duration - want[1]):.3g} s away from the reconstruction's "
            "(rerun `python -m pipelines.paper_scale` and copy its start into the variant's conf)")


def _row_text(c: int, e: dict) -> str:
    if e.get("found"):
        return (f"- Case {c}: s = {e['s']:.4f}, a start {e['distance_m']:.3f} m from the reference at rest, "
                f"{e['duration_s']:g} s ({e['steps']} periods). Our TFO-MPC's RMSE is {e['rmse']:.4g} m and its ITSE "
                f"{e['itse']:.4g} there (the paper's {e['paper_rmse']:g} and {e['paper_itse']:g}). The start lies "
                f"{e['box_excursion']:.2f} data half-ranges from the box's centre (1 = the edge of the data the DEN "
                f"and the DKN learned). Torques at the limit in its first second: {e['saturation_first_second']:.0%}.")
    fb = e.get("fallback")
    return (f"- Case {c}: no start. {_sentences(e['why'])}." + (
        f" The variant takes the factor of the case that has one (s = {fb['s']:.4f}), {fb['distance_m']:.3f} m from "
        f"p_ref(0), over the case's own {fb['duration_s']:g} s. It lies {fb['box_excursion']:.2f} data half-ranges "
        f"from the box's centre. Our TFO-MPC's outcome there: {fb['outcome']}." if fb else ""))


def both_scales(tables: dict, case: int) -> pd.DataFrame:
    """Per method: the paper's RMSE / ITSE / ISCI, ours at our start and at the paper's, and the first second's share
    of torques at the limit at the paper's."""
    ours, paper = tables[case, ""].set_index("method"), tables.get((case, VARIANT))
    paper = paper.set_index("method") if paper is not None else None
    rows = []
    for m, r in ours.iterrows():
        row = {"method": m}
        for k in ("rmse", "itse", "isci"):
            row[f"{k} paper"] = r[f"{k}_paper"]
            row[f"{k} ours"] = r[f"{k}_ours"]
            row[f"{k} ours, paper scale"] = paper.loc[m, f"{k}_ours"] if paper is not None and m in paper.index else np.nan
        row["at the limit 0-1 s, paper scale"] = (f"{paper.loc[m, 'saturation_first_second']:.0%}"
                                                  if paper is not None and m in paper.index else "-")
        rows.append(row)
    return pd.DataFrame(rows)


def one_scale_only(claims: dict, case: int) -> list[str]:
    """The claims of a case that hold at one scale and not the other (``claims``: claims_json of seed 0)."""
    out = []
    for name, c in claims.items():
        if not name.startswith(f"case{case}/"):
            continue
        other = claims.get(f"case{case}_{VARIANT}/" + name.split("/", 1)[1])
        if other and c["holds"] is not None and other["holds"] is not None and c["holds"] != other["holds"]:
            out.append(f"- Case {case}: \"{c['text']}\" is {_state(c)} at our start, {_state(other)} at the paper's.")
    return out


def section(reconstruction: dict | None, provenance: dict, tables: dict, claims: dict) -> list:
    """The section's lines. ``provenance``: case -> the paper-scale variant's provenance (seed 0), None where it did
    not run; ``tables``: (case, variant) -> case table; ``claims``: seed 0's claims."""
    if reconstruction is None:
        return ["Not run: `python -m pipelines.paper_scale` reconstructs the start and length (docs/control.md)."]
    lines: list = [
        "The paper gives neither the start of its cases nor their length. Its proposed method's RMSE and ITSE fix "
        "both once the shape of the error curve is assumed (docs/control.md, ffsr/scale.py). The rule takes our "
        f"{reconstruction['controller']}'s curve on our plant from starts along one ray in joint space, theta(s) = "
        "theta_f + s (theta0 - theta_f), s = 1 being our case. It solves ITSE = the paper's over the steps that give "
        "the paper's RMSE.", ""]
    cases = sorted(int(k[4:]) for k in reconstruction["cases"])
    for c in cases:
        entry = reconstruction["cases"][f"case{c}"]
        lines.append(_row_text(c, entry))
        stale = check(entry, provenance.get(c))
        if _start(entry) is not None:
            lines.append(Claim(f"the case {c} variant runs at the reconstruction's start and length", not stale,
                               f"conf/case/case{c}_{VARIANT}.yaml", stale) if provenance.get(c) is not None else
                         Skipped(f"the case {c} variant runs at the reconstruction's start and length",
                                 f"`python -m pipelines.control_case{c} case=case{c}_{VARIANT}` did not run"))
    for c in cases:
        if (c, "") in tables:
            lines += ["", f"Case {c} at both scales (RMSE [m], ITSE, ISCI):", "", markdown(both_scales(tables, c))]
    moved = [line for c in cases for line in one_scale_only(claims, c)]
    lines += ["", *(["Claims that hold at one scale only (seed 0; over seeds: the readings section's "
                     f"`{VARIANT}` column):", "", *moved] if moved else ["No claim of seed 0 changes with the scale."]),
              "", "![the ray](paper_scale/ray.png)"]
    return lines


def _state(claim: dict) -> str:
    """"holding" or the claim's other state (claims.json)."""
    state = state_of(claim)
    return "holding" if state == HOLDS else state


def _sentences(text: str) -> str:
    """A reason written as clauses ("a; b") as sentences ("A. B"), so each reads alone."""
    parts = [t.strip() for t in text.split("; ") if t.strip()]
    return ". ".join(t[0].upper() + t[1:] for t in parts)
