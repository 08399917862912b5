"""Training seeds (docs/seeds.md): per-seed models differ by their seed alone, seed 0 is the pipeline's own
models, claims are counted from the per-seed rows, the Monte Carlo pairs stay paired, DK-FOSMC's linearised loop
against a step-by-step simulation, the tables over seeds end to end, and one-line errors."""
import json
import pickle

import numpy as np
import pandas as pd
import pytest
import torch

from ffsr import artifacts
from ffsr.config import ConfigError, TablesSettings, TrainSeedSettings
from ffsr.learn import registry as models
from ffsr.learn.fit import training_seed
from ffsr.report import document
from ffsr.report.claims import claims_json
from ffsr.report.tables import case_table
from ffsr.studies import seeds as seed_study
from ffsr.study.stats import base_of
from tests.conftest import TINY_CASE, TINY_DEN, TINY_DKN, TINY_DKN_MULTISTEP, TINY_MC, TINY_TABLES
from tests.stage_utils import compose_stage, group, inputs_only, long_sentences, run_cli, run_stage, whole_report

SEED1 = ["train.seed=1"]


@pytest.fixture(scope="module")
def seed1_models(data_out, den_out, dkn_out, dkn_multistep_out, tmp_path_factory):
    """Seed 1 of the tiny pipeline's DEN l=3, DKN d=16 and its multi-step variant, beside seed 0's in a copy of the
    session's out_dir: the session's stays what the other files' tests read, whichever runs first."""
    from pipelines import train_den, train_dkn

    out = inputs_only(data_out, tmp_path_factory.mktemp("seeds") / "out", ("dataset", "models"))
    train_den.run(compose_stage("train_den", out, [*TINY_DEN, *SEED1]))
    train_dkn.run(compose_stage("train_dkn", out, [*TINY_DKN, *SEED1]))
    train_dkn.run(compose_stage("train_dkn", out, [*TINY_DKN_MULTISTEP, *SEED1]))
    return out


def test_a_seed_changes_only_the_seed(seed1_models, den_out):
    out = seed1_models
    a, b = (torch.load(artifacts.model_dir(out, n) / "model.ckpt", weights_only=False) for n in ("den_l3", "den_l3_seed1"))
    assert a["hyper_parameters"] == b["hyper_parameters"]             # the same network, data and settings
    wa, wb = (np.load(artifacts.model_dir(out, n) / "den.npz") for n in ("den_l3", "den_l3_seed1"))
    assert wa["W0"].shape == wb["W0"].shape and not np.array_equal(wa["W0"], wb["W0"])   # another training run
    ma, mb = (json.loads((artifacts.model_dir(out, n) / "metrics.json").read_text()) for n in ("den_l3", "den_l3_seed1"))
    assert set(mb) - set(ma) == {"train_seed"} and mb["train_seed"] == 1 and "train_seed" not in ma
    assert ma["seed"] == 0 and mb["seed"] == training_seed(0, 1) != 0
    assert ma["test_rmse_one_step"] != mb["test_rmse_one_step"]


def test_seed_zero_is_the_pipelines_own_model():
    """train.seed=0 trains with the stage's seed and writes the unsuffixed path: seed 0's bytes never move."""
    assert training_seed(0, 0) == 0 and training_seed(7, 0) == 7
    assert len({training_seed(0, k) for k in range(1, 50)} | {training_seed(1, k) for k in range(1, 50)}) == 98
    assert artifacts.seeded("den_l3", 0) == "den_l3" and artifacts.seeded("dkn_d30_multistep", 2) == "dkn_d30_multistep_seed2"
    assert artifacts.seed_root("out", 0).as_posix() == "out" and artifacts.seed_root("out", 3).as_posix() == "out/seeds/seed3"
    spec = models.resolve("dkn_d30_multistep_seed2", "lifted")
    assert spec.name == "dkn_d30_multistep_seed2" and spec.for_seed(0).name == "dkn_d30_multistep"
    assert [str(p) for p in spec.inputs("o")] == ["o/models/dkn_d30_multistep_seed2/dkn.npz"]
    assert models.resolve("linear", "lifted").for_seed(3).name == "linear"      # a least-squares fit has no seed
    assert pickle.loads(pickle.dumps(spec.for_seed(5))).name == "dkn_d30_multistep_seed5"   # specs go to workers


