"""TFO-MPC (eqs. 24-28), the paper's method: the lifted-linear MPC on the TFO variable

    s(k+i|k) = e(k+i|k) + xi D^(alpha-1)[e(k+i-1)]^lambda.

The fractional term is nonlinear in the future errors; ``controller.fractional_horizon`` says how it
enters the QP:
- ``frozen``: c_i = xi D^(alpha-1)[e(k)]^lambda for every i. This is exact for i = 1 (it needs only
  e(k), e(k-1), ..., all known at step k) and holds that value for i >= 2.
- ``fixed_point``: c_i = xi D^(alpha-1)[e(k+i-1|k)]^lambda with the predicted errors of the last plan
  (the previous step's, shifted, on the first solve), re-solved ``fixed_point_iterations`` times.
"""
from __future__ import annotations

from typing import Literal

import numpy as np

from ffsr.config import AdaptSettings, ControllerGroup, FractionalSettings, MPCSettings
from ffsr.control.gl import TFOTerms
from ffsr.control.mpc import KoopmanMPC
from ffsr.schema import Int, param


class TFOMPCSettings(ControllerGroup):
    """TFO-MPC's own: how the fractional term enters the QP over the horizon (docs/control.md)."""

    fractional_horizon: Literal["frozen", "fixed_point"] = param(
        doc="fractional term over the horizon frozen at its known value, or re-evaluated on the previous plan's "
            "predicted errors")
    fixed_point_iterations: Int = param(ge=1, doc="QP solves per step with fractional_horizon=fixed_point")


class TFOMPC(KoopmanMPC):
    def __init__(self, reference, model, mpc: MPCSettings, fractional: FractionalSettings, own: TFOMPCSettings,
                 dt: float, u_max: float, adapt: AdaptSettings | None = None, backend: str = "numpy"):
        self.tfo = TFOTerms(fractional, dt)
        self.own = own
        super().__init__(reference, model, mpc, dt, u_max, adapt, backend)

    def compile(self):
        """The compiled step of the frozen horizon (the fixed-point one stays the numpy step)."""
        from ffsr.control.backends import compiled

        kernels = compiled()

        t = super().compile() if self.own.fractional_horizon == "frozen" else None
        if t is not None:
            t.set(kernels.T_TFO, 1)
            t.fractional(self.tfo)
        return t

    def reset(self, measurement, reference) -> None:
        super().reset(measurement, reference)
        self.tfo.reset()
        if self.compiled is not None:
            self.compiled.ring(self.tfo)

    def compiled_step(self, m, reference) -> np.ndarray:
        u = super().compiled_step(m, reference)
        self.compiled.sync(self.tfo)          # the numpy memory stays the compiled one's
        return u

    def offsets(self, x_d: np.ndarray, z0: np.ndarray, plan: np.ndarray) -> np.ndarray:
        """(Np, 12) c_i of the fixed-point reading, from the errors predicted by ``plan``."""
        e_future = x_d - self.mpc.predict(z0, plan)[:-1]        # e(k+1|k) .. e(k+Np-1|k)
        return self.tfo.ahead(e_future)                          # c_1 .. c_Np

    def targets(self, x_d: np.ndarray, e: np.ndarray, z0: np.ndarray) -> np.ndarray:
        self.tfo.push(e)
        if self.own.fractional_horizon == "frozen":
            return x_d + self.tfo.current()
        return x_d + self.offsets(x_d, z0, self.layout.shifted(self.plan))

    def refine(self, z0: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        if self.own.fractional_horizon == "fixed_point":
            for _ in range(self.own.fixed_point_iterations - 1):
                self.plan = self.solve(z0, x_d + self.offsets(x_d, z0, self.plan))
        return self.plan
