"""The Monte Carlo table and claims, the closed-loop model ablation, the split study and the stage
times: sentences generated from the numbers (the rest of the report is ffsr/report.py)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ffsr.report import NAMES, PAPER_ORDER

KIND_TABLE = {"fixed": 5, "circle": 6}   # the paper's single run that each MC target kind resembles
SIGNIFICANCE = 0.05
NEGLIGIBLE = 0.05   # a relative change of the test error below this is no effect (the split study)


def table_mc(summary: pd.DataFrame, paper: dict[str, object]) -> pd.DataFrame:
    """Per target kind and controller: the MC mean [CI] of RMSE, ITSE, ISCI beside the paper's single
    run of the resembling case (fixed: Table 5, circle: Table 6), with ours / paper; the success rate."""
    rows = []
    for kind, table in KIND_TABLE.items():
        part = summary[(summary.targets == kind) & summary.variant.isin(PAPER_ORDER)]
        for r in part.itertuples():
            i = PAPER_ORDER.index(r.variant)
            row = {"targets": kind, "paper_table": table, "method": r.variant, "episodes": r.episodes,
                   "n_failed": r.n_failed}
            for k in ("rmse", "itse", "isci"):
                ref = float(getattr(paper[kind], k)[i])
                mean = getattr(r, f"{k}_mean")
                row |= {f"{k}_mc_mean": mean, f"{k}_mc_ci_low": getattr(r, f"{k}_ci_low"),
                        f"{k}_mc_ci_high": getattr(r, f"{k}_ci_high"), f"{k}_paper": ref, f"{k}_ratio": mean / ref}
            row |= {"success_rate": r.success_rate, "success_ci_low": r.success_ci_low,
                    "success_ci_high": r.success_ci_high}
            rows.append(row)
    return pd.DataFrame(rows)


def _ci(r, m: str, fmt: str = ".3g") -> str:
    return f"{getattr(r, m + '_mean'):{fmt}} [{getattr(r, m + '_ci_low'):{fmt}}, {getattr(r, m + '_ci_high'):{fmt}}]"


def _p(r, m: str) -> float:
    return float(getattr(r, f"p_{m}_vs_tfo_mpc"))


def _significantly_lower(ref, other, m: str) -> bool:
    """ref's mean below other's and the paired test rejects equality at SIGNIFICANCE."""
    return bool(getattr(ref, f"{m}_mean") < getattr(other, f"{m}_mean") and _p(other, m) < SIGNIFICANCE)


def _verdict(ok: bool) -> str:
    return "**holds**" if ok else "**fails**"


def mc_claims(summary: pd.DataFrame, confidence: float) -> list[str]:
    """The paper's ranking claims re-tested over the Monte Carlo episodes (means, paired Wilcoxon tests)."""
    s = summary[(summary.targets == "all")].set_index("variant")
    if not set(PAPER_ORDER) <= set(s.index):
        return ["Not all four controllers ran in the Monte Carlo study; the ranking claims need all four."]
    tfo, dk, fo, ex = (s.loc[m] for m in PAPER_ORDER)
    lo = lambda m: min(PAPER_ORDER, key=lambda v: s.loc[v, f"{m}_mean"])  # noqa: E731
    rank = lambda m: ", ".join(f"{NAMES[v]} {s.loc[v, f'{m}_mean']:.3g}" for v in  # noqa: E731
                               sorted(PAPER_ORDER, key=lambda v: s.loc[v, f"{m}_mean"]))
    pv = lambda m: ", ".join(f"{NAMES[v]} p = {_p(s.loc[v], m):.2g}" for v in PAPER_ORDER[1:])  # noqa: E731
    items = [
        ("TFO-MPC has the lowest mean ITSE, significantly below each baseline",
         lo("itse") == "tfo_mpc" and all(_significantly_lower(tfo, s.loc[v], "itse") for v in PAPER_ORDER[1:]),
         f"{rank('itse')}; {pv('itse')}"),
        ("TFO-MPC improves on DK-MPC in RMSE and ITSE",
         _significantly_lower(tfo, dk, "rmse") and _significantly_lower(tfo, dk, "itse"),
         f"RMSE {_ci(tfo, 'rmse')} vs {_ci(dk, 'rmse')} m, p = {_p(dk, 'rmse'):.2g}"),
        ("DK-MPC has the lowest mean ISCI", lo("isci") == "dk_mpc", rank("isci")),
        ("TFO-MPC needs less energy than DK-FOSMC and Exp-CTFOSMC",
         _significantly_lower(tfo, fo, "isci") and _significantly_lower(tfo, ex, "isci"),
         f"ISCI {_ci(tfo, 'isci')} vs {_ci(fo, 'isci')} and {_ci(ex, 'isci')}; "
         f"p = {_p(fo, 'isci'):.2g}, {_p(ex, 'isci'):.2g}"),
        ("DK-MPC disturbs the base attitude least", lo("attitude_disturbance") == "dk_mpc",
         rank("attitude_disturbance")),
        ("DK-FOSMC (learned) beats Exp-CTFOSMC (explicit) in RMSE",
         bool(fo.rmse_mean < ex.rmse_mean), f"{_ci(fo, 'rmse')} vs {_ci(ex, 'rmse')} m"),
        ("TFO-MPC succeeds most often", max(PAPER_ORDER, key=lambda v: s.loc[v, "success_rate"]) == "tfo_mpc",
         ", ".join(f"{NAMES[v]} {s.loc[v, 'success_rate']:.0%} [{s.loc[v, 'success_ci_low']:.0%}, "
                   f"{s.loc[v, 'success_ci_high']:.0%}]" for v in PAPER_ORDER)),
    ]
    lines = [f"Over {int(tfo.episodes)} paired episodes (means with {confidence:.0%} bootstrap intervals; p: paired "
             f"Wilcoxon signed-rank against TFO-MPC; 'significantly' means p < {SIGNIFICANCE}):", ""]
    lines += [f"- {c}: {_verdict(ok)} ({n})." for c, ok, n in items]
    failed = {NAMES[v]: int(s.loc[v, "n_failed"]) for v in PAPER_ORDER if s.loc[v, "n_failed"]}
    lines.append(f"- Failed runs (left out of the means, counted as no success): "
                 f"{', '.join(f'{k} {v}' for k, v in failed.items()) if failed else 'none'}.")
    return lines


