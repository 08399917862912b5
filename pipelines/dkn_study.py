"""Collect the DKN study into docs/dkn_study.csv (tracked in git; the tables stage reports it).

The study trains one DKN per file of conf/dkn_study/ (each a change of objective, start, schedule,
activation or capacity from the one before, docs/learning.md), all at d = 30 with a constant input matrix:

    python -m pipelines.train_dkn -m out_dir=<study> '+dkn_study=glob(*)'     # two at a time
    python -m pipelines.dkn_study out=<study>                                  # -> docs/dkn_study.csv

and this writes one row per study model (its validation, test and train 10-step RMSE, the lift's
diagnostics) beside the fixed-dictionary baselines fitted on the same split (no lifting, EDMDc). The
validation RMSE is what the choice of the second column of Table 4 is made on; the test RMSE is reported,
never selected on.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd

from ffsr import artifacts, data
from ffsr.io import InputDataError, MissingInputError, atomic_write_text
from ffsr.learn import registry
from ffsr.learn.horizon import horizon_errors

ROOT = Path(__file__).resolve().parent.parent
STUDY = ROOT / "conf" / "dkn_study"
OUT = ROOT / "docs" / "dkn_study.csv"
BASELINES = ("linear", "edmdc_poly2", "edmdc_rbf100")


def describe(path: Path) -> str:
    """The study file's first comment line: what it changes."""
    return next(line[1:].strip() for line in path.read_text().splitlines()
                if line.startswith("#") and "@package" not in line)


def collect(out: Path) -> pd.DataFrame:
    splits, norm = artifacts.load_dataset(out)
    _, x_std = norm.arrays(data.THETA + data.DTHETA)
    rows = []
    for f in sorted(STUDY.glob("*.yaml")):
        tag = next(line.split(":", 1)[1].strip() for line in f.read_text().splitlines() if line.startswith("tag:"))
        found = sorted(artifacts.models_dir(out).glob(f"dkn_d*_{tag}/metrics.json"))
        if not found:
            continue
        m = json.loads(found[0].read_text())
        rows.append({"study": f.stem, "model": found[0].parent.name, "change": describe(f),
                     "objective": m.get("objective", "paper"), "val_rmse": m.get("val_rmse_multistep"),
                     "test_rmse": m["test_rmse_multistep"], "train_rmse": m["train_rmse_multistep"],
                     "phi_rms": m.get("phi_rms"), "coupling_norm": m.get("coupling_norm"), "epochs": m["epochs"],
                     "parameters": m["parameters"]})
    for name in BASELINES:
        spec = registry.resolve(name, "lifted")
        model = spec.load_from(out)
        h = {split: horizon_errors(model, splits[split], (10,), x_std).rmse[10] for split in ("val", "test", "train")}
        rows.append({"study": "baseline", "model": name, "change": spec.label, "objective": "least squares",
                     "val_rmse": h["val"], "test_rmse": h["test"], "train_rmse": h["train"], "phi_rms": None,
                     "coupling_norm": None, "epochs": None, "parameters": int(model.A.size + model.B.size)})
    return pd.DataFrame(rows)


def main(argv: list[str]) -> int:
    args = dict(a.split("=", 1) for a in argv if "=" in a)
    unknown = [a for a in argv if a.split("=", 1)[0] not in ("out", "csv")]
    if unknown:
        print(f"error: unknown argument {unknown[0]!r} (takes out=PATH and csv=PATH)", file=sys.stderr)
        return 2
    try:
        table = collect(Path(args.get("out", "outputs")))
    except (InputDataError, MissingInputError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if not (table.study != "baseline").any():
        print(f"error: no study model under {args.get('out', 'outputs')}/models (train them first: see above)",
              file=sys.stderr)
        return 2
    atomic_write_text(Path(args.get("csv", OUT)), table.to_csv(index=False, float_format="%.6g"))
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
