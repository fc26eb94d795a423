"""The peer method of the benchmark: single shooting of the Euler–Lagrange ODE with a fixed-step RK4
integrator and Ipopt on the end-condition residual (the paper's approach, with a Newton-type optimiser).

The unknowns are the Euler–Lagrange constants (and the start angle where the start tangent is free); the
curve is one RK4 sweep over [0, L] from the gauge-fixed start. Nothing here re-writes an equation: the
right-hand sides and the energy density come from :mod:`ocp_elastica.equations`, ϱ(s) from the profile's
CasADi expression. The sweep is one SX function per step, ``mapaccum``-ed over ``steps`` steps, with the
energy ½∫ϱκ² as an extra quadrature state; Ipopt solves ``r(z) = 0`` as equality constraints when the
system is square and ``min ½|r(z)|²`` otherwise. The NLP's graph is MX, the mapped step stays one node
(not expanded to SX: that loses in total time, docs/design-measurements.md). Square systems use a limited-memory Hessian: with
as many rows as unknowns the Newton step J·Δz = −r does not depend on it.

Scaled variables as in the collocation (equations.py): σ = s/L, γ̂ = γ/L, ϱ̂ = ϱ/ϱ_ref, â = aL²/ϱ_ref,
b̂ = bL/ϱ_ref, ĉ = cL/ϱ_ref, B̂ = BL/ϱ_ref; :class:`ShootingResult` reports physical units.

Supported problems:

- planar closed, turning number k: γ(0) = 0, θ(0) = 0; unknowns (â₁, â₂, ĉ); residual γ̂(1) = 0,
  θ(1) = 2πk (square). With constant stiffness and k = 0 the start point slides freely along the curve; the
  gauge c = 0 starts the curve at an inflection point (unknowns â₁, â₂, least squares on the 3 rows).
- planar open with a given start position: unknowns (â₁, â₂, ĉ) and θ(0) if the start tangent is free;
  rows: the end position (or a = 0 where it is free), the end angle (or ϱκ = 0 where it is free), ϱκ(0) = 0
  at a free start tangent (square).
- spatial closed with prescribed holonomy h (stationary form): γ(0) = 0, T(0) = e₁, U(0) = e₂; unknowns
  (â, b̂) with the rotation gauge a₂ = 0 (or b₂ = 0 when a ∥ e₁, as the collocation). Of the 9 closure
  components γ̂(1) = 0, T(1) = e₁, U(1) = cos h·e₂ + sin h·e₃ only 5 are independent (|T|, |U|, ⟨T, U⟩ and
  μ = ⟨a×γ + b, T⟩ are conserved, NOTES.md), so the rows are the collocation model's: γ̂(1) = 0,
  ⟨T(1), e₁×b⟩ = 0 and ⟨U(1), −sin h·e₂ + cos h·e₃⟩ = 0 (square), with the branch T(1)·e₁ > 0,
  ⟨U(1), cos h·e₂ + sin h·e₃⟩ > 0 checked. RK4 conserves those invariants only to O(h⁴), so the dropped
  components close to that order (rather than least squares on all 9 rows: docs/design-measurements.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import equations as eq
from .scaling import Scaling
from .curves import geometry_for
from .curves.shooting import ShootingSetup as _Setup  # the set-up each geometry fills in
from .problem import Problem
from .status import Status, ipopt_converged, ipopt_tolerance
from .stiffness import Profile, make_profile, reference_stiffness

MAP_BASE = 100  # mapaccum unrolls its loop in blocks of this many steps
LSQ_GAP = 1e-3  # a least-squares point leaving a larger scaled closure gap is a local minimum, not a curve


@dataclass(frozen=True)
class ShootingResult:
    """Outcome of :func:`shoot`, physical units (those of the problem file).

    ``status``: "solved" (Ipopt converged, on the right branch and, for least squares, with a closure gap
    ≤ LSQ_GAP: the gap left is the O(h⁴) inconsistency of the discrete end conditions) or "not_converged";
    ``energy`` B = ½∫ϱκ² ds by the RK4
    quadrature state; ``s`` the RK4 grid (steps + 1 points on [0, L]) and ``position`` the curve there
    ((steps + 1) × dim); ``constants`` ``{"a": [a1, a2], "c": c, "theta0": θ(0)}`` (2-D, ϱκ = −⟨Ja, γ⟩ + c)
    or ``{"a": [3], "b": [3]}`` (3-D, ϱγ'' = (a×γ + b)×γ'); ``residual`` max |r| of the scaled end
    conditions at the returned point; ``iterations`` Ipopt iterations; ``build_seconds`` the time to build
    the RK4 map and the Ipopt solver, ``solve_seconds`` the Ipopt run."""

    status: str
    energy: float
    s: np.ndarray
    position: np.ndarray
    constants: dict
    residual: float
    iterations: int
    ipopt_status: str
    build_seconds: float
    solve_seconds: float


def shoot(problem: Problem, steps: int) -> ShootingResult:
    """Solve ``problem`` by RK4 single shooting with ``steps`` fixed steps of length L/steps."""
    t0 = time.perf_counter()
    setup, profile, scale = shooting_setup(problem)
    L = problem.length
    z = ca.MX.sym("z", len(setup.z0))
    start = ca.vertcat(setup.x0(z), 0)
    states = _rk4_map(setup, profile, scale, steps)(start, ca.DM(np.arange(steps) / steps).T,
                                                    ca.repmat(setup.k(z), 1, steps))
    trajectory = ca.horzcat(start, states)
    r = setup.residual(states[:setup.nx, -1], z)
    square = r.numel() == z.numel()
    nlp = {"x": z, "f": 0, "g": r} if square else {"x": z, "f": 0.5 * ca.dot(r, r)}
    tol = ipopt_tolerance(problem.solver["tol"])
    solver = ca.nlpsol("shooting", "ipopt", nlp, {
        "print_time": False,
        "ipopt": {"tol": tol, "constr_viol_tol": tol, "acceptable_tol": 10 * tol,
                  "max_iter": problem.solver["max_iter"], "print_level": 0, "sb": "yes",
                  # square: the Newton step solves J·Δz = −r whatever the Hessian, so none is computed
                  **({"hessian_approximation": "limited-memory"} if square else {})}})
    outputs = ca.Function("outputs", [z], [trajectory, r, setup.branch(states[:setup.nx, -1])])
    build_seconds = time.perf_counter() - t0

    t1 = time.perf_counter()
    result = solver(x0=setup.z0, **({"lbg": 0, "ubg": 0} if square else {}))
    solve_seconds = time.perf_counter() - t1
    stats = solver.stats()
    z_opt = np.asarray(result["x"]).ravel()
    X, res, branch = (np.asarray(v) for v in outputs(z_opt))
    status_ipopt = stats.get("return_status", "unknown")
    gap = float(np.max(np.abs(res)))
    converged = (ipopt_converged(stats) and bool(np.all(np.isfinite(X)))
                 and bool(np.all(branch > 0)) and (square or gap <= LSQ_GAP))
    pos = geometry_for(problem).position
    return ShootingResult(
        status=(Status.SOLVED if converged else Status.NOT_CONVERGED).value,
        energy=float(X[setup.nx, -1]) * scale.energy, s=np.linspace(0.0, L, steps + 1),
        position=X[pos, :].T * L, constants=setup.physical(z_opt), residual=gap,
        iterations=int(stats.get("iter_count", -1)), ipopt_status=status_ipopt,
        build_seconds=build_seconds, solve_seconds=solve_seconds)


def shooting_setup(problem: Problem) -> tuple[_Setup, Profile, Scaling]:
    """The scaled boundary-value problem of ``problem`` (states, unknown constants, start state, end rows),
    its stiffness profile and scales: shared by the RK4 shooting and the solve_bvp baseline."""
    profile = make_profile(problem.stiffness, problem.closed)
    scale = Scaling(problem.length, reference_stiffness(profile, problem.length))
    setup = geometry_for(problem).shooting_setup(problem, profile, scale)
    return setup, profile, scale


def _rk4_map(setup: _Setup, profile: Profile, scale: Scaling, steps: int) -> ca.Function:
    """(x(0), σ-row of step starts, constants repeated per step) ↦ the states (x, B̂) after each step,
    (nx + 1) × steps: one RK4 step of length 1/steps as an SX Function (MX for a table's B-spline), ``mapaccum``-ed over the steps.
    The last state is the energy quadrature B̂ = ∫½ϱ̂κ̂² dσ."""
    sym = profile.symbol
    x = sym.sym("x", setup.nx + 1)
    sigma = sym.sym("sigma")
    k = sym.sym("k", setup.nk)
    params = ca.DM(profile.params)

    def f(x, sigma):
        rho = profile.expression(scale.length * sigma, params) / scale.stiffness
        dx = setup.rhs(x[:setup.nx], rho, k)
        return ca.vertcat(dx, eq.energy_density(rho, setup.curvature_squared(dx)))

    h = 1.0 / steps
    k1 = f(x, sigma)
    k2 = f(x + 0.5 * h * k1, sigma + 0.5 * h)
    k3 = f(x + 0.5 * h * k2, sigma + 0.5 * h)
    k4 = f(x + h * k3, sigma + h)
    step = ca.Function("rk4_step", [x, sigma, k], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    return step.mapaccum("rk4", steps, 1, {"base": MAP_BASE})
