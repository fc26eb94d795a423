"""Every reported field within tol, with an honest estimate per field (issue 10 §1).

Truth: the constant-moment curves of NOTES.md (a = 0, ϱκ = c exactly with c = 2πk/∫ϱ⁻¹; the exact curve is
scipy's DOP853 integration of κ = c/ϱ with ϱ evaluated independently of the package, tests/independent.py),
including stiffness contrasts r = max ϱ / min ϱ up to 1e4 (sinusoid of amplitude 1 with offset (r+1)/(r−1)).
Honesty as the issue states it: true/2 ≤ estimate ≤ 100·true wherever the true error is above the 1e-12 floor
of Ipopt's tolerance and double precision; and true ≤ tol whenever the status is solved. The scales are the
README's (Accuracy): position / L, tangent absolute, curvature / max|κ|, Λ / (max ½ϱκ² + |a|), a / (ϱ_ref/L²),
c / (ϱ_ref/L), energy / max(B, ϱ_ref/L).
"""

import numpy as np
import pytest

import independent
import ocp_elastica as oe
from conftest import constant_moment_exact, problem
from ocp_elastica.status import gated_keys

FLOOR = 1e-12
EXACT_RTOL = 3e-14  # the reference curve's tolerance (at 1e-12 its own error is above the floor)


def honest(estimate: float, true: float) -> bool:
    return true < FLOOR or true / 2 <= estimate <= 100 * true


def true_errors(sol: oe.Solution, n: int, k: int, offset: float, s: np.ndarray | None = None) -> dict:
    """The true error of each field of ``sol`` (or of ``sol.evaluate(s)``) against the constant-moment curve."""
    c, B = constant_moment_exact(n, k, 1.0, offset)
    rho = independent.stiffness(sol.problem["stiffness"], True)
    L = sol.length
    rho_ref = independent.reference_stiffness(rho, L)
    if s is None:
        s, position, tangent, kappa = (np.asarray(sol.s), np.asarray(sol.position), np.asarray(sol.tangent),
                                       np.asarray(sol.curvature))
    else:
        dense = sol.evaluate(s)
        position, tangent, kappa = dense["position"], dense["tangent"], dense["curvature"]
    grid = np.union1d(s, [0.0])
    exact = independent.planar_curve(rho, np.zeros(2), c, 0.0, np.zeros(2), grid, EXACT_RTOL)
    exact = exact[np.searchsorted(grid, s)]
    kappa_exact = c / rho(s)
    t_exact = np.column_stack([np.cos(exact[:, 0]), np.sin(exact[:, 0])])
    lam_exact = 0.5 * rho(s) * kappa_exact ** 2
    out = {"position": float(np.max(np.linalg.norm(position - exact[:, 1:3], axis=1)) / L),
           "tangent": float(np.max(np.linalg.norm(tangent - t_exact, axis=1))),
           "curvature": float(np.max(np.abs(kappa - kappa_exact)) / np.max(np.abs(kappa_exact))),
           "a": float(np.linalg.norm(sol.multipliers["a"])) * L * L / rho_ref,
           "c": abs(sol.multipliers["c"] - c) * L / rho_ref,
           "energy": abs(sol.energy - B) / max(B, rho_ref / L)}  # the README's scale: B < ϱ_ref/L at contrast 1e4
    if len(s) == len(sol.s):
        out["Lambda"] = float(np.max(np.abs(np.asarray(sol.multipliers["Lambda"]) - lam_exact))
                              / np.max(lam_exact))
    return out


def check_fields(sol: oe.Solution, n: int, k: int, offset: float) -> dict:
    tol = sol.solver["tol"]
    true = true_errors(sol, n, k, offset)
    est = sol.error_estimate
    assert sol.status == "solved", sol.message
    for field, value in true.items():
        assert value <= tol, (field, value, tol)
        assert honest(est[field], value), (field, est[field], value)
        if field in gated_keys(False):  # the constant-moment curves are not a family: every estimate is gated
            assert est[field] <= tol, (field, est)
    return true


@pytest.mark.parametrize("name,n,k,tol", [("paper_planar_3fold_k1", 3, 1, 1e-4), ("paper_planar_3fold_k1", 3, 1, 1e-8),
                                          ("paper_planar_5fold_k3", 5, 3, 1e-6), ("paper_planar_5fold_k3", 5, 3, 1e-10)])
def test_every_field_within_tol_with_honest_estimates(name, n, k, tol):
    check_fields(oe.solve(problem(name, solver__tol=tol, solver__intervals=8)), n, k, 1.5)


