"""The equal-budget tuning (docs/tuning.md): every controller's paper and tuned gains, the study's objective on its
tuning draws and on the held-out Monte Carlo draws of every training seed, the tuned gains' metrics per seed, and the
paper claims whose verdict the tuned gains change.

The objective on held-out draws is the tuning objective (``ffsr.tuning.objective``) over the Monte Carlo's evaluation
draws: a faulted run costs as much as the worst missed one. "Survives" is the objective's gain on held-out draws
over its gain on the tuning draws (1: all of it, 0: none, below 0: the tuned gains do worse there).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ffsr.report.claims import Block, Claim, Skipped
from ffsr.report.tables import markdown
from ffsr.tuning.objective import MISSED, episode_cost


@dataclass(frozen=True)
class Study:
    """One controller's tuning outputs: trials.csv, best.yaml (parsed) and importance.csv."""

    trials: pd.DataFrame
    best: dict
    importance: pd.DataFrame


def costs(episodes: pd.DataFrame, method: str) -> np.ndarray:
    """The tuning objective's cost of each of ``method``'s runs (its main variant) in a Monte Carlo study's episodes."""
    g = episodes[episodes.variant == method]
    return np.array([MISSED + 1.0 if r.failed else episode_cost(r.rmse, r.initial_error, r.final_error, bool(r.success))
                     for r in g.itertuples()])


def per_seed(paper: dict[int, pd.DataFrame], tuned: dict[int, pd.DataFrame], method: str) -> pd.DataFrame:
    """Per training seed with both studies: the objective, success, RMSE, ITSE and ISCI at the paper's and the tuned
    gains (means over the draws)."""
    rows = []
    for k in sorted(set(paper) & set(tuned)):
        row = {"seed": k}
        for name, frame in (("paper", paper[k]), ("tuned", tuned[k])):
            g = frame[frame.variant == method]
            row |= {f"objective_{name}": float(costs(frame, method).mean()), f"success_{name}": float(g.success.mean()),
                    **{f"{m}_{name}": float(g[m].mean()) for m in ("rmse", "itse", "isci")}}
        rows.append(row)
    return pd.DataFrame(rows)


def survives(paper_tune: float, tuned_tune: float, paper_held: float, tuned_held: float) -> float:
    gain = paper_tune - tuned_tune
    return float("nan") if gain <= 0 else (paper_held - tuned_held) / gain


def gains_table(study: Study, paper_gains: dict) -> pd.DataFrame:
    """Each gain: the paper's value (an array gain: its first and last entries), the study's parameter at its best."""
    rows = []
    for name, x in study.best["params"].items():
        base = paper_gains.get(name)
        array = isinstance(base, list)
        rows.append({"gain": name, "paper": ("scale 1 of " + "/".join(f"{v:g}" for v in (base[0], base[-1])))
                     if array else f"{base:g}" if base is not None else "-",
                     "tuned": f"scale {x:.3g}" if array else f"{x:.4g}"})
    return pd.DataFrame(rows)


