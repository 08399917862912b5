"""The generated sentences follow the numbers: each verdict flips when the numbers do; controllers the
paper does not have get "-" and no claim."""
import json

import numpy as np
import pandas as pd

from ffsr.config import PaperCaseTable
from ffsr.report import closed_loop, study
from ffsr.report.claims import render
from ffsr.report.tables import case_table, markdown, table_mc

SIG = 0.05   # the level these constructed summaries are tested at

VARIANTS = ("tfo_mpc", "dk_mpc", "dk_fosmc", "exp_ctfosmc")
CONTROLLERS = {v: {"label": v.upper(), "paper_column": i} for i, v in enumerate(VARIANTS)}
PLUGIN = {"lqr": {"label": "LQR", "paper_column": None}}
MODELS = {"linear": {"label": "no lifting", "kind": "lifted"}, "dkn_d30": {"label": "DKN d=30", "kind": "lifted"}}


def summary(rmse, itse, isci, p=0.001, targets="all", success=(0.9, 0.5, 0.7, 0.6), extra=()):
    rows = []
    for i, v in enumerate(VARIANTS + tuple(extra)):
        r = {"targets": targets, "variant": v, "method": v.split("@")[0], "model": "m", "episodes": 30,
             "n_failed": 0, "qp_failures": 0, "success_rate": success[i], "success_ci_low": 0.0, "success_ci_high": 1.0}
        for m, vals in (("rmse", rmse), ("itse", itse), ("isci", isci), ("attitude_disturbance", (3, 1, 4, 2, 3, 3)),
                        ("final_error", (1, 2, 3, 4, 1, 1))):
            r |= {f"{m}_mean": vals[i], f"{m}_ci_low": vals[i] * 0.9, f"{m}_ci_high": vals[i] * 1.1,
                  f"p_{m}_vs_tfo_mpc": np.nan if v == "tfo_mpc" else p, f"p_{m}_vs_base": p if "@" in v else np.nan}
        rows.append(r)
    return pd.DataFrame(rows)


def verdicts(blocks):
    return [("**holds**" in l) for l in render(blocks) if l.startswith("- ") and ("**holds**" in l or "**fails**" in l)]


def test_mc_claims_follow_means_and_significance():
    good = summary(rmse=(0.01, 0.03, 0.02, 0.025), itse=(10, 90, 30, 40), isci=(100, 20, 300, 200))
    assert verdicts(closed_loop.mc_claims(good, 0.95, CONTROLLERS, "tfo_mpc", SIG)) == [True] * 7
    not_significant = summary(rmse=(0.01, 0.03, 0.02, 0.025), itse=(10, 90, 30, 40), isci=(100, 20, 300, 200), p=0.3)
    assert verdicts(closed_loop.mc_claims(not_significant, 0.95, CONTROLLERS, "tfo_mpc", SIG))[:2] == [False, False]
    worse = summary(rmse=(0.04, 0.03, 0.02, 0.025), itse=(100, 90, 30, 40), isci=(500, 20, 300, 200),
                    success=(0.1, 0.5, 0.7, 0.6))
    assert verdicts(closed_loop.mc_claims(worse, 0.95, CONTROLLERS, "tfo_mpc", SIG)) == [False, False, True, False, True, True, False]


def test_mc_claims_list_a_plugin_beside_the_paper_and_skip_when_the_reference_is_not_the_proposed():
    s = summary(rmse=(0.01, 0.03, 0.02, 0.025, 0.05), itse=(10, 90, 30, 40, 50), isci=(100, 20, 300, 200, 9),
                success=(0.9, 0.5, 0.7, 0.6, 0.4), extra=("lqr",))
    lines = render(closed_loop.mc_claims(s, 0.95, CONTROLLERS | PLUGIN, "tfo_mpc", SIG))
    assert verdicts(lines) == [True] * 7   # the rankings are the paper's four
    assert any(l.startswith("- LQR (not in the paper): RMSE 0.05") and "no claim" in l for l in lines)
    assert "not tested" in closed_loop.mc_claims(s, 0.95, CONTROLLERS | PLUGIN, "lqr", SIG)[0]


def test_ablation_verdict_needs_a_significant_gain():
    abl = lambda p, nl: summary(rmse=(0.01, 0.03, 0.02, 0.025, nl), itse=(10, 90, 30, 40, nl * 1000),  # noqa: E731
                                isci=(100, 20, 300, 200, 100), p=p, targets="ablation",
                                success=(0.9, 0.5, 0.7, 0.6, 0.8), extra=("tfo_mpc@linear",))
    run = lambda p, nl: (lambda t, b: (t, render(b)))(*closed_loop.ablation_report(abl(p, nl), CONTROLLERS, MODELS,  # noqa: E731
                                                                           "dkn_d30", SIG))
    table, lines = run(0.001, 0.02)
    assert list(table.variant) == ["tfo_mpc@dkn_d30", "tfo_mpc@linear"]
    claim = [l for l in lines if "Koopman lifting" in l]
    assert len(claim) == 1 and "**holds**" in claim[0]
    assert "**fails**: the difference is not significant" in " ".join(run(0.4, 0.02)[1])
    assert "**fails**" in " ".join(l for l in run(0.001, 0.009)[1] if "Koopman" in l)
    tiny = " ".join(run(0.001, 0.01006)[1])   # significant, 0.6 % better
    assert "**fails**: the difference is statistically significant but +0.6%" in tiny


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
    assert len(claims) == 8 and claims[0].holds and any(n.startswith("- LQR (not in the paper)") for n in notes)
    skipped, _ = closed_loop.case_claims(1, t[t.method != "dk_mpc"], CONTROLLERS | PLUGIN)
    assert len(skipped) == 1 and "not all four" in skipped[0].line()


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
    rows = summary(rmse=(0.02, 0.03, 0.02, 0.025, 0.015, 0.021), itse=(1,) * 6, isci=(100, 20, 300, 200, 90, 100),
                   targets="ablation", success=(0.9, 0.5, 0.7, 0.6, 0.95, 0.9),
                   extra=("tfo_mpc@dkn_d40_bz", "tfo_mpc@linear"), p=0.001)
    pred = horizon({"linear": 0.05, "dkn_d30": 0.0504, "dkn_d40_bz": 0.025})
    lines = render(closed_loop.ablation_report(rows, CONTROLLERS, MODELS, "dkn_d30", SIG, pred)[1])
    (claim,) = [l for l in lines if "Better prediction" in l]
    assert "**holds**" in claim and "dkn_d40_bz predicts 2.02x better than dkn_d30" in claim and "RMSE -25.0%" in claim
    # prediction ranks (dkn_d30, bz, linear) = (3, 1, 2), closed-loop RMSE ranks (2, 1, 3): Spearman 0.5
    assert "over 3 models +0.50" in claim
    rows.loc[rows.variant == "tfo_mpc@dkn_d40_bz", "rmse_mean"] = 0.021   # the better predictor no longer tracks better
    lines = render(closed_loop.ablation_report(rows, CONTROLLERS, MODELS, "dkn_d30", SIG, pred)[1])
    assert "**fails**" in next(l for l in lines if "Better prediction" in l)
