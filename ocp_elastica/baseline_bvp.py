"""The second peer method of the benchmark: scipy's ``solve_bvp`` (fourth-order Lobatto IIIA collocation with
an adaptive mesh and a damped Newton method) on the same scaled boundary-value problem as the RK4 shooting
(:func:`ocp_elastica.baseline.shooting_setup`).

The unknown functions are the Euler–Lagrange states and the energy quadrature B̂ = ∫½ϱ̂κ̂² dσ; the unknown
parameters are the Euler–Lagrange constants of the shooting set-up. Boundary conditions: the start state,
B̂(0) = 0 and the shooting's end rows. The right-hand side, its Jacobians and those of the boundary conditions
are CasADi Functions of :mod:`ocp_elastica.equations` (analytic Jacobians, as an expert would pose it), evaluated
on all mesh points at once. The first mesh holds ``nodes`` points of the curve shot from the start constants.

scipy is a benchmark-only dependency (the ``bench`` and ``test`` extras); it is imported when a run starts.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from . import equations as eq
from .baseline import ShootingResult, shooting_setup
from .curves import geometry_for
from .problem import Problem
from .status import Status

FIRST_NODES = 101


def _functions(problem: Problem, mu: float | None):
    """(state count, the set-up, scales, f with its Jacobians, the boundary rows with theirs, the branch test of
    y(1), the first-guess integrator) as CasADi Functions of the scaled problem; the boundary rows are the
    geometry's (:meth:`Geometry.bvp_setup`)."""
    setup, profile, scale = shooting_setup(problem)
    nx, rows, branch = geometry_for(problem).bvp_setup(setup, scale, mu)
    nz = len(setup.z0)
    sym = profile.symbol
    sigma, y, p = sym.sym("sigma"), sym.sym("y", nx + 1), sym.sym("p", nz)
    rho = profile.expression(scale.length * sigma, ca.DM(profile.params)) / scale.stiffness
    dx = setup.rhs(y[:nx], rho, setup.k(p))
    f = ca.vertcat(dx, eq.energy_density(rho, setup.curvature_squared(dx)))
    rhs = ca.Function("bvp_rhs", [sigma, y, p], [f, ca.jacobian(f, y), ca.jacobian(f, p)])
    ya, yb = sym.sym("ya", nx + 1), sym.sym("yb", nx + 1)
    g = rows(ya, yb, p)
    bc = ca.Function("bvp_bc", [ya, yb, p], [g, ca.jacobian(g, ya), ca.jacobian(g, yb), ca.jacobian(g, p)])
    shot = ca.integrator("bvp_guess", "cvodes", {"t": sigma, "x": y, "p": p, "ode": f}, 0.0,
                         np.linspace(0.0, 1.0, FIRST_NODES)[1:], {"abstol": 1e-10, "reltol": 1e-10})
    return nx, setup, scale, rhs, bc, branch, shot


def solve_bvp_baseline(problem: Problem, tol: float, mu: float | None = None,
                       max_nodes: int = 200000) -> ShootingResult:
    """Solve ``problem`` with ``scipy.integrate.solve_bvp`` at its tolerance ``tol`` (relative collocation
    residual, and the boundary rows to ``tol``). A closed space curve is posed as an expert would (NOTES.md):
    states (γ, T), no frame, and instead of the holonomy the conserved μ = ⟨b, e₁⟩ fixed to ``mu`` (physical
    units; default: the start constants' μ), which picks the same member of the family of closed curves.
    Returns the baseline result in physical units: ``s`` and
    ``position`` at solve_bvp's final mesh nodes, ``iterations`` its Newton iterations, ``ipopt_status`` its
    message (the field name is the shared result's)."""
    from scipy.integrate import solve_bvp

    t0 = time.perf_counter()
    nx, setup, scale, rhs, bc, branch_of, shot = _functions(problem, mu)
    nz = len(setup.z0)
    if bc.size1_out(0) != nx + 1 + nz:
        raise NotImplementedError(f"{problem.name}: solve_bvp needs as many boundary rows as states and "
                                  "constants; this shooting set-up is a least-squares one")
    start = np.append(np.asarray(ca.DM(setup.x0(ca.DM(setup.z0)))).ravel()[:nx], 0.0)
    grid = np.linspace(0.0, 1.0, FIRST_NODES)
    build_seconds = time.perf_counter() - t0

    def fun(x, y, p):
        return np.asarray(rhs(x[None, :], y, p)[0])

    def fun_jac(x, y, p):
        m = x.size
        _, jy, jp = rhs(x[None, :], y, p)
        return (np.asarray(jy).reshape(nx + 1, m, nx + 1).transpose(0, 2, 1),
                np.asarray(jp).reshape(nx + 1, m, nz).transpose(0, 2, 1))

    def bcs(ya, yb, p):
        return np.asarray(bc(ya, yb, p)[0]).ravel()

    def bc_jac(ya, yb, p):
        _, ja, jb, jp = bc(ya, yb, p)
        return np.asarray(ja), np.asarray(jb), np.asarray(jp)

    t1 = time.perf_counter()
    try:
        first = np.hstack([start[:, None], np.asarray(shot(x0=start, p=setup.z0)["xf"])])
    except RuntimeError:
        first = np.repeat(start[:, None], FIRST_NODES, axis=1)
    sol = solve_bvp(fun, bcs, grid, first, p=np.asarray(setup.z0, dtype=float), fun_jac=fun_jac, bc_jac=bc_jac,
                    tol=tol, bc_tol=tol, max_nodes=max_nodes)
    solve_seconds = time.perf_counter() - t1
    y_end = sol.y[:nx, -1]
    branch = branch_of(y_end)
    gap = float(np.max(np.abs(bcs(sol.y[:, 0], sol.y[:, -1], sol.p))))
    ok = sol.status == 0 and bool(np.all(np.isfinite(sol.y))) and bool(np.all(branch > 0))
    pos = geometry_for(problem).position
    return ShootingResult(
        status=(Status.SOLVED if ok else Status.NOT_CONVERGED).value, energy=float(sol.y[nx, -1]) * scale.energy,
        s=sol.x * scale.length, position=sol.y[pos, :].T * scale.length, constants=setup.physical(sol.p),
        residual=gap, iterations=int(sol.niter), ipopt_status=sol.message, build_seconds=build_seconds,
        solve_seconds=solve_seconds)