def _case_rows(itse: dict[str, float]) -> pd.DataFrame:
    """A case's metrics.csv where each controller has ITSE ``itse[method]`` and the rest fixed."""
    rows = []
    for m, v in itse.items():
        rows.append({"method": m, "failed": False, "reason": "", "rmse": v / 1000, "itse": v, "itse_seconds": v / 100,
                     "isci": 100.0, "isci_first_second": 10.0, "attitude_disturbance": 1.0, "initial_error": 0.17,
                     "final_error": 0.001, "settling_time": 3.0, "qp_failures": 0})
    return pd.DataFrame(rows)


def test_k_of_s_is_counted_from_the_per_seed_rows():
    """A constructed case where "TFO-MPC has the lowest ITSE" holds on seeds 0 and 2 and fails on seed 1."""
    paper = group(TablesSettings, "tables").paper_table5
    controllers = {m: {"label": m, "paper_column": i} for i, m in enumerate(("tfo_mpc", "dk_mpc", "dk_fosmc",
                                                                              "exp_ctfosmc"))}
    itse = {0: {"tfo_mpc": 10.0, "dk_mpc": 30.0, "dk_fosmc": 20.0, "exp_ctfosmc": 25.0},
            1: {"tfo_mpc": 22.0, "dk_mpc": 30.0, "dk_fosmc": 20.0, "exp_ctfosmc": 25.0},
            2: {"tfo_mpc": 12.0, "dk_mpc": 30.0, "dk_fosmc": 20.0, "exp_ctfosmc": 25.0}}
    per_seed = {k: claims_json([document.case_section(1, case_table(_case_rows(v), paper, controllers), controllers)])
                for k, v in itse.items()}
    counts = seed_study.claim_counts(per_seed).set_index("claim")
    row = counts.loc["case1/tfo_mpc_has_the_lowest_itse"]
    assert (row.holds, row.evaluated, row.status, row.seeds_holding) == (2, 3, "depends on the seed", "0 2")
    assert row.seed0 and row.changes and row.states == "holds 2, contradicted 1"
    # seed 3: TFO-MPC's ITSE equal to DK-FOSMC's, the lowest: a tie, counted as its own state
    tied = {**itse[1], "tfo_mpc": 20.0}
    per_seed[3] = claims_json([document.case_section(1, case_table(_case_rows(tied), paper, controllers), controllers)])
    assert per_seed[3]["case1/tfo_mpc_has_the_lowest_itse"]["state"] == "tied"
    assert seed_study.claim_counts(per_seed).set_index("claim").loc["case1/tfo_mpc_has_the_lowest_itse"].states == \
        "holds 2, contradicted 1, tied 1"
    del per_seed[3]
    worst = counts.loc["case1/dk_mpc_has_the_worst_rmse_and_itse_slowest_least_precise"]
    assert (worst.holds, worst.evaluated) == (3, 3) and worst.status == "finding" and not worst.changes
    assert seed_study.claim_counts({0: per_seed[0]}).status.eq("seed 0 only").all()


def test_pooled_episodes_keep_each_pair_paired():
    rng = np.random.default_rng(0)
    frames = {k: pd.DataFrame({"episode": np.repeat(np.arange(n), 2), "variant": ["a", "b"] * n,
                               "rmse": rng.random(2 * n), "kind": ["fixed", "fixed"] * n})
              for k, n in ((0, 5), (1, 4), (2, 4))}
    pooled, draws = seed_study.pooled_episodes(frames)
    assert draws == 4 and len(pooled) == 3 * 4 * 2
    for e, g in pooled.groupby("episode"):
        assert set(g.variant) == {"a", "b"} and g.train_seed.nunique() == 1 and g.draw.nunique() == 1
        assert e == g.draw.iloc[0] * 3 + [0, 1, 2].index(g.train_seed.iloc[0])
    ab = pooled[pooled.episode < 2 * 3]                       # the first two draws of every seed
    assert set(zip(ab.draw, ab.train_seed)) == {(d, k) for d in (0, 1) for k in (0, 1, 2)}
    row = pooled[(pooled.train_seed == 1) & (pooled.draw == 3) & (pooled.variant == "b")].rmse.item()
    assert row == frames[1][(frames[1].episode == 3) & (frames[1].variant == "b")].rmse.item()


@pytest.fixture(scope="module")
def seed1_outputs(seed1_models, cases_out, mc_out, prediction_out):
    """Seed 1's closed loop: both cases with all four controllers, the Monte Carlo study (seed 0's copied beside it)."""
    import shutil

    from pipelines import control_case1, control_case2, monte_carlo

    out = seed1_models
    for part in ("control", "monte_carlo", "prediction"):
        shutil.copytree(cases_out[0] / part, out / part)
    control_case2.run(compose_stage("control_case2", out, [*TINY_CASE, "record.enabled=false"]))   # all four
    for stage in (control_case1, control_case2):
        stage.run(compose_stage(stage.__name__.rsplit(".", 1)[1], out, [*TINY_CASE, "record.enabled=false", *SEED1]))
    monte_carlo.run(compose_stage("monte_carlo", out, [*TINY_MC, "record.enabled=false", *SEED1]))
    return out


