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
steps on the same system follow. The flows take 2, 4 or 8 integrator steps per interval, so that the jumps
are the collocation's error and not the integrator's. Each field's estimate is the largest difference on the
certificate's grid between the reconstruction from the corrected (x_i + δx_i, k + δk) and the reported one
(never below the certificate's deviation of that field);
the energy's is the difference between the reported (collocation) energy and ½∫ϱκ² of the corrected
reconstruction by Gauss–Legendre quadrature. The correction is trusted when it removes the residual
(‖F(x + δ)‖ ≤ ‖F(x)‖/4, or at rounding level): else :func:`estimate` returns None and the caller falls back to
a second solve.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .curves.modes import STATIONARY
from .reconstruction import interval_flows, reconstruct
from .stiffness import reference_stiffness

CONTRACTION = 0.25  # ‖F(x + δ)‖ / ‖F(x)‖ above which the linearisation is not trusted
ROUNDING = 1e-13  # a residual (scaled units) at this level is rounding, whatever the ratio
PIECES = (2, 4, 8)  # integrator steps per interval of the flows tried (the reported fields take one)
RCOND = 1e-9
QUADRATURE = 2  # Gauss–Legendre points of the energy per interval, in units of d + 1
NEWTON = 4  # Newton steps at most (a coarse mesh's error is beyond the linear regime)  # singular values of the condensed system below this fraction of the largest: a family's directions
GAUGE_COMPONENT = {"a2": 1, "b2": 4}  # the packed constant that a closed stationary solve's rotation gauge fixes


def _end_rows(solver, raw) -> ca.Function:
    """g(x(0), x(1), k) of the stationary model of ``solver``'s problem (constants packed as the geometry's k,
    every component free: the rotation gauge is added separately), with its Jacobians, as a CasADi Function;
    the branches of the end conditions are the solved curve's."""
    geometry = type(solver.geometry)(STATIONARY)
    model = geometry.model(solver.problem, solver.scale, None, (raw.X[:, 0], raw.xe), None)
    nx, nk = raw.nx, len(solver.scaled_constants)
    x0, xe, k = ca.SX.sym("x0", nx), ca.SX.sym("xe", nx), ca.SX.sym("k", nk)
    g = model.boundary(x0, xe, k, ca.DM(model.boundary_params))
    return ca.Function("end_rows", [x0, xe, k], [g, ca.jacobian(g, x0), ca.jacobian(g, xe), ca.jacobian(g, k)])


def _residual(solver, rows: ca.Function, starts: np.ndarray, end: np.ndarray, k: np.ndarray, pieces: int) -> float:
    """‖F‖∞ of the multiple-shooting system at mesh-point states (``starts``, ``end``) and constants ``k``, the
    flows integrated in ``pieces`` steps per interval."""
    flow = interval_flows(solver.mesh, starts, solver.geometry.el_rhs, k, *solver.stiffness_data, pieces, False)[0]
    following = np.concatenate([starts[:, 1:], end[:, None]], axis=1)
    g = np.asarray(rows(starts[:, 0], end, k)[0]).ravel()
    return float(max(np.max(np.abs(flow - following)), np.max(np.abs(g), initial=0.0)))


def correction(solver) -> tuple[np.ndarray, np.ndarray, np.ndarray, int] | None:
    """The linearised correction of a solved ``solver``'s mesh-point states and constants (scaled): (δ of the
    interval starts (nx × N), δ of the end state (nx), δk, the integrator's steps per interval that resolve
    the flows), or None when the linearisation does not remove the residual. The flows take ``p`` steps per
    interval (p = 2, 4, …, :data:`MAX_PIECES`) and the correction is checked with 2p, so that the jumps are the
    collocation's and not the integrator's error."""
    rows = _end_rows(solver, solver.trajectory)
    for pieces in PIECES:
        fix = _linearised(solver, rows, pieces)
        if fix is not None:
            return fix
    return None


def _linearised(solver, rows: ca.Function, pieces: int) -> tuple | None:
    """:func:`correction` with the flows in ``pieces`` steps per interval: Newton steps on the multiple-shooting
    system from the solve's point until the residual is a hundredth of the first (at most :data:`NEWTON`; one
    on a mesh that resolves the curve), checked with ``2·pieces`` steps."""
    raw, k0 = solver.trajectory, np.asarray(solver.scaled_constants, dtype=float)
    starts0, end0 = raw.interval_starts(), raw.xe
    starts, end, k = starts0, end0, k0
    before = _residual(solver, rows, starts, end, k, 2 * pieces)
    for _ in range(NEWTON):
        d_starts, d_end, dk = _newton_step(solver, rows, starts, end, k, pieces)
        starts, end, k = starts + d_starts, end + d_end, k + dk
        after = _residual(solver, rows, starts, end, k, 2 * pieces)
        if after <= max(0.01 * before, ROUNDING):
            break
    if not (after <= max(CONTRACTION * before, ROUNDING)):
        return None
    return starts - starts0, end - end0, k - k0, 2 * pieces


def _newton_step(solver, rows: ca.Function, starts: np.ndarray, end: np.ndarray, k: np.ndarray, pieces: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The minimum-norm Gauss–Newton step −J⁺F of the multiple-shooting system at (``starts``, ``end``, ``k``)."""
    nx, nk, N = starts.shape[0], len(k), starts.shape[1]
    flow, A, B = interval_flows(solver.mesh, starts, solver.geometry.el_rhs, k, *solver.stiffness_data, pieces)
    jumps = flow - np.concatenate([starts[:, 1:], end[:, None]], axis=1)
    # δx_{i+1} = A_i δx_i + B_i δk + r_i, condensed: δx_i = M_i (δx_0, δk, 1)
    M = np.zeros((N + 1, nx, nx + nk + 1))
    M[0, :, :nx] = np.eye(nx)
    for i in range(N):
        M[i + 1] = A[i] @ M[i]
        M[i + 1, :, nx:nx + nk] += B[i]
        M[i + 1, :, -1] += jumps[:, i]
    g, ga, gb, gk = (np.asarray(v) for v in rows(starts[:, 0], end, k))
    g = g.ravel()
    system = np.hstack([ga, gk]) + gb @ M[N][:, :-1]
    rhs = -(g + gb @ M[N][:, -1])
    gauge = solver.model.rotation_gauge
    if gauge is not None:
        row = np.zeros((1, nx + nk))
        row[0, nx + GAUGE_COMPONENT[gauge]] = 1.0
        system, rhs = np.vstack([system, row]), np.append(rhs, 0.0)
    z = np.linalg.lstsq(system, rhs, rcond=RCOND)[0]
    delta = M @ np.append(z, 1.0)  # (N + 1) × nx
    return delta[:-1].T, delta[-1], z[nx:]


def _fields(solver, starts: np.ndarray, k: np.ndarray, sigma: np.ndarray, pieces: int) -> dict:
    """Position, tangent, curvature, Λ (physical units) of the reconstruction from ``starts`` with the scaled
    constants ``k`` at ``sigma`` (``pieces`` integrator steps from the interval's edge), and the physical a."""
    geometry, profile, L, rs = solver.geometry, *solver.stiffness_data
    values, slopes, _ = reconstruct(solver.mesh, starts, sigma, geometry.el_rhs, k, profile, L, rs, pieces)
    position, tangent, curvature = geometry.curve(values, slopes, L)
    rho = profile.evaluate(L * sigma)[0]
    a = np.asarray(k[:geometry.dimension]) * rs / L ** 2
    return {"position": position, "tangent": tangent, "curvature": curvature.reshape(len(sigma), -1), "rho": rho,
            "a": a, "Lambda": geometry.arc_multiplier(rho, curvature, a, tangent)[:, None]}


def _energy(solver, starts: np.ndarray, k: np.ndarray, pieces: int) -> float:
    """½∫ϱ|κ|² ds of the reconstruction from ``starts`` with ``k``: Gauss–Legendre with :data:`QUADRATURE`·(d + 1)
    points per interval (order 4(d + 1), beyond the mesh points' 2d for a smooth integrand, also on a coarse
    mesh)."""
    nodes, weights = np.polynomial.legendre.leggauss(QUADRATURE * (solver.grid.scheme.degree + 1))
    t, w = 0.5 * (nodes + 1.0), 0.5 * weights
    sigma = solver.grid.points_at(t)
    f = _fields(solver, starts, k, sigma, pieces)
    density = 0.5 * f["rho"] * np.sum(f["curvature"] ** 2, axis=1)
    L = solver.problem.length
    return float(L * np.sum((solver.grid.h[:, None] * w[None, :]).ravel() * density))


def estimate(solver, sol) -> dict[str, float] | None:
    """The error estimate of the solution ``sol`` of ``solver`` from its own mesh, one number per field as in
    :func:`ocp_elastica.refinement.difference` (position / L, tangent, curvature / max |κ|, Λ / (max ½ϱκ² + |a|),
    each constant of ``sol.multipliers`` relative to ϱ_ref/L² (a) or ϱ_ref/L (b, c), energy relative to
    max(|B|, ϱ_ref/L)), or None when the linearised correction is not trusted (:func:`correction`)."""
    fix = correction(solver)
    if fix is None:
        return None
    d_starts, _, dk, pieces = fix
    raw, k = solver.trajectory, np.asarray(solver.scaled_constants, dtype=float)
    starts = raw.interval_starts()
    sigma = solver.certificate_grid()
    # the reported fields (one step from the edge) against the corrected ones, integrated accurately
    now, corrected = _fields(solver, starts, k, sigma, 1), _fields(solver, starts + d_starts, k + dk, sigma, pieces)
    L = solver.problem.length
    scales = {"position": L, "tangent": 1.0,
              "curvature": max(np.max(np.linalg.norm(now["curvature"], axis=1)), 1e-300 / L),
              "Lambda": max(np.max(0.5 * now["rho"] * np.sum(now["curvature"] ** 2, axis=1))
                            + float(np.linalg.norm(now["a"])), 1e-300)}
    # never below the certificate's deviation (the reported field against cvodes from the same start and
    # constants): at the floor, where the reference integrations' own errors show
    deviation = solver.certificate.fields()
    out = {key: max(float(np.max(np.linalg.norm(corrected[key] - now[key], axis=1)) / scale), deviation.get(key, 0.0))
           for key, scale in scales.items()}
    offset = 0
    for key in ("a", "b", "c"):
        if key in sol.multipliers:
            size = int(np.size(sol.multipliers[key]))
            out[key] = float(np.linalg.norm(dk[offset:offset + size]))
            offset += size
    energy_scale = reference_stiffness(solver.profile, L) / L
    exact = _energy(solver, starts + d_starts, k + dk, pieces)
    out["energy"] = abs(sol.energy - exact) / max(abs(exact), energy_scale)
    return out
