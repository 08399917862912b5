"""Stage `robustness`: where each controller stops succeeding (docs/robustness.md, ``ffsr.studies.robustness``).

One-axis sweeps around the nominal cell (per-body uncertainty, a heavier plant, the disturbance, the
targets' distance from the training data) and a heat map over two axes; every controller of
``controller.methods`` runs every unit (cell x episode) on the same draw, the plants of
``robustness.batch`` units in lockstep. Finished units are stored per input hash under
out_dir/.cache/robustness/ and never recomputed; ``robustness.shard=k`` runs only shard k, ``-1`` (default)
runs what is missing, then merges into out_dir/robustness/ (units.parquet, cells.csv, sweep.csv,
sweep_<axis>.csv, heatmap.csv, psi_error.csv, metrics.json, provenance.json, sweep.png, heatmap.png,
psi_error.png). The report's sentences are the `tables` stage's.

Reads the models of controller.jacobian and controller.model (out_dir/models/...).
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from ffsr import artifacts, plots
from ffsr.config import MAP_AXES, RobustnessSettings
from ffsr.io import atomic_dir, write_json
from ffsr.studies import robustness
from ffsr.study.stats import bootstrap_mean, group_summary
from pipelines._app import entry, launch, settings
from pipelines._study import StudyStage

log = logging.getLogger(__name__)


def run(cfg: DictConfig) -> dict:
    s = settings(cfg, RobustnessSettings)
    st = StudyStage.of(cfg)
    study = robustness.RobustnessMap(st.loop, s)
    result, provenance = st.run(study, "robustness", s)
    if result.frame is None:
        return {"shard": s.shard, "units": len(result.units), "computed": result.computed, "store": str(result.store)}
    methods = list(st.loop.setup.specs)
    tables = summarize(result.frame, s, methods, st.stage.seed)
    labels = {m: spec.label for m, spec in st.loop.setup.specs.items()}
    write_outputs(st.root, tables, provenance, labels, s.success_level)
    print(wide(tables["sweep"], "heavier").to_string(index=False, float_format=lambda v: f"{v:.2f}"))
    return tables | {"computed": result.computed}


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


def distance_cells(s: RobustnessSettings) -> dict[str, str]:
    """Target placement -> the name of its cell on the distance sweep."""
    return {c.distance: c.name for a, c in robustness.sweep_cells(s) if a == "distance"}


def heatmap(cells: pd.DataFrame, s: RobustnessSettings, methods: list[str]) -> dict:
    """Success rate per controller over the heat map's two axes (rows: the first axis)."""
    a, b = s.heatmap.axes
    rows, cols = robustness.axis_values(s, a), robustness.axis_values(s, b)
    base = robustness.nominal_cell(s)
    rate = cells.set_index(["cell", "method"]).success_rate
    grid = {m: np.array([[rate.get((base.moved(a, va).moved(b, vb).name, m), np.nan) for vb in cols] for va in rows])
            for m in methods}
    long = pd.DataFrame([{a: va, b: vb, "method": m, "success_rate": grid[m][i, j]} for m in grid
                         for i, va in enumerate(rows) for j, vb in enumerate(cols)])
    return {"axes": (a, b), "rows": rows, "cols": cols, "grid": grid, "table": long}


def summarize(frame: pd.DataFrame, s: RobustnessSettings, methods: list[str], seed: int) -> dict:
    """The map's tables: per cell and controller (success with Wilson intervals, metrics with bootstrap
    intervals), the sweeps, the DEN's error per placement, the heat map."""
    cells = group_summary(frame, ["cell", "method"], "success", robustness.METRICS, (), s.confidence, s.bootstrap_resamples, seed)
    sweep = sweep_table(cells, [(a, c.name, c.value(a)) for a, c in robustness.sweep_cells(s)])
    psi = psi_table(frame, list(distance_cells(s).items()), s.confidence, s.bootstrap_resamples, seed)
    return {"frame": frame, "cells": cells, "sweep": sweep, "psi": psi,
            "heatmap": heatmap(cells, s, methods) if s.heatmap.episodes else None}


def dvc_metrics(sweep: pd.DataFrame) -> dict:
    """Per controller: the success rate at every sweep point, keyed <axis>=<value>."""
    return {m: {f"{r.axis}={r.value}": float(r.success_rate) for r in g.itertuples()}
            for m, g in sweep.groupby("method", sort=False)}


def write_outputs(out: Path, r: dict, provenance: dict, labels: dict, level: float) -> None:
    with atomic_dir(artifacts.robustness_dir(out)) as d:
        r["frame"].to_parquet(d / "units.parquet", index=False, compression="zstd")
        r["cells"].to_csv(d / "cells.csv", index=False, float_format="%.6g")
        r["sweep"].to_csv(d / "sweep.csv", index=False, float_format="%.6g")
        for axis in MAP_AXES:
            if axis in set(r["sweep"].axis):
                wide(r["sweep"], axis).to_csv(d / f"sweep_{axis}.csv", index=False, float_format="%.6g")
        r["psi"].to_csv(d / "psi_error.csv", index=False, float_format="%.6g")
        write_json(d / "metrics.json", dvc_metrics(r["sweep"]))
        write_json(d / "provenance.json", provenance)
        plots.sweep_success(d / "sweep.png", r["sweep"], list(labels), labels, level)
        plots.psi_error_by_distance(d / "psi_error.png", r["psi"], "The DEN's error against the target placement")
        if r["heatmap"] is not None:
            h = r["heatmap"]
            h["table"].to_csv(d / "heatmap.csv", index=False, float_format="%.6g")
            plots.success_heatmap(d / "heatmap.png", h["grid"], h["rows"], h["cols"], plots.AXIS_LABELS[h["axes"][0]],
                                  plots.AXIS_LABELS[h["axes"][1]], labels)


main = entry(run, "robustness")


if __name__ == "__main__":
    launch(main, "robustness")
