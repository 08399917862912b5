"""Stage `tables`: Tables 3-6 and the Monte Carlo table with the paper's values beside ours, the report, and every
claim's verdict as data.

Reads out_dir/models/den_l{l}/metrics.json, out_dir/models/dkn_d{d}/metrics.json and
out_dir/models/dkn_d{d}_<tables.dkn_second>/metrics.json (Table 4's second column), out_dir/prediction/{horizon.csv,
dmdc.json, provenance.json}, out_dir/control/case{n}/{metrics.csv, provenance.json}, out_dir/monte_carlo/{summary.csv,
provenance.json}, and, where those stages ran (the report says "not run" otherwise), out_dir/robustness/,
out_dir/capture/ and out_dir/adaptation/; docs/split_study.csv, docs/dkn_study.csv, docs/choices.md and, not as a
dependency, out_dir/timings/. Writes out_dir/tables/{table3_den.csv, table4_dkn.csv, table4_models.csv,
table5_case1.csv, table6_case2.csv, table_mc.csv, table_mc_ablation.csv, report.md, *.png}, out_dir/report.md and
out_dir/claims.json (every claim: its text, whether it holds, its numbers; `dvc metrics show`). Every sentence is ffsr/report's; this stage only reads and writes.
"""
from __future__ import annotations

import json
import logging
from pathlib import Path

from omegaconf import DictConfig

from ffsr import artifacts as A
from ffsr.config import StageSettings, TablesSettings
from ffsr.io import atomic_dir, atomic_write_text
from ffsr.plots import ablation
from ffsr.report import adaptation, capture, document, learning, robustness
from ffsr.report import tables as T
from ffsr.report.claims import claims_json
from ffsr.report.inputs import read_csv, read_json
from pipelines._app import entry, launch, settings

log = logging.getLogger(__name__)
DOCS = Path(__file__).resolve().parent.parent / "docs"


def tracked_csv(path: Path, producer: str):
    """A study collected into docs/ (tracked in git; `python -m pipelines.<producer>` writes it), if collected."""
    return read_csv(path, producer) if path.is_file() else None


def run(cfg: DictConfig) -> dict:
    stage, s = settings(cfg, StageSettings, TablesSettings)
    out = Path(stage.out_dir)
    den_m = {l: A.load_metrics(A.den_dir(out, l) / "metrics.json", f"train_den den.hidden_layers={l}",
                               T.TABLE3_METRICS) for l in s.den_layers}
    dkn_m = {d: A.load_metrics(A.dkn_dir(out, d) / "metrics.json", f"train_dkn dkn.d={d}", T.TABLE4_METRICS)
             for d in s.dkn_dims}
    second = {} if not s.dkn_second else {
        d: A.load_metrics(A.model_dir(out, f"dkn_d{d}_{s.dkn_second}") / "metrics.json",
                          f"train_dkn dkn={s.dkn_second} dkn.d={d}", T.TABLE4_METRICS) for d in s.dkn_dims}
    pred_dir = A.prediction_dir(out)
    horizon, pred = read_csv(pred_dir / "horizon.csv", "prediction"), read_json(pred_dir / "provenance.json", "prediction")
    t3 = T.table3(den_m, s.paper_table3)
    t4 = T.table4(dkn_m, s.paper_table4, read_json(pred_dir / "dmdc.json", "prediction"), second, s.dkn_second)
    learned = learning.sections(t3, t4, s.flat_tolerance, horizon, list(pred["horizons"]), pred["split"],
                                tracked_csv(DOCS / "dkn_study.csv", "dkn_study"))
    case_tables, cases, case_prov = {}, [], []
    for c in s.cases:
        d = A.control_dir(out, c)
        prov = read_json(d / "provenance.json", f"control_case{c}")
        case_tables[c] = T.case_table(read_csv(d / "metrics.csv", f"control_case{c}"),
                                      getattr(s, f"paper_table{T.CASE_TABLE[c]}"), prov["controllers"])
        cases.append(document.case_section(c, case_tables[c], prov["controllers"]))
        case_prov.append((c, prov))
    mc_dir = A.monte_carlo_dir(out)
    summary, mc_prov = read_csv(mc_dir / "summary.csv", "monte_carlo"), read_json(mc_dir / "provenance.json", "monte_carlo")
    t_mc = T.table_mc(summary, {"fixed": s.paper_table5, "circle": s.paper_table6}, mc_prov["controllers"])
    mc_sections, t_abl = document.monte_carlo_sections(summary, t_mc, mc_prov, horizon, s.significance)
    sections = [document.setup_section(case_prov, mc_prov), document.choices_section(), *learned, *cases,
                *mc_sections, robustness.section(A.robustness_dir(out), s.significance),
                capture.section(A.capture_dir(out)), adaptation.section(A.adaptation_dir(out), s.significance),
                *document.studies_sections(tracked_csv(DOCS / "split_study.csv", "split_study"), out / "timings")]
    claims = claims_json(sections)
    with atomic_dir(A.tables_dir(out)) as d:
        t3.to_csv(d / "table3_den.csv", index=False, float_format="%.6g")
        t4.to_csv(d / "table4_dkn.csv", index=False, float_format="%.6g")
        for c, table in case_tables.items():
            table.to_csv(d / f"table{T.CASE_TABLE[c]}_case{c}.csv", index=False, float_format="%.6g")
        t_mc.to_csv(d / "table_mc.csv", index=False, float_format="%.6g")
        learning.horizon_table(horizon, list(pred["horizons"])).to_csv(d / "table4_models.csv", index=False,
                                                                        float_format="%.6g")
        t_abl.to_csv(d / "table_mc_ablation.csv", index=False, float_format="%.6g")
        (d / "report.md").write_text(document.tables_report(learned[0], cases))
        atomic_write_text(A.claims_path(out), json.dumps(claims, indent=2, sort_keys=False) + "\n")
        atomic_write_text(A.report_path(out), document.full_report(sections))   # last: a failure leaves both as they were
        ablation(d / "table3_den.png", list(s.den_layers), list(t3.rmse_ours_m), list(t3.rmse_paper_m),
                 "hidden layers l", "one-step RMSE of $p_e$ [m]", "Table 3: DEN")
        ablation(d / "table4_dkn.png", list(s.dkn_dims), list(t4.rmse_ours), list(t4.rmse_paper),
                 "Koopman dimension d", f"{int(t4.eval_steps.iloc[0])}-step RMSE of x", "Table 4: DKN")
    held = sum(bool(c["holds"]) for c in claims.values() if c["holds"] is not None)
    print(f"{len(claims)} claims, {held} hold: {A.claims_path(out)}, {A.report_path(out)}")
    return {"table3": t3.to_dict("records"), "table4": t4.to_dict("records"), "claims": claims,
            **{f"case{c}": t.to_dict("records") for c, t in case_tables.items()}}


main = entry(run, "tables")


if __name__ == "__main__":
    launch(main, "tables")