def ablation_report(summary: pd.DataFrame, dkn_d: int) -> tuple[pd.DataFrame, list[str]]:
    """TFO-MPC with each lifted model on the ablation episodes, and whether the lifting matters."""
    part = summary[(summary.targets == "ablation") & summary.variant.str.startswith("tfo_mpc")]
    if part.empty:
        return pd.DataFrame(), ["No model ablation ran (mc.ablation.episodes = 0)."]
    cols = ["variant", "episodes", "n_failed", "rmse_mean", "rmse_ci_low", "rmse_ci_high", "itse_mean", "isci_mean",
            "final_error_mean", "success_rate", "p_rmse_vs_tfo_mpc", "p_itse_vs_tfo_mpc"]
    table = part[cols].reset_index(drop=True)
    table.loc[table.variant == "tfo_mpc", "variant"] = f"tfo_mpc@dkn_d{dkn_d}"
    s = part.set_index("variant")
    ref = s.loc["tfo_mpc"]
    lines = [f"TFO-MPC on the same {int(ref.episodes)} episodes with each model (DEN l unchanged):", ""]
    for v, r in s.drop(index="tfo_mpc").iterrows():
        d_rmse = r.rmse_mean / ref.rmse_mean - 1
        lines.append(f"- {v.split('@')[1]}: RMSE {_ci(r, 'rmse')} m against {_ci(ref, 'rmse')} m with "
                     f"dkn_d{dkn_d} ({d_rmse:+.1%}, p = {_p(r, 'rmse'):.2g}); ITSE {r.itse_mean:.3g} vs "
                     f"{ref.itse_mean:.3g} (p = {_p(r, 'itse'):.2g}); success {r.success_rate:.0%} vs {ref.success_rate:.0%}.")
    if "tfo_mpc@no_lifting" in s.index:
        nl = s.loc["tfo_mpc@no_lifting"]
        gain = 1 - ref.rmse_mean / nl.rmse_mean
        significant = _significantly_lower(ref, nl, "rmse") and _significantly_lower(ref, nl, "itse")
        matters = significant and gain > NEGLIGIBLE
        why = ("the lifted model tracks significantly and markedly better" if matters else
               f"the difference is {'statistically significant but' if significant else 'not significant and'} "
               f"{gain:+.1%} in RMSE, below the {NEGLIGIBLE:.0%} that would matter: TFO-MPC re-lifts the measured "
               "state every step and corrects with the fractional term, and the lifted and the no-lifting "
               "models predict equally well (Table 4)")
        lines.append(f"- The Koopman lifting matters for control (the paper implies so): {_verdict(matters)}: {why}.")
    return table, lines


