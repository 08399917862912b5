"""Stage `adaptation`: what online self-learning buys (docs/adaptation.md, ``ffsr.mc.adaptation``).

Every controller of ``adaptation.methods`` fixed (controller.adapt=none) and adaptive (``adaptation.adaptive``)
on the same draws: the capture scenario at every mass of capture.masses, and map cells around
robustness.nominal (heavier plants, a wider spread, the nominal plant). Finished units are stored per input
hash under out_dir/.cache/adaptation/. Writes out_dir/adaptation/{units.parquet, paired.csv (per scenario,
condition, controller and metric: fixed and adaptive means, the change with its paired bootstrap interval,
Wilcoxon p), sentences.md, metrics.json, provenance.json, adaptation.png} and
out_dir/recordings/adaptation/<controller>_<arm>.rrd (capture episode ``adaptation.record_episode`` at the
largest mass: the model's prediction error and each published update's parameter change beside the run).

Reads the models of controller.jacobian and controller.model (out_dir/models/...).
"""
from __future__ import annotations

import logging
import os
import tempfile
from pathlib import Path

import hydra
import numpy as np
from omegaconf import DictConfig

from ffsr import artifacts as A
from ffsr import plots
from ffsr.cases import load_setup
from ffsr.config import (AdaptationStudySettings, ConfigError, CaptureSettings, ControllerSettings, DataGenSettings, MCSettings,
                         PlantSettings, RecordSettings, RobotParams, RobustnessSettings, StageSettings)
from ffsr.io import atomic_dirs, config_hash, write_json
from ffsr.mc import adaptation as AD
from ffsr.mc import capture as C
from ffsr.mc import store
from ffsr.record import Recorder, adaptation_blueprint
from ffsr.report.adaptation import paired_table, sentences
from ffsr.robot import urdf_text
from pipelines._app import plain, preflight, settings, stage_main
from pipelines._plugins import run_plugins

log = logging.getLogger(__name__)
NOT_HASHED = ("batch", "workers", "confidence", "bootstrap_resamples", "record_episode", "speedup_target",
              "nominal_tolerance")


def _job(ctx: AD.AdaptationContext, chunk: list[int]) -> None:
    for unit, rows in AD.run_rows(ctx, chunk).items():
        store.write_episode(ctx.store, unit, rows)


def run(cfg: DictConfig) -> dict:
    stage, robot, plant, gen, ctrl, mc, cap, rob, s, rec = settings(
        cfg, StageSettings, RobotParams, PlantSettings, DataGenSettings, ControllerSettings, MCSettings,
        CaptureSettings, RobustnessSettings, AdaptationStudySettings, RecordSettings)
    out = Path(stage.out_dir)
    plugins = run_plugins(cfg)
    setup = load_setup(out, robot, ctrl, plugins, methods=s.methods, methods_key="adaptation.methods")
    for m in s.methods:   # only controllers with a learner can be compared fixed against adaptive
        if not AD.learns(setup.build(m, plant, adapt=s.adaptive)):
            raise ConfigError(f"adaptation.methods: {m} does not learn online under controller.adapt={s.adaptive} "
                              "(the MPCs do: tfo_mpc, dk_mpc)")
    ctx = AD.AdaptationContext.build(robot, plant, mc, cap, rob, s, gen.excitation.theta_range, stage.seed, setup)
    raw = {k: plain(cfg, k) for k in ("robot", "sim", "controller", "capture", "robustness", "adaptation")}
    mc_raw = plain(cfg, "mc")
    inputs = {"seed": stage.seed, **{k: raw[k] for k in ("robot", "sim", "controller", "capture", "robustness")},
              "adaptation": {k: v for k, v in raw["adaptation"].items() if k not in NOT_HASHED},
              "mc": {k: mc_raw[k] for k in ("draws", "targets")},
              **store.made_from(setup, out, plugins.sources, Path(AD.__file__))}
    key = config_hash(inputs)
    where = ctx.store = A.store_dir(out, "adaptation", key)
    units = list(range(len(ctx.units)))
    todo = store.pending(where, units)
    workers = s.workers or os.cpu_count() or 1
    log.info("adaptation: %d units x %d runs, %d stored, %d to run on %d workers (store %s)", len(units),
             len(ctx.variants), len(units) - len(todo), len(todo), workers, where)
    store.run_pending(_job, ctx, todo, workers, "adaptation", s.batch)
    frame = store.read_episodes(where, units)
    horizon = cap.duration - ctx.capture.grasp_step * plant.dt
    table = paired_table(frame, s.confidence, s.bootstrap_resamples, stage.seed, horizon)
    labels = {m: spec.label for m, spec in setup.specs.items()}
    cells = {c.name: AD.cell_label(c, rob) for c in AD.map_cells(s, rob)} if s.map_episodes else {}
    nominal = AD.map_cells(s, rob)[-1].name if s.map_episodes and s.nominal_plant else None
    masses = [float(m) for m in cap.masses] if s.capture_episodes else []
    lines = sentences(table, frame, labels, s, cap.recovery_band, ctrl.reference.kp, masses, cells, nominal)
    provenance = inputs | {"adaptation": raw["adaptation"], "store_key": key, **setup.describe()}
    with atomic_dirs(A.adaptation_dir(out), A.recordings_dir(out, "adaptation")) as (d, rec_dir):
        frame.to_parquet(d / "units.parquet", index=False, compression="zstd")
        table.to_csv(d / "paired.csv", index=False, float_format="%.6g")
        write_json(d / "metrics.json", dvc_metrics(table, cells))
        write_json(d / "provenance.json", provenance)
        (d / "sentences.md").write_text("\n".join(lines) + "\n")
        plots.adaptation_summary(d / "adaptation.png", table, labels)
        if s.record_episode >= 0 and masses and rec.enabled:
            record(rec_dir, ctx, max(masses), rec.every)
    print("\n".join(lines))
    return {"frame": frame, "table": table, "lines": lines, "computed": len(todo)}