@pytest.mark.parametrize("contrast,tol", [(1e2, 1e-8), (1e4, 1e-6), (1e3, 1e-10)])
def test_stiffness_contrast(contrast, tol):
    # a representative part of the sweep below (at contrast 1e4 the single-mesh estimate is honest where the
    # halved-mesh one overshot the position error 130×)
    offset = (contrast + 1) / (contrast - 1)
    sol = oe.solve(problem("paper_planar_3fold_k1", stiffness__offset=offset, solver__tol=tol,
                           solver__max_intervals=1024))
    check_fields(sol, 3, 1, offset)
    assert sol.solver["solves"] == len(sol.mesh["history"])  # no check solve on a halved mesh


@pytest.mark.benchmark
@pytest.mark.parametrize("contrast", [1e3, 1e4])
@pytest.mark.parametrize("tol", [1e-4, 1e-6, 1e-8, 1e-10])
def test_stiffness_contrast_sweep(contrast, tol):
    offset = (contrast + 1) / (contrast - 1)
    sol = oe.solve(problem("paper_planar_3fold_k1", stiffness__offset=offset, solver__tol=tol,
                           solver__max_intervals=4096))
    if sol.status == "solved":
        check_fields(sol, 3, 1, offset)
    print(contrast, tol, sol.status, sol.mesh["intervals"], sol.error_estimate)


def test_dense_output_has_the_accuracy_of_the_samples_at_any_s_also_loaded(tmp_path):
    # the samples miss tol on the tangent and the curvature when read off the polynomials (issue 10); the
    # reconstruction gives every s the mesh points' accuracy, identically after a JSON round trip
    sol = oe.solve(problem("paper_planar_3fold_k1", solver__tol=1e-8))
    s = np.random.default_rng(1).uniform(0.0, sol.length, 997)
    loaded = oe.Solution.load(sol.save(tmp_path / "s.json"))
    for which in (sol, loaded):
        true = true_errors(which, 3, 1, 1.5, s)
        for field in ("position", "tangent", "curvature"):
            assert true[field] <= 1e-8, (field, true)
    a, b = sol.evaluate(s), loaded.evaluate(s)
    assert all(np.array_equal(a[key], b[key]) for key in ("position", "tangent", "curvature"))


def test_reconstruction_is_superconvergent_where_the_polynomials_are_not():
    # same solve: the polynomials' derivative (κ) misses the closed form by orders more than the reconstruction
    sol = oe.solve(problem("paper_planar_3fold_k1", solver__intervals=16, solver__refine=False))
    from ocp_elastica.collocation import scheme
    from ocp_elastica.mesh import Mesh
    from ocp_elastica.trajectory import Trajectory

    c = sol.collocation
    mesh = Mesh(np.asarray(c["edges"]), scheme(c["scheme"], c["degree"]))
    e = np.zeros((0, 0))
    s = np.linspace(0.0, sol.length, 301)
    _, slopes = Trajectory(mesh, np.asarray(c["nodes"]), np.asarray(c["end"]), e, e, e).states(s / sol.length)
    c_exact, _ = constant_moment_exact(3, 1)
    rho = independent.stiffness(sol.problem["stiffness"], True)(s)
    polynomial = np.max(np.abs(slopes[0] / sol.length - c_exact / rho)) * np.max(rho) / c_exact
    reconstructed = true_errors(sol, 3, 1, 1.5, s)["curvature"]
    assert reconstructed < 1e-3 * polynomial, (reconstructed, polynomial)


def test_certificate_reports_every_field_and_keeps_its_keys():
    sol = oe.solve(problem("paper_planar_3fold_k1", solver__intervals=24, solver__refine=False))
    cert = sol.certificate
    for key in ("deviation", "closure", "gaps", "turning_number", "end_position", "integrator", "tolerance",
                "passed", "tangent", "curvature", "Lambda"):
        assert key in cert
    # same start point and constants as the independent DOP853 re-integration, on a grid of d + 2 points per
    # interval against its 401 samples: the same deviations to within the grids' difference
    independent_figures = independent.check(sol)
    for key, name in (("deviation", "position"), ("tangent", "tangent"), ("curvature", "curvature")):
        value = independent_figures[name]
        assert value < FLOOR or 0.5 * value <= cert[key] <= 2 * value, (key, cert[key], value)
        assert cert[key] <= 2 * value + FLOOR, (key, cert[key], value)