@pytest.mark.slow
def test_tables_over_seeds(seed1_outputs, robot):
    from pipelines import tables

    out = seed1_outputs
    seed0 = {p.name: p.read_bytes() for p in artifacts.control_dir(out, 1).iterdir() if p.suffix == ".csv"}
    res = tables.run(compose_stage("tables", out, [*TINY_TABLES, "train.seeds=[1]", "train.dkn_dims=[16]"]))
    assert {p.name: p.read_bytes() for p in artifacts.control_dir(out, 1).iterdir() if p.suffix == ".csv"} == seed0
    d = artifacts.tables_dir(out)
    t5 = pd.read_csv(d / "table5_case1_over_seeds.csv").set_index("method")
    m0 = pd.read_csv(artifacts.control_dir(out, 1) / "metrics.csv").set_index("method")
    m1 = pd.read_csv(artifacts.control_dir(artifacts.seed_root(out, 1), 1) / "metrics.csv").set_index("method")
    for m in m0.index:
        assert t5.loc[m, "rmse_seed0"] == pytest.approx(m0.loc[m, "rmse"])
        assert t5.loc[m, "rmse_min"] == pytest.approx(min(m0.loc[m, "rmse"], m1.loc[m, "rmse"]))
        assert t5.loc[m, "seeds"] == 2
    counts = pd.read_csv(d / "claims_over_seeds.csv").set_index("claim")
    claims = json.loads(artifacts.claims_path(out).read_text())
    c = "case1/tfo_mpc_has_the_lowest_itse"
    assert counts.loc[c, "evaluated"] == 2 and bool(counts.loc[c, "seed0"]) == claims[c]["holds"]
    pooled = pd.read_csv(d / "monte_carlo_summary_over_seeds.csv")
    assert pooled[(pooled.targets == "all") & (pooled.variant == "tfo_mpc")].episodes.item() == 2 * 4
    report = whole_report(out)
    assert "# Training seeds" in report and "# Monte Carlo study over training seeds" in report
    assert not long_sentences(report)
    # over 2 seeds no p goes below the exact sign-flip test's floor, 2 / 2^2; every test is in its family's table once
    from ffsr.report.claims import STATES
    from ffsr.study.stats import seeds_floor
    page = (artifacts.report_pages_dir(out) / "monte_carlo_seeds.md").read_text()
    rows = [r.split("|") for r in page.splitlines() if r.startswith("| ") and r.count("|") == 9]
    ps = [float(r[5]) for r in rows if r[8].strip() in STATES]
    assert len(ps) >= 9 and min(ps) >= seeds_floor(2) == 0.5
    assert "# Why DK-FOSMC settles on one seed and not another" not in report
    assert {"table3_over_seeds", "claims_over_seeds", "ablation_over_seeds"} <= set(res["seeds"])


@pytest.mark.slow
def test_the_model_swap_crosses_the_seeds_and_its_diagonal_is_each_seeds_own_study(seed1_outputs):
    """Seeds 0 and 1 crossed: four pairings on the Monte Carlo's draws; (k, k) gives seed k's own Monte Carlo rows
    (the same plants, starts and targets, the same models), the other two name the other seed's network."""
    from pipelines import model_swap

    out = seed1_outputs
    tiny = [o for o in TINY_MC if not o.startswith("record.")]
    res = model_swap.run(compose_stage("model_swap", out, [*tiny, "model_swap.seeds=[0,1]", "model_swap.episodes=4",
                                                          "model_swap.psi_every=10"]))
    frame = res["frame"]
    assert sorted(set(zip(frame.den_seed, frame.dkn_seed))) == [(0, 0), (0, 1), (1, 0), (1, 1)]
    prov = json.loads((artifacts.model_swap_dir(out) / "provenance.json").read_text())
    assert prov["pairings"]["1,0"] == {"store_key": prov["pairings"]["1,0"]["store_key"], "jacobian": "den_l3_seed1",
                                       "model": "dkn_d16"}
    for k in (0, 1):
        own = pd.read_parquet(artifacts.monte_carlo_dir(artifacts.seed_root(out, k)) / "episodes.parquet")
        own = own[own.variant.map(base_of) == own.variant].set_index(["episode", "variant"]).sort_index()
        mine = frame[(frame.den_seed == k) & (frame.dkn_seed == k)].set_index(["episode", "variant"]).sort_index()
        assert list(mine.index) == list(own.index)
        assert np.allclose(mine.rmse, own.rmse, rtol=1e-9, atol=0) and (mine.success == own.success).all()
    ok = frame[~frame.failed]
    assert (np.isfinite(ok.psi_error) & (ok.psi_error > 0)).all() and ok.torque_limit_share.between(0, 1).all()
    summary = pd.read_csv(artifacts.model_swap_dir(out) / "summary.csv")
    assert len(summary) == 4 * frame.method.nunique()
    from ffsr.report import model_swap as swap_report
    from ffsr.report.claims import render
    text = "\n".join(render(swap_report.section(artifacts.model_swap_dir(out), 0.01).blocks))
    assert "2 x 2 pairings on the same 4 Monte Carlo draws" in text and "| DEN seed 1 |" in text
    assert "The seeds' networks and their own pair's success" in text or "nothing to attribute" in text


