"""DEN and DKN stages on a tiny dataset: loss drops, metrics recompute from the checkpoint, exports match."""
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch

from ffsr import data
from ffsr.config import ConfigError
from ffsr.learn.data import DKNWindows, ShuffledBatches, window_starts
from ffsr.learn.den import DEN
from ffsr.learn.dkn import DKN
from ffsr.learn.export import ExportedDEN, ExportedDKN
from ffsr.record import blueprint_views, entity_paths, verify
from pipelines import tables, train_den, train_dkn
from tests.conftest import TINY_DEN, TINY_DKN
from tests.stage_utils import compose_stage, run_cli, whole_report


def test_window_starts_stay_in_one_trajectory():
    traj = np.array([0, 0, 0, 1, 1, 1, 1])
    assert window_starts(traj, 3).tolist() == [0, 3, 4]


def test_shuffled_batches_cover_each_row_once_and_reshuffle():
    ds = ShuffledBatches(10, 4, lambda idx: idx, seed=0)
    e1 = torch.cat(list(ds))
    e2 = torch.cat(list(ds))
    assert sorted(e1.tolist()) == list(range(10)) and not torch.equal(e1, e2) and len(ds) == 3


def test_den_trains_and_writes_everything(den_out):
    d, m = den_out
    for f in ("model.ckpt", "den.npz", "metrics.json", "prediction.png", "logs/metrics.csv"):
        assert (d / f).is_file(), f
    log = pd.read_csv(d / "logs" / "metrics.csv")
    train = log["train/loss"].dropna().to_numpy()
    assert train[-1] < 0.5 * train[0]
    saved = json.loads((d / "metrics.json").read_text())
    for k in ("test_rmse_one_step", "analytic_rmse_one_step", "psi_rel_frobenius_error"):
        assert np.isfinite(saved[k]) and saved[k] > 0
    assert "wall_time_s" not in saved   # a wall clock in a tracked file changes it on every rerun
    assert saved["analytic_rmse_one_step"] < saved["test_rmse_one_step"]  # the floor is a floor
    assert saved["epochs"] == 6


def test_den_metrics_recompute_from_checkpoint(den_out, data_out):
    d, m = den_out
    again = train_den.run(compose_stage("train_den", data_out, [*TINY_DEN, "mode=evaluate"]))
    saved = json.loads((d / "metrics.json").read_text())
    for k in ("test_rmse_one_step", "analytic_rmse_one_step", "psi_rel_frobenius_error", "val_rmse_one_step"):
        assert again[k] == pytest.approx(saved[k], rel=1e-6)


def test_den_export_matches_module(den_out):
    d, _ = den_out
    den = DEN.load_from_checkpoint(d / "model.ckpt").eval()
    exp = ExportedDEN.load(d / "den.npz")
    rng = np.random.default_rng(0)
    for _ in range(5):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        theta = rng.uniform(-3, 3, 6)
        ref = den(torch.as_tensor(np.concatenate([quat, theta]), dtype=torch.float32)[None])[0].detach().numpy()
        assert np.allclose(exp.psi(quat, theta), ref, atol=1e-5)


def test_dkn_trains_and_recomputes(dkn_out, data_out):
    d, m = dkn_out
    log = pd.read_csv(d / "logs" / "metrics.csv")
    train = log["train/loss"].dropna().to_numpy()
    assert train[-1] < train[0]
    saved = json.loads((d / "metrics.json").read_text())
    assert all(np.isfinite(saved[k]) for k in ("test_rmse_multistep", "test_rmse_multistep_normalized"))
    again = train_dkn.run(compose_stage("train_dkn", data_out, [*TINY_DKN, "mode=evaluate"]))
    assert again["test_rmse_multistep"] == pytest.approx(saved["test_rmse_multistep"], rel=1e-6)
    assert (d / "rollout.png").is_file()


