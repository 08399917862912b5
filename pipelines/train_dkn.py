"""Stage `train_dkn`: the deep Koopman network of eqs. 17-19 (Table 4 ablation over dkn.d), and its
variants: other objectives, the state-dependent input matrix, no lifting (``dkn=state|input_network|
dmdc_multistep``, docs/learning.md).

Reads out_dir/dataset/; writes out_dir/models/<name>/ (``dkn.name``: dkn_d{d}[_<objective>][_bz][_<tag>], then
``_seed<k>`` with ``train.seed=k``, docs/seeds.md;
model.ckpt, dkn.npz, metrics.json with the lift's diagnostics, logs/,
rollout.png) and out_dir/recordings/train/dkn_d{d}/{train.rrd (loss curves), rollout.rrd (test predictions)}. ``mode=evaluate`` recomputes the test
metrics from an existing checkpoint and prints them, writing nothing.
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
from ffsr.config import ConfigError, DKNSettings, StageSettings, TrainModeSettings, TrainSeedSettings
from ffsr.io import atomic_dirs, write_json
from ffsr.learn.data import DKNData, DKNWindows
from ffsr.learn.dkn import DKN
from ffsr.learn.evaluate import dkn_metrics
from ffsr.learn.export import ExportedDKN
from ffsr.learn.fit import fit, seed_everything, training_seed
from ffsr.learn.input_blocks import input_blocks
from ffsr.learn.linear import LinearModel
from ffsr.plots import dkn_rollout
from ffsr.record import Recorder, rollout_blueprint, training_blueprint
from pipelines._app import entry, launch, settings
from pipelines._train import concurrent_jobs

log = logging.getLogger(__name__)
X_COLS = trajectory_data.THETA + trajectory_data.DTHETA


def evaluate(dkn: DKN, splits: dict, s: DKNSettings, x_std: np.ndarray) -> dict:
    """Test metrics, plus the same RMSE on the training trajectories (the generalisation gap) and on the
    validation ones (what a study selects on)."""
    m = dkn_metrics(dkn, DKNWindows.from_frame(splits["test"], s.eval_steps + 1), x_std)
    for split in ("train", "val"):
        other = dkn_metrics(dkn, DKNWindows.from_frame(splits[split], s.eval_steps + 1), x_std)
        m[f"{split}_rmse_multistep"] = other["test_rmse_multistep"]
        m[f"{split}_rmse_multistep_normalized"] = other["test_rmse_multistep_normalized"]
    return m


@torch.no_grad()
def rollout_traces(dkn: DKN, test, steps: int, n: int = 300):
    """First n steps of the first test trajectory: truth, steps-ahead predictions, one open-loop rollout."""
    traj = test[test.traj == test.traj.iloc[0]].iloc[:n]
    x = torch.as_tensor(traj[X_COLS].to_numpy().copy(), dtype=torch.float32)
    u = torch.as_tensor(traj[trajectory_data.TORQUE].to_numpy().copy(), dtype=torch.float32)
    ahead = np.full((len(traj), 12), np.nan)
    starts = torch.arange(0, len(traj) - steps)
    rows = starts[:, None] + torch.arange(steps)
    ahead[steps:] = dkn.predict_x(x[starts], u[rows])[:, -1].double().numpy()
    open_loop = np.vstack([x[:1].double().numpy(), dkn.predict_x(x[:1], u[None, :-1])[0].double().numpy()])
    return traj.t.to_numpy(), x.double().numpy(), ahead, open_loop


def check_windows(splits: dict, s: DKNSettings) -> None:
    """One line when the loss horizon or the test metric's steps do not fit in a split's trajectories."""
    for name, length, key in (("train", s.horizon + 1, "horizon"), ("val", s.horizon + 1, "horizon"),
                              ("test", s.eval_steps + 1, "eval_steps")):
        longest = trajectory_data.longest_trajectory(splits[name])
        if length > longest:
            raise ConfigError(f"{s.key(key)}: {length - 1} steps do not fit in the {name} split's trajectories "
                              f"(the longest has {longest} rows: at most {longest - 1})")


def run(cfg: DictConfig) -> dict:
    stage, s, mode, tr = settings(cfg, StageSettings, DKNSettings, TrainModeSettings, TrainSeedSettings)
    out, seed = Path(stage.out_dir), training_seed(stage.seed, tr.seed)
    splits, norm = artifacts.load_dataset(out)
    check_windows(splits, s)
    x_mean, x_std = norm.arrays(X_COLS)
    _, u_std = norm.arrays(trajectory_data.TORQUE)
    name = artifacts.seeded(s.name, tr.seed)
    target = artifacts.model_dir(out, name)
    if mode.mode == "evaluate":
        dkn = artifacts.load_checkpoint(DKN, target / "model.ckpt", f"train_dkn (the settings of {name})"
                                + (f" train.seed={tr.seed}" if tr.seed else ""))
        metrics = evaluate(dkn, splits, s, x_std)
        print(json.dumps(metrics, indent=2, sort_keys=True))
        return metrics

    seed_everything(seed)
    data = DKNData(splits, s.horizon, s.batch_size, seed)
    dkn = DKN(d=s.d, blocks=s.blocks, width=s.width, horizon=s.horizon, alpha1=s.alpha1, alpha2=s.alpha2, lr=s.lr,
              x_mean=x_mean.tolist(), x_scale=x_std.tolist(), u_scale=u_std.tolist(), weight_decay=s.weight_decay,
              objective=s.objective, discount=s.discount, activation=s.activation, input=s.input,
              input_width=s.input_width, schedule=s.schedule, max_epochs=s.max_epochs)
    linear = LinearModel.fit(splits["train"])       # the start, the units of B and the reference of its blocks
    if s.input_rows == "dmdc":
        dkn.rows_from(linear.B)
    if s.init == "dmdc":
        dkn.init_from(linear.A, linear.B)
    with atomic_dirs(target, artifacts.recordings_dir(out, "train", name)) as (stage_dir, rec_dir):
        res = fit(dkn, data, stage_dir, s, seed, name, concurrent_jobs(), monitor=s.monitor)
        metrics = evaluate(res.module, splits, s, x_std)
        test_x = torch.as_tensor(splits["test"][X_COLS].to_numpy().copy(), dtype=torch.float32)
        exported = ExportedDKN.from_module(res.module)
        metrics.update({f"cb_{k}": v for k, v in input_blocks(exported.C @ exported.B, linear.B).items()})
        metrics.update(epochs=res.epochs, d=s.d, horizon=s.horizon, objective=s.objective, input=s.input,
                       parameters=sum(p.numel() for p in res.module.parameters()),
                       train_windows=len(data.windows["train"]), seed=seed,
                       **({"train_seed": tr.seed} if tr.seed else {}),
                       **res.module.lift_diagnostics(test_x))
        exported.save(stage_dir / "dkn.npz")
        t, x_true, x_ahead, x_open = rollout_traces(res.module, splits["test"], s.eval_steps)
        dkn_rollout(stage_dir / "rollout.png", t, x_true, x_ahead, x_open, s.eval_steps,
                    f"{name}: {s.eval_steps}-step-ahead and open-loop prediction, test trajectory")
        with Recorder(rec_dir / "train.rrd", f"ffsr_train_{name}", training_blueprint(res.history)) as rec:
            rec.log_history(res.history)
        titles = {c: f"{c} [{'rad' if c in trajectory_data.THETA else 'rad/s'}]" for c in X_COLS}
        with Recorder(rec_dir / "rollout.rrd", f"ffsr_rollout_{name}", rollout_blueprint(titles, s.eval_steps)) as rec:
            rec.log_rollout(t, X_COLS, x_true, x_ahead, x_open, s.eval_steps)
        write_json(stage_dir / "metrics.json", metrics)
    log.info("%s: test %d-step RMSE %.3g (physical), %.3g (normalised); %d epochs, %.0f s", name, s.eval_steps,
             metrics["test_rmse_multistep"], metrics["test_rmse_multistep_normalized"], metrics["epochs"],
             res.wall_time_s)
    return metrics


main = entry(run, "train_dkn")


if __name__ == "__main__":
    launch(main, "train_dkn")
