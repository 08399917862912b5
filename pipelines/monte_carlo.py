"""Stage `monte_carlo`: the robustness study (docs/monte_carlo.md).

Each of ``mc.episodes`` episodes draws a plant (every body's mass and inertia scaled independently), the
disturbance's amplitude and phase, a start near ``sim.theta0`` and an EE reference (a fixed point or an
eq.-35-like circle); every controller of ``controller.methods`` runs it, and the first
``mc.ablation.episodes`` also run TFO-MPC with the other lifted models. Finished episodes are stored per
input hash under out_dir/.cache/monte_carlo/ and never recomputed. ``mc.shard=k`` runs only shard k;
``mc.shard=-1`` (default) runs what is missing, then merges into out_dir/monte_carlo/ (episodes.parquet,
summary.csv, metrics.json, quantiles.csv, figures) and out_dir/recordings/monte_carlo/.

Reads out_dir/models/den_l{l}/den.npz, out_dir/models/dkn_d{d}/dkn.npz (controller.dkn_d and
mc.ablation.dkn_dims) and, for the no-lifting model, out_dir/dataset/train.parquet.
"""
from __future__ import annotations

import logging
import os
import tempfile
from pathlib import Path

import hydra
import numpy as np
import pandas as pd
from omegaconf import DictConfig

from ffsr import artifacts as A
from ffsr import plots
from ffsr.config import (ConfigError, ControllerSettings, DataGenSettings, MCSettings, PlantSettings,
                         RecordSettings, RobotParams, StageSettings)
from ffsr.control.factory import LABELS, ControlModels
from ffsr.io import atomic_dirs, config_hash, require_file, write_json
from ffsr.learn.export import load_den, load_dkn
from ffsr.learn.linear import LinearModel
from ffsr.mc import store
from ffsr.mc.episodes import NO_LIFTING, MCContext, Variant, ablation_variants, main_variants, run_episode_rows
from ffsr.mc.stats import SUMMARY_METRICS, summarize
from ffsr.record import Recorder
from ffsr.robot import urdf_text
from pipelines._app import plain, preflight, settings, stage_main

log = logging.getLogger(__name__)
UNITS = {"rmse": "m", "itse": "m^2", "isci": "N^2 m^2", "attitude_disturbance": "rad^2/s^2", "final_error": "m"}
# keys that decide no episode's numbers: left out of the store's hash
NOT_HASHED = ("shard", "num_shards", "workers", "confidence", "bootstrap_resamples", "record")


def build_context(cfg: DictConfig) -> tuple[MCContext, dict]:
    """The episodes' context and the inputs that decide their numbers (hashed to name the store)."""
    stage, robot, plant, gen, ctrl, mc = settings(cfg, StageSettings, RobotParams, PlantSettings, DataGenSettings,
                                                  ControllerSettings, MCSettings)
    out = Path(stage.out_dir)
    if mc.ablation.episodes and "tfo_mpc" not in ctrl.methods:
        raise ConfigError(f"mc.ablation.episodes: the model ablation runs TFO-MPC, which controller.methods "
                          f"{list(ctrl.methods)} leaves out (set mc.ablation.episodes=0 or controller=all)")
    den, dkn = load_den(out, ctrl.den_layers), load_dkn(out, ctrl.dkn_d)
    files = [A.den_dir(out, ctrl.den_layers) / "den.npz", A.dkn_dir(out, ctrl.dkn_d) / "dkn.npz"]
    lifted = {}
    if mc.ablation.episodes:
        for d in mc.ablation.dkn_dims:
            lifted[f"dkn_d{d}"] = load_dkn(out, d)
            files.append(A.dkn_dir(out, d) / "dkn.npz")
        if mc.ablation.no_lifting:
            train = require_file(A.dataset_dir(out) / "train.parquet", "dataset")
            lifted[NO_LIFTING] = LinearModel.fit(A.load_dataset(out)[0]["train"])
            files.append(train)
    ctx = MCContext(robot, plant, ctrl, mc, gen.excitation.theta_range, stage.seed,
                    ControlModels(robot, den, dkn), lifted)
    mc_raw = {k: v for k, v in plain(cfg, "mc").items() if k not in NOT_HASHED}
    inputs = {"seed": stage.seed, "robot": plain(cfg, "robot"), "sim": plain(cfg, "sim"),
              "controller": plain(cfg, "controller"), "mc": mc_raw,
              "files": {f.relative_to(out).as_posix(): store.file_digest(f) for f in files},
              "code": store.code_digest()}
    return ctx, inputs


def _job(ctx: MCContext, episode: int) -> None:
    store.write_episode(ctx.store, episode, run_episode_rows(ctx, episode))


def run(cfg: DictConfig) -> dict:
    stage, mc, rec = settings(cfg, StageSettings, MCSettings, RecordSettings)
    out = Path(stage.out_dir)
    ctx, inputs = build_context(cfg)
    key = config_hash(inputs)
    where = ctx.store = A.monte_carlo_store(out, key)
    episodes = store.shard_episodes(mc.episodes, mc.shard, mc.num_shards)
    todo = store.pending(where, episodes)
    workers = mc.workers or (os.cpu_count() or 1 if mc.shard < 0 else 1)
    label = "all shards" if mc.shard < 0 else f"shard {mc.shard}/{mc.num_shards}"
    log.info("monte carlo %s: %d episodes, %d stored, %d to run on %d workers (store %s)", label, len(episodes),
             len(episodes) - len(todo), len(todo), workers, where)
    for e in todo:   # every draw is cheap: an impossible target setting fails here, before any episode runs
        ctx.draw(e)
    store.run_pending(_job, ctx, todo, workers, f"monte carlo {label}")
    if mc.shard >= 0:
        return {"shard": mc.shard, "episodes": len(episodes), "computed": len(todo), "store": str(where)}
    frame = store.read_episodes(where, range(mc.episodes))
    summary = summarize(frame, mc.confidence, mc.bootstrap_resamples, stage.seed, mc.ablation.episodes)
    write_outputs(out, frame, summary, ctx, rec, inputs | {"store_key": key})
    print(summary_text(summary))
    return {"summary": summary, "frame": frame, "computed": len(todo)}


