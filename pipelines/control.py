"""The case stages' app: paper cases 1 and 2 (`control_case1`, `control_case2` preset `case=`).

Reads the models ``controller.jacobian`` (default out_dir/models/den_l3/den.npz) and ``controller.model``
(default out_dir/models/dkn_d30/dkn.npz), and every model of ``readings.models``; runs every controller of ``controller.methods`` (built-ins and the
run's plug-ins; ``controller=<name>`` picks one) on the plant of ``sim.*`` (20 % heavier, disturbed:
conf/plant/uncertain.yaml) and writes out_dir/control/case{id}/ (metrics.json per controller for `dvc
metrics`, metrics.csv with a failed flag and reason per controller, readings.csv (the same metrics of every variant of
``readings.*``: each controller that uses a model on each model of ``readings.models``, each gain reading of
``readings.gains``; docs/control.md), timing.csv (wall clock), error.csv,
provenance.json (the set-up and every controller's label and paper column, for the report),
timeseries_<method>.parquet, the figures) and out_dir/recordings/control/case{id}/ (<method>.rrd and
comparison.rrd, every controller in one file). ``train.seed=k`` (k > 0) runs on training seed k's models and
writes the same under out_dir/seeds/seed{k}/ (docs/seeds.md).
"""
from __future__ import annotations

import logging
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from ffsr import artifacts, plots
from ffsr.backend import resolve as resolve_backend
from ffsr.cases import ControlSetup, check_reachable, load_setup, reading_variants, run_case, run_variant
from ffsr.config import (
    CaseSettings,
    PlantSettings,
    ReadingSettings,
    RecordSettings,
    RobotParams,
    StageSettings,
    TrainSeedSettings,
)
from ffsr.control.registry import ControllerSettings
from ffsr.interfaces import NumericalFault
from ffsr.io import atomic_dirs, write_json
from ffsr.metrics import SETTLE_BAND, ee_error, outcome_of
from ffsr.record import PALETTE, Recorder, comparison_blueprint, episode_blueprint
from ffsr.robot import urdf_text
from pipelines._app import plain, settings
from pipelines._plugins import run_plugins
from pipelines._study import tuned_gains

log = logging.getLogger(__name__)
ERROR_CURVE_PERIOD = 0.05   # [s] between the rows of error.csv
METRIC_COLUMNS = ["method", "failed", "reason", "outcome", "rmse", "itse", "itse_seconds", "isci", "isci_first_second",
                  "saturation_first_second", "attitude_disturbance", "initial_error", "final_error", "settling_time",
                  "reach_time", "peak_after_reach", "saturation_final", "qp_failures"]
# wall-clock numbers: timing.csv, which no stage reads (metrics.csv feeds the tables and stays reproducible)
TIMING_COLUMNS = ["method", "solve_ms_mean", "solve_ms_p99", "solve_ms_max", "wall_s_per_simulated_s"]


def figures(d: Path, runs: dict, setup: ControlSetup, case: CaseSettings, torque_limit: float) -> None:
    labelled = {setup.specs[m].label: r.result for m, r in runs.items()}
    name = f"case {case.id}" + (f" ({case.variant})" if case.variant else "")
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


DVC_METRICS = ("rmse", "itse", "isci", "attitude_disturbance", "final_error", "settling_time", "qp_failures")


def dvc_metrics(table: pd.DataFrame) -> dict:
    """metrics.json: per controller, what `dvc metrics diff` and `dvc exp show` compare (null where it failed)."""
    out = {}
    for r in table.to_dict("records"):
        vals = {k: None if pd.isna(r.get(k)) or not np.isfinite(float(r[k])) else float(r[k]) for k in DVC_METRICS}
        out[r["method"]] = {**vals, "failed": bool(r["failed"])}
    return out


def record(rec_dir: Path, robot: RobotParams, runs: dict, setup: ControlSetup, case: CaseSettings,
           every: int, torque_limit: float) -> None:
    """One recording per controller, and one comparison file with every controller side by side."""
    with tempfile.TemporaryDirectory() as tmp:
        urdf = Path(tmp) / f"{robot.name}.urdf"
        urdf.write_text(urdf_text(robot))
        for m, r in runs.items():
            title = f"{setup.specs[m].label}, case {case.id}" + (f" ({case.variant})" if case.variant else "")
            with Recorder(rec_dir / f"{m}.rrd", f"ffsr_control_{artifacts.case_name(case.id, case.variant)}_{m}",
                          episode_blueprint(title)) as rec:
                rec.log_episode(urdf, r.result, every, torque_limit)
        if runs:
            names = {m: setup.specs[m].label for m in runs}
            with Recorder(rec_dir / "comparison.rrd", f"ffsr_control_{artifacts.case_name(case.id, case.variant)}_comparison",
                          comparison_blueprint(names)) as rec:
                for i, (m, r) in enumerate(runs.items()):
                    rec.log_episode(urdf, r.result, every, torque_limit, prefix=m, label=names[m],
                                    color=PALETTE[i % len(PALETTE)])