def section(studies: dict[str, Study], labels: dict[str, str], paper_gains: dict[str, dict],
            paper_mc: dict[int, pd.DataFrame], tuned_mc: dict[int, pd.DataFrame], by_reading: pd.DataFrame | None,
            budget: dict) -> list[Block]:
    """The section's lines. ``studies``: controller -> its outputs; ``paper_gains``: controller -> gain name -> its
    configured value; ``paper_mc``/``tuned_mc``: seed -> Monte Carlo episodes at the paper's / the tuned gains;
    ``by_reading``: ``ffsr.report.readings.over_readings``'s table; ``budget``: trials, draws, sampler, seed."""
    if not studies:
        return ["No tuning study ran (stage `tune`: `python -m pipelines.tune controller=<name>`)."]
    lines: list[Block] = [
        f"Every controller gets the same budget: {budget['trials']} trials of Optuna's {budget['sampler'].upper()} "
        f"sampler (seed {budget['seed']}) over its own declared gains. Each trial is the mean cost over "
        f"{budget['draws']} tuning draws on seed 0's models, and trial 1 is the paper's gains. The cost is a run's "
        f"RMSE over its initial error when it ends in the success band, and {MISSED:g} or more when it does not "
        "(docs/tuning.md). The tuned gains are judged on draws no trial saw: the Monte Carlo's evaluation draws, on "
        "seed 0's models and on training seeds 1-4.", ""]
    summary, seed_rows, claims = [], [], []
    for c, st in studies.items():
        t = st.trials
        paper_tune, tuned_tune = float(t.objective.iloc[0]), float(st.best["objective"])
        ps = per_seed(paper_mc, tuned_mc, c)
        row = {"controller": labels.get(c, c), "best trial": int(st.best["trial"]) + 1,
               "failed trials": int((t.state == "fail").sum()), "tuning: paper": paper_tune, "tuning: tuned": tuned_tune}
        if len(ps) and 0 in set(ps.seed):
            s0 = ps[ps.seed == 0].iloc[0]
            row |= {"held-out draws: paper": s0.objective_paper, "held-out draws: tuned": s0.objective_tuned,
                    "survives": survives(paper_tune, tuned_tune, s0.objective_paper, s0.objective_tuned)}
        others = ps[ps.seed != 0]
        if len(others):
            row |= {"seeds 1-4: paper": float(others.objective_paper.mean()),
                    "seeds 1-4: tuned": float(others.objective_tuned.mean()),
                    "survives on seeds": survives(paper_tune, tuned_tune, float(others.objective_paper.mean()),
                                                  float(others.objective_tuned.mean()))}
        summary.append(row)
        seed_rows += [{"controller": labels.get(c, c), **r} for r in ps.to_dict("records")]
        text = f"{labels.get(c, c)}'s tuned gains lower the objective on the held-out draws of every seed"
        if len(ps):
            better = ps.objective_tuned < ps.objective_paper
            claims.append(Claim(text, bool(better.all()), f"lower on {int(better.sum())} of {len(ps)} seeds; "
                                f"paper {', '.join(f'{v:.3g}' for v in ps.objective_paper)} against tuned "
                                f"{', '.join(f'{v:.3g}' for v in ps.objective_tuned)}",
                                counted=(int(better.sum()), len(ps))))
        else:
            claims.append(Skipped(text, "no Monte Carlo study ran with controller.gains=tuned"))
    lines += ["The objective at the paper's and at the tuned gains, on the tuning draws and held out. \"Survives\" is "
              "the held-out gain over the tuning gain: 1 keeps all of it, above 1 means the paper's gains do worse "
              "held out than on the tuning draws.", "",
              markdown(pd.DataFrame(summary)), "", *claims, ""]
    for c, st in studies.items():
        lines += [f"**{labels.get(c, c)}**: the paper's and the tuned gains (an array gain is searched as a scale of "
                  "the paper's weight).", "", markdown(gains_table(st, paper_gains.get(c, {}))), "",
                  f"![{labels.get(c, c)}: the tuning curve](tuning/{c}/curve.png)"
                  + (f" ![{labels.get(c, c)}: parameter importances](tuning/{c}/importance.png)"
                     if len(st.importance) else ""), ""]
    if seed_rows:
        lines += ["Held out, per training seed (means over the Monte Carlo's draws; success at the study's line):", "",
                  markdown(pd.DataFrame(seed_rows)), ""]
    lines += changed_verdicts(by_reading)
    return lines


def changed_verdicts(by_reading: pd.DataFrame | None) -> list[str]:
    """The paper claims whose count of seeds differs between the default reading and the tuned gains."""
    if by_reading is None or "tuned" not in getattr(by_reading, "columns", []):
        return ["No claim was tested under the tuned gains (the cases and the Monte Carlo with "
                "controller.gains=tuned did not run on every seed)."]
    changed = by_reading[(by_reading["tuned"] != "-") & (by_reading["tuned"] != by_reading["default"])]
    if changed.empty:
        return ["No paper claim holds on another number of seeds under the tuned gains than under the paper's."]
    return ["The paper claims that hold on another number of seeds under the tuned gains than under the paper's "
            "(their verdict over every reading is in the readings section):", "",
            markdown(changed[["where", "text", "default", "tuned", "verdict"]].rename(
                columns={"default": "paper's gains", "tuned": "tuned gains"}))]
