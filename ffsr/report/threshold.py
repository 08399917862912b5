"""Success read against its threshold: a Monte Carlo episode succeeds when its mean EE error over the final window
is at or below ``mc.success_tolerance`` (``ffsr.metrics.reached``), a line the paper never draws. A controller that
settles at an offset near the line (DK-MPC: no integral action) has a rate the line decides, so every controller's
success is shown against the threshold, per training seed, as a curve and a table, and the thresholds of
``tables.success_readings`` are readings of the verdict rule (``ffsr.report.readings``): a claim whose verdict
changes with the line says so.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ffsr.metrics import reached
from ffsr.report.tables import markdown

CURVE_CM = np.round(np.arange(0.25, 3.0001, 0.25), 2)   # [cm] the curve's thresholds
TABLE_CM = (0.5, 0.75, 1.0, 1.5, 2.0)                    # [cm] the table's columns
TURNS = 0.25   # a success rate that moves by more than this between 0.5 and 2 cm is decided by the line


def with_tolerance(episodes: pd.DataFrame, tolerance: float) -> pd.DataFrame:
    """``episodes`` with ``success`` recomputed at ``tolerance`` [m] (a failed run never succeeds)."""
    return episodes.assign(success=~episodes.failed.astype(bool) & reached(episodes.final_error, tolerance))


def curve(episodes: dict[int, pd.DataFrame], variants: list[str], thresholds_cm=CURVE_CM) -> pd.DataFrame:
    """Per seed, variant and threshold [cm]: the success rate over the seed's episodes of that variant, and the
    median final error [cm] beside it."""
    rows = []
    for k, frame in sorted(episodes.items()):
        for v in variants:
            g = frame[frame.variant == v]
            if g.empty:
                continue
            ok = ~g.failed.astype(bool).to_numpy()
            final = g.final_error.to_numpy()
            for t in thresholds_cm:
                rows.append({"train_seed": k, "variant": v, "threshold_cm": float(t),
                             "success": float(np.mean(ok & reached(final, t / 100.0))),
                             "median_final_error_cm": float(np.nanmedian(np.where(ok, final, np.nan)) * 100.0)})
    return pd.DataFrame(rows)


def table(c: pd.DataFrame, labels: dict[str, str], thresholds_cm=TABLE_CM) -> pd.DataFrame:
    """Per variant: the success at each threshold over seeds (mean, and the seeds' range), the median final error."""
    rows = []
    for v, g in c.groupby("variant", sort=False):
        row = {"controller": labels.get(v, v)}
        for t in thresholds_cm:
            s = g[np.isclose(g.threshold_cm, t)].success
            row[f"{t:g} cm"] = f"{s.mean():.0%} ({s.min():.0%}-{s.max():.0%})" if len(s) else "-"
        f = g.groupby("train_seed").median_final_error_cm.first()
        row["median final error [cm]"] = f"{f.median():.2g} ({f.min():.2g}-{f.max():.2g})"
        rows.append(row)
    return pd.DataFrame(rows)


def decided_by_the_line(c: pd.DataFrame, low_cm: float = 0.5, high_cm: float = 2.0) -> dict[str, tuple[float, float]]:
    """The variants whose mean success over seeds moves by more than TURNS between ``low_cm`` and ``high_cm``."""
    out = {}
    for v, g in c.groupby("variant", sort=False):
        lo = g[np.isclose(g.threshold_cm, low_cm)].success.mean()
        hi = g[np.isclose(g.threshold_cm, high_cm)].success.mean()
        if hi - lo > TURNS:
            out[v] = (float(lo), float(hi))
    return out


def turning_claims(by_reading: pd.DataFrame, names: list[str]) -> list[str]:
    """The claims (``claims_over_readings`` rows) held on another number of seeds at a threshold of ``names`` than at
    the study's, each with its counts."""
    out = []
    for r in by_reading.to_dict("records") if not by_reading.empty else []:
        moved = [f"{n}: {r[n]}" for n in names if n in r and r[n] != "-" and r[n] != r["default"]]
        if moved:
            out.append(f"- {r['text']}: {r['default']} seeds at the study's threshold; {'; '.join(moved)}.")
    return out


def lines(c: pd.DataFrame, labels: dict[str, str], tolerance: float, seeds: int, by_reading: pd.DataFrame,
          names: list[str]) -> list[str]:
    """The section's text: the table, which rates the line decides, the claims whose verdict it moves (``by_reading``:
    the claims over readings, ``names`` its threshold readings), the figure."""
    if c.empty:
        return ["No Monte Carlo episodes: no success to read against its threshold."]
    decided, moved = decided_by_the_line(c), turning_claims(by_reading, names)
    said = (" ".join(f"{labels.get(v, v)} succeeds in {lo:.0%} of the episodes at 0.5 cm and {hi:.0%} at 2 cm: its "
                     "rate says where its final offset lies against the line, not whether it tracks."
                     for v, (lo, hi) in decided.items())
            if decided else f"No controller's success moves by more than {TURNS:.0%} between 0.5 and 2 cm.")
    return [f"Success (the mean EE error over the final window at or below the threshold) of every controller against "
            f"the threshold, over {seeds} training seed{'s' if seeds != 1 else ''}. Each cell is the mean over seeds, "
            f"the seeds' range in brackets. The study's own threshold is {tolerance * 100:g} cm. tables/success_vs_threshold.csv has every seed "
            "and threshold.", "", markdown(table(c, labels)), "", said, "",
            *(["The claims held on another number of seeds where the line is drawn elsewhere:", "", *moved] if moved
              else ["No claim's count of seeds moves with the threshold"
                    + (f" ({', '.join(names)})." if names else " (no other threshold was read).")]),
            "", "![success against threshold](tables/success_vs_threshold.png)"]
