"""What online self-learning buys and costs (stage adaptation): paired comparisons of the adaptive arm
against the fixed one and the sentences, generated from the numbers."""
from __future__ import annotations

import numpy as np
import pandas as pd

from ffsr.mc.stats import paired_wilcoxon
from ffsr.report.claims import Claim

SIGNIFICANCE = 0.01          # the p < 0.01 for the capture speed-up
CAPTURE_METRICS = ("recovery_time", "rmse_after", "peak_error", "step_ms_mean", "step_ms_p99")
MAP_METRICS = ("rmse", "isci", "final_error", "step_ms_mean", "step_ms_p99")


def _pairs(frame: pd.DataFrame, key: list[str], metric: str) -> tuple[np.ndarray, np.ndarray]:
    """(fixed, adaptive) values of ``metric`` paired on ``key`` (runs that failed in either arm left out)."""
    ok = frame[~frame.failed]
    wide = ok.pivot_table(index=key, columns="arm", values=metric, aggfunc="first")
    wide = wide.dropna(subset=[c for c in ("fixed", "adaptive") if c in wide])
    if not {"fixed", "adaptive"} <= set(wide):
        return np.array([]), np.array([])
    return wide.fixed.to_numpy(float), wide.adaptive.to_numpy(float)


def paired_change(fixed: np.ndarray, adaptive: np.ndarray, confidence: float, resamples: int,
                  seed: int) -> tuple[float, float, float]:
    """mean(adaptive) / mean(fixed) - 1 with a paired percentile-bootstrap interval (pairs resampled)."""
    if len(fixed) == 0 or fixed.mean() == 0:
        return (np.nan, np.nan, np.nan)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(fixed), (resamples, len(fixed)))
    with np.errstate(divide="ignore", invalid="ignore"):
        boot = adaptive[idx].mean(1) / fixed[idx].mean(1) - 1.0
    lo, hi = np.nanpercentile(boot, [50 * (1 - confidence), 50 * (1 + confidence)])
    return float(adaptive.mean() / fixed.mean() - 1.0), float(lo), float(hi)


def censored(frame: pd.DataFrame, horizon: float) -> pd.DataFrame:
    """Recovery times with "never" (inf) set to the time left after the grasp (a lower bound of the truth)."""
    out = frame.copy()
    if "recovery_time" in out:
        out["recovery_time"] = np.minimum(out.recovery_time, horizon)
    return out


def paired_table(frame: pd.DataFrame, confidence: float, resamples: int, seed: int, recovery_horizon: float) -> pd.DataFrame:
    """Per scenario, condition (payload mass or map cell), controller and metric: the fixed and adaptive
    means, the relative change with its paired bootstrap interval, the Wilcoxon p, the pairs, and for the
    capture how many runs never recovered in each arm."""
    rows = []
    parts = (("capture", "mass", ["mass", "episode"], CAPTURE_METRICS), ("map", "cell", ["cell", "episode"], MAP_METRICS))
    for scenario, cond, key, metrics in parts:
        g_s = frame[frame.scenario == scenario]
        if g_s.empty:
            continue
        g_s = censored(g_s, recovery_horizon) if scenario == "capture" else g_s
        for (c, method), g in g_s.groupby([cond, "method"], sort=False):
            for metric in metrics:
                f, a = _pairs(g, key, metric)
                change, lo, hi = paired_change(f, a, confidence, resamples, seed)
                row = {"scenario": scenario, "condition": c, "method": method, "metric": metric, "pairs": len(f),
                       "fixed_mean": float(f.mean()) if len(f) else np.nan,
                       "adaptive_mean": float(a.mean()) if len(a) else np.nan,
                       "fixed_median": float(np.median(f)) if len(f) else np.nan,
                       "adaptive_median": float(np.median(a)) if len(a) else np.nan,
                       "change": change, "change_ci_low": lo, "change_ci_high": hi, "p": paired_wilcoxon(a, f)}
                if metric == "recovery_time":
                    raw = frame[(frame.scenario == scenario) & (frame[cond] == c) & (frame.method == method)]
                    for arm in ("fixed", "adaptive"):
                        row[f"never_{arm}"] = int(np.isinf(raw[raw.arm == arm].recovery_time).sum())
                if scenario == "map":
                    for arm in ("fixed", "adaptive"):
                        row[f"success_{arm}"] = float(g[g.arm == arm].success.mean())
                rows.append(row)
    return pd.DataFrame(rows)


