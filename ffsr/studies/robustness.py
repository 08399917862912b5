"""The robustness map: where each controller stops succeeding (docs/robustness.md).

A cell is a point (spread, heavier, disturbance, distance): every body's mass and inertia x heavier x
U(1 - spread, 1 + spread), independently; Delta_m's amplitude disturbance x ``robustness.disturbance_amplitude``
with a drawn time shift; targets whose configuration lies ``inside`` the data's box, at its ``edge`` or
``beyond`` it (``robustness.bands``). The one-axis sweeps vary one axis with the others at
``robustness.nominal``; the heat map crosses two axes. A unit is one (cell, episode); every controller of
``controller.methods`` runs it (paired).

Common random numbers: episode e draws its plant's uniforms, its start and its disturbance phase from
[seed, MAP_STREAM, e, ...] whatever the cell, and its target from a stream of its own per placement, so
neighbouring cells differ by the cell's parameters, not by luck.

Besides the control metrics, each run reports the DEN's error along the way: ||Psi - J_g||_F / ||J_g||_F
every ``psi_every`` steps, against the *plant's* generalised Jacobian (what the reference layer needed) and
the nominal robot's (what the DEN was trained on).
"""
from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ffsr.config import DISTANCES, MAP_AXES, RobustnessSettings
from ffsr.metrics import reached as success_reached
from ffsr.references import EEPath
from ffsr.robot import N_BODIES, build_model, generalized_jacobian
from ffsr.sim import RobotVariation, plant_robot
from ffsr.studies.draws import TargetSampler, is_fixed
from ffsr.study.lockstep import ClosedLoop, LockstepRobot, outcome

if TYPE_CHECKING:
    from ffsr.cases import ControlSetup

log = logging.getLogger(__name__)
MAP_STREAM = 0x524D   # "RM"
METRICS = ("rmse", "isci", "final_error", "settling_time", "attitude_disturbance", "psi_error", "psi_error_nominal")


@dataclass(frozen=True)
class Cell:
    spread: float
    heavier: float
    disturbance: float
    distance: str

    @property
    def name(self) -> str:
        return f"spread={self.spread:g},heavier={self.heavier:g},disturbance={self.disturbance:g},distance={self.distance}"

    def value(self, axis: str):
        return getattr(self, axis)

    def moved(self, axis: str, value) -> "Cell":
        return Cell(**{**self.__dict__, axis: value if axis == "distance" else float(value)})


def nominal_cell(s: RobustnessSettings) -> Cell:
    n = s.nominal
    return Cell(float(n.spread), float(n.heavier), float(n.disturbance), n.distance)


def axis_values(s: RobustnessSettings, axis: str) -> list:
    values = getattr(s.axes, axis)
    return list(values) if axis == "distance" else [float(v) for v in values]


def sweep_cells(s: RobustnessSettings) -> list[tuple[str, Cell]]:
    """(axis, cell) of every one-axis sweep, in axis order; the nominal cell appears under each axis it is on."""
    base = nominal_cell(s)
    return [(axis, base.moved(axis, v)) for axis in MAP_AXES for v in axis_values(s, axis)]


def heatmap_cells(s: RobustnessSettings) -> list[Cell]:
    if not s.heatmap.episodes:
        return []
    a, b = s.heatmap.axes
    base = nominal_cell(s)
    return [base.moved(a, va).moved(b, vb) for va in axis_values(s, a) for vb in axis_values(s, b)]


def units(s: RobustnessSettings) -> list[tuple[Cell, int]]:
    """Every distinct (cell, episode) to run: the sweeps' cells x robustness.episodes, then the heat map's
    other cells x robustness.heatmap.episodes (a heat-map cell on a sweep reuses the sweep's episodes)."""
    out, seen = [], set()
    for cell, n in [(c, s.episodes) for _, c in sweep_cells(s)] + [(c, s.heatmap.episodes) for c in heatmap_cells(s)]:
        for e in range(n):
            if (cell, e) not in seen:
                seen.add((cell, e))
                out.append((cell, e))
    return out


@dataclass(frozen=True)
class MapDraw:
    """One unit's draw: the plant (body scales, disturbance), the start, the reference and where its target
    configuration lies (``offset``: its largest joint offset from sim.theta0 in units of the data's half-range)."""

    cell: Cell
    episode: int
    variation: RobotVariation
    theta0: np.ndarray
    kind: str
    path: tuple
    target_theta: np.ndarray
    sigma_min: float
    distance: float
    offset: float

    def reference(self) -> EEPath:
        return EEPath(*self.path)

    def columns(self) -> dict:
        v = self.variation
        cols = {"cell": self.cell.name, **{a: self.cell.value(a) for a in MAP_AXES}, "episode": self.episode,
                "kind": self.kind, "target_offset": self.offset, "target_distance": self.distance,
                "target_sigma_min": self.sigma_min, "disturbance_amplitude": v.disturbance_amplitude,
                "disturbance_phase": v.disturbance_phase}
        cols |= {f"mass_scale_{i}": float(x) for i, x in enumerate(v.mass_scales)}
        cols |= {f"inertia_scale_{i}": float(x) for i, x in enumerate(v.inertia_scales)}
        return cols