def test_bad_seed_lists_are_one_line():
    for seeds, message in (("[0,1]", "0 is the pipeline's own models"), ("[1,1]", "seed 1 repeated"),
                           ("[-1]", "train.seeds")):
        with pytest.raises(ConfigError, match=message):
            group(TrainSeedSettings, "tables", [f"train.seeds={seeds}"])
    with pytest.raises(ConfigError, match="train.seed"):
        group(TrainSeedSettings, "tables", ["train.seed=-2"])


@pytest.mark.slow
def test_a_seed_not_trained_is_one_line(cases_out, mc_out, prediction_out, tmp_path):
    """A closed-loop stage on seed 5's models, and the tables counting a seed nobody ran: one line naming the
    stage that makes what is missing, exit 2, nothing written."""
    out = cases_out[0]
    code, err = run_stage("pipelines.control_case1", f"out_dir={out}", *TINY_CASE, "train.seed=5")
    assert code == 2 and "train.seed=5` stage first" in err and len(err.strip().splitlines()) == 1
    assert not artifacts.seed_root(out, 5).exists()
    before = sorted(p.name for p in artifacts.tables_dir(out).iterdir()) if artifacts.tables_dir(out).exists() else None
    code, err = run_stage("pipelines.tables", f"out_dir={out}", *TINY_TABLES, "train.seeds=[5]", "train.dkn_dims=[16]")
    assert code == 2 and "train_den den.hidden_layers=3 train.seed=5` stage first" in err, err
    assert (sorted(p.name for p in artifacts.tables_dir(out).iterdir()) if artifacts.tables_dir(out).exists() else None) == before
    r = run_cli("pipelines.train_den", f"out_dir={tmp_path}", "train.seeds=[2,2]")
    assert r.returncode == 2 and "train.seeds: seed 2 repeated" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.slow
def test_seeds_train_as_a_multirun_through_submitit(data_out, tmp_path):
    """The per-seed trainings are independent jobs: a Hydra multirun on submitit (local here, slurm on a cluster)."""
    work = inputs_only(data_out, tmp_path / "out", ("dataset",))
    r = run_cli("pipelines.train_den", "-m", f"out_dir={work}", *TINY_DEN, "den.max_epochs=2", "train.seed=1,2",
                "hydra/launcher=submitit_local")
    assert r.returncode == 0, r.stderr[-2000:]
    for k in (1, 2):
        assert (artifacts.model_dir(work, f"den_l3_seed{k}") / "den.npz").is_file()


def test_the_map_and_capture_over_seeds_keep_the_points_every_seed_ran():
    from ffsr.report.seeds import _per_seed

    s0 = pd.DataFrame({"mass": [50.0, 50.0, 100.0], "method": ["tfo_mpc", "dk_fosmc", "tfo_mpc"],
                       "recovered_rate": [1.0, 0.5, 0.9]})
    s1 = pd.DataFrame({"mass": [50.0, 100.0, 50.0], "method": ["dk_fosmc", "tfo_mpc", "tfo_mpc"],
                       "recovered_rate": [0.25, 0.8, 1.0]})
    s2 = pd.DataFrame({"mass": [50.0], "method": ["tfo_mpc"], "recovered_rate": [0.75]})
    t = _per_seed({0: s0, 1: s1}, ["mass", "method"], "recovered_rate")
    assert t.to_dict("records") == [{"mass": 50.0, "method": "dk_fosmc", "seed0": 0.5, "seed1": 0.25},
                                    {"mass": 50.0, "method": "tfo_mpc", "seed0": 1.0, "seed1": 1.0},
                                    {"mass": 100.0, "method": "tfo_mpc", "seed0": 0.9, "seed1": 0.8}]
    assert _per_seed({0: s0, 2: s2}, ["mass", "method"], "recovered_rate").to_dict("records") == [
        {"mass": 50.0, "method": "tfo_mpc", "seed0": 1.0, "seed2": 0.75}]


