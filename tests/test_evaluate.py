"""Solution.evaluate(s): the solve's own collocation polynomials at any arc length, identical after a JSON round
trip, against closed forms between the samples; and non-finite numbers written as null, never as 0."""

import json
import math
from decimal import Decimal
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import independent
import ocp_elastica as oe
from conftest import problem
from ocp_elastica.solve import _clean

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"


@pytest.fixture(scope="module")
def circle():
    return oe.solve(oe.load_problem(PROBLEMS / "circle_3fold.toml"))


@pytest.fixture(scope="module")
def space():
    return oe.solve(oe.load_problem(PROBLEMS / "holonomy_circle_constant.toml"))


def test_at_the_samples_it_gives_the_samples(circle, space):
    for sol in (circle, space):
        e = sol.evaluate(sol.s)
        assert np.allclose(e["position"], sol.position, rtol=0, atol=1e-14 * sol.length)
        assert np.allclose(e["tangent"], sol.tangent, rtol=0, atol=1e-14)
    assert np.allclose(circle.evaluate(circle.s)["curvature"], circle.curvature, rtol=0, atol=1e-12)
    # 3-D: the part of T' normal to T is (κ₁, κ₂) in the parallel frame (T of the polynomials is unit only to
    # the discretisation's accuracy between the nodes, hence the tolerance)
    e = space.evaluate(space.s)
    t, dt = e["tangent"], e["curvature"]
    normal_part = dt - np.sum(dt * t, axis=1)[:, None] * t / np.sum(t * t, axis=1)[:, None]
    assert np.allclose(np.linalg.norm(normal_part, axis=1), np.linalg.norm(space.curvature, axis=1), rtol=1e-6)


def test_between_the_samples_it_follows_the_closed_form(circle):
    # circle_3fold: the 3-fold circle of constant ϱ, κ = 2π·3/L, centre at (0, L/(6π)) from γ(0) = 0, T(0) = e₁
    L = circle.length
    s = np.random.default_rng(7).uniform(0, L, 500)
    e = circle.evaluate(s)
    kappa = 2 * math.pi * 3 / L
    assert np.allclose(e["curvature"], kappa, rtol=1e-6)
    radius = np.linalg.norm(e["position"] - np.array([0.0, 1 / kappa]), axis=1)
    assert np.allclose(radius, 1 / kappa, rtol=1e-8)
    assert np.allclose(np.linalg.norm(e["tangent"], axis=1), 1.0, atol=1e-12)
    assert np.allclose(e["tangent"][:, 0], np.cos(kappa * s), atol=1e-7)  # θ = κs


def test_a_loaded_solution_evaluates_identically(circle, space, tmp_path):
    s = np.linspace(0, 1, 97) ** 2
    for sol in (circle, space):
        back = oe.Solution.load(sol.save(tmp_path / f"{sol.name}.json"))
        a, b = sol.evaluate(s * sol.length), back.evaluate(s * sol.length)
        assert all(np.array_equal(a[k], b[k]) for k in a)


def test_a_loaded_solution_evaluates_without_the_guess_file_it_started_from(circle, tmp_path):
    # a solve from [initial] shape = "file" keeps initial.path in its problem; evaluate re-validated the whole
    # problem and so raised "initial.path: '…/prev.json': does not exist" once that file was moved or the JSON
    # read on another machine, though it needs only the stiffness
    circle.save(tmp_path / "prev.json")
    (tmp_path / "p.toml").write_text((PROBLEMS / "circle_3fold.toml").read_text(encoding="utf-8").replace(
        'shape = "circle"\nturns = 3', 'shape = "file"\npath = "prev.json"'), encoding="utf-8")
    sol = oe.solve(oe.load_problem(tmp_path / "p.toml"))
    assert sol.status == "solved" and sol.problem["initial"]["shape"] == "file"
    sol.save(tmp_path / "out.json")
    (tmp_path / "prev.json").unlink()
    loaded = oe.Solution.load(tmp_path / "out.json")
    assert np.array_equal(loaded.evaluate(loaded.s)["position"], np.asarray(sol.position))


def test_a_file_without_the_record_says_so(circle):
    data = json.loads(circle.to_json())
    del data["collocation"]
    with pytest.raises(ValueError, match="collocation record"):
        oe.Solution.from_dict(data).evaluate([0.0])


