"""The paper's closed-loop claims (sections 6.3-6.4) against Tables 5-6 and the Monte Carlo study, and the
closed-loop model ablation: every verdict a :class:`ffsr.report.claims.Claim`.

The claims name the paper's four methods by their paper column (0 the proposed TFO-MPC, 1 DK-MPC, 2
DK-FOSMC, 3 Exp-CTFOSMC: ``ffsr.control.registry``); a run that lacks one skips them, and a failed run ranks
worst. A ranking holds only for a strictly best controller ("tied with" says otherwise); the Monte Carlo's
rankings also need the paired tests, Holm-adjusted per section (``ffsr.report.family``). Rankings are over the
paper's four; other controllers (plug-ins) are listed beside them.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ffsr.metrics import COUNTED_OUTCOMES, LOST_FACTOR, SETTLE_BAND
from ffsr.report.claims import CONTRADICTED, HOLDS, NOT_SHOWN, TIED, Block, Claim, Skipped, combined
from ffsr.report.family import RATE_MARGIN, TIE_MARGIN, Family, resamples_for, strict_best
from ffsr.report.numbers import signed_percent
from ffsr.study.inference import Estimate, ratio_margin_p
from ffsr.study.stats import COMPARED, Grids, p_column, relative, seeds_needed, subsets

PROPOSED, DK_MPC, DK_FOSMC, EXP = range(4)   # the paper's columns
# the paper's relative numbers (sections 6.3-6.4): ISCI saved by TFO-MPC against DK-FOSMC and Exp-CTFOSMC per case,
# and case 2's reductions of RMSE and ITSE against each
PAPER_SAVINGS = {1: {"dk_fosmc": "18.58 %", "exp": "18.13 %"}, 2: {"dk_fosmc": "10.83 %", "exp": "12.82 %"}}
PAPER_REDUCTIONS = {"dk_fosmc": "RMSE 4.05 %, ITSE 81.77 %", "exp": "RMSE 7.19 %, ITSE 82.95 %"}
NEGLIGIBLE = 0.05   # a relative change below this is no effect (the ablation, the split study)


def paper_methods(controllers: dict) -> dict[int, str]:
    """paper column -> the controller name that has it."""
    return {info["paper_column"]: name for name, info in controllers.items() if info["paper_column"] is not None}


def _label(controllers: dict, name: str) -> str:
    return controllers[name]["label"]


def _ranking(values: dict[str, float], controllers: dict) -> str:
    return ", ".join(f"{_label(controllers, m)} {_fmt(values, m)}" for m, v in sorted(values.items(), key=lambda mv: mv[1]))


def _fmt(values: dict[str, float], m: str) -> str:
    return "failed" if values[m] == np.inf else f"{values[m]:.3g}"


def case_claims(case: int, t: pd.DataFrame, controllers: dict) -> tuple[list[Claim | Skipped], list[str]]:
    """The claims of one case on its table (``ffsr.report.tables.case_table``), and notes."""
    cols = paper_methods(controllers)
    if not set(range(4)) <= set(cols) or not set(cols.values()) <= set(t.method):
        return [Skipped("the paper's claims of this case", "not all four of the paper's controllers ran; "
                        "claims need all four")], []
    four = [cols[i] for i in range(4)]
    s = t.set_index("method")
    failed = {m for m in four if s.loc[m, "failed"]}
    # a failed run ranks worst on every metric: its error and effort are unbounded, so a claim that needs it to do
    # well is contradicted and a tie of two failed runs is a tie
    col = lambda c: {m: (np.inf if m in failed else float(s.loc[m, c])) for m in four}   # noqa: E731

    def ranked(c: str, who: str, lowest: bool = True) -> tuple[str, str]:
        """(state, why) of "``who`` has the lowest (highest) ``c``": holds, tied (equal to the best), contradicted."""
        best, tied = strict_best(col(c), lowest)
        if best == who:
            return HOLDS, ""
        word = "lowest" if lowest else "highest"
        if who in tied:
            return TIED, f"with {', '.join(_label(controllers, m) for m in tied if m != who)}"
        return CONTRADICTED, f"{', '.join(_label(controllers, m) for m in tied)} {word}"

    def below(*pairs: tuple[str, str, str]) -> str:
        """The state of "a's c below b's" for every (a, b, c) of ``pairs``: holds, tied (equal), contradicted."""
        return combined(HOLDS if col(c)[a] < col(c)[b] else TIED if col(c)[a] == col(c)[b] else CONTRADICTED
                        for a, b, c in pairs)

    def claim(text: str, state: str, numbers: str, why: str = "") -> Claim:
        return Claim(text, state == HOLDS, numbers, why, state)

    def failed_why(*names: str) -> str:
        return ", ".join(f"{_label(controllers, m)} failed" for m in names if m in failed)

    tfo, dk, fo, ex = four
    v = {i: s.loc[cols[i]] for i in range(4)}
    r_tfo, r_dk, r_fo, r_ex = (v[i] for i in range(4))
    itse, energy, worst_rmse, worst_itse = (ranked("itse_ours", tfo), ranked("isci_ours", dk),
                                            ranked("rmse_ours", dk, False), ranked("itse_ours", dk, False))
    attitude = ranked("attitude_disturbance", dk)
    late = min(col("isci_first_second")[fo], col("isci_first_second")[ex])
    early = max(col("isci_first_second")[tfo], col("isci_first_second")[dk])
    def saved(other: str, row) -> str:
        ours = "a failed run has no saving" if failed & {tfo, other} else \
            f"{signed_percent(1 - r_tfo.isci_ours / row.isci_ours, space=True)} saved"
        return (f"ISCI {_fmt(col('isci_ours'), tfo)} vs {_fmt(col('isci_ours'), other)}: {ours}; paper: "
                f"{PAPER_SAVINGS.get(case, {}).get('dk_fosmc' if other == fo else 'exp', '?')} saved")

    def reduced(other: str, row) -> str:
        if failed & {tfo, other}:
            return "a failed run has no reduction"
        return (f"RMSE {signed_percent(1 - r_tfo.rmse_ours / row.rmse_ours)}, ITSE "
                f"{signed_percent(1 - r_tfo.itse_ours / row.itse_ours)} reduced; paper: "
                f"{PAPER_REDUCTIONS['dk_fosmc' if other == fo else 'exp']}")

    reach = col("reach_time") if "reach_time" in s else {}
    calmer = below((tfo, fo, "attitude_disturbance"), (tfo, ex, "attitude_disturbance"))
    effort = (NOT_SHOWN if failed & {fo, ex} else HOLDS if late > early else TIED if late == early else CONTRADICTED)
    claims = [
        claim("TFO-MPC has the lowest ITSE", itse[0], _ranking(col("itse_ours"), controllers), itse[1]),
        claim("DK-MPC has the lowest ISCI (least energy)", energy[0], _ranking(col("isci_ours"), controllers), energy[1]),
        claim("DK-MPC has the worst RMSE and ITSE (slowest, least precise)", combined([worst_rmse[0], worst_itse[0]]),
              f"RMSE: {_ranking(col('rmse_ours'), controllers)}", worst_rmse[1] or worst_itse[1]),
        claim("the TFO variable improves on DK-MPC in RMSE and ITSE", below((tfo, dk, "rmse_ours"), (tfo, dk, "itse_ours")),
              f"RMSE {_fmt(col('rmse_ours'), tfo)} vs {_fmt(col('rmse_ours'), dk)} m, ITSE {_fmt(col('itse_ours'), tfo)} "
              f"vs {_fmt(col('itse_ours'), dk)}", failed_why(tfo, dk)),
        claim("TFO-MPC needs less energy than DK-FOSMC", below((tfo, fo, "isci_ours")), saved(fo, r_fo),
              failed_why(tfo, fo)),
        claim("TFO-MPC needs less energy than Exp-CTFOSMC", below((tfo, ex, "isci_ours")), saved(ex, r_ex),
              failed_why(tfo, ex)),
        claim("the FOSMC baselines spend the most effort in the first second", effort,
              f"ISCI over 0-1 s: {_ranking(col('isci_first_second'), controllers)}" + (
                  "; torques at the limit in 0-1 s: " + ", ".join(
                      f"{_label(controllers, m)} {v:.0%}" for m, v in col("saturation_first_second").items())
                  if "saturation_first_second" in s and s.saturation_first_second.notna().all() else ""),
              "a FOSMC run failed: its effort is not measured" if failed & {fo, ex} else ""),
        claim("DK-MPC disturbs the base attitude least", attitude[0],
              f"sum ||omega_0||^2: {_ranking(col('attitude_disturbance'), controllers)}", attitude[1]),
        claim("TFO-MPC disturbs the base attitude less than both FOSMC baselines", calmer,
              f"sum ||omega_0||^2: {_ranking(col('attitude_disturbance'), controllers)}", failed_why(tfo, fo, ex)),
        claim("DK-FOSMC (learned) beats Exp-CTFOSMC (explicit) in RMSE and ITSE under the mismatch",
              below((fo, ex, "rmse_ours"), (fo, ex, "itse_ours")),
              f"RMSE {_fmt(col('rmse_ours'), fo)} vs {_fmt(col('rmse_ours'), ex)} m, ITSE {_fmt(col('itse_ours'), fo)} "
              f"vs {_fmt(col('itse_ours'), ex)}", failed_why(fo, ex)),
    ]
    if case == 1:   # "Since the proposed method is slower than DK-FOSMC in the initial stage, its RMSE is slightly higher"
        lowest = ranked("rmse_ours", fo)
        claims.append(claim("DK-FOSMC has the lowest RMSE", lowest[0], f"RMSE: {_ranking(col('rmse_ours'), controllers)}",
                            lowest[1]))
    if case == 2:   # "During the initial phase of tracking control, DK-FOSMC exhibits the fastest response"
        first = ranked("reach_time", fo) if reach else (NOT_SHOWN, "no reach time")
        claims.append(claim("DK-FOSMC responds fastest (first into the 1 cm band)", first[0],
                            "time to 1 cm [s]: " + (_ranking(reach, controllers) if reach else "not measured"),
                            first[1] if first[1] != "" else ""))
        claims += [claim(f"TFO-MPC reduces RMSE and ITSE against {paper_name}",
                         below((tfo, o, "rmse_ours"), (tfo, o, "itse_ours")), reduced(o, r), failed_why(tfo, o))
                   for o, r, paper_name in ((fo, r_fo, "DK-FOSMC"), (ex, r_ex, "Exp-CTFOSMC"))]
    if failed:
        notes_failed = [f"- Failed runs (ranked worst on every metric): {', '.join(_label(controllers, m) for m in four if m in failed)} "
                        "(see metrics.csv)."]
    else:
        notes_failed = []
    bad = {m: s.loc[m, "outcome"] for m in four if m not in failed and "outcome" in s
           and s.loc[m, "outcome"] in COUNTED_OUTCOMES}
    if bad:
        notes_failed.append("- Runs that went bad (docs/monte_carlo.md, \"Outcomes\"; in every number above): " + ", ".join(
            f"{_label(controllers, m)} {o}" for m, o in bad.items()) + ".")
    scale = float(np.median(t.set_index("method").loc[[m for m in four if m not in failed] or four, "rmse_ratio"]))
    notes = notes_failed + [f"- Our RMSE is {scale:.2g}x the paper's (median over methods). The paper gives neither its "
             f"initial configuration nor its run length; ours starts {r_tfo.initial_error:.3g} m from the "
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


def mc_claims(summary: pd.DataFrame, episodes: pd.DataFrame, confidence: float, controllers: dict, reference: str,
              significance: float, seed: int = 0) -> list[Block]:
    """The paper's ranking claims re-tested over the Monte Carlo episodes (``episodes``: one training run's, or the
    pooled (draw, seed) pairs of several): a ranking holds where the controller is strictly best in the mean and
    better than each of the others by its paired test, Holm-adjusted over the section's tests
    (:mod:`ffsr.report.family`). The claims are tested only where ``reference`` is the proposed method."""
    s = summary[summary.targets == "all"].set_index("variant")
    cols = paper_methods(controllers)
    if not set(range(4)) <= set(cols) or not set(cols.values()) <= set(s.index):
        return ["Not all four of the paper's controllers ran in the Monte Carlo study; the ranking claims need all four."]
    if cols[PROPOSED] != reference:
        return [f"The paired tests are against {_label(controllers, reference)} (mc.reference), not the paper's "
                "proposed method; the paper's ranking claims are not tested."]
    four = [cols[i] for i in range(4)]
    tfo, dk, fo, ex = four
    name = lambda m: _label(controllers, m)   # noqa: E731
    part = subsets(episodes, 0)["all"]
    grids = Grids(part[part.variant.isin(four)])
    tests = ([(tfo, v, "itse") for v in four[1:]] + [(tfo, dk, "rmse")] + [(dk, v, "isci") for v in (tfo, fo, ex)]
             + [(tfo, fo, "isci"), (tfo, ex, "isci")] + [(dk, v, "attitude_disturbance") for v in (tfo, fo, ex)]
             + [(tfo, fo, "attitude_disturbance"), (tfo, ex, "attitude_disturbance")]
             + [(fo, ex, "rmse")] + [(tfo, v, "success") for v in four[1:]])
    fam = Family.of("the Monte Carlo ranking claims", grids, tests, confidence, significance, seed)
    column = lambda m: "success_rate" if m == "success" else f"{m}_mean"   # noqa: E731
    values = lambda m: {v: float(s.loc[v, column(m)]) for v in four}   # noqa: E731
    rank = lambda m: ", ".join(f"{name(v)} {x:.3g}" for v, x in  # noqa: E731
                               sorted(values(m).items(), key=lambda vx: -vx[1] if m == "success" else vx[1]))

    def shortfall(states: dict[tuple[str, str], str]) -> str:
        """Why a claim does not hold: its comparisons that do not, grouped by state and metric, in words."""
        groups: dict[tuple[str, str], list[str]] = {}
        for (v, m), st in states.items():
            if st != HOLDS:
                groups.setdefault((st, m), []).append(name(v))
        words = {TIED: "tied with", CONTRADICTED: "worse than", NOT_SHOWN: "not shown better than"}
        return "; ".join(f"{words[st]} {', '.join(vs)} in {m.upper()}" + (f" (within {fam.margin(m)})" if st == TIED
                                                                         else "") for (st, m), vs in groups.items())

    def undecided(state: str) -> str:
        """Where a claim is not shown because no test of the family can reach its Holm threshold (too few seeds),
        the reason first."""
        return "" if fam.resolves() or state != NOT_SHOWN else (
            f"{fam.seeds} seeds cannot decide it, {seeds_needed(fam.tests, significance)} would. It is ")

    def best_claim(text: str, who: str, m: str) -> Claim:
        best, tied = strict_best(values(m), lowest=m != "success")
        others = [v for v in four if v != who]
        states = {(v, m): fam.state(who, v, m) for v in others}
        state = combined(states.values())
        if state == HOLDS and best != who:   # every test decided, the means over every finished run rank otherwise
            state = NOT_SHOWN
        why = "" if state == HOLDS else undecided(state) + shortfall(states)
        if state != HOLDS and best != who and not why:
            why = f"{', '.join(name(v) for v in tied)} {'highest' if m == 'success' else 'lowest'}"
        return Claim(text, state == HOLDS, f"{rank(m)}; against " + "; ".join(f"{name(v)} {fam.evidence(who, v, m)}"
                                                                             for v in others), why, state)

    def pair_claim(text: str, who: str, against: list[str], metrics: list[str]) -> Claim:
        states = {(v, m): fam.state(who, v, m) for v in against for m in metrics}
        state = combined(states.values())
        why = "" if state == HOLDS else undecided(state) + shortfall(states)
        return Claim(text, state == HOLDS, "; ".join(f"{m.upper()} against {name(v)} {fam.evidence(who, v, m)}"
                                                     for v in against for m in metrics), why, state)

    claims = [
        best_claim("TFO-MPC has the lowest mean ITSE, significantly below each baseline", tfo, "itse"),
        pair_claim("TFO-MPC improves on DK-MPC in RMSE and ITSE", tfo, [dk], ["rmse", "itse"]),
        best_claim("DK-MPC has the lowest mean ISCI", dk, "isci"),
        pair_claim("TFO-MPC needs less energy than DK-FOSMC", tfo, [fo], ["isci"]),
        pair_claim("TFO-MPC needs less energy than Exp-CTFOSMC", tfo, [ex], ["isci"]),
        best_claim("DK-MPC disturbs the base attitude least", dk, "attitude_disturbance"),
        pair_claim("TFO-MPC disturbs the base attitude less than both FOSMC baselines", tfo, [fo, ex],
                   ["attitude_disturbance"]),
        pair_claim("DK-FOSMC (learned) beats Exp-CTFOSMC (explicit) in RMSE", fo, [ex], ["rmse"]),
        best_claim("TFO-MPC succeeds most often", tfo, "success"),
    ]
    over = (f"{len(grids.draws)} draws on each of {len(grids.seeds)} training seeds ((draw, seed) pairs)"
            if len(grids.seeds) > 1 else f"{len(grids.draws)} paired episodes")
    lines: list[Block] = [
        f"Over {over}, means over the finished runs with {confidence:.0%} intervals. A difference is paired, over the "
        "pairs both controllers finished, and a failed run counts against the success rate.",
        "A ranking holds only for a strictly best controller that is significantly better than each other one. "
        "Each claim quotes its differences with their intervals; the table after the claims has each test's p, Holm p "
        "and pairs.",
        f"A difference is a tie where its whole {confidence:.0%} interval lies within {TIE_MARGIN:.0%} of the two "
        f"means ({RATE_MARGIN * 100:g} point for success): {TIE_MARGIN:.0%} is below the smallest gap the paper ranks "
        "two methods by (1.6 %, case 1's RMSE). Over seeds the interval is the seeds' own (Student's t).", ""]
    lines += claims
    pair = "(draw, seed) pair" if len(grids.seeds) > 1 else "draw"
    lines.append(f"- Probability that TFO-MPC has the lower RMSE on a random {pair} (a failed run ranked worst): " +
                 ", ".join(f"against {name(v)} {_interval(fam.improvement(tfo, v, 'rmse'))}" for v in four[1:]) + ".")
    shown = [m for m in s.index if m in controllers]
    lines.append(went_bad(s, shown, name))
    for m in (m for m in shown if m not in four):
        r = s.loc[m]
        lines.append(f"- {name(m)} (not in the paper): RMSE {_ci(r, 'rmse')} m (p = {_p(r, 'rmse', reference):.2g} "
                     f"against {name(reference)}, unadjusted), ISCI {_ci(r, 'isci')}, success {r.success_rate:.0%}; "
                     "no claim.")
    return lines + ["", *fam.table(name)]


def went_bad(s: pd.DataFrame, shown: list[str], name) -> str:
    """The runs that faulted, and (where the episodes carry an outcome: ``ffsr.metrics.outcome``) those that were lost
    after reaching the target, ended with a torque at its limit, or ended far from the target, per controller."""
    failed = {name(v): int(s.loc[v, "n_failed"]) for v in shown if s.loc[v, "n_failed"]}
    text = (f"- Faulted runs (left out of the means, counted as no success): "
            f"{', '.join(f'{k} {v}' for k, v in failed.items()) if failed else 'none'}.")
    kinds = [o for o in COUNTED_OUTCOMES if f"n_{o}" in s.columns]
    if not kinds:
        return text
    bad = {name(v): ", ".join(f"{int(s.loc[v, f'n_{o}'])} {o}" for o in kinds if s.loc[v, f"n_{o}"])
           for v in shown}
    bad = {k: v for k, v in bad.items() if v}
    return (text + " Runs that went bad: " + ("; ".join(f"{k} {v}" for k, v in bad.items()) if bad else "none") +
            ". They count in the means, and as no success where they end off the target (monte_carlo/bad_episodes.csv "
            f"says why). Lost: reached the {SETTLE_BAND * 100:g} cm band, then strayed beyond {LOST_FACTOR:g} "
            f"tolerances; saturated: a torque at its limit in the final window; far: ended beyond {LOST_FACTOR:g} "
            "tolerances.")


def _interval(e: Estimate) -> str:
    return f"{e.value:.2f} [{e.low:.2f}, {e.high:.2f}]"


def ablation_report(summary: pd.DataFrame, episodes: pd.DataFrame, controllers: dict, models: dict, model: str,
                    significance: float, prediction: pd.DataFrame | None = None,
                    seed: int = 0) -> tuple[pd.DataFrame, list[Block]]:
    """Each ablation controller with each lifted model on the ablation episodes (paired against the same
    controller on ``model``, the main one), whether better prediction buys closed-loop accuracy (against each
    model's 10-step prediction RMSE, ``prediction``: prediction/horizon.csv), and whether the lifting matters (the
    main model's RMSE more than :data:`NEGLIGIBLE` below the no-lifting model's, ``linear``, by a one-sided test
    against that margin). The paired tests of a controller's models are one Holm family."""
    part = summary[summary.targets == "ablation"]
    abl = part[part.variant.str.contains("@", regex=False)]
    if abl.empty:
        return pd.DataFrame(), ["No model ablation ran (mc.ablation.episodes = 0)."]
    bases = sorted({v.split("@")[0] for v in abl.variant}, key=list(controllers).index)
    part = part[part.variant.isin(bases) | part.variant.isin(abl.variant)]
    cols = ["variant", "seeds", "episodes", "n_failed", "rmse_mean", "rmse_ci_low", "rmse_ci_high", "itse_mean",
            "isci_mean", "isci_ci_low", "isci_ci_high", "final_error_mean", "success_rate", "success_ci_low",
            "success_ci_high", "p_rmse_vs_base", "p_isci_vs_base"]
    table = part[[c for c in cols if c in part.columns]].reset_index(drop=True)
    table.loc[table.variant.isin(bases), "variant"] = table.variant + f"@{model}"
    s = part.set_index("variant")
    pred = prediction.set_index("model").rmse_10 if prediction is not None and not prediction.empty else pd.Series(dtype=float)
    confidence = 0.95
    lines: list[Block] = []
    for base in bases:
        ref = s.loc[base]
        name = _label(controllers, base)
        variants = [v for v in abl.variant if v.split("@")[0] == base]
        ablated = subsets(episodes, 0)["all"]
        grids = Grids(ablated[ablated.variant.isin([base, *variants])])
        margins = {}
        if f"{base}@linear" in variants:
            r = resamples_for(3 * len(variants) + 1, significance)
            lifting = relative(grids, base, f"{base}@linear", "rmse", confidence, r, seed)
            # gain > margin: one run's pairs by the sign-flip test of main - (1 - margin) linear, several runs' by
            # the two-stage bootstrap of the relative change
            margins["lifting"] = (ratio_margin_p(grids(base, "rmse").ravel(), grids(f"{base}@linear", "rmse").ravel(),
                                                 1 - NEGLIGIBLE, "less", r, seed) if len(grids.seeds) == 1
                                  else lifting.p_below(-NEGLIGIBLE))
        fam = Family.of(f"{name}'s model ablation", grids, [(v, base, m) for v in variants for m in COMPARED],
                        confidence, significance, seed, margins)
        lines += [f"{name} on the same {len(grids.draws)} draws with each model, the Jacobian model unchanged, "
                  f"against {name} on {model} (the tests after the list):", ""]
        for v in variants:
            r, m = s.loc[v], v.split("@")[1]
            predicted = f"; 10-step prediction {pred[m]:.3g}" if m in pred.index else ""
            lines.append(f"- {models.get(m, {}).get('label', m)} ({m}{predicted}): RMSE {_ci(r, 'rmse')} m against "
                         f"{_ci(ref, 'rmse')} m ({r.rmse_mean / ref.rmse_mean - 1:+.1%} against {model}, a - b {fam.evidence(v, base, 'rmse')}); "
                         f"ITSE {r.itse_mean:.3g} vs {ref.itse_mean:.3g}; ISCI {_ci(r, 'isci')} vs {_ci(ref, 'isci')}; "
                         f"success {r.success_rate:.0%} vs {ref.success_rate:.0%}.")
        lines += prediction_claim(base, name, model, ref, s, variants, pred, fam)
        if "lifting" in margins:
            gain, p_adj = -lifting.value, fam.adjusted_extra("lifting")
            matters = bool(gain > NEGLIGIBLE and p_adj < significance)
            # contradicted: the gain's whole interval lies below the margin that would matter
            state = HOLDS if matters else CONTRADICTED if -lifting.low < NEGLIGIBLE else NOT_SHOWN
            why = ("the lifted model tracks markedly better, beyond the margin" if matters else
                   f"{gain:+.1%} in RMSE [{-lifting.high:+.1%}, {-lifting.low:+.1%}]: "
                   + ("below" if state == CONTRADICTED else "not shown to exceed") +
                   f" the {NEGLIGIBLE:.0%} that would matter. The controller re-lifts the measured state every step, "
                   "and the lifted and the no-lifting models predict about equally well (Table 4)")
            lines.append(Claim(f"The paper's Koopman lifting ({model}) matters for {name} (the paper implies so)",
                               matters, f"RMSE gain over no lifting {gain:+.1%} [{-lifting.high:+.1%}, "
                               f"{-lifting.low:+.1%}]; the one-sided test of a gain above {NEGLIGIBLE:.0%} is "
                               "the table's margin test 'lifting'", why, state))
        lines += ["", *fam.table(lambda v: v)]
    return table, lines


