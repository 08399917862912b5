"""Tables 3-6 and the Monte Carlo table, our values beside the paper's.

A controller's paper column comes with the outputs (``controllers``: name -> {label, paper_column}, kept
in each stage's provenance.json from ``ffsr.control.registry``); a controller without one has NaN in
the paper columns (printed "-"), so plug-ins sit in the same tables.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ffsr.metrics import COUNTED_OUTCOMES

TABLE3_METRICS = ("test_rmse_one_step", "analytic_rmse_one_step", "train_rmse_one_step", "psi_rel_frobenius_error",
                  "epochs")
TABLE4_METRICS = ("test_rmse_multistep", "test_rmse_multistep_normalized", "train_rmse_multistep",
                  "test_rmse_multistep_theta_rad", "test_rmse_multistep_dtheta_rad_s", "eval_steps", "epochs")
CASE_TABLE = {1: 5, 2: 6}                 # the paper's table of each case
KIND_TABLE = {"fixed": 5, "circle": 6}    # the paper's single run that each MC target kind resembles
BAD_COUNTS = tuple(f"n_{o}" for o in COUNTED_OUTCOMES)   # runs that went bad (ffsr.metrics.outcome), where counted


def table3(metrics: dict[int, dict], paper: dict[int, float]) -> pd.DataFrame:
    """Table 3 (DEN one-step RMSE [m]) from each model's metrics.json, keyed by l."""
    return pd.DataFrame([{"l": l, "rmse_ours_m": m["test_rmse_one_step"], "rmse_paper_m": paper[l],
                          "rmse_ratio": m["test_rmse_one_step"] / paper[l], "analytic_floor_m": m["analytic_rmse_one_step"], "train_rmse_m": m["train_rmse_one_step"],
                          "psi_rel_frobenius_error": m["psi_rel_frobenius_error"], "epochs": m["epochs"]}
                         for l, m in metrics.items()])


def table4(metrics: dict[int, dict], paper: dict[int, float], dmdc: dict,
           second: dict[int, dict] | None = None, second_name: str = "") -> pd.DataFrame:
    """Table 4 (DKN multi-step RMSE of x) from each model's metrics.json keyed by d, with the no-lifting row;
    ``second`` (keyed by d): the same DKNs trained with another objective, the column ``rmse_<second_name>``."""
    t4 = pd.DataFrame([{"d": d, "rmse_ours": m["test_rmse_multistep"], "rmse_paper": paper[d],
                        "rmse_ours_normalized": m["test_rmse_multistep_normalized"],
                        "train_rmse": m["train_rmse_multistep"],
                        "rmse_theta_rad": m["test_rmse_multistep_theta_rad"],
                        "rmse_dtheta_rad_s": m["test_rmse_multistep_dtheta_rad_s"], "eval_steps": m["eval_steps"],
                        "epochs": m["epochs"]} for d, m in metrics.items()])
    t4.insert(3, "rmse_ratio", t4.rmse_ours / t4.rmse_paper)
    t4["dmdc_rmse"] = dmdc["test_rmse_multistep"]
    t4["dmdc_rmse_normalized"] = dmdc["test_rmse_multistep_normalized"]
    if second:
        t4.insert(4, f"rmse_{second_name}", [second[d]["test_rmse_multistep"] for d in t4.d])
        t4[f"phi_rms_{second_name}"] = [second[d].get("phi_rms", np.nan) for d in t4.d]
        t4["phi_rms"] = [metrics[d].get("phi_rms", np.nan) for d in t4.d]
    return t4


def markdown(df: pd.DataFrame) -> str:
    def fmt(v) -> str:
        if isinstance(v, float):
            return "-" if np.isnan(v) else f"{v:.4g}"
        return str(v)
    rows = ["| " + " | ".join(df.columns) + " |", "|" + "---|" * len(df.columns)]
    rows += ["| " + " | ".join(fmt(v) for v in r) + " |" for r in df.itertuples(index=False)]
    return "\n".join(rows)


def paper_value(paper, metric: str, column: int | None) -> float:
    """The paper's value of ``metric`` in ``column`` of a PaperCaseTable, NaN for a controller it does not have."""
    return float("nan") if column is None else float(getattr(paper, metric)[column])


