"""Tables beside the paper's values, and the sentences generated from the numbers."""
from __future__ import annotations

import numpy as np
import pandas as pd


TABLE3_METRICS = ("test_rmse_one_step", "analytic_rmse_one_step", "train_rmse_one_step", "psi_rel_frobenius_error",
                  "epochs")
TABLE4_METRICS = ("test_rmse_multistep", "test_rmse_multistep_normalized", "train_rmse_multistep",
                  "test_rmse_multistep_theta_rad", "test_rmse_multistep_dtheta_rad_s", "eval_steps", "epochs")


def table3(metrics: dict[int, dict], paper: dict[int, float]) -> pd.DataFrame:
    """Table 3 (DEN one-step RMSE [m]) from each model's metrics.json, keyed by l."""
    return pd.DataFrame([{"l": l, "rmse_ours_m": m["test_rmse_one_step"], "rmse_paper_m": paper[l],
                          "rmse_ratio": m["test_rmse_one_step"] / paper[l], "analytic_floor_m": m["analytic_rmse_one_step"], "train_rmse_m": m["train_rmse_one_step"],
                          "psi_rel_frobenius_error": m["psi_rel_frobenius_error"], "epochs": m["epochs"]}
                         for l, m in metrics.items()])


def table4(metrics: dict[int, dict], paper: dict[int, float], dmdc: dict) -> pd.DataFrame:
    """Table 4 (DKN multi-step RMSE of x) from each model's metrics.json keyed by d, with the no-lifting row."""
    t4 = pd.DataFrame([{"d": d, "rmse_ours": m["test_rmse_multistep"], "rmse_paper": paper[d],
                        "rmse_ours_normalized": m["test_rmse_multistep_normalized"],
                        "train_rmse": m["train_rmse_multistep"],
                        "rmse_theta_rad": m["test_rmse_multistep_theta_rad"],
                        "rmse_dtheta_rad_s": m["test_rmse_multistep_dtheta_rad_s"], "eval_steps": m["eval_steps"],
                        "epochs": m["epochs"]} for d, m in metrics.items()])
    t4.insert(3, "rmse_ratio", t4.rmse_ours / t4.rmse_paper)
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


# -- the choices the paper left open (each documented and tested; docs/ says why) -----------------

CHOICES = (
    "Robot: Table 2 read as standard DH with link CMs in DH frame i; the base CM at the world origin at t = 0, "
    "zero total momentum (docs/robot.md, docs/simulator.md).",
    "Plant: RK4 (Munthe-Kaas on SO(3)) with 10 substeps of the 10 ms zero-order hold; the 20 % uncertainty read as "
    "a true robot 20 % heavier than the controllers' nominal model; Delta_m(t) on every joint (docs/simulator.md).",
    "Data: random joint-rate references tracked by a velocity loop on the nominal model, in a box around the start "
    "configuration; split by whole trajectories (docs/learning.md).",
    "DKN: x = [theta, dtheta] (12), C picks x, A and B physical; the test metric is the 10-step RMSE in physical "
    "units (the paper gives no unit) (docs/learning.md).",
    "Controllers: x_d held over the horizon; the fractional term frozen over the horizon at its known value; "
    "GL memory 5 s; D[e(k)] includes e(k); Exp-CTFOSMC's eq. 32 with gains in continuous-time meaning (read "
    "literally it diverges at dT = 10 ms); QPs condensed, OSQP at eps 1e-8 (docs/control.md).",
    "Cases: start at rest at sim.theta0; case 1 runs 20 s, case 2 one 40 s lap of eq. 35; ITSE counts time in "
    "steps (docs/control.md).",
    "Monte Carlo: draws per [seed, episode], paired across controllers; targets sampled in half the training box "
    "with sigma_min(J_g) above the data's 5th percentile; 20 s episodes; success = mean error over the last 1 s "
    "below 1 cm; the plant integrated with 2 substeps (metrics agree with 10 to 1e-8) (docs/monte_carlo.md).",
)


# -- Tables 5-6 and the paper's claims ----------------------------------------------------------

CASE_TABLE = {1: 5, 2: 6}
PAPER_ORDER = ("tfo_mpc", "dk_mpc", "dk_fosmc", "exp_ctfosmc")
NAMES = {"tfo_mpc": "TFO-MPC", "dk_mpc": "DK-MPC", "dk_fosmc": "DK-FOSMC", "exp_ctfosmc": "Exp-CTFOSMC"}


def case_table(metrics: pd.DataFrame, paper) -> pd.DataFrame:
    """Our case metrics (metrics.csv) beside the paper's RMSE, ITSE and ISCI, with ours / paper."""
    rows = []
    for _, m in metrics.iterrows():
        row = {"method": m["method"], "failed": bool(m.get("failed", False))}
        i = PAPER_ORDER.index(m["method"])
        for k in ("rmse", "itse", "isci"):
            ref = float(getattr(paper, k)[i])
            row.update({f"{k}_ours": m[k], f"{k}_paper": ref, f"{k}_ratio": m[k] / ref})
        for k in ("initial_error", "final_error", "settling_time", "attitude_disturbance", "isci_first_second",
                  "qp_failures"):
            row[k] = m[k]
        rows.append(row)
    return pd.DataFrame(rows)


