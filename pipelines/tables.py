"""Stage `tables`: Tables 3-6 and the Monte Carlo table with the paper's values beside ours, and the report.

Reads out_dir/models/den_l{l}/metrics.json, out_dir/models/dkn_d{d}/metrics.json, out_dir/dataset/
(for the no-lifting DMDc reference row), out_dir/models/dkn_d{d}_<tables.dkn_second>/metrics.json (Table 4's
second column), out_dir/prediction/{horizon.csv, provenance.json} (every model against the horizon),
out_dir/control/case{n}/{metrics.csv, provenance.json},
out_dir/monte_carlo/{summary.csv, provenance.json}, out_dir/robustness/{sweep.csv, sentences.md,
provenance.json} and out_dir/capture/{recovery.csv, sentences.md, provenance.json}, out_dir/adaptation/{paired.csv, sentences.md, provenance.json} (where those stages ran; the
report says "not run" otherwise), docs/split_study.csv and docs/dkn_study.csv (the
studies), docs/choices.md
and, not as a dependency, out_dir/timings/ (stage wall times); the labels and paper columns of the
controllers come with the provenance files, so plug-ins need no registration here; writes out_dir/tables/{table3_den.csv, table4_dkn.csv,
table4_models.csv, table5_case1.csv, table6_case2.csv, table_mc.csv, table_mc_ablation.csv, report.md, *.png} and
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
from ffsr.config import DKNSettings, StageSettings, TablesSettings
from ffsr.io import InputDataError, atomic_dir, atomic_write_text, require_file
from ffsr.learn.data import DKNWindows
from ffsr.learn.evaluate import dmdc_baseline
from ffsr.plots import ablation
from ffsr.report import tables as T
from ffsr.report.closed_loop import case_claims
from ffsr.report.document import (CaseSection, MonteCarloSection, PredictionSection, StudySection,
                                  ablation as ablation_section, full_report)
from ffsr.report.learning import learning_claims
from pipelines._app import preflight, settings, stage_main

log = logging.getLogger(__name__)
SPLIT_STUDY = Path(__file__).resolve().parent.parent / "docs" / "split_study.csv"
DKN_STUDY = Path(__file__).resolve().parent.parent / "docs" / "dkn_study.csv"


def run(cfg: DictConfig) -> dict:
    stage, s, dkn = settings(cfg, StageSettings, TablesSettings, DKNSettings)
    out = Path(stage.out_dir)
    den_m = {l: A.load_metrics(A.den_dir(out, l) / "metrics.json", f"train_den den.hidden_layers={l}",
                               T.TABLE3_METRICS) for l in s.den_layers}
    dkn_m = {d: A.load_metrics(A.dkn_dir(out, d) / "metrics.json", f"train_dkn dkn.d={d}", T.TABLE4_METRICS)
             for d in s.dkn_dims}
    second = {} if not s.dkn_second else {
        d: A.load_metrics(A.model_dir(out, f"dkn_d{d}_{s.dkn_second}") / "metrics.json",
                          f"train_dkn dkn={s.dkn_second} dkn.d={d}", T.TABLE4_METRICS) for d in s.dkn_dims}
    splits, norm = A.load_dataset(out)
    _, x_std = norm.arrays(D.THETA + D.DTHETA)
    ref = dmdc_baseline(splits["train"], DKNWindows.from_frame(splits["test"], dkn.eval_steps + 1), x_std)
    t3 = T.table3(den_m, s.paper_table3)
    t4 = T.table4(dkn_m, s.paper_table4, ref, second, s.dkn_second)
    prediction = prediction_section(out)
    cases = [case_section(out, c, getattr(s, f"paper_table{T.CASE_TABLE[c]}")) for c in s.cases]
    mc = monte_carlo_section(out, {"fixed": s.paper_table5, "circle": s.paper_table6})
    t_abl, _ = ablation_section(mc, prediction.table)
    learning = learning_claims(t3, t4, s.flat_tolerance)
    lines = ["# Tables 3-4: what our ablations show", "", *learning, "",
             "# Tables 5-6: the paper's closed-loop claims against our numbers", ""]
    for c in cases:
        lines += [f"## Case {c.case} (Table {T.CASE_TABLE[c.case]})", "", *c.claim_lines, ""]
    body = "\n\n## Table 3\n\n" + T.markdown(t3) + "\n\n## Table 4\n\n" + T.markdown(t4)
    for c in cases:
        body += f"\n\n## Table {T.CASE_TABLE[c.case]} (case {c.case})\n\n" + T.markdown(c.table)
    full = full_report(t3, t4, learning, prediction, cases, mc, tracked_csv(SPLIT_STUDY, "split_study"),
                       tracked_csv(DKN_STUDY, "dkn_study"), out / "timings", study_section(A.robustness_dir(out), "robustness", "sweep.csv"),
                       study_section(A.capture_dir(out), "capture", "recovery.csv"),
                       study_section(A.adaptation_dir(out), "adaptation", "paired.csv"))
    with atomic_dir(A.tables_dir(out)) as d:
        t3.to_csv(d / "table3_den.csv", index=False, float_format="%.6g")
        t4.to_csv(d / "table4_dkn.csv", index=False, float_format="%.6g")
        for c in cases:
            c.table.to_csv(d / f"table{T.CASE_TABLE[c.case]}_case{c.case}.csv", index=False, float_format="%.6g")
        (d / "report.md").write_text("\n".join(lines) + body + "\n")
        mc.table.to_csv(d / "table_mc.csv", index=False, float_format="%.6g")
        prediction.table.to_csv(d / "table4_models.csv", index=False, float_format="%.6g")
        t_abl.to_csv(d / "table_mc_ablation.csv", index=False, float_format="%.6g")
        atomic_write_text(A.report_path(out), full)   # last: a failure above leaves both as they were
        ablation(d / "table3_den.png", list(s.den_layers), list(t3.rmse_ours_m), list(t3.rmse_paper_m),
                 "hidden layers l", "one-step RMSE of $p_e$ [m]", "Table 3: DEN")
        ablation(d / "table4_dkn.png", list(s.dkn_dims), list(t4.rmse_ours), list(t4.rmse_paper),
                 "Koopman dimension d", f"{dkn.eval_steps}-step RMSE of x", "Table 4: DKN")
    print("\n".join(lines))
    return {"table3": t3.to_dict("records"), "table4": t4.to_dict("records"), "dmdc": ref,
            **{f"case{c.case}": c.table.to_dict("records") for c in cases}}


def _read(path: Path, producer: str, reader):
    require_file(path, producer)
    try:
        return reader(path)
    except Exception as e:
        raise InputDataError(f"{path}: {e}") from None


def _json(path: Path) -> dict:
    return json.loads(path.read_text())


def case_section(out: Path, case: int, paper) -> CaseSection:
    d = A.control_dir(out, case)
    metrics = _read(d / "metrics.csv", f"control_case{case}", pd.read_csv)
    prov = _read(d / "provenance.json", f"control_case{case}", _json)
    table = T.case_table(metrics, paper, prov["controllers"])
    claims, notes = case_claims(case, table, prov["controllers"])
    return CaseSection(case, table, [c.line() for c in claims] + notes, prov)


def monte_carlo_section(out: Path, paper: dict) -> MonteCarloSection:
    d = A.monte_carlo_dir(out)
    summary = _read(d / "summary.csv", "monte_carlo", pd.read_csv)
    prov = _read(d / "provenance.json", "monte_carlo", _json)
    return MonteCarloSection(summary, T.table_mc(summary, paper, prov["controllers"]), prov)


def _sentences(path: Path) -> list[str]:
    return path.read_text().rstrip("\n").splitlines()


def study_section(d: Path, stage: str, table: str) -> StudySection | None:
    """A study stage's table, sentences and provenance from its folder ``d``, if the stage has run (the report
    says so where not)."""
    if not (d / "provenance.json").is_file():
        return None
    return StudySection(_read(d / table, stage, pd.read_csv), _read(d / "sentences.md", stage, _sentences),
                        _read(d / "provenance.json", stage, _json))


def tracked_csv(path: Path, producer: str) -> pd.DataFrame | None:
    """A study collected into docs/ (tracked in git; `python -m pipelines.<producer>` writes it), if collected."""
    if not path.is_file():
        return None
    return _read(path, producer, pd.read_csv)


def prediction_section(out: Path) -> PredictionSection:
    d = A.prediction_dir(out)
    horizon = _read(d / "horizon.csv", "prediction", pd.read_csv)
    prov = _read(d / "provenance.json", "prediction", _json)
    return PredictionSection(horizon, list(prov["horizons"]), prov)


@hydra.main(version_base=None, config_path="../conf", config_name="tables")
def main(cfg: DictConfig) -> None:
    stage_main(run, cfg)


if __name__ == "__main__":
    preflight("tables")
    main()
