"""A change of the stability index without a fold (a bifurcation point), located by continuation and compared with
independent truth, and the cost of a continued point with the index on (benchmark).

The family: a clamped–clamped strip of constant ϱ and length L, both tangents e₁, end at (g, 0), turning number 0,
continued in its end gap g from 0.3·L through 0 to −0.3·L (the ends pass each other; the curve crosses itself,
which the energy does not see). Its first buckled mode is a minimum for g > 0 (Maddocks 1984: the clamped–clamped
first mode is stable under rigid loading). At g = 0 the ends meet with equal tangents: the curve is the closed
figure-eight elastica (NOTES.md: L·B = 32K(E − (1 − m)K) = 56.2198…, 2E(m) = K(m)), whose start point can slide
along it — every slid copy, rotated back to T(0) = e₁, is again a clamped solution with g = 0. That one-parameter
family crosses the branch there: one eigenvalue of the second variation passes through zero and the index goes
0 → 1, while g moves on monotonically (no fold). Truth: g* = 0 and B(g*) = the figure-eight's energy, exactly;
and, independently of the package, the eigenvalues along the branch from the θ-grid discretisation of
``tests/independent.py`` (finite differences on the tangent angle, second order, Richardson-extrapolated).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

import independent
from ocp_elastica.continuation import continue_branch, parameter
from ocp_elastica.inertia import one_blas_thread
from ocp_elastica.problem import load_problem
from ocp_elastica.refinement import solve
from ocp_elastica.solve import Solver

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"
FIGURE_EIGHT_LB = 56.21980487066069  # NOTES.md: L·B of the figure-eight elastica, constant ϱ = 1
CLAMPED = (True, True)
GRIDS = (200, 400)  # the θ grids of the independent discretisation (O(h²), Richardson-extrapolated)


def clamped_strip(gap: float):
    return load_problem(PROBLEMS / "clamped_gaussian_bump.toml").replace(
        stiffness={"profile": "constant", "value": 1.0}, initial__shape="arc",
        ends__end={"position": [gap, 0.0], "tangent": [1.0, 0.0], "turning": 0.0})


@pytest.fixture(scope="module")
def branch():
    return continue_branch(clamped_strip(0.3), "ends.end.position[0]", -0.3, steps=6)


def unit_stiffness(s):
    return np.ones_like(np.asarray(s, dtype=float))


class IndependentBranch:
    """The first clamped mode on the θ grids, followed in g by warm-started Newton (independent.theta_rod)."""

    def __init__(self):
        self.rods = {}
        for n in GRIDS:
            s = np.linspace(0.0, 1.0, n + 1)
            self.rods[n] = independent.theta_rod(unit_stiffness, 1.0, n, (0.3, 0.0), 1.2 * np.sin(2 * math.pi * s),
                                                 CLAMPED)

    def eigenvalues(self, gap: float, n: int, count: int = 3) -> np.ndarray:
        rod = self.rods[n]
        # walk from the last gap in steps of at most 0.05·L (Newton's basin on this branch), stepping over the
        # singular point g = 0 unless it is the target
        start = rod_gap(rod)
        steps = max(1, math.ceil(abs(gap - start) / 0.05))
        walk = [g for g in np.linspace(start, gap, steps + 1)[1:-1] if abs(g) > 0.003] + [gap]
        for g in walk:
            rod = independent.theta_rod(unit_stiffness, 1.0, n, (g, 0.0), rod.theta, CLAMPED, rod.a)
        self.rods[n] = rod
        return independent.theta_second_variation(unit_stiffness, 1.0, rod, CLAMPED, count)

    def extrapolated(self, gap: float, count: int = 3) -> np.ndarray:
        coarse, fine = (self.eigenvalues(gap, n, count) for n in GRIDS)
        return fine + (fine - coarse) / 3  # h² error: Richardson with h halved

    def crossing(self, n: int) -> float:
        """The gap where the smallest eigenvalue of grid n crosses zero: the root near 0 of the cubic through its
        values at g = ±0.004·L, ±0.008·L (Newton is not asked to converge next to the singular point itself; the
        interpolation error, of the order of the fourth derivative times 0.008⁴/4!, is far below the grid's h²
        effect)."""
        gaps = np.array([0.008, 0.004, -0.004, -0.008])
        values = [self.eigenvalues(g, n, 1)[0] for g in gaps]
        roots = np.roots(np.polyfit(gaps, values, 3))
        real = roots[np.abs(roots.imag) < 1e-12].real
        return float(real[np.argmin(np.abs(real))])


def rod_gap(rod) -> float:
    h = 1.0 / (len(rod.theta) - 1)
    w = np.full(len(rod.theta), h)
    w[[0, -1]] = 0.5 * h
    return float(w @ np.cos(rod.theta))


def test_the_index_changes_without_a_fold_where_the_branch_meets_the_figure_eight(branch):
    tol = clamped_strip(0.3).solver["tol"]
    assert branch.reached and branch.ok, branch.reason
    assert [(e.kind, e.index_before, e.index_after) for e in branch.events] == [("bifurcation", 0, 1)]
    event = branch.events[0]
    gaps = np.array([p.parameter for p in branch.points])
    # no fold: the gap decreases monotonically and the branch tangent's parameter component keeps its sign
    assert np.all(np.diff(gaps) < 0) and all(p.slope < 0 for p in branch.points)
    # located by the secant on the crossing eigenvalue, which stops at |λ| ≤ 1e-10 of its bracketing values
    # (~1e-9·ϱ/L), with dλ/dg ≈ 80·ϱ/L² there: |g*| ≲ 1e-11·L; the mesh's own discretisation of the eigenvalue
    # moves the crossing by its mesh error (≤ tol): 1e-8·L covers both
    assert abs(event.parameter) <= 1e-8
    located = event.point
    assert located.kind == "bifurcation" and located.status == "solved"
    assert abs(located.solution.stability["eigenvalues"][0]) <= 1e-8 * branch.points[0].solution.stability[
        "eigenvalues"][0]
    # the curve there is the figure-eight: its closed-form energy, to the solve's tolerance (and dB/dg·|g*|)
    assert abs(located.energy - FIGURE_EIGHT_LB) <= tol * FIGURE_EIGHT_LB
    # stable before, one unstable direction after
    for p in branch.points:
        if p is located:
            continue
        assert p.index == (0 if p.parameter > 0 else 1), (p.parameter, p.index)
        assert p.solution.stability["stable"] is (p.parameter > 0)


def test_the_bifurcations_parameter_error_against_its_exact_value(branch):
    """g* = 0 exactly (the figure-eight): the event's parameter_error — the crossing eigenvalue left at the point
    and its shift on the halved mesh, over dμ/dg — is at least half the true error and at most 100 times it (the
    true error is above the rounding floor: 3e-13·L measured, the eigenvalue there 2e-11·ϱ/L over dμ/dg ≈ 80),
    and both are far below tol × the parameter's scale (0.6·L, the span)."""
    tol = clamped_strip(0.3).solver["tol"]
    event = branch.events[0]
    true = abs(event.parameter - 0.0)
    assert event.error is not None and event.to_dict()["parameter_error"] == event.error
    assert true <= tol * 0.6 and event.error <= tol * 0.6
    if true > 1e-14:
        assert true / 2 <= event.error <= 100 * true, (true, event.error)
    else:
        assert event.error <= 1e-12, event.error


