"""Newton's method on the square stationary system (ocp_elastica/newton.py): the condensed linear algebra against
a dense solve of the whole Jacobian, the same solution as Ipopt on the shipped stationary problems, the fallback
to Ipopt, warm re-solves in a few steps."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import ocp_elastica as oe
from ocp_elastica import newton
from ocp_elastica.solve import Solver
from ocp_elastica.status import ipopt_tolerance
from ocp_elastica.transcription import _sparse, transcribe

import independent

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
STATIONARY = ["paper_3d_right_stationary", "paper_planar_3fold_k1_shooting"]


def _problem(name: str, **changes) -> oe.Problem:
    return oe.load_problem(PROBLEMS / f"{name}.toml").replace(**changes)


def _system(solver: Solver) -> tuple:
    """(Newton, g, Jacobian non-zeros, dense J on the equality rows, x0, p) at the solver's initial point."""
    nlp, layout, _, derivatives = transcribe(solver.model, solver.scheme, solver.mesh, minimize=False)
    nt = newton.Newton(nlp, derivatives.triplets, layout, solver.model.n_branch)
    p = np.concatenate([solver.rho_points, solver.model.boundary_params])
    x0 = solver._initial_w()
    g, J = derivatives["jac_g"](x0, p)
    dense = np.asarray(ca.densify(J))[:nt.n_eq]
    entries = np.asarray(derivatives.triplets.function(x0, p)[1]).ravel()  # the condensation's input order
    return nt, np.asarray(g).ravel(), entries, dense, x0, p


@pytest.mark.parametrize("name, changes", [
    ("paper_planar_3fold_k1_shooting", {"solver__intervals": 6, "solver__degree": 3}),
    ("paper_3d_right_stationary", {"solver__intervals": 5, "solver__degree": 4}),
    ("pinned_pinned", {"solver__mode": "stationary", "solver__intervals": 4, "solver__degree": 3}),
    ("rod3d_clamped_clamped", {"solver__mode": "stationary", "solver__intervals": 4, "solver__degree": 3}),
])
def test_condensed_step_equals_a_dense_solve_of_the_whole_jacobian(name, changes):
    nt, g, values, dense, _, _ = _system(Solver(_problem(name, **changes)))
    assert nt.square and dense.shape[0] == dense.shape[1]
    # the Schur complement is far smaller than J: mesh-point states, end state, the globals' copies
    assert nt.m == dense.shape[0] - nt.I.size
    want = np.linalg.solve(dense, -g[:nt.n_eq])
    got = nt.step(g, values)
    # two backward-stable solves of one system differ by at most about cond(J)·eps relative (3-D 5 × 4:
    # cond 2.3e5: measured 1.0e-12 on this machine, under 1e-12 on an earlier one)
    bound = np.linalg.cond(dense) * np.finfo(float).eps
    assert np.max(np.abs(got - want)) <= bound * np.max(np.abs(want))
    # and it is a Newton step: the linearised residual vanishes
    assert np.max(np.abs(dense @ got + g[:nt.n_eq])) <= 1e-12 * max(1.0, np.max(np.abs(g)))


def test_minimize_mode_and_non_square_structures_have_no_newton():
    solver = Solver(_problem("paper_3d_right_stationary", solver__mode="minimize", solver__intervals=4,
                             solver__degree=3))
    assert solver.newton is None
    sol = solver.solve()
    assert sol.solver["method"] == "ipopt" and sol.solver["newton_iterations"] == 0
    assert sol.solver["solver_cache"] != "not built"


@pytest.mark.parametrize("name", STATIONARY)
def test_newton_and_ipopt_reach_the_same_solution(name):
    problem = _problem(name)
    by_newton = Solver(problem)
    sol = by_newton.solve()
    assert sol.status == "solved", sol.message
    assert sol.solver["method"] == "newton" and sol.solver["ipopt_status"] == newton.CONVERGED
    assert 1 <= sol.solver["newton_iterations"] == sol.solver["iterations"] <= 5
    assert sol.solver["solver_cache"] == "not built"  # Ipopt was never needed
    by_ipopt = Solver(problem)
    by_ipopt.newton = None
    ref = by_ipopt.solve()
    assert ref.status == "solved" and ref.solver["method"] == "ipopt"
    # both stop at max |g| ≤ ipopt_tolerance(tol) = 1e-11 of the same square system, whose root is isolated
    assert sol.energy == pytest.approx(ref.energy, rel=1e-11)
    for key, value in ref.multipliers.items():
        if key in ("a", "b", "c", "mu") and value is not None:
            assert np.allclose(sol.multipliers[key], value, rtol=0, atol=1e-9), key
    assert sol.certificate["passed"] and ref.certificate["passed"]
    # closures agree to the stopping tolerance of max |g| (1e-11), within which the two roots may differ
    assert sol.certificate["closure"] == pytest.approx(ref.certificate["closure"], rel=1e-2, abs=2e-11)
    assert np.max(np.abs(np.asarray(sol.position) - np.asarray(ref.position))) <= 1e-9 * problem.length