def row_of(method: str, metrics: dict, fault: str = "") -> dict:
    """A metrics.csv row: the run's metrics and its outcome against the settle band (``ffsr.metrics.outcome``)."""
    if fault:
        return {"method": method, "failed": True, "reason": fault, "outcome": "faulted"}
    return {"method": method, "failed": False, "reason": "", "outcome": outcome_of(metrics, SETTLE_BAND), **metrics}


def run(cfg: DictConfig) -> pd.DataFrame:
    stage, robot, plant, case, ctrl, reads, rec, tr = settings(cfg, StageSettings, RobotParams, PlantSettings,
                                                               CaseSettings, ControllerSettings, ReadingSettings,
                                                               RecordSettings, TrainSeedSettings)
    out = Path(stage.out_dir)
    root = artifacts.seed_root(out, tr.seed, ctrl.gains)
    check_reachable(robot, case)
    plugins = run_plugins(cfg)
    setup, backend = resolve_backend(load_setup(out, robot, ctrl, plugins, extra_models=reads.models,
                                                models_key="readings.models", train_seed=tr.seed), plant)
    variants = reading_variants(setup, reads, plugins)
    runs, rows = {}, []
    for m in setup.specs:
        try:
            runs[m] = run_case(setup, plant, case, m)
            rows.append(row_of(m, runs[m].metrics))
        except NumericalFault as e:   # a NaN or Inf stops this controller's run; the others go on
            log.warning("case %d %s failed: %s", case.id, m, e)
            rows.append(row_of(m, {}, str(e)))
    reading_rows = []
    for v in variants:
        try:
            reading_rows.append({"variant": v.name, **row_of(v.method, run_variant(setup, plant, case, v).metrics)})
        except NumericalFault as e:
            log.warning("case %d %s failed: %s", case.id, v.name, e)
            reading_rows.append({"variant": v.name, **row_of(v.method, {}, str(e))})
    table = pd.DataFrame(rows).reindex(columns=METRIC_COLUMNS)
    timing = pd.DataFrame(rows).reindex(columns=TIMING_COLUMNS)
    under_readings = pd.DataFrame(reading_rows).reindex(columns=["variant", *METRIC_COLUMNS])
    provenance = {"case": plain(cfg, "case"), "sim": plain(cfg, "sim"), "controller": plain(cfg, "controller"),
                  "readings": plain(cfg, "readings"), **tuned_gains(setup),
                  **({"train_seed": tr.seed} if tr.seed else {}),
                  **({"controller_backend_choice": backend.describe()} if backend.asked != "numpy" else {}),
                  **setup.describe()}
    name = artifacts.case_name(case.id, case.variant)
    with atomic_dirs(artifacts.control_dir(root, case.id, case.variant),
                     artifacts.recordings_dir(root, "control", name)) as (d, rec_dir):
        table.to_csv(d / "metrics.csv", index=False, float_format="%.6g")
        under_readings.to_csv(d / "readings.csv", index=False, float_format="%.6g")
        write_json(d / "metrics.json", dvc_metrics(table))
        write_json(d / "provenance.json", provenance)
        timing.to_csv(d / "timing.csv", index=False, float_format="%.6g")
        for m, r in runs.items():
            r.result.to_frame().to_parquet(d / f"timeseries_{m}.parquet", index=False, compression="zstd")
        if runs:
            error_curves(runs, max(1, int(round(ERROR_CURVE_PERIOD / plant.dt)))).to_csv(
                d / "error.csv", index=False, float_format="%.6g")
            figures(d, runs, setup, case, plant.torque_limit)
        if rec.enabled:
            record(rec_dir, robot, runs, setup, case, rec.every, plant.torque_limit)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    if variants:
        print("under the other readings (readings.csv):\n"
              + under_readings.drop(columns=["method"]).to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return table
