"""out_dir/report.md, the whole reproduction on one page: every section generated from the numbers and
from the settings the stages ran with (their provenance.json), the choices copied from docs/choices.md."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from ffsr.report import study
from ffsr.report.robustness import sweep_markdown
from ffsr.report.closed_loop import ablation_report, mc_claims
from ffsr.report.models import horizon_table, lifting_lines, model_claims, study_lines
from ffsr.report.tables import CASE_TABLE, markdown, mc_markdown

CHOICES = Path(__file__).resolve().parents[2] / "docs" / "choices.md"


@dataclass(frozen=True)
class CaseSection:
    """One paper case: its table beside the paper, its claims' lines and notes, and its stage's provenance."""

    case: int
    table: pd.DataFrame
    claim_lines: list[str]
    provenance: dict


@dataclass(frozen=True)
class PredictionSection:
    """Every model's error against the horizon (prediction/horizon.csv) and the horizons it holds."""

    table: pd.DataFrame
    horizons: list[int]
    provenance: dict


@dataclass(frozen=True)
class MonteCarloSection:
    summary: pd.DataFrame
    table: pd.DataFrame
    provenance: dict

    @property
    def controllers(self) -> dict:
        return self.provenance["controllers"]


@dataclass(frozen=True)
class MapSection:
    """The robustness map (stage robustness): its sweep table and the stage's generated sentences; None where
    the stage has not run."""

    sweep: pd.DataFrame
    sentences: list[str]
    provenance: dict


@dataclass(frozen=True)
class CaptureSection:
    """The capture scenario (stage capture): its recovery table and generated sentences."""

    recovery: pd.DataFrame
    sentences: list[str]
    provenance: dict


@dataclass(frozen=True)
class AdaptationSection:
    """Online self-learning (stage adaptation): the paired table and the generated sentences."""

    paired: pd.DataFrame
    sentences: list[str]
    provenance: dict


def choices(path: Path = CHOICES) -> list[str]:
    """The bullet list of docs/choices.md."""
    return [line for line in path.read_text().splitlines() if line.startswith("- ")]


def _plant_text(sim: dict) -> str:
    mm, dist = sim["mismatch"], sim["disturbance"]
    heavier = (f"masses x {mm['mass_scale']:g}, inertias x {mm['inertia_scale']:g} against the nominal model"
               if (mm["mass_scale"], mm["inertia_scale"]) != (1.0, 1.0) else "the nominal robot")
    d = (f"Delta_m(t) of amplitude {dist['amplitude']:g} N m on every joint" if dist["enabled"]
         else "no disturbance")
    return f"{heavier}, {d}"


def setup_lines(cases: list[CaseSection], mc: MonteCarloSection) -> list[str]:
    """The set-up, read from the stages' own settings."""
    sim, ctrl, m = mc.provenance["sim"], mc.provenance["controller"], mc.provenance["mc"]
    d, tg = m["draws"], m["targets"]
    lines = [f"- Plant: dt = {sim['dt']} s, torque limit {sim['torque_limit']} N m, RK4 (Munthe-Kaas)."]
    for c in cases:
        p = c.provenance
        lines.append(f"- Case {c.case}: {p['case']['reference']} reference, {p['case']['duration']:g} s, "
                     f"{p['sim']['substeps']} RK4 substeps; plant: {_plant_text(p['sim'])}.")
    lines += [
        f"- Data: {sim['num_trajectories']} random-rate trajectories x {sim['steps']} steps.",
        f"- Controllers: k_p = {ctrl['kp']}, N_p = {ctrl['horizon']}, alpha = {ctrl['alpha']}, lambda = "
        f"{ctrl['lam']}, QP {ctrl['qp_solver']}; Jacobian model {ctrl['jacobian']}, lifted model {ctrl['model']}.",
        f"- Monte Carlo: {m['episodes']} episodes of {m['duration']} s, RK4 with {sim['substeps']} substeps; "
        f"each body's mass and inertia x U(1 -+ {d['mass_spread']}); Delta_m amplitude ~ U{tuple(d['disturbance_amplitude'])} "
        f"N m, time shift ~ U{tuple(round(x, 3) for x in d['disturbance_phase'])} s; start sim.theta0 + U(-+"
        f"{d['theta0_spread'][0]}) rad; {tg['fixed_fraction']:.0%} fixed points, the rest circles of radius "
        f"U{tuple(tg['radius'])} m at {tg['omega']:.4g} rad/s; targets with sigma_min(J_g) >= {tg['sigma_min']} "
        f"m/rad, starting {tuple(tg['distance'])} m away; success: mean error over the last "
        f"{m['success_window']} s <= {m['success_tolerance']} m; paired tests against {m['reference']}."]
    return lines


