"""Outputs checked against independent values: the table spline against scipy, the parallel frame and the
holonomy angle against their definitions, the paper's necessary condition on a curve that violates it, the
Equiv1 residual, μ and the parallel-frame curvature (κ₁, κ₂) on known solutions (an elastic helix, Euler's
pinned–pinned elastica in the plane and in space)."""

import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

import independent
import ocp_elastica as oe
from conftest import problem
from ocp_elastica import equations as eq
from ocp_elastica.certificate import holonomy_angle, necessary_condition_check
from ocp_elastica.stiffness import make_profile

# ---------------------------------------------------------------------------------------------- table spline
# closed_table_stiffness's values and an uneven, non-symmetric table: a natural spline (ϱ'' = 0 at the ends)
# differs from the periodic one by several percent here (asserted below, so the comparison has teeth)
TABLES = [([0.0, math.pi / 3, 2 * math.pi / 3, math.pi, 4 * math.pi / 3, 5 * math.pi / 3, 2 * math.pi],
           [1.0, 0.6, 0.35, 0.3, 0.45, 0.8, 1.0]),
          ([0.0, 0.4, 1.1, 1.5, 2.6, 3.0], [2.0, 0.5, 1.7, 3.0, 0.8, 2.0])]


@pytest.mark.parametrize("closed", [True, False], ids=["periodic", "not-a-knot"])
@pytest.mark.parametrize("table", TABLES, ids=["ring", "uneven"])
def test_table_spline_is_scipys(table, closed):
    knots, values = table
    reference = CubicSpline(knots, values, bc_type="periodic" if closed else "not-a-knot")
    natural = CubicSpline(knots, values, bc_type="natural")
    x = np.linspace(knots[0], knots[-1], 2001)
    assert np.max(np.abs(natural(x) - reference(x))) > 0.02 * np.max(np.abs(values))
    rho, drho = make_profile({"profile": "table", "s": knots, "values": values}, closed=closed).evaluate(x)
    # the same cubic pieces: equal up to rounding of the coefficients' linear solve
    assert np.max(np.abs(rho - reference(x))) < 1e-12 * np.max(np.abs(values))
    assert np.max(np.abs(drho - reference(x, 1))) < 1e-11 * np.max(np.abs(reference(x, 1)))


