"""The monte_carlo stage end to end on the tiny models: outputs, workers, resume, shards through Hydra's
launchers (submitit_local for real), one-line errors."""
import json

import pandas as pd
import pytest

from ffsr import artifacts
from ffsr.config import ConfigError
from ffsr.record import blueprint_views, verify
from pipelines import monte_carlo
from tests.conftest import TINY_MC
from tests.stage_utils import CLOCK, compose_stage, inputs_only, run_cli, run_stage


def numbers(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.drop(columns=[c for c in CLOCK if c in frame]).sort_values(["episode", "variant"]).reset_index(drop=True)


def store_of(out):
    (store,) = (out / ".cache" / "monte_carlo").iterdir()
    return store


def test_outputs(mc_out):
    out, res = mc_out
    d = artifacts.monte_carlo_dir(out)
    ep = pd.read_parquet(d / "episodes.parquet")
    assert len(ep) == 4 * 4 + 2 * 3 and set(ep.variant) == {"tfo_mpc", "dk_mpc", "dk_fosmc", "exp_ctfosmc",
                                                             "tfo_mpc@linear", "dk_mpc@linear",
                                                             "dk_fosmc[dk_form=discrete]"}
    for col in ("episode", "kind", "mass_scale_0", "inertia_scale_6", "disturbance_amplitude", "disturbance_phase",
                "theta0_1", "target_x", "target_distance", "rmse", "itse", "isci", "attitude_disturbance",
                "final_error", "success", "qp_failures", "failed", "reason", "wall_s"):
        assert col in ep.columns, col
    assert list(ep.groupby("episode").kind.first()) == ["circle", "fixed", "circle", "fixed"]
    per_ep = ep.groupby("episode")[["target_x", "mass_scale_2", "disturbance_phase"]].nunique()
    assert (per_ep == 1).all().all()   # paired: one draw per episode
    s = pd.read_csv(d / "summary.csv")
    assert set(s.targets) == {"all", "fixed", "circle", "ablation"}
    row = s[(s.targets == "all") & (s.variant == "tfo_mpc")].iloc[0]
    ok = ep[(ep.variant == "tfo_mpc") & ~ep.failed]
    assert row.rmse_mean == pytest.approx(ok.rmse.mean(), rel=1e-5) and row.rmse_ci_low <= row.rmse_mean <= row.rmse_ci_high
    assert 0 <= row.success_ci_low <= row.success_rate <= row.success_ci_high <= 1
    for f in ("distributions.png", "success_vs_draw.png", "ablation.png"):
        assert (d / f).stat().st_size > 1000, f
    q = pd.read_csv(d / "quantiles.csv")
    assert q.tfo_mpc.is_monotonic_increasing and len(q) == 21
    for which in ("best", "median", "worst"):
        verify(artifacts.recordings_dir(out, "monte_carlo") / f"tfo_mpc_{which}.rrd")
    comparison = artifacts.recordings_dir(out, "monte_carlo") / "comparison_median.rrd"
    assert sum(kind == "3D" for kind, _, _ in blueprint_views(comparison)) == 4
    # every main controller's worst episode and its bad ones, rerun with their diagnostics
    bad = pd.read_csv(d / "bad_episodes.csv")
    assert bad.groupby("variant").worst.sum().to_dict() == {v: 1 for v in ("dk_fosmc", "dk_mpc", "exp_ctfosmc",
                                                                          "tfo_mpc")}
    mine = ep[ep.variant.isin(bad.variant.unique())].set_index(["variant", "episode"])
    for r in bad.itertuples():
        assert r.outcome == mine.loc[(r.variant, r.episode), "outcome"] and r.final_error == pytest.approx(
            mine.loc[(r.variant, r.episode), "final_error"], rel=1e-5)   # the csv keeps 6 digits
    assert set(bad[bad.outcome.isin(["lost", "saturated", "far"])].cause) <= {"the DEN", "the lifted model",
                                                                               "either model", "the method"}
    if (bad[bad.variant == "tfo_mpc"].outcome.isin(["lost", "saturated", "far"])).any():
        rec = artifacts.recordings_dir(out, "monte_carlo") / "tfo_mpc_bad.rrd"
        assert sum(kind == "3D" for kind, _, _ in blueprint_views(rec)) == 3
    assert set(ep.outcome) <= {"success", "offset", "far", "saturated", "lost", "faulted"}
    assert {"n_lost", "n_saturated", "n_far"} <= set(s.columns)
    prov = json.loads((d / "provenance.json").read_text())
    assert prov["controllers"]["tfo_mpc"]["paper_column"] == 0 and prov["mc"]["reference"] == "tfo_mpc"
    assert prov["models"]["linear"]["kind"] == "lifted"


@pytest.mark.slow
def test_workers_and_resume_give_the_same_numbers(mc_out, tmp_path):
    out, first = mc_out
    work = inputs_only(out, tmp_path / "out")
    two = monte_carlo.run(compose_stage("monte_carlo", work, [*TINY_MC, "mc.workers=2", "record.enabled=false"]))
    assert two["computed"] == 4
    pd.testing.assert_frame_equal(numbers(two["frame"]), numbers(first["frame"]))
    for f in ("summary.csv", "metrics.json"):   # what `tables` and dvc read: no wall clock in them
        assert (artifacts.monte_carlo_dir(work) / f).read_bytes() == (artifacts.monte_carlo_dir(out) / f).read_bytes(), f
    store = store_of(work)
    store.joinpath("episode_00002.parquet").unlink()                # as if killed during episode 2
    again = monte_carlo.run(compose_stage("monte_carlo", work, [*TINY_MC, "record.enabled=false"]))
    assert again["computed"] == 1
    pd.testing.assert_frame_equal(numbers(again["frame"]), numbers(first["frame"]))


def test_a_reading_is_the_controller_run_with_that_setting(mc_out, tmp_path):
    """Variant dk_fosmc[dk_form=discrete] on the ablation's draws: the rows of a run of DK-FOSMC with
    controller.dk_form=discrete, and not those of its default reading."""
    out, first = mc_out
    work = inputs_only(out, tmp_path / "out")
    alone = monte_carlo.run(compose_stage("monte_carlo", work, [
        *TINY_MC, "mc.ablation.episodes=0", "controller=dk_fosmc", "controller.dk_form=discrete",
        "mc.reference=dk_fosmc", "record.enabled=false"]))
    frame = first["frame"].set_index(["episode", "variant"])
    for e in (0, 1):
        got = frame.loc[(e, "dk_fosmc[dk_form=discrete]")]
        expect = alone["frame"].set_index(["episode", "variant"]).loc[(e, "dk_fosmc")]
        for m in ("rmse", "itse", "isci", "final_error"):
            assert got[m] == pytest.approx(expect[m], rel=1e-9), (e, m)
        assert got.rmse != pytest.approx(frame.loc[(e, "dk_fosmc")].rmse, rel=1e-3)
    with pytest.raises(ConfigError, match="readings"):
        monte_carlo.run(compose_stage("monte_carlo", work, [*TINY_MC, 'mc.ablation.readings=["dk_fosmc:dk_form"]']))


def test_without_the_ablation_one_controller_runs_the_same_draws(mc_out, tmp_path):
    """mc.ablation.episodes=0 with one controller: the study runs its rows alone, equal to the full run's."""
    out, first = mc_out
    work = inputs_only(out, tmp_path / "out")
    alone = monte_carlo.run(compose_stage("monte_carlo", work, [*TINY_MC, "mc.ablation.episodes=0", "controller=tfo_mpc",
                                                               "mc.ablation.controllers=[tfo_mpc]", "record.enabled=false"]))
    assert set(alone["frame"].variant) == {"tfo_mpc"}
    full = first["frame"][first["frame"].variant == "tfo_mpc"]
    pd.testing.assert_frame_equal(numbers(alone["frame"]), numbers(full))


def test_a_shard_runs_only_its_episodes(mc_out, tmp_path):
    out, _ = mc_out
    work = inputs_only(out, tmp_path / "out")
    code, err = run_stage("pipelines.monte_carlo", f"out_dir={work}", *TINY_MC, "mc.shard=1", "mc.num_shards=2")
    assert code == 0, err
    assert (work / "timings" / "monte_carlo@1.json").is_file()
    assert sorted(p.name for p in store_of(work).glob("*.parquet")) == [
        "episode_00001.parquet", "episode_00003.parquet"]
    assert not artifacts.monte_carlo_dir(work).exists()   # a shard does not merge


@pytest.mark.slow
def test_submitit_local_shards_then_merge_recomputes_nothing(mc_out, tmp_path):
    out, first = mc_out
    work = inputs_only(out, tmp_path / "out")
    res = run_cli("pipelines.monte_carlo", "-m", f"out_dir={work}", *TINY_MC, "record.enabled=false",
                  "mc.shard=0,1", "mc.num_shards=2", "hydra/launcher=submitit_local")
    assert res.returncode == 0, res.stderr[-2000:]
    assert len(list(store_of(work).glob("episode_*.parquet"))) == 4
    assert {p.name for p in (work / "timings").iterdir()} == {"monte_carlo@0.json", "monte_carlo@1.json"}
    merged = monte_carlo.run(compose_stage("monte_carlo", work, [*TINY_MC, "record.enabled=false"]))
    assert merged["computed"] == 0
    pd.testing.assert_frame_equal(numbers(merged["frame"]), numbers(first["frame"]))


def test_the_study_on_the_numpy_backend_is_the_same_study(mc_out, tmp_path):
    """The stage's default backend is numba; the numpy step (the reference) gives every row bit for bit, and the
    backend is not part of the store's key: a store either made serves both."""
    out, first = mc_out
    assert json.loads((artifacts.monte_carlo_dir(out) / "provenance.json").read_text())["controller_backend"] == "numba"
    work = inputs_only(out, tmp_path / "out")
    ref = monte_carlo.run(compose_stage("monte_carlo", work, [*TINY_MC, "record.enabled=false",
                                                                "controller.backend=numpy"]))
    assert ref["computed"] == 4
    pd.testing.assert_frame_equal(numbers(ref["frame"]), numbers(first["frame"]), check_exact=True)
    again = monte_carlo.run(compose_stage("monte_carlo", work, [*TINY_MC, "record.enabled=false"]))
    assert again["computed"] == 0
