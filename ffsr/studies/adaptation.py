"""What online self-learning buys (docs/adaptation.md): each controller of ``adaptation.methods`` fixed
(controller.adapt=none) and adaptive (``adaptation.adaptive``) on the same draws, paired.

Units, in this order:
- ``capture``: (payload mass, episode) for every mass of ``capture.masses`` and the first
  ``adaptation.capture_episodes`` episodes of the capture scenario (``ffsr.studies.capture``: the same draws);
- ``map``: (cell, episode) for the cells around ``robustness.nominal`` (``adaptation.heavier``,
  ``adaptation.spread``, and the nominal plant itself) and the first ``adaptation.map_episodes`` episodes of
  the robustness map (``ffsr.studies.robustness``: the same draws as that stage's units of the cell).

Every row also carries what the learners did (updates, skipped steps, published and rejected candidates)
and the controller's step time in the loop (mean and p99), so the cost sits beside the gain.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ffsr.config import AdaptationStudySettings, CaptureSettings, MCSettings, RobustnessSettings
from ffsr.studies import robustness
from ffsr.studies.capture import Capture
from ffsr.study.lockstep import ClosedLoop

ARMS = ("fixed", "adaptive")
LEARNER_COUNTS = ("updates", "saturated", "faults", "outliers", "published", "rejected")


@dataclass(frozen=True)
class Unit:
    scenario: str            # capture | map
    episode: int
    mass: float = np.nan     # capture [kg]
    cell: robustness.Cell | None = None


def map_cells(s: AdaptationStudySettings, r: RobustnessSettings) -> list[robustness.Cell]:
    base = robustness.nominal_cell(r)
    cells = [base.moved("heavier", h) for h in s.heavier] + [base.moved("spread", sp) for sp in s.spread]
    if s.nominal_plant:
        cells.append(base.moved("spread", 0.0).moved("heavier", 1.0))
    return list(dict.fromkeys(cells))


def cell_label(cell: robustness.Cell, r: RobustnessSettings) -> str:
    """What a map cell changes against robustness.nominal, in words."""
    base = robustness.nominal_cell(r)
    if cell.spread == 0 and cell.heavier == 1 and cell.disturbance == base.disturbance and cell.distance == base.distance:
        return "the nominal plant"
    parts = [f"{cell.heavier:g}x heavier" if cell.heavier != base.heavier else "",
             f"+-{cell.spread:.0%} per body" if cell.spread != base.spread else ""]
    return ", ".join(p for p in parts if p) or "the nominal cell"


@dataclass
class Adaptation:
    """The study's declaration (``ffsr.study.runner.Study``). ``capture`` and ``map`` are the two scenarios whose
    draws it reuses."""

    s: AdaptationStudySettings
    capture: Capture
    map: robustness.RobustnessMap
    name: ClassVar[str] = "adaptation"
    not_hashed: ClassVar[tuple[str, ...]] = ("record_episode", "speedup_target", "nominal_tolerance")
    _units: list | None = field(default=None, repr=False)

    @classmethod
    def build(cls, loop: ClosedLoop, mc: MCSettings, cap: CaptureSettings, rob: RobustnessSettings,
              s: AdaptationStudySettings) -> "Adaptation":
        cap = cap.replace(episodes=max(s.capture_episodes, 1), record_episode=-1)
        return cls(s, Capture(loop, mc, cap), robustness.RobustnessMap(loop, rob))

    @property
    def study_units(self) -> list[Unit]:
        if self._units is None:
            caps = [Unit("capture", e, float(m)) for e in range(self.s.capture_episodes) for m in self.capture.s.masses]
            maps = [Unit("map", e, cell=c) for c in map_cells(self.s, self.map.s) for e in range(self.s.map_episodes)]
            self._units = caps + maps
        return self._units

    @property
    def units(self) -> int:
        return len(self.study_units)

    def draw(self, unit: int):
        u = self.study_units[unit]
        return self.capture.episode(u.episode) if u.scenario == "capture" else self.map.draw_cell(u.cell, u.episode)

    @property
    def variants(self) -> list[tuple[str, str]]:
        return [(m, a) for m in self.s.methods for a in ("none", self.s.adaptive)]

    def arm(self, adapt: str) -> str:
        return "fixed" if adapt == "none" else "adaptive"

    def rows(self, chunk: list[int]) -> dict[int, list[dict]]:
        """Rows of every (controller, arm) on each unit of ``chunk``: the capture units in one lockstep batch, the
        map units in another."""
        units = self.study_units
        rows: dict[int, list[dict]] = {}
        caps = [u for u in chunk if units[u].scenario == "capture"]
        if caps:
            index = {pair: k for k, pair in enumerate(self.capture.pairs)}
            local = {index[(units[u].episode, units[u].mass)]: u for u in caps}    # capture unit -> study unit
            got, run, jobs = self.capture.run_rows(list(local), self.variants)
            self._finish(got, run, jobs, local, rows)
        maps = [u for u in chunk if units[u].scenario == "map"]
        if maps:
            draws = {u: self.map.draw_cell(units[u].cell, units[u].episode) for u in maps}
            got, run, jobs = self.map.draw_rows(draws, self.variants)
            self._finish(got, run, jobs, {u: u for u in maps}, rows)
        return rows

    def _finish(self, got: dict, run, jobs: list, to_unit: dict, rows: dict) -> None:
        """The scenario rows keyed by study unit, with the arm, the learners' counts and the step time. ``got[key]``
        holds a key's rows in job order."""
        seen: dict = {}
        for i, (key, method, adapt) in enumerate(jobs):
            j = seen[key] = seen.get(key, -1) + 1
            u = to_unit[key]
            row = {**got[key][j], "unit": u, "scenario": self.study_units[u].scenario, "arm": self.arm(adapt)}
            row |= learner_columns(run.controllers[i]) | step_columns(run.result, i)
            rows.setdefault(u, []).append(row)


def learners(controller) -> dict:
    """The controller's online learners: ``model`` (its lifted model's) and ``jacobian`` (its reference layer's)."""
    return {name: l for name, l in (
        ("model", getattr(controller, "learner", None) if getattr(controller, "adapt", None) else None),
        ("jacobian", getattr(getattr(controller, "reference", None), "correction", None))) if l is not None}


def learns(controller) -> bool:
    return bool(learners(controller))


def learner_columns(controller) -> dict:
    """What the model's and the Jacobian's learners did (NaN for a fixed controller)."""
    out, have = {}, learners(controller)
    for prefix in ("model", "jacobian"):
        counts = have[prefix].counts.as_dict() if prefix in have else {}
        out |= {f"{prefix}_{k}": float(counts.get(k, np.nan)) for k in LEARNER_COUNTS}
    return out


def step_columns(result, i: int) -> dict:
    ms = 1e3 * result.controller_time[:, i]
    ms = ms[np.isfinite(ms)]
    return {"step_ms_mean": float(ms.mean()) if len(ms) else np.nan,
            "step_ms_p99": float(np.percentile(ms, 99)) if len(ms) else np.nan}
