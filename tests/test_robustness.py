"""The robustness map and the capture scenario: the cells and their draws, the DEN's error measure, the
recovery metrics and the held grasp point against independent computations; the stages' outputs, shards and
sentences."""
import json

import numpy as np
import pandas as pd
import pytest

from ffsr import artifacts
from ffsr.config import DataGenSettings, PlantSettings, RobustnessSettings
from ffsr.episode import EpisodeResult
from ffsr.interfaces import Measurement
from ffsr.metrics import capture_metrics
from ffsr.record import entity_paths, verify
from ffsr.references import EEPath, HoldAfter
from ffsr.robot import build_model, generalized_jacobian, neutral
from ffsr.studies import robustness as map_study
from ffsr.study.lockstep import ClosedLoop
from tests.conftest import TINY_MAP
from tests.stage_utils import compose_stage, group, inputs_only


@pytest.fixture(scope="module")
def rs():
    return group(RobustnessSettings, "robustness")


@pytest.fixture(scope="module")
def map_ctx(robot, rs, setup):
    plant = group(PlantSettings, "robustness")
    theta_range = group(DataGenSettings, "robustness").excitation.theta_range
    return map_study.RobustnessMap(ClosedLoop(robot, plant, theta_range, 0, setup), rs)


def test_the_units_are_the_sweeps_and_the_heat_map_once_each(rs):
    sweep = map_study.sweep_cells(rs)
    assert len(sweep) == 5 + 5 + 3 + 3 and sum(c == map_study.nominal_cell(rs) for _, c in sweep) == 4
    units = map_study.units(rs)
    assert len(units) == len(set(units))
    per_cell = pd.Series([c.name for c, _ in units]).value_counts()
    assert len(per_cell) == 13 + 25 - 9          # 13 sweep cells; 9 of the 25 heat-map cells lie on the sweeps
    assert per_cell[map_study.nominal_cell(rs).name] == rs.episodes
    off_sweep = map_study.nominal_cell(rs).moved("spread", 0.5).moved("heavier", 3.0)
    assert per_cell[off_sweep.name] == rs.heatmap.episodes


def test_neighbouring_cells_share_the_draws_but_their_parameters(map_ctx, rs):
    """Common random numbers: episode 3 in the spread-0.5 and the spread-0.2 cells has body scales
    1 + s u with the same u; the heavier cell multiplies them; the start and phase are the same."""
    units = map_ctx.cells
    base = map_study.nominal_cell(rs)
    idx = {u: i for i, u in enumerate(units)}
    a = map_ctx.draw(idx[(base, 3)])
    wide = map_ctx.draw(idx[(base.moved("spread", 0.5), 3)])
    heavy = map_ctx.draw(idx[(base.moved("heavier", 2.0), 3)])
    assert np.allclose(wide.variation.mass_scales - 1, 2.5 * (a.variation.mass_scales - 1), rtol=1e-12)
    assert np.allclose(heavy.variation.inertia_scales, 2.0 * a.variation.inertia_scales, rtol=1e-12)
    assert np.array_equal(a.theta0, wide.theta0) and a.variation.disturbance_phase == heavy.variation.disturbance_phase
    loud = map_ctx.draw(idx[(base.moved("disturbance", 20.0), 3)])
    assert loud.variation.disturbance_amplitude == pytest.approx(20 * rs.disturbance_amplitude)


@pytest.mark.parametrize("distance", ["inside", "edge", "beyond"])
def test_target_configurations_lie_in_their_band(map_ctx, rs, distance):
    lo, hi = getattr(rs.bands, distance)
    sampler = map_ctx.sampler(distance)
    rng = np.random.default_rng(0)
    offsets = [np.max(np.abs(sampler.configuration(rng) - map_ctx.loop.plant.theta0) / map_ctx.loop.theta_range)
               for _ in range(300)]
    assert lo - 1e-12 <= min(offsets) and max(offsets) <= hi + 1e-12
    if lo > 0:
        assert max(offsets) - min(offsets) > 0.5 * (hi - lo)   # the shell is covered, not one radius


