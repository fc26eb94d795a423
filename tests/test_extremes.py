"""Numerical stability at the extremes: each case is certified-solved with the exact answer (where known), or
ends in a clear non-success status whose message says what to change. Never "solved" with a wrong answer."""

import time

import pytest

import ocp_elastica as oe
from conftest import problem
from extremes import CASES


def run(case):
    t0 = time.perf_counter()
    sol = oe.solve(case.build())
    return sol, time.perf_counter() - t0


def check(case, sol):
    if case.expect == "solved":
        assert sol.status == "solved", sol.message
    elif case.expect == "fails" or sol.status != "solved":
        assert sol.status in ("not_certified", "not_converged"), sol.status
        assert case.advice in sol.message, sol.message
    if sol.status == "solved":
        assert sol.residuals["reintegration"] <= sol.solver["tol"] and sol.residuals["closure"] <= sol.solver["tol"]
        if sol.problem["curve"].get("turning_number") is not None:
            assert sol.turning_number == sol.problem["curve"]["turning_number"]
    if sol.status == "solved" and case.energy is not None:
        # certified means accurate: the energy is right to far better than the certificate tolerance
        assert sol.energy == pytest.approx(case.energy, rel=1e-7, abs=1e-12), (sol.energy, case.energy)


@pytest.mark.parametrize("case", [c for c in CASES if not c.slow], ids=lambda c: c.name)
def test_extreme(case):
    sol, _ = run(case)
    check(case, sol)


@pytest.mark.benchmark
def test_extremes_table():
    """Prints the README's table of extreme cases: status, energy error, certificate figures, time."""
    rows = ["| case | expected | status | energy error | re-integration | closure | meshes tried | time s |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for case in CASES:
        sol, seconds = run(case)
        check(case, sol)
        err = "—" if case.energy is None else f"{abs(sol.energy - case.energy) / max(abs(case.energy), 1e-300):.1e}"
        if case.energy == 0.0:
            err = f"{abs(sol.energy):.1e} (abs)"
        r = sol.residuals
        tried = " → ".join(str(h["intervals"]) for h in sol.mesh["history"] if h["status"] != "not attempted")
        rows.append(f"| {case.name} | {case.expect} | {sol.status} | {err} | {r['reintegration']:.1e} | "
                    f"{r['closure']:.1e} | {tried} | {seconds:.2f} |")
    print("\n" + "\n".join(rows))


def test_a_far_circle_guess_reaches_the_curve_the_readme_names():
    """The README's example of a far guess (Numerical stability at the extremes, "Guesses"): on
    paper_planar_3fold_k1 (k = 1) a circle guess of five turns ends certified on another stationary curve,
    B = 5.36, and one of two or three turns on the minimiser itself, B = 1.17, all on the default 64 intervals.
    (Which basin a far guess reaches depends on Ipopt's path, down to rounding: until the collocation slopes were
    taken from the node values' changes, two turns reached B = 5.36.)"""
    for turns, energy in ((5, 5.356909003), (2, 1.170802455), (3, 1.170802455)):
        sol = oe.solve(problem("paper_planar_3fold_k1", initial__turns=turns))
        assert sol.status == "solved" and sol.turning_number == 1
        assert sol.energy == pytest.approx(energy, rel=1e-8)
        assert [h["intervals"] for h in sol.mesh["history"]] == [64]


def test_an_error_estimate_whose_linearisation_overflows_is_not_an_internal_error():
    # a pinned start whose tangent crosses the chord, the end 0.999 L away: the curve turns by 90° within 1e-3 L of
    # slack; on 32 intervals the solve converges but its condensed multiple-shooting system overflows, and the
    # estimate died in LAPACK (LinAlgError "SVD did not converge", CLI: "internal error", after RuntimeWarnings
    # on stderr). Now that linearisation is not trusted: a clear failure, with the estimate of the halved mesh
    import warnings

    p = problem("pinned_pinned", ends__start={"position": [0.0, 0.0], "tangent": [0.0, 1.0]},
                ends__end__position=[0.999, 0.0], solver__intervals=32, solver__refine=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sol = oe.solve(p)
    assert sol.status in ("not_certified", "not_converged") and "intervals" in sol.message, sol.message
    assert sol.error_estimate is not None and sol.error_estimate["position"] > sol.solver["tol"]
    assert not [w for w in caught if issubclass(w.category, RuntimeWarning)], [str(w.message) for w in caught]
