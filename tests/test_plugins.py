"""A controller and a model from outside the package (examples/) run through control_case1, the Monte Carlo
study and tables by the documented command: no edit of ffsr/, pipelines/ or conf/, only Hydra's search path
and the ``plugins`` group. The report has their rows, with "-" where the paper has no value."""
import json

import pandas as pd
import pytest

from ffsr import artifacts
from ffsr.plugins import load
from tests.conftest import TINY_CASE, TINY_MC, TINY_TABLES
from tests.stage_utils import ROOT, inputs_only, run_stage, whole_report

PLUGINS = ["hydra.searchpath=[file://examples/conf]", "plugins=examples"]   # the README's command
WITH_LQR = "controller.methods=[tfo_mpc,dk_mpc,dk_fosmc,exp_ctfosmc,lqr]"


@pytest.fixture(scope="module")
def plugin_run(data_out, den_out, dkn_out, prediction_out, tmp_path_factory):
    work = inputs_only(data_out, tmp_path_factory.mktemp("plugins") / "out", ("dataset", "models", "prediction"))
    for stage, args in (("control_case1", [*TINY_CASE, WITH_LQR]),
                        ("control_case2", [*TINY_CASE, "record.enabled=false"]),
                        ("monte_carlo", [*TINY_MC, WITH_LQR, "mc.ablation.models=[linear,rate_model]"]),
                        ("tables", TINY_TABLES)):
        code, err = run_stage(f"pipelines.{stage}", f"out_dir={work}", *(PLUGINS if stage != "tables" else []), *args)
        assert code == 0, (stage, err)
    return work


def test_the_plugins_load_as_declared():
    import yaml

    p = load(yaml.safe_load((ROOT / "examples/conf/plugins/examples.yaml").read_text()))
    assert list(p.controllers) == ["lqr"] and list(p.models) == ["rate_model"]
    assert p.models["rate_model"].kind == "lifted" and p.controllers["lqr"].paper_column is None
    assert {s.name for s in p.sources} == {"lqr.py", "rate_model.py"}


def test_the_plugin_controller_runs_in_the_case_and_its_row_has_no_paper_value(plugin_run):
    m = pd.read_csv(artifacts.control_dir(plugin_run, 1) / "metrics.csv")
    assert list(m.method)[-1] == "lqr" and not m.failed.any()
    t5 = pd.read_csv(artifacts.tables_dir(plugin_run) / "table5_case1.csv").set_index("method")
    assert pd.isna(t5.loc["lqr", "rmse_paper"]) and t5.loc["lqr", "rmse_ours"] == pytest.approx(m.rmse.iloc[-1])
    report = whole_report(plugin_run)
    assert "| lqr | False |" in report and "LQR on the lifted model (plug-in) (not in the paper)" in report
    prov = json.loads((artifacts.control_dir(plugin_run, 1) / "provenance.json").read_text())
    assert prov["controllers"]["lqr"]["label"] == "LQR on the lifted model (plug-in)"


def test_the_plugin_controller_and_model_run_in_the_monte_carlo_study(plugin_run):
    s = pd.read_csv(artifacts.monte_carlo_dir(plugin_run) / "summary.csv")
    assert {"lqr", "tfo_mpc@rate_model", "tfo_mpc@linear"} <= set(s.variant)
    mc = pd.read_csv(artifacts.tables_dir(plugin_run) / "table_mc.csv")
    assert mc[mc.method == "lqr"].rmse_paper.isna().all() and len(mc[mc.method == "lqr"]) == 2
    abl = pd.read_csv(artifacts.tables_dir(plugin_run) / "table_mc_ablation.csv")
    assert "tfo_mpc@rate_model" in set(abl.variant)
    report = whole_report(plugin_run)
    assert "rate integrators, fitted gain (plug-in) (rate_model)" in report
