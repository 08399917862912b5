"""The case stages end to end on tiny trained models: outputs, one-controller runs, Tables 5-6, bad input."""
import json
import re

import numpy as np
import pandas as pd
import pytest

from ffsr import artifacts
from ffsr.record import blueprint_views, entity_paths, verify
from pipelines import control_case1, tables
from tests.conftest import TINY_CASE, TINY_TABLES
from tests.stage_utils import compose_stage, long_sentences, run_cli, run_stage, tree_digest, whole_report


def test_case1_writes_metrics_series_figures_and_recordings(cases_out):
    out, t1, _ = cases_out
    d = artifacts.control_dir(out, 1)
    m = pd.read_csv(d / "metrics.csv")
    assert list(m.method) == ["tfo_mpc", "dk_mpc", "dk_fosmc", "exp_ctfosmc"]
    for col in ("failed", "reason", "rmse", "itse", "itse_seconds", "isci", "attitude_disturbance", "final_error",
                "settling_time", "qp_failures"):
        assert col in m.columns
    assert not any("solve_ms" in c for c in m.columns)   # wall clock: timing.csv, which no stage reads
    timing = pd.read_csv(d / "timing.csv")
    assert list(timing.method) == list(m.method) and np.all(timing.solve_ms_mean > 0)
    dvc = json.loads((d / "metrics.json").read_text())   # per controller, numbers only: what dvc metrics reads
    assert set(dvc) == set(m.method) and dvc["tfo_mpc"]["rmse"] == pytest.approx(m.rmse.iloc[0], rel=1e-5)
    prov = json.loads((d / "provenance.json").read_text())
    assert prov["controllers"]["dk_mpc"] == {"label": "DK-MPC", "paper_column": 1, "uses_model": True}
    assert prov["sim"]["mismatch"]["mass_scale"] == 1.2 and prov["models"]["dkn_d16"]["kind"] == "lifted"
    assert np.all(m.isci > 0) and np.all(np.isfinite(m.rmse)) and not m.failed.any()
    assert set(m.outcome) <= {"success", "offset", "far", "saturated", "lost"}
    ts = pd.read_parquet(d / "timeseries_tfo_mpc.parquet")
    assert len(ts) == 100 and np.allclose(ts[["p_ref_x", "p_ref_y", "p_ref_z"]].to_numpy(), [0.5, 0.0, 0.5])
    err = np.linalg.norm(ts[["ee_x", "ee_y", "ee_z"]].to_numpy() - [0.5, 0.0, 0.5], axis=1)
    assert np.sqrt(np.mean(err ** 2)) == pytest.approx(m.rmse.iloc[0], rel=1e-5)
    for f in ("trajectory_3d.png", "error.png", "torques.png", "base_attitude.png", "tfo_vs_dk_mpc.png",
              "solve_time.png"):
        assert (d / f).stat().st_size > 1000, f
    rec = artifacts.recordings_dir(out, "control", "case1") / "tfo_mpc.rrd"
    verify(rec)
    assert {"/world/ee_path", "/world/ee_reference", "/world/target", "/signals/torque/applied",
            "/signals/torque/limit", "/signals/ee_error", "/signals/base_quat", "/signals/controller_ms",
            "/transforms"} <= entity_paths(rec)
    views = blueprint_views(rec)   # the layout the viewer opens with
    assert ("3D", "TFO-MPC, case 1", "/") in views and ("TimeSeries", "EE error [m]", "/signals/ee_error") in views
    assert {origin for kind, _, origin in views if kind == "TimeSeries"} == {
        "/signals/ee_error", "/signals/torque", "/signals/base_quat", "/signals/base_omega", "/signals/controller_ms"}


def test_case1_runs_every_reading_as_the_controller_run_with_that_reading(cases_out, tmp_path):
    """readings.csv: every controller that uses a model on readings.models, and each gain reading; a reading's row is
    the case run of that controller with the setting changed (and of a model variant, on that model)."""
    from tests.stage_utils import inputs_only

    out = cases_out[0]
    r = pd.read_csv(artifacts.control_dir(out, 1) / "readings.csv")
    assert list(r.variant) == ["tfo_mpc@linear", "dk_mpc@linear", "dk_fosmc@linear", "dk_fosmc[dk_form=discrete]",
                               "exp_ctfosmc[exp_form=literal]"]
    assert list(r.method) == ["tfo_mpc", "dk_mpc", "dk_fosmc", "dk_fosmc", "exp_ctfosmc"]
    assert json.loads((artifacts.control_dir(out, 1) / "provenance.json").read_text())["readings"]["models"] == ["linear"]
    work = inputs_only(out, tmp_path / "out", ("dataset", "models"))
    for variant, overrides in (("exp_ctfosmc[exp_form=literal]", ["controller=exp_ctfosmc", "controller.exp_form=literal"]),
                               ("dk_mpc@linear", ["controller=dk_mpc", "controller.model=linear"])):
        alone = control_case1.run(compose_stage("control_case1", work, [
            *TINY_CASE, *overrides, "readings.models=[]", "readings.gains=[]", "record.enabled=false"]))
        row = r[r.variant == variant].iloc[0]
        for k in ("rmse", "itse", "isci", "final_error"):
            assert row[k] == pytest.approx(float(alone[k].iloc[0]), rel=1e-5), (variant, k)
    assert pd.read_csv(artifacts.control_dir(work, 1) / "readings.csv").empty


