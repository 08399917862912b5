"""The report's section on the robustness map (stage robustness): where each controller's success falls below
the level, and whether the DEN's error grows with distance from the training data (the paper's stated
limitation). Every sentence is generated from the numbers."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from ffsr.config import DISTANCES
from ffsr.report.claims import CONTRADICTED, HOLDS, NOT_SHOWN, Block, Claim, Section
from ffsr.report.inputs import not_run, stage_outputs
from ffsr.report.tables import markdown
from ffsr.study.inference import sign_flip_p

KEY, TITLE = "robustness", "The robustness map: where each controller stops succeeding"


def section(d: Path, significance: float) -> Section:
    """The section from the robustness stage's folder ``d`` (or a line saying it has not run)."""
    out = stage_outputs(d, "robustness")
    if out is None:
        return Section(KEY, TITLE, not_run("robustness", "docs/robustness.md"))
    sweep, psi, frame = out.csv("sweep.csv"), out.csv("psi_error.csv"), out.parquet("units.parquet")
    p, labels = out.provenance["robustness"], out.labels
    nominal = ", ".join(f"{k} {v}" for k, v in p["nominal"].items())
    r: list[Block] = [
        f"One-axis sweeps around the nominal cell ({nominal}), {p['episodes']} episodes of {p['duration']:g} s per "
        "cell, every controller on the same draws (common random numbers); success: mean EE error over the last "
        f"{p['success_window']:g} s below {p['success_tolerance'] * 100:g} cm. Each cell: success rate [Wilson "
        f"{p['confidence']:.0%} interval], mean RMSE (robustness/cells.csv holds RMSE and ISCI with bootstrap "
        "intervals and the failures' reasons).", ""]
    for axis in dict.fromkeys(sweep.axis):
        r += [f"**{axis}**", "", markdown(sweep_markdown(sweep, axis, labels)), ""]
    r += ["![success against each axis](robustness/sweep.png)", ""]
    if p["heatmap"]["episodes"]:
        r += [f"![success over {' x '.join(p['heatmap']['axes'])}](robustness/heatmap.png)", ""]
    r += breakdown_lines(sweep, labels, float(p["success_level"])) + [""]
    r += den_claim(frame, distance_cells(frame, p["nominal"]), psi, sweep, labels, significance)
    return Section(KEY, TITLE, r + ["", "![the DEN's Psi error against the target placement](robustness/psi_error.png)"])


def distance_cells(frame: pd.DataFrame, nominal: dict) -> dict[str, str]:
    """Target placement -> the name of its cell on the distance sweep (the other axes at the nominal cell)."""
    at = frame[(frame.spread == nominal["spread"]) & (frame.heavier == nominal["heavier"]) &
               (frame.disturbance == nominal["disturbance"])]
    return {d: at.cell[at.distance == d].iloc[0] for d in DISTANCES if (at.distance == d).any()}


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
                parts.append(f"{axis.capitalize()}: at or above {level:.0%} over the whole axis (lowest "
                             f"{_rate(worst)} at {worst.value})")
            else:
                r = below.iloc[0]
                fail = f"; {int(r.n_failed)} runs failed: {r.failure_reasons}" if r.n_failed else ""
                parts.append(f"{axis.capitalize()}: below {level:.0%} from {r.value} on ({_rate(r)}{fail})")
        lines.append(f"- {labels.get(method, method)}. " + ". ".join(parts) + ".")
    return lines


def den_claim(frame: pd.DataFrame, cells: dict[str, str], table: pd.DataFrame, sweep: pd.DataFrame,
              labels: dict, significance: float) -> list[Block]:
    """Does the DEN's error grow with distance from the training data? The nearest and the farthest placement
    of the distance sweep, paired by episode (the same starts and plants: common random numbers): an episode's
    error is the mean over the controllers that finished it at both placements, so its four runs count as one
    draw, not four; the test is the sign-flip test of the mean difference. And whether each controller's success
    follows."""
    placed = [d for d in DISTANCES if d in cells]
    if len(placed) < 2:
        return ["The distance axis has one placement: nothing to compare the DEN's error with."]
    near, far = placed[0], placed[-1]
    key = ["episode", "method"]
    a = frame[(frame.cell == cells[near]) & ~frame.failed].set_index(key).psi_error
    b = frame[(frame.cell == cells[far]) & ~frame.failed].set_index(key).psi_error
    both = a.index.intersection(b.index)
    per_episode = (b.loc[both] - a.loc[both]).groupby(level="episode").mean()
    p = sign_flip_p(per_episode.to_numpy())
    t = table[table.which == "plant J_g"].set_index("distance")
    farther = float(per_episode.mean()) > 0   # the tested direction: far minus near, paired per episode
    grows = bool(farther and p < significance)
    state = HOLDS if grows else CONTRADICTED if p < significance else NOT_SHOWN
    ratio = t.loc[far, "mean"] / t.loc[near, "mean"]
    steps = ", ".join(f"{d} {t.loc[d, 'mean']:.3g} [{t.loc[d, 'ci_low']:.3g}, {t.loc[d, 'ci_high']:.3g}]"
                      for d in placed)
    lines = [Claim("The DEN's Psi error grows with distance from the training data (the paper's stated limit)",
                   grows, f"||Psi - J_g|| / ||J_g|| along the runs: {steps}; {far} / {near} = {ratio:.2f}x, paired "
                   f"sign-flip p = {p:.2g} over {len(per_episode)} episodes ({len(both)} runs)", state=state)]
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
