"""The generated sentences follow the numbers: each verdict flips when the numbers do; controllers the
paper does not have get "-" and no claim."""
import json

import numpy as np
import pandas as pd
import pytest

from ffsr.config import PaperCaseTable
from ffsr.report import closed_loop, study
from ffsr.report.claims import STATES, render
from ffsr.report.tables import case_table, markdown, table_mc
from ffsr.study.stats import summarize
from tests.stage_utils import sentences

SIG = 0.05   # the level these constructed summaries are tested at

VARIANTS = ("tfo_mpc", "dk_mpc", "dk_fosmc", "exp_ctfosmc")
CONTROLLERS = {v: {"label": v.upper(), "paper_column": i} for i, v in enumerate(VARIANTS)}
PLUGIN = {"lqr": {"label": "LQR", "paper_column": None}}
MODELS = {"linear": {"label": "no lifting", "kind": "lifted"}, "dkn_d30": {"label": "DKN d=30", "kind": "lifted"}}


def summary(rmse, itse, isci, p=0.001, targets="all", success=(0.9, 0.5, 0.7, 0.6), extra=()):
    """A constructed summary row per variant (for the tables, which read only the summary)."""
    rows = []
    for i, v in enumerate(VARIANTS + tuple(extra)):
        r = {"targets": targets, "variant": v, "method": v.split("@")[0], "model": "m", "episodes": 30,
             "n_failed": 0, "qp_failures": 0, "success_rate": success[i], "success_ci_low": 0.0, "success_ci_high": 1.0}
        for m, vals in (("rmse", rmse), ("itse", itse), ("isci", isci), ("attitude_disturbance", (2, 1, 4, 3, 3, 3)),
                        ("final_error", (1, 2, 3, 4, 1, 1))):
            r |= {f"{m}_mean": vals[i], f"{m}_ci_low": vals[i] * 0.9, f"{m}_ci_high": vals[i] * 1.1,
                  f"p_{m}_vs_tfo_mpc": np.nan if v == "tfo_mpc" else p, f"p_{m}_vs_base": p if "@" in v else np.nan}
        rows.append(r)
    return pd.DataFrame(rows)


METRICS = ("rmse", "itse", "isci", "attitude_disturbance", "final_error")


def episodes(rmse, itse, isci, success=(0.9, 0.5, 0.7, 0.6), extra=(), draws=100, noise=0.01, seed=0,
             ablation=50, failed=None) -> pd.DataFrame:
    """Monte Carlo episodes with exactly these means per variant (``noise``: each run's own scatter, relative; every
    draw's difficulty shared by all variants), the first round(rate * draws) draws successful, ablation variants
    (``<c>@<m>``) on the first ``ablation`` draws, and ``failed[v]`` runs of v failed (its last draws)."""
    rng = np.random.default_rng(seed)
    blocks = [slice(0, min(ablation, draws)), slice(min(ablation, draws), draws)]   # means exact on each

    def centred(x):
        for b in blocks:
            if b.stop > b.start:
                x[b] -= x[b].mean(0)
        return x
    shared = centred(rng.uniform(-0.5, 0.5, draws))
    rows = []
    for i, v in enumerate(VARIANTS + tuple(extra)):
        n = ablation if "@" in v else draws
        means = dict(zip(METRICS, (rmse[i], itse[i], isci[i], (2, 1, 4, 3, 3, 3)[i], (1, 2, 3, 4, 1, 1)[i])))
        z = centred(rng.standard_normal((draws, len(METRICS))))
        k = round(success[i] * n)
        for d in range(n):
            row = {"episode": d, "variant": v, "method": v.split("@")[0], "model": "m", "kind": "fixed" if d % 2 else
                   "circle", "failed": d >= n - (failed or {}).get(v, 0), "qp_failures": 0, "success": d < k}
            row |= {m: means[m] * (1 + shared[d] + noise * z[d, j]) for j, m in enumerate(METRICS)}
            row["success"] = row["success"] and not row["failed"]
            rows.append(row)
    return pd.DataFrame(rows)


def mc(frame, significance=SIG, controllers=CONTROLLERS, reference="tfo_mpc"):
    s = summarize(frame, 0.95, 1000, 0, reference, 50)
    return closed_loop.mc_claims(s, frame, 0.95, controllers, reference, significance)


def states(blocks):
    """Each claim line's state (holds, contradicted, tied, not shown), in order."""
    marks = {f"**{s}**": s for s in STATES}
    return [next(s for m, s in marks.items() if m in l) for l in render(blocks)
            if l.startswith("- ") and any(m in l for m in marks)]


def verdicts(blocks):
    return [s == "holds" for s in states(blocks)]


GOOD = dict(rmse=(0.01, 0.03, 0.02, 0.025), itse=(10, 90, 30, 40), isci=(100, 20, 300, 200))


def test_mc_claims_follow_means_and_significance():
    assert verdicts(mc(episodes(**GOOD))) == [True] * 9
    # the same means, each run scattered by 300 % over 10 draws: nothing is significant, nothing shown either way
    assert states(mc(episodes(**GOOD, noise=3.0, draws=10, ablation=10))) == ["not shown"] * 9
    worse = episodes(rmse=(0.04, 0.03, 0.02, 0.025), itse=(100, 90, 30, 40), isci=(500, 20, 300, 200),
                     success=(0.1, 0.5, 0.7, 0.6))
    # itse, TFO on DK-MPC, DK-MPC's ISCI, energy against DK-FOSMC and Exp-CTFOSMC, the attitude claims, DK-FOSMC on
    # Exp-CTFOSMC, success
    assert verdicts(mc(worse)) == [False, False, True, False, False, True, True, True, False]
    # every claim that does not hold here goes significantly the other way
    assert set(states(mc(worse))) == {"holds", "contradicted"}


def test_a_tie_is_a_tie():
    """TFO-MPC and Exp-CTFOSMC both succeed in every draw: "succeeds most often" is tied, and says with whom."""
    lines = render(mc(episodes(**GOOD, success=(1.0, 0.5, 0.7, 1.0))))
    (claim,) = [l for l in lines if "succeeds most often" in l]
    assert "**tied**: tied with EXP_CTFOSMC in SUCCESS (within 1 point)" in claim


