"""Superconvergent reconstruction of a solved curve: the Euler–Lagrange ODE re-integrated across each mesh
interval from its mesh-point state, with the solve's constants.

Gauss–Legendre mesh-point states and the recovered constants converge as h^(2d) (Radau h^(2d−1)), the interior
of the collocation polynomials only as h^(d+1) and their derivatives as h^d. Integrating the ODE
x' = f(x, ϱ̂(σ), k) from the state at the left edge of the interval holding σ to σ gives every field (position,
tangent, and the curvature from the Euler–Lagrange relation itself: ϱκ = −⟨Ja, γ⟩ + c in 2-D, condition 3 in
3-D) to the order of the mesh-point values, at any σ. The integrator is one Gragg–Bulirsch–Stoer step per
point (modified midpoint rule with the substeps :data:`STEPS`, Aitken–Neville extrapolation in h²: order
2·len(STEPS)), built once per right-hand side and stiffness kind as a CasADi Function of one point and mapped
over all points. ϱ̂ at the substeps (the fractions :data:`FRACTIONS` of each step) is part of that Function for
the analytic profiles (its parameters an input) and evaluated by the profile beforehand for tables (a
B-spline, MX only).
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache
from typing import Callable

import casadi as ca
import numpy as np

from .equations import batch, energy_density
from .stiffness import Profile

STEPS = (2, 4, 6, 8, 10, 12)  # midpoint substeps of the extrapolation levels: order 12
SENSITIVITY_STEPS = (2, 4, 6)  # order 6: the sensitivities of a Newton step need not be as accurate as the flow
FRACTIONS = tuple(float(f) for f in sorted({Fraction(m, n) for n in STEPS for m in range(n + 1)}))


@lru_cache(maxsize=None)
def _rhs_function(rhs: Callable, nx: int, nk: int, energy: bool) -> ca.Function:
    """rhs(x, ϱ̂, k) as an SX Function of one point (called on symbols it inlines the expression graph in C++,
    far cheaper than rebuilding it in Python at every substep of a step); with ``energy`` of the state
    (x, w) (2·nx), w' = energy_density(ϱ̂, x'ᵢ²) for every state i."""
    x, rho, k = ca.SX.sym("x", nx), ca.SX.sym("rho"), ca.SX.sym("k", nk)
    slope = rhs(x, rho, k)
    if not energy:
        return ca.Function("el_rhs", [x, rho, k], [slope])
    w = ca.SX.sym("w", nx)
    return ca.Function("el_rhs_energy", [ca.vertcat(x, w), rho, k], [ca.vertcat(slope, energy_density(rho, slope ** 2))])


@lru_cache(maxsize=None)
def _profile_function(kind: str, n_params: int) -> ca.Function:
    """ϱ̂(σ) = ϱ(Lσ)/ϱ_ref of an analytic profile ``kind`` as an SX Function of (σ, q = (its parameters, L,
    ϱ_ref))."""
    s, q = ca.SX.sym("s"), ca.SX.sym("q", n_params + 2)
    shape = Profile(kind, (0.0,) * n_params)
    return ca.Function("rho_hat", [s, q], [shape.expression(q[n_params] * s, q[:n_params]) / q[n_params + 1]])


@lru_cache(maxsize=None)
def _step_function(rhs: Callable, nx: int, nk: int, kind: str | None, n_params: int,
                   steps: tuple[int, ...] = STEPS, energy: bool = True) -> ca.Function:
    """One Gragg–Bulirsch–Stoer step of x' = rhs(x, ϱ̂, k) from x0 at σ0 over H for one point. Inputs (x0, σ0,
    H, k, q), outputs (x(σ0 + H), x'(σ0 + H), |last extrapolation correction of x|∞ and, with ``energy``,
    w = ∫ energy_density(ϱ̂, x'ᵢ²) dσ over the step for every state i (nx): quadrature states of the same
    step, so of its order, from which the error estimate sums the bending energy ∫½ϱ̂κ̂² of the states that
    carry the tangent). With an analytic profile ``kind``, q = (its parameters, L, ϱ_ref) and ϱ̂(σ) =
    ϱ(Lσ)/ϱ_ref is computed inside; with ``kind`` None, q = ϱ̂ at σ0 + H·FRACTIONS. ``steps``: the midpoint
    substeps of the extrapolation levels (a subset of :data:`STEPS`; order 2·len(steps))."""
    x0, s0, H, k = ca.SX.sym("x0", nx), ca.SX.sym("s0"), ca.SX.sym("H"), ca.SX.sym("k", nk)
    f = _rhs_function(rhs, nx, nk, energy)
    needed = sorted({Fraction(m, n) for n in steps for m in range(n + 1)})
    if kind is None:
        q = ca.SX.sym("rho", len(FRACTIONS))
        rho = {float(t): q[FRACTIONS.index(float(t))] for t in needed}
    else:
        q = ca.SX.sym("q", n_params + 2)
        profile = _profile_function(kind, n_params)
        rho = {float(t): profile(s0 + float(t) * H, q) for t in needed}
    z0 = ca.vertcat(x0, ca.SX.zeros(nx)) if energy else x0  # the quadrature states start at 0
    f0 = f(z0, rho[0.0], k)
    table: list = []
    for j, n in enumerate(steps):
        h = H / n
        previous, current = z0, z0 + h * f0
        for m in range(1, n):
            previous, current = current, previous + 2 * h * f(current, rho[float(Fraction(m, n))], k)
        row = [0.5 * (current + previous + h * f(current, rho[1.0], k))]
        for i in range(j):  # Aitken–Neville in h²
            ratio = (n / steps[j - i - 1]) ** 2
            row.append(row[i] + (row[i] - table[i]) / (ratio - 1.0))
        table = row
    x, correction = table[-1][:nx], ca.mmax(ca.fabs(table[-1][:nx] - table[-2][:nx]))
    return ca.Function("gbs_step", [x0, s0, H, k, q],
                       [x, f(table[-1], rho[1.0], k)[:nx], correction, *([table[-1][nx:]] if energy else [])])


def _mapped_inputs(F_of: Callable, left: np.ndarray, H: np.ndarray, nx: int, constants: np.ndarray,
                   profile: Profile, length: float, stiffness_scale: float) -> tuple[ca.Function, np.ndarray]:
    """(the one-point Function ``F_of(nx, nk, kind, n_params)`` for this profile, its stiffness input q (· × n))
    of the steps from ``left`` over ``H`` (σ, n each): ϱ̂ at the substeps for a table, else the profile's
    parameters with L and ϱ_ref."""
    n = len(left)
    if profile.kind == "table":
        q = profile.evaluate(length * (left[None, :] + np.asarray(FRACTIONS)[:, None] * H[None, :]))[0]
        return F_of(nx, len(constants), None, 0), q / stiffness_scale
    q = np.tile(np.array([*profile.params, length, stiffness_scale])[:, None], (1, n))
    return F_of(nx, len(constants), profile.kind, len(profile.params)), q


def reconstruct(edges: np.ndarray, starts: np.ndarray, sigma: np.ndarray, rhs: Callable, constants: np.ndarray,
                profile: Profile, length: float, stiffness_scale: float, pieces: int = 1
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Euler–Lagrange states at ``sigma`` integrated from the left edge of each point's interval.

    ``edges``: the mesh (σ, N + 1 values); ``starts``: the scaled states at the left edges (nx × N);
    ``rhs(state, ϱ̂, k)``: the packed Euler–Lagrange right-hand side of :mod:`ocp_elastica.equations`;
    ``constants``: the packed scaled constants k; ϱ̂(σ) = ϱ(Lσ)/ϱ_ref from ``profile``, ``length`` L and
    ``stiffness_scale`` ϱ_ref; ``pieces`` equal steps from the edge to each point (the reported fields: one).
    Returns (states (nx × n), their σ-derivatives f(x, ϱ̂, k) (nx × n), the size of the integrator's last
    extrapolation correction per point (n), a bound of its error)."""
    sigma = np.atleast_1d(np.asarray(sigma, dtype=float))
    edges = np.asarray(edges, dtype=float)
    N = len(edges) - 1
    k = np.clip(np.searchsorted(edges, sigma, side="right") - 1, 0, N - 1)
    return _steps(_step_function, starts[:, k], edges[k], sigma - edges[k], rhs, constants, profile, length,
                  stiffness_scale, pieces)[:3]


def _steps(function: Callable, x: np.ndarray, left: np.ndarray, H: np.ndarray, rhs: Callable, constants: np.ndarray,
           profile: Profile, length: float, stiffness_scale: float, pieces: int) -> tuple:
    """``pieces`` consecutive steps of ``function(rhs, nx, nk, kind, n_params)`` from the states ``x`` at
    ``left`` over ``H`` (n points); returns the last step's outputs, with sensitivities (when the function
    has them) chained over the steps, the extrapolation corrections and the energy quadratures summed."""
    n, constants = len(left), np.asarray(constants, dtype=float)
    nx, nk = x.shape[0], len(constants)
    chained, total, energy, sensitivities = None, np.zeros(n), np.zeros((nx, n)), function is _flow_function
    for j in range(pieces):
        start, h = left + j * H / pieces, H / pieces
        F, q = _mapped_inputs(lambda *key: function(rhs, *key), start, h, nx, constants, profile, length,
                              stiffness_scale)
        res = batch(F, n, (3,))(x.T, start, h, constants, q.T)  # rows: points; the constants shared
        x = res[0].T
        if sensitivities:  # ∂x/∂x0, ∂x/∂k: each point's block, stored column-major in its row
            A = res[1].reshape(n, nx, nx).transpose(0, 2, 1)
            B = res[2].reshape(n, nk, nx).transpose(0, 2, 1)
            chained = (A, B) if chained is None else (A @ chained[0], A @ chained[1] + B)
            out = [x, *chained]
        else:
            total, energy = total + res[2].ravel(), energy + res[3].T
            out = [x, res[1].T, total, energy]
    return tuple(out)


@lru_cache(maxsize=None)
def _flow_function(rhs: Callable, nx: int, nk: int, kind: str | None, n_params: int) -> ca.Function:
    """A step of :func:`_step_function` of order 2·len(:data:`SENSITIVITY_STEPS`) with its sensitivities:
    inputs (x0, σ0, H, k, q), outputs (x(σ0 + H), ∂x/∂x0 (nx × nx), ∂x/∂k (nx × nk)), the derivatives of that
    discrete step (CasADi AD): a Newton matrix, not the flow itself."""
    step = _step_function(rhs, nx, nk, kind, n_params, SENSITIVITY_STEPS, False)
    x0, s0, H, k = ca.SX.sym("x0", nx), ca.SX.sym("s0"), ca.SX.sym("H"), ca.SX.sym("k", nk)
    q = ca.SX.sym("q", step.size1_in(4))
    x = step(x0, s0, H, k, q)[0]
    return ca.Function("gbs_flow", [x0, s0, H, k, q],
                       [x, ca.densify(ca.jacobian(x, x0)), ca.densify(ca.jacobian(x, k))])


def interval_flows(edges: np.ndarray, starts: np.ndarray, rhs: Callable, constants: np.ndarray, profile: Profile,
                   length: float, stiffness_scale: float, pieces: int = 1, sensitivities: bool = True
                   ) -> tuple[np.ndarray, ...]:
    """The flow Φ_i(x_i, k) of the Euler–Lagrange ODE across every mesh interval from its left-edge state
    (``pieces`` steps of the reconstruction's integrator per interval; other arguments as :func:`reconstruct`)
    and, with ``sensitivities``, (Φ (nx × N), ∂Φ_i/∂x_i (N × nx × nx), ∂Φ_i/∂k (N × nx × nk)): the blocks of the
    multiple-shooting Jacobian; without, (Φ, its σ-derivative, the summed extrapolation corrections (N), every
    state's ∫ energy_density(ϱ̂, x'ᵢ²) dσ across each interval (nx × N): see :func:`_step_function`)."""
    edges = np.asarray(edges, dtype=float)
    return _steps(_flow_function if sensitivities else _step_function, starts, edges[:-1], np.diff(edges), rhs,
                  constants, profile, length, stiffness_scale, pieces)