def _verdict(ok: bool) -> str:
    return "**holds**" if ok else "**fails**"


def _best(t: pd.DataFrame, col: str, fn=min) -> str:
    return t.loc[t[col].idxmin() if fn is min else t[col].idxmax(), "method"]


def _fmt_ranking(t: pd.DataFrame, col: str) -> str:
    return ", ".join(f"{NAMES[m]} {v:.3g}" for m, v in sorted(zip(t.method, t[col]), key=lambda mv: mv[1]))


def claims_report(tables: dict[int, pd.DataFrame]) -> list[str]:
    """Each claim of the paper's sections 6.3-6.4 that our numbers can test, marked holds or fails."""
    lines = ["# Tables 5-6: the paper's closed-loop claims against our numbers", ""]
    for case, t in tables.items():
        full = set(PAPER_ORDER) <= set(t.method)
        lines.append(f"## Case {case} (Table {CASE_TABLE.get(case, '?')})")
        lines.append("")
        if not full:
            lines += ["Not all four controllers ran; claims need all four.", ""]
            continue
        if t.failed.any():
            lines += [f"Not all four controllers finished ({', '.join(t.method[t.failed])} failed: see metrics.csv); "
                      "claims need all four.", ""]
            continue
        v = {m: t.set_index("method").loc[m] for m in PAPER_ORDER}
        tfo, dk, fo, ex = (v[m] for m in PAPER_ORDER)
        items = [
            ("TFO-MPC has the lowest ITSE", _best(t, "itse_ours") == "tfo_mpc", _fmt_ranking(t, "itse_ours")),
            ("DK-MPC has the lowest ISCI (least energy)", _best(t, "isci_ours") == "dk_mpc",
             _fmt_ranking(t, "isci_ours")),
            ("DK-MPC has the worst RMSE and ITSE (slowest, least precise)",
             _best(t, "rmse_ours", max) == "dk_mpc" and _best(t, "itse_ours", max) == "dk_mpc",
             f"RMSE: {_fmt_ranking(t, 'rmse_ours')}"),
            ("the TFO variable improves on DK-MPC in RMSE and ITSE",
             tfo.rmse_ours < dk.rmse_ours and tfo.itse_ours < dk.itse_ours,
             f"RMSE {tfo.rmse_ours:.3g} vs {dk.rmse_ours:.3g} m, ITSE {tfo.itse_ours:.3g} vs {dk.itse_ours:.3g}"),
            ("TFO-MPC needs less energy than DK-FOSMC and Exp-CTFOSMC",
             tfo.isci_ours < fo.isci_ours and tfo.isci_ours < ex.isci_ours,
             f"ISCI {tfo.isci_ours:.3g} vs {fo.isci_ours:.3g} and {ex.isci_ours:.3g} "
             f"({100 * (1 - tfo.isci_ours / fo.isci_ours):+.1f} % and {100 * (1 - tfo.isci_ours / ex.isci_ours):+.1f} % "
             "saved; paper: " + ("18.6 % and 18.1 %" if case == 1 else "10.8 % and 12.8 %") + ")"),
            ("the FOSMC baselines spend the most effort in the first second",
             min(fo.isci_first_second, ex.isci_first_second) > max(tfo.isci_first_second, dk.isci_first_second),
             f"ISCI over 0-1 s: {_fmt_ranking(t, 'isci_first_second')}"),
            ("DK-MPC disturbs the base attitude least", _best(t, "attitude_disturbance") == "dk_mpc",
             f"sum ||omega_0||^2: {_fmt_ranking(t, 'attitude_disturbance')}"),
            ("DK-FOSMC (learned) beats Exp-CTFOSMC (explicit) in RMSE and ITSE under the mismatch",
             fo.rmse_ours < ex.rmse_ours and fo.itse_ours < ex.itse_ours,
             f"RMSE {fo.rmse_ours:.3g} vs {ex.rmse_ours:.3g} m, ITSE {fo.itse_ours:.3g} vs {ex.itse_ours:.3g}"),
        ]
        for claim, ok, numbers in items:
            lines.append(f"- {claim}: {_verdict(bool(ok))} ({numbers}).")
        scale = float(np.median(t.rmse_ratio))
        lines += [f"- Our RMSE is {scale:.2g}x the paper's (median over methods). The paper gives neither its "
                  f"initial configuration nor its run length; ours starts {tfo.initial_error:.3g} m from the "
                  "reference, and RMSE and ITSE scale with that distance and with the run length.", ""]
    return lines
