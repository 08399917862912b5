"""Stage `monte_carlo`: the robustness study (docs/monte_carlo.md, ``ffsr.studies.monte_carlo``).

Each of ``mc.episodes`` episodes draws a plant (every body's mass and inertia scaled independently), the
disturbance's amplitude and phase, a start near ``sim.theta0`` and an EE reference (a fixed point or an
eq.-35-like circle); every controller of ``controller.methods`` runs it, and the first
``mc.ablation.episodes`` also run the controllers of ``mc.ablation.controllers`` on the models of
``mc.ablation.models``. Finished episodes are stored per input hash under out_dir/.cache/monte_carlo/ and
never recomputed. ``mc.shard=k`` runs only shard k; ``mc.shard=-1`` (default) runs what is missing, then merges
into out_dir/monte_carlo/ (episodes.parquet, summary.csv, metrics.json, quantiles.csv, bad_episodes.csv: the bad
episodes of every main controller and its worst rerun with their diagnostics, figures) and
out_dir/recordings/monte_carlo/ (with <reference>_bad.rrd: its worst bad episode beside the same draw on the nominal
models).

Reads the models of controller.jacobian, controller.model and mc.ablation.models (out_dir/models/..., and
out_dir/dataset/train.parquet for the no-lifting model ``linear``).
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from ffsr import artifacts, plots
from ffsr.config import MCSettings, RecordSettings
from ffsr.episode import FAULTS
from ffsr.io import atomic_dirs, write_json
from ffsr.metrics import BAD_OUTCOMES
from ffsr.record import PALETTE, Recorder, comparison_blueprint, episode_blueprint, urdf_file
from ffsr.studies import diagnose
from ffsr.studies.monte_carlo import MonteCarlo
from ffsr.study.stats import SUMMARY_METRICS, summarize
from ffsr.variants import Variant
from pipelines._app import entry, launch, settings
from pipelines._study import StudyStage

log = logging.getLogger(__name__)
UNITS = {"rmse": "m", "itse": "m^2", "isci": "N^2 m^2", "attitude_disturbance": "rad^2/s^2", "final_error": "m"}


def run(cfg: DictConfig) -> dict:
    mc, rec = settings(cfg, MCSettings, RecordSettings)
    st = StudyStage.of(cfg, extra_models=mc.ablation.models if mc.ablation.episodes else ())
    study = MonteCarlo(st.loop, mc)
    result, provenance = st.run(study, "mc", mc)
    if result.frame is None:
        return {"shard": mc.shard, "episodes": len(result.units), "computed": result.computed,
                "store": str(result.store)}
    frame = result.frame
    summary = summarize(frame, mc.confidence, mc.bootstrap_resamples, st.stage.seed, mc.reference, mc.ablation.episodes)
    write_outputs(st.root, frame, summary, study, rec, provenance, st.out)
    print(summary_text(summary, mc.reference))
    return {"summary": summary, "frame": frame, "computed": result.computed}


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


def chosen_episodes(frame: pd.DataFrame, variant: str) -> dict[str, int]:
    """``variant``'s best, median and worst episode by RMSE (failed ones are the worst)."""
    g = frame[frame.variant == variant].copy()
    if g.empty:
        return {}
    g["order"] = g.rmse.where(~g.failed, np.inf)
    g = g.sort_values(["order", "episode"], kind="stable")
    return {"best": int(g.episode.iloc[0]), "median": int(g.episode.iloc[(len(g) - 1) // 2]),
            "worst": int(g.episode.iloc[-1])}


def summary_text(summary: pd.DataFrame, reference: str) -> str:
    s = summary[summary.targets == "all"]
    cols = ["variant", "episodes", "n_failed", "rmse_mean", "rmse_ci_low", "rmse_ci_high", "itse_mean", "isci_mean",
            "final_error_mean", "success_rate", "success_ci_low", "success_ci_high", f"p_rmse_vs_{reference}"]
    return s[[c for c in cols if c in s]].to_string(index=False, float_format=lambda v: f"{v:.4g}")


def write_outputs(out: Path, frame: pd.DataFrame, summary: pd.DataFrame, study: MonteCarlo, rec: RecordSettings,
                  provenance: dict, models_out: Path) -> None:
    """Everything under ``out`` (out_dir, or a training seed's root); ``models_out``: out_dir, where the models and the
    data are."""
    mc, setup = study.mc, study.loop.setup
    main = [v.name for v in study.main_variants()]
    abl = [v.name for v in study.ablation_variants()] if mc.ablation.episodes else []
    labels = study.labels()
    chosen = chosen_episodes(frame, mc.reference) if mc.record and rec.enabled else {}
    with atomic_dirs(artifacts.monte_carlo_dir(out), artifacts.recordings_dir(out, "monte_carlo")) as (d, rec_dir):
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
            model = setup.model_specs[setup.settings.model].label
            base = {c: f"{labels[c]}, {model}" for c in mc.ablation.controllers}   # the main runs, same episodes
            plots.mc_distributions(d / "ablation.png", sub, list(base) + abl, labels | base, metrics,
                                   f"Closed-loop model ablation, episodes 0-{mc.ablation.episodes - 1}")
        if chosen:
            record(rec_dir, study, chosen, rec.every)
        if mc.diagnose:
            others = diagnose.counterfactuals(study, nominal_input(study, models_out))
            bad = bad_episodes(study, frame, main, others)
            bad.to_csv(d / "bad_episodes.csv", index=False, float_format="%.6g")
            if mc.record and rec.enabled:
                record_bad(rec_dir, study, bad, others, rec.every)


def bad_episodes(study: MonteCarlo, frame: pd.DataFrame, main: list[str], others: dict) -> pd.DataFrame:
    """Every main controller's bad episodes (up to ``mc.diagnose``) and its worst, rerun with their diagnostics
    (``ffsr.studies.diagnose``; ``others``: its counterfactual studies)."""
    todo = diagnose.chosen(frame, main, study.mc.diagnose)
    if not todo:
        return pd.DataFrame(columns=["variant", "episode", "worst"])
    rows = []
    for i, (v, e, worst) in enumerate(todo):
        log.info("diagnosing %s episode %d (%d of %d)", v, e, i + 1, len(todo))
        rows.append({**diagnose.diagnose(study, e, v, others), "worst": worst})
    return pd.DataFrame(rows)


def nominal_input(study: MonteCarlo, out: Path):
    from ffsr.learn import registry as models

    return models.resolve(diagnose.NOMINAL_INPUT, "lifted").load_from(out, study.loop.robot)


def record_bad(rec_dir: Path, study: MonteCarlo, bad: pd.DataFrame, others: dict, every: int) -> None:
    """The reference controller's worst bad episode (by RMSE) as it ran, beside the same draw on the nominal
    Jacobian and on the nominal input matrix (``others``): one comparison file, ``<reference>_bad.rrd``."""
    ref = study.mc.reference
    mine = bad[(bad.variant == ref) & bad.outcome.isin(BAD_OUTCOMES)].sort_values("rmse", ascending=False)
    if mine.empty:
        return
    e = int(mine.episode.iloc[0])
    runs = {"as run": (study, study.loop.setup.settings.model), "nominal Jacobian": (others[diagnose.NOMINAL_JACOBIAN],
            study.loop.setup.settings.model), "nominal input matrix": (others[diagnose.NOMINAL_INPUT],
                                                                       diagnose.NOMINAL_INPUT)}
    label = study.loop.setup.specs[ref].label
    names = {f"run{i}": f"{label}, {k}" for i, k in enumerate(runs)}
    limit = study.loop.plant.torque_limit
    with urdf_file(study.loop.robot) as urdf, Recorder(
            rec_dir / f"{ref}_bad.rrd", f"ffsr_monte_carlo_{ref}_bad_episode{e}", comparison_blueprint(names)) as r:
        for i, (who, (s, model)) in enumerate(runs.items()):
            try:
                result = s.run(s.draw(e), Variant(ref, ref, model)).result
            except FAULTS:
                continue
            r.log_episode(urdf, result, every, limit, prefix=f"run{i}", label=names[f"run{i}"],
                          color=PALETTE[i % len(PALETTE)])


def record(rec_dir: Path, study: MonteCarlo, chosen: dict[str, int], every: int) -> None:
    """The reference controller's best, median and worst episode, and every controller on the median one in
    one comparison file (episodes are deterministic: rerun here, not stored)."""
    ref, limit, model = study.mc.reference, study.loop.plant.torque_limit, study.loop.setup.settings.model
    specs = study.loop.setup.specs
    rerun = lambda e, m: study.run(study.draw(e), Variant(m, m, model)).result   # noqa: E731
    with urdf_file(study.loop.robot) as urdf:
        for which, e in chosen.items():
            title = f"{specs[ref].label}, Monte Carlo episode {e} ({which} RMSE)"
            with Recorder(rec_dir / f"{ref}_{which}.rrd", f"ffsr_monte_carlo_{ref}_{which}_episode{e}",
                          episode_blueprint(title)) as r:
                r.log_episode(urdf, rerun(e, ref), every, limit)
        e = chosen["median"]
        with Recorder(rec_dir / "comparison_median.rrd", f"ffsr_monte_carlo_comparison_episode{e}",
                      comparison_blueprint({m: s.label for m, s in specs.items()})) as r:
            for i, (m, s) in enumerate(specs.items()):
                try:
                    r.log_episode(urdf, rerun(e, m), every, limit, prefix=m, label=s.label,
                                  color=PALETTE[i % len(PALETTE)])
                except (ArithmeticError, ValueError, RuntimeError):   # a failed variant has nothing to show
                    continue


main = entry(run, "monte_carlo")


if __name__ == "__main__":
    launch(main, "monte_carlo")