def full_report(t3: pd.DataFrame, t4: pd.DataFrame, learning_lines: list[str], prediction: PredictionSection,
                cases: list[CaseSection], mc: MonteCarloSection, split: pd.DataFrame | None,
                dkn_study: pd.DataFrame | None, timings_dir: Path, robustness: MapSection | None = None,
                capture: CaptureSection | None = None, adaptation: AdaptationSection | None = None) -> str:
    """The page; figures linked relative to out_dir."""
    m = mc.provenance["mc"]
    r = ["# ffsr: reproduction of the learning-based TFO-MPC paper", "",
         "Generated by `python -m pipelines.tables` from the outputs of this workspace. The choices behind every",
         "number are in docs/ (simulator.md, learning.md, control.md, monte_carlo.md).", "",
         "## Set-up", ""]
    r += setup_lines(cases, mc)
    r += ["", "## Choices the paper left open", ""] + choices()
    r += ["", "## Tables 3-4: the learned models", "", markdown(t3), "", markdown(t4), "",
          "![Table 3](tables/table3_den.png) ![Table 4](tables/table4_dkn.png)", ""]
    r += learning_lines
    p = prediction.table
    r += ["", "## Every model against the horizon (Table 4 extended)", "",
          f"Open-loop prediction from every start of the {prediction.provenance['split']} trajectories (never re-lifted), "
          "eq. 29 over steps 1..h in physical units; the normalised column divides each component by its train-split "
          "std (prediction/horizon.csv, tables/table4_models.csv).", "",
          markdown(horizon_table(p, prediction.horizons)), "", "![horizon](prediction/horizon.png)", ""]
    r += [c.line() for c in model_claims(p)] + [""] + lifting_lines(p, prediction.horizons)
    r += ["", "## The DKN study: objective, start, schedule, capacity (docs/dkn_study.csv)", ""] + study_lines(dkn_study)
    for c in cases:
        r += ["", f"## Table {CASE_TABLE[c.case]}: case {c.case}", "", markdown(c.table), "",
              f"![case {c.case} error](control/case{c.case}/error.png) "
              f"![case {c.case} path](control/case{c.case}/trajectory_3d.png)"]
    r += ["", "## The paper's closed-loop claims against Tables 5-6", ""]
    for c in cases:
        r += [f"## Case {c.case} (Table {CASE_TABLE[c.case]})", ""] + c.claim_lines + [""]
    r += ["## Monte Carlo study", "", mc_markdown(mc.table, mc.controllers), "",
          "Full intervals: tables/table_mc.csv and monte_carlo/summary.csv. ITSE grows with the run length: the MC "
          "episodes are shorter than case 2's 40 s.", ""]
    r += mc_claims(mc.summary, float(m["confidence"]), mc.controllers, m["reference"])
    r += ["", "![distributions](monte_carlo/distributions.png)", "", "![success](monte_carlo/success_vs_draw.png)", "",
          "## Closed-loop model ablation", ""]
    t_abl, abl_lines = ablation(mc, p)
    r += ([markdown(t_abl), ""] if not t_abl.empty else []) + abl_lines
    if not t_abl.empty:
        r += ["", "![ablation](monte_carlo/ablation.png)"]
    r += ["", "## The robustness map: where each controller stops succeeding", ""] + map_lines(robustness)
    r += ["", "## Satellite capture: a payload grasped mid-task", ""] + capture_section_lines(capture)
    r += ["", "## Online self-learning: what adapting the models buys (the paper's future work)", ""]
    r += adaptation_lines(adaptation)
    r += ["", "## The split study (Tables 3-4 under other splits and more data)", ""] + study.split_report(split)
    r += ["", "## Stage wall times", ""] + study.timings_report(timings_dir)
    return "\n".join(r) + "\n"


