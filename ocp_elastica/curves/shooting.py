"""The single-shooting problem of the baselines (RK4 shooting, scipy's solve_bvp) as one small record that each
geometry fills in (``Geometry.shooting_setup``), and the rotation about e₁ that puts constants into the closed
space curves' rotation gauge."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np


@dataclass
class ShootingSetup:
    """One shooting problem in scaled variables: ``nx`` states and ``nk`` constants of ``rhs(x, ϱ̂, k)``
    (κ̂² from the state derivative by ``curvature_squared``), the start value ``z0`` of the unknowns z, the ODE
    constants ``k(z)`` and start state ``x0(z)`` (symbolic), the residual ``residual(x(1), z)`` and ``physical(z)``,
    the constants in physical units (numeric z); ``branch(x(1))`` must be > 0 at a solution (it picks the
    branch of end conditions imposed through fewer rows than components)."""

    nx: int
    nk: int
    rhs: Callable
    curvature_squared: Callable
    z0: np.ndarray
    k: Callable
    x0: Callable
    residual: Callable
    physical: Callable
    branch: Callable = lambda xe: ca.DM.ones(1)


def rotation_about_e1(vec: np.ndarray) -> np.ndarray:
    """The rotation R about e₁ with (R·vec)₂ = 0 and (R·vec)₃ ≥ 0: turns ``vec`` into the e₁e₃ half-plane
    (the rotation gauge a₂ = 0 or b₂ = 0 of closed space curves)."""
    alpha = math.atan2(vec[1], vec[2])
    c, s = math.cos(alpha), math.sin(alpha)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
