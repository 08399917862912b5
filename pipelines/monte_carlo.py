"""Stage `monte_carlo`: the robustness study (docs/monte_carlo.md).

Each of ``mc.episodes`` episodes draws a plant (every body's mass and inertia scaled independently), the
disturbance's amplitude and phase, a start near ``sim.theta0`` and an EE reference (a fixed point or an
eq.-35-like circle); every controller of ``controller.methods`` runs it, and the first
``mc.ablation.episodes`` also run the controllers of ``mc.ablation.controllers`` on the models of
``mc.ablation.models``. Finished episodes are stored per
input hash under out_dir/.cache/monte_carlo/ and never recomputed. ``mc.shard=k`` runs only shard k;
``mc.shard=-1`` (default) runs what is missing, then merges into out_dir/monte_carlo/ (episodes.parquet,
summary.csv, metrics.json, quantiles.csv, figures) and out_dir/recordings/monte_carlo/.

Reads the models of controller.jacobian, controller.model and mc.ablation.models (out_dir/models/..., and
out_dir/dataset/train.parquet for the no-lifting model ``linear``).
"""
from __future__ import annotations

import logging
import os
import tempfile
from pathlib import Path

import hydra
import pandas as pd
from omegaconf import DictConfig

from ffsr import artifacts as A
from ffsr import plots
from ffsr.config import (ControllerSettings, DataGenSettings, MCSettings, PlantSettings, RecordSettings,
                         RobotParams, StageSettings)
from ffsr.io import atomic_dirs, write_json
from ffsr.mc import store
from ffsr.mc.episodes import MCContext, ablation_variants, main_variants, run_batch_rows, run_episode_rows
from ffsr.mc.stats import SUMMARY_METRICS, summarize
from ffsr.mc.study import build_context, chosen_episodes, dvc_metrics, quantiles, rerun_variant, store_key
from ffsr.record import PALETTE, Recorder, comparison_blueprint, episode_blueprint
from ffsr.robot import urdf_text
from pipelines._app import plain, preflight, settings, stage_main
from pipelines._plugins import run_plugins

log = logging.getLogger(__name__)
UNITS = {"rmse": "m", "itse": "m^2", "isci": "N^2 m^2", "attitude_disturbance": "rad^2/s^2", "final_error": "m"}


def _job(ctx: MCContext, chunk: list[int]) -> None:
    if ctx.mc.batch > 1:
        for episode, rows in run_batch_rows(ctx, chunk).items():
            store.write_episode(ctx.store, episode, rows)
        return
    for episode in chunk:
        store.write_episode(ctx.store, episode, run_episode_rows(ctx, episode))


def run(cfg: DictConfig) -> dict:
    stage, robot, plant, gen, ctrl, mc, rec = settings(cfg, StageSettings, RobotParams, PlantSettings, DataGenSettings,
                                                       ControllerSettings, MCSettings, RecordSettings)
    out = Path(stage.out_dir)
    raw = {k: plain(cfg, k) for k in ("robot", "sim", "controller", "mc")}
    ctx, inputs = build_context(out, robot, plant, gen.excitation.theta_range, ctrl, mc, run_plugins(cfg),
                                stage.seed, raw)
    key = store_key(inputs)
    where = ctx.store = A.monte_carlo_store(out, key)
    episodes = store.shard_episodes(mc.episodes, mc.shard, mc.num_shards)
    todo = store.pending(where, episodes)
    workers = mc.workers or (os.cpu_count() or 1 if mc.shard < 0 else 1)
    label = "all shards" if mc.shard < 0 else f"shard {mc.shard}/{mc.num_shards}"
    log.info("monte carlo %s: %d episodes, %d stored, %d to run on %d workers (store %s)", label, len(episodes),
             len(episodes) - len(todo), len(todo), workers, where)
    for e in todo:   # every draw is cheap: an impossible target setting fails here, before any episode runs
        ctx.draw(e)
    store.run_pending(_job, ctx, todo, workers, f"monte carlo {label}", mc.batch)
    if mc.shard >= 0:
        return {"shard": mc.shard, "episodes": len(episodes), "computed": len(todo), "store": str(where)}
    frame = store.read_episodes(where, range(mc.episodes))
    summary = summarize(frame, mc.confidence, mc.bootstrap_resamples, stage.seed, mc.reference, mc.ablation.episodes)
    provenance = inputs | {"mc": raw["mc"], "store_key": key, **ctx.setup.describe()}   # the full mc settings
    write_outputs(out, frame, summary, ctx, rec, provenance)
    print(summary_text(summary, mc.reference))
    return {"summary": summary, "frame": frame, "computed": len(todo)}


