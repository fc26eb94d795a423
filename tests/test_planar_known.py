"""Planar regression on known exact solutions (numbers from ../shared/NOTES.md and issue 2)."""

import math

import numpy as np
import pytest

import ocp_elastica as oe
import independent
from conftest import constant_moment_exact, problem, shipped, solve_shipped

PAPER = [(3, 1), (3, 2), (3, 4), (3, 7), (5, 1), (5, 3), (5, 6), (5, 11)]


@pytest.mark.parametrize("n,k", PAPER)
def test_paper_examples_are_constant_moment_curves(n, k):
    # the minimiser of turning number k on n whole stiffness periods is the constant-moment curve (a = 0);
    # the collocation energy is a Gauss quadrature of a periodic integrand, so it is exact to rounding: measured
    # 1e-16 … 1.5e-15 relative on the eight files since the collocation slopes come from the node values' changes
    # (4e-14 … 1.3e-13 before: the slopes' sums rounded at ε·θ̂, θ̂ up to 2πk)
    sol = oe.solve(problem(f"paper_planar_{n}fold_k{k}"))
    c_exact, B_exact = constant_moment_exact(n, k)
    assert sol.status == "solved", sol.message
    assert sol.turning_number == k
    assert sol.multipliers["c"] == pytest.approx(c_exact, rel=1e-9)
    assert sol.energy == pytest.approx(B_exact, rel=1e-14)
    # a in units of ϱ_ref / L² (the curve's own scale: ϱκ ~ c)
    rho_ref = np.mean(sol.stiffness)
    assert np.linalg.norm(sol.multipliers["a"]) * sol.length ** 2 / rho_ref < 1e-9 * sol.length
    assert sol.certificate["passed"] and sol.residuals["reintegration"] <= sol.solver["tol"]


@pytest.mark.parametrize("m", [1, 2, 3])
def test_m_fold_circle_energy(m):
    r, L = 2.0, 5.0
    sol = oe.solve(problem("circle_3fold", curve__turning_number=m, initial__turns=m))
    assert sol.status == "solved"
    assert sol.energy == pytest.approx(2 * math.pi ** 2 * m ** 2 * r / L, rel=1e-10)
    assert np.allclose(sol.curvature, 2 * math.pi * m / L, rtol=1e-8)
    assert np.linalg.norm(sol.multipliers["a"]) < 1e-9


@pytest.mark.parametrize("mode", ["minimize", "stationary"])
def test_figure_eight(mode):
    sol = oe.solve(problem("figure_eight", solver__mode=mode))
    assert sol.status == "solved", sol.message
    assert sol.turning_number == 0
    assert sol.energy * sol.length == pytest.approx(56.21980487066069, rel=1e-9)


@pytest.mark.parametrize("mode", ["minimize", "stationary"])
@pytest.mark.parametrize("scheme", ["legendre", "radau"])
def test_pinned_pinned_elastica(mode, scheme):
    sol = oe.solve(problem("pinned_pinned", solver__mode=mode, solver__scheme=scheme))
    assert sol.status == "solved", sol.message
    assert round(sol.length * sol.energy, 8) == pytest.approx(5.70059176, abs=1e-8)
    # natural conditions at the pinned ends: ϱκ = 0
    assert abs(sol.curvature[0]) < 1e-6 and abs(sol.curvature[-1]) < 1e-6


def test_stationary_polishes_paper_rounded_constants():
    sol = oe.solve(problem("paper_planar_3fold_k1_shooting"))
    assert sol.status == "solved", sol.message
    assert sol.solver["iterations"] <= 6
    assert sol.multipliers["c"] == pytest.approx(0.37267799624996495, rel=1e-9)
    assert sol.energy == pytest.approx(1.1708024551734544, rel=1e-9)


@pytest.mark.parametrize("phi", [0.0, 1.1])
def test_circle_is_stationary_for_cosine_stiffness(phi, tmp_problem):
    # ϱ = α + β cos(s/R − φ) on a circle of radius R: ϱκ = ϱ/R is affine in γ, so the circle solves
    # ϱκ = −⟨Ja, γ⟩ + c; B = πα/R. Stationary mode from a circle guess must return it.
    R, alpha, beta = 0.7, 1.3, 0.5
    path = tmp_problem(f"""
[curve]
closed = true
length = {2 * math.pi * R!r}
[stiffness]
profile = "sinusoid"
amplitude = {beta}
offset = {alpha}
phase = {math.pi / 2 - phi!r}
wavenumber = {1 / R!r}
[initial]
shape = "circle"
[solver]
mode = "stationary"
""")
    sol = oe.solve(oe.load_problem(path))
    assert sol.status == "solved", sol.message
    assert sol.energy == pytest.approx(math.pi * alpha / R, rel=1e-10)
    pos = np.asarray(sol.position)
    centre = np.array([0.0, R])  # γ(0) = 0, T(0) = e₁, turning left
    assert np.max(np.abs(np.linalg.norm(pos - centre, axis=1) - R)) < 1e-10