def ablation(mc: MonteCarloSection, prediction: pd.DataFrame | None = None) -> tuple[pd.DataFrame, list[str]]:
    p = mc.provenance
    return ablation_report(mc.summary, mc.controllers, p["models"], p["controller"]["model"], p["mc"]["reference"],
                           prediction)


def map_lines(m: MapSection | None) -> list[str]:
    if m is None:
        return ["Not run: `python -m pipelines.robustness` writes it (docs/robustness.md)."]
    p = m.provenance["robustness"]
    labels = {k: v["label"] for k, v in m.provenance["controllers"].items()}
    nominal = ", ".join(f"{k} {v}" for k, v in p["nominal"].items())
    r = [f"One-axis sweeps around the nominal cell ({nominal}), {p['episodes']} episodes of {p['duration']:g} s per "
         "cell, every controller on the same draws (common random numbers); success: mean EE error over the last "
         f"{p['success_window']:g} s below {p['success_tolerance'] * 100:g} cm. Each cell: success rate [Wilson "
         f"{p['confidence']:.0%} interval], mean RMSE (robustness/cells.csv holds RMSE and ISCI with bootstrap "
         "intervals and the failures' reasons).", ""]
    for axis in dict.fromkeys(m.sweep.axis):
        r += [f"**{axis}**", "", markdown(sweep_markdown(m.sweep, axis, labels)), ""]
    r += ["![success against each axis](robustness/sweep.png)", ""]
    if p["heatmap"]["episodes"]:
        r += [f"![success over {' x '.join(p['heatmap']['axes'])}](robustness/heatmap.png)", ""]
    return r + m.sentences + ["", "![the DEN's Psi error against the target placement](robustness/psi_error.png)"]


def capture_section_lines(c: CaptureSection | None) -> list[str]:
    if c is None:
        return ["Not run: `python -m pipelines.capture` writes it (docs/robustness.md)."]
    labels = {k: v["label"] for k, v in c.provenance["controllers"].items()}
    t = c.recovery.rename(columns=labels)
    t = t.map(lambda v: v if isinstance(v, str) else ("never" if pd.isna(v) else f"{v:.3g}"))
    return ["Median recovery time to the band [s] per payload mass (rows, kg) and controller; "
            "\"never\": most episodes never recovered (capture/summary.csv has every interval).", "",
            markdown(t), ""] + c.sentences + ["", "![recovery](capture/recovery.png) ![error](capture/error.png)"]


def adaptation_lines(a: AdaptationSection | None) -> list[str]:
    if a is None:
        return ["Not run: `python -m pipelines.adaptation` writes it (docs/adaptation.md)."]
    p = a.provenance["adaptation"]
    return [f"Recursive least squares on the lifted model's [A B] and on a correction of the DEN's Psi "
            f"(controller.adapt={p['adaptive']}), against the fixed models, on the same draws: "
            f"{p['capture_episodes']} capture episodes per payload mass and {p['map_episodes']} per map cell "
            "(adaptation/paired.csv holds every metric with its interval).", ""] + a.sentences + [
            "", "![fixed against adaptive](adaptation/adaptation.png)"]
