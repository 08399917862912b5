"""The contracts the plant, the closed loop, the controllers and the learned models share.

The plant (:class:`Plant`, e.g. ``ffsr.sim.Simulator``) steps a batch of B robots and reports a
:class:`Measurement` whose arrays are (B, n). Controllers and references are written for *one* robot:
they see ``measurement.robot(b)``, whose arrays are (n,), and return a torque (6,) or a
:class:`ReferenceSample` of one robot. ``ffsr.episode.run_episode`` does the splitting, so no
controller unwraps a batch by hand.

Models: a :class:`LiftedModel` is what the lifted-linear controllers consume (z = lift(x), z+ = A z +
B u, x = C z); a :class:`JacobianModel` is the reference layer's Psi (the DEN). A model whose input
matrix depends on the state says so with ``state_dependent_input`` and gives B at a state through
``input_matrix(z)``; the MPCs then freeze B(z_k) over their horizon.
"""
from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Protocol, runtime_checkable

import numpy as np


class NumericalFault(ArithmeticError):
    """A NaN or Inf in the loop (plant state, a network output, QP data, a torque): the episode stops here."""


@dataclass(frozen=True)
class Measurement:
    """What a real robot's sensors report at time t [s]: arrays (B, n) for a batch of B robots, (n,) for one.

    theta (6) [rad], dtheta (6) [rad/s]: joint encoders.
    base_position (3) [m], base_quat (4) (xyzw, base to world): base pose in the world frame.
    base_velocity (3) [m/s], base_omega (3) [rad/s]: base CM twist in the world frame.
    ee (3) [m]: end-effector position in the world frame.
    """

    t: float
    theta: np.ndarray
    dtheta: np.ndarray
    base_position: np.ndarray
    base_quat: np.ndarray
    base_velocity: np.ndarray
    base_omega: np.ndarray
    ee: np.ndarray

    @property
    def batch(self) -> int:
        """Robots in the measurement (a single robot's measurement has none: ValueError)."""
        if self.theta.ndim != 2:
            raise ValueError("a single robot's measurement has no batch axis")
        return self.theta.shape[0]

    def robot(self, b: int) -> "Measurement":
        """Robot b's measurement, arrays (n,) (views, no copy)."""
        return Measurement(self.t, self.theta[b], self.dtheta[b], self.base_position[b], self.base_quat[b],
                           self.base_velocity[b], self.base_omega[b], self.ee[b])

    @property
    def q(self) -> np.ndarray:
        """Pinocchio configuration(s) [base position, quaternion xyzw, theta] (13) for a nominal model."""
        return np.concatenate([self.base_position, self.base_quat, self.theta], axis=-1)

    @property
    def x(self) -> np.ndarray:
        """Joint state [theta (rad), dtheta (rad/s)] (12), the lifted models' x."""
        return np.concatenate([self.theta, self.dtheta], axis=-1)


SENSORS = tuple(f.name for f in fields(Measurement) if f.name != "t")


@dataclass(frozen=True)
class ReferenceSample:
    """What one robot tracks at one step: EE position p (3,) [m, world] and/or joint rates dtheta (6,) [rad/s]."""

    p: np.ndarray | None = None
    dtheta: np.ndarray | None = None


class Reference(Protocol):
    """One robot's reference; it may depend on the measurement (e.g. a workspace guard). Sampled once per step."""

    def reset(self, measurement: Measurement) -> None: ...

    def sample(self, measurement: Measurement) -> ReferenceSample: ...


class Controller(Protocol):
    """One robot's controller: ``reset`` once with the first measurement and reference, then ``step`` once per
    control period. It is built from the nominal robot and the learned models, never from the plant."""

    def reset(self, measurement: Measurement, reference: ReferenceSample) -> None: ...

    def step(self, measurement: Measurement, reference: ReferenceSample) -> np.ndarray:
        """Commanded torque (6,) [N m]; the caller copies it (a controller may hand out a buffer it reuses)."""
        ...


@dataclass(frozen=True)
class PlantDiagnostics:
    """Ground truth a simulated plant can report beside its sensors (none of it reaches a controller):
    momentum (B, 6) (linear [N s], angular [N m s], world) and the joint disturbance (B, 6) [N m] at t."""

    momentum: np.ndarray
    disturbance: np.ndarray


class Plant(Protocol):
    """A batch of B robots: ``measure()`` reports the sensors, ``step(u (B, 6))`` holds the torque for one control
    period ``dt`` [s] and returns the torque actually applied (after saturation). ``diagnostics()`` is optional."""

    @property
    def dt(self) -> float: ...

    @property
    def batch(self) -> int: ...

    def measure(self) -> Measurement: ...

    def step(self, u: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class Diagnosed(Protocol):
    """A plant that also reports :class:`PlantDiagnostics` (the simulator does; hardware would not)."""

    def diagnostics(self) -> PlantDiagnostics: ...


@runtime_checkable
class LiftedModel(Protocol):
    """z = lift(x) (d,) of x = [theta, dtheta] (rad, rad/s); z+ = A z + B u with u [N m]; x = C z.

    A (d, d), B (d, 6), C (12, d). ``input_matrix(z)`` is the input matrix at state z: B itself for the
    paper's model (``state_dependent_input`` False); for a model with a state-dependent input matrix, B(z)
    (and ``B`` is its constant part).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    state_dependent_input: bool

    @property
    def d(self) -> int: ...

    def lift(self, x: np.ndarray) -> np.ndarray: ...

    def input_matrix(self, z: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class JacobianModel(Protocol):
    """Psi(Q, theta) (3, 6) [m/rad]: joint rates to EE velocity, world frame (the DEN's eq. 15)."""

    def psi(self, quat: np.ndarray, theta: np.ndarray) -> np.ndarray: ...
