"""What one Monte Carlo episode draws: the plant, the disturbance, the start and the EE reference.

Each episode has its own generator, seeded by [seed, MC_STREAM, episode], so a draw never depends on
which worker or shard runs it, nor on how many episodes there are. Every controller of the episode gets
the same draw (a paired design).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffsr.config import ConfigError, MCSettings, PlantSettings, RobotParams, TargetSettings
from ffsr.references import EEPath
from ffsr.robot import (
    N_BODIES,
    arm_reach,
    body_masses,
    build_model,
    ee_position,
    generalized_jacobian,
    neutral,
    shoulder_position,
)
from ffsr.sim import RobotVariation

MC_STREAM = 0x4D43   # "MC": keeps these streams apart from data generation's [seed, trajectory]
KINDS = ("fixed", "circle")


def is_fixed(episode: int, fixed_fraction: float) -> bool:
    """Episode ``episode`` gets a fixed point: exactly round-down(n f) of episodes 0..n-1, spread evenly."""
    return int(np.floor((episode + 1) * fixed_fraction + 1e-9)) > int(np.floor(episode * fixed_fraction + 1e-9))


@dataclass(frozen=True)
class EpisodeDraw:
    """Per-body scales (7,) base first; Delta_m's amplitude [N m] and time shift [s]; the start
    configuration [rad]; the reference p_ref(t) = target + axis_a cos(omega t) + axis_b sin(omega t) [m]
    and the configuration it was placed from (target_theta [rad], its sigma_min(J_g) [m/rad]); the
    distance of p_ref(0) from the start EE [m]."""

    episode: int
    mass_scales: np.ndarray
    inertia_scales: np.ndarray
    disturbance_amplitude: float
    disturbance_phase: float
    theta0: np.ndarray
    kind: str
    target: np.ndarray
    axis_a: np.ndarray
    axis_b: np.ndarray
    omega: float
    target_theta: np.ndarray
    sigma_min: float
    distance: float

    def path(self) -> EEPath:
        return EEPath(self.target, self.axis_a, self.axis_b, self.omega)

    def variation(self) -> RobotVariation:
        """This episode's plant as one robot of a batch (its body scales and disturbance)."""
        return RobotVariation(self.mass_scales, self.inertia_scales, self.disturbance_amplitude,
                              self.disturbance_phase)

    def total_mass_scale(self, robot: RobotParams) -> float:
        masses = body_masses(robot)
        return float(self.mass_scales @ masses / masses.sum())

    def columns(self, robot: RobotParams) -> dict:
        """Flat columns for episodes.parquet."""
        cols = {"episode": self.episode, "kind": self.kind, "total_mass_scale": self.total_mass_scale(robot),
                "disturbance_amplitude": self.disturbance_amplitude, "disturbance_phase": self.disturbance_phase,
                "target_distance": self.distance, "target_sigma_min": self.sigma_min,
                "radius": float(np.linalg.norm(self.axis_a)), "omega": self.omega}
        cols |= {f"mass_scale_{i}": float(v) for i, v in enumerate(self.mass_scales)}
        cols |= {f"inertia_scale_{i}": float(v) for i, v in enumerate(self.inertia_scales)}
        cols |= {f"theta0_{i + 1}": float(v) for i, v in enumerate(self.theta0)}
        cols |= {f"target_{a}": float(v) for a, v in zip("xyz", self.target)}
        return cols


