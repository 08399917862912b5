"""The report's section on online self-learning (stage adaptation): what adapting the models buys and costs, the
paired comparisons of the adaptive arm against the fixed one in sentences and claims, from the numbers."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd

from ffsr.report.claims import CONTRADICTED, HOLDS, NOT_SHOWN, Block, Claim, Section
from ffsr.report.inputs import not_run, stage_outputs
from ffsr.report.numbers import signed_percent
from ffsr.study.inference import holm

KEY, TITLE = "adaptation", "Online self-learning: what adapting the models buys (the paper's future work)"


def section(d: Path, significance: float) -> Section:
    """The section from the adaptation stage's folder ``d`` (or a line saying it has not run)."""
    out = stage_outputs(d, "adaptation")
    if out is None:
        return Section(KEY, TITLE, not_run("adaptation", "docs/adaptation.md"))
    prov, table, frame = out.provenance, out.csv("paired.csv"), out.parquet("units.parquet")
    p, cells = SimpleNamespace(**prov["adaptation"]), prov.get("cells", {})
    nominal = next((name for name, label in cells.items() if label == "the nominal plant"), None)
    masses = [float(m) for m in prov["capture"]["masses"]] if p.capture_episodes else []
    intro = [f"Recursive least squares on the lifted model's [A B] and on a correction of the DEN's Psi "
             f"(controller.adapt={p.adaptive}), against the fixed models, on the same draws: "
             f"{p.capture_episodes} capture episodes per payload mass and {p.map_episodes} per map cell "
             "(adaptation/paired.csv holds every metric with its interval).", ""]
    body = sentences(table, frame, out.labels, p, float(prov["capture"]["recovery_band"]), float(prov["controller"]["kp"]),
                     masses, cells, nominal, significance)
    return Section(KEY, TITLE, intro + body + ["", "![fixed against adaptive](adaptation/adaptation.png)"])


def _pct(x: float) -> str:
    return signed_percent(x)


def _ci(r) -> str:
    return f"[{signed_percent(r.change_ci_low)}, {signed_percent(r.change_ci_high)}]"


def _get(table: pd.DataFrame, scenario: str, condition, method: str, metric: str):
    t = table[(table.scenario == scenario) & (table.condition.astype(str) == str(condition)) &
              (table.method == method) & (table.metric == metric)]
    return None if t.empty else t.iloc[0]


def kinematic_floor(frame: pd.DataFrame, band: float, kp: float) -> float:
    """Mean over the fixed runs of ln(peak / band) / k_p: how long the reference layer's own convergence
    (eq. 22, e decaying as exp(-k_p t) with the joints tracking perfectly) takes from the peak to the band."""
    g = frame[(frame.arm == "fixed") & ~frame.failed]
    ratio = np.maximum(g.peak_error.to_numpy(float) / band, 1.0)
    return float(np.mean(np.log(ratio)) / kp)


def sentences(table: pd.DataFrame, frame: pd.DataFrame, labels: dict, s, band: float, kp: float,
              masses: list[float], cells: dict[str, str], nominal_cell: str | None, significance: float) -> list[Block]:
    """``s``: the adaptation settings node; ``cells``: map cell name -> what to call it."""
    lines = [f"Each controller fixed (the trained models) and adaptive (controller.adapt={s.adaptive}) on the same "
             "draws; change = adaptive / fixed - 1 of the means, with a paired bootstrap interval and the sign-flip "
             "p of a zero mean difference (one training run: seed 0's models). A run that never recovers counts the time left after the grasp.", ""]
    heaviest = max(masses) if masses else None
    for method in s.methods:
        name = labels.get(method, method)
        for mass in masses:
            r, e = _get(table, "capture", mass, method, "recovery_time"), _get(table, "capture", mass, method, "rmse_after")
            if r is None:
                continue
            if r.fixed_mean == 0 and r.adaptive_mean == 0:
                rec = f"the error never left the {band * 100:g} cm band in either arm ({r.pairs} pairs)"
            else:
                rec = (f"recovery to {band * 100:g} cm {r.fixed_mean:.2f} s fixed, {r.adaptive_mean:.2f} s adaptive "
                       f"({_pct(r.change)} {_ci(r)}, p = {r.p:.2g}, {r.pairs} pairs; never recovered "
                       f"{int(r.never_fixed)} / {int(r.never_adaptive)})")
            lines.append(f"- {name}, capture of {mass:g} kg: {rec}; RMSE after the grasp "
                         f"{e.fixed_mean * 1e3:.2f} -> {e.adaptive_mean * 1e3:.2f} mm ({_pct(e.change)} {_ci(e)}).")
        for cell, cell_name in cells.items():
            r = _get(table, "map", cell, method, "rmse")
            if r is not None:
                lines.append(f"- {name}, {cell_name}: RMSE {r.fixed_mean * 1e3:.2f} -> {r.adaptive_mean * 1e3:.2f} mm "
                             f"({_pct(r.change)} {_ci(r)}, p = {r.p:.2g}); success {r.success_fixed:.0%} -> "
                             f"{r.success_adaptive:.0%}.")
        where = ("capture", heaviest) if masses else ("map", next(iter(cells), None))
        c = _get(table, *where, method, "step_ms_mean")
        p99 = _get(table, *where, method, "step_ms_p99")
        if c is not None:
            lines.append(f"- {name}'s step in the loop: {c.fixed_mean * 1e3:.0f} us fixed, {c.adaptive_mean * 1e3:.0f} us "
                         f"adaptive (mean; p99 {p99.fixed_mean * 1e3:.0f} -> {p99.adaptive_mean * 1e3:.0f} us): "
                         f"{c.adaptive_mean / c.fixed_mean:.2f}x.")
    lines.append("")
    lines += claims(table, frame, labels, s, band, kp, heaviest, nominal_cell, significance)
    return lines