def test_the_den_error_is_zero_for_an_exact_jacobian_and_blind_to_a_uniformly_heavier_plant(map_ctx, robot, setup):
    """The stand-in DEN is the nominal J_g: its error against the nominal J_g is 0; against a plant 2x heavier
    in every body also 0 (J_g depends on mass ratios only); against a plant with one heavier link it is not."""
    from ffsr.robot import scaled
    model = build_model(robot)
    rng = np.random.default_rng(4)
    q = np.stack([neutral(model, map_ctx.loop.plant.theta0 + rng.normal(0, 0.2, 6)) for _ in range(30)])
    heavier = build_model(scaled(robot, 2.0, 2.0))
    assert map_study.psi_errors(setup, heavier, q, 3) == pytest.approx((0.0, 0.0), abs=1e-12)
    one = build_model(scaled(robot, [1, 1, 1, 1, 1, 1, 3.0], 1.0))
    plant_err, nominal_err = map_study.psi_errors(setup, one, q, 3)
    J, J1 = (generalized_jacobian(m, m.createData(), q[0]) for m in (model, one))
    assert plant_err > 1e-3 and nominal_err == pytest.approx(0.0, abs=1e-12) and not np.allclose(J, J1)


def fake_result(errors: np.ndarray, dt: float = 0.1) -> EpisodeResult:
    T = len(errors)
    z = lambda n: np.zeros((T, 1, n))   # noqa: E731
    ee = z(3)
    ee[:, 0, 0] = errors
    quat = z(4)
    quat[:, 0, 3] = 1.0
    angle = np.linspace(0, 0.2, T)               # the base turns about z by up to 0.2 rad
    quat[:, 0, 2], quat[:, 0, 3] = np.sin(angle / 2), np.cos(angle / 2)
    return EpisodeResult(np.arange(T) * dt, z(6), z(6), z(3), quat, z(3), z(3), ee, z(3), z(6), z(6),
                         np.ones((T, 1, 6)), z(6), z(6), np.zeros((T, 1)))


def test_capture_metrics_by_hand():
    e = np.array([0.0, 0.0, 0.03, 0.05, 0.02, 0.012, 0.008, 0.009, 0.004, 0.002])
    m = capture_metrics(fake_result(e), 0.1, 0, 2, 0.01)
    assert m["peak_error"] == 0.05 and m["recovery_time"] == pytest.approx(0.4)   # below from step 6 = 0.4 s after
    assert m["rmse_after"] == pytest.approx(np.sqrt(np.mean(e[2:] ** 2))) and m["isci_after"] == 8 * 6
    assert m["base_rotation"] == pytest.approx(0.2 * 7 / 9, rel=1e-9) and m["final_error"] == 0.002
    never = capture_metrics(fake_result(np.r_[e[:-1], 0.02]), 0.1, 0, 2, 0.01)
    assert never["recovery_time"] == np.inf
    assert capture_metrics(fake_result(np.zeros(10)), 0.1, 0, 2, 0.01)["recovery_time"] == 0.0


def test_one_time_of_the_path_is_its_array_form_to_the_bit():
    """``EEPath.at`` sums one time on Python floats and many on arrays: the same IEEE operations, so the same bits,
    for a circle and for a fixed point."""
    ts = np.random.default_rng(3).uniform(0.0, 40.0, 400)
    for path in (EEPath(np.array([0.5, -0.1, 0.45]), np.array([0.07, 0.0, 0.01]), np.array([0.0, 0.07, -0.02]),
                        np.pi / 20), EEPath(np.array([-0.0, 0.3, 0.5]), np.zeros(3), np.zeros(3), 0.0)):
        one = np.array([path.at(float(t)) for t in ts])
        assert np.array_equal(one, path.at(ts)) and path.at(ts[0]).shape == (3,)
        w = path.omega * ts[:, None]
        assert np.array_equal(one, path.target + path.a * np.cos(w) + path.b * np.sin(w))


def test_the_reference_holds_the_grasp_point():
    path = EEPath(np.array([0.5, 0.0, 0.5]), np.array([0.05, 0, 0]), np.array([0, 0.05, 0]), 1.0)
    hold = HoldAfter(path, 0.3)
    m = lambda t, ee: Measurement(t, *(np.zeros(6),) * 2, np.zeros(3), np.array([0, 0, 0, 1.0]),  # noqa: E731
                                  np.zeros(3), np.zeros(3), np.asarray(ee, float))
    hold.reset(m(0.0, [0, 0, 0]))
    assert np.allclose(hold.sample(m(0.2, [1, 2, 3])).p, path.at(0.2))
    assert np.allclose(hold.sample(m(0.3, [0.4, 0.1, 0.6])).p, [0.4, 0.1, 0.6])
    assert np.allclose(hold.sample(m(0.9, [9, 9, 9])).p, [0.4, 0.1, 0.6])