def test_the_mesh_check_runs_at_the_start_the_event_and_the_last_point(branch):
    checked = [k for k, p in enumerate(branch.points) if p.solution.stability["mesh_check"] is not None]
    event = branch.points.index(branch.events[0].point)
    assert checked == [0, event, len(branch.points) - 1]
    for k in (0, len(branch.points) - 1):
        check = branch.points[k].solution.stability["mesh_check"]
        assert check["converged"] and check["index"] == branch.points[k].index


def test_eigenvalues_along_the_branch_agree_with_an_independent_discretisation(branch):
    with one_blas_thread():  # dense LAPACK on ~400² matrices: threads only add synchronisation here
        independent_agreement(branch, IndependentBranch())


def independent_agreement(branch, truth: IndependentBranch) -> None:
    picks = [branch.points[0], branch.points[len(branch.points) // 4], branch.points[-2], branch.points[-1]]
    assert {p.index for p in picks} == {0, 1}
    for p in picks:
        exact = truth.extrapolated(p.parameter)
        ours = np.array(p.solution.stability["eigenvalues"][:3])
        # after extrapolation the grid's O(h⁴) remainder (the N = 200 and 400 values differ by ~1e-4 relative,
        # so ~1e-8 is left) and the collocation mesh's eigenvalue error (≤ its tolerance): 1e-6 of max(|λ|, ϱ/L)
        assert np.all(np.abs(ours - exact) <= 1e-6 * np.maximum(np.abs(exact), 1.0)), (p.parameter, ours, exact)
        assert p.index == int(np.sum(exact < 0))
    # the independent grids cross zero at g = 0 too (their mirror symmetry θ(L − s) = −θ(s) keeps the crossing
    # exact; what is left is the cubic's interpolation error, ~1e-8)
    for n in GRIDS:
        assert abs(truth.crossing(n)) <= 1e-7


@pytest.mark.benchmark
def test_continuation_cost_per_point_against_one_warm_re_solve():
    """Seconds per point with and without the index on the pinned–pinned (gap 0.95 → 0.05) and 3-fold
    (amplitude 0 → 1) branches and of one warm ``Solver.solve(**changes)`` at the same parameter values, in the
    same run; prints the figures (``python -m pytest tests/test_bifurcation.py -m benchmark -s``)."""
    cases = [(PROBLEMS / "pinned_pinned.toml", {"ends__end__position": [0.95, 0.0]}, "ends.end.position[0]", 0.05),
             (PROBLEMS / "paper_planar_3fold_k1.toml", {"stiffness__amplitude": 0.0}, "stiffness.amplitude", 1.0)]
    for path, changes, name, to in cases:
        problem = load_problem(path).replace(**changes)
        per_point = {}
        for stability in (False, True):
            b = continue_branch(problem, name, to, stability=stability)
            assert b.ok, b.reason
            per_point[stability] = b.seconds / len(b.points)
        stationary = problem.replace(solver__mode="stationary")
        solver = Solver(stationary, np.asarray(solve(stationary).collocation["edges"]))
        solver.solve()
        par = parameter(problem, name)
        t0 = time.perf_counter()
        for p in b.points:
            solver.solve(**par.changes(p.parameter))
        resolve = (time.perf_counter() - t0) / len(b.points)
        print(f"\n{path.stem}: {len(b.points)} points; s/point without the index {per_point[False]:.3f}, with "
              f"{per_point[True]:.3f} ({1 / per_point[True]:.1f} points/s); one warm re-solve {resolve:.3f} s; "
              f"ratios {per_point[False] / resolve:.2f} and {per_point[True] / resolve:.2f}")