@pytest.mark.parametrize("name", ["clamped_gaussian_bump", "paper_planar_3fold_k2", "closed_table_stiffness"])
def test_modes_agree_on_minimisers(name):
    a = oe.solve(problem(name, solver__mode="minimize"))
    b = oe.solve(problem(name, solver__mode="stationary", initial__shape="file", initial__path=_save(a, name)))
    assert a.status == b.status == "solved"
    assert b.energy == pytest.approx(a.energy, rel=1e-9)
    assert np.max(np.abs(np.subtract(a.position, b.position))) < 1e-8 * a.length
    assert np.allclose(a.multipliers["a"], b.multipliers["a"], atol=1e-7 * max(1, np.abs(a.multipliers["a"]).max()))
    assert b.multipliers["c"] == pytest.approx(a.multipliers["c"], rel=1e-7, abs=1e-9)


def _save(sol, name):
    import tempfile
    from pathlib import Path

    path = Path(tempfile.mkdtemp()) / f"{name}.json"
    sol.save(path)
    return str(path)


def test_lambda_satisfies_its_ode():
    # Λ' = −½ϱ'κ² (curvature theorem for elastic curves) with Λ = ½ϱκ² − ⟨a, T⟩ from the multipliers
    sol = oe.solve(problem("clamped_gaussian_bump", output__samples=2001))
    s = np.asarray(sol.s)
    lam = np.asarray(sol.multipliers["Lambda"])
    from ocp_elastica.stiffness import make_profile

    _, drho = make_profile(sol.problem["stiffness"], False).evaluate(s)
    kappa = np.asarray(sol.curvature)
    dlam = np.gradient(lam, s, edge_order=2)
    expected = -0.5 * drho * kappa ** 2
    assert np.max(np.abs(dlam - expected)[5:-5]) < 1e-4 * np.max(np.abs(expected))


def test_inflection_points_are_collinear():
    # Hafner theorem: inflection points lie on ⟨Ja, x⟩ = c
    sol = oe.solve(problem("clamped_gaussian_bump", output__samples=4001))
    kappa, pos = np.asarray(sol.curvature), np.asarray(sol.position)
    a, c = np.asarray(sol.multipliers["a"]), sol.multipliers["c"]
    idx = np.nonzero(np.sign(kappa[1:]) != np.sign(kappa[:-1]))[0]
    assert len(idx) >= 2
    for i in idx:
        w = kappa[i] / (kappa[i] - kappa[i + 1])
        x = (1 - w) * pos[i] + w * pos[i + 1]
        assert abs(-a[1] * x[0] + a[0] * x[1] - c) < 1e-6 * np.linalg.norm(a) * sol.length


ORDER_PROBLEM = """
[curve]
closed = false
length = 2.0
[stiffness]
profile = "sinusoid"
amplitude = 0.5
offset = 1.0
phase = 0.3
wavenumber = 3.0
[ends]
start = { position = [0.0, 0.0], tangent = [1.0, 0.0] }
end = { position = [1.5, 0.3] }
"""


@pytest.mark.parametrize("scheme,degree,order", [("legendre", 1, 2), ("legendre", 2, 4), ("legendre", 3, 6),
                                                 ("radau", 2, 3), ("radau", 3, 5)])
def test_energy_converges_at_the_scheme_order(scheme, degree, order, tmp_problem):
    # Gauss–Legendre collocation with d points is superconvergent of order 2d at the mesh points and for the
    # energy (a Gauss quadrature); Radau IIA of order 2d − 1. Non-periodic stiffness (1.9 periods on [0, L]),
    # so no spectral accident; the reference is degree 7 on 64 intervals (error < 1e-13). Measured
    # between N = 16 and 32, where all five are in their asymptotic range (observed 2.01, 3.99, 5.97, 2.99, 4.64).
    base = oe.load_problem(tmp_problem(ORDER_PROBLEM))
    ref = oe.Solver(base.replace(solver__degree=7, solver__intervals=64)).solve().energy
    errors = []
    for N in (16, 32):  # fixed meshes: one Solver each, no refinement
        sol = oe.Solver(base.replace(solver__scheme=scheme, solver__degree=degree, solver__intervals=N)).solve()
        errors.append(abs(sol.energy - ref))
    observed = math.log2(errors[0] / errors[1])
    assert abs(observed - order) < 0.6, (errors, observed)


@pytest.mark.parametrize("name", shipped(2))
def test_shipped_planar_problems_certify(name):
    sol = solve_shipped(name)
    assert sol.residuals["euler_lagrange"] < 1e-6
    # not only the project's own certificate: scipy re-integration of the Hafner equation with ϱ from the file
    independent.assert_agrees(sol)