def summary_text(summary: pd.DataFrame, reference: str) -> str:
    s = summary[summary.targets == "all"]
    cols = ["variant", "episodes", "n_failed", "rmse_mean", "rmse_ci_low", "rmse_ci_high", "itse_mean", "isci_mean",
            "final_error_mean", "success_rate", "success_ci_low", "success_ci_high", f"p_rmse_vs_{reference}"]
    return s[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}")


def variant_labels(ctx: MCContext) -> dict[str, str]:
    specs, models = ctx.setup.specs, ctx.setup.model_specs
    labels = {v.name: specs[v.method].label for v in main_variants(ctx.setup)}
    if ctx.mc.ablation.episodes:   # without it, the ablation's models are not loaded
        labels |= {v.name: f"{specs[v.method].label}, {models[v.model].label}" for v in ablation_variants(ctx.mc)}
    return labels


def write_outputs(out: Path, frame: pd.DataFrame, summary: pd.DataFrame, ctx: MCContext, rec: RecordSettings,
                  provenance: dict) -> None:
    mc = ctx.mc
    main = [v.name for v in main_variants(ctx.setup)]
    abl = [v.name for v in ablation_variants(mc)] if mc.ablation.episodes else []
    labels = variant_labels(ctx)
    chosen = chosen_episodes(frame, mc.reference) if mc.record and rec.enabled else {}
    with atomic_dirs(A.monte_carlo_dir(out), A.recordings_dir(out, "monte_carlo")) as (d, rec_dir):
        frame.to_parquet(d / "episodes.parquet", index=False, compression="zstd")
        summary.to_csv(d / "summary.csv", index=False, float_format="%.6g")
        write_json(d / "metrics.json", dvc_metrics(summary))
        write_json(d / "provenance.json", provenance | {"recorded_episodes": chosen})
        quantiles(frame, main + abl).to_csv(d / "quantiles.csv", index=False, float_format="%.6g")
        metrics = [(m, UNITS[m]) for m in SUMMARY_METRICS]
        plots.mc_distributions(d / "distributions.png", frame, main, labels, metrics,
                               f"Monte Carlo, {mc.episodes} episodes per controller")
        plots.mc_success(d / "success_vs_draw.png", frame, main, labels,
                         [("total_mass_scale", "total mass / nominal"), ("target_distance", "start distance [m]"),
                          ("disturbance_amplitude", "disturbance amplitude [N m]")])
        if abl:
            sub = frame[frame.episode < mc.ablation.episodes]
            model = ctx.setup.model_specs[ctx.setup.settings.model].label
            base = {c: f"{labels[c]}, {model}" for c in mc.ablation.controllers}   # the main runs, same episodes
            plots.mc_distributions(d / "ablation.png", sub, list(base) + abl, labels | base, metrics,
                                   f"Closed-loop model ablation, episodes 0-{mc.ablation.episodes - 1}")
        if chosen:
            record(rec_dir, ctx, chosen, rec.every)


def record(rec_dir: Path, ctx: MCContext, chosen: dict[str, int], every: int) -> None:
    """The reference controller's best, median and worst episode, and every controller on the median one in
    one comparison file (episodes are deterministic: rerun here, not stored)."""
    ref, limit = ctx.mc.reference, ctx.plant.torque_limit
    specs = ctx.setup.specs
    with tempfile.TemporaryDirectory() as tmp:
        urdf = Path(tmp) / f"{ctx.robot.name}.urdf"
        urdf.write_text(urdf_text(ctx.robot))
        for which, e in chosen.items():
            run = rerun_variant(ctx, e, ref)
            title = f"{specs[ref].label}, Monte Carlo episode {e} ({which} RMSE)"
            with Recorder(rec_dir / f"{ref}_{which}.rrd", f"ffsr_monte_carlo_{ref}_{which}_episode{e}",
                          episode_blueprint(title)) as r:
                r.log_episode(urdf, run.result, every, limit)
        e = chosen["median"]
        with Recorder(rec_dir / "comparison_median.rrd", f"ffsr_monte_carlo_comparison_episode{e}",
                      comparison_blueprint({m: s.label for m, s in specs.items()})) as r:
            for i, (m, s) in enumerate(specs.items()):
                try:
                    r.log_episode(urdf, rerun_variant(ctx, e, m).result, every, limit, prefix=m, label=s.label,
                                  color=PALETTE[i % len(PALETTE)])
                except (ArithmeticError, ValueError, RuntimeError):   # a failed variant has nothing to show
                    continue


@hydra.main(version_base=None, config_path="../conf", config_name="monte_carlo")
def main(cfg: DictConfig) -> None:
    stage_main(run, cfg)


if __name__ == "__main__":
    preflight("monte_carlo")
    main()