@pytest.mark.parametrize("key, change, words", [
    ("edges", lambda v: v[::-1], "edges: expected increasing mesh edges from 0 to 1"),  # positions of 1e10·L
    ("edges", lambda v: v[:-1], "edges: expected increasing mesh edges from 0 to 1"),
    ("edges", lambda v: v[:1] + v[2:], "nodes: expected 3 rows of 378 numbers"),  # one interval fewer than nodes
    ("edges", lambda v: None, "edges: expected increasing mesh edges from 0 to 1"),
    ("nodes", lambda v: v[:-1], "nodes: expected"),
    ("nodes", lambda v: None, "nodes: expected"),
    ("nodes", lambda v: 3, "nodes: expected"),
    ("degree", lambda v: 12, "degree: expected an integer from 1 to 9"),
    ("degree", lambda v: None, "degree: expected an integer from 1 to 9"),
    ("scheme", lambda v: "gauss", "scheme: expected legendre or radau"),
    ("end", lambda v: 3, "end: expected"),
    ("end", lambda v: [], "end: expected"),
    ("constants", lambda v: [], "constants: expected"),
    ("constants", lambda v: "x", "constants: expected"),
    ("stiffness_scale", lambda v: None, "stiffness_scale: expected a positive number"),
    ("stiffness_scale", lambda v: [], "stiffness_scale: expected a positive number"),
])
def test_a_malformed_collocation_record_is_one_value_error_naming_the_entry(circle, key, change, words):
    # a hand-edited or truncated file gave IndexError, TypeError or CasADi's assertions, or (edges reversed)
    # positions of 1e10·L without a word
    data = json.loads(circle.to_json())
    data["collocation"][key] = change(data["collocation"][key])
    with pytest.raises(ValueError, match=r"^Solution.evaluate: the collocation record is malformed: collocation\."
                       + words.replace("(", r"\(")):
        oe.Solution.from_dict(data).evaluate([0.1, 0.5])


def test_an_arc_length_off_the_curve_is_refused(circle):
    # the polynomials extrapolated past the ends are no part of the curve (s = -1 on figure-eight-sized curves gave
    # positions of 680·L, silently); the rounding of σ·L is accepted
    L = circle.length
    for bad in (-0.01 * L, 1.01 * L, math.nan, math.inf):
        with pytest.raises(ValueError, match=r"outside the curve's arc lengths \[0, L\]"):
            circle.evaluate([0.5 * L, bad])
    ends = circle.evaluate([-1e-12 * L, L * (1 + 1e-12)])
    assert np.allclose(ends["position"], [circle.position[0], circle.position[-1]], rtol=0, atol=1e-10 * L)


@pytest.mark.parametrize("name, u0", [("rod3d_clamped_clamped", [0.0, 0.0, 1.0]),  # no frame in the model: T(0)×e₂
                                      ("closed3d_gaussian_bumps", [0.0, 1.0, 0.0])])  # holonomy 0.8: U(0) = e₂
def test_3d_evaluate_gives_the_parallel_frame_of_the_curvature_function(name, u0, tmp_path):
    # a tube swept along a space curve needs a twist-free frame; evaluate gave none, and the U of the JSON's
    # (κ₁, κ₂) was nowhere. Truth: DOP853 on condition 4 with U' = −⟨U, T'⟩T from the reported start, U(0) as the
    # README's Conventions say
    sol = oe.solve(problem(name))
    assert sol.status == "solved", sol.message
    L, a, b = sol.length, np.asarray(sol.multipliers["a"]), np.asarray(sol.multipliers["b"])
    rhs = independent.spatial_rhs(independent.stiffness(sol.problem["stiffness"], sol.closed), a, b)
    s = np.sort(np.concatenate([np.random.default_rng(5).uniform(0, L, 200), [0.0, L]]))
    re = solve_ivp(rhs, (0.0, L), np.concatenate([sol.position[0], sol.tangent[0], u0, [0.0]]), method="DOP853",
                   t_eval=s, rtol=1e-13, atol=1e-14).y.T
    e = sol.evaluate(s)
    u, t = e["normal"], e["tangent"]
    assert np.max(np.linalg.norm(u - re[:, 6:9], axis=1)) < 1e-9
    assert np.max(np.abs(np.sum(u * t, axis=1))) < 1e-12 and np.max(np.abs(np.linalg.norm(u, axis=1) - 1)) < 1e-12
    # continuous across the mesh points, where each interval's reconstruction starts afresh
    edges, eps = np.asarray(sol.mesh["edges"])[1:-1], 1e-13 * L  # |U'| ≤ |κ|: the true change is below 1e-12
    jump = sol.evaluate(edges + eps)["normal"] - sol.evaluate(edges - eps)["normal"]
    assert np.max(np.linalg.norm(jump, axis=1)) < 1e-10
    # the frame of the samples' curvature function: (κ₁, κ₂) = (−⟨T', U⟩, −⟨T', T×U⟩)
    at = sol.evaluate(sol.s)
    kappa = np.column_stack([-np.sum(at["curvature"] * at["normal"], axis=1),
                             -np.sum(at["curvature"] * np.cross(at["tangent"], at["normal"]), axis=1)])
    assert np.max(np.abs(kappa - np.asarray(sol.curvature))) < 1e-12 * np.max(np.abs(kappa))
    if sol.closed:  # U(L) = cos h·U(0) + sin h·T(0)×U(0): the twist a renderer must take out at the seam
        h = sol.holonomy
        assert np.linalg.norm(u[-1] - (math.cos(h) * u[0] + math.sin(h) * np.cross(t[0], u[0]))) < 1e-9
    back = oe.Solution.load(sol.save(tmp_path / "curve.json")).evaluate(s)
    assert np.array_equal(back["normal"], u)


