"""Stage `train_den`: the DEN of eqs. 15-16 (Table 3 ablation over den.hidden_layers).

Reads out_dir/dataset/; writes out_dir/models/den_l{l}/ (model.ckpt, den.npz, metrics.json, logs/,
prediction.png) and out_dir/recordings/train/den_l{l}/train.rrd; with ``train.seed=k`` (k > 0) the same model of
training seed k, models/den_l{l}_seed{k}/ (docs/seeds.md). ``mode=evaluate`` recomputes the
test metrics from an existing checkpoint and prints them, writing nothing. The analytic floor uses the
composed robot group, so ``robot.*`` overrides reach it.
"""
from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig

from ffsr import artifacts
from ffsr import data as trajectory_data
from ffsr.config import DENSettings, RobotParams, StageSettings, TrainModeSettings, TrainSeedSettings
from ffsr.data import control_period
from ffsr.io import atomic_dirs, write_json
from ffsr.learn.data import DENData
from ffsr.learn.den import DEN
from ffsr.learn.evaluate import analytic_dp, den_metrics
from ffsr.learn.export import ExportedDEN
from ffsr.learn.fit import fit, seed_everything, training_seed
from ffsr.metrics import rmse
from ffsr.plots import den_prediction
from ffsr.record import Recorder, training_blueprint
from ffsr.robot import build_model
from pipelines._app import entry, launch, settings
from pipelines._train import concurrent_jobs

log = logging.getLogger(__name__)


def evaluate(den: DEN, data: DENData, robot_model) -> dict:
    m = den_metrics(den, data.arrays["test"], robot_model)
    with torch.no_grad():
        for split in ("train", "val"):
            inp, dth, dp = data.arrays[split].all()
            m[f"{split}_rmse_one_step"] = rmse((den.predict_dp(inp, dth) - dp).double().numpy())
    return m


def plot_prediction(path: Path, den: DEN, data: DENData, robot_model, title: str, n: int = 1000) -> None:
    """Fig. 7 analogue on the first n steps of the first test trajectory."""
    a = data.arrays["test"]
    idx = np.flatnonzero(a.traj == a.traj[0])[:n]
    inp, dth, dp = (x[idx] for x in a.all())
    with torch.no_grad():
        pred = den.predict_dp(inp, dth).double().numpy()
    floor = analytic_dp(robot_model, a.q[idx], dth.double().numpy(), den.hparams.dt)
    p = a.p[idx]
    den_prediction(path, a.t[idx], p + dp.double().numpy(), p + pred, p + floor, title)


def run(cfg: DictConfig) -> dict:
    stage, robot, s, mode, tr = settings(cfg, StageSettings, RobotParams, DENSettings, TrainModeSettings,
                                         TrainSeedSettings)
    out, seed = Path(stage.out_dir), training_seed(stage.seed, tr.seed)
    splits, norm = artifacts.load_dataset(out)
    mean, std = norm.arrays(trajectory_data.BASE_QUAT + trajectory_data.THETA)
    data = DENData(splits, s.batch_size, seed)
    robot_model = build_model(robot)
    name = artifacts.seeded(artifacts.den_name(s.hidden_layers), tr.seed)
    target = artifacts.model_dir(out, name)
    if mode.mode == "evaluate":
        den = artifacts.load_checkpoint(DEN, target / "model.ckpt", f"train_den den.hidden_layers={s.hidden_layers}"
                                + (f" train.seed={tr.seed}" if tr.seed else ""))
        metrics = evaluate(den, data, robot_model)
        print(json.dumps(metrics, indent=2, sort_keys=True))
        return metrics

    seed_everything(seed)
    den = DEN(hidden_layers=s.hidden_layers, width=s.width, lr=s.lr, dt=control_period(splits["train"]),
              in_mean=mean.tolist(), in_std=std.tolist(), weight_decay=s.weight_decay)
    with atomic_dirs(target, artifacts.recordings_dir(out, "train", name)) as (stage_dir, rec_dir):
        res = fit(den, data, stage_dir, s, seed, name, concurrent_jobs())
        metrics = evaluate(res.module, data, robot_model)
        metrics.update(epochs=res.epochs, hidden_layers=s.hidden_layers,
                       width=s.width, parameters=sum(p.numel() for p in res.module.parameters()),
                       train_samples=len(data.arrays["train"]), seed=seed,
                       **({"train_seed": tr.seed} if tr.seed else {}))
        ExportedDEN.from_module(res.module).save(stage_dir / "den.npz")
        plot_prediction(stage_dir / "prediction.png", res.module, data, robot_model,
                        f"DEN l={s.hidden_layers}" + (f", training seed {tr.seed}" if tr.seed else "")
                        + ": one-step EE prediction, test trajectory")
        with Recorder(rec_dir / "train.rrd", f"ffsr_train_{name}", training_blueprint(res.history)) as rec:
            rec.log_history(res.history)
        write_json(stage_dir / "metrics.json", metrics)
    log.info("%s: test RMSE %.3g m (analytic floor %.3g m), |Psi - J_g|/|J_g| %.3g, %d epochs, %.0f s", name,
             metrics["test_rmse_one_step"], metrics["analytic_rmse_one_step"],
             metrics["psi_rel_frobenius_error"], metrics["epochs"], res.wall_time_s)
    return metrics


main = entry(run, "train_den")


if __name__ == "__main__":
    launch(main, "train_den")
