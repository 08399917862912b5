"""The tuning stage: the search space each controller declares, the one objective, the tuning draws apart from the
Monte Carlo's, the Optuna study (trial 0 the paper's gains, a resumed or interrupted study the same trials, a fault
recorded as a failed trial, two workers on one journal), the tuned gains as a setting every closed-loop stage honours,
and a plug-in tuned with no edit outside examples/."""
import json

import numpy as np
import pandas as pd
import pytest
import yaml

from ffsr import artifacts
from ffsr.cases import run_controller
from ffsr.config import ConfigError, MCSettings, PlantSettings
from ffsr.control import registry
from ffsr.references import EEPath
from ffsr.studies.draws import MC_STREAM, TargetSampler, draw_episode
from ffsr.tuning import objective, space
from ffsr.tuning import study as tuning
from tests.conftest import TINY_CASE
from tests.stage_utils import group, inputs_only, run_stage

TINY_TUNE = ["controller.model=dkn_d16", "mc.duration=0.5", "mc.success_window=0.2", "tune.draws=2",
             "tune.startup_trials=1"]
PLUGINS = ["hydra.searchpath=[file://examples/conf]", "plugins=examples"]


def settings_of(stage="tune", overrides=()):
    return group(registry.ControllerSettings, stage, overrides)


# -- the space ---------------------------------------------------------------------------------------------------

def test_every_builtin_declares_its_gains_and_the_first_point_is_the_configured_gains():
    ctrl = settings_of()
    names = {s.name: [g.name for g in space.gains(s, ctrl, None)] for s in registry.BUILTIN}
    assert names == {"tfo_mpc": ["kp", "R", "terminal_scale", "alpha", "lam", "xi"],
                     "dk_mpc": ["kp", "R", "terminal_scale"], "dk_fosmc": ["kp", "alpha", "lam", "xi", "K"],
                     "exp_ctfosmc": ["kp", "alpha", "lam", "xi", "K", "Kv"]}
    for s in registry.BUILTIN:
        gains = space.gains(s, ctrl, None)
        start = {g.name: g.start for g in gains}
        assert ctrl.replace(**dict(space.changes(gains, start))).to_dict() == ctrl.to_dict()   # the paper's trial
        kinds = {g.name: g.kind for g in gains}
        assert all(kinds[n] == "scale" for n in ("xi", "K", "Kv", "R") if n in kinds) and kinds["kp"] == "value"
    # a scale multiplies the configured weight, its structure kept
    gains = space.gains(registry.BUILTIN[2], ctrl, None)
    K = dict(space.changes(gains, {g.name: g.start for g in gains} | {"K": 0.5}))["K"]
    np.testing.assert_allclose(K, 0.5 * ctrl.sliding.K)