def claims(table: pd.DataFrame, frame: pd.DataFrame, labels: dict, s, band: float, kp: float, heaviest,
           nominal_cell: str | None, significance: float) -> list[Claim]:
    """The section's claims; the speed-up and the within-tolerance claims are tested against their margins (a
    one-sided test of "at least the target faster", two one-sided tests of "within +- the tolerance") and Holm-adjusted
    together, the family this section's tests make."""
    method = s.methods[0]
    name = labels.get(method, method)
    r = _get(table, "capture", heaviest, method, "recovery_time") if heaviest is not None else None
    nominal = [(m, _get(table, "map", nominal_cell, m, "rmse")) for m in s.methods] if nominal_cell is not None else []
    nominal = [(m, n) for m, n in nominal if n is not None]
    family = ([float(r.p_speedup)] if r is not None else []) + [float(n.p_within) for _, n in nominal]
    adjusted = list(holm(family))
    out = []
    if r is not None:
        speedup, p_adj = -r.change, adjusted.pop(0)
        holds = bool(speedup >= s.speedup_target and p_adj < significance and r.pairs >= 30)
        why = ""
        if not holds:
            g = frame[(frame.scenario == "capture") & (frame.mass == heaviest) & (frame.method == method)]
            floor = kinematic_floor(g, band, kp)
            rest = r.fixed_mean - floor
            cut = r.fixed_mean - r.adaptive_mean
            what = (f"adaptation removed {cut:.2f} s ({cut / rest:.0%})" if cut >= 0 else
                    f"adaptation added {-cut:.2f} s") if rest > 0 else ""
            why = (f"{floor:.2f} s of the fixed {r.fixed_mean:.2f} s is the reference layer's own convergence "
                   f"(ln(peak / band) / k_p at k_p = {kp:g} 1/s, the joints assumed to track perfectly). No model can "
                   f"shorten it. Of the remaining {rest:.2f} s {what}" if rest > 0 else
                   f"the fixed recovery {r.fixed_mean:.2f} s is already at the reference layer's floor {floor:.2f} s")
        out.append(Claim(f"With the {heaviest:g} kg payload adaptive {name} recovers to {band * 100:g} cm at least "
                         f"{s.speedup_target:.0%} faster than the fixed one (one-sided test against "
                         f"{s.speedup_target:.0%}, Holm p < {significance:g}, >= 30 pairs)", holds,
                         f"speed-up {signed_percent(speedup, False)} [{signed_percent(-r.change_ci_high, False)}, "
                         f"{signed_percent(-r.change_ci_low, False)}], p = "
                         f"{r.p_speedup:.2g} against the target (Holm {p_adj:.2g}), p = {r.p:.2g} against no change, "
                         f"{r.pairs} pairs", why,
                         # contradicted: the speed-up's whole interval lies below the target
                         HOLDS if holds else CONTRADICTED if -r.change_ci_low < s.speedup_target else NOT_SHOWN))
    for m, n in nominal:
        p_adj = adjusted.pop(0)
        within = bool(p_adj < significance)
        outside = n.change_ci_low > s.nominal_tolerance or n.change_ci_high < -s.nominal_tolerance
        out.append(Claim(f"On the nominal plant adaptive {labels.get(m, m)}'s RMSE is within "
                         f"{s.nominal_tolerance:.0%} of the fixed one's (two one-sided tests)", within,
                         f"{_pct(n.change)} {_ci(n)}, TOST p = {n.p_within:.2g} (Holm {p_adj:.2g}), {n.pairs} pairs",
                         "" if within else f"the interval is not inside +-{s.nominal_tolerance:.0%}"
                         if abs(n.change) <= s.nominal_tolerance else "the change itself is outside the tolerance",
                         HOLDS if within else CONTRADICTED if outside else NOT_SHOWN))
    for m in s.methods:
        c = _get(table, "capture", heaviest, m, "step_ms_mean") if heaviest is not None else None
        if c is not None:
            out.append(Claim(f"Adaptive {labels.get(m, m)}'s step stays within 2x of the fixed one's",
                             bool(c.adaptive_mean <= 2 * c.fixed_mean),
                             f"{c.fixed_mean * 1e3:.0f} -> {c.adaptive_mean * 1e3:.0f} us mean in the loop"))
    return out