def test_a_rate_over_seeds_has_a_wilson_interval_that_does_not_collapse_and_counts_the_seeds_spread():
    proportion = pytest.importorskip("statsmodels.stats.proportion")
    proportion_confint = proportion.proportion_confint

    from ffsr.studies.seeds import rate_interval

    # every run of 5 seeds x 100 succeeds: the bootstrap's interval would be [1, 1]; the seeds agree, so every run counts
    p, low, high = rate_interval(np.full(5, 100), np.full(5, 100), 0.95)
    assert p == high == 1.0 and low == pytest.approx(proportion_confint(500, 500, 0.05, "wilson")[0], abs=1e-12)
    assert low < 0.995
    # seeds that agree exactly: the pooled Wilson interval of every run
    p, low, high = rate_interval(np.array([90, 90, 90]), np.array([100, 100, 100]), 0.95)
    assert (low, high) == pytest.approx(proportion_confint(270, 300, 0.05, "wilson"), abs=1e-12)
    # seeds that split 60 / 90 %: the cluster-robust variance S / (S - 1) sum n_i^2 (p_i - p)^2 / N^2 over the
    # binomial p (1 - p) / N is the design effect, the interval Wilson's at N over it
    succ, runs = np.array([60, 90, 60, 90]), np.full(4, 100)
    p, low, high = rate_interval(succ, runs, 0.95)
    robust = 4 / 3 * (4 * 100 ** 2 * 0.15 ** 2) / 400 ** 2
    n_eff = 400 / (robust / (0.75 * 0.25 / 400))
    assert p == 0.75 and (low, high) == pytest.approx(proportion_confint(0.75 * n_eff, n_eff, 0.05, "wilson"), abs=1e-12)
    assert 4 < n_eff < 400
    # seeds that split 0 / 100 %: never fewer effective runs than seeds; a seed of one run does not dominate
    assert rate_interval(np.array([0, 100, 0, 100]), np.full(4, 100), 0.95)[1:] == pytest.approx(
        proportion_confint(2, 4, 0.05, "wilson"), abs=1e-12)
    p, low, high = rate_interval(np.array([100, 100, 0]), np.array([100, 100, 1]), 0.95)
    assert p == pytest.approx(200 / 201) and low > 0.3


def test_the_success_interval_over_seeds_reads_each_rows_subset_and_is_wilsons_on_one_seed():
    from ffsr.study.inference import wilson
    from ffsr.study.stats import summarize

    rng = np.random.default_rng(1)
    rows = [{"episode": d, "train_seed": k, "draw": d, "variant": v, "method": v, "model": "m",
             "kind": "fixed" if d % 2 else "circle", "failed": False, "qp_failures": 0,
             "success": bool(v == "a" or rng.random() < 0.5 + 0.4 * k), **{m: 1.0 for m in
             ("rmse", "itse", "isci", "attitude_disturbance", "final_error")}}
            for k in (0, 1) for d in range(40) for v in ("a", "b")]
    frame = pd.DataFrame(rows)
    one = frame[frame.train_seed == 0]
    s1 = summarize(one, 0.95, 200, 0, "a", 10)
    assert seed_study.with_rate_intervals(s1, one, 0.95, 10)[["success_ci_low", "success_ci_high"]].equals(
        s1[["success_ci_low", "success_ci_high"]])   # one seed: Wilson's, as summarize gives
    both = summarize(frame, 0.95, 200, 0, "a", 10)
    out = seed_study.with_rate_intervals(both, frame, 0.95, 10).set_index(["targets", "variant"])
    for targets, part in (("all", frame), ("fixed", frame[frame.kind == "fixed"]), ("ablation", frame[frame.draw < 10])):
        g = part[part.variant == "b"].groupby("train_seed").success
        assert tuple(out.loc[(targets, "b"), ["success_ci_low", "success_ci_high"]]) == pytest.approx(
            seed_study.rate_interval(g.sum().to_numpy(), g.count().to_numpy(), 0.95)[1:])
    a = out.loc[("all", "a")]
    assert a.success_rate == 1.0 and a.success_ci_low == pytest.approx(wilson(80, 80, 0.95)[0]) and a.success_ci_low < 1
