"""Stage `tables`: Tables 3 and 4 with the paper's values beside ours, and what the shapes say.

Reads out_dir/models/den_l{l}/metrics.json, out_dir/models/dkn_d{d}/metrics.json and out_dir/dataset/
(for the no-lifting DMDc reference row); writes out_dir/tables/{table3_den.csv, table4_dkn.csv,
report.md, table3_den.png, table4_dkn.png}.
"""
from __future__ import annotations

import json
import logging
from pathlib import Path

import hydra
import numpy as np
import pandas as pd
from omegaconf import DictConfig

from ffsr import data as D
from ffsr.config import ConfigError, DKNSettings
from ffsr.io import atomic_dir, require_file
from ffsr.learn.data import DKNWindows
from ffsr.learn.evaluate import dmdc_baseline
from ffsr.plots import ablation
from pipelines._app import InputDataError, plain, stage_main
from pipelines._train import load_dataset

log = logging.getLogger(__name__)


def _metrics(path: Path, producer: str) -> dict:
    require_file(path, producer)
    try:
        m = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise InputDataError(f"{path}: {e}") from None
    return m


def _paper(cfg: DictConfig, key: str, keys: list[int]) -> dict[int, float]:
    table = {int(k): float(v) for k, v in plain(cfg.tables, key).items()}
    missing = [k for k in keys if k not in table]
    if missing:
        raise ConfigError(f"tables.{key}: no paper value for {missing}")
    return table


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
    ds = sorted(e)
    if len(ds) >= 3 and 30 in e:
        falls = e[ds[0]] > e[30]
        after = [d for d in ds if d > 30]
        flat = all(abs(e[d] - e[30]) / e[30] < tol for d in after)
        lines.append(f"- DKN ten-step RMSE falls from d={ds[0]} to d=30 (paper: yes): **{'yes' if falls else 'no'}** "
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
    lines += ["", "Units: DEN in m; DKN RMSE of x = [theta (rad), dtheta (rad/s)] over predicted steps 1..10,",
              "physical units (the paper gives none); the normalised column divides each component by its",
              "train-split std."]
    return lines


def run(cfg: DictConfig) -> dict:
    out = Path(cfg.out_dir)
    layers = [int(x) for x in cfg.tables.den_layers]
    dims = [int(x) for x in cfg.tables.dkn_dims]
    p3, p4 = _paper(cfg, "paper_table3", layers), _paper(cfg, "paper_table4", dims)
    rows3 = []
    for l in layers:
        m = _metrics(out / "models" / f"den_l{l}" / "metrics.json", f"train_den den.hidden_layers={l}")
        rows3.append({"l": l, "rmse_ours_m": m["test_rmse_one_step"], "rmse_paper_m": p3[l],
                      "analytic_floor_m": m["analytic_rmse_one_step"], "train_rmse_m": m["train_rmse_one_step"],
                      "psi_rel_frobenius_error": m["psi_rel_frobenius_error"], "epochs": m["epochs"],
                      "wall_time_s": m["wall_time_s"]})
    rows4 = []
    for d in dims:
        m = _metrics(out / "models" / f"dkn_d{d}" / "metrics.json", f"train_dkn dkn.d={d}")
        rows4.append({"d": d, "rmse_ours": m["test_rmse_ten_step"], "rmse_paper": p4[d],
                      "rmse_ours_normalized": m["test_rmse_ten_step_normalized"],
                      "train_rmse": m["train_rmse_ten_step"],
                      "rmse_theta_rad": m["test_rmse_ten_step_theta_rad"],
                      "rmse_dtheta_rad_s": m["test_rmse_ten_step_dtheta_rad_s"], "epochs": m["epochs"],
                      "wall_time_s": m["wall_time_s"]})
    s = DKNSettings.from_dict(plain(cfg, "dkn"))
    splits, norm = load_dataset(out)
    _, x_std = norm.arrays(D.THETA + D.DTHETA)
    ref = dmdc_baseline(DKNWindows.from_frame(splits["train"], 2),
                        DKNWindows.from_frame(splits["test"], s.eval_steps + 1), x_std)
    t3, t4 = pd.DataFrame(rows3), pd.DataFrame(rows4)
    t4["dmdc_rmse"] = ref["test_rmse_ten_step"]
    t4["dmdc_rmse_normalized"] = ref["test_rmse_ten_step_normalized"]
    report = shape_report(t3, t4, float(cfg.tables.flat_tolerance))
    with atomic_dir(out / "tables") as d:
        t3.to_csv(d / "table3_den.csv", index=False, float_format="%.6g")
        t4.to_csv(d / "table4_dkn.csv", index=False, float_format="%.6g")
        (d / "report.md").write_text("\n".join(report) + "\n\n## Table 3\n\n" + markdown(t3)
                                     + "\n\n## Table 4\n\n" + markdown(t4) + "\n")
        ablation(d / "table3_den.png", layers, list(t3.rmse_ours_m), [p3[l] for l in layers], "hidden layers l",
                 "one-step RMSE of $p_e$ [m]", "Table 3: DEN")
        ablation(d / "table4_dkn.png", dims, list(t4.rmse_ours), [p4[k] for k in dims], "Koopman dimension d",
                 "ten-step RMSE of x", "Table 4: DKN")
    print("\n".join(report))
    return {"table3": rows3, "table4": rows4, "dmdc": ref}


@hydra.main(version_base=None, config_path="../conf", config_name="tables")
def main(cfg: DictConfig) -> None:
    stage_main(run, cfg)


if __name__ == "__main__":
    main()