def test_many_arc_lengths_are_evaluated_in_bounded_memory(space):
    # a renderer's fine polyline: 400,000 points of a 3-D curve took a peak of ~6× the 42 MB of fields returned
    # (the dense output's stencils and states of every point at once: 1 GB of RSS for 10⁶ points); now in chunks of
    # EVALUATE_CHUNK points, whose working set (about 1 kB a point: 63 MB measured) comes on top of the output
    import tracemalloc

    from ocp_elastica.solution import EVALUATE_CHUNK

    s = np.linspace(0.0, space.length, 400_000)
    space.evaluate(s[:10])  # CasADi's Functions built outside the measurement
    tracemalloc.start()
    try:
        e = space.evaluate(s)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    output = sum(v.nbytes for v in e.values())
    assert peak < output + 1600 * EVALUATE_CHUNK, (peak / 1e6, output / 1e6)  # measured: 104 MB, bound 146
    edges = np.array([0, EVALUATE_CHUNK - 1, EVALUATE_CHUNK, EVALUATE_CHUNK + 1, len(s) - 1])
    alone = space.evaluate(s[edges])  # the chunks' seams: the same numbers as points evaluated on their own
    assert all(np.array_equal(alone[k], e[k][edges]) for k in e)


def test_2d_evaluate_has_no_normal(circle):
    assert set(circle.evaluate([0.0, 1.0])) == {"s", "position", "tangent", "curvature"}


def test_float32_arc_lengths_reach_the_end_of_the_curve(space):
    # a renderer's np.linspace(0, L, n, dtype=np.float32) ends at float32(L), which for L = 2π is 1.7e-7 past L:
    # it was refused as "outside the curve's arc lengths"; now the spacing of the caller's type is the slack
    L = space.length
    grid = np.linspace(0, L, 9, dtype=np.float32)
    assert float(grid[-1]) - L > 1e-9 * L  # the end rounds up, by more than the float64 slack
    e = space.evaluate(grid)
    assert e["s"].tolist() == grid.astype(float).tolist()
    # at float32's own precision the ends are the curve's ends: |γ(s) − γ(L)| ≤ |s − L| (|T| = 1)
    ends = np.asarray(space.position)[[0, -1]]
    assert np.max(np.linalg.norm(e["position"][[0, -1]] - ends, axis=1)) <= 1.2e-7 * L
    assert np.allclose(e["tangent"][-1], space.tangent[-1], rtol=0, atol=1e-6)
    with pytest.raises(ValueError, match="outside the curve's arc lengths"):  # a float32 step past the end is not
        space.evaluate(np.float32(L * (1 + 1e-5)))
    with pytest.raises(ValueError, match="outside the curve's arc lengths"):  # nor a float64 one of the same size
        space.evaluate(L + 1.75e-7)


def test_an_arc_length_that_is_no_real_number_is_one_value_error(circle):
    # None was read as NaN ("s = nan is outside …", a value the caller never passed), a string gave numpy's
    # "could not convert string to float" without saying where, a complex number a TypeError
    for bad in (None, [0.1, None], "abc", 1 + 2j, [True]):
        with pytest.raises(ValueError, match=r"^Solution.evaluate: s must be real numbers, arc lengths in \[0, L\]"):
            circle.evaluate(bad)
    assert circle.evaluate(np.arange(2))["s"].tolist() == [0.0, 1.0]  # integers are arc lengths, and any real
    assert circle.evaluate([Fraction(1, 2), Decimal("0.25")])["s"].tolist() == [0.5, 0.25]


def test_any_shape_of_s_is_read_flat_and_none_gives_empty_fields(circle, space):
    # a 2 × 2 array of s gave "s" back 2 × 2 but 4 rows of positions; s = [] raised CasADi's "Degenerate map
    # operation" (a RuntimeError)
    for sol in (circle, space):
        L = sol.length
        grid = np.array([[0.1, 0.2], [0.3, 0.4]]) * L
        e, flat = sol.evaluate(grid), sol.evaluate(grid.ravel())
        assert e["s"].shape == (4,) and all(np.array_equal(e[k], flat[k]) for k in e)
        empty, one = sol.evaluate([]), sol.evaluate(0.0)
        assert {k: v.shape for k, v in empty.items()} == {k: (0, *v.shape[1:]) for k, v in one.items()}


def test_conventions_follow_the_dimension(circle, space):
    assert "planar" in circle.conventions and "JT" in circle.conventions
    assert "condition 4" in space.conventions and "planar" not in space.conventions
    for sol in (circle, space):  # a file written without the field gets those of its dimension
        data = json.loads(sol.to_json())
        del data["conventions"]
        assert oe.Solution.from_dict(data).conventions == sol.conventions


def test_non_finite_numbers_become_null_never_zero():
    assert _clean([1.5, math.nan, math.inf, -math.inf]) == [1.5, None, None, None]
    assert _clean([[0.0, math.nan]]) == [[0.0, None]]