def test_case1_comparison_recording_holds_every_controller(cases_out):
    """One file, one 3-D view per controller with its target, their EE errors overlaid in one plot."""
    rec = artifacts.recordings_dir(cases_out[0], "control", "case1") / "comparison.rrd"
    verify(rec)
    views = blueprint_views(rec)
    names = {"tfo_mpc": "TFO-MPC", "dk_mpc": "DK-MPC", "dk_fosmc": "DK-FOSMC", "exp_ctfosmc": "Exp-CTFOSMC"}
    assert {(o, n) for k, n, o in views if k == "3D"} == {(f"/{m}", label) for m, label in names.items()}
    assert [o for k, _, o in views if k == "TimeSeries"] == ["/signals/ee_error"]
    paths = entity_paths(rec)
    for m in names:
        assert {f"/{m}/transforms", f"/{m}/world/target", f"/signals/ee_error/{m}"} <= paths, m
        assert any(p.startswith(f"/{m}/ffsr6/visual_geometries/link6") for p in paths)


def test_controller_override_runs_only_that_one(cases_out):
    out, _, t2 = cases_out
    assert list(t2.method) == ["dk_fosmc"]
    ts = pd.read_parquet(artifacts.control_dir(out, 2) / "timeseries_dk_fosmc.parquet")
    ref = ts[["p_ref_x", "p_ref_y", "p_ref_z"]].to_numpy()
    t = ts.t.to_numpy()
    assert np.allclose(ref[:, 0], 0.7 - 0.05 * np.cos(np.pi * t / 20))  # eq. 35
    assert np.allclose(ref[:, 1], 0.05 * np.sin(np.pi * t / 20))
    assert not artifacts.recordings_dir(out, "control", "case2").joinpath("dk_fosmc.rrd").exists()