def test_a_difference_inside_the_margin_is_a_tie_and_one_outside_it_is_not_shown():
    """Exp-CTFOSMC's ITSE 0.5 % above TFO-MPC's, measured to +-0.1 %: tied (within the 1 % margin); 3 % above it with
    a spread that hides the sign: not shown."""
    def itse_state(ratio, noise):
        frame = episodes(**GOOD, noise=0.0, draws=100)
        tfo, ex = (frame.variant == "tfo_mpc"), (frame.variant == "exp_ctfosmc")
        z = np.random.default_rng(2).standard_normal(100)
        frame.loc[ex, "itse"] = frame.loc[tfo, "itse"].to_numpy() * (ratio + noise * z)
        (claim,) = [l for l in render(mc(frame)) if "lowest mean ITSE" in l]
        return claim
    assert "**tied**" in itse_state(1.005, 0.001) and "tied with EXP_CTFOSMC in ITSE (within 1%)" in itse_state(1.005, 0.001)
    assert "**not shown**" in itse_state(1.03, 0.5) and "not shown better than EXP_CTFOSMC in ITSE" in itse_state(1.03, 0.5)


def test_holm_turns_a_claim_that_one_test_alone_would_pass():
    """DK-FOSMC beats Exp-CTFOSMC in RMSE with p between the level over the family and the level: alone it would
    hold, in the family of the section's tests (the others not significant: every run scattered by 1000 %) it does
    not."""
    frame = episodes(**GOOD, noise=10.0, draws=100, seed=3)
    fo, ex = (frame.variant == "dk_fosmc"), (frame.variant == "exp_ctfosmc")
    z = np.random.default_rng(1).standard_normal(100)
    z = (z - z.mean()) / z.std()
    frame.loc[ex, "rmse"] = frame.loc[fo, "rmse"].to_numpy() + 2.6e-4 + 1e-3 * z   # t = 2.6
    lines = render(mc(frame))
    (claim,) = [l for l in lines if "DK-FOSMC (learned) beats" in l]
    (row,) = [l for l in lines if l.startswith("| DK_FOSMC | EXP_CTFOSMC | RMSE |")]
    p, holm_p = (float(x) for x in row.split("|")[5:7])
    assert p < SIG <= holm_p and "**not shown**" in claim and row.endswith("| not shown |")


def test_a_failed_run_counts_against_success_and_is_out_of_the_means():
    frame = episodes(**GOOD, success=(1.0, 0.5, 0.7, 0.6), failed={"tfo_mpc": 30})
    lines = render(mc(frame))
    assert "- Faulted runs (left out of the means, counted as no success): TFO_MPC 30." in lines
    (claim,) = [l for l in lines if "succeeds most often" in l]
    assert "TFO_MPC 0.7" in claim
    (itse,) = [l for l in lines if "lowest mean ITSE" in l]
    assert any(l.startswith("| TFO_MPC | DK_FOSMC | ITSE |") and "| 70 |" in l for l in lines)


def test_mc_claims_list_a_plugin_beside_the_paper_and_skip_when_the_reference_is_not_the_proposed():
    frame = episodes(rmse=(0.01, 0.03, 0.02, 0.025, 0.05), itse=(10, 90, 30, 40, 50), isci=(100, 20, 300, 200, 9),
                     success=(0.9, 0.5, 0.7, 0.6, 0.4), extra=("lqr",), ablation=100)
    frame.loc[frame.variant == "lqr", "method"] = "lqr"
    lines = render(mc(frame, controllers=CONTROLLERS | PLUGIN))
    assert verdicts(lines) == [True] * 9   # the rankings are the paper's four
    assert any(l.startswith("- LQR (not in the paper): RMSE 0.05") and "no claim" in l for l in lines)
    assert "not tested" in mc(frame, controllers=CONTROLLERS | PLUGIN, reference="lqr")[0]


def _ablation(nl_rmse: float, noise: float = 0.01, extra=("tfo_mpc@linear",), rmse_extra=None):
    rmse = (0.01, 0.03, 0.02, 0.025, *(rmse_extra or (nl_rmse,)))
    frame = episodes(rmse=rmse, itse=tuple(r * 1000 for r in rmse), isci=(100, 20, 300, 200, *[100] * len(extra)),
                     success=(0.9, 0.5, 0.7, 0.6, *[0.8] * len(extra)), extra=extra, noise=noise)
    return summarize(frame, 0.95, 1000, 0, "tfo_mpc", 50), frame


def test_ablation_verdict_needs_a_gain_beyond_the_margin():
    def run(nl, noise=0.01):
        s, f = _ablation(nl, noise)
        table, blocks = closed_loop.ablation_report(s, f, CONTROLLERS, MODELS, "dkn_d30", SIG)
        return table, render(blocks)
    table, lines = run(0.02)
    assert list(table.variant) == ["tfo_mpc@dkn_d30", "tfo_mpc@linear"]
    claim = [l for l in lines if "Koopman lifting" in l]
    assert len(claim) == 1 and "**holds**" in claim[0]
    assert "**not shown**" in " ".join(l for l in run(0.02, noise=5.0)[1] if "Koopman" in l)   # noise
    assert "**contradicted**" in " ".join(l for l in run(0.009)[1] if "Koopman" in l)          # no lifting is better
    # 5.3 % better, precisely measured, but not beyond the 5 % margin by the one-sided test
    tiny = " ".join(l for l in run(0.01056, noise=0.2)[1] if "Koopman" in l)
    assert "**not shown**: +5.3% in RMSE" in tiny and "not shown to exceed the 5%" in tiny


def test_case_and_mc_tables_take_paper_columns_from_the_controllers():
    paper = PaperCaseTable(rmse=np.array([2.0, 4, 6, 8]), itse=np.ones(4), isci=np.ones(4))
    metrics = pd.DataFrame([{"method": m, "failed": False, "rmse": 1.0, "itse": 1.0, "isci": 1.0, "initial_error": 0.1,
                             "final_error": 0.0, "settling_time": 1.0, "attitude_disturbance": 1.0,
                             "isci_first_second": 1.0, "qp_failures": 0} for m in ("dk_mpc", "lqr")])
    t = case_table(metrics, paper, CONTROLLERS | PLUGIN)
    assert t.rmse_paper.iloc[0] == 4.0 and np.isnan(t.rmse_paper.iloc[1]) and np.isnan(t.rmse_ratio.iloc[1])
    assert "| lqr | False | 1 | - | - |" in markdown(t)
    s = pd.concat([summary((1, 2, 3, 4), (1, 2, 3, 4), (1, 2, 3, 4), targets=k) for k in ("fixed", "circle")])
    mc = table_mc(s, {k: paper for k in ("fixed", "circle")}, CONTROLLERS)
    assert list(mc.paper_table) == [5] * 4 + [6] * 4 and np.allclose(mc.rmse_ratio, 0.5)


