"""The status policy (ocp_elastica/status.py) on hand-made outcomes: each branch of the decision, its JSON string
and the numbers its message quotes."""

import json

import pytest

from ocp_elastica.certificate import Certificate
from ocp_elastica.problem import CERTIFIABLE_TOL, problem_from_dict
from ocp_elastica.status import (TIME_LIMIT, IpoptOutcome, Reason, Status, conclude, decide, ipopt_converged,
                                 ipopt_tolerance)

PROBLEM = problem_from_dict({"name": "p", "curve": {"dimension": 2, "closed": True, "length": 6.0,
                                                   "turning_number": 1},
                             "stiffness": {"profile": "constant", "value": 1.0}, "solver": {"tol": 1e-8}})
GOOD = {"deviation": 3e-10, "closure": 4e-11, "gaps": {"closure": 4e-11}}


def certificate(figures: dict) -> Certificate:
    """A hand-made certificate with these figures (3-D when it has a μ drift)."""
    return Certificate(3 if "mu_drift" in figures else 2, integrator="test", **figures)
OK = IpoptOutcome("Solve_Succeeded", True, 7, 32)


def test_statuses_are_the_json_strings():
    assert [s.value for s in Status] == ["solved", "not_certified", "not_converged"]
    assert json.dumps({"status": Status.NOT_CERTIFIED}) == '{"status": "not_certified"}'
    assert Status.SOLVED == "solved" and str(Status.NOT_CONVERGED) == "not_converged"


def test_converged_and_certified_is_solved_and_quotes_the_certificate():
    v = decide(OK, certificate(GOOD), True, PROBLEM)
    assert (v.status, v.reason) == (Status.SOLVED, Reason.CERTIFIED)
    assert "3.00e-10" in v.message and "4.00e-11" in v.message and "1e-08" in v.message


@pytest.mark.parametrize("bad", [{"deviation": 2e-8}, {"closure": 2e-8}, {"mu_drift": 2e-8}, {"tangent": 2e-8},
                                 {"curvature": 2e-8}, {"Lambda": 2e-8}])
def test_any_certificate_figure_above_tol_is_not_certified(bad):
    v = decide(OK, certificate({**GOOD, **bad}), True, PROBLEM)
    assert v.status == Status.NOT_CERTIFIED and "certificate failed" in v.message
    assert ("μ drift" in v.message) == ("mu_drift" in bad)


def test_figures_equal_to_tol_pass():
    assert decide(OK, certificate({**GOOD, "deviation": 1e-8, "closure": 1e-8, "mu_drift": 1e-8}), True, PROBLEM).status == "solved"


def test_non_finite_numbers_are_never_solved():
    assert decide(OK, certificate(GOOD), False, PROBLEM).status == Status.NOT_CONVERGED


def test_ipopt_failure_and_time_limit_are_not_converged():
    failed = decide(IpoptOutcome("Maximum_Iterations_Exceeded", False, 3000, 32), certificate(GOOD), True, PROBLEM)
    assert failed.reason == Reason.IPOPT_FAILED and "Maximum_Iterations_Exceeded after 3000" in failed.message
    assert "another initial guess" in failed.message
    late = decide(IpoptOutcome(TIME_LIMIT, False, 12, 64, 2.5), certificate(GOOD), True, PROBLEM)
    assert late.reason == Reason.TIME_LIMIT and "2.5 s" in late.message and "64 intervals" in late.message


def test_used_up_iterations_advise_raising_max_iter_first():
    # a careless max_iter (the user's 1, PROBLEM's default 500) is what Ipopt ran out of: the message says so and
    # names its value, where it gave only "another guess, or more intervals"; any other failure does not name it
    few = PROBLEM.replace(solver__max_iter=1)
    used_up = decide(IpoptOutcome("Maximum_Iterations_Exceeded", False, 1, 32), certificate(GOOD), True, few)
    assert used_up.message.split(": the result is not a solution. ")[1].startswith(
        "Raise solver.max_iter (it is 1, all used), or try another initial guess"), used_up.message
    default = decide(IpoptOutcome("Maximum_Iterations_Exceeded", False, 500, 32), certificate(GOOD), True, PROBLEM)
    assert "solver.max_iter (it is 500, all used)" in default.message
    restoration = decide(IpoptOutcome("Restoration_Failed", False, 40, 32), certificate(GOOD), True, few)
    assert "max_iter" not in restoration.message and "Try another initial guess" in restoration.message


