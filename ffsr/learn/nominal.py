"""The model-based upper references of the closed-loop model ablation: the nominal robot's own input matrix and its
own generalized Jacobian.

z = x = [theta (rad), dtheta (rad/s)], no lifting, and over one period dT

    x(k+1) = A x(k) + B(x(k)) u(k),   A = [[I, dT I], [0, I]],   B(x) = [dT^2/2 I; dT I] H*(theta)^-1,

H* = Hm - Hbm' Hb^-1 Hbm the free-floating joint-space inertia of the *nominal* robot (``ffsr.robot``; the plant of
the studies is heavier and disturbed). It is the explicit model's one-step Taylor prediction under zero momentum
with the velocity-product forces left out (second order in the rates; no gravity in orbit), so its input matrix is
the physics' at the measured state: what a learned model's CB should be near. DK-FOSMC on it runs eq. 31 with an
exact (CB)^+; the MPCs freeze B(x(k)) over the horizon as for any state-dependent input matrix.

It is not learned: it uses the nominal robot that Exp-CTFOSMC uses, and no data (the period dT is the data's).

:class:`NominalJacobian` is the DEN's counterpart: Psi = J_g(Q, theta) of eq. 12 on the nominal robot at the measured
base attitude and joint angles (the DEN learns J_g of the data's plant, which is the nominal one). With it as
``controller.jacobian`` a closed loop runs on the physics' Jacobian wherever the arm goes, inside the data's box or
far outside it, so a run that fails on the DEN and not on it fails on the DEN's error there.
"""
from __future__ import annotations

import numpy as np

from ffsr.config import RobotParams

N_JOINTS = 6


class NominalInputModel:
    """A ``ffsr.interfaces.LiftedModel`` with the identity lift and the nominal robot's input matrix at each state.
    ``B`` is B(x) at ``theta_ref`` (the constant part the MPC is first built with)."""

    state_dependent_input = True

    def __init__(self, robot: RobotParams, dt: float, theta_ref: np.ndarray):
        self.robot, self.dt = robot, float(dt)
        n = N_JOINTS
        self.A = np.block([[np.eye(n), self.dt * np.eye(n)], [np.zeros((n, n)), np.eye(n)]])
        self.C = np.eye(2 * n)
        self._pin = None
        self.B = self.input_matrix(np.concatenate([theta_ref, np.zeros(n)]))

    @property
    def d(self) -> int:
        return 2 * N_JOINTS

    def lift(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x, float)

    def input_matrix(self, z: np.ndarray) -> np.ndarray:
        """B(x) (12, 6) [rad/(N m), rad/(s N m)] at the joint angles z[:6]."""
        from ffsr.robot import free_floating_inertia, neutral

        if self._pin is None:
            from ffsr.robot import build_model

            model = build_model(self.robot)
            self._pin = (model, model.createData())
        model, data = self._pin
        Minv = np.linalg.inv(free_floating_inertia(model, data, neutral(model, np.asarray(z[:N_JOINTS], float))))
        return np.vstack([0.5 * self.dt ** 2 * Minv, self.dt * Minv])

    def __getstate__(self):        # the pinocchio model is rebuilt where the model lands (a Monte Carlo worker)
        return {**self.__dict__, "_pin": None}


class NominalJacobian:
    """A ``ffsr.interfaces.JacobianModel``: the nominal robot's generalized Jacobian J_g (3, 6) [m/rad] at the base
    attitude ``quat`` (xyzw) and the joint angles ``theta`` [rad] (the base position does not enter it)."""

    def __init__(self, robot: RobotParams):
        self.robot = robot
        self._pin = None

    def psi(self, quat: np.ndarray, theta: np.ndarray) -> np.ndarray:
        from ffsr.robot import build_model, generalized_jacobian, neutral

        if self._pin is None:
            model = build_model(self.robot)
            self._pin = (model, model.createData())
        model, data = self._pin
        q = neutral(model, np.asarray(theta, float))
        q[3:7] = quat
        return generalized_jacobian(model, data, q)

    def __getstate__(self):
        return {**self.__dict__, "_pin": None}
