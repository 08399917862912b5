"""The generated sentences follow the numbers: each verdict flips when the numbers do."""
import json

import numpy as np
import pandas as pd
import pytest

from ffsr import report_study as R
from ffsr.config import PaperCaseTable

VARIANTS = ("tfo_mpc", "dk_mpc", "dk_fosmc", "exp_ctfosmc")


def summary(rmse, itse, isci, p=0.001, targets="all", success=(0.9, 0.5, 0.7, 0.6), extra=()):
    rows = []
    for i, v in enumerate(VARIANTS + tuple(extra)):
        r = {"targets": targets, "variant": v, "method": v.split("@")[0], "model": "m", "episodes": 30,
             "n_failed": 0, "qp_failures": 0, "success_rate": success[i], "success_ci_low": 0.0, "success_ci_high": 1.0}
        for m, vals in (("rmse", rmse), ("itse", itse), ("isci", isci), ("attitude_disturbance", (3, 1, 4, 2, 3)),
                        ("final_error", (1, 2, 3, 4, 1))):
            r |= {f"{m}_mean": vals[i], f"{m}_ci_low": vals[i] * 0.9, f"{m}_ci_high": vals[i] * 1.1,
                  f"p_{m}_vs_tfo_mpc": np.nan if v == "tfo_mpc" else p}
        rows.append(r)
    return pd.DataFrame(rows)


def verdicts(lines):
    return [("**holds**" in l) for l in lines if l.startswith("- ") and ("**holds**" in l or "**fails**" in l)]


def test_mc_claims_follow_means_and_significance():
    good = summary(rmse=(0.01, 0.03, 0.02, 0.025), itse=(10, 90, 30, 40), isci=(100, 20, 300, 200))
    v = verdicts(R.mc_claims(good, 0.95))
    assert v == [True, True, True, True, True, True, True]
    not_significant = summary(rmse=(0.01, 0.03, 0.02, 0.025), itse=(10, 90, 30, 40), isci=(100, 20, 300, 200), p=0.3)
    assert verdicts(R.mc_claims(not_significant, 0.95))[:2] == [False, False]
    worse = summary(rmse=(0.04, 0.03, 0.02, 0.025), itse=(100, 90, 30, 40), isci=(500, 20, 300, 200),
                    success=(0.1, 0.5, 0.7, 0.6))
    assert verdicts(R.mc_claims(worse, 0.95)) == [False, False, True, False, True, True, False]


def test_ablation_verdict_needs_a_significant_gain():
    abl = lambda p, nl: summary(rmse=(0.01, 0.03, 0.02, 0.025, nl), itse=(10, 90, 30, 40, nl * 1000),  # noqa: E731
                                isci=(100, 20, 300, 200, 100), p=p, targets="ablation",
                                success=(0.9, 0.5, 0.7, 0.6, 0.8), extra=("tfo_mpc@no_lifting",))
    table, lines = R.ablation_report(abl(0.001, 0.02), 30)
    assert "tfo_mpc@dkn_d30" in set(table.variant) and "**holds**" in lines[-1]
    assert "**fails**: the difference is not significant" in R.ablation_report(abl(0.4, 0.02), 30)[1][-1]
    assert "**fails**" in R.ablation_report(abl(0.001, 0.009), 30)[1][-1]
    tiny = R.ablation_report(abl(0.001, 0.01006), 30)[1][-1]   # significant, 0.6 % better
    assert "**fails**: the difference is statistically significant but +0.6%" in tiny


def test_table_mc_pairs_each_kind_with_its_paper_case():
    s = pd.concat([summary((1, 2, 3, 4), (1, 2, 3, 4), (1, 2, 3, 4), targets=k) for k in ("fixed", "circle")])
    paper = {k: PaperCaseTable(rmse=np.array([2.0, 4, 6, 8]), itse=np.ones(4), isci=np.ones(4)) for k in ("fixed", "circle")}
    t = R.table_mc(s, paper)
    assert list(t.paper_table) == [5] * 4 + [6] * 4
    assert np.allclose(t.rmse_ratio, 0.5) and np.allclose(t.rmse_mc_mean / t.rmse_paper, t.rmse_ratio)


def test_split_conclusion_names_the_bigger_effect():
    def study(window, five):
        rows = []
        for exp, f in (("traj-1x", 1.0), ("window-1x", window), ("traj-2x", 0.9), ("traj-5x", five)):
            for model, base in (("den_l3", 1e-4), ("dkn_d30", 0.05)):
                rows.append({"experiment": exp, "split": "window" if exp.startswith("w") else "trajectory",
                             "trajectories": 20, "model": model, "test_rmse": base * f, "train_rmse": base / 3})
        return pd.DataFrame(rows)
    assert "DEN: the numbers support the split" in " ".join(R.split_report(study(window=0.4, five=0.8)))
    assert "DKN: the numbers support the amount of data" in " ".join(R.split_report(study(window=0.9, five=0.5)))
    assert "support neither" in " ".join(R.split_report(study(window=1.02, five=0.98)))
    assert "not been collected" in R.split_report(None)[0]


def test_timings_in_chain_order_with_total(tmp_path):
    for name, s in (("tables", 2.0), ("simulate", 30.0), ("train_den@3", 100.0), ("train_den@1", 50.0)):
        (tmp_path / f"{name}.json").write_text(json.dumps({"stage": name, "wall_time_s": s}))
    lines = R.timings_report(tmp_path)
    assert [l.split(" | ")[0][2:] for l in lines[2:-1]] == ["simulate", "train_den@1", "train_den@3", "tables"]
    assert "182.0" in lines[-1]
    assert "No stage times" in R.timings_report(tmp_path / "none")[0]