def test_dkn_export_is_the_same_linear_model_in_physical_units(dkn_out, data_out):
    d, _ = dkn_out
    dkn = DKN.load_from_checkpoint(d / "model.ckpt").eval()
    exp = ExportedDKN.load(d / "dkn.npz")
    test = pd.read_parquet(data_out / "dataset" / "test.parquet")
    x, u = DKNWindows.from_frame(test, 11).batch(torch.arange(3))
    with torch.no_grad():
        ref = dkn.predict_x(x[:, 0], u).double().numpy()
    for b in range(3):
        z = exp.lift(x[b, 0].double().numpy())
        assert np.allclose(exp.C @ z, x[b, 0].double().numpy())
        for i in range(10):
            z = exp.A @ z + exp.B @ u[b, i].double().numpy()
            assert np.allclose(exp.C @ z, ref[b, i], atol=1e-4 * (1 + np.abs(ref[b, i]).max()))


def test_training_is_deterministic(data_out, den_out, tmp_path):
    """The README's promise: training reruns in another folder to the same bytes in every file it writes (the
    checkpoint included: it holds no path of the machine or of the stage's staging folder)."""
    import shutil

    shutil.copytree(data_out / "dataset", tmp_path / "dataset")
    train_den.run(compose_stage("train_den", tmp_path, TINY_DEN))
    again = tmp_path / "models" / "den_l3"
    files = sorted(f.relative_to(den_out[0]) for f in den_out[0].rglob("*") if f.is_file())
    assert Path("model.ckpt") in files and Path("logs/metrics.csv") in files
    assert files == sorted(f.relative_to(again) for f in again.rglob("*") if f.is_file())
    for f in files:
        assert (again / f).read_bytes() == (den_out[0] / f).read_bytes(), f
    state = torch.load(again / "model.ckpt", map_location="cpu", weights_only=True)
    assert str(tmp_path) not in repr(state) and ".tmp-" not in repr(state)


def test_the_robot_group_reaches_the_den_stages_analytic_floor(den_out, data_out):
    """train_den composes `robot`, and its analytic J_g floor is computed on that robot: a heavier base
    changes the floor (mode=evaluate recomputes the metrics and writes nothing)."""
    import math

    base = train_den.run(compose_stage("train_den", data_out, [*TINY_DEN, "mode=evaluate"]))
    heavy = train_den.run(compose_stage("train_den", data_out, [*TINY_DEN, "mode=evaluate", "robot.base.mass=80"]))
    assert base["test_rmse_one_step"] == heavy["test_rmse_one_step"]   # the DEN itself does not change
    assert not math.isclose(base["analytic_rmse_one_step"], heavy["analytic_rmse_one_step"], rel_tol=1e-3)


def test_recordings_have_loss_curves(den_out, dkn_out, data_out):
    rec = data_out / "recordings" / "train"
    verify(rec / "den_l3" / "train.rrd")
    verify(rec / "dkn_d16" / "train.rrd")
    assert "/signals/train_loss" in entity_paths(rec / "den_l3" / "train.rrd")
    assert {"/signals/val_loss", "/signals/train_state"} <= entity_paths(rec / "dkn_d16" / "train.rrd")
    assert ("TimeSeries", "loss (train, val) per epoch", "/signals") in blueprint_views(rec / "dkn_d16" / "train.rrd")
    verify(rec / "dkn_d16" / "rollout.rrd")   # the test trajectory, one plot per state
    views = blueprint_views(rec / "dkn_d16" / "rollout.rrd")
    assert {o for _, _, o in views} == {f"/signals/rollout/{c}" for c in data.THETA + data.DTHETA}


