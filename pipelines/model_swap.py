"""Stage `model_swap`: which network carries a training run's closed-loop result (docs/seeds.md,
``ffsr.studies.model_swap``).

Every ordered pair (a, b) of ``model_swap.seeds`` runs the Monte Carlo study's main controllers (controller.methods)
on draws 0 .. model_swap.episodes - 1 with training seed a's Jacobian model (controller.jacobian) and training
seed b's lifted model (controller.model); the draws are every seed's Monte Carlo draws, so (k, k) is seed k's own
study. Finished episodes are stored per input hash under out_dir/.cache/model_swap/. Writes
out_dir/model_swap/{episodes.parquet (the Monte Carlo's columns, the pairing's den_seed and dkn_seed, the share of
steps at the torque limit and the DEN's Jacobian error along the run), summary.csv (per pairing and controller:
success rate, failures, means), models.csv (per seed: its DEN's and DKN's training metrics and the lifted model's
properties), metrics.json, provenance.json}. The report's sentences are the `tables` stage's.

Reads the models of controller.jacobian and controller.model for every seed (out_dir/models/<name>_seed<k>).
"""
from __future__ import annotations

import logging

import pandas as pd
from omegaconf import DictConfig, OmegaConf

from ffsr import artifacts
from ffsr.config import MCSettings, ModelSwapSettings, StageSettings, TrainSeedSettings
from ffsr.control.registry import ControllerSettings
from ffsr.io import atomic_dir, write_json
from ffsr.studies.model_swap import SWAP_COLUMNS, SwapMonteCarlo, lifted_properties
from ffsr.study.stats import group_summary
from pipelines._app import entry, launch, plain, settings
from pipelines._study import StudyStage, tuned_gains

log = logging.getLogger(__name__)
MEANS = ("rmse", "isci", "final_error", *SWAP_COLUMNS)


def pairing_cfg(cfg: DictConfig, ctrl: ControllerSettings, den_seed: int, dkn_seed: int, episodes: int) -> DictConfig:
    """The Monte Carlo configuration of one pairing: the two seeds' models by name, the first ``episodes`` draws,
    no model ablation and no recording."""
    c = OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))
    c.controller.jacobian = artifacts.seeded(ctrl.jacobian, den_seed)
    c.controller.model = artifacts.seeded(ctrl.model, dkn_seed)
    c.mc.episodes = episodes
    c.mc.ablation.episodes = 0
    c.mc.record = False
    c.train.seed = 0
    return c


DEN_METRICS = ("test_rmse_one_step", "val_rmse_one_step", "psi_rel_frobenius_error", "epochs")
DKN_METRICS = ("test_rmse_multistep", "val_rmse_multistep", "test_rmse_multistep_theta_rad",
               "test_rmse_multistep_dtheta_rad_s", "epochs")


def model_row(st: StudyStage, seed: int, c: DictConfig) -> dict:
    """Training seed ``seed``'s two networks: their training metrics (metrics.json) and the lifted model's
    properties a controller depends on (``ffsr.studies.model_swap.lifted_properties``)."""
    def metrics(name: str, keys) -> dict:
        return artifacts.load_metrics(artifacts.model_dir(st.out, name) / "metrics.json", f"train seed {seed}", keys)
    den, dkn = metrics(c.controller.jacobian, DEN_METRICS), metrics(c.controller.model, DKN_METRICS)
    return {"seed": seed, **{f"den_{k}": den[k] for k in DEN_METRICS}, **{f"dkn_{k}": dkn[k] for k in DKN_METRICS},
            **{f"dkn_{k}": v for k, v in lifted_properties(st.loop.setup.lifted[c.controller.model]).items()}}


def run(cfg: DictConfig) -> dict:
    stage, mc, s, tr, ctrl = settings(cfg, StageSettings, MCSettings, ModelSwapSettings, TrainSeedSettings,
                                      ControllerSettings)
    seeds = list(s.seeds) or list(tr.all)
    frames, provenance, models = [], {}, []
    for a in seeds:
        for b in seeds:
            c = pairing_cfg(cfg, ctrl, a, b, s.episodes)
            st = StudyStage.of(c)
            mc_ab = settings(c, MCSettings)
            study = SwapMonteCarlo(st.loop, mc_ab, psi_every=s.psi_every)
            log.info("model_swap: DEN of seed %d, lifted model of seed %d", a, b)
            result, prov = st.run(study, "mc", mc_ab, {"model_swap": {"psi_every": s.psi_every}})
            if result.frame is None:
                return {"shard": mc.shard, "computed": result.computed, "store": str(result.store)}
            frames.append(result.frame.assign(den_seed=a, dkn_seed=b))
            if a == b:
                models.append(model_row(st, a, c))
            provenance[f"{a},{b}"] = {"store_key": prov["store_key"], "jacobian": c.controller.jacobian,
                                      "model": c.controller.model}
    frame = pd.concat(frames, ignore_index=True)
    summary = group_summary(frame, ["den_seed", "dkn_seed", "method"], "success", MEANS, (), mc.confidence,
                            mc.bootstrap_resamples, stage.seed)
    with atomic_dir(artifacts.model_swap_dir(artifacts.seed_root(stage.out_dir, 0, ctrl.gains))) as d:
        frame.to_parquet(d / "episodes.parquet", index=False, compression="zstd")
        summary.to_csv(d / "summary.csv", index=False, float_format="%.6g")
        pd.DataFrame(models).to_csv(d / "models.csv", index=False, float_format="%.6g")
        write_json(d / "metrics.json", {f"den_seed{a}_dkn_seed{b}": dict(zip(g.method, g.success_rate.astype(float)))
                                        for (a, b), g in summary.groupby(["den_seed", "dkn_seed"], sort=False)})
        write_json(d / "provenance.json", {"seeds": seeds, "model_swap": plain(cfg, "model_swap"),
                                           "mc": plain(cfg, "mc"), "controller": plain(cfg, "controller"),
                                           **tuned_gains(st.loop.setup),
                                           "pairings": provenance, "controllers": prov.get("controllers", {})})
    print(summary[["den_seed", "dkn_seed", "method", "runs", "n_failed", "success_rate", "rmse_mean",
                   "torque_limit_share_mean", "psi_error_mean"]].to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    return {"frame": frame, "summary": summary}


main = entry(run, "model_swap")


if __name__ == "__main__":
    launch(main, "model_swap")
