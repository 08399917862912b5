"""Stage `tables`: Tables 3-6 and the Monte Carlo table with the paper's values beside ours, and the report.

Reads out_dir/models/den_l{l}/metrics.json, out_dir/models/dkn_d{d}/metrics.json, out_dir/dataset/
(for the no-lifting DMDc reference row), out_dir/control/case{n}/metrics.csv,
out_dir/monte_carlo/{summary.csv, provenance.json}, docs/split_study.csv (the split study) and, not as a
dependency, out_dir/timings/ (stage wall times); writes out_dir/tables/{table3_den.csv, table4_dkn.csv,
table5_case1.csv, table6_case2.csv, table_mc.csv, table_mc_ablation.csv, report.md, *.png} and
out_dir/report.md (the whole reproduction, figures embedded).
"""
from __future__ import annotations

import json
import logging
from pathlib import Path

import hydra
import pandas as pd
from omegaconf import DictConfig

from ffsr import artifacts as A
from ffsr import data as D
from ffsr import report
from ffsr import report_study as study
from ffsr.config import DKNSettings, StageSettings, TablesSettings
from ffsr.io import InputDataError, atomic_dir, atomic_write_text, require_file
from ffsr.learn.data import DKNWindows
from ffsr.learn.evaluate import dmdc_baseline
from ffsr.plots import ablation
from pipelines._app import preflight, settings, stage_main

log = logging.getLogger(__name__)
SPLIT_STUDY = Path(__file__).resolve().parent.parent / "docs" / "split_study.csv"


def run(cfg: DictConfig) -> dict:
    stage, s, dkn = settings(cfg, StageSettings, TablesSettings, DKNSettings)
    out = Path(stage.out_dir)
    den_m = {l: A.load_metrics(A.den_dir(out, l) / "metrics.json", f"train_den den.hidden_layers={l}",
                               report.TABLE3_METRICS) for l in s.den_layers}
    dkn_m = {d: A.load_metrics(A.dkn_dir(out, d) / "metrics.json", f"train_dkn dkn.d={d}", report.TABLE4_METRICS)
             for d in s.dkn_dims}
    splits, norm = A.load_dataset(out)
    _, x_std = norm.arrays(D.THETA + D.DTHETA)
    ref = dmdc_baseline(splits["train"],
                        DKNWindows.from_frame(splits["test"], dkn.eval_steps + 1), x_std)
    t3 = report.table3(den_m, s.paper_table3)
    t4 = report.table4(dkn_m, s.paper_table4, ref)
    cases = {c: report.case_table(case_metrics(out, c), getattr(s, f"paper_table{report.CASE_TABLE[c]}"))
             for c in s.cases}
    shape, claims = report.shape_report(t3, t4, s.flat_tolerance), report.claims_report(cases)
    lines = shape + [""] + claims
    body = "\n\n## Table 3\n\n" + report.markdown(t3) + "\n\n## Table 4\n\n" + report.markdown(t4)
    for c, t in cases.items():
        body += f"\n\n## Table {report.CASE_TABLE[c]} (case {c})\n\n" + report.markdown(t)
    mc_summary, provenance = monte_carlo_inputs(out)
    t_mc = study.table_mc(mc_summary, {"fixed": s.paper_table5, "circle": s.paper_table6})
    t_abl, abl_lines = study.ablation_report(mc_summary, int(provenance["controller"]["dkn_d"]))
    split = split_study()
    full = full_report(t3, t4, cases, shape[2:], claims[2:], t_mc, mc_summary, provenance, abl_lines, t_abl, split, out)
    with atomic_dir(A.tables_dir(out)) as d:
        t3.to_csv(d / "table3_den.csv", index=False, float_format="%.6g")
        t4.to_csv(d / "table4_dkn.csv", index=False, float_format="%.6g")
        for c, t in cases.items():
            t.to_csv(d / f"table{report.CASE_TABLE[c]}_case{c}.csv", index=False, float_format="%.6g")
        (d / "report.md").write_text("\n".join(lines) + body + "\n")
        t_mc.to_csv(d / "table_mc.csv", index=False, float_format="%.6g")
        t_abl.to_csv(d / "table_mc_ablation.csv", index=False, float_format="%.6g")
        atomic_write_text(A.report_path(out), full)   # last: a failure above leaves both as they were
        ablation(d / "table3_den.png", list(s.den_layers), list(t3.rmse_ours_m), list(t3.rmse_paper_m),
                 "hidden layers l", "one-step RMSE of $p_e$ [m]", "Table 3: DEN")
        ablation(d / "table4_dkn.png", list(s.dkn_dims), list(t4.rmse_ours), list(t4.rmse_paper),
                 "Koopman dimension d", f"{dkn.eval_steps}-step RMSE of x", "Table 4: DKN")
    print("\n".join(lines))
    return {"table3": t3.to_dict("records"), "table4": t4.to_dict("records"), "dmdc": ref,
            **{f"case{c}": t.to_dict("records") for c, t in cases.items()}}


def monte_carlo_inputs(out: Path) -> tuple[pd.DataFrame, dict]:
    d = A.monte_carlo_dir(out)
    summary = require_file(d / "summary.csv", "monte_carlo")
    prov = require_file(d / "provenance.json", "monte_carlo")
    try:
        return pd.read_csv(summary), json.loads(prov.read_text())
    except Exception as e:
        raise InputDataError(f"{d}: {e}") from None


def split_study() -> pd.DataFrame | None:
    """docs/split_study.csv (tracked in git; `python -m pipelines.split_study` writes it), if collected."""
    if not SPLIT_STUDY.is_file():
        return None
    try:
        return pd.read_csv(SPLIT_STUDY)
    except Exception as e:
        raise InputDataError(f"{SPLIT_STUDY}: {e}") from None


