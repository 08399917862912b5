"""Stage `train_dkn`: the deep Koopman network of eqs. 17-19 (Table 4 ablation over dkn.d).

Reads out_dir/dataset/; writes out_dir/models/dkn_d{d}/ (model.ckpt, dkn.npz, metrics.json, logs/,
rollout.png) and out_dir/recordings/train/dkn_d{d}/{train.rrd (loss curves), rollout.rrd (test predictions)}. ``mode=evaluate`` recomputes the test
metrics from an existing checkpoint and prints them, writing nothing.
"""
from __future__ import annotations

import json
import logging
from pathlib import Path

import hydra
import numpy as np
import torch
from omegaconf import DictConfig

from ffsr import artifacts as A
from ffsr import data as D
from ffsr.config import DKNSettings, StageSettings, TrainModeSettings
from ffsr.io import atomic_dirs, write_json
from ffsr.learn.data import DKNData, DKNWindows
from ffsr.learn.dkn import DKN
from ffsr.learn.evaluate import dkn_metrics
from ffsr.learn.export import ExportedDKN
from ffsr.learn.fit import fit, seed_everything
from ffsr.plots import dkn_rollout
from ffsr.record import Recorder, rollout_blueprint, training_blueprint
from pipelines._app import preflight, settings, stage_main
from pipelines._train import concurrent_jobs

log = logging.getLogger(__name__)
X_COLS = D.THETA + D.DTHETA


def evaluate(dkn: DKN, splits: dict, s: DKNSettings, x_std: np.ndarray) -> dict:
    """Test metrics, plus the same RMSE on the training trajectories (the generalisation gap)."""
    m = dkn_metrics(dkn, DKNWindows.from_frame(splits["test"], s.eval_steps + 1), x_std)
    train = dkn_metrics(dkn, DKNWindows.from_frame(splits["train"], s.eval_steps + 1), x_std)
    m["train_rmse_multistep"] = train["test_rmse_multistep"]
    m["train_rmse_multistep_normalized"] = train["test_rmse_multistep_normalized"]
    return m


@torch.no_grad()
def rollout_traces(dkn: DKN, test, steps: int, n: int = 300):
    """First n steps of the first test trajectory: truth, steps-ahead predictions, one open-loop rollout."""
    traj = test[test.traj == test.traj.iloc[0]].iloc[:n]
    x = torch.as_tensor(traj[X_COLS].to_numpy().copy(), dtype=torch.float32)
    u = torch.as_tensor(traj[D.TORQUE].to_numpy().copy(), dtype=torch.float32)
    ahead = np.full((len(traj), 12), np.nan)
    starts = torch.arange(0, len(traj) - steps)
    rows = starts[:, None] + torch.arange(steps)
    ahead[steps:] = dkn.predict_x(x[starts], u[rows])[:, -1].double().numpy()
    open_loop = np.vstack([x[:1].double().numpy(), dkn.predict_x(x[:1], u[None, :-1])[0].double().numpy()])
    return traj.t.to_numpy(), x.double().numpy(), ahead, open_loop


def run(cfg: DictConfig) -> dict:
    stage, s, mode = settings(cfg, StageSettings, DKNSettings, TrainModeSettings)
    out, seed = Path(stage.out_dir), stage.seed
    splits, norm = A.load_dataset(out)
    x_mean, x_std = norm.arrays(X_COLS)
    _, u_std = norm.arrays(D.TORQUE)
    name = A.dkn_name(s.d)
    target = A.dkn_dir(out, s.d)
    if mode.mode == "evaluate":
        dkn = A.load_checkpoint(DKN, target / "model.ckpt", f"train_dkn dkn.d={s.d}")
        metrics = evaluate(dkn, splits, s, x_std)
        print(json.dumps(metrics, indent=2, sort_keys=True))
        return metrics

    seed_everything(seed)
    data = DKNData(splits, s.horizon, s.batch_size, seed)
    dkn = DKN(d=s.d, blocks=s.blocks, width=s.width, horizon=s.horizon, alpha1=s.alpha1, alpha2=s.alpha2, lr=s.lr,
              x_mean=x_mean.tolist(), x_scale=x_std.tolist(), u_scale=u_std.tolist(), weight_decay=s.weight_decay)
    with atomic_dirs(target, A.recordings_dir(out, "train", name)) as (stage_dir, rec_dir):
        res = fit(dkn, data, stage_dir, s, seed, name, concurrent_jobs())
        metrics = evaluate(res.module, splits, s, x_std)
        metrics.update(epochs=res.epochs, d=s.d, horizon=s.horizon,
                       parameters=sum(p.numel() for p in res.module.parameters()),
                       train_windows=len(data.windows["train"]), seed=seed)
        ExportedDKN.from_module(res.module).save(stage_dir / "dkn.npz")
        t, x_true, x_ahead, x_open = rollout_traces(res.module, splits["test"], s.eval_steps)
        dkn_rollout(stage_dir / "rollout.png", t, x_true, x_ahead, x_open, s.eval_steps,
                    f"DKN d={s.d}: {s.eval_steps}-step-ahead and open-loop prediction, test trajectory")
        with Recorder(rec_dir / "train.rrd", f"ffsr_train_{name}", training_blueprint(res.history)) as rec:
            rec.log_history(res.history)
        titles = {c: f"{c} [{'rad' if c in D.THETA else 'rad/s'}]" for c in X_COLS}
        with Recorder(rec_dir / "rollout.rrd", f"ffsr_rollout_{name}", rollout_blueprint(titles, s.eval_steps)) as rec:
            rec.log_rollout(t, X_COLS, x_true, x_ahead, x_open, s.eval_steps)
        write_json(stage_dir / "metrics.json", metrics)
    log.info("%s: test %d-step RMSE %.3g (physical), %.3g (normalised); %d epochs, %.0f s", name, s.eval_steps,
             metrics["test_rmse_multistep"], metrics["test_rmse_multistep_normalized"], metrics["epochs"],
             res.wall_time_s)
    return metrics


@hydra.main(version_base=None, config_path="../conf", config_name="train_dkn")
def main(cfg: DictConfig) -> None:
    stage_main(run, cfg)


if __name__ == "__main__":
    preflight("train_dkn")
    main()
