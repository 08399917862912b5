"""`python -m pipelines.benchmark sim|learn|train|control|loop`: measured side by side in one run, printed as a
table. The measurements live in ffsr/bench/ (one module each, each returning a ``BenchResult``):

sim: simulator cost per robot and RK4 substep beside the bare pinocchio calls and the batched aba.
learn: batch-1 latency of Psi and lift from the numpy exports beside Lightning forward and TorchScript;
then lift and B(z) of every lifted model of benchmark.models under out_dir.
train: DEN epoch time, our in-memory batches beside a per-sample loader.
control: per-step latency of each controller (the MPCs per QP backend) over a case-1 run, the two MPCs on
every model of benchmark.models, then the QPs TFO-MPC met, re-solved by daqp (exact), OSQP at several
tolerances, naive CVXPY and the uncondensed sparse OSQP problem. Reads the models of controller.jacobian /
controller.model and benchmark.models under out_dir.
loop: the closed-loop step split into plant, lift, Psi, QP set-up, QP solve and glue (mean, p99) and the
simulated seconds per wall second, per controller (and the MPCs on every B(z) model of benchmark.models), the
numpy and the numba backend side by side (medians of benchmark.repeats interleaved runs); then the compiled step
back to back beside the same step after the plant's step, after as long a spin and after a cache flush; then the
compiled kernels' first call, compiled and from the cache.
Every benchmark ends with the CPU steal of the run (on Linux): the share of the machine other guests took.
"""
from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from ffsr.bench.result import BenchResult, CpuSteal
from ffsr.config import (
    BenchmarkSettings,
    CaseSettings,
    DENSettings,
    DKNSettings,
    PlantSettings,
    RobotParams,
    StageSettings,
)
from ffsr.control.registry import ControllerSettings
from pipelines._app import entry, launch, positional_to_override, settings
from pipelines._plugins import run_plugins


def measure(cfg: DictConfig) -> BenchResult:
    stage, b = settings(cfg, StageSettings, BenchmarkSettings)
    out = Path(stage.out_dir)
    if b.what in ("control", "loop"):
        from ffsr.bench.control import bench_control
        from ffsr.bench.loop import bench_loop
        from ffsr.cases import load_setup

        robot, plant, case, ctrl = settings(cfg, RobotParams, PlantSettings, CaseSettings, ControllerSettings)
        setup = load_setup(out, robot, ctrl, run_plugins(cfg), extra_models=b.models, models_key="benchmark.models")
        if b.what == "loop":
            return bench_loop(setup, plant, case, b.steps, b.repeats)
        return bench_control(setup, plant, case, b.steps)
    if b.what == "train":
        from ffsr.bench.train import bench_train
        return bench_train(settings(cfg, DENSettings), out, b.epochs, stage.seed)
    robot, plant = settings(cfg, RobotParams, PlantSettings)
    if b.what == "learn":
        from ffsr.bench.learn import bench_learn, bench_models
        result = bench_learn(*settings(cfg, DENSettings, DKNSettings), plant.theta0)
        result.more.append(bench_models(out, b.models, plant.theta0, run_plugins(cfg).models))
        return result
    from ffsr.bench.sim import bench_sim
    return bench_sim(robot, plant, b.seconds, b.batches)


def run(cfg: DictConfig) -> BenchResult:
    with CpuSteal() as steal:
        result = measure(cfg)
    result.notes += steal.note()
    print(result.text())
    return result


main = entry(run, "benchmark")


if __name__ == "__main__":
    positional_to_override("what")
    launch(main, "benchmark")