def test_tables_5_6_beside_the_paper(cases_out, mc_out, prediction_out, map_out, capture_out, adaptation_out):
    out = cases_out[0]
    tables.run(compose_stage("tables", out, TINY_TABLES))
    t5 = pd.read_csv(artifacts.tables_dir(out) / "table5_case1.csv")
    t6 = pd.read_csv(artifacts.tables_dir(out) / "table6_case2.csv")
    assert list(t5.rmse_paper) == [0.124, 0.168, 0.122, 0.127] and list(t6.method) == ["dk_fosmc"]
    assert np.allclose(t5.rmse_ratio, t5.rmse_ours / t5.rmse_paper)
    assert t6.isci_paper.iloc[0] == 877.0
    text = (artifacts.tables_dir(out) / "report.md").read_text()
    assert "TFO-MPC has the lowest ITSE: **" in text and "## Table 5: case 1" in text
    assert "not all four of the paper's controllers ran" in text  # case 2 had one
    mc = pd.read_csv(artifacts.tables_dir(out) / "table_mc.csv")
    assert list(mc.paper_table) == [5] * 4 + [6] * 4 and list(mc.rmse_paper[:4]) == [0.124, 0.168, 0.122, 0.127]
    assert np.allclose(mc.rmse_ratio, mc.rmse_mc_mean / mc.rmse_paper)
    # what `dvc metrics show` prints: a file per claim and per controller, a few keys shared by all
    m = artifacts.metrics_dir(out)
    claims = json.loads(artifacts.claims_path(out).read_text())
    assert {f.stem for f in (m / "claims").glob("*.json")} == {k.replace("/", "__") for k, v in claims.items()
                                                              if v.get("holds") is not None
                                                              or v.get("verdict", "not tested") != "not tested"}
    tfo = json.loads((m / "controllers" / "tfo_mpc.json").read_text())
    assert tfo["case1_rmse"] == pytest.approx(t5.rmse_ours.iloc[0], rel=1e-5) and 0 <= tfo["mc_success"] <= 1
    keys = {k for f in m.rglob("*.json") for k in json.loads(f.read_text())}
    assert len(keys) <= 16, keys
    full = whole_report(out)
    assert not long_sentences(full)   # every page reads in sentences of at most 45 words
    for section in ("# Set-up", "# Choices the paper left open", "# Tables 3-4", "# Table 5: case 1",
                    "# Monte Carlo study", "# Closed-loop model ablation", "# The split study", "# Stage wall times"):
        assert f"\n{section}" in full, section
    # the front page: the claims and their verdicts first, the paper's tables, then a page per section
    front = artifacts.report_path(out).read_text().splitlines()
    assert front[0] == "# ffsr: the paper's claims, tested" and "## The claims" in front[:8]
    first = front.index("## The claims")
    assert any(line.startswith("**The paper's claims** (") for line in front[first:first + 8])
    assert front[front.index("## The claims"):].index("## Tables 3-6 beside the paper") > 0
    links = [line.split("](")[1].rstrip(")") for line in front if line.startswith("- [") and "](report/" in line]
    assert links and all((out / link).is_file() for link in links)
    for page in artifacts.report_pages_dir(out).glob("*.md"):   # every figure a page shows is where it links
        for target in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", page.read_text()):
            assert (page.parent / target).is_file(), (page.name, target)
    assert "tfo_mpc@linear" in full and "![distributions](../tables/figures/monte_carlo_distributions.png)" in full
    assert (artifacts.tables_dir(out) / "figures" / "monte_carlo_distributions.png").is_file()   # in git with it
    assert "- Case 1: fixed reference, 1 s, 10 RK4 substeps; plant: masses x 1.2, inertias x 1.2" in full
    # the robustness map and the capture scenario, from their stages' numbers and sentences
    assert map_out[0] == capture_out[0] == out
    sweep = pd.read_csv(artifacts.robustness_dir(out) / "sweep.csv")
    r = sweep[(sweep.axis == "heavier") & (sweep.value == "2.0") & (sweep.method == "dk_mpc")].iloc[0]
    assert "| 2.0 | " in full and f"{r.success_rate:.0%} [{r.success_ci_low:.0%}, {r.success_ci_high:.0%}], {r.rmse_mean:.3g} m" in full
    assert full.count("- TFO-MPC. Spread:") == 1 and "The DEN's Psi error grows with distance" in full
    assert "![success against each axis](../tables/figures/robustness_sweep.png)" in full and "robustness_heatmap.png" in full
    assert "# Satellite capture" in full and "- 20 kg:" in full
    assert sorted(l for l in full.splitlines() if l.startswith("Not run")) == [
        "Not run: `python -m pipelines.model_swap` writes it (docs/seeds.md).",   # one seed here: nothing to cross
        "Not run: `python -m pipelines.paper_scale` reconstructs the start and length (docs/control.md)."]
    assert "# Online self-learning" in full and "With the 20 kg payload adaptive TFO-MPC recovers" in full
    # every claim is also data: its verdict in claims.json is the one the page prints
    claims = json.loads(artifacts.claims_path(out).read_text())
    assert {k.split("/")[0] for k in claims} >= {"prediction", "case1", "monte_carlo", "robustness", "adaptation"}
    for c in claims.values():
        if c["holds"] is not None:
            assert f"- {c['text']}: **{c['state']}**" in full, c
    # case 1's claims under every reading its stage ran; the Monte Carlo's under the thresholds, not on linear (it did
    # not run DK-FOSMC there)
    case1 = {k: c for k, c in claims.items() if k.startswith("case1/") and c["holds"] is not None}
    assert case1 and all(set(c["readings"]) == {"default", "linear", "dk_fosmc[dk_form=discrete]",
                                                 "exp_ctfosmc[exp_form=literal]"} and c["verdict"] for c in case1.values())
    mc = [c for k, c in claims.items() if k.startswith("monte_carlo/") and "readings" in c]
    assert mc and all(set(c["readings"]) == {"default", "dk_fosmc[dk_form=discrete]", "success<=0.5cm", "success<=2cm"}
                      for c in mc)
    assert "# Success against its threshold" in full and (artifacts.tables_dir(out) / "success_vs_threshold.png").is_file()
    bad = pd.read_csv(artifacts.monte_carlo_dir(out) / "bad_episodes.csv")
    told = bad[bad.outcome.isin(["lost", "saturated", "far", "faulted"])]
    assert "# Bad episodes, explained" in full and all(   # a row each: seed, draw, kind, outcome
        f" | 0 | {r.episode} | {r.kind} | {r.outcome} |" in full for r in told.itertuples())



