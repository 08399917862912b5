"""Stage `adaptation`: what online self-learning buys (docs/adaptation.md, ``ffsr.studies.adaptation``).

Every controller of ``adaptation.methods`` fixed (controller.adapt=none) and adaptive (``adaptation.adaptive``)
on the same draws: the capture scenario at every mass of capture.masses, and map cells around
robustness.nominal (heavier plants, a wider spread, the nominal plant). Finished units are stored per input
hash under out_dir/.cache/adaptation/. Writes out_dir/adaptation/{units.parquet, paired.csv (per scenario,
condition, controller and metric: fixed and adaptive means, the change with its paired bootstrap interval,
the sign-flip p and the margins' one-sided p), metrics.json, provenance.json, adaptation.png} and
out_dir/recordings/adaptation/<controller>_<arm>.rrd (capture episode ``adaptation.record_episode`` at the
largest mass: the model's prediction error and each published update's parameter change beside the run). The
report's sentences are the `tables` stage's.

Reads the models of controller.jacobian and controller.model (out_dir/models/...).
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from ffsr import artifacts, plots
from ffsr.config import (
    AdaptationStudySettings,
    CaptureSettings,
    ConfigError,
    MCSettings,
    RecordSettings,
    RobustnessSettings,
)
from ffsr.io import atomic_dirs, write_json
from ffsr.record import Recorder, adaptation_blueprint, urdf_file
from ffsr.studies import adaptation
from ffsr.studies.capture import payload_centres
from ffsr.study.inference import Estimate, ratio_margin_p, relative_change, sign_flip_p, two_stage
from pipelines._app import entry, launch, plain, settings
from pipelines._study import StudyStage, draws_node

log = logging.getLogger(__name__)


def run(cfg: DictConfig) -> dict:
    mc, cap, rob, s, rec = settings(cfg, MCSettings, CaptureSettings, RobustnessSettings, AdaptationStudySettings,
                                    RecordSettings)
    st = StudyStage.of(cfg, methods=s.methods, methods_key="adaptation.methods")
    setup, plant = st.loop.setup, st.loop.plant
    for m in s.methods:   # only controllers with a learner can be compared fixed against adaptive
        if not adaptation.learns(setup.build(m, plant, adapt=s.adaptive)):
            raise ConfigError(f"adaptation.methods: {m} does not learn online under controller.adapt={s.adaptive} "
                              "(the MPCs do: tfo_mpc, dk_mpc)")
    study = adaptation.Adaptation.build(st.loop, mc, cap, rob, s)
    result, provenance = st.run(study, "adaptation", s, {k: plain(cfg, k) for k in ("capture", "robustness")}
                                | draws_node(cfg))
    if result.frame is None:
        return {"shard": s.shard, "units": len(result.units), "computed": result.computed, "store": str(result.store)}
    frame = result.frame
    horizon = cap.duration - study.capture.grasp_step * plant.dt
    table = paired_table(frame, s.confidence, s.bootstrap_resamples, st.stage.seed, horizon, s.speedup_target,
                         s.nominal_tolerance)
    labels = {m: spec.label for m, spec in setup.specs.items()}
    cells = {c.name: adaptation.cell_label(c, rob) for c in adaptation.map_cells(s, rob)} if s.map_episodes else {}
    masses = [float(m) for m in cap.masses] if s.capture_episodes else []
    with atomic_dirs(artifacts.adaptation_dir(st.root), artifacts.recordings_dir(st.root, "adaptation")) as (d, rec_dir):
        frame.to_parquet(d / "units.parquet", index=False, compression="zstd")
        table.to_csv(d / "paired.csv", index=False, float_format="%.6g")
        write_json(d / "metrics.json", dvc_metrics(table, cells))
        write_json(d / "provenance.json", provenance | {"cells": cells})
        plots.adaptation_summary(d / "adaptation.png", table, labels)
        if s.record_episode >= 0 and masses and rec.enabled:
            record(rec_dir, study, max(masses), rec.every)
    print(table[table.metric.isin(["recovery_time", "rmse"])].to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    return {"frame": frame, "table": table, "computed": result.computed}


CAPTURE_METRICS = ("recovery_time", "rmse_after", "peak_error", "step_ms_mean", "step_ms_p99")
MAP_METRICS = ("rmse", "isci", "final_error", "step_ms_mean", "step_ms_p99")


def _pairs(frame: pd.DataFrame, key: list[str], metric: str) -> tuple[np.ndarray, np.ndarray]:
    """(fixed, adaptive) values of ``metric`` paired on ``key`` (runs that failed in either arm left out)."""
    ok = frame[~frame.failed]
    wide = ok.pivot_table(index=key, columns="arm", values=metric, aggfunc="first")
    wide = wide.dropna(subset=[c for c in ("fixed", "adaptive") if c in wide])
    if not {"fixed", "adaptive"} <= set(wide):
        return np.array([]), np.array([])
    return wide.fixed.to_numpy(float), wide.adaptive.to_numpy(float)


def paired_change(fixed: np.ndarray, adaptive: np.ndarray, confidence: float, resamples: int, seed: int) -> Estimate:
    """mean(adaptive) / mean(fixed) - 1 with its paired bootstrap (pairs resampled; one training run's draws)."""
    if len(fixed) == 0 or fixed.mean() == 0:
        return Estimate(np.nan, np.nan, np.nan, np.array([]))
    return two_stage((adaptive[None, :], fixed[None, :]), relative_change, confidence, resamples, seed)


def censored(frame: pd.DataFrame, horizon: float) -> pd.DataFrame:
    """Recovery times with "never" (inf) set to the time left after the grasp (a lower bound of the truth)."""
    out = frame.copy()
    if "recovery_time" in out:
        out["recovery_time"] = np.minimum(out.recovery_time, horizon)
    return out


def paired_table(frame: pd.DataFrame, confidence: float, resamples: int, seed: int, recovery_horizon: float,
                 speedup_target: float, tolerance: float) -> pd.DataFrame:
    """Per scenario, condition (payload mass or map cell), controller and metric: the fixed and adaptive
    means, the relative change with its paired bootstrap interval, the sign-flip p of a zero mean difference,
    the one-sided sign-flip p of "not ``speedup_target`` faster" (``p_speedup``: of adaptive - (1 - target) fixed)
    and the two one-sided tests' p of "not within +-``tolerance``" (``p_within``), the pairs, and for the capture how
    many runs never recovered in each arm."""
    rows = []
    parts = (("capture", "mass", ["mass", "episode"], CAPTURE_METRICS), ("map", "cell", ["cell", "episode"], MAP_METRICS))
    for scenario, cond, key, metrics in parts:
        g_s = frame[frame.scenario == scenario]
        if g_s.empty:
            continue
        g_s = censored(g_s, recovery_horizon) if scenario == "capture" else g_s
        for (c, method), g in g_s.groupby([cond, "method"], sort=False):
            for metric in metrics:
                f, a = _pairs(g, key, metric)
                est = paired_change(f, a, confidence, resamples, seed)
                row = {"scenario": scenario, "condition": c, "method": method, "metric": metric, "pairs": len(f),
                       "fixed_mean": float(f.mean()) if len(f) else np.nan,
                       "adaptive_mean": float(a.mean()) if len(a) else np.nan,
                       "fixed_median": float(np.median(f)) if len(f) else np.nan,
                       "adaptive_median": float(np.median(a)) if len(a) else np.nan,
                       "change": est.value, "change_ci_low": est.low, "change_ci_high": est.high,
                       "p": sign_flip_p(a - f, resamples, seed),
                       "p_speedup": ratio_margin_p(a, f, 1 - speedup_target, "less", resamples, seed),
                       "p_within": max(ratio_margin_p(a, f, 1 + tolerance, "less", resamples, seed),
                                       ratio_margin_p(a, f, 1 - tolerance, "greater", resamples, seed))}
                if metric == "recovery_time":
                    raw = frame[(frame.scenario == scenario) & (frame[cond] == c) & (frame.method == method)]
                    for arm in ("fixed", "adaptive"):
                        row[f"never_{arm}"] = int(np.isinf(raw[raw.arm == arm].recovery_time).sum())
                if scenario == "map":
                    for arm in ("fixed", "adaptive"):
                        row[f"success_{arm}"] = float(g[g.arm == arm].success.mean())
                rows.append(row)
    return pd.DataFrame(rows)


def dvc_metrics(table, cells: dict[str, str]) -> dict:
    """Per controller: the relative change (adaptive / fixed - 1) of the capture's recovery time per mass and of
    the map cells' RMSE, keyed e.g. ``recovery_time_20kg``, ``rmse_2x_heavier``."""
    out: dict = {}
    for r in table[table.metric.isin(["recovery_time", "rmse"])].itertuples():
        where = f"{float(r.condition):g}kg" if r.scenario == "capture" else cells.get(str(r.condition), str(r.condition))
        key = f"{r.metric}_{where}".replace("+-", "spread_").replace(" ", "_").replace("%", "pct").replace(",", "")
        out.setdefault(r.method, {})[key] = None if not np.isfinite(r.change) else float(r.change)
    return out


def record(rec_dir: Path, study: adaptation.Adaptation, mass: float, every: int) -> None:
    """The recorded capture episode at ``mass``, every (controller, arm): the run, and for an adaptive one its
    learners' prediction errors and parameter changes."""
    cap = study.capture
    k = next(i for i, (e, m) in enumerate(cap.pairs) if e == study.s.record_episode and m == mass)
    _, run, jobs = cap.run_rows([k], study.variants)
    dt = cap.loop.plant.dt
    with urdf_file(cap.loop.robot) as urdf:
        for i, (_, method, adapt) in enumerate(jobs):
            if run.result.faults[i]:
                continue
            arm = study.arm(adapt)
            res = run.result.robot(i)
            label = cap.loop.setup.specs[method].label
            title = (f"{label}, {arm}: capture of {mass:g} kg at t = {cap.grasp_step * dt:g} s "
                     f"(episode {study.s.record_episode})")
            with Recorder(rec_dir / f"{method}_{arm}.rrd", f"ffsr_adaptation_{method}_{arm}", adaptation_blueprint(title)) as r:
                r.log_episode(urdf, res, every, cap.loop.plant.torque_limit)
                r.log_payload(res.t[::every], payload_centres(res, cap.grasp_step)[::every], cap.s.radius)
                r.log_adaptation(dt, {n: l.counts for n, l in adaptation.learners(run.controllers[i]).items()})


main = entry(run, "adaptation")


if __name__ == "__main__":
    launch(main, "adaptation")