def split_report(study: pd.DataFrame | None) -> list[str]:
    """The split study (docs/split_study.csv, from `python -m pipelines.split_study`) and its conclusion."""
    if study is None or study.empty:
        return ["The split study has not been collected (docs/split_study.csv is missing; see docs/learning.md)."]
    lines = ["| experiment | split | trajectories | model | test RMSE | train RMSE |", "|---|---|---|---|---|---|"]
    lines += [f"| {r.experiment} | {r.split} | {r.trajectories} | {r.model} | {r.test_rmse:.4g} | {r.train_rmse:.4g} |"
              for r in study.itertuples()]
    get = lambda exp, model: study[(study.experiment == exp) & (study.model == model)].test_rmse  # noqa: E731
    out = ["", ""]
    effects = {}
    for model in ("den_l3", "dkn_d30"):
        base = get("traj-1x", model)
        if base.empty:
            continue
        b = float(base.iloc[0])
        parts = []
        for exp, label in (("window-1x", "window split"), ("traj-2x", "2x trajectories"), ("traj-5x", "5x trajectories")):
            x = get(exp, model)
            if not x.empty:
                effects[(model, exp)] = float(x.iloc[0]) / b
                parts.append(f"{label} {float(x.iloc[0]) / b:.2f}x")
        out.append(f"- {model}: test RMSE against the trajectory split with 1x data ({b:.3g}): {', '.join(parts)}.")
    for model, what in (("den_l3", "DEN"), ("dkn_d30", "DKN")):
        w, five = effects.get((model, "window-1x")), effects.get((model, "traj-5x"))
        if w is None or five is None:
            continue
        if max(abs(np.log(w)), abs(np.log(five))) < np.log(1 + NEGLIGIBLE):
            verdict = (f"neither: the window split ({w:.2f}x) and 5x the data ({five:.2f}x) leave its test error "
                       f"within {NEGLIGIBLE:.0%}, so its gap to the paper is the model class, not the data or the split")
        elif w < five:
            verdict = (f"the split: a window split lowers its test error ({w:.2f}x) more than 5x the data does "
                       f"({five:.2f}x), so how the test set is drawn explains the gap")
        else:
            verdict = (f"the amount of data: 5x the trajectories lowers its test error ({five:.2f}x) more than a "
                       f"window split does ({w:.2f}x), so the trajectory-wise split alone does not explain the gap")
        out.append(f"- Conclusion for the {what}: the numbers support {verdict}.")
    dkn_w = study[(study.experiment == "window-1x") & study.model.str.startswith("dkn_d")]
    if len(dkn_w) >= 3:
        e = dict(zip(dkn_w.model, dkn_w.test_rmse))
        out.append("- DKN against d under the window split: " + ", ".join(f"{k} {v:.3g}" for k, v in sorted(
            e.items(), key=lambda kv: int(kv[0][5:]))) + ".")
    return lines + out


CHAIN = ("simulate", "dataset", "train_den", "train_dkn", "control_case1", "control_case2", "monte_carlo", "tables")


def timings_report(timings_dir: Path) -> list[str]:
    """The wall time of every stage run recorded in out_dir/timings/ (written by each stage)."""
    files = sorted(Path(timings_dir).glob("*.json")) if Path(timings_dir).is_dir() else []
    t = {}
    for f in files:
        try:
            rec = json.loads(f.read_text())
            t[rec["stage"]] = float(rec["wall_time_s"])
        except (ValueError, KeyError):
            continue
    rows = [(k, v) for s in CHAIN for k, v in sorted(t.items()) if k == s or k.startswith(s + "@")]
    if not rows:
        return ["No stage times recorded in this workspace (stages restored from the DVC cache are not timed)."]
    lines = ["| stage | wall time [s] |", "|---|---|"] + [f"| {k} | {v:.1f} |" for k, v in rows]
    lines.append(f"| **total** | **{sum(v for _, v in rows):.1f}** ({sum(v for _, v in rows) / 60:.1f} min) |")
    return lines
