"""Stage `tables`: Tables 3-6 with the paper's values beside ours, and what the numbers say.

Reads out_dir/models/den_l{l}/metrics.json, out_dir/models/dkn_d{d}/metrics.json, out_dir/dataset/
(for the no-lifting DMDc reference row) and out_dir/control/case{n}/metrics.csv; writes
out_dir/tables/{table3_den.csv, table4_dkn.csv, table5_case1.csv, table6_case2.csv, report.md, *.png}.
"""
from __future__ import annotations

import logging
from pathlib import Path

import hydra
import pandas as pd
from omegaconf import DictConfig

from ffsr import artifacts as A
from ffsr import data as D
from ffsr import report
from ffsr.config import DKNSettings, StageSettings, TablesSettings
from ffsr.io import InputDataError, atomic_dir, require_file
from ffsr.learn.data import DKNWindows
from ffsr.learn.evaluate import dmdc_baseline
from ffsr.plots import ablation
from pipelines._app import preflight, settings, stage_main

log = logging.getLogger(__name__)


def run(cfg: DictConfig) -> dict:
    stage, s, dkn = settings(cfg, StageSettings, TablesSettings, DKNSettings)
    out = Path(stage.out_dir)
    den_m = {l: A.load_metrics(A.den_dir(out, l) / "metrics.json", f"train_den den.hidden_layers={l}",
                               report.TABLE3_METRICS) for l in s.den_layers}
    dkn_m = {d: A.load_metrics(A.dkn_dir(out, d) / "metrics.json", f"train_dkn dkn.d={d}", report.TABLE4_METRICS)
             for d in s.dkn_dims}
    splits, norm = A.load_dataset(out)
    _, x_std = norm.arrays(D.THETA + D.DTHETA)
    ref = dmdc_baseline(DKNWindows.from_frame(splits["train"], 2),
                        DKNWindows.from_frame(splits["test"], dkn.eval_steps + 1), x_std)
    t3 = report.table3(den_m, s.paper_table3)
    t4 = report.table4(dkn_m, s.paper_table4, ref)
    cases = {c: report.case_table(case_metrics(out, c), getattr(s, f"paper_table{report.CASE_TABLE[c]}"))
             for c in s.cases}
    lines = report.shape_report(t3, t4, s.flat_tolerance) + [""] + report.claims_report(cases)
    body = "\n\n## Table 3\n\n" + report.markdown(t3) + "\n\n## Table 4\n\n" + report.markdown(t4)
    for c, t in cases.items():
        body += f"\n\n## Table {report.CASE_TABLE[c]} (case {c})\n\n" + report.markdown(t)
    with atomic_dir(A.tables_dir(out)) as d:
        t3.to_csv(d / "table3_den.csv", index=False, float_format="%.6g")
        t4.to_csv(d / "table4_dkn.csv", index=False, float_format="%.6g")
        for c, t in cases.items():
            t.to_csv(d / f"table{report.CASE_TABLE[c]}_case{c}.csv", index=False, float_format="%.6g")
        (d / "report.md").write_text("\n".join(lines) + body + "\n")
        ablation(d / "table3_den.png", list(s.den_layers), list(t3.rmse_ours_m), list(t3.rmse_paper_m),
                 "hidden layers l", "one-step RMSE of $p_e$ [m]", "Table 3: DEN")
        ablation(d / "table4_dkn.png", list(s.dkn_dims), list(t4.rmse_ours), list(t4.rmse_paper),
                 "Koopman dimension d", f"{dkn.eval_steps}-step RMSE of x", "Table 4: DKN")
    print("\n".join(lines))
    return {"table3": t3.to_dict("records"), "table4": t4.to_dict("records"), "dmdc": ref,
            **{f"case{c}": t.to_dict("records") for c, t in cases.items()}}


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