@dataclass
class RobustnessMap:
    """The study's declaration (``ffsr.study.runner.Study``): a unit is one (cell, episode)."""

    loop: ClosedLoop
    s: RobustnessSettings
    name: ClassVar[str] = "robustness"
    not_hashed: ClassVar[tuple[str, ...]] = ("success_level",)
    _samplers: dict = field(default_factory=dict, repr=False)
    _units: list | None = field(default=None, repr=False)

    @property
    def cells(self) -> list[tuple[Cell, int]]:
        """(cell, episode) of every unit."""
        if self._units is None:
            self._units = units(self.s)
        return self._units

    @property
    def units(self) -> int:
        return len(self.cells)

    def sampler(self, distance: str) -> TargetSampler:
        if distance not in self._samplers:
            lp = self.loop
            self._samplers[distance] = TargetSampler(lp.robot, lp.plant, lp.theta_range, self.s.targets,
                                                     tuple(getattr(self.s.bands, distance)))
        return self._samplers[distance]

    def draw(self, unit: int) -> MapDraw:
        return self.draw_cell(*self.cells[unit])

    def draw_cell(self, cell: Cell, e: int) -> MapDraw:
        """Episode e's draw in ``cell`` (the same uniforms in every cell: common random numbers)."""
        s, plant, seed = self.s, self.loop.plant, self.loop.seed
        rng = np.random.default_rng([seed, MAP_STREAM, e, 0])
        u_mass, u_inertia = rng.uniform(-1.0, 1.0, N_BODIES), rng.uniform(-1.0, 1.0, N_BODIES)
        phase = float(rng.uniform(*s.disturbance_phase))
        theta0 = plant.theta0 + rng.uniform(-1.0, 1.0, 6) * s.theta0_spread
        variation = RobotVariation(cell.heavier * (1.0 + cell.spread * u_mass),
                                   cell.heavier * (1.0 + cell.spread * u_inertia),
                                   cell.disturbance * s.disturbance_amplitude, phase)
        kind = "fixed" if is_fixed(e, s.targets.fixed_fraction) else "circle"
        target_rng = np.random.default_rng([seed, MAP_STREAM, e, 1, DISTANCES.index(cell.distance)])
        centre, a, b, omega, theta_t, sigma, dist = self.sampler(cell.distance).draw(target_rng, kind, theta0)
        offset = float(np.max(np.abs(theta_t - plant.theta0) / self.loop.theta_range))
        return MapDraw(cell, e, variation, theta0, kind, (centre, a, b, omega), theta_t, sigma, dist, offset)

    def rows(self, chunk: list[int]) -> dict[int, list[dict]]:
        """Rows of every controller on each unit of ``chunk``, all plants in lockstep."""
        return self.draw_rows({u: self.draw(u) for u in chunk})[0]

    def draw_rows(self, draws: dict, variants: list[tuple[str, str | None]] | None = None):
        """Rows of every (controller, controller.adapt) of ``variants`` (default: every controller, the run's
        adaptation) on each draw of ``draws`` (key -> MapDraw), all plants in lockstep; and the lockstep run with
        its jobs (key, controller, adapt)."""
        lp = self.loop
        pairs = variants or [(m, None) for m in lp.setup.specs]
        jobs = [(u, m, a) for u in draws for m, a in pairs]
        model = lp.setup.settings.model
        run = lp.lockstep([LockstepRobot(draws[u].variation, draws[u].theta0, draws[u].reference(), m, model, a)
                           for u, m, a in jobs], self.s.duration)
        plant_models = {u: build_model(plant_robot(lp.robot, lp.plant, d.variation.body_scales()))
                        for u, d in draws.items()}
        rows: dict = {u: [] for u in draws}
        for i, (u, method, adapt) in enumerate(jobs):
            metrics, reason = run.metrics(i, lp.plant.dt, self.s.success_window)
            if not reason:
                metrics["psi_error"], metrics["psi_error_nominal"] = psi_errors(lp.setup, plant_models[u],
                                                                                run.result.q_of(i), self.s.psi_every)
            else:
                log.warning("unit %d (%s, episode %d) %s failed: %s", u, draws[u].cell.name, draws[u].episode, method,
                            reason)
            row = {"unit": u, **draws[u].columns(), "method": method, "model": model,
                   **({"adapt": adapt} if variants else {})}
            reached = not reason and bool(success_reached(metrics["final_error"], self.s.success_tolerance))
            rows[u].append(row | outcome(metrics, METRICS, "success", reached, reason, run.wall_per_robot))
        return rows, run, jobs


def psi_errors(setup: ControlSetup, plant_model, q: np.ndarray, every: int) -> tuple[float, float]:
    """Mean ||Psi - J_g||_F / ||J_g||_F over a robot's configurations ``q`` (T, 13) every ``every`` steps, up to the
    first non-finite one: against the plant's J_g and against the nominal robot's."""
    nominal = build_model(setup.nominal)
    datas = plant_model.createData(), nominal.createData()
    errs = []
    for qk in q[::every]:
        if not np.all(np.isfinite(qk)):
            break
        psi = setup.jacobian.psi(qk[3:7], qk[7:])
        Js = generalized_jacobian(plant_model, datas[0], qk), generalized_jacobian(nominal, datas[1], qk)
        errs.append([np.linalg.norm(psi - J) / np.linalg.norm(J) for J in Js])
    if not errs:
        return float("nan"), float("nan")
    m = np.mean(errs, axis=0)
    return float(m[0]), float(m[1])
