"""The report's sections on the learned models: Tables 3-4 and the paper's claims about the ablations over l and
d, every model's prediction error against the horizon (where lifting helps), and the DKN study; every sentence
from the numbers."""
from __future__ import annotations

import numpy as np
import pandas as pd

from ffsr.report.claims import Block, Claim, Section
from ffsr.report.tables import markdown

NO_LIFTING = "linear"
DMDC_HALF = 0.5        # "halves DMDc's error": the bar for the best model
SECOND_COLUMN = "conf/dkn/multistep.yaml"   # the study file whose description names it is what Table 4 trains


def sections(t3: pd.DataFrame, t4: pd.DataFrame, tol: float, prediction: pd.DataFrame, horizons: list[int],
             split: str, dkn_study: pd.DataFrame | None) -> list[Section]:
    """Tables 3-4 with their claims; every model against the horizon (``prediction``: prediction/horizon.csv);
    the DKN study (docs/dkn_study.csv)."""
    return [
        Section("learning", "Tables 3-4: the learned models",
                [markdown(t3), "", markdown(t4), "", "![Table 3](tables/table3_den.png) ![Table 4](tables/table4_dkn.png)",
                 "", *learning_claims(t3, t4, tol)]),
        Section("prediction", "Every model against the horizon (Table 4 extended)",
                [f"Open-loop prediction from every start of the {split} trajectories (never re-lifted), eq. 29 over "
                 "steps 1..h in physical units; the normalised column divides each component by its train-split std "
                 "(prediction/horizon.csv, tables/table4_models.csv).", "",
                 markdown(horizon_table(prediction, horizons)), "", "![horizon](prediction/horizon.png)", "",
                 *model_claims(prediction), "", *lifting_lines(prediction, horizons)]),
        Section("dkn_study", "The DKN study: objective, start, schedule, capacity (docs/dkn_study.csv)",
                study_lines(dkn_study)),
    ]


def learning_claims(t3: pd.DataFrame, t4: pd.DataFrame, tol: float) -> list[Block]:
    """Lines on Tables 3-4 (``ffsr.report.tables.table3`` / ``table4``), each verdict a Claim."""
    r = dict(zip(t3.l, t3.rmse_ours_m))
    lines = []
    if all(k in r for k in (1, 2, 3)):
        lines.append(Claim("DEN one-step RMSE falls from l=1 to l=3 (paper: yes)", r[1] > r[2] > r[3],
                           f"{r[1]:.3g} -> {r[2]:.3g} -> {r[3]:.3g} m"))
        if 4 in r:
            lines.append(Claim("DEN rebounds at l=4 (paper: slightly, 6.65e-5 -> 6.82e-5)", r[4] > r[3],
                               f"{r[3]:.3g} -> {r[4]:.3g} m"))
    floor = float(t3.analytic_floor_m.median())
    lines.append(f"- Analytic generalized-Jacobian floor on our test split: {floor:.3g} m; best DEN "
                 f"{t3.rmse_ours_m.min():.3g} m ({t3.rmse_ours_m.min() / floor:.1f}x the floor).")
    e = dict(zip(t4.d, t4.rmse_ours))
    steps = sorted(set(int(n) for n in t4.eval_steps))
    ds = sorted(e)
    if len(ds) >= 3 and 30 in e:
        after = [d for d in ds if d > 30]
        lines.append(Claim(f"DKN {steps[-1]}-step RMSE falls from d={ds[0]} to d=30 (paper: yes)", e[ds[0]] > e[30],
                           f"{e[ds[0]]:.3g} -> {e[30]:.3g}"))
        lines.append(Claim(f"DKN flattens after d=30 (within {tol:.0%}; paper: yes)",
                           all(abs(e[d] - e[30]) / e[30] < tol for d in after),
                           ", ".join(f"d={d}: {e[d]:.3g}" for d in after)))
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



def horizon_table(h: pd.DataFrame, horizons: list[int]) -> pd.DataFrame:
    """One row per model: its RMSE over steps 1..h for every h, physical and (h = 10) normalised."""
    cols = ["model", "label", "d"] + [f"rmse_{k}" for k in horizons] + ["rmse_10_normalized"]
    return h[[c for c in cols if c in h.columns]].reset_index(drop=True)