def full_report(t3, t4, cases, shape_lines, claim_lines, t_mc, mc_summary, prov, abl_lines, t_abl, split, out: Path) -> str:
    """out_dir/report.md: every section generated from the numbers; figures linked relative to out_dir."""
    mc, sim, ctrl = prov["mc"], prov["sim"], prov["controller"]
    r = ["# ffsr: reproduction of the learning-based TFO-MPC paper", "",
         "Generated by `python -m pipelines.tables` from the outputs of this workspace. The choices behind every",
         "number are in docs/ (simulator.md, learning.md, control.md, monte_carlo.md).", "",
         "## Set-up", ""]
    r += report_setup(sim, ctrl, mc)
    r += ["", "## Choices the paper left open", ""] + [f"- {c}" for c in report.CHOICES]
    r += ["", "## Tables 3-4: the learned models", "", report.markdown(t3), "", report.markdown(t4), "",
          "![Table 3](tables/table3_den.png) ![Table 4](tables/table4_dkn.png)", ""]
    r += shape_lines
    for c, t in cases.items():
        r += ["", f"## Table {report.CASE_TABLE[c]}: case {c}", "", report.markdown(t), "",
              f"![case {c} error](control/case{c}/error.png) ![case {c} path](control/case{c}/trajectory_3d.png)"]
    r += ["", "## The paper's closed-loop claims against Tables 5-6", ""] + claim_lines
    r += ["## Monte Carlo study", "", mc_markdown(t_mc), "",
          "Full intervals: tables/table_mc.csv and monte_carlo/summary.csv. ITSE grows with the run length: the MC "
          "episodes are shorter than case 2's 40 s.", ""]
    r += study.mc_claims(mc_summary, float(mc["confidence"]) if "confidence" in mc else 0.95)
    r += ["", "![distributions](monte_carlo/distributions.png)", "", "![success](monte_carlo/success_vs_draw.png)", "",
          "## Closed-loop model ablation", ""]
    r += ([report.markdown(t_abl), ""] if not t_abl.empty else []) + abl_lines
    if not t_abl.empty:
        r += ["", "![ablation](monte_carlo/ablation.png)"]
    r += ["", "## The split study (Tables 3-4 under other splits and more data)", ""] + study.split_report(split)
    r += ["", "## Stage wall times", ""] + study.timings_report(out / "timings")
    return "\n".join(r) + "\n"


def mc_markdown(t: pd.DataFrame) -> str:
    """table_mc in a readable width: mean [CI] per metric, the paper's single run, the ratio."""
    rows = ["| targets (paper table) | method | RMSE [m] | paper | ratio | ITSE | paper | ISCI | paper | success |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for r in t.itertuples():
        ci = lambda k: f"{getattr(r, k + '_mc_mean'):.3g} [{getattr(r, k + '_mc_ci_low'):.3g}, {getattr(r, k + '_mc_ci_high'):.3g}]"  # noqa: E731
        rows.append(f"| {r.targets} ({r.paper_table}) | {report.NAMES[r.method]} | {ci('rmse')} | {r.rmse_paper:.3g} | "
                    f"{r.rmse_ratio:.2f} | {ci('itse')} | {r.itse_paper:.3g} | {ci('isci')} | {r.isci_paper:.3g} | "
                    f"{r.success_rate:.0%} [{r.success_ci_low:.0%}, {r.success_ci_high:.0%}] |")
    return "\n".join(rows)


def report_setup(sim: dict, ctrl: dict, mc: dict) -> list[str]:
    d = mc["draws"]
    tg = mc["targets"]
    return [f"- Plant: dt = {sim['dt']} s, torque limit {sim['torque_limit']} N m, RK4 (Munthe-Kaas); the case "
            "stages use a 1.2x heavier plant with Delta_m(t) (amplitude 0.01 N m).",
            f"- Data: {sim['num_trajectories']} random-rate trajectories x {sim['steps']} steps.",
            f"- Controllers: k_p = {ctrl['kp']}, N_p = {ctrl['horizon']}, alpha = {ctrl['alpha']}, lambda = "
            f"{ctrl['lam']}, QP {ctrl['qp_solver']}, DEN l = {ctrl['den_layers']}, DKN d = {ctrl['dkn_d']}.",
            f"- Monte Carlo: {mc['episodes']} episodes of {mc['duration']} s, RK4 with {sim['substeps']} substeps; "
            f"each body's mass and inertia x U(1 -+ {d['mass_spread']}); Delta_m amplitude ~ U{tuple(d['disturbance_amplitude'])} "
            f"N m, time shift ~ U{tuple(round(x, 3) for x in d['disturbance_phase'])} s; start sim.theta0 + U(-+"
            f"{d['theta0_spread'][0]}) rad; {tg['fixed_fraction']:.0%} fixed points, the rest circles of radius "
            f"U{tuple(tg['radius'])} m at {tg['omega']:.4g} rad/s; targets with sigma_min(J_g) >= {tg['sigma_min']} "
            f"m/rad, starting {tuple(tg['distance'])} m away; success: mean error over the last "
            f"{mc['success_window']} s <= {mc['success_tolerance']} m."]


def case_metrics(out: Path, case: int) -> pd.DataFrame:
    path = require_file(A.control_dir(out, case) / "metrics.csv", f"control_case{case}")
    try:
        return pd.read_csv(path)
    except Exception as e:
        raise InputDataError(f"{path}: {e}") from None


@hydra.main(version_base=None, config_path="../conf", config_name="tables")
def main(cfg: DictConfig) -> None:
    stage_main(run, cfg)


if __name__ == "__main__":
    preflight("tables")
    main()
