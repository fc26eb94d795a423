"""The error estimate of one solve without a second one: a linearised multiple-shooting correction
(Newton–Kantorovich a-posteriori estimate) from the superconvergent reconstruction.

The reported curve is the reconstruction (:mod:`ocp_elastica.reconstruction`): the Euler–Lagrange ODE
x' = f(x, ϱ̂, k) integrated across each interval from its mesh-point state x_i with the solve's constants k.
Let Φ_i(x_i, k) be that flow to the next mesh point. The exact elastica (x*_i, k*) satisfies the
multiple-shooting system F = 0: the jumps Φ_i(x_i, k) − x_{i+1} and the end rows g(x_0, x_N, k) of the
stationary model (boundary, closure, turning, holonomy and natural conditions, written once in
:mod:`ocp_elastica.models`), with the rotation gauge of a closed stationary solve. The correction
δ = −J⁺F (J the block-bidiagonal Jacobian; condensed to the start state and the constants, then a
minimum-norm least-squares solve, so that families of solutions stay solvable) estimates the error of the
mesh-point states and of the constants to first order; on a mesh too coarse for that, a few more Newton
steps on the same system follow. The flows take p(d + 1) order-8 steps per interval (p = 1, 2 or 4;
p = 1 the steps of the reported fields' reconstruction through the certificate grid, the same CasADi Function,
and its flows at the solve's point the reported curve's left limits, continued from the fields' own states on
that grid by one step per interval), each step over h/(p(d + 1)) as accurate
as an order-12 step over h (tests/test_field_accuracy.py), so that the jumps are the collocation's error and not
the integrator's; the correction is checked with the same flows. Each field's estimate is the largest difference at the
mesh points between the corrected (x_i + δx_i, k + δk) and the reported field (its curvature and Λ from the
Euler–Lagrange relation), and never below the certificate's deviation of that field (the reported field
against cvodes from the same start and constants, on the certificate's grid: what the reconstruction between
the mesh points adds); the energy's is the difference between the reported (collocation) energy and ½∫ϱκ² of
the corrected curve (its density a state of the flows that check the correction, so integrated to their order).
The correction is trusted when it removes the residual
(‖F(x + δ)‖ ≤ ‖F(x)‖/4, or at rounding level): else :func:`estimate` returns None and the caller falls back to
a second solve.

The least-squares solve drops the directions of the condensed system whose singular values lie below
:data:`SYMMETRY` of the largest (an exact discrete symmetry, at rounding level); where the problem's solutions
form a family (:func:`ocp_elastica.models.in_family`) also those below :data:`RCOND` (the family's
directions, which the discretisation lifts to 1e-12–1e-11). Elsewhere a direction between the two is a near-family
(e.g. a closed curve of nearly constant ϱ, whose start point nearly slides along it): it is kept, so the
estimate carries the error along it — the solve fixes a member only to about its residual over that singular
value — and :func:`weak_direction` names it for the refinement's failure message.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from . import equations as eq, referred
from .curves.modes import STATIONARY
from .models import in_family
from .reconstruction import DENSE_STEPS, interval_flows
from .transcription import remembered_end_rows

CONTRACTION = 0.25  # ‖F(x + δ)‖ / ‖F(x)‖ above which the linearisation is not trusted
ROUNDING = 1e-12  # a residual (scaled units) at this level is rounding, whatever the ratio …
ROUNDING_STATES = 64  # … or at this many ε·max|x̂| (θ̂ = 1257 of a 200-turn circle: its flows' residual stops
# at 3e-12 … 2e-11; below |x̂| ≈ 70, the shipped files' 11 turns, ROUNDING is the larger)
PIECES = (1, 2, 4)  # order-8 steps per interval of the flows tried, in units of d + 1 (the fields' chained steps)
RCOND = 1e-9  # singular values of the condensed system below this fraction of the largest: a family's directions
SYMMETRY = 1e-13  # … below this fraction: an exact discrete symmetry (rounding), dropped for every problem
NEWTON = 4  # Newton steps at most (a coarse mesh's error is beyond the linear regime)
SETTLED = 1e-4  # Newton steps stop once the residual is this fraction of the first
GAUGE_COMPONENT = {"a2": 1, "b2": 4}  # the packed constant that a closed stationary solve's rotation gauge fixes


EndRows = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, ...]]
"""g(x(0), x(1), k) → (g, ∂g/∂x(0), ∂g/∂x(1), ∂g/∂k) as arrays: :func:`_end_rows`."""


def _end_rows(solver, raw) -> EndRows:
    """g(x(0), x(1), k) of the stationary model of ``solver``'s problem (constants packed as the geometry's k,
    every component free: the rotation gauge is added separately), with its Jacobians; the branches of the end
    conditions are the solved curve's (the values of its end rows). A stationary solve of a planar curve built
    these rows (as SX Functions of the row values) in its transcription: they are evaluated from there
    (:func:`~ocp_elastica.transcription.remembered_end_rows`); else built here as a CasADi Function."""
    geometry = type(solver.geometry)(STATIONARY)
    model = geometry.model(solver.problem, solver.scale, None, (raw.X[:, 0], raw.xe), None)
    nx, nk = raw.nx, len(solver.scaled_constants)
    kit = (remembered_end_rows(model, solver.scheme, False) if model.ng == nk and not
           solver.geometry.mode.minimize else None)
    if kit is not None:
        values = np.asarray(model.boundary_params, dtype=float)

        def rows(x0, xe, k) -> tuple[np.ndarray, ...]:
            g, jac = kit(x0, xe, k, values)
            return g, jac[:, :nx], jac[:, nx:2 * nx], jac[:, 2 * nx:]

        return rows
    x0, xe, k = ca.SX.sym("x0", nx), ca.SX.sym("xe", nx), ca.SX.sym("k", nk)
    g = model.boundary(x0, xe, k, ca.DM(model.boundary_params))
    function = ca.Function("end_rows", [x0, xe, k], [g, ca.jacobian(g, x0), ca.jacobian(g, xe), ca.jacobian(g, k)])
    return lambda x0_, xe_, k_: tuple(np.asarray(v) for v in function(x0_, xe_, k_))


def _checked(solver, rows: EndRows, starts: np.ndarray, end: np.ndarray, k: np.ndarray, pieces: int
             ) -> tuple[float, float]:
    """(‖F‖∞ of the multiple-shooting system, the scaled energy B̂ = ∫½ϱ̂κ̂² dσ of the curve integrated from
    the states ``starts``) at mesh-point states (``starts``, ``end``) and constants ``k``, the flows integrated
    in ``pieces`` steps per interval, the energy density of the states that carry the tangent (θ, or T)
    integrated by the same flows."""
    flow, _, _, energy = interval_flows(solver.mesh, starts, solver.geometry.el_rhs, k, *solver.stiffness_data,
                                        pieces, False, DENSE_STEPS)
    following = np.concatenate([starts[:, 1:], end[:, None]], axis=1)
    g = np.asarray(rows(starts[:, 0], end, k)[0]).ravel()
    residual = float(max(np.max(np.abs(flow - following)), np.max(np.abs(g), initial=0.0)))
    return residual, float(np.sum(energy[list(solver.geometry.tangent_states)]))


def correction(solver, rows: EndRows | None = None) -> tuple[np.ndarray, np.ndarray, int] | None:
    """The linearised correction of a solved ``solver``'s mesh-point states and constants (scaled): (δ of the
    mesh-point states x_0 … x_N (nx × (N + 1)), δk, the integrator steps per interval whose flows it was checked
    with), or None when
    the linearisation does not remove the residual. The flows take ``p(d + 1)`` order-8 steps per interval (p in
    :data:`PIECES`), the correction checked with the same flows."""
    fix = _corrected(solver, rows)
    return None if fix is None else fix[:3]


def _corrected(solver, rows: EndRows | None = None, flow: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray, int, float] | None:
    """:func:`correction` and the scaled energy of the corrected curve, from the flows that checked it; ``flow``:
    the flows at the solve's point in d + 1 steps per interval (:func:`_solved_flow`) if already computed."""
    rows = _end_rows(solver, solver.trajectory) if rows is None else rows
    for p in PIECES:
        fix = _linearised(solver, rows, p * len(solver.grid.certificate_fractions()), flow if p == 1 else None)
        if fix is not None:
            return fix
    return None