@pytest.mark.parametrize("ranges, message", [
    ({"kp": [2.0, 1.0]}, "tune.ranges.kp: the range [2, 1] is empty"),
    ({"alpha": [0.0, 0.9]}, None),   # linear: 0 allowed as a range end by the range, refused by the field's bound
    ({"kp": [0.0, 2.0]}, "tune.ranges.kp: a log-scaled range needs low > 0"),
    ({"kp": [2.0, 4.0]}, "tune.ranges.kp: [2, 4] leaves out the configured value 1"),
    ({"K": [2.0, 4.0]}, "tune.ranges.K: [2, 4] leaves out the configured scale 1"),
    ({"Qz": [0.5, 2.0]}, "tune.ranges.Qz: not a gain of dk_fosmc (its gains: kp, alpha, lam, xi, K)"),
    ({"kp": [1.0]}, "tune.ranges.kp: a range is [low, high]"),
])
def test_a_range_that_makes_no_sense_is_one_line(ranges, message):
    spec = registry.BUILTIN[2]
    ctrl = settings_of()
    if message is None:
        gains = space.gains(spec, ctrl, None, ranges)
        with pytest.raises(ConfigError, match=r"the search range of alpha \[0, 0.9\]: its end 0 is not a valid"):
            space.check_bounds(gains, lambda ch: ctrl.replace(**dict(ch)))
        return
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]").replace("(", r"\(")
                       .replace(")", r"\)")):
        space.gains(spec, ctrl, None, ranges)


def test_a_declared_range_outside_the_fields_bound_is_refused_before_any_trial():
    ctrl = settings_of()
    gains = space.gains(registry.BUILTIN[2], ctrl, None, {"lam": [0.2, 1.0]})
    with pytest.raises(ConfigError, match="its end 1 is not a valid setting"):
        space.check_bounds(gains, lambda ch: ctrl.replace(**dict(ch)))


def test_a_plugin_declares_its_own_gains_by_their_full_keys():
    import examples.lqr as lqr
    from ffsr.plugins import load

    plugins = load({"lqr": {"_target_": "examples.lqr.spec", "horizon": 50, "q_theta": 20.0, "q_rate": 0.2,
                            "r": 0.01}})
    gains = space.gains(plugins.controllers["lqr"], settings_of(), plugins.settings["lqr"])
    assert [(g.name, g.key, g.kind) for g in gains] == [("horizon", "plugins.lqr.horizon", "integer"),
                                                        ("q_rate", "plugins.lqr.q_rate", "value"),
                                                        ("r", "plugins.lqr.r", "value")]
    assert isinstance(plugins.settings["lqr"], lqr.LQRSettings)


# -- the objective and the draws ---------------------------------------------------------------------------------

def test_a_run_that_misses_the_band_costs_more_than_any_that_reaches_it():
    best_miss = objective.episode_cost(0.001, 0.2, 0.0101, False)
    worst_hit = objective.episode_cost(10.0, 0.2, 0.0099, True)
    assert worst_hit == 1.0 and best_miss > objective.MISSED > worst_hit
    assert objective.episode_cost(0.02, 0.2, 0.001, True) == pytest.approx(0.1)
    assert objective.episode_cost(0.1, 0.2, 0.05, False) < objective.episode_cost(0.1, 0.2, 0.1, False)
    assert objective.episode_cost(np.nan, 0.2, np.nan, False) == objective.MISSED + 1


def test_no_tuning_draw_is_a_monte_carlo_draw(robot):
    plant = group(PlantSettings, "monte_carlo")
    mc = group(MCSettings, "monte_carlo")
    from ffsr.config import DataGenSettings
    gen = group(DataGenSettings, "monte_carlo")
    sampler = TargetSampler(robot, plant, gen.excitation.theta_range, mc.targets, (0.0, mc.targets.box_fraction))
    tune = [draw_episode(sampler, plant, mc, 0, e, stream=tuning.TUNE_STREAM).theta0 for e in range(20)]
    evaluation = [draw_episode(sampler, plant, mc, 0, e, stream=MC_STREAM).theta0 for e in range(100)]
    assert not any(np.allclose(a, b) for a in tune for b in evaluation)
    assert tuning.TUNE_STREAM != MC_STREAM


# -- the stage ---------------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def tuned(data_out, den_out, dkn_out, tmp_path_factory):
    """DK-FOSMC tuned with 4 trials of 2 tiny draws."""
    work = inputs_only(data_out, tmp_path_factory.mktemp("tune") / "out")
    code, err = run_stage("pipelines.tune", f"out_dir={work}", "controller=dk_fosmc", "tune.trials=4", *TINY_TUNE)
    assert code == 0, err
    return work


def read(work, method="dk_fosmc"):
    d = artifacts.tuning_dir(work, method)
    return (d / "trials.csv").read_bytes(), (d / "best.yaml").read_bytes()


def test_the_study_starts_at_the_paper_and_its_best_is_no_worse(tuned):
    d = artifacts.tuning_dir(tuned, "dk_fosmc")
    t = pd.read_csv(d / "trials.csv")
    assert list(t.trial) == [0, 1, 2, 3] and set(t.state) <= {"complete", "fail"}
    assert t.loc[0, ["kp", "alpha", "lam", "xi", "K"]].tolist() == [1.0, 0.5, 0.6, 1.0, 1.0]
    best = yaml.safe_load((d / "best.yaml").read_text())
    assert best["objective"] <= best["paper_objective"] == pytest.approx(t.objective[0])
    assert best["objective"] == pytest.approx(t.objective.min()) and best["trial"] == int(t.objective.idxmin())
    assert set(best["gains"]) == {"kp", "alpha", "lam", "xi", "K"} and len(best["gains"]) == 5
    assert (t.best_so_far.diff().dropna() <= 0).all()
    for f in ("study.journal", "curve.png", "importance.csv", "provenance.json"):
        assert (d / f).stat().st_size > 0, f
    import optuna
    name = json.loads((d / "provenance.json").read_text())["study"]
    assert name.startswith("dk_fosmc-")
    study = optuna.load_study(study_name=name, storage=tuning.storage_of(d / "study.journal"))
    assert len(study.trials) == 4   # the copy opens in Optuna (and optuna-dashboard) as the study


def test_a_resumed_study_continues_to_the_same_trials(tuned, tmp_path):
    work = inputs_only(tuned, tmp_path / "out")
    for n in (2, 4):
        code, err = run_stage("pipelines.tune", f"out_dir={work}", "controller=dk_fosmc", f"tune.trials={n}",
                              *TINY_TUNE)
        assert code == 0, err
    assert read(work) == read(tuned)


def test_an_interrupted_trial_is_run_again_and_a_faulting_one_is_recorded_failed(tuned, tmp_path, monkeypatch):
    work = inputs_only(tuned, tmp_path / "out")
    real = tuning.TuningProblem.evaluate
    calls = {"n": 0}

    def interrupted(self, params):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt   # the run is killed inside trial 2
        return real(self, params)
    monkeypatch.setattr(tuning.TuningProblem, "evaluate", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_stage("pipelines.tune", f"out_dir={work}", "controller=dk_fosmc", "tune.trials=4", *TINY_TUNE)
    monkeypatch.setattr(tuning.TuningProblem, "evaluate", real)
    code, err = run_stage("pipelines.tune", f"out_dir={work}", "controller=dk_fosmc", "tune.trials=4", *TINY_TUNE)
    assert code == 0, err
    assert read(work) == read(tuned)

    faulty = tmp_path / "faulty"
    inputs_only(tuned, faulty)
    calls["n"] = 0

    def faults(self, params):
        calls["n"] += 1
        if calls["n"] == 2:
            raise tuning.TrialFault("1 of 2 draws faulted")
        if calls["n"] == 3:
            raise KeyError("a controller that raises something else")
        return real(self, params)
    monkeypatch.setattr(tuning.TuningProblem, "evaluate", faults)
    code, err = run_stage("pipelines.tune", f"out_dir={faulty}", "controller=dk_fosmc", "tune.trials=3", *TINY_TUNE)
    assert code == 0, err
    t = pd.read_csv(artifacts.tuning_dir(faulty, "dk_fosmc") / "trials.csv")
    assert list(t.state) == ["complete", "fail", "fail"] and t.reason[1].startswith("TrialFault: 1 of 2 draws")
    assert t.reason[2].startswith("KeyError")
    assert yaml.safe_load((artifacts.tuning_dir(faulty, "dk_fosmc") / "best.yaml").read_text())["trial"] == 0
    code, err = run_stage("pipelines.tune", f"out_dir={faulty}", "controller=dk_fosmc", "tune.trials=3", *TINY_TUNE)
    assert code == 0 and calls["n"] == 3   # a rerun finds the budget spent: no failed trial is retried


def test_a_budget_of_one_trial_is_the_papers_gains(tuned, tmp_path):
    work = inputs_only(tuned, tmp_path / "out")
    code, err = run_stage("pipelines.tune", f"out_dir={work}", "controller=dk_fosmc", "tune.trials=1", *TINY_TUNE)
    assert code == 0, err
    best = yaml.safe_load(artifacts.tuned_gains_path(work, "dk_fosmc").read_text())
    assert best["trial"] == 0 and best["objective"] == best["paper_objective"] and best["gains"]["kp"] == 1.0


def test_two_workers_share_one_journal_and_keep_the_budget(tuned, tmp_path):
    work = inputs_only(tuned, tmp_path / "out")
    code, err = run_stage("pipelines.tune", f"out_dir={work}", "controller=dk_fosmc", "tune.trials=6",
                          "tune.workers=2", *TINY_TUNE)
    assert code == 0, err
    d = artifacts.tuning_dir(work, "dk_fosmc")
    t = pd.read_csv(d / "trials.csv")
    assert list(t.trial) == [0, 1, 2, 3, 4, 5]
    assert t.objective[0] == pytest.approx(pd.read_csv(artifacts.tuning_dir(tuned, "dk_fosmc") / "trials.csv")
                                           .objective[0], rel=1e-12)
    import optuna
    study = optuna.load_study(study_name=json.loads((d / "provenance.json").read_text())["study"],
                              storage=tuning.storage_of(d / "study.journal"))
    ran = [t for t in study.trials if not t.user_attrs.get(tuning.BEYOND)]
    assert len(ran) == 6 and len({t.user_attrs["worker"] for t in study.trials}) == 2   # both workers ran trials


@pytest.mark.parametrize("args, message", [
    (["controller=all"], "controller.methods: the tuning stage tunes one controller"),
    (["controller=dk_fosmc", "+tune.ranges.kp=[2.0,4.0]"], "tune.ranges.kp: [2, 4] leaves out"),
    (["controller=dk_fosmc", "+tune.ranges.lam=[0.2,1.0]"], "its end 1 is not a valid setting"),
    (["controller=dk_fosmc", "controller.gains=tuned"], "missing input"),
    (["controller=dk_fosmc", "tune.trials=0"], "tune.trials: must lie in [1, inf)"),
])
def test_bad_input_is_one_line_and_writes_nothing(data_out, den_out, dkn_out, tmp_path, args, message):
    work = inputs_only(data_out, tmp_path / "out")
    code, err = run_stage("pipelines.tune", f"out_dir={work}", *args, *TINY_TUNE)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert not (work / "tuning").exists() and not (work / ".cache" / "tuning").exists()


# -- the tuned gains as a setting --------------------------------------------------------------------------------

def test_the_tuned_gains_are_what_a_case_runs_with_under_gains_tuned(tuned, robot, tmp_path):
    work = inputs_only(tuned, tmp_path / "out", ("dataset", "models", "tuning"))
    path = artifacts.tuned_gains_path(work, "dk_fosmc")
    doc = yaml.safe_load(path.read_text())
    doc["gains"] |= {"kp": 2.5}   # the tiny study's best may be the paper's trial: a gain it did not have
    path.write_text(yaml.safe_dump(doc))
    code, err = run_stage("pipelines.control_case1", f"out_dir={work}", *TINY_CASE, "controller=dk_fosmc",
                          "controller.gains=tuned", "record.enabled=false", "readings.models=[]")
    assert code == 0, err
    d = artifacts.control_dir(artifacts.seed_root(work, 0, "tuned"), 1)
    assert not artifacts.control_dir(work, 1).exists()   # the paper's gains' outputs are left alone
    m = pd.read_csv(d / "metrics.csv").iloc[0]
    best = doc["gains"]
    assert json.loads((d / "provenance.json").read_text())["tuned_gains"]["dk_fosmc"] == best
    # the same run by hand: the paper's setup with the best gains as changes
    from ffsr.cases import load_setup
    from ffsr.config import CaseSettings
    from ffsr.plugins import Plugins
    overrides = ["controller=dk_fosmc", *TINY_CASE[:2]]
    setup = load_setup(work, robot, settings_of("control_case1", overrides), Plugins())
    assert setup.settings.gains == "paper" and not setup.tuned
    case = group(CaseSettings, "control_case1", ["case.duration=1.0"])
    plant = group(PlantSettings, "control_case1")
    run = run_controller(setup, plant, EEPath.from_case(case), case.theta0, case.duration, "dk_fosmc",
                         changes=tuple(best.items()))
    paper = run_controller(setup, plant, EEPath.from_case(case), case.theta0, case.duration, "dk_fosmc")
    assert m.rmse == pytest.approx(run.metrics["rmse"], rel=1e-5) and m.rmse != pytest.approx(paper.metrics["rmse"])


def test_a_plugin_controller_is_tuned_with_no_edit_outside_examples(data_out, den_out, dkn_out, tmp_path):
    work = inputs_only(data_out, tmp_path / "out")
    code, err = run_stage("pipelines.tune", f"out_dir={work}", *PLUGINS, "controller.methods=[lqr]",
                          "tune.trials=3", *TINY_TUNE)
    assert code == 0, err
    best = yaml.safe_load(artifacts.tuned_gains_path(work, "lqr").read_text())
    assert set(best["gains"]) == {"plugins.lqr.horizon", "plugins.lqr.q_rate", "plugins.lqr.r"}
    assert isinstance(best["gains"]["plugins.lqr.horizon"], int)
    code, err = run_stage("pipelines.control_case1", f"out_dir={work}", *PLUGINS, *TINY_CASE,
                          "controller.methods=[lqr]", "controller.gains=tuned", "record.enabled=false",
                          "readings.models=[]")
    assert code == 0, err
    prov = json.loads((artifacts.control_dir(artifacts.seed_root(work, 0, "tuned"), 1) / "provenance.json").read_text())
    assert prov["tuned_gains"]["lqr"] == best["gains"]


def test_the_monte_carlo_study_keys_and_records_the_tuned_gains(tuned, tmp_path):
    from tests.conftest import TINY_MC

    work = inputs_only(tuned, tmp_path / "out", ("dataset", "models", "tuning"))
    path = artifacts.tuned_gains_path(work, "dk_fosmc")
    doc = yaml.safe_load(path.read_text())
    doc["gains"] |= {"kp": 2.5}
    path.write_text(yaml.safe_dump(doc))
    args = [f"out_dir={work}", *TINY_MC, "controller=dk_fosmc", "mc.ablation.episodes=0", "mc.reference=dk_fosmc",
            "record.enabled=false", "mc.episodes=2"]
    provenance = {}
    for gains in ("paper", "tuned"):
        code, err = run_stage("pipelines.monte_carlo", *args, f"controller.gains={gains}")
        assert code == 0, err
        d = artifacts.monte_carlo_dir(artifacts.seed_root(work, 0, gains))
        provenance[gains] = json.loads((d / "provenance.json").read_text())
    assert provenance["paper"]["store_key"] != provenance["tuned"]["store_key"]
    assert provenance["tuned"]["tuned_gains"] == {"dk_fosmc": doc["gains"]} and "tuned_gains" not in provenance["paper"]


def test_the_report_says_how_much_of_the_tuning_gain_survives_held_out():
    """Objective 1.0 at the paper's gains and 0.5 tuned on the tuning draws; held out, seed 0 goes from 1.0 to 0.75
    (half the gain survives) and seed 1 from 1.0 to 1.2 (worse): the claim fails on one seed of two, the table says so."""
    from ffsr.report import tuning as report

    def frame(rmse, success=True):
        return pd.DataFrame({"variant": "dk_fosmc", "rmse": [rmse] * 4, "initial_error": 1.0, "final_error": 0.001,
                             "success": success, "failed": False, "itse": 1.0, "isci": 2.0})
    trials = pd.DataFrame({"trial": [0, 1], "state": ["complete", "complete"], "objective": [1.0, 0.5],
                           "best_so_far": [1.0, 0.5]})
    study = report.Study(trials, {"trial": 1, "objective": 0.5, "params": {"kp": 2.0, "K": 0.5}},
                         pd.DataFrame({"parameter": ["kp"], "importance": [1.0]}))
    lines = report.section({"dk_fosmc": study}, {"dk_fosmc": "DK-FOSMC"}, {"dk_fosmc": {"kp": 1.0, "K": [200, 0.2]}},
                           {0: frame(0.99), 1: frame(0.99)}, {0: frame(0.75), 1: frame(1.2)}, None,
                           {"trials": 2, "draws": 4, "sampler": "tpe", "seed": 0})
    table = next(line for line in lines if isinstance(line, str) and line.startswith("| controller | best trial"))
    header, _, row = table.splitlines()
    cells = lambda text: [c.strip() for c in text.strip().strip("|").split("|")]   # noqa: E731
    values = dict(zip(cells(header), cells(row)))
    assert float(values["survives"]) == pytest.approx(0.48)              # (0.99 - 0.75) / (1.0 - 0.5)
    assert float(values["survives on seeds"]) == pytest.approx(-0.02)    # (0.99 - 1.0) / 0.5: RMSE capped at 1
    (claim,) = [b for b in lines if not isinstance(b, str)]
    assert not claim.holds and "lower on 1 of 2 seeds" in claim.numbers
    assert any("scale 0.5" in line for line in lines if isinstance(line, str))
    assert report.costs(frame(0.3, success=False), "dk_fosmc").tolist() == [10.001] * 4


def test_a_study_starts_from_the_paper_and_the_paper_scale_from_its_gains(tuned, tmp_path):
    """With tuned gains present, the tuning stage still refuses controller.gains=tuned (a study starts at the
    configured gains), and so does the paper-scale reconstruction (the paper's numbers are at its gains)."""
    work = inputs_only(tuned, tmp_path / "out", ("dataset", "models", "tuning"))
    code, err = run_stage("pipelines.tune", f"out_dir={work}", "controller=dk_fosmc", "controller.gains=tuned",
                          *TINY_TUNE)
    assert code == 2 and "controller.gains: a study starts from the configured gains" in err, err
    code, err = run_stage("pipelines.paper_scale", f"out_dir={work}", "controller.model=dkn_d16",
                          "controller.gains=tuned")
    assert code == 2 and "controller.gains: the paper's scale is found" in err, err
    assert not (work / "paper_scale").exists()


def test_an_integer_range_is_made_of_integers_and_a_gain_is_declared_once():
    from ffsr.plugins import load

    plugins = load({"lqr": {"_target_": "examples.lqr.spec", "horizon": 50, "q_theta": 20.0, "q_rate": 0.2,
                            "r": 0.01}})
    spec, own = plugins.controllers["lqr"], plugins.settings["lqr"]
    (h,) = [g for g in space.gains(spec, settings_of(), own, {"horizon": [4.5, 60.7]}) if g.name == "horizon"]
    assert (h.low, h.high) == (5, 60)
    with pytest.raises(ConfigError, match="an integer range needs two integers"):
        space.gains(spec, settings_of(), own, {"horizon": [0.2, 0.9]})
    from typing import ClassVar

    from ffsr.schema import Real, Settings, param, search

    class Own(Settings):
        KEY: ClassVar[str] = "plugins.twice"
        kp: Real = param(gt=0, doc="a gain named as the shared one", tune=search(0.5, 2.0))
    twice = registry.ControllerSpec("twice", "twice", lambda c: None, settings=Own, tunes=("kp",))
    with pytest.raises(ConfigError, match="declares the gain 'kp' twice"):
        space.gains(twice, settings_of(), Own(kp=1.0))
