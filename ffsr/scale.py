"""The cases at the paper's scale: the start and the run length its Tables 5-6 imply (docs/control.md, "The cases at
the paper's scale").

The paper gives neither where its cases start nor how long they run; every method's RMSE in its Table 5 is
0.12-0.17 m, where ours are a fifth of that. Two of its numbers per case, the proposed method's RMSE and ITSE, fix two
unknowns, the start's distance and the run length, once the shape of the error curve is assumed: the rule assumes it
is the curve our TFO-MPC (``scale.controller``) has on our plant from that start. The starts tried lie on one ray in
joint space, through the case's own start ``case.theta0`` from the configuration where our controller holds the
reference at the end of the case (theta_f, after ``case.duration``: for the circle one lap, where p_ref is back at
p_ref(0)):

    theta(s) = theta_f + s (theta0 - theta_f),   s >= 1 (s = 1: the case itself),

each at rest. For a start s the controller runs ``scale.max_duration``; N(s) is the first step count at which the
RMSE over steps 1..N falls to the paper's RMSE, and the rule solves ITSE(s, N(s)) = the paper's ITSE for s on the
grid ``scale.grid``, then by bisection inside the first bracket whose both ends reach the paper's RMSE and stay on
the target (outcome success or offset, ``ffsr.metrics.outcome``). The run length is N(s*) periods. A case with no
bracket has no reconstruction (the rule says why: the curve's ITSE never reaches the paper's before the run goes
bad, or its RMSE never falls to the paper's).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ffsr.cases import ControlSetup, run_controller
from ffsr.config import CaseSettings, PlantSettings
from ffsr.episode import FAULTS
from ffsr.metrics import GOOD_OUTCOMES, ee_error, outcome_of
from ffsr.references import EEPath

ACCEPT = 0.02   # the start found has an ITSE within this share of the paper's (else the bisection stopped short)


@dataclass
class RayPoint:
    """One start of the ray: s, its start configuration [rad] and EE distance [m], N(s) (None where the RMSE never
    falls to the paper's), ITSE and RMSE over N(s), the run's outcome and torque saturation in its first second."""

    s: float
    theta0: np.ndarray
    distance: float
    steps: int | None
    itse: float
    rmse: float
    outcome: str
    saturation_first_second: float

    @property
    def usable(self) -> bool:
        return self.steps is not None and self.outcome in GOOD_OUTCOMES

    def row(self) -> dict:
        return {"s": self.s, "distance_m": self.distance, "steps": self.steps if self.steps is not None else -1,
                "itse": self.itse, "rmse": self.rmse, "outcome": self.outcome,
                "saturation_first_second": self.saturation_first_second}


@dataclass
class Reconstruction:
    case: int
    paper_rmse: float
    paper_itse: float
    theta_f: np.ndarray
    points: list[RayPoint] = field(default_factory=list)
    found: RayPoint | None = None
    why: str = ""


def steps_to(e: np.ndarray, rmse: float) -> int | None:
    """The first N with sqrt(mean(e[:N]^2)) <= rmse (None: never within e)."""
    running = np.sqrt(np.cumsum(e ** 2) / np.arange(1, len(e) + 1))
    hit = np.flatnonzero(running <= rmse)
    return int(hit[0]) + 1 if len(hit) else None


def final_configuration(setup: ControlSetup, plant: PlantSettings, case: CaseSettings, method: str) -> np.ndarray:
    """theta_f: where ``method`` holds the reference at the end of the case (module docstring)."""
    run = run_controller(setup, plant, EEPath.from_case(case), case.theta0, case.duration, method)
    return run.result.theta[-1, 0].copy()


def point(setup: ControlSetup, plant: PlantSettings, case: CaseSettings, method: str, theta_f: np.ndarray, s: float,
          max_duration: float, paper_rmse: float, tolerance: float) -> RayPoint:
    start = theta_f + s * (np.asarray(case.theta0, float) - theta_f)
    try:
        run = run_controller(setup, plant, EEPath.from_case(case), start, max_duration, method)
    except FAULTS:   # a start the controller faults from is not usable
        return RayPoint(float(s), start, float("nan"), None, float("nan"), float("nan"), "faulted", float("nan"))
    e, m = ee_error(run.result), run.metrics
    n = steps_to(e, paper_rmse)
    k = np.arange(len(e))
    what = outcome_of(m, tolerance)
    itse = float(np.sum(k[:n] * e[:n] ** 2)) if n else float("nan")
    rmse = float(np.sqrt(np.mean(e[:n] ** 2))) if n else float("nan")
    return RayPoint(float(s), start, float(e[0]), n, itse, rmse, what, m["saturation_first_second"])


def reconstruct(setup: ControlSetup, plant: PlantSettings, case: CaseSettings, method: str, paper_rmse: float,
                paper_itse: float, grid: list[float], max_duration: float, tolerance: float,
                iterations: int) -> Reconstruction:
    """The rule of the module docstring for one case."""
    theta_f = final_configuration(setup, plant, case, method)
    rec = Reconstruction(case.id, paper_rmse, paper_itse, theta_f)
    at = lambda s: point(setup, plant, case, method, theta_f, s, max_duration, paper_rmse, tolerance)  # noqa: E731
    rec.points = [at(s) for s in grid]
    bracket = next(((a, b) for a, b in zip(rec.points, rec.points[1:])
                    if a.usable and b.usable and (a.itse - paper_itse) * (b.itse - paper_itse) <= 0), None)
    if bracket is None:
        rec.why = no_bracket(rec.points, paper_itse)
        return rec
    lo, hi = bracket
    for _ in range(iterations):
        mid = at(0.5 * (lo.s + hi.s))
        rec.points.append(mid)
        if not mid.usable:
            break
        if (lo.itse - paper_itse) * (mid.itse - paper_itse) <= 0:
            hi = mid
        else:
            lo = mid
    rec.points.sort(key=lambda p: p.s)
    best = min((lo, hi), key=lambda p: abs(p.itse - paper_itse))
    if abs(best.itse - paper_itse) > ACCEPT * paper_itse:
        rec.why = (f"the bisection stopped at s = {best.s:g} with ITSE {best.itse:.4g} against the paper's "
                   f"{paper_itse:g} (a start between went bad)")
        return rec
    rec.found = best
    return rec


def no_bracket(points: list[RayPoint], paper_itse: float) -> str:
    """Why no two neighbouring usable starts of the grid straddle the paper's ITSE."""
    usable = [p for p in points if p.usable]
    if not usable:
        return "no start of the ray reaches the paper's RMSE within the run and stays on the target"
    if min(p.itse for p in usable) > paper_itse:
        return (f"every usable start's ITSE is above the paper's {paper_itse:g} (the smallest {min(p.itse for p in usable):.3g}"
                " at s = 1 or beyond): the paper's start would lie closer than ours")
    top = max(usable, key=lambda p: p.itse)
    if top.itse < paper_itse:
        return (f"the largest ITSE of a usable start is {top.itse:.3g} (s = {top.s:g}, {top.distance:.2f} m), below the "
                f"paper's {paper_itse:g}; farther starts " + ", ".join(
                    f"s = {p.s:g}: {p.outcome}" + ("" if p.steps else ", RMSE above the paper's")
                    for p in points if p.s > top.s and not p.usable))
    return (f"usable starts lie on both sides of the paper's ITSE {paper_itse:g}, but a start between them is not "
            "usable: " + ", ".join(f"s = {p.s:g}: {p.outcome}" for p in points if not p.usable))