def test_newton_converges_quadratically_to_the_ipopt_tolerance():
    solver = Solver(_problem("paper_3d_right_stationary"))
    nt = solver.newton
    p = np.concatenate([solver.rho_points, solver.model.boundary_params])
    w = solver._initial_w()
    residuals = []
    for _ in range(3):
        g, values = nt._evaluate(w, p)
        residuals.append(np.max(np.abs(g[:nt.n_eq])))
        w = w + nt.step(g, values)
    residuals.append(np.max(np.abs(nt._evaluate(w, p)[0][:nt.n_eq])))
    # from the paper's rounded constants (max |g| ~1e-3): each full step squares the residual (up to a constant,
    # 3.5 and 0.4 here) until rounding
    assert residuals[0] > 1e-4
    assert residuals[1] <= 10 * residuals[0] ** 2 and residuals[2] <= 10 * residuals[1] ** 2
    assert residuals[3] <= ipopt_tolerance(1e-8)


def test_a_failed_newton_falls_back_to_ipopt_and_says_so(monkeypatch):
    monkeypatch.setattr(newton, "MAX_ITERATIONS", 1)  # the paper's constants need 3 steps
    sol = Solver(_problem("paper_3d_right_stationary")).solve()
    assert sol.status == "solved"
    assert sol.solver["method"] == "ipopt" and sol.solver["newton_iterations"] == 1
    assert "not converged in 1 Newton steps" in sol.solver["newton_failure"]
    assert sol.solver["ipopt_status"] == "Solve_Succeeded" and sol.solver["solver_cache"] != "not built"


def test_a_bad_guess_fails_newton_and_ipopt_decides():
    # shooting from constants far from the polished curve: Newton's line search or step limit gives up
    problem = _problem("paper_planar_3fold_k1_shooting", initial__c=0.7)
    sol = Solver(problem).solve()
    assert sol.solver["method"] == "ipopt" and sol.solver["newton_failure"]
    assert sol.solver["ipopt_status"] != newton.CONVERGED


def test_a_re_solve_takes_a_few_newton_steps():
    problem = _problem("paper_3d_right_stationary")
    solver = Solver(problem)
    first = solver.solve()
    again = solver.solve(curve__length=problem.length * 1.002)
    assert first.status == again.status == "solved"
    # the first re-solve: one full step (its factorisation kept), then chord steps with it
    assert again.solver["method"] == "newton" and again.solver["newton_iterations"] <= 8
    assert again.solver["newton_iterations"] - again.solver["newton_chord_steps"] == 1
    fresh = Solver(problem.replace(curve__length=problem.length * 1.002)).solve()
    assert again.energy == pytest.approx(fresh.energy, rel=1e-11)


def test_a_solve_from_a_point_the_predictor_compared_starts_from_that_points_residual():
    # the predictor evaluates max |g| at its prediction and at the last solution, and the solve then starts at one
    # of them with that g kept: starting at the second one gives exactly the solve that evaluates its own g
    problem = _problem("paper_3d_right_stationary")
    solver = Solver(problem)
    solver.solve()
    solver.solve(curve__length=problem.length * 1.001)  # a kept factorisation: the chord steps' start needs g only
    w2 = solver._warm
    solver._reparametrise(problem.replace(curve__length=problem.length * 1.002))  # a new length: w2 is no root
    p = np.concatenate([solver.rho_points, solver.model.boundary_params])
    other = w2 + 1e-6 * np.sin(np.arange(len(w2)))
    tol = ipopt_tolerance(1e-8)
    nt = solver.newton
    kept = nt._kept
    nt._recent = []
    own = nt.solve(w2, p, tol, frozen=True)
    nt._kept = kept
    assert nt.residual(other, p) != nt.residual(w2, p)
    after = nt.solve(w2, p, tol, frozen=True)
    assert own.converged and after.converged and after.iterations == own.iterations >= 2
    assert np.array_equal(after.w, own.w)