def _pct(x: float) -> str:
    return f"{x * 100:+.0f} %"


def _ci(r) -> str:
    return f"[{r.change_ci_low * 100:+.0f} %, {r.change_ci_high * 100:+.0f} %]"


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
              masses: list[float], cells: dict[str, str], nominal_cell: str | None) -> list[str]:
    """``cells``: map cell name -> what to call it."""
    lines = [f"Each controller fixed (the trained models) and adaptive (controller.adapt={s.adaptive}) on the same "
             "draws; change = adaptive / fixed - 1 of the means, with a paired bootstrap interval and the paired "
             "Wilcoxon p. A run that never recovers counts the time left after the grasp.", ""]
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
    lines += claims(table, frame, labels, s, band, kp, heaviest, nominal_cell)
    return lines


def claims(table: pd.DataFrame, frame: pd.DataFrame, labels: dict, s, band: float, kp: float, heaviest,
           nominal_cell: str | None) -> list[str]:
    out = []
    method = s.methods[0]
    name = labels.get(method, method)
    r = _get(table, "capture", heaviest, method, "recovery_time") if heaviest is not None else None
    if r is not None:
        speedup = -r.change
        holds = bool(speedup >= s.speedup_target and r.p < SIGNIFICANCE and r.pairs >= 30)
        why = ""
        if not holds:
            g = frame[(frame.scenario == "capture") & (frame.mass == heaviest) & (frame.method == method)]
            floor = kinematic_floor(g, band, kp)
            rest = r.fixed_mean - floor
            cut = r.fixed_mean - r.adaptive_mean
            what = (f"adaptation removed {cut:.2f} s ({cut / rest:.0%})" if cut >= 0 else
                    f"adaptation added {-cut:.2f} s") if rest > 0 else ""
            why = (f"{floor:.2f} s of the fixed {r.fixed_mean:.2f} s is the reference layer's own convergence "
                   f"(ln(peak / band) / k_p at k_p = {kp:g} 1/s, the joints assumed to track perfectly), which no "
                   f"model can shorten; of the remaining {rest:.2f} s {what}" if rest > 0 else
                   f"the fixed recovery {r.fixed_mean:.2f} s is already at the reference layer's floor {floor:.2f} s")
        out.append(Claim(f"With the {heaviest:g} kg payload adaptive {name} recovers to {band * 100:g} cm at least "
                         f"{s.speedup_target:.0%} faster than the fixed one (p < {SIGNIFICANCE:g}, >= 30 pairs)", holds,
                         f"speed-up {speedup:+.0%} [{-r.change_ci_high:+.0%}, {-r.change_ci_low:+.0%}], p = {r.p:.2g}, "
                         f"{r.pairs} pairs", why).line())
    if nominal_cell is not None:
        for m in s.methods:
            n = _get(table, "map", nominal_cell, m, "rmse")
            if n is None:
                continue
            within = bool(abs(n.change) <= s.nominal_tolerance)
            out.append(Claim(f"On the nominal plant adaptive {labels.get(m, m)}'s RMSE is within "
                             f"{s.nominal_tolerance:.0%} of the fixed one's", within,
                             f"{_pct(n.change)} {_ci(n)}, p = {n.p:.2g}, {n.pairs} pairs").line())
    for m in s.methods:
        c = _get(table, "capture", heaviest, m, "step_ms_mean") if heaviest is not None else None
        if c is not None:
            out.append(Claim(f"Adaptive {labels.get(m, m)}'s step stays within 2x of the fixed one's", bool(c.adaptive_mean <= 2 * c.fixed_mean),
                             f"{c.fixed_mean * 1e3:.0f} -> {c.adaptive_mean * 1e3:.0f} us mean in the loop").line())
    return out