def _solved_flow(solver) -> np.ndarray:
    """The flows (nx × N) across every interval from the solve's mesh-point states with its constants, in d + 1
    order-8 steps: the reported curve's left limits at the mesh points, chained through the certificate grid from
    the states the fields took there (:meth:`~ocp_elastica.trajectory.Trajectory.interval_ends`, from the
    geometry's starts, e.g. with a frame appended: the model's states are the leading rows), and the first flows
    of :func:`_linearised` with p = 1."""
    raw = solver.trajectory
    ends = raw.interval_ends(solver.geometry.el_rhs, np.asarray(solver.scaled_constants, dtype=float),
                             *solver.stiffness_data, solver.geometry.el_starts(raw))
    return ends[:raw.nx]


def _linearised(solver, rows: EndRows, pieces: int, flow: np.ndarray | None = None) -> tuple | None:
    """:func:`correction` with the flows in ``pieces`` steps per interval: Newton steps on the multiple-shooting
    system from the solve's point until the residual is :data:`SETTLED` of the first (at most :data:`NEWTON`; one
    on a mesh that resolves the curve), checked with the same flows: (δx, δk, ``pieces``, the scaled energy of
    the corrected curve from the checking flows), or None. ``flow``: the flows at the solve's point, if known."""
    raw, k0 = solver.trajectory, np.asarray(solver.scaled_constants, dtype=float)
    x0 = np.concatenate([raw.interval_starts(), raw.xe[:, None]], axis=1)
    x, k, before, after = x0, k0, None, np.inf
    rounding = max(ROUNDING, ROUNDING_STATES * np.finfo(float).eps * float(np.max(np.abs(x0))))
    for _ in range(NEWTON):
        step = _newton_step(solver, rows, x, k, pieces, flow)
        if step is None:
            return None
        dx, dk, residual = step
        flow = None
        before = residual if before is None else before
        x, k, previous = x + dx, k + dk, after
        after, energy = _checked(solver, rows, x[:, :-1], x[:, -1], k, pieces)
        if not np.isfinite(after):  # the corrected curve's flows overflow: far outside the linear regime
            return None
        if after <= max(SETTLED * before, rounding) or after > 0.1 * previous:  # settled, or stalled: the
            break  # flows in ``pieces`` steps are not accurate enough for more
    if not (after <= max(CONTRACTION * before, rounding)):
        return None
    return x - x0, k - k0, pieces, energy