@pytest.mark.parametrize("name, field, step", [
    ("paper_3d_right_stationary", "curve__length", 0.0005),  # Newton: chord steps with a kept factorisation
    ("pinned_pinned", "ends__end__position", 0.02),  # minimize: Ipopt from the last solution, no predictor
])
def test_predicted_re_solves_give_the_cold_solution_at_the_new_parameter(name, field, step):
    # a sequence of re-solves along a line of parameter values (the predictor's case: from the third solve on the
    # start is the secant of the last two), each against a fresh Solver at the same value. Both converge to the
    # same tolerance (max |g| ≤ ipopt_tolerance(1e-8) = 1e-12 in scaled units), so they agree to about that
    # times the conditioning: 4e-13 (energy) and 1.4e-13 L (positions) measured; asserted with a margin of ~100
    problem = _problem(name)
    base = problem.length if field == "curve__length" else np.asarray(problem.ends["end"]["position"])
    solver = Solver(problem)
    solver.solve()
    for i in range(1, 5):
        value = base * (1 + step * i) if field == "curve__length" else (base + [step * i, 0.0]).tolist()
        again = solver.solve(**{field: value})
        fresh = Solver(problem.replace(**{field: value})).solve()
        assert again.status == fresh.status == "solved"
        assert again.energy == pytest.approx(fresh.energy, rel=1e-11)
        assert np.max(np.abs(np.asarray(again.position) - np.asarray(fresh.position))) <= 1e-10 * again.length
        if name == "paper_3d_right_stationary" and i > 1:  # chord steps only, with the first re-solve's factorisation
            assert again.solver["method"] == "newton"
            assert again.solver["newton_iterations"] == again.solver["newton_chord_steps"] >= 1


def test_the_secant_predictor_is_second_order_in_the_step():
    # three solutions at L, L(1 + δ), L(1 + 2δ): the secant of the first two predicts the third with an error
    # O(δ²), the second solution (the warm start without a predictor) misses it by O(δ): at δ = 5e-4 the
    # prediction must be ≥ 10× closer (measured: 95×, 7.5e-4 against 7.2e-2 in w); a wrong sign: 2× farther
    problem = _problem("paper_3d_right_stationary")
    L, delta = problem.length, 5e-4
    solver = Solver(problem)
    solver.solve()
    solver.solve(curve__length=L * (1 + delta))
    previous = solver._warm
    solver._reparametrise(solver.problem.replace(curve__length=L * (1 + 2 * delta)))
    p = np.concatenate([solver.rho_points, solver.model.boundary_params])
    predicted = solver._predicted(p)
    exact = Solver(problem.replace(curve__length=L * (1 + 2 * delta)))
    exact.solve()
    truth = exact._warm
    assert np.max(np.abs(predicted - truth)) <= 0.1 * np.max(np.abs(previous - truth))
    # a step off the line of the last two (another parameter changed): no prediction, the last solution
    solver._reparametrise(solver.problem.replace(curve__length=L * (1 + 2 * delta), curve__holonomy=0.1))
    q = np.concatenate([solver.rho_points, solver.model.boundary_params])
    assert np.array_equal(solver._predicted(q), previous)


def test_a_root_on_the_wrong_branch_is_left_to_ipopt():
    # the holonomy row ⟨U(L), target⟩ = 0 holds for h and h − π alike; the branch row ⟨U(L), along⟩ ≥ 0 tells
    # them apart. Started from the curve of holonomy h, the problem of h − π is at a root of its equalities at
    # once, on the wrong branch: Newton must not accept it.
    problem = _problem("paper_3d_right_stationary", solver__intervals=40)
    first = Solver(problem)
    first.solve()
    flipped = Solver(problem.replace(curve__holonomy=problem.curve.holonomy - np.pi), start=first).solve()
    assert flipped.solver["method"] == "ipopt"
    assert flipped.solver["newton_failure"] == "converged to the wrong branch of the end conditions"
    assert flipped.status != "solved" or abs(flipped.holonomy - (problem.curve.holonomy - np.pi)) < 1e-6


