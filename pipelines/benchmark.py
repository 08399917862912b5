"""`python -m pipelines.benchmark sim|learn|train|control`: measured side by side in one run, printed as a table.

sim: simulator cost per robot and RK4 substep, and the real-time factor per core at the configured
substep (sim.dt / sim.substeps), beside the bare pinocchio calls one substep needs (4 aba + 1
integrate, called from Python) and the batched aba alone. One process, one thread.

learn: batch-1 latency of Psi (DEN) and z = [x; Phi(x)] (DKN) from the plain-numpy exports the
controllers use, beside the LightningModule's own forward (torch eager, no_grad) and TorchScript.
Freshly initialised networks of the configured sizes: latency does not depend on the weights.

train: wall time of Lightning DEN training epochs on out_dir/dataset with our in-memory
``ShuffledBatches`` beside a per-sample ``TensorDataset`` DataLoader (shuffle=True), same model,
batch size, thread count and seed.

control: per-step latency of each controller over a case-1 run (>= 2000 steps, gc off), per QP backend,
beside the plant's own time per simulated second; then the QPs TFO-MPC met, re-solved by daqp (exact),
OSQP at several tolerances, naive CVXPY and the uncondensed sparse OSQP problem (ffsr/control/benchmark.py).
Reads the DEN/DKN exports of controller.den_layers / controller.dkn_d under out_dir.
"""
from __future__ import annotations

import time
from pathlib import Path
from typing import Callable

import hydra
import numpy as np
import pinocchio as pin
from omegaconf import DictConfig

from ffsr import artifacts as A
from ffsr.config import (BenchmarkSettings, CaseSettings, ControllerSettings, DENSettings, DKNSettings,
                         PlantSettings, RobotParams, StageSettings)
from ffsr.robot import build_model, neutral
from ffsr.sim import Simulator
from pipelines._app import preflight, positional_to_override, settings, stage_main


def _best_of(fn: Callable[[], None], repeats: int = 3) -> float:
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def bench_sim(robot: RobotParams, sim_s: PlantSettings, seconds: float, batches: tuple[int, ...]) -> list[dict]:
    h = sim_s.dt / sim_s.substeps
    steps = max(1, int(round(seconds / sim_s.dt)))
    model = build_model(robot)
    data = model.createData()
    rng = np.random.default_rng(0)
    q, v, tau = neutral(model, sim_s.theta0), rng.normal(size=12) * 0.1, rng.normal(size=12)
    n_sub = steps * sim_s.substeps

    def bare():
        for _ in range(n_sub):
            for _ in range(4):
                pin.aba(model, data, q, v, tau)
            pin.integrate(model, q, v * h)

    t_bare = _best_of(bare) / n_sub
    rows = []
    for B in batches:
        sim = Simulator(robot, sim_s, batch=B)
        sim.reset(dtheta=rng.uniform(-1, 1, (B, 6)))
        u = rng.uniform(-1, 1, (B, 6))

        def ours():
            for _ in range(steps):
                sim.step(u)

        t_ours = _best_of(ours) / (n_sub * B)
        pool = pin.ModelPool(model, B)
        Q, V, T = np.tile(q[:, None], (1, B)), np.tile(v[:, None], (1, B)), np.tile(tau[:, None], (1, B))
        t_aba = _best_of(lambda: [pin.abaInParallel(1, pool, Q, V, T) for _ in range(4 * 200)]) / (200 * B)
        rows.append({"batch": B, "us_per_robot_substep": t_ours * 1e6, "realtime_factor": h / t_ours,
                     "bare_python_us": t_bare * 1e6, "bare_rtf": h / t_bare,
                     "batched_aba_us": t_aba * 1e6, "ours_over_bare": t_ours / t_bare})
    return rows


def _per_call_us(fn: Callable[[], object], n: int = 2000) -> float:
    fn()
    return _best_of(lambda: [fn() for _ in range(n)]) / n * 1e6


