"""The stationary gauge of the rotation about the axis of aligned clamped ends (models.py `_open_spatial_rows`,
curves/spatial.py `_axis_normal`): `rod3d_twisted_ends` (both ends clamped along e₁, end normals and a holonomy
prescribed) turned about e₁, with its parallel frame restarted at the start normal, is again a solution, so
its stationary system was singular. Truth: the minimize solve (Ipopt on the energy, another NLP), the problem's
own end conditions, and the row lists of the models without the gauge."""

from __future__ import annotations

import numpy as np
import pytest

import ocp_elastica as oe
from ocp_elastica.continuation import continue_branch
from ocp_elastica.curves import geometry_for
from ocp_elastica.models import aligned_axis
from ocp_elastica.parameter import parameter
from ocp_elastica.solve import Solver

from conftest import problem

OPEN_ROWS = ["start.position[0]", "start.position[1]", "start.position[2]", "start.tangent[0]",
             "start.tangent[1]", "start.tangent[2]", "start.normal[0]", "start.normal[1]", "start.normal[2]",
             "end.position[0]", "end.position[1]", "end.position[2]", "end.tangent[0]", "end.tangent[1]",
             "holonomy"]
"""The end rows of the twisted rod's models without the gauge (its minimize model, and the stationary one
before the gauge): every prescribed component."""


@pytest.fixture(scope="module")
def minimiser(tmp_path_factory):
    """The twisted rod's certified minimiser (minimize mode) and its saved guess file."""
    sol = oe.solve(problem("rod3d_twisted_ends"))
    assert sol.status == "solved", sol.message
    return sol, sol.save_guess(tmp_path_factory.mktemp("aligned") / "minimiser.json")


def stationary(path, **changes) -> oe.Problem:
    # should Newton fail, Ipopt's fallback stops soon (the singular system ran its 100 iterations, 64 s), and so
    # does the solve: once on the minimiser's mesh (the file's 64 intervals), time-limited
    return problem("rod3d_twisted_ends", solver__mode="stationary", initial__shape="file", initial__path=str(path),
                   solver__max_iter=5, solver__time_limit=30.0, **changes)


def test_stationary_solve_of_the_twisted_rod_converges_by_newton_to_the_minimiser(minimiser):
    """From the minimiser, Newton converges in a few steps (Ipopt not run) to the same curve: the energy equal
    to the minimize solve's to 1e-10 relative (both are certified to tol 1e-8 on the same mesh, their
    discretisations agree far below that: measured 8e-16), the positions to 1e-9·L, every end condition met —
    among them the end position's component that the gauged model does not impose (measured 2e-12: the
    certificate's end gap) — and the constants equal (the gauge keeps a where the minimiser has it)."""
    least, path = minimiser
    sol = oe.solve(stationary(path, solver__stability=True))
    assert sol.status == "solved", sol.message
    assert sol.solver["ipopt_status"] == "Newton_Converged" and sol.solver["iterations"] <= 4
    assert abs(sol.energy - least.energy) <= 1e-10 * least.energy
    assert np.max(np.abs(np.asarray(sol.position) - np.asarray(least.position))) <= 1e-9
    ends = problem("rod3d_twisted_ends").ends
    assert np.linalg.norm(np.asarray(sol.position[-1]) - ends["end"]["position"]) <= 1e-10
    assert np.linalg.norm(np.asarray(sol.tangent[-1]) - ends["end"]["tangent"]) <= 1e-10
    for key in ("a", "b"):
        assert np.allclose(sol.multipliers[key], least.multipliers[key], rtol=0, atol=1e-6), key
    # the rotation about e₁ is still a symmetry of the energy: the stability analysis reports its zero mode
    zero = sol.stability["zero_modes"]
    assert len(zero) == 1 and "rotation e1" in zero[0]["generator"] and sol.stability["index"] == 0


def test_a_file_guess_of_an_open_framed_curve_starts_at_the_prescribed_normal(minimiser):
    """The guess's parallel normal starts at ends.start.normal (the model's row U(0) = W), not at an arbitrary
    perpendicular of T(0) (it was e₃ against the file's e₂: max |g| = 1 at the start, and Newton failed)."""
    guess = Solver(stationary(minimiser[1])).guess
    assert np.linalg.norm(guess.normal[0] - [0.0, 1.0, 0.0]) <= 1e-12


def test_the_axis_gauge_row_exists_only_for_aligned_clamped_ends(minimiser):
    """The stationary twisted rod: the end position along e₁ and across (two rows), the gauge row; its
    minimize model, an end moved off the axis, and the non-aligned shipped open rods keep their rows."""
    path = minimiser[1]
    gauged = Solver(stationary(path))
    names = gauged.model.boundary_names
    assert gauged.model.rotation_gauge == "axis" and len(names) == len(OPEN_ROWS)
    assert names == [n for n in OPEN_ROWS if not n.startswith("end.position")][:9] + \
        ["end.position.axial", "end.position.across", "end.tangent[0]", "end.tangent[1]", "holonomy", "gauge.axis"]
    assert Solver(problem("rod3d_twisted_ends")).model.boundary_names == OPEN_ROWS
    moved = Solver(stationary(path, ends__end={"position": [0.6, 0.05, 0.0], "tangent": [1.0, 0.0, 0.0],
                                               "normal": [0.0, 1.0, 0.0]}))
    assert moved.model.boundary_names == OPEN_ROWS and moved.model.rotation_gauge is None
    for name in ("rod3d_clamped_clamped", "rod3d_free_tangent"):
        s = Solver(problem(name, solver__mode="stationary"))
        assert s.model.rotation_gauge is None and not any("gauge" in n or "axial" in n for n in s.model.boundary_names)
    # a re-solve that moves an end off the axis needs the ungauged model: refused, not solved wrongly
    with pytest.raises(ValueError, match="one axis"):
        gauged.solve(ends__end={"position": [0.6, 0.05, 0.0], "tangent": [1.0, 0.0, 0.0], "normal": [0.0, 1.0, 0.0]})