def test_case_claims_skip_without_the_four_and_note_the_others():
    paper = PaperCaseTable(rmse=np.ones(4), itse=np.ones(4), isci=np.ones(4))
    rows = [{"method": m, "failed": False, "rmse": r, "itse": r, "isci": 1.0 / r, "initial_error": 0.1,
             "final_error": 0.0, "settling_time": 1.0, "attitude_disturbance": r, "isci_first_second": 1.0 / r,
             "qp_failures": 0} for m, r in (("tfo_mpc", 1.0), ("dk_mpc", 4.0), ("dk_fosmc", 2.0), ("exp_ctfosmc", 3.0),
                                            ("lqr", 5.0))]
    t = case_table(pd.DataFrame(rows), paper, CONTROLLERS | PLUGIN)
    claims, notes = closed_loop.case_claims(1, t, CONTROLLERS | PLUGIN)
    assert len(claims) == 11 and claims[0].holds and any(n.startswith("- LQR (not in the paper)") for n in notes)
    skipped, _ = closed_loop.case_claims(1, t[t.method != "dk_mpc"], CONTROLLERS | PLUGIN)
    assert len(skipped) == 1 and "not all four" in skipped[0].line()


def _case(failed=(), itse=None):
    paper = PaperCaseTable(rmse=np.ones(4), itse=np.ones(4), isci=np.ones(4))
    rows = [{"method": m, "failed": m in failed, "rmse": r, "itse": (itse or {}).get(m, r), "isci": 1.0 / r,
             "initial_error": 0.1, "final_error": 0.0, "settling_time": 1.0, "attitude_disturbance": r,
             "isci_first_second": 1.0 / r, "qp_failures": 0}
            for m, r in (("tfo_mpc", 1.0), ("dk_mpc", 4.0), ("dk_fosmc", 2.0), ("exp_ctfosmc", 3.0))]
    claims, notes = closed_loop.case_claims(1, case_table(pd.DataFrame(rows), paper, CONTROLLERS), CONTROLLERS)
    return {c.text: c for c in claims}, notes


def test_a_faulted_controller_fails_the_claims_that_need_it_and_skips_none():
    ok, _ = _case()
    claims, notes = _case(failed=("dk_fosmc",))
    assert len(claims) == 11 and all(hasattr(c, "holds") for c in claims.values())
    # the merged energy claim is two, each against its baseline with the paper's saving beside ours
    fo, ex = ok["TFO-MPC needs less energy than DK-FOSMC"], ok["TFO-MPC needs less energy than Exp-CTFOSMC"]
    assert fo.numbers == "ISCI 1 vs 0.5: -100 % saved; paper: 18.58 % saved" and not fo.holds
    assert ex.numbers.endswith("paper: 18.13 % saved")
    assert ok["TFO-MPC disturbs the base attitude less than both FOSMC baselines"].holds   # 1 against 2 and 3
    assert not ok["DK-FOSMC has the lowest RMSE"].holds and ok["DK-FOSMC has the lowest RMSE"].why == "TFO_MPC lowest"
    beats = "DK-FOSMC (learned) beats Exp-CTFOSMC (explicit) in RMSE and ITSE under the mismatch"
    assert ok[beats].holds and not claims[beats].holds and "DK_FOSMC failed" in claims[beats].line()
    effort = "the FOSMC baselines spend the most effort in the first second"
    assert not claims[effort].holds and "not measured" in claims[effort].why
    assert claims["TFO-MPC has the lowest ITSE"].holds           # the others' claims stand: a failure ranks worst
    assert any("Failed runs (ranked worst on every metric): DK_FOSMC" in n for n in notes)
    both, _ = _case(failed=("dk_mpc", "dk_fosmc"))
    assert not both["DK-MPC has the worst RMSE and ITSE (slowest, least precise)"].holds   # two failed: a tie


def test_a_tie_in_a_case_is_a_tie():
    claims, _ = _case(itse={"tfo_mpc": 1.0, "dk_fosmc": 1.0})
    c = claims["TFO-MPC has the lowest ITSE"]
    assert not c.holds and c.state == "tied" and c.why == "with DK_FOSMC"
    assert c.line().startswith("- TFO-MPC has the lowest ITSE: **tied**: with DK_FOSMC (")


def test_split_conclusion_names_the_bigger_effect():
    def frame(window, five):
        rows = []
        for exp, f in (("traj-1x", 1.0), ("window-1x", window), ("traj-2x", 0.9), ("traj-5x", five)):
            for model, base in (("den_l3", 1e-4), ("dkn_d30", 0.05)):
                rows.append({"experiment": exp, "split": "window" if exp.startswith("w") else "trajectory",
                             "trajectories": 20, "model": model, "test_rmse": base * f, "train_rmse": base / 3})
        return pd.DataFrame(rows)
    assert "DEN: the numbers support the split" in " ".join(study.split_report(frame(window=0.4, five=0.8)))
    assert "DKN: the numbers support the amount of data" in " ".join(study.split_report(frame(window=0.9, five=0.5)))
    assert "support neither" in " ".join(study.split_report(frame(window=1.02, five=0.98)))
    assert "not been collected" in study.split_report(None)[0]


def test_timings_in_the_order_the_stages_finished_with_total(tmp_path):
    for i, (name, s) in enumerate((("simulate", 30.0), ("train_den@1", 50.0), ("train_den@3", 100.0), ("tables", 2.0))):
        (tmp_path / f"{name}.json").write_text(json.dumps({"stage": name, "wall_time_s": s, "finished_unix": 1e9 + i}))
        if name == "tables":
            rec = json.loads((tmp_path / f"{name}.json").read_text())
            rec["machine"] = {"cpu": "AMD EPYC", "simd": "AVX2", "cores": 2, "kernels": "pinned"}
            (tmp_path / f"{name}.json").write_text(json.dumps(rec))
    lines = study.timings_report(tmp_path)
    assert [l.split(" | ")[0][2:] for l in lines[2:-3]] == ["simulate", "train_den@1", "train_den@3", "tables"]
    assert "182.0" in lines[-3]
    assert lines[-1] == "Measured on a machine not recorded; AMD EPYC (AVX2, 2 cores, kernels pinned)."
    assert "No stage times" in study.timings_report(tmp_path / "none")[0]


