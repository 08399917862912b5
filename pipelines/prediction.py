"""Stage `prediction`: every lifted model's open-loop prediction error against the horizon (Table 4 extended).

Loads each model of ``prediction.models`` through the registry (trained exports, the least-squares
models fitted on the training split, plug-ins) and rolls it out from every start of the held-out
trajectories (``ffsr.learn.horizon``). Writes out_dir/prediction/{horizon.csv (a row per model: RMSE over
steps 1..h in physical and normalised units, the lift's diagnostics from the model's own metrics.json where it
has one), curve.csv (RMSE at each step, a column per model: `dvc plots`), dmdc.json (Table 4's no-lifting row:
the least-squares model over the windows of dkn.eval_steps steps, as the DKNs are scored), metrics.json,
provenance.json, horizon.png}.
"""
from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from ffsr import artifacts, data, plots
from ffsr.config import ConfigError, DKNSettings, PredictionSettings, StageSettings
from ffsr.io import atomic_dir, write_json
from ffsr.learn import registry
from ffsr.learn.data import DKNWindows
from ffsr.learn.evaluate import dmdc_baseline
from ffsr.learn.horizon import horizon_errors
from pipelines._app import entry, launch, settings
from pipelines._plugins import run_plugins

log = logging.getLogger(__name__)
DIAGNOSTICS = ("phi_rms", "x_scaled_rms", "coupling_norm", "parameters", "epochs", "train_rmse_multistep")


def diagnostics(out: Path, name: str) -> dict:
    """What a trained model's own metrics.json says of it (nothing for a model fitted at load)."""
    path = artifacts.model_dir(out, name) / "metrics.json"
    if not path.is_file():
        return {}
    m = json.loads(path.read_text())
    return {k: m[k] for k in DIAGNOSTICS if k in m}


def run(cfg: DictConfig) -> pd.DataFrame:
    stage, s, dkn = settings(cfg, StageSettings, PredictionSettings, DKNSettings)
    out = Path(stage.out_dir)
    plugins = run_plugins(cfg)
    specs = {m: registry.resolve(m, "lifted", plugins.models, f"prediction.models[{i}]")
             for i, m in enumerate(s.models)}
    splits, norm = artifacts.load_dataset(out)
    _, x_std = norm.arrays(data.THETA + data.DTHETA)
    frame = splits[s.split]
    longest = data.longest_trajectory(frame)
    if max(s.horizons) >= longest:
        raise ConfigError(f"prediction.horizons: {max(s.horizons)} steps do not fit in the {s.split} split's "
                          f"trajectories (the longest has {longest} rows: at most {longest - 1})")
    rows, curves = [], {}
    for name, spec in specs.items():
        model = spec.load_from(out)
        h = horizon_errors(model, frame, s.horizons, x_std)
        rows.append({"model": name, "label": spec.label, "d": int(model.d),
                     "state_dependent_input": bool(model.state_dependent_input),
                     **{f"rmse_{k}": v for k, v in h.rmse.items()},
                     **{f"rmse_{k}_normalized": v for k, v in h.normalized.items()}, **diagnostics(out, name)})
        curves[name] = h.per_step
        log.info("%s: %s", name, ", ".join(f"{k}-step {v:.4g}" for k, v in h.rmse.items()))
    table = pd.DataFrame(rows)
    dmdc = dmdc_baseline(splits["train"], DKNWindows.from_frame(splits["test"], dkn.eval_steps + 1), x_std)
    steps = np.arange(1, max(s.horizons) + 1)
    curve = pd.DataFrame({"step": steps, **curves})
    with atomic_dir(artifacts.prediction_dir(out)) as d:
        table.to_csv(d / "horizon.csv", index=False, float_format="%.6g")
        curve.to_csv(d / "curve.csv", index=False, float_format="%.6g")
        write_json(d / "dmdc.json", dmdc)
        write_json(d / "metrics.json", {r["model"]: {f"rmse_{k}": r[f"rmse_{k}"] for k in s.horizons} for r in rows})
        write_json(d / "provenance.json", {"split": s.split, "horizons": list(s.horizons),
                                           "models": {n: sp.describe() for n, sp in specs.items()}})
        plots.horizon_curves(d / "horizon.png", steps, {specs[n].label: c for n, c in curves.items()},
                             f"Open-loop prediction error on the {s.split} trajectories")
    print(table[["model", *[f"rmse_{k}" for k in s.horizons]]].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return table


main = entry(run, "prediction")


if __name__ == "__main__":
    launch(main, "prediction")