def test_aligned_axis_needs_positions_and_tangents_on_one_line_through_the_start():
    e = {"start": {"position": [1.0, 2.0, 3.0], "tangent": [0.0, 0.0, 1.0], "normal": [1.0, 0.0, 0.0]},
         "end": {"position": [1.0, 2.0, 3.5], "tangent": [0.0, 0.0, 1.0], "normal": [0.0, 1.0, 0.0]}}
    assert np.array_equal(aligned_axis(e), [0.0, 0.0, 1.0])
    assert aligned_axis({**e, "end": {**e["end"], "tangent": [0.0, 0.0, -1.0]}}) is None  # opposite tangents
    assert aligned_axis({**e, "end": {**e["end"], "tangent": [0.0, 0.0, -1.0]}}, same_direction=False) is not None
    assert aligned_axis({**e, "end": {**e["end"], "position": [1.0, 2.1, 3.5]}}) is None  # off the axis
    assert aligned_axis({**e, "end": {**e["end"], "tangent": None}}) is None  # a free tangent


def test_short_continuation_of_the_twisted_rod_reaches_its_target():
    """Draft accuracy, end.position[0] from 0.6 to 0.57 in 3 steps: the stationary start (the minimiser,
    polished) is regular now and every point certifies; the energy grows as the ends approach (B = 17.61 at
    0.6, 18.93 at 0.5716 in the full run)."""
    pr = problem("rod3d_twisted_ends", solver__accuracy="draft")
    assert geometry_for(pr).dimension == 3
    branch = continue_branch(pr, "ends.end.position[0]", 0.57, steps=3, stability=False)
    assert branch.reached and branch.ok, branch.reason
    xs = np.array([p.parameter for p in branch.points])
    assert xs[0] == 0.6 and xs[-1] == 0.57 and len(xs) >= 4 and np.all(np.diff(xs) < 0)
    energies = np.array([p.energy for p in branch.points])
    assert np.all(np.diff(energies) > 0)
    for p in branch.points:
        assert np.linalg.norm(np.asarray(p.solution.position[-1]) - [p.parameter, 0.0, 0.0]) <= 1e-6


def test_continuing_an_end_off_the_axis_is_refused_at_once():
    """The gauged stationary model needs the ends on their axis: a parameter that moves one off it is refused
    before any solve (it ran 124 s into a failed start before the gauge); along the axis it is accepted."""
    pr = problem("rod3d_twisted_ends")
    for name in ("ends.end.position[1]", "ends.start.position[2]"):
        with pytest.raises(oe.ContinuationError, match="off the axis"):
            continue_branch(pr, name, 0.05, steps=2, stability=False)
    assert parameter(pr, "ends.end.position[0]").start == 0.6


def test_continuation_with_the_stability_index_keeps_the_gauge_on_the_halved_mesh():
    """With the index, the mesh check's solver on the halved mesh takes the start's gauge and, re-parametrised
    with the problem's own (helix) guess, whose force lies along the axis, the same row values (it raised
    before): 2 steps at the file's accuracy reach the target, every point a minimum (index 0) with the
    rotation's zero mode (at draft accuracy that eigenvalue is 5e-5: the zero-mode tolerance follows tol there,
    test_stability's test_zero_modes_at_the_draft_preset)."""
    branch = continue_branch(problem("rod3d_twisted_ends"), "ends.end.position[0]", 0.58, steps=2)
    assert branch.reached and branch.ok, branch.reason
    for p in branch.points:
        st = p.solution.stability
        assert st["index"] == 0 and any("rotation e1" in z["generator"] for z in st["zero_modes"]), p.parameter


CANTILEVER = """[curve]
dimension = {dim}
closed = false
length = 1.0

[stiffness]
profile = "constant"
value = 1.0

[ends]
{which} = {{ position = {zero}, tangent = {e1} }}
"""


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("which", ["start", "end"])
def test_a_rod_with_one_end_given_solves(dim, which, tmp_problem):
    """[ends] with one entry only (a cantilever: the other end free, each entry optional): the validated problem
    as a dict leaves the free end out, and the refinement's family test read it (KeyError: an internal error);
    unloaded, the rod is straight along the clamped tangent, B = 0."""
    zero, e1 = ([0.0] * dim), ([1.0] + [0.0] * (dim - 1))
    pr = oe.load_problem(tmp_problem(CANTILEVER.format(dim=dim, which=which, zero=zero, e1=e1)))
    assert set(pr.to_dict()["ends"]) == {which}
    assert aligned_axis(pr.to_dict()["ends"]) is None
    sol = oe.solve(pr)
    assert sol.status == "solved" and abs(sol.energy) <= 1e-12, sol.message
    chord = np.asarray(sol.position[-1]) - np.asarray(sol.position[0])
    assert np.allclose(chord, e1, atol=1e-10)
