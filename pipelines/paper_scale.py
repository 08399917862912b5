"""Stage `paper_scale`: the start and run length of each case that the paper's Tables 5-6 imply (``ffsr.scale``,
docs/control.md "The cases at the paper's scale").

Reads the models of ``controller.jacobian`` and ``controller.model`` (seed 0's) and runs ``scale.controller`` from
starts along the ray of ``ffsr.scale`` on each case of ``scale.cases`` (conf/case/case<n>.yaml, 20 % heavier and
disturbed plant). Writes out_dir/paper_scale/{reconstruction.json (per case: the start found, its distance from the
reference, its run length, how far it lies outside the data's box, the paper's and our RMSE and ITSE there, or why
there is none, and then the start at the factor s of a case that has one, over the case's own run length), ray.csv
(every start tried), ray.png}. The case variants conf/case/case<n>_paper_scale.yaml hold the start and run length
found (or that fallback); the tables stage checks that they do.
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from ffsr import artifacts, plots
from ffsr.cases import load_setup
from ffsr.config import (
    CaseSettings,
    ConfigError,
    DataGenSettings,
    PlantSettings,
    RobotParams,
    ScaleSettings,
    StageSettings,
    TablesSettings,
)
from ffsr.control.registry import ControllerSettings
from ffsr.io import atomic_dir, write_json
from ffsr.metrics import box_excursion
from ffsr.report.tables import CASE_TABLE
from ffsr.scale import point, reconstruct
from pipelines._app import CONF, entry, launch, settings
from pipelines._plugins import run_plugins

log = logging.getLogger(__name__)


def case_settings(cfg: DictConfig, case: int) -> CaseSettings:
    """conf/case/case<n>.yaml resolved against this run's config (its theta0 is sim.theta0)."""
    node = OmegaConf.merge(cfg, {"case": OmegaConf.load(Path(CONF) / "case" / f"case{case}.yaml")})
    return settings(node, CaseSettings)


def summary(rec, theta0: np.ndarray, theta_range: np.ndarray, dt: float) -> dict:
    base = {"paper_rmse": rec.paper_rmse, "paper_itse": rec.paper_itse, "theta_f": rec.theta_f.tolist()}
    if rec.found is None:
        return base | {"found": False, "why": rec.why}
    p = rec.found
    return base | {"found": True, "s": p.s, "theta0": p.theta0.tolist(), "distance_m": p.distance,
                   "steps": p.steps, "duration_s": round(p.steps * dt, 6), "rmse": p.rmse, "itse": p.itse,
                   "saturation_first_second": p.saturation_first_second,
                   "box_excursion": float(box_excursion(p.theta0, theta0, theta_range))}


def run(cfg: DictConfig) -> dict:
    stage, robot, plant, gen, ctrl, scale, tab = settings(cfg, StageSettings, RobotParams, PlantSettings,
                                                          DataGenSettings, ControllerSettings, ScaleSettings,
                                                          TablesSettings)
    out = Path(stage.out_dir)
    if ctrl.gains != "paper":
        raise ConfigError("controller.gains: the paper's scale is found from the paper's numbers at its gains "
                          "(controller.gains=paper)")
    setup = load_setup(out, robot, ctrl, run_plugins(cfg), methods=[scale.controller], methods_key="scale.controller")
    column = setup.specs[scale.controller].paper_column
    if column is None:
        raise ConfigError(f"scale.controller: {scale.controller!r} has no column in the paper's tables (the rule "
                          "matches the paper's numbers of the controller it names)")
    setup = setup.with_settings(setup.settings.replace(backend="numpy"))
    theta0, theta_range = np.asarray(plant.theta0, float), np.asarray(gen.excitation.theta_range, float)
    results, rows, recs = {}, [], {}
    for c in scale.cases:
        case = case_settings(cfg, c)
        paper = getattr(tab, f"paper_table{CASE_TABLE[c]}")
        log.info("case %d: the start and length where %s has RMSE %g and ITSE %g", c, scale.controller,
                 paper.rmse[column], paper.itse[column])
        recs[c] = rec = reconstruct(setup, plant, case, scale.controller, float(paper.rmse[column]),
                                    float(paper.itse[column]), list(scale.grid), scale.max_duration, scale.tolerance,
                                    scale.iterations)
        results[f"case{c}"] = summary(rec, theta0, theta_range, plant.dt)
        rows += [{"case": c, **p.row()} for p in rec.points]
    found = next((r.found.s for r in recs.values() if r.found is not None), None)
    for c, rec in recs.items():
        if rec.found is None and found is not None:   # the factor of the case that has one, the case's own length
            case = case_settings(cfg, c)
            p = point(setup, plant, case, scale.controller, rec.theta_f, found, case.duration, rec.paper_rmse,
                      scale.tolerance)
            results[f"case{c}"]["fallback"] = {
                "s": found, "theta0": p.theta0.tolist(), "distance_m": p.distance, "duration_s": case.duration,
                "outcome": p.outcome, "box_excursion": float(box_excursion(p.theta0, theta0, theta_range))}
    ray = pd.DataFrame(rows)
    with atomic_dir(artifacts.paper_scale_dir(out)) as d:
        write_json(d / "reconstruction.json", {"controller": scale.controller, "cases": results})
        ray.to_csv(d / "ray.csv", index=False, float_format="%.6g")
        plots.scale_ray(d / "ray.png", ray, {k: (v["paper_itse"], v.get("s")) for k, v in results.items()})
    for k, v in results.items():
        print(f"{k}: " + (f"s = {v['s']:.4f}, start {v['distance_m']:.3f} m from the reference, "
                          f"{v['duration_s']:g} s, {v['box_excursion']:.2f} data half-ranges from the box's centre"
                          if v["found"] else f"none ({v['why']})"
                          + (f"; the variant takes s = {v['fallback']['s']:.4f} ({v['fallback']['distance_m']:.3f} m, "
                             f"{v['fallback']['duration_s']:g} s)" if "fallback" in v else "")))
    return results


main = entry(run, "paper_scale")


if __name__ == "__main__":
    launch(main, "paper_scale")