class TargetSampler:
    """Rejection sampling of reference placements relative to the workspace the models were trained on: a
    target configuration around ``sim.theta0`` whose largest joint offset, in units of the data's half-range
    ``sim.excitation.theta_range``, lies in ``band`` = (lo, hi) (lo = 0: uniform in the box of half-width hi,
    the Monte Carlo study's ``box_fraction``; lo > 0: on a shell, e.g. at or beyond the data's edge), kept when
    sigma_min(J_g) there is above ``targets.sigma_min`` and the reference starts at a distance in
    ``targets.distance`` of the start EE and stays inside the arm's reach."""

    def __init__(self, robot: RobotParams, plant: PlantSettings, theta_range: np.ndarray, targets: TargetSettings,
                 band: tuple[float, float]):
        self.robot, self.centre, self.targets = robot, plant.theta0, targets
        self.band = (float(band[0]), float(band[1]))
        self.theta_range = np.asarray(theta_range, float)
        self.half_width = self.band[1] * self.theta_range
        self.model = build_model(robot)
        self.data = self.model.createData()
        self.reach = arm_reach(robot)

    def ee(self, theta: np.ndarray) -> np.ndarray:
        return ee_position(self.model, self.data, neutral(self.model, theta))

    def sigma_min(self, theta: np.ndarray) -> float:
        J = generalized_jacobian(self.model, self.data, neutral(self.model, theta))
        return float(np.linalg.svd(J, compute_uv=False)[-1])

    def configuration(self, rng: np.random.Generator) -> np.ndarray:
        """A target configuration in the band (module docstring)."""
        if self.band[0] == 0.0:
            return self.centre + rng.uniform(-1.0, 1.0, 6) * self.half_width
        u = rng.uniform(-1.0, 1.0, 6)
        j = rng.integers(6)
        u[j] = 1.0 if u[j] >= 0 else -1.0            # the largest offset, on the shell's radius
        return self.centre + rng.uniform(*self.band) * u * self.theta_range

    def draw(self, rng: np.random.Generator, kind: str, theta0: np.ndarray) -> tuple:
        t = self.targets
        start = self.ee(theta0)
        shoulder = shoulder_position(self.model, self.data, theta0)
        for _ in range(t.max_tries):
            theta = self.configuration(rng)
            sigma = self.sigma_min(theta)
            if sigma < t.sigma_min:
                continue
            centre = self.ee(theta)
            a = b = np.zeros(3)
            omega = 0.0
            if kind == "circle":
                a, b = _circle_axes(rng, rng.uniform(*t.radius))
                omega = t.omega
            p0 = centre + a
            dist = float(np.linalg.norm(p0 - start))
            if not t.distance[0] <= dist <= t.distance[1]:
                continue
            ring = centre + np.outer(np.cos(np.linspace(0, 2 * np.pi, 64)), a) + np.outer(
                np.sin(np.linspace(0, 2 * np.pi, 64)), b)
            if np.max(np.linalg.norm(ring - shoulder, axis=1)) > self.reach:
                continue
            return centre, a, b, omega, theta, sigma, dist
        raise ConfigError(f"{t.path}: no {kind} reference in {t.max_tries} tries had sigma_min(J_g) >= "
                          f"{t.sigma_min:g} m/rad and a start distance in [{t.distance[0]:g}, {t.distance[1]:g}] m "
                          f"(loosen {t.key('sigma_min')} or {t.key('distance')}, or raise {t.key('max_tries')})")


def _circle_axes(rng: np.random.Generator, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Two orthogonal vectors of length ``radius`` spanning a uniformly random plane."""
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    a = np.cross(n, rng.normal(size=3))
    a /= np.linalg.norm(a)
    return radius * a, radius * np.cross(n, a)


def draw_episode(sampler: TargetSampler, plant: PlantSettings, mc: MCSettings, seed: int, episode: int,
                 stream: int = MC_STREAM) -> EpisodeDraw:
    """Episode ``episode``'s draw from its own generator [seed, stream, episode]."""
    rng = np.random.default_rng([seed, stream, episode])
    d = mc.draws
    mass = rng.uniform(1.0 - d.mass_spread, 1.0 + d.mass_spread, N_BODIES)
    inertia = rng.uniform(1.0 - d.inertia_spread, 1.0 + d.inertia_spread, N_BODIES)
    amplitude = float(rng.uniform(*d.disturbance_amplitude))
    phase = float(rng.uniform(*d.disturbance_phase))
    theta0 = plant.theta0 + rng.uniform(-1.0, 1.0, 6) * d.theta0_spread
    kind = "fixed" if is_fixed(episode, mc.targets.fixed_fraction) else "circle"
    centre, a, b, omega, theta_t, sigma, dist = sampler.draw(rng, kind, theta0)
    return EpisodeDraw(episode, mass, inertia, amplitude, phase, theta0, kind, centre, a, b, omega, theta_t, sigma, dist)
