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

from .equations import batch
from .stiffness import Profile

STEPS = (2, 4, 6, 8, 10, 12)  # midpoint substeps of the extrapolation levels: order 12
SENSITIVITY_STEPS = (2, 4, 6)  # order 6: the sensitivities of a Newton step need not be as accurate as the flow
FRACTIONS = tuple(float(f) for f in sorted({Fraction(m, n) for n in STEPS for m in range(n + 1)}))


@lru_cache(maxsize=None)
def _step_function(rhs: Callable, nx: int, nk: int, kind: str | None, n_params: int,
                   steps: tuple[int, ...] = STEPS) -> ca.Function:
    """One Gragg–Bulirsch–Stoer step of x' = rhs(x, ϱ̂, k) from x0 at σ0 over H for one point. Inputs (x0, σ0,
    H, k, q), outputs (x(σ0 + H), x'(σ0 + H), |last extrapolation correction|∞). With an analytic profile
    ``kind``, q = (its parameters, L, ϱ_ref) and ϱ̂(σ) = ϱ(Lσ)/ϱ_ref is computed inside; with ``kind`` None,
    q = ϱ̂ at σ0 + H·FRACTIONS. ``steps``: the midpoint substeps of the extrapolation levels (a subset of
    :data:`STEPS`; order 2·len(steps))."""
    x0, s0, H, k = ca.SX.sym("x0", nx), ca.SX.sym("s0"), ca.SX.sym("H"), ca.SX.sym("k", nk)
    if kind is None:
        q = ca.SX.sym("rho", len(FRACTIONS))
        rho = {f: q[i] for i, f in enumerate(FRACTIONS)}
    else:
        q = ca.SX.sym("q", n_params + 2)
        shape = Profile(kind, (0.0,) * n_params)
        rho = {f: shape.expression(q[n_params] * (s0 + f * H), q[:n_params]) / q[n_params + 1] for f in FRACTIONS}
    f0 = rhs(x0, rho[0.0], k)
    table: list = []
    for j, n in enumerate(steps):
        h = H / n
        previous, current = x0, x0 + h * f0
        for m in range(1, n):
            previous, current = current, previous + 2 * h * rhs(current, rho[float(Fraction(m, n))], k)
        row = [0.5 * (current + previous + h * rhs(current, rho[1.0], k))]
        for i in range(j):  # Aitken–Neville in h²
            ratio = (n / steps[j - i - 1]) ** 2
            row.append(row[i] + (row[i] - table[i]) / (ratio - 1.0))
        table = row
    x = table[-1]
    return ca.Function("gbs_step", [x0, s0, H, k, q],
                       [x, rhs(x, rho[1.0], k), ca.mmax(ca.fabs(table[-1] - table[-2]))])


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
                  stiffness_scale, pieces)


def _steps(function: Callable, x: np.ndarray, left: np.ndarray, H: np.ndarray, rhs: Callable, constants: np.ndarray,
           profile: Profile, length: float, stiffness_scale: float, pieces: int) -> tuple:
    """``pieces`` consecutive steps of ``function(rhs, nx, nk, kind, n_params)`` from the states ``x`` at
    ``left`` over ``H`` (n points); returns the last step's outputs, with sensitivities (when the function
    has them) chained over the steps and the extrapolation corrections summed."""
    n, constants = len(left), np.asarray(constants, dtype=float)
    nx, nk = x.shape[0], len(constants)
    chained, total, sensitivities = None, np.zeros(n), function is _flow_function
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
            total = total + res[2].ravel()
            out = [x, res[1].T, total]
    return tuple(out)


def along(edges: np.ndarray, starts: np.ndarray, fractions: np.ndarray, rhs: Callable, constants: np.ndarray,
          profile: Profile, length: float, stiffness_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """The states and σ-derivatives (nx × N, one block per fraction) at σ_i + t·h_i for the increasing
    ``fractions`` t ∈ (0, 1] of every interval, integrated from its left-edge state from one fraction to the
    next (one step each: short steps, accurate beyond the mesh points' order); other arguments as
    :func:`reconstruct`. Returns (states, derivatives), each (len(fractions), nx, N)."""
    edges = np.asarray(edges, dtype=float)
    left, h = edges[:-1], np.diff(edges)
    x, previous, states, slopes = starts, 0.0, [], []
    for t in fractions:
        x, dx, _ = _steps(_step_function, x, left + previous * h, (t - previous) * h, rhs, constants, profile, length,
                          stiffness_scale, 1)
        states.append(x)
        slopes.append(dx)
        previous = t
    return np.array(states), np.array(slopes)


@lru_cache(maxsize=None)
def _flow_function(rhs: Callable, nx: int, nk: int, kind: str | None, n_params: int) -> ca.Function:
    """A step of :func:`_step_function` of order 2·len(:data:`SENSITIVITY_STEPS`) with its sensitivities:
    inputs (x0, σ0, H, k, q), outputs (x(σ0 + H), ∂x/∂x0 (nx × nx), ∂x/∂k (nx × nk)), the derivatives of that
    discrete step (CasADi AD): a Newton matrix, not the flow itself."""
    step = _step_function(rhs, nx, nk, kind, n_params, SENSITIVITY_STEPS)
    x0, s0, H, k = ca.SX.sym("x0", nx), ca.SX.sym("s0"), ca.SX.sym("H"), ca.SX.sym("k", nk)
    q = ca.SX.sym("q", step.size1_in(4))
    x = step(x0, s0, H, k, q)[0]
    return ca.Function("gbs_flow", [x0, s0, H, k, q], [x, ca.jacobian(x, x0), ca.jacobian(x, k)])


def interval_flows(edges: np.ndarray, starts: np.ndarray, rhs: Callable, constants: np.ndarray, profile: Profile,
                   length: float, stiffness_scale: float, pieces: int = 1, sensitivities: bool = True
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The flow Φ_i(x_i, k) of the Euler–Lagrange ODE across every mesh interval from its left-edge state
    (``pieces`` steps of the reconstruction's integrator per interval; other arguments as :func:`reconstruct`)
    and, with ``sensitivities``, (Φ (nx × N), ∂Φ_i/∂x_i (N × nx × nx), ∂Φ_i/∂k (N × nx × nk)): the blocks of the
    multiple-shooting Jacobian; without, (Φ, its σ-derivative, the summed extrapolation corrections (N))."""
    edges = np.asarray(edges, dtype=float)
    return _steps(_flow_function if sensitivities else _step_function, starts, edges[:-1], np.diff(edges), rhs,
                  constants, profile, length, stiffness_scale, pieces)
