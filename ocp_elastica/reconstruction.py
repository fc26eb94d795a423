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
B-spline, MX only). The reported fields take the short road (:func:`chained`, :data:`DENSE_STEPS`): order-8
steps chained through the certificate grid from each interval's start and on to its right edge, and between those
points the dense output :func:`hermite` (degree 11 through the values, first and second derivatives of the 4
nearest, :data:`HERMITE_POINTS`); the multiple-shooting flows of the estimate take the same order-8 steps, d + 1
(or more) per interval. A process builds one step Function of that order, with the energy quadratures (the
estimate needs them); the chain steps with the states-only Function derived from it (its graph inlined, the
quadratures dropped: ≈ 1 ms to derive, a third fewer operations). A states-only step Function built from the
equations again took ≈ 5 ms in every process and cost the first solve's estimate more than it saved (measured:
11 of 23 shipped problems over the estimate's 20 % instead of none).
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
DENSE_STEPS = (2, 4, 6, 8)  # order 8 over h/(d + 1), between the certificate-grid points: see chained
FRACTIONS = tuple(float(f) for f in sorted({Fraction(m, n) for n in STEPS for m in range(n + 1)}))


@lru_cache(maxsize=None)
def _rhs_function(rhs: Callable, nx: int, nk: int, quadratures: bool = True) -> ca.Function:
    """rhs(x, ϱ̂, k) of the state (x, w) (2·nx) with w' = energy_density(ϱ̂, x'ᵢ²) for every state i (without
    ``quadratures``: of x alone), as an SX Function of one point (called on symbols it inlines the expression
    graph in C++, far cheaper than rebuilding it in Python at every substep of a step)."""
    x, rho, k = ca.SX.sym("x", nx), ca.SX.sym("rho"), ca.SX.sym("k", nk)
    slope = rhs(x, rho, k)
    if not quadratures:
        return ca.Function("el_rhs", [x, rho, k], [slope])
    w = ca.SX.sym("w", nx)
    return ca.Function("el_rhs_energy", [ca.vertcat(x, w), rho, k],
                       [ca.vertcat(slope, energy_density(rho, slope ** 2))])


@lru_cache(maxsize=None)
def _profile_function(kind: str, n_params: int) -> ca.Function:
    """ϱ̂(σ) = ϱ(Lσ)/ϱ_ref of an analytic profile ``kind`` as an SX Function of (σ, q = (its parameters, L,
    ϱ_ref))."""
    s, q = ca.SX.sym("s"), ca.SX.sym("q", n_params + 2)
    shape = Profile(kind, (0.0,) * n_params)
    return ca.Function("rho_hat", [s, q], [shape.expression(q[n_params] * s, q[:n_params]) / q[n_params + 1]])


@lru_cache(maxsize=None)
def _step_function(rhs: Callable, nx: int, nk: int, kind: str | None, n_params: int,
                   steps: tuple[int, ...] = STEPS) -> ca.Function:
    """One Gragg–Bulirsch–Stoer step of x' = rhs(x, ϱ̂, k) from x0 at σ0 over H for one point. Inputs (x0, σ0,
    H, k, q), outputs (x(σ0 + H), x'(σ0 + H), |last extrapolation correction of x|∞,
    w = ∫ energy_density(ϱ̂, x'ᵢ²) dσ over the step for every state i (nx): quadrature states of the same
    step, so of its order, from which the error estimate sums the bending energy ∫½ϱ̂κ̂² of the states that
    carry the tangent). With an analytic profile ``kind``, q = (its parameters, L, ϱ_ref) and ϱ̂(σ) =
    ϱ(Lσ)/ϱ_ref is computed inside; with ``kind`` None, q = ϱ̂ at σ0 + H·FRACTIONS. ``steps``: the midpoint
    substeps of the extrapolation levels (a subset of :data:`STEPS`; order 2·len(steps))."""
    x0, s0, H, k = ca.SX.sym("x0", nx), ca.SX.sym("s0"), ca.SX.sym("H"), ca.SX.sym("k", nk)
    f = _rhs_function(rhs, nx, nk)
    needed = sorted({Fraction(m, n) for n in steps for m in range(n + 1)})
    if kind is None:
        q = ca.SX.sym("rho", len(FRACTIONS))
        rho = {float(t): q[FRACTIONS.index(float(t))] for t in needed}
    else:
        q = ca.SX.sym("q", n_params + 2)
        profile = _profile_function(kind, n_params)
        rho = {float(t): profile(s0 + float(t) * H, q) for t in needed}
    z0 = ca.vertcat(x0, ca.SX.zeros(nx))  # the quadrature states start at 0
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
                       [x, f(table[-1], rho[1.0], k)[:nx], correction, table[-1][nx:]])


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


