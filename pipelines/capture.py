"""Stage `capture`: the satellite-capture scenario (docs/robustness.md, ``ffsr.studies.capture``).

Every controller of ``controller.methods`` on every (episode, payload mass); finished units are stored per
input hash under out_dir/.cache/capture/. Writes out_dir/capture/{units.parquet, summary.csv (per mass and
controller: recovered share, median recovery time, peak error, RMSE and ISCI after the grasp, base
rotation, with intervals), recovery.csv (median recovery time, mass x controller: `dvc plots`),
metrics.json, provenance.json, recovery.png, error.png} and out_dir/recordings/capture/<controller>_<mass>kg.rrd
(episode ``capture.record_episode``, the payload a sphere). The report's sentences are the `tables` stage's.

Reads the models of controller.jacobian and controller.model (out_dir/models/...).
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from ffsr import artifacts, plots
from ffsr.config import CaptureSettings, MCSettings, RecordSettings
from ffsr.io import atomic_dirs, write_json
from ffsr.record import Recorder, episode_blueprint, urdf_file
from ffsr.studies.capture import Capture, payload_centres
from ffsr.study.stats import group_summary
from pipelines._app import entry, launch, settings
from pipelines._study import StudyStage, draws_node

log = logging.getLogger(__name__)
MEANS = ("peak_error", "rmse_after", "isci_after", "attitude_disturbance_after", "base_rotation", "rmse_before",
         "error_at_grasp", "ee_speed_at_grasp")


def run(cfg: DictConfig) -> dict:
    mc, s, rec = settings(cfg, MCSettings, CaptureSettings, RecordSettings)
    st = StudyStage.of(cfg)
    study = Capture(st.loop, mc, s)
    result, provenance = st.run(study, "capture", s, draws_node(cfg))
    if result.frame is None:
        return {"shard": s.shard, "units": len(result.units), "computed": result.computed, "store": str(result.store)}
    frame = result.frame
    summary = group_summary(frame, ["mass", "method"], "recovered", MEANS, ("recovery_time",), s.confidence,
                            s.bootstrap_resamples, st.stage.seed)
    labels = {m: spec.label for m, spec in st.loop.setup.specs.items()}
    table = recovery_table(summary)
    with atomic_dirs(artifacts.capture_dir(st.root), artifacts.recordings_dir(st.root, "capture")) as (d, rec_dir):
        frame.to_parquet(d / "units.parquet", index=False, compression="zstd")
        summary.to_csv(d / "summary.csv", index=False, float_format="%.6g")
        table.to_csv(d / "recovery.csv", index=False, float_format="%.6g")
        write_json(d / "metrics.json", {m: {f"recovery_time_{mass:g}kg": _finite(r.recovery_time_median)
                                            for mass, r in g.set_index("mass").iterrows()}
                                        for m, g in summary.groupby("method", sort=False)})
        write_json(d / "provenance.json", provenance)
        plots.capture_recovery(d / "recovery.png", summary, labels, s.recovery_band)
        if s.record_episode >= 0:
            recorded = record(rec_dir, study, rec.every if rec.enabled else 0)
            plots.capture_errors(d / "error.png", recorded, labels, study.grasp_step * study.loop.plant.dt,
                                 s.recovery_band)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    return {"frame": frame, "summary": summary, "computed": result.computed}


def recovery_table(summary: pd.DataFrame) -> pd.DataFrame:
    """Median recovery time [s] per payload mass (rows) and controller (columns); empty (NaN) where most episodes
    never recovered, so that `dvc plots` leaves a gap there."""
    t = summary.pivot(index="mass", columns="method", values="recovery_time_median").replace(np.inf, np.nan)
    t = t[list(dict.fromkeys(summary.method))].reset_index()
    t.columns.name = None
    return t


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def record(rec_dir: Path, study: Capture, every: int) -> dict:
    """Episode ``capture.record_episode`` again (deterministic) for every controller and mass: a recording each
    (when ``every`` > 0), and the EE error series for the figure, keyed (method, mass)."""
    e, lp = study.s.record_episode, study.loop
    _, run, jobs = study.run_rows([u for u, (ep, _) in enumerate(study.pairs) if ep == e])
    k, radius, limit = study.grasp_step, study.s.radius, lp.plant.torque_limit
    series = {}
    with urdf_file(lp.robot) as urdf:
        for i, (u, method, _) in enumerate(jobs):
            mass = study.pairs[u][1]
            res = run.result.robot(i)
            series[(method, mass)] = (res.t, np.linalg.norm(res.ee[:, 0] - res.p_ref[:, 0], axis=1))
            if not every or run.result.faults[i]:
                continue
            title = f"{lp.setup.specs[method].label}, capture of {mass:g} kg at t = {k * lp.plant.dt:g} s (episode {e})"
            with Recorder(rec_dir / f"{method}_{mass:g}kg.rrd", f"ffsr_capture_{method}_{mass:g}kg",
                          episode_blueprint(title)) as r:
                r.log_episode(urdf, res, every, limit)
                r.log_payload(res.t[::every], payload_centres(res, k)[::every], radius)
    return series


main = entry(run, "capture")


if __name__ == "__main__":
    launch(main, "capture")