# ---------------------------------------------------------------------------------------------- frame and holonomy
def _orthonormal_pairs(n: int, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = rng.normal(size=(n, 3))
    t /= np.linalg.norm(t, axis=1)[:, None]
    u = np.cross(t, rng.normal(size=(n, 3)))
    return t, u / np.linalg.norm(u, axis=1)[:, None]


def test_parallel_frame_darboux_vector_gives_the_curvature_function():
    # definition (paper, "The curvature of elastic curves"): T' = −κ₁U − κ₂V, V = T×U, the frame twist-free
    t, u = _orthonormal_pairs(50)
    kappa = np.random.default_rng(8).normal(size=(50, 2))
    omega = eq.pointwise(eq.parallel_frame_omega, t, u, kappa)
    v = np.cross(t, u)
    assert np.allclose(np.cross(omega, t), -kappa[:, :1] * u - kappa[:, 1:] * v, rtol=0, atol=1e-14)
    assert np.allclose(np.sum(omega * t, axis=1), 0.0, atol=1e-14)
    # U' = ω×U = −⟨U, T'⟩T: parallel transport
    du = np.cross(omega, u)
    assert np.allclose(du, -np.sum(u * np.cross(omega, t), axis=1)[:, None] * t, rtol=0, atol=1e-14)


@pytest.mark.parametrize("h", [0.3, 2.0, math.pi + 0.4, 6.0])
def test_holonomy_angle_inverts_its_definition(h):
    # U(L) = cos h·W + sin h·T×W defines h ∈ [0, 2π)
    for t, w in zip(*_orthonormal_pairs(5)):
        z = math.cos(h) * w + math.sin(h) * np.cross(t, w)
        assert holonomy_angle(z, w, t) == pytest.approx(h, abs=1e-14)


def test_holonomy_angle_of_a_planar_loop_is_zero_not_two_pi():
    # the doubly covered circle in R³ (free holonomy, planar: h = 0) came back with U(L) a rounding below U₀, a
    # sine of −1e-17, which % 2π made 2π = 6.283185307179586: outside [0, 2π), in the JSON and the summary
    t, w = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    for sine in (-1e-17, -1e-300, -0.0, 0.0):
        h = holonomy_angle(w + sine * np.cross(t, w), w, t)
        assert 0.0 <= h < 2 * math.pi and h == pytest.approx(0.0, abs=1e-15)
    sol = oe.solve(oe.problem_from_dict({"curve": {"dimension": 3, "closed": True, "length": 2 * math.pi},
                                         "stiffness": {"profile": "constant", "value": 1.0},
                                         "initial": {"shape": "circle", "turns": 2}}))
    assert sol.status == "solved" and 0.0 <= sol.holonomy < 1e-9


# ---------------------------------------------------------------------------------------------- an elastic helix
# Constant ϱ = 1, one turn on L = 1: γ(s) = (r cos(s/c) − r, r sin(s/c), hs/c), c² = r² + h², κ = r/c², τ = h/c².
# The Darboux vector τT + κB = e₃/c is constant, so with a = 0, b = e₃/c, μ = τ condition 3 holds
# (ϱT×T' = κB = b − μT): an elastic curve. The constants are not unique: a = αe₃ adds α e₃×(γ − axis) = α(cT − h e₃)
# to a×γ + b, i.e. μ → τ + αc with b shifted along e₃, so the solver may return any member; μ − c·a₃ = τ on all.
# Parallel frame from the principal normal N(0): U = cos(τs)N − sin(τs)B, so κ₁ = −κ cos τs, κ₂ = −κ sin τs.
HELIX_C = 1 / (2 * math.pi)
HELIX_R, HELIX_H = 0.6 * HELIX_C, 0.8 * HELIX_C
HELIX_KAPPA, HELIX_TAU = HELIX_R / HELIX_C ** 2, HELIX_H / HELIX_C ** 2


def helix(s):
    """Position, T, T' and the parallel normal U of the helix at the arc lengths ``s`` (arrays (n, 3))."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    c, r, h, phi = HELIX_C, HELIX_R, HELIX_H, s / HELIX_C
    position = np.column_stack([r * np.cos(phi) - r, r * np.sin(phi), h * phi])
    tangent = np.column_stack([-r * np.sin(phi), r * np.cos(phi), np.full_like(s, h)]) / c
    normal = np.column_stack([-np.cos(phi), -np.sin(phi), np.zeros_like(s)])
    binormal = np.cross(tangent, normal)
    u = np.cos(HELIX_TAU * s)[:, None] * normal - np.sin(HELIX_TAU * s)[:, None] * binormal
    return position, tangent, HELIX_KAPPA * normal, u


def helix_problem(mode: str) -> oe.Problem:
    (p0, p1), (t0, t1), _, (u0, u1) = helix([0.0, 1.0])
    return oe.problem_from_dict({
        "curve": {"dimension": 3, "closed": False, "length": 1.0, "holonomy": 0.0},
        "stiffness": {"profile": "constant", "value": 1.0},
        "ends": {"start": {"position": p0.tolist(), "tangent": t0.tolist(), "normal": u0.tolist()},
                 "end": {"position": p1.tolist(), "tangent": t1.tolist(), "normal": u1.tolist()}},
        "initial": {"shape": "helix", "turns": 1}, "solver": {"mode": mode}})


def test_necessary_condition_holds_on_the_helix_and_fails_on_the_reversed_moment():
    s = np.linspace(0.0, 1.0, 201)
    position, tangent, dtangent, _ = helix(s)
    rho, a, b = np.ones_like(s), np.zeros(3), np.array([0.0, 0.0, 1 / HELIX_C])
    # ϱ⟨T×T', a×γ + b − μT⟩ = ⟨κB, κB⟩ = κ² for the elastic helix ...
    good = necessary_condition_check(rho, position, tangent, dtangent, a, b, HELIX_TAU)
    assert good["passed"] and good["min"] == pytest.approx(HELIX_KAPPA ** 2, rel=1e-12)
    # ... and −κ² for the same curve with the moment reversed (b → −b, μ → −μ): not elastic with these constants
    bad = necessary_condition_check(rho, position, tangent, dtangent, a, -b, -HELIX_TAU)
    assert not bad["passed"] and bad["min"] == pytest.approx(-HELIX_KAPPA ** 2, rel=1e-12)
    # violated on a tenth of the curve only: still failed
    mixed = necessary_condition_check(rho, position, tangent, dtangent * np.where(s < 0.1, -1.0, 1.0)[:, None],
                                      a, b, HELIX_TAU)
    assert not mixed["passed"] and mixed["min"] < 0


@pytest.mark.parametrize("mode", ["minimize", "stationary"])
def test_helix_curvature_mu_and_equiv1(mode):
    sol = oe.solve(helix_problem(mode))
    assert sol.status == "solved", sol.message
    s = np.asarray(sol.s)
    position, tangent, _, _ = helix(s)
    tol, N, d = sol.solver["tol"], sol.solver["intervals"], sol.solver["degree"]
    markov = 2 * d * d * N  # bound on differentiating a degree-d polynomial error on intervals of L/N (L = 1)
    assert np.max(np.linalg.norm(np.asarray(sol.position) - position, axis=1)) <= tol
    assert np.max(np.linalg.norm(np.asarray(sol.tangent) - tangent, axis=1)) <= markov * tol
    assert sol.energy == pytest.approx(0.5 * HELIX_KAPPA ** 2, rel=tol)
    # κ₁, κ₂ in the parallel frame from the prescribed start normal U(0) = N(0): their definition κᵢ = −⟨T', Nᵢ⟩
    exact = -HELIX_KAPPA * np.column_stack([np.cos(HELIX_TAU * s), np.sin(HELIX_TAU * s)])
    assert np.max(np.abs(np.asarray(sol.curvature) - exact)) <= markov ** 2 * tol
    # the constants: a along the axis, μ − c·a₃ = τ (see above), condition 4 re-integrated independently
    a = np.asarray(sol.multipliers["a"])
    scale = max(1.0, np.linalg.norm(a))
    assert np.linalg.norm(a[:2]) <= 1e-9 * scale
    assert sol.multipliers["mu"] - HELIX_C * a[2] == pytest.approx(HELIX_TAU, rel=1e-9)
    figures = independent.assert_agrees(sol)
    # Equiv1 holds on the exact curve; T'' is the second derivative of the state polynomials, so the residual
    # is bounded by M² times their error (Markov), which the re-integration distance measures
    assert sol.residuals["equiv1"] <= markov ** 2 * max(figures["position"], 1e-13)
    assert sol.certificate["necessary_condition"]["passed"]
    assert sol.certificate["necessary_condition"]["min"] == pytest.approx(HELIX_KAPPA ** 2, rel=1e-6)


# ---------------------------------------------------------------------------------------------- pinned–pinned
def pinned_pinned_exact(gap: float, length: float = 1.0, rho: float = 1.0) -> tuple[float, float]:
    """(force a₁, energy B) of the first pinned–pinned mode (NOTES.md): 2E(m)/K(m) − 1 = gap/L,
    a₁ = ϱ(2K/L)², L·B = 8ϱK(E − (1 − m)K)."""
    m = brentq(lambda m: 2 * ellipe(m) / ellipk(m) - 1 - gap / length, 1e-12, 1 - 1e-12, xtol=1e-15)
    K, E = ellipk(m), ellipe(m)
    return rho * (2 * K / length) ** 2, 8 * rho * K * (E - (1 - m) * K) / length


def test_pinned_pinned_force_in_the_plane():
    sol = oe.solve(problem("pinned_pinned"))
    assert sol.status == "solved", sol.message
    force, energy = pinned_pinned_exact(0.5)
    assert sol.energy == pytest.approx(energy, rel=1e-8)
    assert sol.multipliers["a"][0] == pytest.approx(force, rel=1e-7)
    assert abs(sol.multipliers["a"][1]) < 1e-7 * force and abs(sol.multipliers["c"]) < 1e-7 * force
    independent.assert_agrees(sol)


def test_pinned_pinned_in_space_force_mu_and_equiv1():
    # the planar elastica embedded in R³: a₃ᴰ = −(a, 0) = (−a₁, 0, 0) (on the chord axis, so unchanged by the
    # rotation about it that the problem leaves free), b₃ᴰ ∝ c = 0, μ = 0; Equiv1 with a large force term
    data = problem("pinned_pinned").to_dict()
    data["curve"]["dimension"] = 3
    for end in data["ends"].values():
        end["position"] = end["position"] + [0.0]
    data["initial"] = {"shape": "arc"}
    sol = oe.solve(oe.problem_from_dict(data))
    assert sol.status == "solved", sol.message
    force, energy = pinned_pinned_exact(0.5)
    assert sol.energy == pytest.approx(energy, rel=1e-8)
    assert np.allclose(sol.multipliers["a"], [-force, 0.0, 0.0], rtol=0, atol=1e-6 * force)
    assert np.linalg.norm(sol.multipliers["b"]) < 1e-6 * force and abs(sol.multipliers["mu"]) < 1e-8 * force
    figures = independent.assert_agrees(sol)
    markov = 2 * sol.solver["degree"] ** 2 * sol.solver["intervals"]
    assert sol.residuals["equiv1"] <= markov ** 2 * max(figures["position"], 1e-13)
