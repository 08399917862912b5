"""The robustness map's tables and sentences: where each controller's success falls below the level, and
whether the DEN's error grows with distance from the training data (the paper's stated limitation). Every
sentence is generated from the numbers."""
from __future__ import annotations

import numpy as np
import pandas as pd

from ffsr.config import DISTANCES
from ffsr.mc.stats import bootstrap_mean, paired_wilcoxon
from ffsr.report.claims import Claim
from ffsr.report.closed_loop import SIGNIFICANCE


def sweep_table(cells: pd.DataFrame, sweep: list[tuple[str, str, object]]) -> pd.DataFrame:
    """The cell summary of every (axis, value) of the one-axis sweeps: ``sweep`` is (axis, cell name, value)."""
    parts = []
    for axis, name, value in sweep:
        part = cells[cells.cell == name].copy()
        part.insert(0, "value", value)
        part.insert(0, "axis", axis)
        parts.append(part)
    return pd.concat(parts, ignore_index=True)


def wide(sweep: pd.DataFrame, axis: str, column: str = "success_rate") -> pd.DataFrame:
    """One axis of the sweep as value x controller (for `dvc plots`)."""
    part = sweep[sweep.axis == axis]
    t = part.pivot(index="value", columns="method", values=column).reindex(list(dict.fromkeys(part.value)))
    t = t[list(dict.fromkeys(part.method))].reset_index()
    t.columns.name = None
    return t


def _rate(r) -> str:
    return f"{r.success_rate:.0%} [{r.success_ci_low:.0%}, {r.success_ci_high:.0%}]"


def breakdown_lines(sweep: pd.DataFrame, labels: dict, level: float) -> list[str]:
    """Per controller and axis: the first value at which the success rate falls below ``level``, or that it
    never does; with the failures' reasons where a run failed."""
    lines = []
    for method in dict.fromkeys(sweep.method):
        parts = []
        for axis in dict.fromkeys(sweep.axis):
            g = sweep[(sweep.axis == axis) & (sweep.method == method)]
            below = g[g.success_rate < level]
            if below.empty:
                worst = g.loc[g.success_rate.idxmin()]
                parts.append(f"{axis}: at or above {level:.0%} over the whole axis (lowest {_rate(worst)} at "
                             f"{worst.value})")
            else:
                r = below.iloc[0]
                fail = f"; {int(r.n_failed)} runs failed: {r.failure_reasons}" if r.n_failed else ""
                parts.append(f"{axis}: below {level:.0%} from {r.value} on ({_rate(r)}{fail})")
        lines.append(f"- {labels.get(method, method)}: " + "; ".join(parts) + ".")
    return lines


def psi_table(frame: pd.DataFrame, cells: list[tuple[str, str]], confidence: float, resamples: int,
              seed: int) -> pd.DataFrame:
    """The DEN's Psi error per target placement (the distance sweep's cells, every controller's runs pooled),
    against the plant's J_g and the nominal robot's, with bootstrap intervals."""
    rows = []
    for distance, name in cells:
        g = frame[(frame.cell == name) & ~frame.failed]
        for which, col in (("plant J_g", "psi_error"), ("nominal J_g", "psi_error_nominal")):
            x = g[col].to_numpy(float)
            mean, lo, hi = bootstrap_mean(x[np.isfinite(x)], confidence, resamples, seed)
            rows.append({"distance": distance, "which": which, "mean": mean, "ci_low": lo, "ci_high": hi,
                         "target_offset_mean": float(g.target_offset.mean()), "runs": int(len(g))})
    return pd.DataFrame(rows)


def den_claim(frame: pd.DataFrame, cells: dict[str, str], table: pd.DataFrame, sweep: pd.DataFrame,
              labels: dict) -> list[str]:
    """Does the DEN's error grow with distance from the training data? The nearest and the farthest placement
    of the distance sweep, paired by (episode, controller) (the same starts and plants: common random
    numbers), and whether each controller's success follows."""
    placed = [d for d in DISTANCES if d in cells]
    if len(placed) < 2:
        return ["The distance axis has one placement: nothing to compare the DEN's error with."]
    near, far = placed[0], placed[-1]
    key = ["episode", "method"]
    a = frame[(frame.cell == cells[near]) & ~frame.failed].set_index(key).psi_error
    b = frame[(frame.cell == cells[far]) & ~frame.failed].set_index(key).psi_error
    both = a.index.intersection(b.index)
    p = paired_wilcoxon(b.loc[both].to_numpy(), a.loc[both].to_numpy())
    t = table[table.which == "plant J_g"].set_index("distance")
    grows = bool(t.loc[far, "mean"] > t.loc[near, "mean"] and p < SIGNIFICANCE)
    ratio = t.loc[far, "mean"] / t.loc[near, "mean"]
    steps = ", ".join(f"{d} {t.loc[d, 'mean']:.3g} [{t.loc[d, 'ci_low']:.3g}, {t.loc[d, 'ci_high']:.3g}] "
                      f"(offset {t.loc[d, 'target_offset_mean']:.2f} of the half-range)" for d in placed)
    lines = [Claim("The DEN's Psi error grows with distance from the training data (the paper's stated limit)",
                   grows, f"||Psi - J_g|| / ||J_g|| along the runs: {steps}; {far} / {near} = {ratio:.2f}x, paired "
                   f"Wilcoxon p = {p:.2g} over {len(both)} runs").line()]
    dist = sweep[sweep.axis == "distance"]
    for method in dict.fromkeys(dist.method):
        g = dist[dist.method == method].set_index("value")
        lines.append(f"  - {labels.get(method, method)}: success " +
                     ", ".join(f"{d} {_rate(g.loc[d])}" for d in placed if d in g.index) + ".")
    return lines


def sweep_markdown(sweep: pd.DataFrame, axis: str, labels: dict) -> pd.DataFrame:
    """One axis of the sweep for the report: per value, each controller's success rate [Wilson interval] and
    mean RMSE [m]."""
    part = sweep[sweep.axis == axis]
    rows = []
    for value, g in part.groupby("value", sort=False):
        row = {axis: value}
        for r in g.itertuples():
            row[labels.get(r.method, r.method)] = f"{_rate(r)}, {r.rmse_mean:.3g} m"
        rows.append(row)
    return pd.DataFrame(rows)
