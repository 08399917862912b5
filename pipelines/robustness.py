"""Stage `robustness`: where each controller stops succeeding (docs/robustness.md).

One-axis sweeps around the nominal cell (per-body uncertainty, a heavier plant, the disturbance, the
targets' distance from the training data) and a heat map over two axes; every controller of
``controller.methods`` runs every unit (cell x episode) on the same draw, the plants of
``robustness.batch`` units in lockstep. Finished units are stored per input hash under
out_dir/.cache/robustness/ and never recomputed; ``robustness.shard=k`` runs only shard k, ``-1`` (default)
runs what is missing, then merges into out_dir/robustness/ (units.parquet, cells.csv, sweep.csv,
sweep_<axis>.csv, heatmap.csv, psi_error.csv, metrics.json, provenance.json, sweep.png, heatmap.png,
psi_error.png).

Reads the models of controller.jacobian and controller.model (out_dir/models/...).
"""
from __future__ import annotations

import logging
import os
from pathlib import Path

import hydra
import numpy as np
import pandas as pd
from omegaconf import DictConfig

from ffsr import artifacts as A
from ffsr import plots
from ffsr.cases import load_setup
from ffsr.config import (MAP_AXES, ControllerSettings, DataGenSettings, PlantSettings, RobotParams,
                         RobustnessSettings, StageSettings)
from ffsr.io import atomic_dir, config_hash, write_json
from ffsr.mc import robustness as R
from ffsr.mc import store
from ffsr.mc.stats import group_summary
from ffsr.report import robustness as report
from pipelines._app import plain, preflight, settings, stage_main
from pipelines._plugins import run_plugins

log = logging.getLogger(__name__)
NOT_HASHED = ("shard", "num_shards", "workers", "batch", "confidence", "bootstrap_resamples", "success_level")
CODE = Path(R.__file__)


def _job(ctx: R.MapContext, chunk: list[int]) -> None:
    for unit, rows in R.run_unit_rows(ctx, chunk).items():
        store.write_episode(ctx.store, unit, rows)


def build(cfg: DictConfig) -> tuple[R.MapContext, Path, dict, dict]:
    """The units' context, out_dir, the inputs that decide their numbers (hashed to name the store) and the
    plain config nodes."""
    stage, robot, plant, gen, ctrl, s = settings(cfg, StageSettings, RobotParams, PlantSettings, DataGenSettings,
                                                 ControllerSettings, RobustnessSettings)
    out = Path(stage.out_dir)
    plugins = run_plugins(cfg)
    setup = load_setup(out, robot, ctrl, plugins)
    ctx = R.MapContext(robot, plant, s, gen.excitation.theta_range, stage.seed, setup)
    raw = {k: plain(cfg, k) for k in ("robot", "sim", "controller", "robustness")}
    inputs = {"seed": stage.seed, **{k: raw[k] for k in ("robot", "sim", "controller")},
              "robustness": {k: v for k, v in raw["robustness"].items() if k not in NOT_HASHED},
              **store.made_from(setup, out, plugins.sources, CODE)}
    return ctx, out, inputs, raw


def run(cfg: DictConfig) -> dict:
    ctx, out, inputs, raw = build(cfg)
    s = ctx.s
    key = config_hash(inputs)
    where = ctx.store = A.store_dir(out, "robustness", key)
    mine = store.shard_episodes(len(ctx.units), s.shard, s.num_shards)
    todo = store.pending(where, mine)
    workers = s.workers or (os.cpu_count() or 1 if s.shard < 0 else 1)
    label = "all shards" if s.shard < 0 else f"shard {s.shard}/{s.num_shards}"
    log.info("robustness %s: %d units (%d cells), %d stored, %d to run on %d workers (store %s)", label, len(mine),
             len({c for c, _ in ctx.units}), len(mine) - len(todo), len(todo), workers, where)
    for u in todo:   # every draw is cheap: an impossible target setting fails here, before any unit runs
        ctx.draw(u)
    store.run_pending(_job, ctx, todo, workers, f"robustness {label}", s.batch)
    if s.shard >= 0:
        return {"shard": s.shard, "units": len(mine), "computed": len(todo), "store": str(where)}
    frame = store.read_episodes(where, range(len(ctx.units)))
    result = summarize(frame, ctx)
    write_outputs(out, result, inputs | {"robustness": raw["robustness"], "store_key": key, **ctx.setup.describe()})
    print(report.wide(result["sweep"], "heavier").to_string(index=False, float_format=lambda v: f"{v:.2f}"))
    return result | {"computed": len(todo)}


