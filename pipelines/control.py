"""The case stages' app: paper cases 1 and 2 (`control_case1`, `control_case2` preset `case=`).

Reads out_dir/models/den_l{l}/den.npz and out_dir/models/dkn_d{d}/dkn.npz (``controller.den_layers``,
``controller.dkn_d``); runs every controller of ``controller.methods`` (``controller=<name>`` picks one) on
the plant of ``sim.*`` (20 % heavier, disturbed: conf/plant/uncertain.yaml) and writes
out_dir/control/case{id}/ (metrics.csv with a failed flag and reason per controller, timing.csv (wall clock),
error.csv, timeseries_<method>.parquet, the figures) and
out_dir/recordings/control/case{id}/<method>.rrd.
"""
from __future__ import annotations

import logging
import tempfile
from pathlib import Path

import pandas as pd
from omegaconf import DictConfig

from ffsr import artifacts as A
from ffsr import plots
from ffsr.cases import check_reachable, run_case
from ffsr.config import (CaseSettings, ControllerSettings, PlantSettings, RecordSettings, RobotParams,
                         StageSettings)
from ffsr.control.factory import LABELS, ControlModels
from ffsr.episode import NumericalFault
from ffsr.io import atomic_dirs
from ffsr.learn.export import load_den, load_dkn
from ffsr.metrics import ee_error
from ffsr.record import Recorder
from ffsr.robot import urdf_text
from pipelines._app import settings

log = logging.getLogger(__name__)
ERROR_CURVE_PERIOD = 0.05   # [s] between the rows of error.csv
METRIC_COLUMNS = ["method", "failed", "reason", "rmse", "itse", "itse_seconds", "isci", "isci_first_second",
                  "attitude_disturbance", "initial_error", "final_error", "settling_time", "qp_failures"]
# wall-clock numbers: timing.csv, which no stage reads (metrics.csv feeds the tables and stays reproducible)
TIMING_COLUMNS = ["method", "solve_ms_mean", "solve_ms_p99", "solve_ms_max", "wall_s_per_simulated_s"]


def figures(d: Path, runs: dict, case: CaseSettings, torque_limit: float) -> None:
    labelled = {LABELS[m]: r.result for m, r in runs.items()}
    name = f"case {case.id}"
    plots.case_trajectories(d / "trajectory_3d.png", labelled, f"EE paths, {name}")
    plots.case_errors(d / "error.png", labelled, f"EE error, {name}")
    plots.case_torques(d / "torques.png", labelled, torque_limit, f"Joint torques, {name}")
    plots.case_base_attitude(d / "base_attitude.png", labelled, f"Base attitude, {name}")
    plots.solve_times(d / "solve_time.png", labelled, f"Controller time per step, {name}")
    if "tfo_mpc" in runs and "dk_mpc" in runs:
        plots.tfo_vs_dk_mpc(d / "tfo_vs_dk_mpc.png", runs["tfo_mpc"].result, runs["dk_mpc"].result,
                            f"Effect of the TFO variable, {name}")


def error_curves(runs: dict, every: int) -> pd.DataFrame:
    """||p_ref - p_e|| [m] of every controller against t [s], every ``every`` steps (`dvc plots`)."""
    first = next(iter(runs.values())).result
    return pd.DataFrame({"t": first.t[::every], **{m: ee_error(r.result)[::every] for m, r in runs.items()}})


def run(cfg: DictConfig) -> pd.DataFrame:
    stage, robot, plant, case, ctrl, rec = settings(cfg, StageSettings, RobotParams, PlantSettings, CaseSettings,
                                                    ControllerSettings, RecordSettings)
    out = Path(stage.out_dir)
    check_reachable(robot, case)
    models = ControlModels(robot, load_den(out, ctrl.den_layers), load_dkn(out, ctrl.dkn_d))
    runs, rows = {}, []
    for m in ctrl.methods:
        try:
            runs[m] = run_case(robot, plant, case, ctrl, models, m)
            rows.append({"method": m, "failed": False, "reason": "", **runs[m].metrics})
        except NumericalFault as e:   # a NaN or Inf stops this controller's run; the others go on
            log.warning("case %d %s failed: %s", case.id, m, e)
            rows.append({"method": m, "failed": True, "reason": str(e)})
    table = pd.DataFrame(rows).reindex(columns=METRIC_COLUMNS)
    timing = pd.DataFrame(rows).reindex(columns=TIMING_COLUMNS)
    with atomic_dirs(A.control_dir(out, case.id), A.recordings_dir(out, "control", f"case{case.id}")) as (d, rec_dir):
        table.to_csv(d / "metrics.csv", index=False, float_format="%.6g")
        timing.to_csv(d / "timing.csv", index=False, float_format="%.6g")
        for m, r in runs.items():
            r.result.to_frame().to_parquet(d / f"timeseries_{m}.parquet", index=False, compression="zstd")
        if runs:
            error_curves(runs, max(1, int(round(ERROR_CURVE_PERIOD / plant.dt)))).to_csv(
                d / "error.csv", index=False, float_format="%.6g")
            figures(d, runs, case, plant.torque_limit)
        if rec.enabled:
            with tempfile.TemporaryDirectory() as tmp:
                urdf = Path(tmp) / f"{robot.name}.urdf"
                urdf.write_text(urdf_text(robot))
                for m, r in runs.items():
                    with Recorder(rec_dir / f"{m}.rrd", f"ffsr_control_case{case.id}_{m}") as recorder:
                        recorder.log_episode(urdf, r.result, rec.every)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return table
