"""simulate -> dataset end to end on tiny configs, reproducibility, recordings, and bad input."""
import json

import numpy as np
import pandas as pd
import pytest

from ffsr import data
from ffsr.record import blueprint_views, entity_paths, verify
from pipelines import dataset, simulate
from tests.stage_utils import TINY_SIM, compose_stage, run_cli, run_stage


@pytest.fixture(scope="module")
def sim_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("out")
    simulate.run(compose_stage("simulate", out, TINY_SIM))
    return out


def test_simulate_writes_schema_and_summary(sim_out):
    df = pd.read_parquet(sim_out / "sim" / "trajectories.parquet")
    assert len(df) == 4 * 120 and sorted(df.traj.unique()) == [0, 1, 2, 3]
    assert np.allclose(np.linalg.norm(df[data.BASE_QUAT].to_numpy(), axis=1), 1.0)
    s = json.loads((sim_out / "sim" / "summary.json").read_text())
    assert s["max_linear_momentum_Ns"] < 1e-9 and s["max_angular_momentum_Nms"] < 1e-9
    assert 0 < s["jacobian_floor_rmse_m"] < 1e-4 and "wall_time_s" not in s and len(s["config_hash"]) == 16
    assert (sim_out / "robot" / "ffsr6.urdf").is_file()
    assert not [p for p in sim_out.rglob(".*tmp-*")]


def test_same_seed_same_bytes_other_seed_differs(sim_out, tmp_path):
    simulate.run(compose_stage("simulate", tmp_path / "a", TINY_SIM))
    simulate.run(compose_stage("simulate", tmp_path / "b", [*TINY_SIM, "seed=1"]))
    ref = (sim_out / "sim" / "trajectories.parquet").read_bytes()
    assert (tmp_path / "a" / "sim" / "trajectories.parquet").read_bytes() == ref
    assert (tmp_path / "b" / "sim" / "trajectories.parquet").read_bytes() != ref


def test_the_worker_count_changes_no_byte_of_the_simulate_stage(sim_out, tmp_path):
    """One process or two: the same trajectories, summary and robot, byte for byte (the count is how it ran, not what
    it computed; `python -m pipelines.check` behind an emulator runs the stage in one process)."""
    simulate.run(compose_stage("simulate", tmp_path, [*TINY_SIM, "sim.excitation.workers=2", "record.enabled=false"]))
    for f in ("sim/trajectories.parquet", "sim/summary.json", "robot/ffsr6.urdf"):
        assert (tmp_path / f).read_bytes() == (sim_out / f).read_bytes(), f


def test_recording_verifies_and_has_entities(sim_out):
    path = sim_out / "recordings" / "simulate" / "traj000.rrd"
    verify(path)
    paths = entity_paths(path)
    for e in ("/transforms", "/world/ee_path", "/signals/theta", "/signals/torque", "/signals/base_omega",
              "/signals/momentum"):
        assert e in paths
    assert any(p.startswith("/ffsr6/visual_geometries/link6") for p in paths)
    views = blueprint_views(path)
    assert ("3D", "random-motion trajectory 0", "/") in views
    assert {o for k, _, o in views if k == "TimeSeries"} == {"/signals/theta", "/signals/dtheta", "/signals/torque",
                                                            "/signals/momentum"}


def test_dataset_splits_by_trajectory(sim_out):
    stats = dataset.run(compose_stage("dataset", sim_out))
    parts = {n: pd.read_parquet(sim_out / "dataset" / f"{n}.parquet") for n in data.SPLITS}
    ids = {n: set(p.traj.unique()) for n, p in parts.items()}
    assert ids["train"].isdisjoint(ids["val"]) and ids["train"].isdisjoint(ids["test"])
    assert ids["val"].isdisjoint(ids["test"]) and set().union(*ids.values()) == {0, 1, 2, 3}
    assert sum(len(p) for p in parts.values()) == 4 * 120
    mean = stats["normalization"]["mean"]["theta2"]
    assert mean == pytest.approx(parts["train"].theta2.mean())


def test_dataset_takes_a_users_parquet_and_names_missing_columns(sim_out, tmp_path):
    raw = pd.read_parquet(sim_out / "sim" / "trajectories.parquet")
    own = tmp_path / "robot_logs.parquet"
    raw.to_parquet(own)
    stats = dataset.run(compose_stage("dataset", tmp_path / "o", [f"dataset.source={own}"]))
    assert sum(stats["rows"].values()) == len(raw)
    raw.drop(columns=["u3", "ee_z"]).to_parquet(own)
    code, err = run_stage("pipelines.dataset", f"out_dir={tmp_path / 'p'}", f"dataset.source={own}")
    assert code == 2 and err.strip() == f"error: {own}: missing columns ['u3', 'ee_z'] (the schema: " \
        "ffsr.data.TRAJECTORY_COLUMNS, docs/learning.md)"
    assert not (tmp_path / "p").exists()


def test_window_split_keeps_windows_whole_and_apart(sim_out, tmp_path):
    """split=window: every unit is one run of `window` consecutive steps of one trajectory, in one split;
    the units partition the rows; the same trajectory feeds several splits (the point of the option)."""
    import shutil

    shutil.copytree(sim_out / "sim", tmp_path / "sim")
    stats = dataset.run(compose_stage("dataset", tmp_path, ["dataset.split=window", "dataset.window=20"]))
    raw = pd.read_parquet(sim_out / "sim" / "trajectories.parquet")
    parts = {n: pd.read_parquet(tmp_path / "dataset" / f"{n}.parquet") for n in data.SPLITS}
    assert sum(len(p) for p in parts.values()) == len(raw) and stats["split"] == "window"
    units = {n: set(p.traj.unique()) for n, p in parts.items()}
    assert units["train"].isdisjoint(units["test"]) and units["val"].isdisjoint(units["test"])
    for unit, g in pd.concat(parts.values()).groupby("traj"):
        steps = g.step.to_numpy()
        assert len(steps) <= 20 and np.all(np.diff(steps) == 1) and steps[0] % 20 == 0, unit
    assert len(units["test"]) == round(0.15 * len(set().union(*units.values())))
    sources = {n: set(p.traj.to_numpy() // (raw.step.max() // 20 + 1)) for n, p in parts.items()}
    assert sources["train"] & sources["test"]   # test windows come from training trajectories


@pytest.mark.slow
def test_cli_missing_upstream(tmp_path):
    res = run_cli("pipelines.dataset", f"out_dir={tmp_path}")
    assert res.returncode == 2 and "run the `simulate` stage first" in res.stderr
    assert "Traceback" not in res.stderr and not (tmp_path / "dataset").exists()