def lifting_lines(h: pd.DataFrame, horizons: list[int]) -> list[str]:
    """Where lifting helps and by how much: every model against no lifting, per horizon."""
    if NO_LIFTING not in set(h.model):
        return ["The no-lifting model did not run; nothing to compare the lifted models with."]
    base = h.set_index("model").loc[NO_LIFTING]
    lines = []
    for r in h[h.model != NO_LIFTING].itertuples():
        ratios = {k: getattr(r, f"rmse_{k}") / base[f"rmse_{k}"] for k in horizons}
        best = min(ratios, key=ratios.get)
        gain = ", ".join(f"{k} steps {ratios[k]:.2f}x" for k in horizons)
        verdict = ("helps" if ratios[best] < 0.95 else "changes little" if ratios[best] < 1.05 else "hurts")
        lines.append(f"- {r.label} ({r.model}, d = {r.d}): error against no lifting {gain}; lifting {verdict}, "
                     f"most at {best} steps.")
    return lines


def model_claims(h: pd.DataFrame) -> list[Claim]:
    """The issue's bars: the best model halves DMDc's 10-step error; the best learned constant-B lifted model is
    below the polynomial EDMDc."""
    idx = h.set_index("model")
    out = []
    if NO_LIFTING in idx.index:
        best = idx.rmse_10.idxmin()
        dmdc = idx.loc[NO_LIFTING, "rmse_10"]
        out.append(Claim(f"The best model halves the no-lifting error at 10 steps (<= {DMDC_HALF:.0%} of DMDc's)",
                         bool(idx.loc[best, "rmse_10"] <= DMDC_HALF * dmdc),
                         f"{idx.loc[best, 'label']}: {idx.loc[best, 'rmse_10']:.4g} against {dmdc:.4g}"))
    learned = idx[idx.index.str.startswith("dkn_d") & ~idx.state_dependent_input.astype(bool) & (idx.d > 12)]
    poly = idx[idx.index.str.startswith("edmdc_poly")]
    if len(learned) and len(poly):
        lb, pb = learned.rmse_10.idxmin(), poly.rmse_10.idxmin()
        out.append(Claim("A learned constant-B lift beats the polynomial EDMDc at 10 steps", bool(
            learned.loc[lb, "rmse_10"] < poly.loc[pb, "rmse_10"]),
            f"{learned.loc[lb, 'label']} ({lb}) {learned.loc[lb, 'rmse_10']:.4g} against {poly.loc[pb, 'label']} "
            f"{poly.loc[pb, 'rmse_10']:.4g}; Phi RMS {learned.loc[lb].get('phi_rms', np.nan):.3g}, "
            f"coupling {learned.loc[lb].get('coupling_norm', np.nan):.3g}"))
    return out


def study_lines(study: pd.DataFrame | None) -> list[str]:
    """The DKN study (docs/dkn_study.csv): the table, and which study model the validation split chooses."""
    if study is None or study.empty:
        return ["The DKN study has not been collected (docs/dkn_study.csv is missing; see docs/learning.md)."]
    lines = ["| study | model | change | val RMSE | test RMSE | train RMSE | Phi RMS | coupling |",
             "|---|---|---|---|---|---|---|---|"]
    fmt = lambda v: "-" if pd.isna(v) else f"{v:.4g}"   # noqa: E731
    for r in study.itertuples():
        lines.append(f"| {r.study} | {r.model} | {r.change} | {fmt(r.val_rmse)} | {fmt(r.test_rmse)} | "
                     f"{fmt(r.train_rmse)} | {fmt(r.phi_rms)} | {fmt(r.coupling_norm)} |")
    runs = study[study.study != "baseline"]
    base = study[study.study == "baseline"].set_index("model")
    if runs.empty:
        return lines
    chosen = runs.loc[runs.val_rmse.idxmin()]
    second = runs[runs.change.str.contains(SECOND_COLUMN, regex=False)]
    trained = (f"Table 4's second column trains {SECOND_COLUMN}, which is this study." if chosen.study in set(second.study)
               else f"Table 4's second column trains {SECOND_COLUMN}, which is study "
                    f"{', '.join(second.study) or 'none of these'}, not the chosen one: update it and retrain.")
    lines += ["", f"- Chosen on the validation split: {chosen.study} ({chosen.change}; validation {chosen.val_rmse:.4g}, "
              f"test {chosen.test_rmse:.4g}). {trained}"]
    for name in ("edmdc_poly2", "linear"):
        if name in base.index:
            b = base.loc[name]
            lines.append(f"- Against {b.change}: validation {chosen.val_rmse:.4g} vs {b.val_rmse:.4g}, test "
                         f"{chosen.test_rmse:.4g} vs {b.test_rmse:.4g}.")
    return lines
