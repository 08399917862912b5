"""Rigid-body inertia tensors as plain numpy: what a physical inertia about a centre of mass must satisfy.

Kept apart from ``ffsr.robot`` (pinocchio) so that the settings schema can check the robot's parameters
without loading the dynamics library.
"""
from __future__ import annotations

import numpy as np


def inertia_matrix(I6) -> np.ndarray:
    """3x3 inertia tensor [kg m^2] from [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]."""
    ixx, iyy, izz, ixy, ixz, iyz = (float(x) for x in I6)
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def inertia_problem(I6) -> str | None:
    """Why [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] is not a physical inertia about a CM, or None when it is one:
    positive definite, and principal moments obeying the triangle inequality (a real mass distribution)."""
    eig = np.linalg.eigvalsh(inertia_matrix(I6))
    if eig.min() <= 0:
        return f"inertia must be positive definite, eigenvalues {eig}"
    if eig.max() > eig.sum() - eig.max() + 1e-12:
        return f"principal moments {eig} violate the triangle inequality"
    return None
