"""Optimal-control models of elastic curves, in scaled variables (σ = s/L ∈ [0, 1], γ̂ = γ/L, ϱ̂ = ϱ/ϱ_ref).

A model holds only what its problem needs: a planar problem uses the tangent angle and the position;
an open curve has no periodicity; a stationary model carries the constants of the Euler–Lagrange
equations as decision variables. The equations themselves come from :mod:`ocp_elastica.equations`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import casadi as ca
import numpy as np

from . import equations as eq
from .problem import Problem


@dataclass
class Model:
    """A collocation model: ``dynamics(x, u, ϱ̂, G)`` and ``cost(x, u, ϱ̂, G)`` on one point,
    ``boundary(x(0), x(1), G, pb)`` (= 0) and the values ``boundary_params`` of ``pb``.

    ``nx`` states, ``nu`` controls (one per collocation point), ``ng`` global constants.
    ``boundary_names`` label the boundary rows (for messages and multiplier recovery).
    """

    kind: str
    mode: str
    nx: int
    nu: int
    ng: int
    dynamics: Callable
    cost: Callable
    boundary: Callable
    boundary_params: np.ndarray
    boundary_names: list[str] = field(default_factory=list)

    @property
    def n_boundary_params(self) -> int:
        return len(self.boundary_params)


@dataclass(frozen=True)
class Scaling:
    """Reference scales: lengths by L, stiffness by ϱ_ref (mean of ϱ on [0, L])."""

    length: float
    stiffness: float

    @property
    def energy(self) -> float:
        """B = energy · B̂."""
        return self.stiffness / self.length


def _angle(v) -> float:
    return math.atan2(v[1], v[0])


def planar_model(problem: Problem, scale: Scaling, end_angle_guess: float | None = None) -> Model:
    """Planar model: states (θ, x̂, ŷ). ``minimize``: control κ̂, cost ½ϱ̂κ̂². ``stationary``: no control,
    κ̂ from the Euler–Lagrange equation with globals (â₁, â₂, ĉ).

    Closed curves: gauge γ(0) = 0, θ(0) = 0, closure γ(1) = 0, θ(1) = 2π·turning number.
    Open curves: prescribed positions/tangents as given; the end tangent's angle is taken on the branch
    nearest ``end_angle_guess`` (the initial guess's end angle). Stationary mode adds the natural conditions
    of the free ends (ϱκ = 0 at a free tangent, a = 0 where a position is free)."""
    stationary = problem.solver["mode"] == "stationary"
    L = scale.length

    def dynamics(x, u, rho, G):
        if stationary:
            return eq.planar_el_rhs(x, rho, G[0:2], G[2])
        return eq.planar_kinematics(x[0], u[0])

    def cost(x, u, rho, G):
        kappa = eq.planar_moment(x[1:3], G[0:2], G[2]) / rho if stationary else u[0]
        return eq.energy_density(rho, kappa ** 2)

    names: list[str] = []
    values: list[float] = []
    rows: list[Callable] = []

    def add(name: str, value: float, row: Callable) -> None:
        names.append(name); values.append(value); rows.append(row)

    if problem.closed:
        k = problem.curve["turning_number"]
        add("start.theta", 0.0, lambda x0, xe, G: x0[0])
        add("start.x", 0.0, lambda x0, xe, G: x0[1])
        add("start.y", 0.0, lambda x0, xe, G: x0[2])
        add("closure.theta", 2 * math.pi * k, lambda x0, xe, G: xe[0] - x0[0])
        add("closure.x", 0.0, lambda x0, xe, G: xe[1] - x0[1])
        add("closure.y", 0.0, lambda x0, xe, G: xe[2] - x0[2])
    else:
        start, end = problem.ends["start"], problem.ends["end"]
        for which, sel in (("start", lambda x0, xe: x0), ("end", lambda x0, xe: xe)):
            e = problem.ends[which]
            if e["position"] is not None:
                add(f"{which}.x", e["position"][0] / L, lambda x0, xe, G, sel=sel: sel(x0, xe)[1])
                add(f"{which}.y", e["position"][1] / L, lambda x0, xe, G, sel=sel: sel(x0, xe)[2])
        if start["tangent"] is not None:
            add("start.theta", _angle(start["tangent"]), lambda x0, xe, G: x0[0])
        if end["tangent"] is not None:
            target = _angle(end["tangent"])
            if end_angle_guess is not None:
                target += 2 * math.pi * round((end_angle_guess - target) / (2 * math.pi))
            add("end.theta", target, lambda x0, xe, G: xe[0])
        if stationary:
            for which, sel in (("start", lambda x0, xe: x0), ("end", lambda x0, xe: xe)):
                if problem.ends[which]["tangent"] is None:
                    add(f"{which}.moment", 0.0, lambda x0, xe, G, sel=sel: eq.planar_moment(sel(x0, xe)[1:3], G[0:2], G[2]))
            if start["position"] is None or end["position"] is None:
                add("force.a1", 0.0, lambda x0, xe, G: G[0])
                add("force.a2", 0.0, lambda x0, xe, G: G[1])

    def boundary(x0, xe, G, pb):
        return ca.vertcat(*[row(x0, xe, G) - pb[i] for i, row in enumerate(rows)])

    return Model("planar", problem.solver["mode"], 3, 0 if stationary else 1, 3 if stationary else 0,
                 dynamics, cost, boundary, np.array(values, dtype=float), names)