def dvc_metrics(table, cells: dict[str, str]) -> dict:
    """Per controller: the relative change (adaptive / fixed - 1) of the capture's recovery time per mass and of
    the map cells' RMSE, keyed e.g. ``recovery_time_20kg``, ``rmse_2x_heavier``."""
    out: dict = {}
    for r in table[table.metric.isin(["recovery_time", "rmse"])].itertuples():
        where = f"{float(r.condition):g}kg" if r.scenario == "capture" else cells.get(str(r.condition), str(r.condition))
        key = f"{r.metric}_{where}".replace("+-", "spread_").replace(" ", "_").replace("%", "pct").replace(",", "")
        out.setdefault(r.method, {})[key] = None if not np.isfinite(r.change) else float(r.change)
    return out


def record(rec_dir: Path, ctx: AD.AdaptationContext, mass: float, every: int) -> None:
    """The recorded capture episode at ``mass``, every (controller, arm): the run, and for an adaptive one its
    learners' prediction errors and parameter changes."""
    cap = ctx.capture
    k = next(i for i, (e, m) in enumerate(cap.units) if e == ctx.s.record_episode and m == mass)
    _, run, jobs = C.run_capture_rows(cap, [k], keep=True, variants=ctx.variants)
    dt = cap.plant.dt
    with tempfile.TemporaryDirectory() as tmp:
        urdf = Path(tmp) / f"{cap.robot.name}.urdf"
        urdf.write_text(urdf_text(cap.robot))
        for i, (_, method, adapt) in enumerate(jobs):
            if run.result.faults[i]:
                continue
            arm = ctx.arm(adapt)
            res = run.result.robot(i)
            label = cap.setup.specs[method].label
            title = f"{label}, {arm}: capture of {mass:g} kg at t = {cap.grasp_step * dt:g} s (episode {ctx.s.record_episode})"
            with Recorder(rec_dir / f"{method}_{arm}.rrd", f"ffsr_adaptation_{method}_{arm}", adaptation_blueprint(title)) as r:
                r.log_episode(urdf, res, every, cap.plant.torque_limit)
                r.log_payload(res.t[::every], C.payload_centres(res, cap.grasp_step)[::every], cap.s.radius)
                r.log_adaptation(dt, {n: l.counts for n, l in AD.learners(run.controllers[i]).items()})


@hydra.main(version_base=None, config_path="../conf", config_name="adaptation")
def main(cfg: DictConfig) -> None:
    stage_main(run, cfg)


if __name__ == "__main__":
    preflight("adaptation")
    main()