def case_table(metrics: pd.DataFrame, paper, controllers: dict) -> pd.DataFrame:
    """Our case metrics (metrics.csv) beside the paper's RMSE, ITSE and ISCI, with ours / paper."""
    rows = []
    for _, m in metrics.iterrows():
        row = {"method": m["method"], "failed": bool(m.get("failed", False))}
        column = controllers[m["method"]]["paper_column"]
        for k in ("rmse", "itse", "isci"):
            ref = paper_value(paper, k, column)
            row.update({f"{k}_ours": m[k], f"{k}_paper": ref, f"{k}_ratio": m[k] / ref})
        for k in ("initial_error", "final_error", "settling_time", "reach_time", "attitude_disturbance",
                  "isci_first_second", "saturation_first_second", "qp_failures"):
            row[k] = m.get(k, np.nan)
        row["outcome"] = m.get("outcome", "")   # ffsr.metrics.outcome against the settle band
        rows.append(row)
    return pd.DataFrame(rows)


def table_mc(summary: pd.DataFrame, paper: dict[str, object], controllers: dict) -> pd.DataFrame:
    """Per target kind and controller: the MC mean [CI] of RMSE, ITSE, ISCI beside the paper's single
    run of the resembling case (fixed: Table 5, circle: Table 6), with ours / paper; the success rate."""
    rows = []
    for kind, table in KIND_TABLE.items():
        part = summary[(summary.targets == kind) & summary.variant.isin(list(controllers))]
        for r in part.itertuples():
            column = controllers[r.variant]["paper_column"]
            row = {"targets": kind, "paper_table": table, "method": r.variant, "episodes": r.episodes,
                   "n_failed": r.n_failed, **{k: getattr(r, k) for k in BAD_COUNTS if hasattr(r, k)}}
            for k in ("rmse", "itse", "isci"):
                ref = paper_value(paper[kind], k, column)
                mean = getattr(r, f"{k}_mean")
                row |= {f"{k}_mc_mean": mean, f"{k}_mc_ci_low": getattr(r, f"{k}_ci_low"),
                        f"{k}_mc_ci_high": getattr(r, f"{k}_ci_high"), f"{k}_paper": ref, f"{k}_ratio": mean / ref}
            row |= {"success_rate": r.success_rate, "success_ci_low": r.success_ci_low,
                    "success_ci_high": r.success_ci_high}
            rows.append(row)
    return pd.DataFrame(rows)


def went_bad(r) -> str:
    """A table_mc row's faulted and bad runs (ffsr.metrics.outcome), e.g. "1 lost, 2 saturated"; "0" for none."""
    parts = [f"{int(getattr(r, 'n_failed'))} faulted"] if getattr(r, "n_failed", 0) else []
    parts += [f"{int(getattr(r, k))} {k[2:]}" for k in BAD_COUNTS if getattr(r, k, 0) and not pd.isna(getattr(r, k))]
    return ", ".join(parts) or "0"


def mc_markdown(t: pd.DataFrame, controllers: dict) -> str:
    """table_mc in a readable width: mean [CI] per metric, the paper's single run, the ratio."""
    def num(v, f=".3g"):
        return "-" if np.isnan(v) else f"{v:{f}}"
    rows = ["| targets (paper table) | method | RMSE [m] | paper | ratio | ITSE | paper | ISCI | paper | success | went bad |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in t.itertuples():
        ci = lambda k: f"{getattr(r, k + '_mc_mean'):.3g} [{getattr(r, k + '_mc_ci_low'):.3g}, {getattr(r, k + '_mc_ci_high'):.3g}]"  # noqa: E731
        rows.append(f"| {r.targets} ({r.paper_table}) | {controllers[r.method]['label']} | {ci('rmse')} | "
                    f"{num(r.rmse_paper)} | {num(r.rmse_ratio, '.2f')} | {ci('itse')} | {num(r.itse_paper)} | "
                    f"{ci('isci')} | {num(r.isci_paper)} | "
                    f"{r.success_rate:.0%} [{r.success_ci_low:.0%}, {r.success_ci_high:.0%}] | {went_bad(r)} |")
    return "\n".join(rows)