def horizon(rmse10: dict, bz=("dkn_d40_bz",)) -> pd.DataFrame:
    """prediction/horizon.csv rows: 10-step RMSE per model, 1- and 50-step errors at fixed ratios to it."""
    rows = []
    for m, v in rmse10.items():
        rows.append({"model": m, "label": m.upper(), "d": 12 if m == "linear" else 30, "rmse_1": v / 10, "rmse_10": v,
                     "rmse_50": v * 8, "rmse_10_normalized": v * 3, "state_dependent_input": m in bz,
                     "phi_rms": 0.25, "coupling_norm": 0.1})
    return pd.DataFrame(rows)


def test_model_claims_flip_with_the_bars():
    from ffsr.report.learning import model_claims
    ok = horizon({"linear": 0.05, "edmdc_poly2": 0.044, "dkn_d30_multistep": 0.043, "dkn_d40_bz": 0.024})
    assert [c.holds for c in model_claims(ok)] == [True, True]
    # the best is the state-dependent model; it must be <= half of the no-lifting error, and the constant-B
    # DKN must be strictly below the best polynomial dictionary (the B(z) model does not count for that)
    worse = horizon({"linear": 0.05, "edmdc_poly2": 0.043, "dkn_d30_multistep": 0.043, "dkn_d40_bz": 0.026})
    assert [c.holds for c in model_claims(worse)] == [False, False]
    assert "DKN_D30_MULTISTEP (dkn_d30_multistep) 0.043 against EDMDC_POLY2 0.043" in model_claims(worse)[1].line()


def test_lifting_lines_say_where_lifting_helps():
    from ffsr.report.learning import lifting_lines
    h = horizon({"linear": 0.05, "dkn_d30": 0.0502, "dkn_d40_bz": 0.025})
    lines = lifting_lines(h, [1, 10, 50])
    assert "lifting changes little" in lines[0] and "10 steps 1.00x" in lines[0]
    assert "lifting helps" in lines[1] and "10 steps 0.50x" in lines[1]
    assert "did not run" in lifting_lines(h[h.model != "linear"], [10])[0]


def test_the_study_sentence_names_the_chosen_run_and_checks_table_4_trains_it():
    from ffsr.report.learning import study_lines
    study = pd.DataFrame([
        {"study": "a", "model": "m_a", "change": "paper", "val_rmse": 0.05, "test_rmse": 0.049, "train_rmse": 0.03,
         "phi_rms": 0.14, "coupling_norm": 0.2},
        {"study": "j", "model": "m_j", "change": "long: conf/dkn/multistep.yaml", "val_rmse": 0.048,
         "test_rmse": 0.044, "train_rmse": 0.04, "phi_rms": 0.25, "coupling_norm": 0.1},
        {"study": "baseline", "model": "edmdc_poly2", "change": "EDMDc", "val_rmse": 0.0506, "test_rmse": 0.0444,
         "train_rmse": 0.042, "phi_rms": np.nan, "coupling_norm": np.nan}])
    text = " ".join(study_lines(study))
    assert "Chosen on the validation split: j" in text and "which is this study" in text
    assert "validation 0.048 vs 0.0506, test 0.044 vs 0.0444" in text
    study.loc[0, "val_rmse"] = 0.04   # the validation split now prefers a, which Table 4 does not train
    assert "which is study j, not the chosen one" in " ".join(study_lines(study))
    assert "not been collected" in study_lines(None)[0]


def test_the_prediction_claim_pairs_the_best_predictor_with_the_main_model():
    def lines(bz_rmse):
        s, f = _ablation(0.021, extra=("tfo_mpc@dkn_d40_bz", "tfo_mpc@linear"), rmse_extra=(bz_rmse, 0.021))
        pred = horizon({"linear": 0.05, "dkn_d30": 0.0504, "dkn_d40_bz": 0.025})
        return render(closed_loop.ablation_report(s, f, CONTROLLERS, MODELS, "dkn_d30", SIG, pred)[1])
    (claim,) = [l for l in lines(0.0075) if "Better prediction" in l]
    assert "**holds**" in claim and "dkn_d40_bz predicts 2.02x better than dkn_d30" in claim and "RMSE -25.0%" in claim
    # prediction ranks (dkn_d30, bz, linear) = (3, 1, 2), closed-loop RMSE ranks (2, 1, 3): Spearman 0.5
    assert "over 3 models +0.50" in claim
    # the better predictor no longer tracks better
    assert "**contradicted**" in next(l for l in lines(0.0105) if "Better prediction" in l)


def test_every_run_of_the_chain_has_its_own_timing_record():
    """A matrix run by its item, a training seed's run by its seed: seed 1's DEN l=3 does not overwrite seed 0's."""
    from omegaconf import OmegaConf

    from pipelines._app import timing_name
    cfg = lambda **kw: OmegaConf.create({"den": {"hidden_layers": 3}, "mc": {"shard": -1}, **kw})   # noqa: E731
    assert timing_name("train_den", cfg()) == "train_den@3"
    assert timing_name("train_den", cfg(train={"seed": 0})) == "train_den@3"
    assert timing_name("train_den", cfg(train={"seed": 1})) == "train_den@3_seed1"
    assert timing_name("monte_carlo", cfg(train={"seed": 2})) == "monte_carlo_seed2"
    assert timing_name("monte_carlo", cfg()) == "monte_carlo"
    assert timing_name("tune", cfg(controller={"methods": ["dk_mpc"], "gains": "paper"})) == "tune@dk_mpc"
    assert timing_name("monte_carlo", cfg(train={"seed": 3}, controller={"gains": "tuned"})) == \
        "monte_carlo_tuned_seed3"


def test_the_reports_figures_are_copied_under_tables_and_relinked():
    """Every figure a page shows lives in tables/ (cache: false, in git): others' figures as copies in
    tables/figures/, linked from out_dir/report.md and from tables/report.md alike."""
    from ffsr.report.document import figure_copies, relinked
    page = "![e](control/case1/error.png) and ![t](tables/table3_den.png), ![m](monte_carlo/ablation.png)"
    copies = figure_copies(page)
    assert copies == {"control/case1/error.png": "figures/control_case1_error.png",
                      "monte_carlo/ablation.png": "figures/monte_carlo_ablation.png"}
    assert relinked(page, copies, "") == ("![e](tables/figures/control_case1_error.png) and ![t](tables/table3_den.png), "
                                          "![m](tables/figures/monte_carlo_ablation.png)")
    assert relinked(page, copies, "tables/") == ("![e](figures/control_case1_error.png) and ![t](table3_den.png), "
                                                 "![m](figures/monte_carlo_ablation.png)")


