"""The data-generation controller: a proportional joint-velocity loop on the nominal model.

u = H*(theta) (dtheta_d - dtheta) / time_constant, where H* = Hm - Hbm^T Hb^-1 Hbm is the *nominal*
free-floating joint-space inertia, so every joint has the same closed-loop pole
1 - dt / time_constant at the zero-order hold whatever its inertia (0.01 to 1 kg m^2 here). A uniform
gain would not do: 10 N m s/rad puts joint 6 at pole -9 (docs/simulator.md).
"""
from __future__ import annotations

import numpy as np

from ffsr.config import ConfigError, RobotParams, VelocityLoopSettings
from ffsr.interfaces import Measurement, ReferenceSample
from ffsr.robot import build_model, free_floating_inertia


class VelocityLoop:
    """Tracks the joint-rate reference ``reference.dtheta`` (6,) [rad/s] of one robot; stateless."""

    def __init__(self, nominal: RobotParams, settings: VelocityLoopSettings, dt: float):
        if settings.time_constant < 2 * dt:
            raise ConfigError(f"{settings.key('time_constant')}: must be >= 2 sim.dt ({2 * dt:g} s) for a "
                              f"stable loop at the zero-order hold, got {settings.time_constant}")
        self.time_constant = settings.time_constant
        self._model = build_model(nominal)
        self._data = self._model.createData()

    def reset(self, measurement: Measurement, reference: ReferenceSample) -> None:
        pass

    def step(self, measurement: Measurement, reference: ReferenceSample) -> np.ndarray:
        H = free_floating_inertia(self._model, self._data, measurement.q)
        return H @ (reference.dtheta - measurement.dtheta) / self.time_constant
