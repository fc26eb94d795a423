"""The eigenvalues tracked from point to point along a branch (ocp_elastica.tracking) against the analysis from
scratch (ocp_elastica.stability.analyse, its eigenvalues verified by an inertia count at the first gap after
them), and a planted missed crossing: a start block that holds no negative eigendirection at a point of index 1.

Tolerances: the analysis from scratch stops when the wanted Ritz values change by less than 1e-9 (relative to
max(|λ|, 1) in the scaled units) from one block step to the next, and is then exact to ~1e-11 (against the dense
reduction); the tracked iteration stops there too, or one step earlier when the next change, extrapolated at the
observed rate of convergence, would be below 1e-9 — an estimate, not a bound: found up to 7.7e-9 (the smallest
eigenvalue at g = 0.15·L). 5e-8 relative leaves a factor 6; an eigenvalue of the wrong point or a missed one is
off by 1e-3 or more.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ocp_elastica import stability, tracking
from ocp_elastica.continuation import continue_branch, parameter
from ocp_elastica.problem import load_problem
from ocp_elastica.refinement import solve
from ocp_elastica.solve import Solver

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"


def stationary_solver(problem):
    stationary = problem.replace(solver__mode="stationary", solver__stability=False)
    solver = Solver(stationary, np.asarray(solve(stationary).collocation["edges"]))
    solver.solve()
    return solver


def relative(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b) / np.maximum(np.maximum(np.abs(a), np.abs(b)), 1.0)))


def test_tracked_eigenvalues_equal_the_verified_analysis_along_the_pinned_pinned_branch():
    problem = load_problem(PROBLEMS / "pinned_pinned.toml").replace(ends__end__position=[0.95, 0.0])
    solver = stationary_solver(problem)
    par = parameter(problem, "ends.end.position[0]")
    tracker = tracking.Tracker()
    methods = []
    for gap in np.linspace(0.95, 0.05, 10):
        solver.solve(**par.changes(gap))
        kkt = solver.kkt()
        out = tracker.analyse(kkt)
        truth = stability.analyse(kkt)  # from scratch, the eigenvalues checked by an inertia count
        assert out["index"] == truth["index"] == 0
        assert relative(out["eigenvalues"], truth["eigenvalues"]) <= 5e-8
        methods.append(out["method"])
    assert methods.count("inertia (tracked)") == len(methods)  # every point warm-started (the first from random)


@pytest.fixture(scope="module")
def index_one(tmp_path_factory):
    """The KKT data and the verified analysis at a point of index 1: the clamped strip of test_bifurcation past
    the figure-eight, g = −0.1·L, re-solved (stationary, on the branch's mesh) from the point that a continuation
    without the index reaches there."""
    from test_bifurcation import clamped_strip

    b = continue_branch(clamped_strip(0.3), "ends.end.position[0]", -0.1, steps=4, stability=False)
    assert b.ok, b.reason
    last = b.points[-1].solution
    guess = last.save_guess(tmp_path_factory.mktemp("strip") / "guess.json")
    problem = clamped_strip(-0.1).replace(solver__mode="stationary", solver__stability=False,
                                          initial={"shape": "file", "path": str(guess)})
    solver = Solver(problem, np.asarray(last.collocation["edges"]))
    assert solver.solve().status == "solved"
    kkt = solver.kkt()
    truth = stability.analyse(kkt)
    assert truth["index"] == 1 and truth["eigenvalues"][0] < 0 < truth["eigenvalues"][1]
    return kkt, truth


def test_a_missed_negative_eigenvalue_is_caught_by_the_inertia_count(index_one, monkeypatch):
    """At a point of index 1 the tracking is started from the exact eigenvectors of the 2nd … 7th eigenvalues
    only, without random columns: that block spans an invariant subspace, so its Ritz values are λ₂ … λ₇ > 0 and
    miss λ₁ < 0. The inertia count says index 1, the tracked values have no negative one: the point must be
    analysed from scratch and report λ₁."""
    kkt, truth = index_one
    six, vectors = tracking.analyse(kkt, None, want=6, lowest=truth["eigenvalues"][0])
    assert six["method"] == "inertia (tracked)" and vectors is not None
    assert relative(six["eigenvalues"][:5], truth["eigenvalues"]) <= 5e-8
    above = (vectors[0][:, :, 1:], vectors[1][:, 1:])  # without the negative eigendirection
    monkeypatch.setattr(tracking, "EXTRA", 0)
    out, _ = tracking.analyse(kkt, above, lowest=truth["eigenvalues"][0])
    assert out["index"] == 1
    assert out["method"] != "inertia (tracked)"
    assert relative(out["eigenvalues"], truth["eigenvalues"]) <= 5e-8


@pytest.mark.parametrize("shift_below", [False, True])
def test_a_positive_index_is_tracked_below_its_negative_eigenvalue(index_one, shift_below):
    """At the same point of index 1, tracked from its own five eigenvectors: the iteration shifts below the
    previous smallest eigenvalue (given) and finds λ₁ < 0 among the five; without that estimate the point is
    analysed from scratch. Either way the values equal the verified analysis."""
    kkt, truth = index_one
    _, vectors = tracking.analyse(kkt, None, lowest=truth["eigenvalues"][0])
    out, _ = tracking.analyse(kkt, vectors, lowest=truth["eigenvalues"][0] if shift_below else None)
    assert out["index"] == 1
    assert (out["method"] == "inertia (tracked)") == shift_below
    assert relative(out["eigenvalues"], truth["eigenvalues"]) <= 5e-8
