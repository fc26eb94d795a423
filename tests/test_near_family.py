"""A near-family (README "Accuracy", "On problems that are not shipped"): a closed 3-D curve of nearly constant
stiffness, ϱ = 1 + 1e-5 sin 2s, holonomy 1 (tests/honesty/3d_closed_nearly_constant__…toml). For constant ϱ its
start point slides along the curve (refinement.in_family); here the slide is fixed only by the 1e-5 variation,
and the condensed multiple-shooting system's weakest direction has singular value 8.4e-10 of the largest. The
estimate dropped it (estimate.RCOND = 1e-9): the fine preset's answer was "solved" with every estimate ≤ 5e-12
while it and the tol-1e-11 reference differ by 8e-8 in a."""

import copy
from pathlib import Path

import numpy as np
import pytest

import ocp_elastica as oe
from ocp_elastica import estimate, refinement

ROOT = Path(__file__).resolve().parent.parent
REPRODUCER = ROOT / "tests" / "honesty" / "3d_closed_nearly_constant__A__1e_5__holonomy_1_0__fine__128x6__tol_1e_10.toml"
# a / (ϱ_ref/L²) of the tol-1e-11 reference (the honesty scan's: the fine preset's 128 × 6 mesh, on which it stopped
# solved before the fix, estimate 5e-12; its estimate with the direction kept is 8.4e-9, and the tol-1e-10 answer
# corrected along the direction lands 3e-8 from it: the truth is known to about 5e-8)
REFERENCE_A = np.array([2.847089734355, 16.65248154352, 70.345869239662])
TRUTH_SPREAD = 5e-8


def test_a_near_family_direction_is_kept_in_the_estimate():
    # the fine preset's first mesh (128 × 6, tol 1e-10) without refinement: its a lies 7.2e-9 from the reference's
    # (8.3e-8 until the collocation slopes came from the node values' changes: the near-family member is fixed only to
    # rounding over the weak direction), and the estimate of a must be at least half of what the reference leaves of
    # that (it was 5.2e-12 with the direction dropped; kept it is 7.2e-9), far above tol, so that no refinement stops
    # "solved" on it
    d = copy.deepcopy(oe.load_problem(REPRODUCER).to_dict())
    d["solver"]["refine"] = False
    solver, sol = refinement.fresh_step(oe.problem_from_dict(d), None, None)
    assert sol.status == "solved" and solver.layout.N == 128
    a = np.asarray(sol.multipliers["a"], dtype=float) * solver.problem.length ** 2 / solver.scale.stiffness
    gap = float(np.linalg.norm(a - REFERENCE_A))
    est = estimate.estimate(solver, sol)
    print(f"|a − a_ref| {gap:.2e}, estimate {est['a']:.2e}")
    assert est["a"] >= (gap - TRUTH_SPREAD) / 2
    assert est["a"] > 10 * sol.solver["tol"]
    weak = estimate.weak_direction(solver)
    assert weak is not None and 5e-10 < weak < 2e-9
    note = refinement._near_family(solver)
    assert "nearly form a family" in note and f"{weak:.1e}" in note


def test_families_and_regular_problems_have_no_weak_direction():
    # a closed curve of constant ϱ is a family (its directions below RCOND dropped as before: holonomy_circle_constant
    # has one at 1.9e-12), and a shipped problem off the families has none in [SYMMETRY, RCOND)
    for name in ("holonomy_circle_constant", "closed3d_gaussian_bumps"):
        solver, sol = refinement.fresh_step(oe.load_problem(ROOT / "problems" / f"{name}.toml"), None, None)
        assert sol.status == "solved"
        assert estimate.weak_direction(solver) is None
        assert refinement._near_family(solver) == ""


@pytest.mark.benchmark
def test_the_near_family_reproducer_is_not_solved():
    # the whole refinement (15 s here with the build cache warm: 128 → 410 → 1245 intervals, the estimate of a at
    # its rounding floor, 7.6e-8, 7.4e-8, 1.5e-7): not_converged, and the message says why
    sol = oe.solve(oe.load_problem(REPRODUCER))
    print(sol.message)
    assert sol.status == "not_converged"
    assert "nearly form a family" in sol.message
    assert sol.error_estimate["a"] > 100 * sol.solver["tol"]