def bench_learn(den_s: DENSettings, dkn_s: DKNSettings, theta0: np.ndarray) -> list[dict]:
    import torch

    from ffsr.learn.den import DEN
    from ffsr.learn.dkn import DKN
    from ffsr.learn.export import ExportedDEN, ExportedDKN

    torch.set_num_threads(1)
    den = DEN(hidden_layers=den_s.hidden_layers, width=den_s.width, lr=den_s.lr, dt=0.01, in_mean=[0.0] * 10,
              in_std=[1.0] * 10, weight_decay=den_s.weight_decay).eval()
    dkn = DKN(d=dkn_s.d, blocks=dkn_s.blocks, width=dkn_s.width, horizon=dkn_s.horizon, alpha1=dkn_s.alpha1,
              alpha2=dkn_s.alpha2, lr=dkn_s.lr, x_mean=[0.0] * 12, x_scale=[1.0] * 12, u_scale=[1.0] * 6,
              weight_decay=dkn_s.weight_decay).eval()
    e_den, e_dkn = ExportedDEN.from_module(den), ExportedDKN.from_module(dkn)
    quat, theta = np.array([0.0, 0.0, 0.0, 1.0]), np.array(theta0)
    x = np.concatenate([theta, np.full(6, 0.1)])
    inp_t = torch.as_tensor(np.concatenate([quat, theta]), dtype=torch.float32)[None]
    x_t = torch.as_tensor(x, dtype=torch.float32)[None]
    assert np.allclose(e_den.psi(quat, theta), den(inp_t)[0].detach().numpy(), atol=1e-5)
    assert np.allclose(e_dkn.lift(x)[12:], dkn.lift(x_t)[0, 12:].detach().numpy(), atol=1e-5)
    ts_den, ts_enc = torch.jit.script(den.net), torch.jit.script(dkn.encoder)
    rows = []
    with torch.no_grad():
        for name, ours, eager, script in (
                (f"DEN Psi (l={den_s.hidden_layers}, width {den_s.width})", lambda: e_den.psi(quat, theta),
                 lambda: den(inp_t), lambda: ts_den(inp_t)),
                (f"DKN lift (d={dkn_s.d}, {dkn_s.blocks} blocks of {dkn_s.width})", lambda: e_dkn.lift(x),
                 lambda: dkn.lift(x_t), lambda: ts_enc(x_t))):
            t_ours, t_eager, t_script = _per_call_us(ours), _per_call_us(eager), _per_call_us(script)
            rows.append({"what": name, "export_us": t_ours, "lightning_forward_us": t_eager,
                         "torchscript_us": t_script, "speedup": t_eager / t_ours})
    return rows


def bench_train(den_s: DENSettings, out: Path, epochs: int, seed: int) -> list[dict]:
    import lightning as L
    import torch
    from torch.utils.data import DataLoader, TensorDataset

    from ffsr import data as D
    from ffsr.learn.data import DENData, control_period
    from ffsr.learn.den import DEN
    splits, norm = A.load_dataset(out)
    mean, std = norm.arrays(D.BASE_QUAT + D.THETA)
    ours = DENData(splits, den_s.batch_size, seed)

    class PerSample(L.LightningDataModule):
        def train_dataloader(self):
            return DataLoader(TensorDataset(*ours.arrays["train"].all()), batch_size=den_s.batch_size,
                              shuffle=True, generator=torch.Generator().manual_seed(seed))

        def val_dataloader(self):
            return ours.val_dataloader()

    torch.set_num_threads(den_s.threads or 1)
    rows = []
    for name, dm in (("in-memory slices (ours)", ours), ("per-sample TensorDataset", PerSample())):
        L.seed_everything(seed, verbose=False)
        den = DEN(hidden_layers=den_s.hidden_layers, width=den_s.width, lr=den_s.lr,
                  dt=control_period(splits["train"]), in_mean=mean.tolist(), in_std=std.tolist(),
                  weight_decay=den_s.weight_decay)
        trainer = L.Trainer(max_epochs=epochs, accelerator="cpu", devices=1, logger=False,
                            enable_checkpointing=False, enable_progress_bar=False, enable_model_summary=False,
                            num_sanity_val_steps=0)
        t = time.perf_counter()
        trainer.fit(den, datamodule=dm)
        rows.append({"loader": name, "s_per_epoch": (time.perf_counter() - t) / epochs})
    for r in rows:
        r["ratio_to_ours"] = r["s_per_epoch"] / rows[0]["s_per_epoch"]
    return rows