def summary_text(summary: pd.DataFrame) -> str:
    s = summary[summary.targets == "all"]
    cols = ["variant", "episodes", "n_failed", "rmse_mean", "rmse_ci_low", "rmse_ci_high", "itse_mean", "isci_mean",
            "final_error_mean", "success_rate", "success_ci_low", "success_ci_high", "p_rmse_vs_tfo_mpc"]
    return s[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}")


def dvc_metrics(summary: pd.DataFrame) -> dict:
    """metrics.json: per variant, over all episodes, what `dvc exp show` compares."""
    s = summary[summary.targets == "all"]
    keys = [f"{m}_mean" for m in SUMMARY_METRICS] + ["success_rate", "n_failed"]
    return {r.variant: {k: (None if pd.isna(getattr(r, k)) else float(getattr(r, k))) for k in keys}
            for r in s.itertuples()}


def quantiles(frame: pd.DataFrame, variants: list[str], metric: str = "rmse", n: int = 21) -> pd.DataFrame:
    """The per-variant quantile function of ``metric`` (failed runs left out), for `dvc plots`."""
    q = np.linspace(0.0, 1.0, n)
    cols = {"quantile": q}
    for v in variants:
        x = frame.loc[(frame.variant == v) & ~frame.failed, metric].to_numpy(float)
        cols[v] = np.quantile(x, q) if len(x) else np.full(n, np.nan)
    return pd.DataFrame(cols)


def chosen_episodes(frame: pd.DataFrame) -> dict[str, int]:
    """TFO-MPC's best, median and worst episode by RMSE (failed ones are the worst)."""
    g = frame[frame.variant == "tfo_mpc"].copy()
    if g.empty:
        return {}
    g["order"] = g.rmse.where(~g.failed, np.inf)
    g = g.sort_values(["order", "episode"], kind="stable")
    return {"best": int(g.episode.iloc[0]), "median": int(g.episode.iloc[(len(g) - 1) // 2]),
            "worst": int(g.episode.iloc[-1])}


def write_outputs(out: Path, frame: pd.DataFrame, summary: pd.DataFrame, ctx: MCContext, rec: RecordSettings,
                  provenance: dict) -> None:
    main = [v.name for v in main_variants(ctx.mc, ctx.ctrl)]
    abl = [v.name for v in ablation_variants(ctx.mc)] if ctx.mc.ablation.episodes else []
    labels = {**LABELS, **{v: f"TFO-MPC, {v.split('@')[1]}" for v in abl}}
    chosen = chosen_episodes(frame) if ctx.mc.record and rec.enabled else {}
    with atomic_dirs(A.monte_carlo_dir(out), A.recordings_dir(out, "monte_carlo")) as (d, rec_dir):
        frame.to_parquet(d / "episodes.parquet", index=False, compression="zstd")
        summary.to_csv(d / "summary.csv", index=False, float_format="%.6g")
        write_json(d / "metrics.json", dvc_metrics(summary))
        write_json(d / "provenance.json", provenance | {"recorded_episodes": chosen})
        quantiles(frame, main + abl).to_csv(d / "quantiles.csv", index=False, float_format="%.6g")
        metrics = [(m, UNITS[m]) for m in SUMMARY_METRICS]
        plots.mc_distributions(d / "distributions.png", frame, main, labels, metrics,
                               f"Monte Carlo, {ctx.mc.episodes} episodes per controller")
        plots.mc_success(d / "success_vs_draw.png", frame, main, labels,
                         [("total_mass_scale", "total mass / nominal"), ("target_distance", "start distance [m]"),
                          ("disturbance_amplitude", "disturbance amplitude [N m]")])
        if abl:
            sub = frame[frame.episode < ctx.mc.ablation.episodes]
            plots.mc_distributions(d / "ablation.png", sub, ["tfo_mpc"] + abl,
                                   {**labels, "tfo_mpc": f"TFO-MPC, dkn_d{ctx.ctrl.dkn_d}"}, metrics,
                                   f"Closed-loop model ablation, episodes 0-{ctx.mc.ablation.episodes - 1}")
        if chosen:
            record(rec_dir, ctx, chosen, rec.every)


def record(rec_dir: Path, ctx: MCContext, chosen: dict[str, int], every: int) -> None:
    """Rerun the chosen TFO-MPC episodes (deterministic) and save their recordings."""
    with tempfile.TemporaryDirectory() as tmp:
        urdf = Path(tmp) / f"{ctx.robot.name}.urdf"
        urdf.write_text(urdf_text(ctx.robot))
        for which, e in chosen.items():
            run = ctx.run(ctx.draw(e), Variant("tfo_mpc", "tfo_mpc", f"dkn_d{ctx.ctrl.dkn_d}"))
            with Recorder(rec_dir / f"tfo_mpc_{which}.rrd", f"ffsr_monte_carlo_tfo_mpc_{which}_episode{e}") as r:
                r.log_episode(urdf, run.result, every)


@hydra.main(version_base=None, config_path="../conf", config_name="monte_carlo")
def main(cfg: DictConfig) -> None:
    stage_main(run, cfg)


if __name__ == "__main__":
    preflight("monte_carlo")
    main()