def prediction_claim(base: str, name: str, model: str, ref, s: pd.DataFrame, variants: list[str],
                     pred: pd.Series, fam: Family) -> list[Block]:
    """Does the model that predicts best control best? Its closed-loop RMSE against the main model's (paired, in
    ``fam``), and the rank correlation of prediction and closed-loop RMSE over every model the controller ran."""
    known = [v for v in variants if v.split("@")[1] in pred.index]
    if model not in pred.index or not known:
        return []
    best = min(known, key=lambda v: pred[v.split("@")[1]])
    r, m = s.loc[best], best.split("@")[1]
    xs = [pred[model]] + [pred[v.split("@")[1]] for v in known]
    ys = [ref.rmse_mean] + [s.loc[v, "rmse_mean"] for v in known]
    rho = float(pd.Series(xs).rank().corr(pd.Series(ys).rank())) if len(xs) > 2 else float("nan")
    state = fam.state(best, base, "rmse")
    return [Claim(f"Better prediction buys {name} closed-loop accuracy", state == HOLDS,
                  f"{m} predicts {pred[model] / pred[m]:.2f}x better than {model} at 10 steps; RMSE "
                  f"{r.rmse_mean / ref.rmse_mean - 1:+.1%} ({fam.evidence(best, base, 'rmse')}), ISCI "
                  f"{r.isci_mean / ref.isci_mean - 1:+.1%}, "
                  f"success {r.success_rate:.0%} vs {ref.success_rate:.0%}; rank correlation of prediction and "
                  f"closed-loop RMSE over {len(xs)} models {rho:+.2f}", state=state)]
