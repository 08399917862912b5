"""Stage `capture`: the satellite-capture scenario (docs/robustness.md, ``ffsr.mc.capture``).

Every controller of ``controller.methods`` on every (episode, payload mass); finished units are stored per
input hash under out_dir/.cache/capture/. Writes out_dir/capture/{units.parquet, summary.csv (per mass and
controller: recovered share, median recovery time, peak error, RMSE and ISCI after the grasp, base
rotation, with intervals), recovery.csv (median recovery time, mass x controller: `dvc plots`),
metrics.json, provenance.json, recovery.png, error.png} and out_dir/recordings/capture/<controller>_<mass>kg.rrd
(episode ``capture.record_episode``, the payload a sphere).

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
from ffsr.config import (CaptureSettings, ControllerSettings, DataGenSettings, MCSettings, PlantSettings,
                         RecordSettings, RobotParams, StageSettings)
from ffsr.io import atomic_dirs, config_hash, write_json
from ffsr.mc import capture as C
from ffsr.mc import store
from ffsr.mc.stats import group_summary
from ffsr.record import Recorder, episode_blueprint
from ffsr.report.capture import capture_lines, recovery_table
from ffsr.robot import urdf_text
from pipelines._app import plain, preflight, settings, stage_main
from pipelines._plugins import run_plugins

log = logging.getLogger(__name__)
NOT_HASHED = ("batch", "workers", "confidence", "bootstrap_resamples", "record_episode")
MEANS = ("peak_error", "rmse_after", "isci_after", "attitude_disturbance_after", "base_rotation", "rmse_before",
         "error_at_grasp", "ee_speed_at_grasp")


def _job(ctx: C.CaptureContext, chunk: list[int]) -> None:
    for unit, rows in C.run_capture_rows(ctx, chunk).items():
        store.write_episode(ctx.store, unit, rows)


def run(cfg: DictConfig) -> dict:
    stage, robot, plant, gen, ctrl, mc, s, rec = settings(cfg, StageSettings, RobotParams, PlantSettings,
                                                          DataGenSettings, ControllerSettings, MCSettings,
                                                          CaptureSettings, RecordSettings)
    out = Path(stage.out_dir)
    plugins = run_plugins(cfg)
    setup = load_setup(out, robot, ctrl, plugins)
    ctx = C.CaptureContext(robot, plant, mc, s, gen.excitation.theta_range, stage.seed, setup)
    raw = {k: plain(cfg, k) for k in ("robot", "sim", "controller", "capture")}
    mc_raw = plain(cfg, "mc")
    inputs = {"seed": stage.seed, **{k: raw[k] for k in ("robot", "sim", "controller")},
              "capture": {k: v for k, v in raw["capture"].items() if k not in NOT_HASHED},
              "mc": {k: mc_raw[k] for k in ("draws", "targets")},
              **store.made_from(setup, out, plugins.sources, Path(C.__file__))}
    key = config_hash(inputs)
    where = ctx.store = A.store_dir(out, "capture", key)
    units = list(range(len(ctx.units)))
    todo = store.pending(where, units)
    workers = s.workers or os.cpu_count() or 1
    log.info("capture: %d units (%d episodes x %d masses), %d stored, %d to run on %d workers (store %s)",
             len(units), s.episodes, len(s.masses), len(units) - len(todo), len(todo), workers, where)
    for e in sorted({ctx.units[u][0] for u in todo}):
        ctx.draw(e)
    store.run_pending(_job, ctx, todo, workers, "capture", s.batch)
    frame = store.read_episodes(where, units)
    summary = group_summary(frame, ["mass", "method"], "recovered", MEANS, ("recovery_time",), s.confidence,
                            s.bootstrap_resamples, stage.seed)
    labels = {m: spec.label for m, spec in setup.specs.items()}
    table = recovery_table(summary)
    provenance = inputs | {"capture": raw["capture"], "mc": inputs["mc"], "store_key": key, **setup.describe()}
    with atomic_dirs(A.capture_dir(out), A.recordings_dir(out, "capture")) as (d, rec_dir):
        frame.to_parquet(d / "units.parquet", index=False, compression="zstd")
        summary.to_csv(d / "summary.csv", index=False, float_format="%.6g")
        table.to_csv(d / "recovery.csv", index=False, float_format="%.6g")
        write_json(d / "metrics.json", {m: {f"recovery_time_{mass:g}kg": _finite(r.recovery_time_median)
                                            for mass, r in g.set_index("mass").iterrows()}
                                        for m, g in summary.groupby("method", sort=False)})
        write_json(d / "provenance.json", provenance)
        (d / "sentences.md").write_text("\n".join(capture_lines(summary, labels, s)) + "\n")
        plots.capture_recovery(d / "recovery.png", summary, labels, s.recovery_band)
        if s.record_episode >= 0:
            recorded = record(rec_dir, ctx, rec.every if rec.enabled else 0)
            plots.capture_errors(d / "error.png", recorded, labels, ctx.grasp_step * plant.dt, s.recovery_band)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    return {"frame": frame, "summary": summary, "computed": len(todo)}


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def record(rec_dir: Path, ctx: C.CaptureContext, every: int) -> dict:
    """Episode ``capture.record_episode`` again (deterministic) for every controller and mass: a recording each
    (when ``every`` > 0), and the EE error series for the figure, keyed (method, mass)."""
    e = ctx.s.record_episode
    chunk = [u for u, (ep, _) in enumerate(ctx.units) if ep == e]
    _, run, jobs = C.run_capture_rows(ctx, chunk, keep=True)
    k, radius, limit = ctx.grasp_step, ctx.s.radius, ctx.plant.torque_limit
    series = {}
    with tempfile.TemporaryDirectory() as tmp:
        urdf = Path(tmp) / f"{ctx.robot.name}.urdf"
        urdf.write_text(urdf_text(ctx.robot))
        for i, (u, method, _) in enumerate(jobs):
            mass = ctx.units[u][1]
            res = run.result.robot(i)
            series[(method, mass)] = (res.t, np.linalg.norm(res.ee[:, 0] - res.p_ref[:, 0], axis=1))
            if not every or run.result.faults[i]:
                continue
            title = f"{ctx.setup.specs[method].label}, capture of {mass:g} kg at t = {k * ctx.plant.dt:g} s (episode {e})"
            with Recorder(rec_dir / f"{method}_{mass:g}kg.rrd", f"ffsr_capture_{method}_{mass:g}kg",
                          episode_blueprint(title)) as r:
                r.log_episode(urdf, res, every, limit)
                r.log_payload(res.t[::every], C.payload_centres(res, k)[::every], radius)
    return series


@hydra.main(version_base=None, config_path="../conf", config_name="capture")
def main(cfg: DictConfig) -> None:
    stage_main(run, cfg)


if __name__ == "__main__":
    preflight("capture")
    main()