def _swap_frame(rate) -> pd.DataFrame:
    """model_swap episodes: DK-FOSMC succeeds on the first round(rate(den, dkn) * 100) draws of each pairing, TFO-MPC
    on every draw."""
    rows = []
    for a in (0, 1):
        for b in (0, 1):
            for e in range(100):
                for m, ok in (("dk_fosmc", e < round(100 * rate(a, b))), ("tfo_mpc", True)):
                    rows.append({"den_seed": a, "dkn_seed": b, "episode": e, "method": m, "success": ok,
                                 "failed": False, "kind": "fixed" if e % 2 else "circle", "target_distance": e / 100,
                                 "torque_limit_share": 0.0 if ok else 0.2, "psi_error": 0.05})
    return pd.DataFrame(rows)


def _swap_models() -> pd.DataFrame:
    return pd.DataFrame({"seed": [0, 1], "den_test_rmse_one_step": [1e-4, 2e-4], "dkn_cb_condition": [40.0, 50.0]})


def test_the_model_swap_says_which_network_carries_a_seeds_result():
    from ffsr.report.model_swap import sentences
    labels = {"dk_fosmc": "DK-FOSMC", "tfo_mpc": "TFO-MPC"}
    follows_dkn = render(sentences(_swap_frame(lambda a, b: 0.9 if b == 0 else 0.1), _swap_models(), labels, 0.01))
    (claim,) = [l for l in follows_dkn if l.startswith("- DK-FOSMC's success follows")]
    assert "**holds**" in claim and "seed 0's lifted model with seed 1's DEN +80%" in claim
    assert any("within the draws' noise: TFO-MPC (100%-100%" in l for l in follows_dkn)
    assert any("(the DEN's left out" in l and ": dkn_cb_condition." in l for l in follows_dkn)
    follows_den = render(sentences(_swap_frame(lambda a, b: 0.9 if a == 0 else 0.1), _swap_models(), labels, 0.01))
    (claim,) = [l for l in follows_den if l.startswith("- DK-FOSMC's success follows")]
    assert "**contradicted**: it follows the DEN" in claim
    steady = render(sentences(_swap_frame(lambda a, b: 0.5), _swap_models(), labels, 0.01))
    assert steady[-1] == "- No controller's success differs between the seeds' own models: nothing to attribute."


def test_a_signed_number_never_prints_minus_zero():
    """A change that rounds to nothing prints as 0, a small one keeps a digit, every other keeps its sign."""
    from ffsr.report.numbers import signed, signed_percent

    assert [signed_percent(x) for x in (-0.003, -0.0, 0.0, 0.04, -0.0999, 0.86)] == [
        "-0.3 %", "0 %", "0 %", "+4 %", "-10 %", "+86 %"]
    assert signed_percent(-0.00001, space=False) == "0%" and signed_percent(0.2, space=False) == "+20%"
    assert [signed(x) for x in (-0.0, -1e-12, 0.47, -0.01)] == ["0", "-1e-12", "+0.47", "-0.01"]
    assert [signed(x, ".0%") for x in (-0.0, -0.004, 0.86)] == ["0%", "0%", "+86%"]
    assert signed(float("nan")) == "nan"


def test_seeds_tied_in_success_constrain_no_order_and_the_validation_rule_is_applied():
    """Two seeds at 0 % and one at 80 %: a property lower on both 0 % seeds (in either order) than on the 80 % one orders
    them, one with a 0 % seed above the 80 % one does not; the chance is 2 x 2! / 3!; the lowest validation error's
    pick is named with its success."""
    from ffsr.report.model_swap import model_lines

    rate = {0: 0.0, 1: 0.0, 2: 0.8}
    frame = pd.DataFrame([{"den_seed": k, "dkn_seed": k, "method": "dk_fosmc", "success": e < 100 * rate[k]}
                          for k in rate for e in range(100)])
    models = pd.DataFrame({"seed": [0, 1, 2], "dkn_cb_condition": [50.0, 40.0, 60.0], "dkn_rho_A": [1.0, 1.2, 1.1],
                           "dkn_val_rmse_multistep": [0.05, 0.04, 0.06]})
    text = render(model_lines(models, frame, ["dk_fosmc"], {"dk_fosmc": "DK-FOSMC"}, {"dkn"}))
    (order,) = [l for l in text if l.startswith("- Properties ordered")]
    assert ": dkn_cb_condition, dkn_val_rmse_multistep." in order and "probability 0.67" in order
    (pick,) = [l for l in text if l.startswith("- Selecting by the lowest dkn_val_rmse_multistep")]
    assert "picks seed 1: DK-FOSMC 0% (the seeds' best 80%, median 0%)" in pick


def test_a_model_trained_for_seed_0_alone_is_stated_on_that_seed_alone():
    """The ablation over seeds: a model every seed has is compared over the seeds (two-stage), one only seed 0 has
    (the B(z) model) on seed 0 alone, with no NaN seeds in its line and its count of 1."""
    from ffsr.report.seeds import OverSeeds, _ablation

    rng = np.random.default_rng(0)
    rows = []
    for k in range(3):
        for d in range(10):
            base = 0.02 * (1 + 0.1 * rng.standard_normal())
            for v, x in (("tfo_mpc@linear", base), ("tfo_mpc", 0.99 * base), ("tfo_mpc@dkn_d40_bz", 0.98 * base)):
                if v.endswith("bz") and k:
                    continue
                rows.append({"train_seed": k, "draw": d, "variant": v, "rmse": x, "failed": False, "success": True})
    prov = {"mc": {"ablation": {"episodes": 10, "controllers": ["tfo_mpc"], "models": ["linear", "dkn_d40_bz"]},
                   "confidence": 0.95, "bootstrap_resamples": 200}, "controller": {"model": "dkn_d30"}, "seed": 0}
    res = OverSeeds([])
    lines = [l for l in _ablation(pd.DataFrame(rows), {k: prov for k in range(3)}, [0, 1, 2], res) if l.startswith("- ")]
    main, bz = lines
    assert main.startswith("- tfo_mpc on dkn_d30: RMSE gain +1.0 % [") and "over the 3 seeds (two-stage)" in main
    assert "lower than no lifting in 3 of 3." in main
    assert bz.startswith("- tfo_mpc on dkn_d40_bz: RMSE gain +2.0 % [") and "on seed 0 alone" in bz and "nan" not in bz
    assert bz.endswith("Per seed 0: +2.0 %; lower than no lifting in 1 of 1.")
    assert sorted(res.tables["ablation_over_seeds"].groupby("model").size().items()) == [("dkn_d30", 3), ("dkn_d40_bz", 1)]


