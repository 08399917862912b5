"""The report's section on the satellite-capture scenario (stage capture): the recovery table and its sentences,
generated from the numbers."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd

from ffsr.report.claims import Section
from ffsr.report.inputs import not_run, stage_outputs
from ffsr.report.tables import markdown

KEY, TITLE = "capture", "Satellite capture: a payload grasped mid-task"


def section(d: Path) -> Section:
    """The section from the capture stage's folder ``d`` (or a line saying it has not run)."""
    out = stage_outputs(d, "capture")
    if out is None:
        return Section(KEY, TITLE, not_run("capture", "docs/robustness.md"))
    summary, labels = out.csv("summary.csv"), out.labels
    t = out.csv("recovery.csv").rename(columns=labels)
    t = t.map(lambda v: v if isinstance(v, str) else ("never" if pd.isna(v) else f"{v:.3g}"))
    return Section(KEY, TITLE, [
        "Median recovery time to the band [s] per payload mass (rows, kg) and controller; "
        "\"never\": most episodes never recovered (capture/summary.csv has every interval).", "", markdown(t), ""]
        + capture_lines(summary, labels, SimpleNamespace(**out.provenance["capture"]))
        + ["", "![recovery](capture/recovery.png) ![error](capture/error.png)"])


def _seconds(x: float) -> str:
    return "never" if not np.isfinite(x) else f"{x:.2f} s"


def recovery_text(median: float, low: float, high: float) -> str:
    """What a controller's median recovery time says, in words (a median of never: most runs did not recover)."""
    if median == 0:
        return "stays inside the band (recovery 0 s) in most episodes"
    if not np.isfinite(median):
        return "does not recover in most episodes"
    return f"recovers in {_seconds(median)} [{_seconds(low)}, {_seconds(high)}]"


def capture_lines(summary: pd.DataFrame, labels: dict, s) -> list[str]:
    """Per mass: each controller's median recovery time with its interval, the share that recovered, the peak
    error and the base rotation; and which controller recovers first. ``s``: the capture settings node."""
    lines = [f"A payload at rest is grasped at {s.time:g} s on a {s.kind} approach; the reference then holds the grasp "
             f"point. Recovered: the EE error stays below {s.recovery_band * 100:g} cm to the end ({s.duration:g} s); "
             f"recovery time from the grasp, median over {int(summary.runs.max())} episodes [bootstrap interval].", ""]
    for mass, g in summary.groupby("mass", sort=True):
        lines.append(f"- {mass:g} kg:")
        for r in g.itertuples():
            fail = f"; {r.n_failed} failed: {r.failure_reasons}" if r.n_failed else ""
            rec = recovery_text(r.recovery_time_median, r.recovery_time_ci_low, r.recovery_time_ci_high)
            lines.append(f"  - {labels.get(r.method, r.method)}: {rec}, "
                         f"{r.recovered_rate:.0%} [{r.recovered_ci_low:.0%}, {r.recovered_ci_high:.0%}] recovered; "
                         f"peak error {r.peak_error_mean * 100:.2g} cm, RMSE after {r.rmse_after_mean * 100:.2g} cm, "
                         f"ISCI after {r.isci_after_mean:.3g}, base rotation {np.degrees(r.base_rotation_mean):.2g} deg; "
                         f"the EE moved at {r.ee_speed_at_grasp_mean * 100:.2g} cm/s when it grasped{fail}.")
        best = g.recovery_time_median.min()
        first = [labels.get(m, m) for m in g.method[g.recovery_time_median == best]]
        if best == 0:
            lines.append(f"  - Never leaving the band: {', '.join(first)}.")
        elif np.isfinite(best):
            lines.append(f"  - First to recover: {', '.join(first)}.")
        else:
            lines.append("  - No controller recovers in most episodes.")
    return lines