def test_acceptable_level_counts_as_converged():
    assert ipopt_converged({"return_status": "Solved_To_Acceptable_Level", "success": False})
    assert not ipopt_converged({"return_status": "Infeasible_Problem_Detected", "success": False})


def test_tol_below_the_certifiable_floor_is_explained():
    tight = PROBLEM.replace(solver__tol=CERTIFIABLE_TOL / 10)
    v = decide(OK, certificate({**GOOD, "deviation": CERTIFIABLE_TOL / 2}), True, tight)
    assert v.status == Status.NOT_CERTIFIED and "below the" in v.message


def test_ipopt_tolerance_is_three_orders_tighter_within_its_bounds():
    assert ipopt_tolerance(1e-10) == pytest.approx(1e-13)
    assert ipopt_tolerance(1e-3) == 1e-12 and ipopt_tolerance(1e-14) == 1e-14


def test_a_refinement_stopped_short_is_not_converged_and_keeps_the_last_message():
    v = conclude("solved", "converged", {"position": 1e-6, "energy": 1e-9}, "the mesh cap", 1e-8)
    assert v.status == Status.NOT_CONVERGED and v.message == "the mesh cap. The last solve: converged"
    assert conclude("not_converged", "m", None, "cap", 1e-8).message == "m"


def test_an_estimate_within_tol_is_quoted_and_one_above_is_not():
    within = conclude("solved", "ok", {"position": 2e-9, "energy": 3e-10}, None, 1e-8)
    assert within.status == Status.SOLVED and "2.00e-09" in within.message and "3.00e-10" in within.message
    assert conclude("not_certified", "ok", {"position": 2e-8, "energy": 0.0}, None, 1e-8).message == "ok"


@pytest.mark.parametrize("field", ["position", "tangent", "curvature", "Lambda", "a", "c", "energy"])
def test_a_solve_with_a_gated_field_estimate_above_tol_is_not_solved(field):
    estimate = {"position": 1e-9, "tangent": 1e-9, "curvature": 1e-9, "Lambda": 1e-9, "a": 1e-9, "c": 1e-9,
                "energy": 1e-9, field: 3e-8}
    v = conclude("solved", "ok", estimate, None, 1e-8)
    if field in ("Lambda", "a", "c"):  # reported, not gated: the curve need not determine them (a helix)
        assert v.status == Status.SOLVED
    else:
        assert v.status == Status.NOT_CONVERGED and f"of the {field} (3e-08)" in v.message


@pytest.mark.parametrize("name, intervals, degree, factor", [
    ("paper_3d_right_stationary", 6, 2, 1e160),  # Newton first, then Ipopt: Invalid_Number_Detected
    ("pinned_pinned", 8, 3, 1e200)])               # Ipopt only (minimize mode)
def test_a_diverged_start_is_not_converged_without_numpy_warnings(name, intervals, degree, factor):
    # a start that overflows (the guess scaled by 1e160: what a diverging iterate looks like) used to print numpy
    # RuntimeWarnings ("overflow encountered in matmul / in square") from Newton's steps and from the fields of the
    # unconverged iterate before the result said not_converged; its numbers are null, its status says why
    import warnings

    import ocp_elastica as oe
    from conftest import problem

    solver = oe.Solver(problem(name, solver__max_iter=1, solver__intervals=intervals, solver__degree=degree))
    w = solver._initial_w()
    solver._initial_w = lambda: w * factor
    solver._start_w = None
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        sol = solver.solve()
    assert sol.status == "not_converged"
    assert any(v is None for v in sol.position[-1]) or abs(sol.position[-1][0]) > 1e100