def run(cfg: DictConfig) -> list[dict]:
    stage, b = settings(cfg, StageSettings, BenchmarkSettings)
    if b.what == "control":
        return bench_control(cfg, Path(stage.out_dir), b.steps)
    if b.what == "train":
        rows = bench_train(settings(cfg, DENSettings), Path(stage.out_dir), b.epochs, stage.seed)
        print(f"DEN training (Lightning), {b.epochs} epochs each, seconds per epoch")
        for r in rows:
            print(f"{r['loader']:<28} {r['s_per_epoch']:>8.2f} s/epoch {r['ratio_to_ours']:>6.2f}x")
        return rows
    robot, sim_s = settings(cfg, RobotParams, PlantSettings)
    if b.what == "learn":
        rows = bench_learn(*settings(cfg, DENSettings, DKNSettings), sim_s.theta0)
        print("batch-1 inference, one thread [us per call]")
        print(f"{'network':<42} {'numpy export':>12} {'Lightning forward':>18} {'TorchScript':>12} {'speed-up':>9}")
        for r in rows:
            print(f"{r['what']:<42} {r['export_us']:>12.1f} {r['lightning_forward_us']:>18.1f} "
                  f"{r['torchscript_us']:>12.1f} {r['speedup']:>8.2f}x")
        return rows
    rows = bench_sim(robot, sim_s, b.seconds, b.batches)
    h_ms = sim_s.dt / sim_s.substeps * 1e3
    print(f"simulator, RK4 substep {h_ms:g} ms, one core (real-time factor = simulated / wall time)")
    print(f"{'batch':>5} {'ours us/robot/substep':>22} {'ours RTF':>9} {'bare 4 aba+integrate us':>24} "
          f"{'bare RTF':>9} {'4 batched aba us':>17} {'ours/bare':>9}")
    for r in rows:
        print(f"{r['batch']:>5} {r['us_per_robot_substep']:>22.2f} {r['realtime_factor']:>9.1f} "
              f"{r['bare_python_us']:>24.2f} {r['bare_rtf']:>9.1f} {r['batched_aba_us']:>17.2f} "
              f"{r['ours_over_bare']:>9.2f}")
    return rows


def _print_rows(title: str, rows: list[dict], first: str) -> None:
    print(title)
    cols = list(dict.fromkeys(k for r in rows for k in r if k != first))
    print(f"{first:<48}" + "".join(f"{c:>16}" for c in cols))
    for r in rows:
        cells = "".join(f"{r[c]:>16.4g}" if isinstance(r.get(c), float) else f"{str(r.get(c, '')):>16}"
                        for c in cols)
        print(f"{r[first]:<48}" + cells)


def bench_control(cfg: DictConfig, out: Path, steps: int) -> dict:
    from ffsr.control import benchmark as CB
    from ffsr.control.factory import ControlModels, build_controller
    from ffsr.learn.export import load_den, load_dkn

    robot, plant, case, ctrl = settings(cfg, RobotParams, PlantSettings, CaseSettings, ControllerSettings)
    models = ControlModels(robot, load_den(out, ctrl.den_layers), load_dkn(out, ctrl.dkn_d))
    variants = [(f"{m} / {qp}", m, ctrl.replace(qp_solver=qp)) for m in ("tfo_mpc", "dk_mpc")
                for qp in ("osqp", "daqp")] + [(m, m, ctrl) for m in ("dk_fosmc", "exp_ctfosmc")]
    rows, captured = CB.controller_latency(robot, plant, case, lambda m, s: build_controller(m, models, s, plant),
                                           variants, steps)
    _print_rows(f"controller step on case {case.id}, {steps} steps, gc off [ms per step; s per simulated s]",
                rows, "variant")
    c, z0s, rs = captured["tfo_mpc / daqp"]
    qp_rows = CB.qp_formulations(c, z0s, rs, n_cvxpy=min(300, len(z0s)))
    print()
    _print_rows(f"TFO-MPC's {len(z0s)} QPs of that run ({c.mpc.layout.size} variables), then 500 at random "
                "states; per solve [ms]; max |U - exact| [N m]", qp_rows, "formulation")
    return {"controllers": rows, "qp": qp_rows}


@hydra.main(version_base=None, config_path="../conf", config_name="benchmark")
def main(cfg: DictConfig) -> None:
    stage_main(run, cfg)


if __name__ == "__main__":
    positional_to_override("what")
    preflight("benchmark")
    main()