@pytest.mark.slow
def test_cli_unknown_controller_is_one_line(cases_out):
    """Through the real command line: Hydra's own rejection becomes one line and exit 2."""
    out = cases_out[0]
    before = tree_digest(out)
    res = run_cli("pipelines.control_case1", f"out_dir={out}", "controller=foo")
    assert res.returncode == 2 and res.stderr.strip() == ("error: controller: unknown option 'foo' (choose: all, "
                                                          "dk_fosmc, dk_mpc, exp_ctfosmc, paper, tfo_mpc)")
    assert tree_digest(out) == before


def test_a_network_fault_marks_those_controllers_failed_and_the_rest_run(cases_out, tmp_path):
    """A NaN in the DKN's lift stops the two MPCs with a reason; DK-FOSMC and Exp-CTFOSMC still run."""
    import shutil

    out = cases_out[0]
    shutil.copytree(out / "models", tmp_path / "models")
    path = tmp_path / "models" / "dkn_d16" / "dkn.npz"
    z = dict(np.load(path))
    z["w_out"] = np.full_like(z["w_out"], np.nan)
    np.savez(path, **z)
    code, err = run_stage("pipelines.control_case1", f"out_dir={tmp_path}", *TINY_CASE, "readings.models=[]",
                          "record.enabled=false")
    assert code == 0, err
    m = pd.read_csv(artifacts.control_dir(tmp_path, 1) / "metrics.csv").set_index("method")
    assert list(m.failed) == [True, True, False, False]
    assert m.reason["tfo_mpc"].startswith("non-finite QP data") and m.rmse.isna().tolist() == [True, True, False, False]
    assert not (artifacts.control_dir(tmp_path, 1) / "timeseries_tfo_mpc.parquet").exists()
    assert (artifacts.control_dir(tmp_path, 1) / "timeseries_dk_fosmc.parquet").exists()


def test_corrupt_model_export_is_one_line(cases_out, tmp_path):
    import shutil

    out = cases_out[0]
    shutil.copytree(out / "models", tmp_path / "models")
    (tmp_path / "models" / "dkn_d16" / "dkn.npz").write_bytes(b"not an npz")
    code, err = run_stage("pipelines.control_case1", f"out_dir={tmp_path}", *TINY_CASE)
    assert code == 2 and err.startswith(f"error: {tmp_path}/models/dkn_d16/dkn.npz: not a readable DKN export")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["models"]


TINY_SCALE = ["controller.jacobian=den_l3", "controller.model=dkn_d16", "scale.cases=[1]", "scale.grid=[1.0,1.5,2.0]",
              "scale.max_duration=2.0", "scale.iterations=2", "scale.tolerance=0.05"]


def test_the_paper_scale_stage_and_the_case_variant_reach_the_report(cases_out, mc_out, prediction_out,
                                                                           tmp_path):
    """paper_scale on the tiny models: every start of the grid tried (s = 1 is the case's own start), the
    reconstruction's file and the stage's answer alike; the case-1 variant runs from the committed conf and the
    report holds Table 5 at both scales and says why there is no reconstruction."""
    import yaml

    from pipelines import paper_scale
    from tests.stage_utils import inputs_only

    work = inputs_only(cases_out[0], tmp_path / "out", ("dataset", "models", "prediction", "control", "monte_carlo"))
    res = paper_scale.run(compose_stage("paper_scale", work, TINY_SCALE))
    d = artifacts.paper_scale_dir(work)
    ray = pd.read_csv(d / "ray.csv")
    assert set(ray.s) >= {1.0, 1.5, 2.0} and (d / "ray.png").stat().st_size > 1000
    assert ray[ray.s == 1.0].distance_m.iloc[0] == pytest.approx(0.171, abs=0.002)   # s = 1: the case's own start
    entry = json.loads((d / "reconstruction.json").read_text())["cases"]["case1"]
    assert entry == res["case1"] and ("theta0" in entry) == entry["found"]
    committed = yaml.safe_load(open("conf/case/case1_paper_scale.yaml"))
    assert committed["variant"] == "paper_scale" and len(committed["theta0"]) == 6
    run = lambda extra: control_case1.run(compose_stage("control_case1", work, [   # noqa: E731
        *TINY_CASE[:2], "record.enabled=false", "readings.models=[]", "readings.gains=[]", "case=case1_paper_scale",
        *extra]))
    run(["case.duration=1.0"])
    tables.run(compose_stage("tables", work, [*TINY_TABLES, "tables.cases=[1]"]))
    full = whole_report(work)
    assert "# The cases at the paper's scale" in full and "# Table 5: case 1 (paper scale)" in full
    assert "Case 1 at both scales" in full
    # the tiny models saturate from every start: no reconstruction, said so (the rule's own test: tests/control/)
    why = entry["why"][0].upper() + entry["why"][1:]
    assert not entry["found"] and f"- Case 1: no start. {why}." in full