def _condensed(solver, rows: EndRows, x: np.ndarray, k: np.ndarray, pieces: int, flow: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """The multiple-shooting system at the mesh-point states ``x`` (nx × (N + 1)) and constants ``k``, condensed
    to the start state and the constants: (the matrix, the right-hand side, M with δx_i = M_i (δx_0, δk, 1),
    ‖F‖∞); ``flow``: the flows from ``x`` in ``pieces`` steps, if known."""
    nx, nk, N = x.shape[0], len(k), x.shape[1] - 1
    if flow is None:
        flow = interval_flows(solver.mesh, x[:, :-1], solver.geometry.el_rhs, k, *solver.stiffness_data, pieces,
                              False, DENSE_STEPS)[0]
    _, A, B = interval_flows(solver.mesh, x[:, :-1], solver.geometry.el_rhs, k, *solver.stiffness_data)
    jumps = flow - x[:, 1:]
    # δx_{i+1} = A_i δx_i + B_i δk + r_i, condensed: δx_i = M_i (δx_0, δk, 1)
    M = np.zeros((N + 1, nx, nx + nk + 1))
    M[0, :, :nx] = np.eye(nx)
    with np.errstate(over="ignore", invalid="ignore"):  # far outside the linear regime the products overflow:
        for i in range(N):                               # a system that is not finite, which the callers refuse
            M[i + 1] = A[i] @ M[i]
            M[i + 1, :, nx:nx + nk] += B[i]
            M[i + 1, :, -1] += jumps[:, i]
    g, ga, gb, gk = (np.asarray(v) for v in rows(x[:, 0], x[:, -1], k))
    g = g.ravel()
    system = np.hstack([ga, gk]) + gb @ M[N][:, :-1]
    rhs = -(g + gb @ M[N][:, -1])
    gauge = solver.model.rotation_gauge
    if gauge in GAUGE_COMPONENT:  # the axis gauge of aligned open ends: the minimum-norm solve fixes that rotation
        row = np.zeros((1, nx + nk))
        row[0, nx + GAUGE_COMPONENT[gauge]] = 1.0
        system, rhs = np.vstack([system, row]), np.append(rhs, 0.0)
    residual = float(max(np.max(np.abs(jumps)), np.max(np.abs(g), initial=0.0)))
    return system, rhs, M, residual


def _cut(solver) -> float:
    """The singular values of the condensed system below this fraction of the largest are dropped: :data:`RCOND`
    where the problem's solutions form a family (:func:`~ocp_elastica.models.in_family`), else :data:`SYMMETRY`."""
    return RCOND if in_family(solver.problem.to_dict()) else SYMMETRY


def _newton_step(solver, rows: EndRows, x: np.ndarray, k: np.ndarray, pieces: int,
                 flow: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, float] | None:
    """The minimum-norm Gauss–Newton step −J⁺F of the multiple-shooting system at the mesh-point states ``x``
    (nx × (N + 1)) and constants ``k``, the singular values below :func:`_cut` dropped: (δx, δk, ‖F‖∞);
    ``flow``: the flows from ``x`` in ``pieces`` steps, if known. None when the condensed system is not finite
    (its products overflow: no linearisation to trust, where LAPACK's SVD would fail)."""
    system, rhs, M, residual = _condensed(solver, rows, x, k, pieces, flow)
    if not (np.all(np.isfinite(system)) and np.all(np.isfinite(rhs)) and np.all(np.isfinite(M))):
        return None
    z = np.linalg.lstsq(system, rhs, rcond=_cut(solver))[0]
    return (M @ np.append(z, 1.0)).T, z[x.shape[0]:], residual


def weak_direction(solver) -> float | None:
    """The smallest singular value of the condensed multiple-shooting system at a solved ``solver``'s point,
    relative to the largest, when it lies in [:data:`SYMMETRY`, :data:`RCOND`) and the problem is not in a
    family (a near-family, which the estimate keeps); else None."""
    if _cut(solver) == RCOND:
        return None
    raw = solver.trajectory
    x = np.concatenate([raw.interval_starts(), raw.xe[:, None]], axis=1)
    system = _condensed(solver, _end_rows(solver, raw), x, np.asarray(solver.scaled_constants, dtype=float),
                        len(solver.grid.certificate_fractions()))[0]
    if not np.all(np.isfinite(system)):
        return None
    s = np.linalg.svd(system, compute_uv=False)
    weak = s[(s >= SYMMETRY * s[0]) & (s < RCOND * s[0])] / s[0]
    return float(np.min(weak)) if weak.size else None


def _sides_stiffness(solver) -> np.ndarray:
    """ϱ at σ_0 … σ_{N−1}, σ_1 … σ_N (both sides of every mesh point, as :func:`_fields` takes its states)."""
    profile, L = solver.stiffness_data[0], solver.stiffness_data[1]
    return profile.evaluate(L * np.concatenate([solver.mesh[:-1], solver.mesh[1:]]))[0]


def _fields(solver, x: np.ndarray, k: np.ndarray, rho: np.ndarray) -> dict:
    """Position, tangent, curvature (n × ·), Λ (n × 1) (physical units) of the states ``x`` (nx × 2N, scaled)
    at σ_0 … σ_{N−1}, σ_1 … σ_N with the scaled constants ``k`` (curvature from the Euler–Lagrange relation),
    ϱ there (``rho``, :func:`_sides_stiffness`), and the physical a."""
    geometry, _, L, rs = solver.geometry, *solver.stiffness_data
    n = len(rho)
    slopes = eq.pointwise(geometry.el_rhs, x.T, rho / rs, np.broadcast_to(k, (n, len(k)))).T
    position, tangent, curvature = geometry.curve(x, slopes, L)
    a = np.asarray(k[:geometry.dimension]) * rs / L ** 2
    return {"position": position, "tangent": tangent, "curvature": curvature.reshape(n, -1), "rho": rho, "a": a,
            "Lambda": geometry.arc_multiplier(rho, curvature, a, tangent)[:, None]}


def estimate(solver, sol) -> dict[str, float] | None:
    """The error estimate of the solution ``sol`` of ``solver`` from its own mesh, one number per field as in
    :func:`ocp_elastica.refinement.difference` (position / L, tangent, curvature / max(max |κ|, 1/L),
    Λ / max(max ½ϱκ² + |a|, ϱ_ref/L²),
    each constant of ``sol.multipliers`` relative to ϱ_ref/L² (a) or ϱ_ref/L (b, c: referred to the curve's
    start point, :func:`ocp_elastica.referred.at_point`), energy relative to
    max(|B|, ϱ_ref/L)), or None when the linearised correction is not trusted (:func:`correction`)."""
    rows = _end_rows(solver, solver.trajectory)
    ends = _solved_flow(solver)
    fix = _corrected(solver, rows, ends)
    if fix is None:
        return None
    dx, dk, _, energy = fix
    raw, k = solver.trajectory, np.asarray(solver.scaled_constants, dtype=float)
    starts = raw.interval_starts()
    x = np.concatenate([starts, raw.xe[:, None]], axis=1)
    # the reported curve at both sides of every mesh point: its state there, and (from the left) ``ends``
    rho = _sides_stiffness(solver)
    now = _fields(solver, np.concatenate([starts, ends], axis=1), k, rho)
    corrected = _fields(solver, np.concatenate([x[:, :-1], x[:, 1:]], axis=1) + np.concatenate([dx[:, :-1], dx[:, 1:]],
                                                                                                 axis=1), k + dk, rho)
    L, rs = solver.problem.length, solver.scale.stiffness
    # curvature and Λ relative to their size, but at least 1/L and ϱ_ref/L² (a straight segment has κ = 0)
    scales = {"position": L, "tangent": 1.0,
              "curvature": max(np.max(np.linalg.norm(now["curvature"], axis=1)), 1.0 / L),
              "Lambda": max(np.max(0.5 * now["rho"] * np.sum(now["curvature"] ** 2, axis=1))
                            + float(np.linalg.norm(now["a"])), rs / L ** 2)}
    out = {key: float(np.max(np.linalg.norm(corrected[key] - now[key], axis=1)) / scale)
           for key, scale in scales.items()}
    dim = solver.geometry.dimension
    out["a"] = float(np.linalg.norm(dk[:dim]))
    for key in ("b", "c"):
        if key in sol.multipliers:
            size = int(np.size(sol.multipliers[key]))
            # referred to the curve's start point, so that where the file puts the origin does not enter
            was = referred.at_point(k[:dim] / L, k[dim:dim + size], now["position"][0])
            fixed = referred.at_point((k + dk)[:dim] / L, (k + dk)[dim:dim + size], corrected["position"][0])
            out[key] = float(np.linalg.norm(fixed - was))
    exact = energy * solver.scale.energy
    out["energy"] = abs(sol.energy - exact) / max(abs(exact), rs / L)
    return out