def test_a_claim_is_reproduced_only_where_every_reading_and_seed_holds_it():
    """The Monte Carlo claims under the other reading of DK-FOSMC's gains: where that reading makes DK-FOSMC the
    most accurate, the accuracy claims depend on it; the others are reproduced. A model reading is formed only where
    every controller that runs on a lifted model ran it."""
    from ffsr.report import readings

    reading = "dk_fosmc[dk_form=discrete]"
    frame = episodes(rmse=(*GOOD["rmse"], 0.005), itse=(*GOOD["itse"], 5), isci=(*GOOD["isci"], 300),
                     success=(0.9, 0.5, 0.7, 0.6, 0.7), extra=(reading,), ablation=100)
    frame.loc[frame.variant == reading, "method"] = "dk_fosmc"
    controllers = {v: {**c, "uses_model": v != "exp_ctfosmc"} for v, c in CONTROLLERS.items()}
    prov = {"mc": {"ablation": {"episodes": 100}, "confidence": 0.95, "bootstrap_resamples": 200,
                   "reference": "tfo_mpc"}, "controllers": controllers, "seed": 0}
    reads = readings.readings_of(set(frame.variant) | {"tfo_mpc@m2", "dk_mpc@m2"}, controllers, ("m2",))
    assert [r.name for r in reads] == ["default", reading]       # dk_fosmc@m2 is missing: no reading m2
    swapped = readings.under(frame, reads[1], list(controllers), 100)
    assert set(swapped.variant) == set(controllers)
    assert np.array_equal(swapped[swapped.variant == "dk_fosmc"].rmse, frame[frame.variant == reading].rmse)
    mc = readings.MonteCarloOutputs(frame, prov)
    table, lines = readings.over_readings({0: mc, 1: mc}, {}, ("m2",), SIG)
    by = table.set_index("text")
    assert set(by["default"]) == {"2 of 2"}
    lowest = [t for t in by.index if "lowest mean RMSE" in t or "lowest mean ITSE" in t]
    assert lowest and all(by.loc[t, reading] == "0 of 2" for t in lowest)
    assert all(by.loc[t, "verdict"] == f"depends on the reading (holds: default; on no seed: {reading})" for t in lowest)
    assert "reproduced" in set(by.verdict)
    assert readings.verdict({"a": {0: True, 1: False}, "b": {0: True, 1: True}}) == \
        "depends on the reading (holds: b; by seed: a)"
    assert readings.verdict({"a": {0: True, 1: False}, "b": {0: False, 1: True}}) == "depends on the seed"
    assert readings.verdict({"a": {0: False, 1: False}, "b": {0: False}}) == "not reproduced"
    assert readings.verdict({}) == "not tested"


def _case_rows(values: dict[str, float], variant: bool = False) -> pd.DataFrame:
    """Case metrics (metrics.csv, or with ``variant`` readings.csv) with RMSE = ITSE = attitude = r, ISCI = 1 / r."""
    rows = [{**({"variant": m} if variant else {}), "method": m.split("[")[0].split("@")[0], "failed": False,
             "reason": "", "rmse": r, "itse": r, "isci": 1.0 / r, "initial_error": 0.1, "final_error": 0.0,
             "settling_time": 1.0, "attitude_disturbance": r, "isci_first_second": 1.0 / r, "qp_failures": 0}
            for m, r in values.items()]
    return pd.DataFrame(rows)


def test_a_case_claim_under_a_reading_uses_the_variant_in_place_of_its_controller():
    """Case 1 where TFO-MPC has the lowest RMSE and ITSE; DK-FOSMC's other reading (readings.csv) is more accurate
    still, so under it the claim fails on both seeds; the seed-1 case also ran a model reading the Monte Carlo did
    not, which is tested on the case alone."""
    from ffsr.config import PaperCaseTable
    from ffsr.report import readings

    reading = "dk_fosmc[dk_form=discrete]"
    paper = PaperCaseTable(rmse=np.ones(4), itse=np.ones(4), isci=np.ones(4))
    controllers = {v: {**c, "uses_model": v != "exp_ctfosmc"} for v, c in CONTROLLERS.items()}
    main = {"tfo_mpc": 1.0, "dk_mpc": 4.0, "dk_fosmc": 2.0, "exp_ctfosmc": 3.0}
    models = {"tfo_mpc@m2": 1.0, "dk_mpc@m2": 4.0, "dk_fosmc@m2": 2.0}
    case = lambda extra: readings.CaseOutputs(1, _case_rows(main), _case_rows({reading: 0.5, **extra}, True),   # noqa: E731
                                              {"controllers": controllers}, paper)
    frame = episodes(**GOOD)
    prov = {"mc": {"ablation": {"episodes": 50}, "confidence": 0.95, "bootstrap_resamples": 200,
                   "reference": "tfo_mpc"}, "controllers": controllers, "seed": 0}
    mc = readings.MonteCarloOutputs(frame, prov)
    swapped = readings.case_under(case({}), readings.Reading(reading, "", {"dk_fosmc": reading}))
    assert list(swapped.method) == list(main) and swapped.rmse.tolist() == [1.0, 4.0, 0.5, 3.0]
    table, _ = readings.over_readings({0: mc, 1: mc}, {0: [case(models)], 1: [case(models)]}, ("m2",), SIG)
    by = table.set_index("claim")
    lowest = by.loc["case1/tfo_mpc_has_the_lowest_itse"]
    assert (lowest["default"], lowest[reading], lowest["m2"]) == ("2 of 2", "0 of 2", "2 of 2")
    assert lowest.verdict == f"depends on the reading (holds: default, m2; on no seed: {reading})"
    assert by.loc["monte_carlo/tfo_mpc_has_the_lowest_mean_itse_significantly_below_each_baseline", "m2"] == "-"
    # the case at another scale is a reading of its own, tested on that variant only, where every seed ran it
    scaled = lambda: readings.CaseOutputs(1, _case_rows({**main, "tfo_mpc": 5.0}), _case_rows({}, True),   # noqa: E731
                                          {"controllers": controllers}, paper, "paper_scale")
    table, _ = readings.over_readings({0: mc, 1: mc}, {0: [case({}), scaled()], 1: [case({}), scaled()]}, (), SIG)
    lowest = table.set_index("claim").loc["case1/tfo_mpc_has_the_lowest_itse"]
    assert (lowest["default"], lowest["paper_scale"]) == ("2 of 2", "0 of 2")
    assert table.set_index("claim").loc["monte_carlo/tfo_mpc_succeeds_most_often", "paper_scale"] == "-"
    table, _ = readings.over_readings({0: mc, 1: mc}, {0: [case({}), scaled()], 1: [case({})]}, (), SIG)
    assert "paper_scale" not in table.columns     # one seed of two ran it: not a reading


