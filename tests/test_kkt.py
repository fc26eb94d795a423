"""Minimize re-solves by Newton on the KKT system (ocp_elastica/kkt.py): the condensed solve and its inertia against
dense linear algebra, the re-solve against Ipopt's re-solve, a cold solve and exact elasticae, the fallback to
Ipopt when Newton fails or lands on a degenerate point."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import ocp_elastica as oe
from ocp_elastica import inertia, kkt
from ocp_elastica.solve import Solver

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"


def _problem(name: str, **changes) -> oe.Problem:
    return oe.load_problem(PROBLEMS / f"{name}.toml").replace(**changes)


def _kkt_at_solution(name: str, **changes) -> tuple:
    """(KKTNewton, the KKT matrix's non-zeros and residual at the solved point, the dense KKT matrix)."""
    solver = Solver(_problem(name, **changes))
    solver.solve()
    nlp, _, derivatives = solver._own_nlp
    newton = kkt.KKTNewton(nlp, derivatives, solver.layout, solver.model.n_branch)
    p = np.concatenate([solver.rho_points, solver.model.boundary_params])
    values, F, _ = newton._matrix(solver._warm, p, solver._warm_lam[:newton.n_eq])
    dense = np.asarray(ca.DM(newton.sparsity, values))
    return newton, values, F, dense


@pytest.mark.parametrize("name, changes", [
    ("pinned_pinned", {"solver__intervals": 6, "solver__degree": 3}),
    ("paper_planar_3fold_k1", {"solver__intervals": 8, "solver__degree": 4}),
    ("rod3d_free_tangent", {"solver__intervals": 4, "solver__degree": 3}),  # path rows: the QR null space
    ("closed3d_gaussian_bumps", {"solver__intervals": 6, "solver__degree": 3}),  # the symmetry row in the border
])
def test_condensed_kkt_solve_and_inertia_equal_dense_linear_algebra(name, changes):
    newton, values, F, dense = _kkt_at_solution(name, **changes)
    assert np.allclose(dense, dense.T, rtol=0, atol=1e-14 * np.max(np.abs(dense)))
    factors = newton._blocks.factorise(values)
    x, negative, null = newton._blocks.apply(factors, F), factors.negative, factors.null
    want = np.linalg.solve(dense, F)
    # two backward-stable solves of one system agree to about cond(K)·eps relative
    assert np.max(np.abs(x - want)) <= 10 * np.linalg.cond(dense) * np.finfo(float).eps * np.max(np.abs(want))
    # the chord steps' solve by the explicit inverses of the private blocks and their Schur complement: the same
    # bound (the inverses' columns are such solves, their products add rounding of the same order)
    newton._blocks.densify(factors)
    assert factors.dense
    x = newton._blocks.apply(factors, F)
    assert np.max(np.abs(x - want)) <= 10 * np.linalg.cond(dense) * np.finfo(float).eps * np.max(np.abs(want))
    eig = np.linalg.eigvalsh(dense)
    assert null == 0 and negative == np.sum(eig < 0) == newton.n_eq  # a strict minimiser: n_neg(K) = equality rows
    # the Hessian's sign flipped (a maximiser's KKT matrix): the count follows the dense one
    n_w = newton.n_w
    rows, cols = (np.asarray(v) for v in newton.sparsity.get_triplet())
    flipped = np.where((rows < n_w) & (cols < n_w), -values, values)
    negative = newton._blocks.factorise(flipped).negative
    flipped_dense = np.asarray(ca.DM(newton.sparsity, flipped))
    assert negative == np.sum(np.linalg.eigvalsh(flipped_dense) < 0) > newton.n_eq


# the shipped minimize problems and a small step of a parameter each (the kind of change a sweep makes)
STEPS = [("pinned_pinned", "ends__end__position", [0.53, 0.0]),
         ("paper_planar_3fold_k1", "stiffness__amplitude", 1.03),
         ("paper_planar_3fold_k2", "stiffness__amplitude", 1.02),
         ("clamped_gaussian_bump", "curve__length", 1.01),
         ("sinusoid_open_pinned_clamped", "curve__length", 2.02),
         ("rod3d_free_tangent", "curve__length", 1.01)]


@pytest.mark.parametrize("name, field, value", STEPS)
def test_kkt_re_solve_equals_ipopts_re_solve_and_a_cold_solve(name, field, value, monkeypatch):
    problem = _problem(name)
    newton_solver, ipopt_solver = Solver(problem), Solver(problem)
    newton_solver.solve()
    ipopt_solver.solve()
    got = newton_solver.solve(**{field: value})
    monkeypatch.setattr(kkt, "ENABLED", False)
    ipopt = ipopt_solver.solve(**{field: value})
    cold = Solver(problem.replace(**{field: value})).solve()
    assert got.status == ipopt.status == cold.status == "solved"
    assert got.solver["method"] == "kkt-newton" and ipopt.solver["method"] == "ipopt"
    assert got.solver["ipopt_status"] == "Newton_Converged" and got.solver["iterations"] <= 10
    # all three converge to Ipopt's tolerance (1e-12 on these files) at the same minimiser. The energy is first
    # order in the constraint residual: ΔB ≈ λ·Δg with |λ| up to 48 (pinned–pinned), so Ipopt's last iterate,
    # max |g| ≤ 1e-12, may be ~1e-11 off the root; measured: ≤ 1.6e-12 relative (pinned–pinned 0.5 → 0.53, where
    # Newton's is 1.7e-13 from the exact elastica and Ipopt's 1.4e-12, see the next test), 1e-14 elsewhere.
    # The constants (multipliers, conditioned by the KKT matrix) measured to ≤ 3e-12 relative to Ipopt's
    # re-solve, asserted to 2e-11 (a cold solve may find the mirror image: the same energy, opposite constants)
    for other in (ipopt, cold):
        assert abs(got.energy - other.energy) <= 5e-12 * abs(other.energy)
    want = np.asarray(ipopt.collocation["constants"])
    assert np.max(np.abs(np.asarray(got.collocation["constants"]) - want)) <= 2e-11 * max(np.max(np.abs(want)), 1.0)


def _elastica_energy(gap: float) -> float:
    """NOTES.md, pinned–pinned first mode, ϱ = L = 1: L·B = 8K(E − (1 − m)K) with 2E(m)/K(m) − 1 = gap."""
    from scipy.optimize import brentq
    from scipy.special import ellipe, ellipk

    m = brentq(lambda m: 2 * ellipe(m) / ellipk(m) - 1 - gap, 1e-9, 1 - 1e-9, xtol=1e-15)
    K, E = ellipk(m), ellipe(m)
    return float(8 * K * (E - (1 - m) * K))


def test_kkt_re_solves_reach_the_exact_pinned_pinned_elastica():
    """From gap 0.5 L to 0.53 L, to 0.3 L (a large step: 4 Newton steps) and back to 0.5 L, each as a re-solve."""
    assert abs(_elastica_energy(0.5) - 5.700591761515525) <= 1e-14 * 5.7  # NOTES.md's figure
    solver = Solver(_problem("pinned_pinned"))
    solver.solve()
    for gap in (0.53, 0.3, 0.5):
        sol = solver.solve(ends__end__position=[gap, 0.0])
        assert sol.solver["method"] == "kkt-newton" and sol.status == "solved"
        # the collocation error of 64 × 5 on this smooth curve and the root to rounding: measured 1.7e-13 (0.53;
        # Ipopt's re-solve 1.4e-12), 1.3e-14 and 2.7e-14
        exact = _elastica_energy(gap)
        assert abs(sol.energy - exact) <= 1e-12 * exact


def test_a_failed_kkt_newton_falls_back_to_ipopt_and_says_so():
    """Turning the end position by 90° about the start is a rigid rotation of the curve: a far point for Newton
    in the gauge T(0) ≈ e₁ (its line search fails), which Ipopt still solves, to the same energy."""
    solver = Solver(_problem("pinned_pinned"))
    first = solver.solve()
    sol = solver.solve(ends__end__position=[0.0, 0.5])
    assert sol.status == "solved" and sol.solver["method"] == "ipopt"
    assert sol.solver["newton_failure"] and sol.solver["newton_iterations"] >= 0
    assert abs(sol.energy - first.energy) <= 1e-12 * first.energy


def test_a_kkt_point_that_is_no_minimiser_is_not_accepted():
    """At a KKT point whose KKT matrix has more negative eigenvalues than equality rows (here the solved point
    with the Hessian's sign flipped: a maximiser's matrix, n_neg > n_eq) the residual is zero but
    the re-solve is not converged, and says why."""
    newton, values, F, _ = _kkt_at_solution("pinned_pinned", solver__intervals=8, solver__degree=4)
    rows, cols = (np.asarray(v) for v in newton.sparsity.get_triplet())
    hessian = (rows < newton.n_w) & (cols < newton.n_w)
    matrix = newton._matrix
    newton._matrix = lambda *args: [np.where(hessian, -1.0, 1.0) * matrix(*args)[0], *matrix(*args)[1:]]
    solver = Solver(_problem("pinned_pinned", solver__intervals=8, solver__degree=4))
    solver.solve()
    solver_w, lam = solver._warm, solver._warm_lam
    p = np.concatenate([solver.rho_points, solver.model.boundary_params])
    got = newton.solve(solver_w, lam, p, 1e-12)
    assert not got.converged and got.iterations == 0 and "not a minimiser" in got.reason
    newton._matrix = matrix
    assert newton.solve(solver_w, lam, p, 1e-12).converged


def test_the_first_solve_and_stationary_mode_do_not_use_kkt_newton():
    solver = Solver(_problem("pinned_pinned"))
    assert solver.solve().solver["method"] == "ipopt" and solver._kkt is None
    stationary = Solver(_problem("paper_planar_3fold_k1_shooting"))
    stationary.solve()
    assert stationary.solve(stiffness__amplitude=1.01).solver["method"] == "newton" and stationary._kkt is None


def test_singular_private_blocks_raise_singular_pivot():
    newton, values, F, _ = _kkt_at_solution("pinned_pinned", solver__intervals=4, solver__degree=3)
    n_w = newton.n_w
    rows, cols = (np.asarray(v) for v in newton.sparsity.get_triplet())
    with pytest.raises(inertia.SingularPivot):
        newton._blocks.factorise(np.where((rows >= n_w) | (cols >= n_w), 0.0, values))  # no constraint rows


def test_later_re_solves_reuse_the_kept_factorisation(monkeypatch):
    """After the first re-solve (one full step, its factorisation kept with its inertia), re-solves along a
    sequence of end positions take chord steps only, to the same minimiser as Ipopt's re-solves."""
    problem = _problem("pinned_pinned")
    newton_solver, ipopt_solver = Solver(problem), Solver(problem)
    newton_solver.solve()
    ipopt_solver.solve()
    for i, gap in enumerate((0.51, 0.52, 0.53)):
        monkeypatch.setattr(kkt, "ENABLED", True)
        got = newton_solver.solve(ends__end__position=[gap, 0.0])
        monkeypatch.setattr(kkt, "ENABLED", False)
        want = ipopt_solver.solve(ends__end__position=[gap, 0.0])
        assert got.solver["method"] == "kkt-newton" and got.status == "solved"
        assert (got.solver["newton_chord_steps"] == got.solver["newton_iterations"]) == (i > 0)
        assert abs(got.energy - want.energy) <= 5e-12 * want.energy  # see the test against Ipopt's re-solve