@pytest.mark.benchmark
def test_polish_benchmark(capsys):
    """Prints the README's Speed tables of issue 10 (one run): oe.solve against solve_bvp at equal closure gap,
    the shipped stationary problems before (Ipopt only) and after (Newton), re-solves against cold solves, the whole
    call against the single-solve path."""
    pytest.importorskip("scipy")
    from ocp_elastica import polish_bench

    with capsys.disabled():
        runs, text = polish_bench.run(progress=lambda r: print(r, flush=True))
        print("\n" + polish_bench.machine_line() + "\n\n" + text + "\n\n" + polish_bench.first_and_second() + "\n\n"
              + polish_bench.before_after() + "\n\n" + polish_bench.resolves() + "\n\n" + polish_bench.single_solve()
              + "\n\n" + polish_bench.floor_line(), flush=True)
    assert all(r.gap < 1e-6 for r in runs if r.ok)


def test_one_ulp_in_the_constants_moves_the_3d_closure_gap_by_about_1e_12():
    # The 1e-12 level of the polish table: the closure gap of the re-integrated 3-D "right" curve is as
    # sensitive to its constants as this, so a 1-ulp change of a and b alone spreads it over ~1e-13 … 1e-11.
    pytest.importorskip("scipy")
    from ocp_elastica import polish_bench

    problem = oe.load_problem(polish_bench.PROBLEMS / "paper_3d_right_stationary.toml")
    sol = oe.solve(problem)
    assert sol.status == "solved"
    constants = {k: np.asarray(sol.multipliers[k], dtype=float) for k in ("a", "b")}
    base = polish_bench.closure_gap(problem, constants)
    gaps = polish_bench.conditioning_floor(problem, constants, samples=8)
    assert len(set(gaps)) == 8  # every sample perturbed differently
    assert max(abs(g - base) for g in gaps) > 1e-13
    assert max(gaps) < 1e-10


def test_a_tolerance_below_rounding_ends_at_a_root_to_rounding():
    # tol 1e-11 asks Ipopt's tolerance 1e-14 of max |g|, below what the 40 × 8 residual reaches (1.6e-14): Newton
    # stops when its step is at rounding level instead of spending its step limit and handing over to Ipopt
    problem = _problem("paper_3d_right_stationary", solver__tol=1e-11)
    solver = Solver(problem)
    sol = solver.solve()
    assert sol.solver["method"] == "newton" and sol.solver["newton_iterations"] <= 5
    assert ipopt_tolerance(1e-11) < solver.polish.residual <= newton.ROUNDING_RESIDUAL * ipopt_tolerance(1e-11)


def test_assembled_sparse_matrices_sum_entries_at_the_same_position():
    # the branch of the assembly that no shipped NLP exercises (its Jacobians and Hessians have no repeats), against
    # a dense accumulation
    rng = np.random.default_rng(3)
    r, c = rng.integers(0, 5, 40), rng.integers(0, 4, 40)
    values = rng.normal(size=40)
    v = ca.MX.sym("v", 40)
    got = np.asarray(ca.densify(ca.Function("m", [v], [_sparse(5, 4, r, c, v)])(values)))
    want = np.zeros((5, 4))
    np.add.at(want, (r, c), values)
    assert np.allclose(got, want, rtol=0, atol=1e-14)


def test_tol_1e_11_on_the_3d_polish_is_reached_and_true():
    # below ≈ 1e-11 the certificate's own re-integration error used to dominate the per-field estimates, and the
    # refinement multiplied intervals to max_intervals without getting under tol; the closure gap is checked by an
    # independent re-integration (scipy DOP853 at rtol 1e-13) of the reported constants
    problem = _problem("paper_3d_right_stationary", solver__tol=1e-11)
    sol = oe.solve(problem)
    assert sol.status == "solved", sol.message
    assert sol.mesh["intervals"] <= 2 * problem.solver.intervals
    rho = independent.stiffness(problem.stiffness, problem.closed)
    gap = independent.spatial_closure(rho, sol.multipliers["a"], sol.multipliers["b"], problem.length)
    assert np.linalg.norm(gap[0:3]) / problem.length <= 1e-11 and np.linalg.norm(gap[3:6]) <= 1e-11


def test_the_oriented_guess_carries_a_parallel_normal_starting_at_e2():
    # the closed stationary guess, rotated into the gauge, turns its own normal instead of transporting e₂ again:
    # against the double-reflection transport of e₂ along the rotated samples (an independent construction)
    from ocp_elastica.curves.frames import parallel_frame

    guess = Solver(_problem("paper_3d_right_stationary")).guess
    assert np.allclose(guess.normal[0], [0.0, 1.0, 0.0], rtol=0, atol=1e-12)
    transported = parallel_frame(guess.position, guess.tangent, np.array([0.0, 1.0, 0.0]))
    assert np.max(np.abs(guess.normal - transported)) < 1e-9