def test_the_tuned_gains_are_a_reading_of_the_runs_with_them_only():
    """Case 1 and the Monte Carlo ran again with the tuned gains (gains="tuned" sources): under the reading `tuned`
    their rows stand in for the paper-gains runs, on the cases and the Monte Carlo; the default reading never reads
    them; a seed without tuned runs makes it no reading."""
    from dataclasses import replace

    from ffsr.config import PaperCaseTable
    from ffsr.report import readings

    paper = PaperCaseTable(rmse=np.ones(4), itse=np.ones(4), isci=np.ones(4))
    controllers = {v: {**c, "uses_model": v != "exp_ctfosmc"} for v, c in CONTROLLERS.items()}
    main = {"tfo_mpc": 1.0, "dk_mpc": 4.0, "dk_fosmc": 2.0, "exp_ctfosmc": 3.0}
    case = readings.CaseOutputs(1, _case_rows(main), _case_rows({}, True), {"controllers": controllers}, paper)
    tuned_case = replace(case, metrics=_case_rows({**main, "dk_fosmc": 0.5}), gains="tuned")
    prov = {"mc": {"ablation": {"episodes": 50}, "confidence": 0.95, "bootstrap_resamples": 200,
                   "reference": "tfo_mpc"}, "controllers": controllers, "seed": 0}
    mc = readings.MonteCarloOutputs(episodes(**GOOD), prov)
    better = episodes(**{**GOOD, "itse": (GOOD["itse"][0], GOOD["itse"][1], 1, GOOD["itse"][3])})   # DK-FOSMC's
    tuned_mc = readings.MonteCarloOutputs(better, prov, "tuned")
    assert readings.applies(readings.Reading("tuned", "", gains="tuned"), tuned_mc)
    assert not readings.applies(readings.Reading("default", ""), tuned_mc)
    table, _ = readings.over_readings({0: mc, 1: mc}, {0: [case, tuned_case, tuned_mc], 1: [case, tuned_case, tuned_mc]},
                                      (), SIG)
    by = table.set_index("claim")
    lowest = by.loc["case1/tfo_mpc_has_the_lowest_itse"]
    assert (lowest["default"], lowest["tuned"]) == ("2 of 2", "0 of 2")
    assert lowest.verdict == "depends on the reading (holds: default; on no seed: tuned)"
    itse = by.loc["monte_carlo/tfo_mpc_has_the_lowest_mean_itse_significantly_below_each_baseline"]
    assert (itse["default"], itse["tuned"]) == ("2 of 2", "0 of 2")
    table, _ = readings.over_readings({0: mc, 1: mc}, {0: [case, tuned_case], 1: [case]}, (), SIG)
    assert "tuned" not in table.columns


def test_success_is_read_against_its_threshold_and_a_claim_it_moves_is_named():
    """TFO-MPC ends 0.1 cm from the target on every draw, DK-MPC at 0.8-1.2 cm (an offset at the 1 cm line): DK-MPC's
    rate is the line's (0 % at 0.5 cm, 100 % at 2 cm) and is named so; TFO-MPC's is 100 % at every threshold. At
    1 cm DK-MPC succeeds in about half the draws; at 2 cm it ties TFO-MPC and "TFO-MPC succeeds most often" fails
    there, which the section names."""
    from ffsr.report import readings, threshold

    frame = episodes(**GOOD, success=(1.0, 0.5, 0.7, 0.6))
    finals = {"tfo_mpc": np.full(100, 0.001), "dk_mpc": np.linspace(0.008, 0.012, 100),
              "dk_fosmc": np.full(100, 0.03), "exp_ctfosmc": np.full(100, 0.03)}
    for v, f in finals.items():
        frame.loc[frame.variant == v, "final_error"] = f
    frame = threshold.with_tolerance(frame, 0.01)
    assert frame[frame.variant == "dk_mpc"].success.mean() == pytest.approx(0.5, abs=0.02)
    curve = threshold.curve({0: frame, 1: frame}, list(CONTROLLERS))
    at = curve.groupby(["variant", "threshold_cm"]).success.mean()
    assert at["tfo_mpc"].eq(1.0).all() and at["dk_mpc", 0.5] == 0.0 and at["dk_mpc", 2.0] == 1.0
    assert threshold.decided_by_the_line(curve) == {"dk_mpc": (0.0, 1.0)}
    t = threshold.table(curve, {"dk_mpc": "DK-MPC"}).set_index("controller")
    assert t.loc["DK-MPC", "1 cm"] == "50% (50%-50%)" and t.loc["DK-MPC", "median final error [cm]"] == "1 (1-1)"
    controllers = {v: {**c, "uses_model": True} for v, c in CONTROLLERS.items()}
    prov = {"mc": {"ablation": {"episodes": 0}, "confidence": 0.95, "bootstrap_resamples": 200,
                   "reference": "tfo_mpc"}, "controllers": controllers, "seed": 0}
    mc = readings.MonteCarloOutputs(frame, prov)
    by, _ = readings.over_readings({0: mc, 1: mc}, {}, (), SIG, (0.005, 0.02))
    most = by.set_index("text").loc["TFO-MPC succeeds most often"]
    assert (most["default"], most["success<=0.5cm"], most["success<=2cm"]) == ("2 of 2", "2 of 2", "0 of 2")
    text = "\n".join(threshold.lines(curve, {"dk_mpc": "DK-MPC"}, 0.01, 2, by, ["success<=0.5cm", "success<=2cm"]))
    assert "DK-MPC succeeds in 0% of the episodes at 0.5 cm and 100% at 2 cm" in text
    assert "- TFO-MPC succeeds most often: 2 of 2 seeds at the study's threshold; success<=2cm: 0 of 2." in text


