"""Tables beside the paper's values, and the sentences generated from the numbers."""
from __future__ import annotations

import pandas as pd


def table3(metrics: dict[int, dict], paper: dict[int, float]) -> pd.DataFrame:
    """Table 3 (DEN one-step RMSE [m]) from each model's metrics.json, keyed by l."""
    return pd.DataFrame([{"l": l, "rmse_ours_m": m["test_rmse_one_step"], "rmse_paper_m": paper[l],
                          "analytic_floor_m": m["analytic_rmse_one_step"], "train_rmse_m": m["train_rmse_one_step"],
                          "psi_rel_frobenius_error": m["psi_rel_frobenius_error"], "epochs": m["epochs"],
                          "wall_time_s": m["wall_time_s"]} for l, m in metrics.items()])


def table4(metrics: dict[int, dict], paper: dict[int, float], dmdc: dict) -> pd.DataFrame:
    """Table 4 (DKN multi-step RMSE of x) from each model's metrics.json keyed by d, with the no-lifting row."""
    t4 = pd.DataFrame([{"d": d, "rmse_ours": m["test_rmse_multistep"], "rmse_paper": paper[d],
                        "rmse_ours_normalized": m["test_rmse_multistep_normalized"],
                        "train_rmse": m["train_rmse_multistep"],
                        "rmse_theta_rad": m["test_rmse_multistep_theta_rad"],
                        "rmse_dtheta_rad_s": m["test_rmse_multistep_dtheta_rad_s"], "eval_steps": m["eval_steps"],
                        "epochs": m["epochs"], "wall_time_s": m["wall_time_s"]} for d, m in metrics.items()])
    t4["dmdc_rmse"] = dmdc["test_rmse_multistep"]
    t4["dmdc_rmse_normalized"] = dmdc["test_rmse_multistep_normalized"]
    return t4


def markdown(df: pd.DataFrame) -> str:
    fmt = lambda v: f"{v:.4g}" if isinstance(v, float) else str(v)  # noqa: E731
    rows = ["| " + " | ".join(df.columns) + " |", "|" + "---|" * len(df.columns)]
    rows += ["| " + " | ".join(fmt(v) for v in r) + " |" for r in df.itertuples(index=False)]
    return "\n".join(rows)


def shape_report(t3: pd.DataFrame, t4: pd.DataFrame, tol: float) -> list[str]:
    r = dict(zip(t3.l, t3.rmse_ours_m))
    lines = ["# Tables 3-4: what our ablations show", ""]
    if all(k in r for k in (1, 2, 3)):
        falls = r[1] > r[2] > r[3]
        lines.append(f"- DEN one-step RMSE falls from l=1 to l=3 (paper: yes): **{'yes' if falls else 'no'}** "
                     f"({r[1]:.3g} -> {r[2]:.3g} -> {r[3]:.3g} m).")
        if 4 in r:
            lines.append(f"- DEN rebounds at l=4 (paper: slightly, 6.65e-5 -> 6.82e-5): "
                         f"**{'yes' if r[4] > r[3] else 'no'}** ({r[3]:.3g} -> {r[4]:.3g} m).")
    floor = float(t3.analytic_floor_m.median())
    lines.append(f"- Analytic generalized-Jacobian floor on our test split: {floor:.3g} m; best DEN "
                 f"{t3.rmse_ours_m.min():.3g} m ({t3.rmse_ours_m.min() / floor:.1f}x the floor).")
    e = dict(zip(t4.d, t4.rmse_ours))
    steps = sorted(set(int(n) for n in t4.eval_steps))
    ds = sorted(e)
    if len(ds) >= 3 and 30 in e:
        falls = e[ds[0]] > e[30]
        after = [d for d in ds if d > 30]
        flat = all(abs(e[d] - e[30]) / e[30] < tol for d in after)
        lines.append(f"- DKN {steps[-1]}-step RMSE falls from d={ds[0]} to d=30 (paper: yes): **{'yes' if falls else 'no'}** "
                     f"({e[ds[0]]:.3g} -> {e[30]:.3g}).")
        lines.append(f"- DKN flattens after d=30 (within {tol:.0%}; paper: yes): **{'yes' if flat else 'no'}** "
                     f"({', '.join(f'd={d}: {e[d]:.3g}' for d in after)}).")
    if "dmdc_rmse" in t4:
        lines.append(f"- No-lifting reference (least-squares x+ = Ax + Bu, d = 12): {t4.dmdc_rmse.iloc[0]:.3g}. "
                     "A lifted model z+ = Az + Bu keeps the input gain B constant, while the arm's "
                     "configuration-dependent inertia makes it vary; see docs/learning.md.")
    lines.append(f"- Generalisation gap (split by trajectory): train-split RMSE is {t3.train_rmse_m.min():.3g} m "
                 f"(DEN) and {t4.train_rmse.min():.3g} (DKN), i.e. {t3.rmse_ours_m.min() / t3.train_rmse_m.min():.1f}x "
                 f"and {t4.rmse_ours.min() / t4.train_rmse.min():.1f}x below test; a random window split would "
                 "report numbers near the train column.")
    lines += ["", f"Units: DEN in m; DKN RMSE of x = [theta (rad), dtheta (rad/s)] over predicted steps 1..{steps[-1]},",
              "physical units (the paper gives none); the normalised column divides each component by its",
              "train-split std."]
    return lines
