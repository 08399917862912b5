"""Every benchmark runs on a tiny budget and returns its result object (the numbers are the benchmark's
business, printed by `python -m pipelines.benchmark`; here only that they are measured and consistent)."""
import pytest

from ffsr.bench.control import bench_control
from ffsr.bench.learn import bench_learn
from ffsr.bench.loop import BETWEEN, PARTS, bench_loop
from ffsr.bench.sim import bench_sim
from ffsr.bench.train import bench_train
from ffsr.config import DENSettings, DKNSettings
from tests.conftest import TINY_DEN, TINY_DKN
from tests.stage_utils import group

pytestmark = pytest.mark.filterwarnings("ignore:.*(torch.jit.script|polish).*:DeprecationWarning")


def test_sim_bench_rows_per_batch(robot, plant):
    r = bench_sim(robot, plant.replace(substeps=2), 0.05, (1, 3))
    assert [row["batch"] for row in r.rows] == [1, 3] and "batch" in r.text()
    assert all(row["us_per_robot_substep"] > 0 and row["batched_aba_us"] > 0 for row in r.rows)


def test_learn_bench_checks_the_exports_against_their_modules(plant):
    den, dkn = group(DENSettings, "train_den", TINY_DEN), group(DKNSettings, "train_dkn", TINY_DKN)
    r = bench_learn(den, dkn, plant.theta0)
    assert len(r.rows) == 2 and all(row["export_us"] > 0 and row["speedup"] > 0 for row in r.rows)


def test_model_bench_times_each_made_model_and_names_the_stage_of_a_missing_one(data_out, dkn_out, plant):
    from ffsr.bench.learn import bench_models
    r = bench_models(data_out, ("linear", "dkn_d16", "dkn_d99_bz"), plant.theta0)
    rows = {row["model"]: row for row in r.rows}
    assert rows["linear"]["d"] == 12 and rows["dkn_d16"]["d"] == 16 and not rows["dkn_d16"]["state_dependent_B"]
    assert rows["dkn_d16"]["per_step_us"] == rows["dkn_d16"]["lift_us"] + rows["dkn_d16"]["input_matrix_us"] > 0
    assert rows["dkn_d99_bz"]["missing"] == "run the `train_dkn dkn=input_network dkn.d=99` stage first"


def test_train_bench_times_both_loaders(data_out):
    r = bench_train(group(DENSettings, "train_den", TINY_DEN), data_out, 1, 0)
    assert [row["loader"] for row in r.rows] == ["in-memory slices (ours)", "per-sample TensorDataset"]
    assert all(row["s_per_epoch"] > 0 for row in r.rows)
    (plain,) = r.more[0].rows
    assert plain["product"] == "64x32 @ 32x32" and plain["GFLOP/s"] > 0
    assert all(row["share_of_plain_product"] == pytest.approx(row["GFLOP/s"] / plain["GFLOP/s"]) for row in r.rows)


def test_an_epochs_flops_are_its_weight_matrices_multiply_adds_times_six():
    import torch

    from ffsr.bench.train import epoch_flops
    net = torch.nn.Sequential(torch.nn.Linear(10, 4), torch.nn.ELU(), torch.nn.Linear(4, 3))
    assert epoch_flops(net, 100) == 6.0 * (10 * 4 + 4 * 3) * 100   # biases are not products


def test_control_bench_times_every_controller_and_re_solves_tfo_mpcs_qps(setup, uncertain_plant, case1):
    r = bench_control(setup, uncertain_plant, case1, steps=30, n_cvxpy=3)
    assert [row["variant"] for row in r.rows] == ["tfo_mpc / osqp", "tfo_mpc / daqp", "dk_mpc / osqp",
                                                 "dk_mpc / daqp", "dk_fosmc", "exp_ctfosmc",
                                                 "tfo_mpc / daqp / adapt=rls", "tfo_mpc / osqp / adapt=rls",
                                                 "dk_mpc / daqp / adapt=rls", "dk_mpc / osqp / adapt=rls",
                                                 "tfo_mpc / daqp @ linear", "dk_mpc / daqp @ linear"]
    (qp,) = r.more
    exact = {row["formulation"]: row for row in qp.rows}
    assert exact["condensed, daqp (exact reference)"]["n"] == 30
    # the configured OSQP tolerance and the other formulations of the same QP agree with daqp on the run's QPs
    assert exact["condensed, OSQP eps 1e-08 + polish"]["max_err_Nm"] < 1e-5
    assert exact["uncondensed sparse, OSQP eps 1e-08 + polish"]["max_err_Nm"] < 1e-4
    assert exact["naive CVXPY -> OSQP, same tolerance"]["max_err_Nm"] < 1e-4