def test_a_case_run_that_went_bad_is_named_beside_the_claims():
    paper = PaperCaseTable(rmse=np.ones(4), itse=np.ones(4), isci=np.ones(4))
    rows = [{"method": m, "failed": False, "outcome": o, "rmse": 1.0, "itse": 1.0, "isci": 1.0, "initial_error": 0.1,
             "final_error": 0.0, "settling_time": 1.0, "attitude_disturbance": 1.0, "isci_first_second": 1.0,
             "qp_failures": 0} for m, o in (("tfo_mpc", "lost"), ("dk_mpc", "offset"), ("dk_fosmc", "success"),
                                             ("exp_ctfosmc", "saturated"))]
    _, notes = closed_loop.case_claims(1, case_table(pd.DataFrame(rows), paper, CONTROLLERS), CONTROLLERS)
    assert any(n.startswith("- Runs that went bad") and n.endswith("TFO_MPC lost, EXP_CTFOSMC saturated.") for n in notes)


def test_case_2_tests_the_papers_fastest_response_and_its_reductions():
    from ffsr.config import PaperCaseTable

    paper = PaperCaseTable(rmse=np.ones(4), itse=np.ones(4), isci=np.ones(4))
    rows = [{"method": m, "failed": False, "rmse": r, "itse": r * r, "isci": 1.0 / r, "initial_error": 0.1,
             "final_error": 0.0, "settling_time": 1.0, "reach_time": t, "attitude_disturbance": r,
             "isci_first_second": 1.0 / r, "qp_failures": 0}
            for m, r, t in (("tfo_mpc", 1.0, 2.0), ("dk_mpc", 4.0, np.inf), ("dk_fosmc", 2.0, 1.0),
                            ("exp_ctfosmc", 3.0, 1.5))]
    claims, _ = closed_loop.case_claims(2, case_table(pd.DataFrame(rows), paper, CONTROLLERS), CONTROLLERS)
    c = {x.text: x for x in claims}
    assert c["DK-FOSMC responds fastest (first into the 1 cm band)"].holds
    fo = c["TFO-MPC reduces RMSE and ITSE against DK-FOSMC"]
    assert fo.holds and fo.numbers == "RMSE +50 %, ITSE +75 % reduced; paper: RMSE 4.05 %, ITSE 81.77 %"
    assert c["TFO-MPC reduces RMSE and ITSE against Exp-CTFOSMC"].numbers.startswith("RMSE +67 %, ITSE +89 %")
    assert "DK-FOSMC has the lowest RMSE" not in c   # a case-1 statement




def test_the_front_page_reads_in_short_sentences():
    """The report's first screen: no sentence over 45 words (a claim's note is cut at 18)."""
    from ffsr.report.summary import first_screen

    claims = {"case1/a": {"text": "TFO-MPC has the lowest ITSE", "holds": False, "numbers": " ".join(["x"] * 60),
                          "why": "", "readings": {"default": "0 of 5"}, "verdict": "not reproduced"},
              "case1/b": {"text": "DK-MPC has the lowest ISCI", "holds": True, "numbers": "1 vs 2", "why": "",
                          "readings": {"default": "5 of 5"},
                          "verdict": "depends on the reading (holds: default; on no seed: tuned)"},
              "capture/c": {"text": "TFO-MPC recovers", "holds": True, "numbers": "", "why": ""},
              "monte_carlo_seeds/d": {"text": "TFO-MPC succeeds most often", "holds": False, "state": "not shown",
                                      "numbers": "", "why": "not shown better in SUCCESS than DK-FOSMC", "pooled": 5}}
    over = pd.DataFrame([{"claim": "case1/a", "holds": 0, "evaluated": 5, "seed0": False,
                          "states": "contradicted 3, not shown 2"}])
    lines = first_screen(claims, over, 5, ["tuned"])
    text = "\n".join(lines)
    assert "| case 1 | DK-MPC has the lowest ISCI | depends on the reading | 5 of 5 | holds: default; on no seed: tuned |" in text
    assert "| case 1 | TFO-MPC has the lowest ITSE | not reproduced: contradicted 3, not shown 2 | 0 of 5 |" in text
    assert "| capture | TFO-MPC recovers | seed 0 only: holds | 1 of 1 |" in text
    assert ("| Monte Carlo, seeds pooled | TFO-MPC succeeds most often | not reproduced: not shown | 5 pooled | "
            "not shown better in SUCCESS than DK-FOSMC |") in text
    assert "x x x ..." in text and max(len(s.split()) for s in sentences(text)) <= 45


def test_robust_summaries_name_the_tail_that_decides_a_mean():
    """TFO-MPC's ISCI is 100 on 95 draws and 10,000 on 5: the mean (595) is its tail's, the median and IQM (100) are
    not; DK-MPC's even ISCI is not marked."""
    from ffsr.report import robust

    frame = episodes(**GOOD, noise=0.0, draws=100)
    tfo = frame.variant == "tfo_mpc"
    isci = np.full(100, 100.0)
    isci[[3, 17, 40, 41, 99]] = 10_000.0
    frame.loc[tfo, "isci"] = isci
    t = robust.robust_table(frame, CONTROLLERS).set_index(["variant", "metric"])
    r = t.loc[("tfo_mpc", "isci")]
    assert (r["mean"], r["median"], r["iqm"]) == pytest.approx((595.0, 100.0, 100.0))
    assert r.worst_runs == 5 and r.worst_share == pytest.approx(50_000 / 59_500)
    assert robust.decided_by_tail(r) and not robust.decided_by_tail(t.loc[("dk_mpc", "isci")])
    text = "\n".join(robust.lines(frame, CONTROLLERS))
    assert "TFO_MPC's mean ISCI is decided by its tail: the worst 5 of 100 runs carry 84% of it (draw 3" in text
    assert "| TFO_MPC |" in text and "595; 100; 100 *" in text
    assert "DK_MPC's mean ISCI" not in text


def test_a_claim_state_must_agree_with_holds():
    from ffsr.report.claims import Claim, combined

    assert Claim("x", False, "n").state == "contradicted" and Claim("x", True, "n").state == "holds"
    with pytest.raises(ValueError, match="state 'tied' with holds=True"):
        Claim("x", True, "n", state="tied")
    with pytest.raises(ValueError, match="state 'maybe'"):
        Claim("x", False, "n", state="maybe")
    assert combined(["holds", "tied", "not shown"]) == "not shown" and combined(["tied", "holds"]) == "tied"
    assert combined(["not shown", "contradicted"]) == "contradicted" and combined([]) == "holds"