def chained(edges: np.ndarray, starts: np.ndarray, fractions: np.ndarray, rhs: Callable, constants: np.ndarray,
            profile: Profile, length: float, stiffness_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """The Euler–Lagrange states and their σ-derivatives (each nx × N × (m + 1)) at σ_k + t_j h_k on every
    interval k of the mesh ``edges`` for the local coordinates ``fractions`` 0 = t_0 < t_1 < … < t_{m−1} < 1 and
    t_m = 1 (the right edge): t_0 is the interval's start state (``starts``, nx × N), each next point one step of order 8
    (:data:`DENSE_STEPS`) from the previous one, all intervals and steps in one mapped evaluation
    (:func:`_chain_function`; other arguments as :func:`chained`). On the certificate grid (t_j = j/(d + 1))
    the steps are h/(d + 1) long: a tenth of the operations of an order-12 step over h from the edge per point,
    and more accurate on a curve that bends fast across an interval (measured on paper_3d_right_stationary,
    48 × 8: 2e-11 against 1.8e-9, tests/test_field_accuracy.py).

    ``edges``: the mesh (σ, N + 1 values); ``starts``: the scaled states at the left edges (nx × N);
    ``rhs(state, ϱ̂, k)``: the packed Euler–Lagrange right-hand side of :mod:`ocp_elastica.equations`;
    ``constants``: the packed scaled constants k; ϱ̂(σ) = ϱ(Lσ)/ϱ_ref from ``profile``, ``length`` L and
    ``stiffness_scale`` ϱ_ref (the other functions of this module take them in the same meaning)."""
    edges, fractions = np.asarray(edges, dtype=float), np.asarray(fractions, dtype=float)
    left, h = edges[:-1], np.diff(edges)
    nx, N = starts.shape
    m = len(fractions)
    through = np.append(fractions, 1.0)
    lefts, H = left[:, None] + through[None, :-1] * h[:, None], np.diff(through)[None, :] * h[:, None]  # N × m
    constants = np.asarray(constants, dtype=float)
    F, q = _mapped_inputs(lambda *key: _chain_function(rhs, *key, m), lefts.ravel(), H.ravel(), nx, constants,
                          profile, length, stiffness_scale)
    q = q.reshape(-1, N, m).transpose(1, 2, 0).reshape(N, -1)  # a point's (· × m), column by column
    rho = profile.evaluate(length * left)[0] / stiffness_scale
    values, slopes = batch(F, N, (4,))(starts.T, rho, lefts, H, constants, q)
    return tuple(v.reshape(N, m + 1, nx).transpose(2, 0, 1) for v in (values, slopes))


@lru_cache(maxsize=None)
def _chain_function(rhs: Callable, nx: int, nk: int, kind: str | None, n_params: int, steps: int) -> ca.Function:
    """One interval's chain of :func:`chained` as an MX Function of (x0, ϱ̂0, the steps' starts σ (steps), their
    lengths (steps), k, q (· × steps), a column per step as :func:`_mapped_inputs` gives it for one step): the
    slope f(x0, ϱ̂0, k) and ``steps`` calls of :func:`_state_step_function`, each from the state the previous one
    reached; outputs the states and their σ-derivatives (nx × (steps + 1), column 0 at x0). Calls of the same SX
    Functions as the steps one at a time, so the same bits, with no Python between the steps."""
    step, slope = _state_step_function(rhs, nx, nk, kind, n_params), _rhs_function(rhs, nx, nk, False)
    x0, rho0, k = ca.MX.sym("x0", nx), ca.MX.sym("rho0"), ca.MX.sym("k", nk)
    lefts, H, q = ca.MX.sym("lefts", steps), ca.MX.sym("H", steps), ca.MX.sym("q", step.numel_in(4), steps)
    values, slopes = [x0], [slope(x0, rho0, k)]
    for j in range(steps):
        x, dx = step(values[-1], lefts[j], H[j], k, q[:, j])
        values.append(x)
        slopes.append(dx)
    return ca.Function("gbs_chain", [x0, rho0, lefts, H, k, q], [ca.horzcat(*values), ca.horzcat(*slopes)])


@lru_cache(maxsize=None)
def _state_step_function(rhs: Callable, nx: int, nk: int, kind: str | None, n_params: int) -> ca.Function:
    """The :func:`_step_function` of :data:`DENSE_STEPS` with its first two outputs only (x(σ0 + H), x'(σ0 + H)):
    its graph inlined into a new SX Function of those outputs, which keeps only the operations they need (no
    energy quadratures, no extrapolation correction: 1827 instead of 2847 instructions in 3-D), the same
    floating-point operations on them, so the same bits, at ≈ 0.65 of the time; built from the step Function in
    ≈ 1 ms (a Function of the states alone from the equations again: ≈ 5 ms). The steps of :func:`chained`."""
    full = _step_function(rhs, nx, nk, kind, n_params, DENSE_STEPS)
    inputs = full.sx_in()
    return ca.Function("gbs_state_step", inputs, full.call(inputs)[:2])


def _steps(x: np.ndarray, left: np.ndarray, H: np.ndarray, rhs: Callable, constants: np.ndarray, profile: Profile,
           length: float, stiffness_scale: float, pieces: int, steps: tuple[int, ...] = STEPS) -> tuple:
    """``pieces`` consecutive steps of :func:`_step_function` (levels ``steps``) from the states ``x`` at
    ``left`` over ``H`` (n points): (the states, their σ-derivatives, the extrapolation corrections and the
    energy quadratures summed over the steps)."""
    n, constants = len(left), np.asarray(constants, dtype=float)
    nx = x.shape[0]
    total, energy = np.zeros(n), np.zeros((nx, n))
    for j in range(pieces):
        start, h = left + j * H / pieces, H / pieces
        F, q = _mapped_inputs(lambda *key: _step_function(rhs, *key, steps), start, h, nx, constants,
                              profile, length, stiffness_scale)
        res = batch(F, n, (3,))(x.T, start, h, constants, q.T)  # rows: points; the constants shared
        x = res[0].T
        total = total + res[2].ravel()
        energy = energy + res[3].T
    return x, res[1].T, total, energy


HERMITE_POINTS = 4
"""The dense output's stencil: at every σ the Hermite polynomial through the states, their first and second
σ-derivatives at this many consecutive points of the interval's own chain (its certificate-grid points and its
right edge reached by one more step; fewer when the interval has fewer: degree 1), degree 3·4 − 1 = 11."""


@lru_cache(maxsize=None)
def _second_derivative_function(rhs: Callable, nx: int, nk: int) -> ca.Function:
    """x'' = ∂f/∂x·f + ∂f/∂ϱ̂·ϱ̂' of x' = f(x, ϱ̂, k) as an SX Function of one point (x, ϱ̂, ϱ̂', k)."""
    x, rho, drho, k = ca.SX.sym("x", nx), ca.SX.sym("rho"), ca.SX.sym("drho"), ca.SX.sym("k", nk)
    f = rhs(x, rho, k)
    return ca.Function("el_rhs_second", [x, rho, drho, k], [ca.jtimes(f, x, f) + ca.jacobian(f, rho) * drho])


def second_derivatives(x: np.ndarray, sigma: np.ndarray, rhs: Callable, constants: np.ndarray, profile: Profile,
                       length: float, stiffness_scale: float) -> np.ndarray:
    """The σ-derivatives x'' (nx × n) of the Euler–Lagrange ODE's solution through the states ``x`` (nx × n) at
    ``sigma`` (other arguments as :func:`chained`; ϱ̂' = L·ϱ'(Lσ)/ϱ_ref)."""
    nx, n = x.shape
    rho, drho = profile.evaluate(length * np.asarray(sigma, dtype=float))
    F = batch(_second_derivative_function(rhs, nx, len(constants)), n, (3,))
    return F(x.T, rho / stiffness_scale, drho * length / stiffness_scale, np.asarray(constants, dtype=float))[0].T


def interval_of(edges: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """The index of the mesh interval whose chain :func:`hermite` reads at each ``sigma``: [σ_k, σ_{k+1}), the
    last interval closed (a σ at a mesh point belongs to the interval it starts)."""
    return np.clip(np.searchsorted(edges, sigma, side="right") - 1, 0, len(edges) - 2)


@lru_cache(maxsize=8)
def _hermite_stencil(edges: bytes, points: int, sigma: bytes) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    """(the stencil's chain points (n × m) as flat indices into an interval-major nx × (N·``points``) array, the
    weights of the values and of the σ-derivatives (each n × m)) of :func:`hermite` for the mesh ``edges`` with
    ``points`` equally spaced chain points per interval (edges included) at ``sigma`` (float64 bytes): the
    weights of the derivatives already multiplied by the point spacing and its square. They depend on the mesh
    and the samples only, so a re-solve reuses them whole (0.1 ms of its dense output)."""
    edges_, sigma_ = np.frombuffer(edges), np.frombuffer(sigma)
    m = min(HERMITE_POINTS, points)
    k = interval_of(edges_, sigma_)
    u = (sigma_ - edges_[k]) / (edges_[k + 1] - edges_[k]) * (points - 1)  # in point spacings from the edge
    j = np.clip(np.floor(u).astype(int) - (m // 2 - 1), 0, points - m)
    weights = _hermite_weights(u - j, m)
    spacing = (np.diff(edges_)[k] / (points - 1))[:, None]
    flat = (k * points)[:, None] + j[:, None] + np.arange(m)[None, :]
    return flat, (weights[0], weights[1] * spacing, weights[2] * spacing ** 2)


def _hermite_weights(r: np.ndarray, m: int) -> np.ndarray:
    """The weights (3 × n × m) of the values, first and second derivatives at the nodes 0, 1, …, m − 1 of the
    Hermite polynomial of degree 3m − 1 at the points ``r`` (n), in product form (stable, as the Lagrange basis):
    with L_i = ℓ_i³ (ℓ_i the Lagrange basis of the nodes), e = r − i, α = 3 Σ_{j≠i} 1/(i − j) and
    β = 3 Σ_{j≠i} 1/(i − j)², the basis of node i is L_i·(1 − αe + (α² + β)e²/2), L_i·e·(1 − αe), L_i·e²/2."""
    z = np.arange(m, dtype=float)
    e = np.asarray(r, dtype=float)[None, :] - z[:, None]  # m × n
    out = np.empty((3, len(r), m))
    for i in range(m):
        others = np.delete(z, i)
        cube = np.prod((np.asarray(r, dtype=float)[:, None] - others[None, :]) / (z[i] - others)[None, :], axis=1) ** 3
        alpha, beta = 3 * np.sum(1.0 / (z[i] - others)), 3 * np.sum(1.0 / (z[i] - others) ** 2)
        out[0, :, i] = cube * (1 - alpha * e[i] + 0.5 * (alpha ** 2 + beta) * e[i] ** 2)
        out[1, :, i] = cube * e[i] * (1 - alpha * e[i])
        out[2, :, i] = cube * 0.5 * e[i] ** 2
    return out


def hermite(edges: np.ndarray, values: np.ndarray, slopes: np.ndarray, curvatures: np.ndarray,
            sigma: np.ndarray, cache: bool = True) -> np.ndarray:
    """The states (nx × n) at ``sigma`` from a chain of each interval of the mesh ``edges``: ``values``,
    ``slopes`` and ``curvatures`` (their first and second σ-derivatives), each nx × N × P at P equally spaced
    points of each interval, its edges included; at every σ the Hermite polynomial through the
    :data:`HERMITE_POINTS` consecutive points of its interval nearest to it (degree 11). ``cache``: keep the
    stencil's weights for the next call with the same mesh and points."""
    edges, sigma = np.asarray(edges, dtype=float), np.atleast_1d(np.asarray(sigma, dtype=float))
    nx, points = values.shape[0], values.shape[2]
    stencil = _hermite_stencil if cache else _hermite_stencil.__wrapped__
    flat, (w0, w1, w2) = stencil(edges.tobytes(), points, sigma.tobytes())
    return (np.einsum("xnm,nm->xn", values.reshape(nx, -1)[:, flat], w0)
            + np.einsum("xnm,nm->xn", slopes.reshape(nx, -1)[:, flat], w1)
            + np.einsum("xnm,nm->xn", curvatures.reshape(nx, -1)[:, flat], w2))


def slopes_at(x: np.ndarray, sigma: np.ndarray, rhs: Callable, constants: np.ndarray, profile: Profile,
              length: float, stiffness_scale: float) -> np.ndarray:
    """f(x, ϱ̂(σ), k) (nx × n) at the states ``x`` (nx × n) at ``sigma``: the ODE's σ-derivatives there (other
    arguments as :func:`chained`)."""
    nx, n = x.shape
    rho = profile.evaluate(length * np.asarray(sigma, dtype=float))[0] / stiffness_scale
    F = batch(_rhs_function(rhs, nx, len(constants), False), n, (2,))
    return F(x.T, rho, np.asarray(constants, dtype=float))[0].T


@lru_cache(maxsize=None)
def _linearised_rhs(rhs: Callable, nx: int, nk: int) -> ca.Function:
    """(rhs(x, ϱ̂, k), ∂rhs/∂x (nx × nx), ∂rhs/∂k (nx × nk)) as a dense SX Function of one point."""
    x, rho, k = ca.SX.sym("x", nx), ca.SX.sym("rho"), ca.SX.sym("k", nk)
    f = rhs(x, rho, k)
    return ca.Function("el_rhs_linearised", [x, rho, k],
                       [f, ca.densify(ca.jacobian(f, x)), ca.densify(ca.jacobian(f, k))])


def _sensitivity_step(x: np.ndarray, left: np.ndarray, H: np.ndarray, rhs: Callable, constants: np.ndarray,
                      profile: Profile, length: float, stiffness_scale: float
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One Gragg–Bulirsch–Stoer step of order 2·len(:data:`SENSITIVITY_STEPS`) from the states ``x`` (nx × n)
    at ``left`` over ``H`` (n each), carried out on the state and its sensitivities together: each midpoint
    substep x ← x_prev + 2h f(x) is differentiated, S ← S_prev + 2h (∂f/∂x S + [0 | ∂f/∂k]) with S = ∂x/∂(x0, k),
    and the extrapolation is linear, so (x, ∂x/∂x0 (n × nx × nx), ∂x/∂k (n × nx × nk)) are that discrete step
    and its exact derivatives (forward-mode differentiation by hand, every substep one batched evaluation of
    the right-hand side with its Jacobians over all points: nothing to build but that one small Function)."""
    n, nx, nk, steps = len(left), x.shape[0], len(constants), SENSITIVITY_STEPS
    g = batch(_linearised_rhs(rhs, nx, nk), n, (2,))
    fractions = sorted({Fraction(m, s) for s in steps for m in range(s + 1)})
    rho = profile.evaluate(length * (left[None, :] + np.array([float(t) for t in fractions])[:, None] * H[None, :]))[0]
    rho = dict(zip(fractions, rho / stiffness_scale))

    def slope(z: np.ndarray, t: Fraction) -> np.ndarray:
        f, jx, jk = g(z[:, :, 0], rho[t], constants)
        jx, jk = jx.reshape(n, nx, nx).transpose(0, 2, 1), jk.reshape(n, nk, nx).transpose(0, 2, 1)
        ds = jx @ z[:, :, 1:]
        ds[:, :, nx:] += jk
        return np.concatenate([f[:, :, None], ds], axis=2)

    z0 = np.concatenate([x.T[:, :, None], np.broadcast_to(np.eye(nx, nx + nk), (n, nx, nx + nk))], axis=2)
    f0 = slope(z0, Fraction(0))
    table: list = []
    for j, m in enumerate(steps):
        h = (H / m)[:, None, None]
        previous, current = z0, z0 + h * f0
        for i in range(1, m):
            previous, current = current, previous + 2 * h * slope(current, Fraction(i, m))
        row = [0.5 * (current + previous + h * slope(current, Fraction(1)))]
        for i in range(j):  # Aitken–Neville in h², as in _step_function
            ratio = (m / steps[j - i - 1]) ** 2
            row.append(row[i] + (row[i] - table[i]) / (ratio - 1.0))
        table = row
    z = table[-1]
    return z[:, :, 0].T, z[:, :, 1:nx + 1], z[:, :, nx + 1:]


def interval_flows(edges: np.ndarray, starts: np.ndarray, rhs: Callable, constants: np.ndarray, profile: Profile,
                   length: float, stiffness_scale: float, pieces: int = 1, sensitivities: bool = True,
                   steps: tuple[int, ...] = STEPS) -> tuple[np.ndarray, ...]:
    """The flow Φ_i(x_i, k) of the Euler–Lagrange ODE across every mesh interval from its left-edge state
    (``pieces`` steps of the reconstruction's integrator per interval; other arguments as :func:`chained`)
    and, with ``sensitivities``, (Φ (nx × N), ∂Φ_i/∂x_i (N × nx × nx), ∂Φ_i/∂k (N × nx × nk)): the blocks of the
    multiple-shooting Jacobian; without, (Φ, its σ-derivative, the summed extrapolation corrections (N), every
    state's ∫ energy_density(ϱ̂, x'ᵢ²) dσ across each interval (nx × N): see :func:`_step_function`), the
    flow's steps of the extrapolation levels ``steps`` (the estimate: :data:`DENSE_STEPS`, the fields' Function)."""
    edges = np.asarray(edges, dtype=float)
    if not sensitivities:
        return _steps(starts, edges[:-1], np.diff(edges), rhs, constants, profile, length,
                      stiffness_scale, pieces, steps)
    constants, x, chained = np.asarray(constants, dtype=float), starts, None
    for j in range(pieces):
        H = np.diff(edges) / pieces
        x, A, B = _sensitivity_step(x, edges[:-1] + j * H, H, rhs, constants, profile, length, stiffness_scale)
        chained = (A, B) if chained is None else (A @ chained[0], A @ chained[1] + B)
    return x, *chained