@pytest.fixture(scope="module")
def setup_with_bz(data_out, den_out, dkn_out, robot):
    """The tiny setup with a tiny state-dependent input matrix beside (dkn_d16_bz): the benchmark runs the MPCs on it."""
    from ffsr.cases import load_setup
    from ffsr.control.registry import ControllerSettings
    from ffsr.plugins import Plugins
    from pipelines import train_dkn
    from tests.stage_utils import compose_stage

    train_dkn.run(compose_stage("train_dkn", data_out, ["dkn=input_network", *TINY_DKN, "dkn.max_epochs=2"]))
    ctrl = group(ControllerSettings, "control_case1").replace(model="dkn_d16", jacobian="den_l3")
    return load_setup(data_out, robot, ctrl, Plugins(), extra_models=("dkn_d16_bz",))


@pytest.mark.slow
def test_loop_bench_splits_each_step_for_both_backends(setup_with_bz, uncertain_plant, case1):
    r = bench_loop(setup_with_bz, uncertain_plant, case1, steps=30, repeats=2)
    assert [(row["variant"], row["backend"]) for row in r.rows] == [
        (f"{m} @ dkn_d16", b) for m in ("tfo_mpc", "dk_mpc", "dk_fosmc") for b in ("numpy", "numba")] + [
        (f"{m} @ dkn_d16_bz", b) for m in ("tfo_mpc", "dk_mpc") for b in ("numpy", "numba")]
    for row in r.rows:
        if row["variant"].endswith("_bz"):   # its parts overlap: no between printed, and a note says why
            assert "between_us" not in row and "between_p99" not in row
            assert any(n.startswith("between: not printed for a state-dependent input matrix") for n in r.notes)
            continue
        assert row["step_us"] > 0 and row["plant_us"] > 0 and row["sim_s_per_wall_s"] > 0 and row["spread"] >= 0
        mpc = row["variant"].startswith(("dk_mpc", "tfo_mpc"))
        if row["backend"] == "numpy":
            assert row["Psi_us"] > 0 and (row["QP solve_us"] > 0) == mpc and row["kernel_us"] == 0
            assert not any(k.startswith("kernel:") for k in row)
        else:                  # the kernel holds Psi (and with daqp the solve): measured on their own, not subtracted
            assert row["kernel_us"] > 0 and row["Psi_us"] == 0 and row["kernel: Psi_us"] > 0
            assert (row["kernel: QP solve_us"] > 0) == mpc and row["QP solve_us"] == 0
        assert row["between_us"] >= 0 and row["between_p99"] >= 0          # every part inside the step's clock
        parts = sum(row[f"{p}_us"] for p in PARTS) + row["between_us"]
        assert parts == pytest.approx(row["profiled step_us"], rel=1e-9)
    between, first = r.more
    assert [row["controller"] for row in between.rows] == ["tfo_mpc", "dk_mpc", "dk_fosmc"]
    assert all(row[f"{k}_us"] > 0 for row in between.rows for k in BETWEEN)
    assert [row["first call"] for row in first.rows] == ["compile (empty cache)", "load (cache written)"]
    assert all(row["seconds"] > 0 for row in first.rows)


def test_loop_bench_rows_are_the_medians_of_the_clean_runs():
    from types import SimpleNamespace

    import numpy as np

    from ffsr.bench.loop import _runs_row
    runs = [(SimpleNamespace(controller_time=np.full((10, 1), t)), w) for t, w in ((1e-4, 0.03), (3e-4, 0.05),
                                                                                 (2e-4, 0.02))]
    row = _runs_row(runs, steps=10, dt=0.01)
    assert row["step_us"] == pytest.approx(200) and row["step_p99"] == pytest.approx(200)
    assert row["spread"] == pytest.approx((300 - 100) / 200)
    assert row["plant_us"] == pytest.approx(2900)   # (wall - 10 steps) / 10: 2900, 4700, 1800 us
    assert row["sim_s_per_wall_s"] == pytest.approx(0.1 / 0.03)
    assert "spread" not in _runs_row(runs[:1], steps=10, dt=0.01)


def test_cpu_steal_is_the_steal_ticks_share_of_the_busy_ones_and_silent_without_proc_stat(tmp_path):
    from ffsr.bench.result import CpuSteal
    stat = tmp_path / "stat"
    #                 user nice system idle iowait irq softirq steal guest
    stat.write_text("cpu  100 0 20 900 5 0 0 10 0 0\ncpu0 1 2 3\n")
    with CpuSteal(str(stat)) as steal:
        stat.write_text("cpu  160 0 30 1900 9 0 0 40 0 0\n")
    assert steal.share == pytest.approx(30 / (60 + 10 + 30))
    assert "30.0 % of the busy time" in steal.note()[0]
    with CpuSteal(str(tmp_path / "absent")) as none:
        pass
    assert none.share is None and none.note() == []