def test_tables_put_paper_values_beside_ours(data_out, den_out, dkn_out, mc_out, prediction_out, tmp_path):
    from tests.stage_utils import inputs_only

    work = inputs_only(data_out, tmp_path / "out", ("dataset", "models", "monte_carlo", "prediction"))
    train_den.run(compose_stage("train_den", work, [*TINY_DEN, "den.hidden_layers=1"]))
    res = tables.run(compose_stage("tables", work, [
        "tables.den_layers=[1,3]", "tables.dkn_dims=[16]", "+tables.paper_table4.16=0.1", "tables.cases=[]",
        "tables.dkn_second=multistep", "train.seeds=[]"]))
    t3 = pd.read_csv(work / "tables" / "table3_den.csv")
    t4 = pd.read_csv(work / "tables" / "table4_dkn.csv")
    assert list(t3.l) == [1, 3] and list(t3.rmse_paper_m) == [9.87e-5, 6.65e-5]
    assert t4.rmse_ours.iloc[0] == pytest.approx(res["table4"][0]["rmse_ours"])
    assert np.isfinite(t4.dmdc_rmse.iloc[0])
    assert list(t4.rmse_paper) == [0.1]
    assert "Analytic generalized-Jacobian floor" in (work / "tables" / "report.md").read_text()
    # every Monte Carlo claim under the default and DK-FOSMC's other reading (the tiny study ran it), with its verdict
    readings = pd.read_csv(work / "tables" / "claims_over_readings.csv")
    names = {"default", "dk_fosmc[dk_form=discrete]", "success<=0.5cm", "success<=2cm"}
    assert names | {"verdict"} <= set(readings.columns) and len(readings) == 9
    claims = json.loads((work / "claims.json").read_text())
    mc = {k: v for k, v in claims.items() if k.startswith("monte_carlo/")}
    assert mc and all(set(v["readings"]) == names and v["verdict"] for v in mc.values())
    assert "under every reading" in whole_report(work)
    with pytest.raises(ConfigError, match=r"^tables\.paper_table4: no paper value for \[16\]"):
        tables.run(compose_stage("tables", work, ["tables.den_layers=[1,3]", "tables.dkn_dims=[16]",
                                                      "tables.cases=[]", "train.seeds=[]"]))


@pytest.mark.slow
def test_cli_missing_dataset(tmp_path):
    """Through the real command line of a training stage (the in-process table: tests/test_reliability.py)."""
    res = run_cli("pipelines.train_den", f"out_dir={tmp_path}")
    assert res.returncode == 2 and "run the `dataset` stage first" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "models").exists()


@pytest.mark.slow
def test_multirun_sweep_trains_each_model(tmp_path, data_out):
    import shutil

    shutil.copytree(data_out / "dataset", tmp_path / "dataset")
    res = run_cli("pipelines.train_den", "-m", f"out_dir={tmp_path}", "den.hidden_layers=1,2", *TINY_DEN,
                  "den.max_epochs=2")
    assert res.returncode == 0, res.stderr[-2000:]
    for l in (1, 2):
        assert json.loads((tmp_path / "models" / f"den_l{l}" / "metrics.json").read_text())["hidden_layers"] == l


class _RunsCode:
    """Unpickling this calls a function of our choosing: what a malicious checkpoint would do."""

    def __reduce__(self):
        return (Path.touch, (Path(_RunsCode.marker),))


def test_an_export_holding_objects_is_refused(dkn_out, tmp_path):
    """Exports load with allow_pickle=False: an .npz whose arrays hold Python objects is refused, one line."""
    from ffsr.io import InputDataError
    from ffsr.learn.export import load_dkn

    _RunsCode.marker = str(tmp_path / "pwned")
    z = dict(np.load(dkn_out[0] / "dkn.npz"))
    z["A"] = np.array([_RunsCode()], dtype=object)
    (tmp_path / "models" / "dkn_d16").mkdir(parents=True)
    np.savez(tmp_path / "models" / "dkn_d16" / "dkn.npz", **z)
    with pytest.raises(InputDataError, match="not a readable DKN export .*allow_pickle"):
        load_dkn(tmp_path, 16)
    assert not (tmp_path / "pwned").exists()


def test_a_checkpoint_that_would_run_code_is_refused(den_out, tmp_path):
    import torch

    from ffsr import artifacts
    from ffsr.io import InputDataError
    from ffsr.learn.den import DEN

    _RunsCode.marker = str(tmp_path / "pwned")
    ckpt = torch.load(den_out[0] / "model.ckpt", map_location="cpu", weights_only=True)
    ckpt["hyper_parameters"]["payload"] = _RunsCode()
    bad = tmp_path / "model.ckpt"
    torch.save(ckpt, bad)
    with pytest.raises(InputDataError, match="not a readable checkpoint"):
        artifacts.load_checkpoint(DEN, bad, "train_den")
    assert not (tmp_path / "pwned").exists()
    assert artifacts.load_checkpoint(DEN, den_out[0] / "model.ckpt", "train_den") is not None   # an honest one loads
