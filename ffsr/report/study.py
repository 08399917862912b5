"""The studies beyond the paper's tables: the split study (docs/split_study.csv) and the stage times."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ffsr.report.closed_loop import NEGLIGIBLE


def split_report(study: pd.DataFrame | None) -> list[str]:
    """The split study (docs/split_study.csv, from `python -m pipelines.split_study`) and its conclusion."""
    if study is None or study.empty:
        return ["The split study has not been collected (docs/split_study.csv is missing; see docs/learning.md)."]
    lines = ["| experiment | split | trajectories | model | test RMSE | train RMSE |", "|---|---|---|---|---|---|"]
    lines += [f"| {r.experiment} | {r.split} | {r.trajectories} | {r.model} | {r.test_rmse:.4g} | {r.train_rmse:.4g} |"
              for r in study.itertuples()]
    get = lambda exp, model: study[(study.experiment == exp) & (study.model == model)].test_rmse  # noqa: E731
    out = ["", ""]
    effects = {}
    for model in ("den_l3", "dkn_d30"):
        base = get("traj-1x", model)
        if base.empty:
            continue
        b = float(base.iloc[0])
        parts = []
        for exp, label in (("window-1x", "window split"), ("traj-2x", "2x trajectories"), ("traj-5x", "5x trajectories")):
            x = get(exp, model)
            if not x.empty:
                effects[(model, exp)] = float(x.iloc[0]) / b
                parts.append(f"{label} {float(x.iloc[0]) / b:.2f}x")
        out.append(f"- {model}: test RMSE against the trajectory split with 1x data ({b:.3g}): {', '.join(parts)}.")
    for model, what in (("den_l3", "DEN"), ("dkn_d30", "DKN")):
        w, five = effects.get((model, "window-1x")), effects.get((model, "traj-5x"))
        if w is None or five is None:
            continue
        if max(abs(np.log(w)), abs(np.log(five))) < np.log(1 + NEGLIGIBLE):
            verdict = (f"neither: the window split ({w:.2f}x) and 5x the data ({five:.2f}x) leave its test error "
                       f"within {NEGLIGIBLE:.0%}, so its gap to the paper is the model class, not the data or the split")
        elif w < five:
            verdict = (f"the split: a window split lowers its test error ({w:.2f}x) more than 5x the data does "
                       f"({five:.2f}x), so how the test set is drawn explains the gap")
        else:
            verdict = (f"the amount of data: 5x the trajectories lowers its test error ({five:.2f}x) more than a "
                       f"window split does ({w:.2f}x), so the trajectory-wise split alone does not explain the gap")
        out.append(f"- Conclusion for the {what}: the numbers support {verdict}.")
    dkn_w = study[(study.experiment == "window-1x") & study.model.str.startswith("dkn_d")]
    if len(dkn_w) >= 3:
        e = dict(zip(dkn_w.model, dkn_w.test_rmse))
        out.append("- DKN against d under the window split: " + ", ".join(f"{k} {v:.3g}" for k, v in sorted(
            e.items(), key=lambda kv: int(kv[0][5:]))) + ".")
    return lines + out


def machine_text(machine: dict) -> str:
    """One machine of ``ffsr.kernels.machine`` in words."""
    return (f"{machine.get('cpu', '?')} ({machine.get('simd', '?')}, {machine.get('cores', '?')} cores, kernels "
            f"{machine.get('kernels', '?')})")


def timings_report(timings_dir: Path) -> list[str]:
    """The wall time of every stage run recorded in out_dir/timings/ (written by each stage), in the order
    the runs finished, and the machines they ran on."""
    files = sorted(Path(timings_dir).glob("*.json")) if Path(timings_dir).is_dir() else []
    records = []
    for f in files:
        try:
            records.append(json.loads(f.read_text()))
        except ValueError:
            continue
    return timings_lines(records)


def timings_lines(records: list[dict]) -> list[str]:
    """The table of :func:`timings_report` from the timing records themselves (out_dir/timings/<name>.json's)."""
    runs, machines = [], []
    for rec in records:
        try:
            runs.append((float(rec.get("finished_unix", 0.0)), rec["stage"], float(rec["wall_time_s"])))
        except (ValueError, KeyError):
            continue
        text = machine_text(rec["machine"]) if isinstance(rec.get("machine"), dict) else "a machine not recorded"
        if text not in machines:
            machines.append(text)
    if not runs:
        return ["No stage times recorded in this workspace (stages restored from the DVC cache are not timed)."]
    rows = [(name, s) for _, name, s in sorted(runs)]
    total = sum(s for _, s in rows)
    lines = ["| stage | wall time [s] |", "|---|---|"] + [f"| {k} | {v:.1f} |" for k, v in rows]
    lines.append(f"| **total** | **{total:.1f}** ({total / 60:.1f} min) |")
    return lines + ["", "Measured on " + "; ".join(machines) + "."]
