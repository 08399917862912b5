"""The paper's closed-loop claims (sections 6.3-6.4) against Tables 5-6 and the Monte Carlo study, and the
closed-loop model ablation: every verdict a :class:`ffsr.report.claims.Claim`.

The claims name the paper's four methods by their paper column (0 the proposed TFO-MPC, 1 DK-MPC, 2
DK-FOSMC, 3 Exp-CTFOSMC: ``ffsr.control.registry``); a run that lacks one, or whose run of one failed,
skips them. Rankings are over the paper's four; other controllers (plug-ins) are listed beside them.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ffsr.report.claims import Block, Claim, Skipped
from ffsr.study.stats import p_column

PROPOSED, DK_MPC, DK_FOSMC, EXP = range(4)   # the paper's columns
PAPER_SAVINGS = {1: "18.6 % and 18.1 %", 2: "10.8 % and 12.8 %"}   # ISCI saved vs DK-FOSMC, Exp-CTFOSMC
NEGLIGIBLE = 0.05   # a relative change below this is no effect (the ablation, the split study)


def paper_methods(controllers: dict) -> dict[int, str]:
    """paper column -> the controller name that has it."""
    return {info["paper_column"]: name for name, info in controllers.items() if info["paper_column"] is not None}


def _label(controllers: dict, name: str) -> str:
    return controllers[name]["label"]


def _ranking(values: dict[str, float], controllers: dict) -> str:
    return ", ".join(f"{_label(controllers, m)} {v:.3g}" for m, v in sorted(values.items(), key=lambda mv: mv[1]))


def case_claims(case: int, t: pd.DataFrame, controllers: dict) -> tuple[list[Claim | Skipped], list[str]]:
    """The claims of one case on its table (``ffsr.report.tables.case_table``), and notes."""
    cols = paper_methods(controllers)
    if not set(range(4)) <= set(cols) or not set(cols.values()) <= set(t.method):
        return [Skipped("the paper's claims of this case", "not all four of the paper's controllers ran; "
                        "claims need all four")], []
    four = [cols[i] for i in range(4)]
    s = t.set_index("method")
    failed = [m for m in four if s.loc[m, "failed"]]
    if failed:
        names = ", ".join(_label(controllers, m) for m in failed)
        return [Skipped("the paper's claims of this case",
                        f"not all four finished ({names} failed: see metrics.csv); claims need all four")], []
    v = {i: s.loc[cols[i]] for i in range(4)}
    tfo, dk, fo, ex = (v[i] for i in range(4))
    col = lambda c: {m: float(s.loc[m, c]) for m in four}   # noqa: E731
    lowest = lambda c: min(four, key=lambda m: s.loc[m, c])   # noqa: E731
    highest = lambda c: max(four, key=lambda m: s.loc[m, c])   # noqa: E731
    claims = [
        Claim("TFO-MPC has the lowest ITSE", lowest("itse_ours") == cols[PROPOSED],
              _ranking(col("itse_ours"), controllers)),
        Claim("DK-MPC has the lowest ISCI (least energy)", lowest("isci_ours") == cols[DK_MPC],
              _ranking(col("isci_ours"), controllers)),
        Claim("DK-MPC has the worst RMSE and ITSE (slowest, least precise)",
              highest("rmse_ours") == cols[DK_MPC] and highest("itse_ours") == cols[DK_MPC],
              f"RMSE: {_ranking(col('rmse_ours'), controllers)}"),
        Claim("the TFO variable improves on DK-MPC in RMSE and ITSE",
              bool(tfo.rmse_ours < dk.rmse_ours and tfo.itse_ours < dk.itse_ours),
              f"RMSE {tfo.rmse_ours:.3g} vs {dk.rmse_ours:.3g} m, ITSE {tfo.itse_ours:.3g} vs {dk.itse_ours:.3g}"),
        Claim("TFO-MPC needs less energy than DK-FOSMC and Exp-CTFOSMC",
              bool(tfo.isci_ours < fo.isci_ours and tfo.isci_ours < ex.isci_ours),
              f"ISCI {tfo.isci_ours:.3g} vs {fo.isci_ours:.3g} and {ex.isci_ours:.3g} "
              f"({100 * (1 - tfo.isci_ours / fo.isci_ours):+.1f} % and {100 * (1 - tfo.isci_ours / ex.isci_ours):+.1f} % "
              f"saved; paper: {PAPER_SAVINGS.get(case, '?')})"),
        Claim("the FOSMC baselines spend the most effort in the first second",
              bool(min(fo.isci_first_second, ex.isci_first_second) > max(tfo.isci_first_second, dk.isci_first_second)),
              f"ISCI over 0-1 s: {_ranking(col('isci_first_second'), controllers)}"),
        Claim("DK-MPC disturbs the base attitude least", lowest("attitude_disturbance") == cols[DK_MPC],
              f"sum ||omega_0||^2: {_ranking(col('attitude_disturbance'), controllers)}"),
        Claim("DK-FOSMC (learned) beats Exp-CTFOSMC (explicit) in RMSE and ITSE under the mismatch",
              bool(fo.rmse_ours < ex.rmse_ours and fo.itse_ours < ex.itse_ours),
              f"RMSE {fo.rmse_ours:.3g} vs {ex.rmse_ours:.3g} m, ITSE {fo.itse_ours:.3g} vs {ex.itse_ours:.3g}"),
    ]
    scale = float(np.median(t.set_index("method").loc[four, "rmse_ratio"]))
    notes = [f"- Our RMSE is {scale:.2g}x the paper's (median over methods). The paper gives neither its "
             f"initial configuration nor its run length; ours starts {tfo.initial_error:.3g} m from the "
             "reference, and RMSE and ITSE scale with that distance and with the run length."]
    others = [m for m in t.method if m not in four]
    for m in others:
        r = s.loc[m]
        notes.append(f"- {_label(controllers, m)} (not in the paper): " + (
            "failed (see metrics.csv)." if r.failed else
            f"RMSE {r.rmse_ours:.3g} m, ITSE {r.itse_ours:.3g}, ISCI {r.isci_ours:.3g}; no paper value, no claim."))
    return claims, notes


def _ci(r, m: str, fmt: str = ".3g") -> str:
    return f"{getattr(r, m + '_mean'):{fmt}} [{getattr(r, m + '_ci_low'):{fmt}}, {getattr(r, m + '_ci_high'):{fmt}}]"


def _p(r, m: str, reference: str) -> float:
    return float(getattr(r, p_column(m, reference)))


def _significantly_lower(ref, other, m: str, reference: str, significance: float) -> bool:
    """ref's mean below other's and the paired test rejects equality at ``significance``."""
    return bool(getattr(ref, f"{m}_mean") < getattr(other, f"{m}_mean") and _p(other, m, reference) < significance)


def mc_claims(summary: pd.DataFrame, confidence: float, controllers: dict, reference: str,
              significance: float) -> list[Block]:
    """The paper's ranking claims re-tested over the Monte Carlo episodes (means, paired Wilcoxon tests
    against ``reference``, which must be the proposed method for the claims to be tested)."""
    s = summary[summary.targets == "all"].set_index("variant")
    cols = paper_methods(controllers)
    if not set(range(4)) <= set(cols) or not set(cols.values()) <= set(s.index):
        return ["Not all four of the paper's controllers ran in the Monte Carlo study; the ranking claims need all four."]
    if cols[PROPOSED] != reference:
        return [f"The paired tests are against {_label(controllers, reference)} (mc.reference), not the paper's "
                "proposed method; the paper's ranking claims are not tested."]
    four = [cols[i] for i in range(4)]
    tfo, dk, fo, ex = (s.loc[m] for m in four)
    name = lambda m: _label(controllers, m)   # noqa: E731
    lo = lambda m: min(four, key=lambda v: s.loc[v, f"{m}_mean"])  # noqa: E731
    rank = lambda m: ", ".join(f"{name(v)} {s.loc[v, f'{m}_mean']:.3g}" for v in  # noqa: E731
                               sorted(four, key=lambda v: s.loc[v, f"{m}_mean"]))
    pv = lambda m: ", ".join(f"{name(v)} p = {_p(s.loc[v], m, reference):.2g}" for v in four[1:])  # noqa: E731
    sig = lambda a, b, m: _significantly_lower(a, b, m, reference, significance)  # noqa: E731
    claims = [
        Claim("TFO-MPC has the lowest mean ITSE, significantly below each baseline",
              lo("itse") == four[0] and all(sig(tfo, s.loc[v], "itse") for v in four[1:]),
              f"{rank('itse')}; {pv('itse')}"),
        Claim("TFO-MPC improves on DK-MPC in RMSE and ITSE", sig(tfo, dk, "rmse") and sig(tfo, dk, "itse"),
              f"RMSE {_ci(tfo, 'rmse')} vs {_ci(dk, 'rmse')} m, p = {_p(dk, 'rmse', reference):.2g}"),
        Claim("DK-MPC has the lowest mean ISCI", lo("isci") == four[1], rank("isci")),
        Claim("TFO-MPC needs less energy than DK-FOSMC and Exp-CTFOSMC", sig(tfo, fo, "isci") and sig(tfo, ex, "isci"),
              f"ISCI {_ci(tfo, 'isci')} vs {_ci(fo, 'isci')} and {_ci(ex, 'isci')}; "
              f"p = {_p(fo, 'isci', reference):.2g}, {_p(ex, 'isci', reference):.2g}"),
        Claim("DK-MPC disturbs the base attitude least", lo("attitude_disturbance") == four[1],
              rank("attitude_disturbance")),
        Claim("DK-FOSMC (learned) beats Exp-CTFOSMC (explicit) in RMSE", bool(fo.rmse_mean < ex.rmse_mean),
              f"{_ci(fo, 'rmse')} vs {_ci(ex, 'rmse')} m"),
        Claim("TFO-MPC succeeds most often", max(four, key=lambda v: s.loc[v, "success_rate"]) == four[0],
              ", ".join(f"{name(v)} {s.loc[v, 'success_rate']:.0%} [{s.loc[v, 'success_ci_low']:.0%}, "
                        f"{s.loc[v, 'success_ci_high']:.0%}]" for v in four)),
    ]
    lines = [f"Over {int(tfo.episodes)} paired episodes (means with {confidence:.0%} bootstrap intervals; p: paired "
             f"Wilcoxon signed-rank against TFO-MPC; 'significantly' means p < {significance:g}):", ""]
    lines += claims
    shown = [m for m in s.index if m in controllers]
    failed = {name(v): int(s.loc[v, "n_failed"]) for v in shown if s.loc[v, "n_failed"]}
    lines.append(f"- Failed runs (left out of the means, counted as no success): "
                 f"{', '.join(f'{k} {v}' for k, v in failed.items()) if failed else 'none'}.")
    for m in (m for m in shown if m not in four):
        r = s.loc[m]
        lines.append(f"- {name(m)} (not in the paper): RMSE {_ci(r, 'rmse')} m (p = {_p(r, 'rmse', reference):.2g} "
                     f"against {name(reference)}), ISCI {_ci(r, 'isci')}, success {r.success_rate:.0%}; no claim.")
    return lines


def ablation_report(summary: pd.DataFrame, controllers: dict, models: dict, model: str, significance: float,
                    prediction: pd.DataFrame | None = None) -> tuple[pd.DataFrame, list[Block]]:
    """Each ablation controller with each lifted model on the ablation episodes (paired against the same
    controller on ``model``, the main one), whether better prediction buys closed-loop accuracy (against each
    model's 10-step prediction RMSE, ``prediction``: prediction/horizon.csv), and whether the lifting matters
    (the main model against ``linear``, the no-lifting model)."""
    part = summary[summary.targets == "ablation"]
    abl = part[part.variant.str.contains("@", regex=False)]
    if abl.empty:
        return pd.DataFrame(), ["No model ablation ran (mc.ablation.episodes = 0)."]
    bases = sorted({v.split("@")[0] for v in abl.variant}, key=list(controllers).index)
    part = part[part.variant.isin(bases) | part.variant.isin(abl.variant)]
    cols = ["variant", "episodes", "n_failed", "rmse_mean", "rmse_ci_low", "rmse_ci_high", "itse_mean", "isci_mean",
            "isci_ci_low", "isci_ci_high", "final_error_mean", "success_rate", "success_ci_low", "success_ci_high",
            "p_rmse_vs_base", "p_isci_vs_base"]
    table = part[[c for c in cols if c in part.columns]].reset_index(drop=True)
    table.loc[table.variant.isin(bases), "variant"] = table.variant + f"@{model}"
    s = part.set_index("variant")
    pred = prediction.set_index("model").rmse_10 if prediction is not None and not prediction.empty else pd.Series(dtype=float)
    lines = []
    for base in bases:
        ref = s.loc[base]
        name = _label(controllers, base)
        lines += [f"{name} on the same {int(ref.episodes)} episodes with each model (the Jacobian model unchanged; "
                  f"p: paired Wilcoxon against {name} on {model}):", ""]
        variants = [v for v in abl.variant if v.split("@")[0] == base]
        for v in variants:
            r, m = s.loc[v], v.split("@")[1]
            d_rmse = r.rmse_mean / ref.rmse_mean - 1
            predicted = f"; 10-step prediction {pred[m]:.3g}" if m in pred.index else ""
            lines.append(f"- {models.get(m, {}).get('label', m)} ({m}{predicted}): RMSE {_ci(r, 'rmse')} m against "
                         f"{_ci(ref, 'rmse')} m ({d_rmse:+.1%}, p = {_pbase(r, 'rmse'):.2g}); ITSE {r.itse_mean:.3g} vs "
                         f"{ref.itse_mean:.3g} (p = {_pbase(r, 'itse'):.2g}); ISCI {_ci(r, 'isci')} vs {_ci(ref, 'isci')} "
                         f"(p = {_pbase(r, 'isci'):.2g}); success {r.success_rate:.0%} vs {ref.success_rate:.0%}.")
        lines += prediction_claim(base, name, model, ref, s, variants, pred, significance)
        if f"{base}@linear" in s.index:
            nl = s.loc[f"{base}@linear"]
            gain = 1 - ref.rmse_mean / nl.rmse_mean
            significant = _pbase(nl, "rmse") < significance and _pbase(nl, "itse") < significance and gain > 0
            matters = significant and gain > NEGLIGIBLE
            why = ("the lifted model tracks significantly and markedly better" if matters else
                   f"the difference is {'statistically significant but' if significant else 'not significant or'} "
                   f"{gain:+.1%} in RMSE, below the {NEGLIGIBLE:.0%} that would matter: the controller re-lifts "
                   "the measured state every step, and the paper's lifted and the no-lifting models predict about "
                   "equally well (Table 4)")
            lines.append(Claim(f"The paper's Koopman lifting ({model}) matters for {name} (the paper implies so)",
                               matters, f"paired p = {_pbase(nl, 'rmse'):.2g} (RMSE), {_pbase(nl, 'itse'):.2g} (ITSE)",
                               why))
        lines.append("")
    return table, lines


def prediction_claim(base: str, name: str, model: str, ref, s: pd.DataFrame, variants: list[str],
                     pred: pd.Series, significance: float) -> list[Block]:
    """Does the model that predicts best control best? Its closed-loop RMSE against the main model's (paired),
    and the rank correlation of prediction and closed-loop RMSE over every model the controller ran."""
    known = [v for v in variants if v.split("@")[1] in pred.index]
    if model not in pred.index or not known:
        return []
    best = min(known, key=lambda v: pred[v.split("@")[1]])
    r, m = s.loc[best], best.split("@")[1]
    xs = [pred[model]] + [pred[v.split("@")[1]] for v in known]
    ys = [ref.rmse_mean] + [s.loc[v, "rmse_mean"] for v in known]
    rho = float(pd.Series(xs).rank().corr(pd.Series(ys).rank())) if len(xs) > 2 else float("nan")
    better = bool(r.rmse_mean < ref.rmse_mean and _pbase(r, "rmse") < significance)
    return [Claim(f"Better prediction buys {name} closed-loop accuracy", better,
                  f"{m} predicts {pred[model] / pred[m]:.2f}x better than {model} at 10 steps; RMSE "
                  f"{r.rmse_mean / ref.rmse_mean - 1:+.1%} (p = {_pbase(r, 'rmse'):.2g}), ISCI "
                  f"{r.isci_mean / ref.isci_mean - 1:+.1%} (p = {_pbase(r, 'isci'):.2g}), success "
                  f"{r.success_rate:.0%} vs {ref.success_rate:.0%}; rank "
                  f"correlation of prediction and closed-loop RMSE over {len(xs)} models {rho:+.2f}")]


def _pbase(r, m: str) -> float:
    return float(getattr(r, f"p_{m}_vs_base", np.nan))
