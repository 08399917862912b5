"""The capture scenario's table and sentences, generated from the numbers."""
from __future__ import annotations

import numpy as np
import pandas as pd

from ffsr.config import CaptureSettings


def recovery_table(summary: pd.DataFrame) -> pd.DataFrame:
    """Median recovery time [s] per payload mass (rows) and controller (columns); empty (NaN) where most episodes
    never recovered, so that `dvc plots` leaves a gap there."""
    t = summary.pivot(index="mass", columns="method", values="recovery_time_median").replace(np.inf, np.nan)
    t = t[list(dict.fromkeys(summary.method))].reset_index()
    t.columns.name = None
    return t


def _seconds(x: float) -> str:
    return "never" if not np.isfinite(x) else f"{x:.2f} s"


def capture_lines(summary: pd.DataFrame, labels: dict, s: CaptureSettings) -> list[str]:
    """Per mass: each controller's median recovery time with its interval, the share that recovered, the peak
    error and the base rotation; and which controller recovers first."""
    lines = [f"A payload at rest is grasped at {s.time:g} s on a {s.kind} approach; the reference then holds the grasp "
             f"point. Recovered: the EE error stays below {s.recovery_band * 100:g} cm to the end ({s.duration:g} s); "
             f"recovery time from the grasp, median over {int(summary.runs.max())} episodes [bootstrap interval].", ""]
    for mass, g in summary.groupby("mass", sort=True):
        lines.append(f"- {mass:g} kg:")
        for r in g.itertuples():
            fail = f"; {r.n_failed} failed: {r.failure_reasons}" if r.n_failed else ""
            rec = (f"stays inside the band (recovery 0 s) in most episodes" if r.recovery_time_median == 0 else
                   f"recovers in {_seconds(r.recovery_time_median)} "
                   f"[{_seconds(r.recovery_time_ci_low)}, {_seconds(r.recovery_time_ci_high)}]")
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