def test_the_map_stage_writes_cells_and_sweeps_and_no_prose(map_out):
    out, r = map_out
    d = artifacts.robustness_dir(out)
    frame = pd.read_parquet(d / "units.parquet")
    methods = {"tfo_mpc", "dk_mpc", "dk_fosmc", "exp_ctfosmc"}
    # 5 sweep cells (the nominal shared) x 2 episodes, then 4 heat-map cells, 1 of them off the sweeps, x 1
    assert frame.unit.nunique() == 5 * 2 + 1 and set(frame.method) == methods
    assert (frame.groupby("unit").method.nunique() == 4).all()
    sweep = pd.read_csv(d / "sweep.csv")
    assert set(sweep.axis) == {"spread", "heavier", "disturbance", "distance"} and len(sweep) == 8 * 4
    row = sweep[(sweep.axis == "heavier") & (sweep.value == "2.0") & (sweep.method == "tfo_mpc")].iloc[0]
    on_sweep = (frame.spread == 0.2) & (frame.disturbance == 1.0) & (frame.distance == "inside")
    runs = frame[on_sweep & (frame.heavier == 2.0) & (frame.method == "tfo_mpc")]
    assert row.runs == len(runs) == 2 and row.success_rate == runs.success.mean()
    assert list(pd.read_csv(d / "sweep_heavier.csv").columns) == ["value", "tfo_mpc", "dk_mpc", "dk_fosmc", "exp_ctfosmc"]
    heat = pd.read_csv(d / "heatmap.csv")
    assert len(heat) == 4 * 4 and heat.success_rate.between(0, 1).all()
    assert not (d / "sentences.md").exists()    # the report owns every sentence (the tables stage)
    assert np.all(frame.psi_error_nominal[~frame.failed] >= 0)
    for f in ("sweep.png", "heatmap.png", "psi_error.png"):
        assert (d / f).stat().st_size > 1000
    m = json.loads((d / "metrics.json").read_text())
    assert set(m) == methods and "distance=beyond" in m["tfo_mpc"]


def test_map_shards_merge_to_the_same_units(map_out, tmp_path):
    from pipelines import robustness
    out, first = map_out
    work = inputs_only(out, tmp_path / "out")
    for k in range(2):
        robustness.run(compose_stage("robustness", work, [*TINY_MAP, f"robustness.shard={k}", "robustness.num_shards=2"]))
    merged = robustness.run(compose_stage("robustness", work, [*TINY_MAP, "robustness.num_shards=2"]))
    assert merged["computed"] == 0
    cols = [c for c in first["frame"].columns if c != "wall_s"]
    pd.testing.assert_frame_equal(merged["frame"][cols], first["frame"][cols])


def test_the_capture_stage_writes_the_recovery_table_and_the_payload(capture_out):
    out, r = capture_out
    d = artifacts.capture_dir(out)
    s = pd.read_csv(d / "summary.csv")
    assert set(s.mass) == {1.0, 20.0} and len(s) == 2 * 4 and (s.runs == 2).all()
    table = pd.read_csv(d / "recovery.csv")
    assert list(table.mass) == [1.0, 20.0] and set(table.columns) == {"mass", "tfo_mpc", "dk_mpc", "dk_fosmc",
                                                                       "exp_ctfosmc"}
    median = s.pivot(index="mass", columns="method", values="recovery_time_median").replace(np.inf, np.nan)
    assert np.allclose(table.set_index("mass")[median.columns], median, rtol=1e-5, equal_nan=True)
    frame = pd.read_parquet(d / "units.parquet")
    assert (frame.error_at_grasp[~frame.failed] >= 0).all() and frame.ee_speed_at_grasp.notna().any()
    assert not (d / "sentences.md").exists()
    rec = artifacts.recordings_dir(out, "capture") / "tfo_mpc_20kg.rrd"
    verify(rec)
    assert "/world/payload" in entity_paths(rec)
    assert (d / "recovery.png").stat().st_size > 1000 and (d / "error.png").stat().st_size > 1000


@pytest.mark.slow
def test_map_shards_run_through_submitit_local_then_merge(map_out, tmp_path):
    """The cluster command of the README, with submitit's local executor standing in for SLURM."""
    from pipelines import robustness
    from tests.stage_utils import run_cli
    out, first = map_out
    work = inputs_only(out, tmp_path / "out")
    res = run_cli("pipelines.robustness", "-m", f"out_dir={work}", *TINY_MAP, "robustness.shard=0,1",
                  "robustness.num_shards=2", "hydra/launcher=submitit_local")
    assert res.returncode == 0, res.stderr[-2000:]
    assert {p.name for p in (work / "timings").iterdir()} == {"robustness@0.json", "robustness@1.json"}
    merged = robustness.run(compose_stage("robustness", work, TINY_MAP))
    assert merged["computed"] == 0
    cols = [c for c in first["frame"].columns if c != "wall_s"]
    pd.testing.assert_frame_equal(merged["frame"][cols], first["frame"][cols])
