"""What Tables 3-4 show: the paper's claims about the ablations over l and d, tested on our numbers."""
from __future__ import annotations

import pandas as pd

from ffsr.report.claims import Claim


def learning_claims(t3: pd.DataFrame, t4: pd.DataFrame, tol: float) -> list[str]:
    """Lines on Tables 3-4 (``ffsr.report.tables.table3`` / ``table4``), each verdict a Claim."""
    r = dict(zip(t3.l, t3.rmse_ours_m))
    lines = []
    if all(k in r for k in (1, 2, 3)):
        lines.append(Claim("DEN one-step RMSE falls from l=1 to l=3 (paper: yes)", r[1] > r[2] > r[3],
                           f"{r[1]:.3g} -> {r[2]:.3g} -> {r[3]:.3g} m").line())
        if 4 in r:
            lines.append(Claim("DEN rebounds at l=4 (paper: slightly, 6.65e-5 -> 6.82e-5)", r[4] > r[3],
                               f"{r[3]:.3g} -> {r[4]:.3g} m").line())
    floor = float(t3.analytic_floor_m.median())
    lines.append(f"- Analytic generalized-Jacobian floor on our test split: {floor:.3g} m; best DEN "
                 f"{t3.rmse_ours_m.min():.3g} m ({t3.rmse_ours_m.min() / floor:.1f}x the floor).")
    e = dict(zip(t4.d, t4.rmse_ours))
    steps = sorted(set(int(n) for n in t4.eval_steps))
    ds = sorted(e)
    if len(ds) >= 3 and 30 in e:
        after = [d for d in ds if d > 30]
        lines.append(Claim(f"DKN {steps[-1]}-step RMSE falls from d={ds[0]} to d=30 (paper: yes)", e[ds[0]] > e[30],
                           f"{e[ds[0]]:.3g} -> {e[30]:.3g}").line())
        lines.append(Claim(f"DKN flattens after d=30 (within {tol:.0%}; paper: yes)",
                           all(abs(e[d] - e[30]) / e[30] < tol for d in after),
                           ", ".join(f"d={d}: {e[d]:.3g}" for d in after)).line())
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
