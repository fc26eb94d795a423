"""Continuation of closed space curves (ocp_elastica.continuation) against independent truth: the holonomy as
the continued parameter (the re-integrated curve's holonomy equals it at every point, and the energy's
derivative dB/dh, by finite differences of independent single solves, equals the holonomy multiplier μ: the
envelope theorem), the constant-stiffness holonomy curve whose start point slides freely along it (the
scaling law B·L = const along its length), and the k-fold circle in R³ (B = 2π²k²ϱ/L)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ocp_elastica.continuation import continue_branch
from ocp_elastica.problem import load_problem
from ocp_elastica.solve import Solver

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
BUMPS = PROBLEMS / "closed3d_gaussian_bumps.toml"
CONSTANT = PROBLEMS / "holonomy_circle_constant.toml"


def wrapped(x: float) -> float:
    """x reduced to (−π, π]."""
    return math.remainder(x, 2 * math.pi)


def assert_envelope(problem, points, tol: float, delta: float = 1e-3) -> None:
    """dB/dh = μ at each point (envelope theorem: μ is the multiplier of the holonomy constraint), dB/dh by a
    central difference of two warm re-solves of the problem in its own mode (not the continuation's NLP):
    truncation δ²·B'''/6 ≈ 1e-7 and the energies' error ≈ tol·B/δ ≈ 1e-5·B, so 1e-4 relative to |μ|."""
    solver = Solver(problem)
    assert solver.solve().status == "solved"
    for p in points:
        energies = [solver.solve(curve__holonomy=p.parameter + e).energy for e in (-delta, delta)]
        slope = (energies[1] - energies[0]) / (2 * delta)
        mu = p.solution.multipliers["mu"]
        assert abs(slope - mu) <= max(1e-4 * abs(mu), 100 * tol * p.energy / delta), (p.parameter, slope, mu)


def test_holonomy_is_a_continuation_parameter_of_a_closed_space_curve():
    """Variable ϱ (two Gaussian bumps), h from 0.8 to 1.2: every point certified, the re-integrated (cvodes)
    holonomy equals the parameter to the certificate's accuracy, and dB/dh = μ."""
    problem = load_problem(BUMPS)
    tol = problem.solver["tol"]
    branch = continue_branch(problem, "curve.holonomy", 1.2, steps=4, stability=False)
    assert branch.reached and branch.ok, branch.reason
    hs = np.array([p.parameter for p in branch.points])
    assert hs[0] == 0.8 and hs[-1] == 1.2 and len(hs) >= 5 and np.all(np.diff(hs) > 0)
    for p in branch.points:
        assert abs(wrapped(p.solution.certificate["holonomy"] - p.parameter)) <= 1e-6, p.parameter
        assert abs(wrapped(p.solution.holonomy - p.parameter)) <= 1e-9
    energies = np.array([p.energy for p in branch.points])
    assert np.ptp(energies) > 0.5  # the family moves: B goes from 4.95 to 5.51
    assert_envelope(problem, branch.points, tol)


def test_constant_stiffness_holonomy_curve_continues_through_its_slide_symmetry():
    """ϱ ≡ 1, h = 1: the start point slides freely along the curve (∂g/∂w is singular); with the phase condition
    the branch in the length goes on to its target, and B·L stays that of the start (scaling: λγ solves the
    problem of length λL with energy B/λ, same holonomy) to the solver's tol."""
    problem = load_problem(CONSTANT)
    tol = problem.solver["tol"]
    branch = continue_branch(problem, "curve.length", 7.0, steps=4, stability=False)
    assert branch.reached and branch.ok, branch.reason
    assert len(branch.points) >= 5
    b0l0 = branch.points[0].energy * branch.points[0].parameter
    for p in branch.points:
        assert abs(p.energy * p.parameter - b0l0) <= tol * b0l0, (p.parameter, p.energy * p.parameter, b0l0)
        assert abs(wrapped(p.solution.certificate["holonomy"] - 1.0)) <= 1e-6


def test_constant_stiffness_holonomy_branch_in_the_holonomy_satisfies_the_envelope_theorem():
    problem = load_problem(CONSTANT)
    branch = continue_branch(problem, "curve.holonomy", 1.4, steps=3, stability=False)
    assert branch.reached and branch.ok, branch.reason
    for p in branch.points:
        assert abs(wrapped(p.solution.certificate["holonomy"] - p.parameter)) <= 1e-6, p.parameter
    assert_envelope(problem, branch.points, problem.solver["tol"])


CIRCLE = """
[curve]
dimension = 3
closed = true
length = "2*pi"

[stiffness]
profile = "constant"
value = 2.0

[initial]
shape = "circle"
turns = {turns}

[solver]
mode = "stationary"
"""


@pytest.mark.parametrize("turns", [1, 2])
def test_k_fold_circle_in_space_along_its_length_matches_the_closed_form(tmp_path, turns):
    """A closed space curve of constant ϱ without a holonomy constraint, from the k-fold circle (stationary
    mode): B = 2π²k²ϱ/L at every point of the branch in L (NOTES.md), to tol."""
    path = tmp_path / "circle.toml"
    path.write_text(CIRCLE.format(turns=turns))
    problem = load_problem(path)
    tol = problem.solver["tol"]
    branch = continue_branch(problem, "curve.length", 9.0, steps=4, stability=False)
    assert branch.reached and branch.ok, branch.reason
    assert len(branch.points) >= 5
    for p in branch.points:
        exact = 2 * math.pi ** 2 * turns ** 2 * 2.0 / p.parameter
        assert abs(p.energy - exact) <= tol * exact, (p.parameter, p.energy, exact)


def test_solver_re_solves_a_new_holonomy_warm_on_its_branch():
    """``Solver.solve(curve__holonomy=h)`` re-solves the built NLP (Ipopt with the branch inequality that picks
    U(L) = +(cos h·W + sin h·T×W)): steps of 0.3 up to 1.8 rad past the start, beyond a quarter turn of
    U(L), each certified with the prescribed holonomy (re-integrated)."""
    problem = load_problem(BUMPS)
    solver = Solver(problem)
    assert solver.solve().status == "solved"
    for h in np.arange(1.1, 2.61, 0.3):
        sol = solver.solve(curve__holonomy=float(h))
        assert sol.status == "solved", (h, sol.message)
        assert abs(wrapped(sol.certificate["holonomy"] - h)) <= 1e-6


def test_continue_command_takes_the_holonomy(tmp_path):
    """``ocp-elastica continue … --parameter curve.holonomy`` (exit 0): the CSV's parameter column runs from the
    file's 1.0 to 1.2, with the certified holonomy of each point's re-solve in the point files."""
    import csv
    import json

    from ocp_elastica.cli import main

    out = tmp_path / "out"
    code = main(["continue", str(CONSTANT), "--parameter", "curve.holonomy", "--to", "1.2", "--steps", "2",
                 "--no-stability", "--no-plot", "-q", "-o", str(out)])
    assert code == 0
    rows = list(csv.DictReader((out / "holonomy_circle_constant_branch.csv").open()))
    hs = [float(r["parameter"]) for r in rows]
    assert hs[0] == 1.0 and hs[-1] == 1.2 and all(r["status"] == "solved" for r in rows)
    last = json.loads((out / f"holonomy_circle_constant_point{len(rows) - 1}.json").read_text())
    assert abs(wrapped(last["certificate"]["holonomy"] - 1.2)) <= 1e-6


@pytest.mark.parametrize("name, field, values", [
    ("rod3d_twisted_ends", "curve.holonomy", (1.3, 2 * math.pi + 0.5, -0.25, 4 * math.pi)),
    ("paper_planar_3fold_k1", "stiffness.amplitude", (0.5, 1.25)),
    ("pinned_pinned", "ends.end.position[0]", (0.3, 0.75)),
])
def test_a_branch_point_problem_is_the_validated_problem_at_its_value(name, field, values):
    """The corrector's unvalidated problem at λ (what each point's Solution and point file carry) is the problem
    that validating the field at λ gives: a holonomy past 2π (λ runs on) is stored reduced to [0, 2π), as
    loading the point file would store it."""
    from ocp_elastica.parameter import parameter

    par = parameter(load_problem(PROBLEMS / f"{name}.toml"), field)
    for value in values:
        assert par.unchecked_at(value).to_dict() == par.problem_at(value).to_dict(), value
    if field == "curve.holonomy":
        assert par.unchecked_at(2 * math.pi + 0.5).curve["holonomy"] == pytest.approx(0.5, abs=1e-15)