def summarize(frame: pd.DataFrame, ctx: R.MapContext) -> dict:
    s, seed = ctx.s, ctx.seed
    cells = group_summary(frame, ["cell", "method"], "success", R.METRICS, (), s.confidence, s.bootstrap_resamples, seed)
    sweep = report.sweep_table(cells, [(a, c.name, c.value(a)) for a, c in R.sweep_cells(s)])
    distance_cells = {c.distance: c.name for a, c in R.sweep_cells(s) if a == "distance"}
    psi = report.psi_table(frame, list(distance_cells.items()), s.confidence, s.bootstrap_resamples, seed)
    labels = {m: spec.label for m, spec in ctx.setup.specs.items()}
    lines = report.breakdown_lines(sweep, labels, s.success_level)
    den = report.den_claim(frame, distance_cells, psi, sweep, labels)
    heat = heatmap(cells, ctx) if s.heatmap.episodes else None
    return {"frame": frame, "cells": cells, "sweep": sweep, "psi": psi, "heatmap": heat, "lines": lines, "den": den,
            "labels": labels, "level": s.success_level}


def heatmap(cells: pd.DataFrame, ctx: R.MapContext) -> dict:
    """Success rate per controller over the heat map's two axes (rows: the first axis)."""
    s = ctx.s
    a, b = s.heatmap.axes
    rows, cols = R.axis_values(s, a), R.axis_values(s, b)
    base = R.nominal_cell(s)
    rate = cells.set_index(["cell", "method"]).success_rate
    grid = {m: np.array([[rate.get((base.moved(a, va).moved(b, vb).name, m), np.nan) for vb in cols] for va in rows])
            for m in ctx.setup.specs}
    long = pd.DataFrame([{a: va, b: vb, "method": m, "success_rate": grid[m][i, j]} for m in grid
                         for i, va in enumerate(rows) for j, vb in enumerate(cols)])
    return {"axes": (a, b), "rows": rows, "cols": cols, "grid": grid, "table": long}


def dvc_metrics(sweep: pd.DataFrame) -> dict:
    """Per controller: the success rate at every sweep point, keyed <axis>=<value>."""
    return {m: {f"{r.axis}={r.value}": float(r.success_rate) for r in g.itertuples()}
            for m, g in sweep.groupby("method", sort=False)}


def write_outputs(out: Path, r: dict, provenance: dict) -> None:
    with atomic_dir(A.robustness_dir(out)) as d:
        r["frame"].to_parquet(d / "units.parquet", index=False, compression="zstd")
        r["cells"].to_csv(d / "cells.csv", index=False, float_format="%.6g")
        r["sweep"].to_csv(d / "sweep.csv", index=False, float_format="%.6g")
        for axis in MAP_AXES:
            if axis in set(r["sweep"].axis):
                report.wide(r["sweep"], axis).to_csv(d / f"sweep_{axis}.csv", index=False, float_format="%.6g")
        r["psi"].to_csv(d / "psi_error.csv", index=False, float_format="%.6g")
        write_json(d / "metrics.json", dvc_metrics(r["sweep"]))
        write_json(d / "provenance.json", provenance)
        (d / "sentences.md").write_text("\n".join(r["lines"] + [""] + r["den"]) + "\n")
        plots.sweep_success(d / "sweep.png", r["sweep"], list(r["labels"]), r["labels"], r["level"])
        plots.psi_error_by_distance(d / "psi_error.png", r["psi"], "The DEN's error against the target placement")
        if r["heatmap"] is not None:
            h = r["heatmap"]
            h["table"].to_csv(d / "heatmap.csv", index=False, float_format="%.6g")
            plots.success_heatmap(d / "heatmap.png", h["grid"], h["rows"], h["cols"], plots.AXIS_LABELS[h["axes"][0]],
                                  plots.AXIS_LABELS[h["axes"][1]], r["labels"])


@hydra.main(version_base=None, config_path="../conf", config_name="robustness")
def main(cfg: DictConfig) -> None:
    stage_main(run, cfg)


if __name__ == "__main__":
    preflight("robustness")
    main()
