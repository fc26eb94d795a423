"""numpy values where the API takes user values (Problem.replace, oe.problem_from_dict, Solver.solve(**changes),
oe.Vary, the continuation's arguments): accepted as the Python values they stand for and stored as those (the
JSON and to_dict() stay plain), refused with the same messages as the Python values when those are refused."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import ocp_elastica as oe
from ocp_elastica.continuation import check as check_continuation

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
PINNED_ENERGY = 5.700591761515525  # NOTES.md: pinned–pinned, end gap g = L/2


def problem(name: str) -> oe.Problem:
    return oe.load_problem(PROBLEMS / f"{name}.toml")


def assert_plain(value) -> None:
    """Only Python's own types, down to every number (no numpy scalar: json.dumps refuses np.int64)."""
    if isinstance(value, dict):
        for v in value.values():
            assert_plain(v)
    elif isinstance(value, (list, tuple)):
        for v in value:
            assert_plain(v)
    else:
        assert type(value) in (int, float, bool, str, type(None)), f"{value!r} is a {type(value).__name__}"


@pytest.mark.parametrize("name, numpy, python", [
    ("pinned_pinned", {"ends__end__position": np.array([0.4, 0])}, {"ends__end__position": [0.4, 0.0]}),
    ("pinned_pinned", {"ends__end__position": [np.float32(0.25), np.int64(0)]}, {"ends__end__position": [0.25, 0]}),
    ("pinned_pinned", {"curve__length": np.float64(2.0), "stiffness__value": np.float32(1.5)},
     {"curve__length": 2.0, "stiffness__value": 1.5}),
    ("pinned_pinned", {"solver__intervals": np.int64(2000), "solver__refine": np.bool_(False)},
     {"solver__intervals": 2000, "solver__refine": False}),  # max_intervals follows the intervals up to 2000
    ("circle_3fold", {"curve__turning_number": np.int64(2)}, {"curve__turning_number": 2}),
    ("pinned_pinned", {"ends__end__position": (0.4, np.int64(0))}, {"ends__end__position": [0.4, 0]}),  # a tuple
    ("closed_table_stiffness", {"stiffness__values": np.array([1.0, 0.5, 0.35, 0.3, 0.45, 0.8, 1.0])},
     {"stiffness__values": [1.0, 0.5, 0.35, 0.3, 0.45, 0.8, 1.0]}),
])
def test_replace_takes_numpy_values_as_the_python_values(name, numpy, python):
    # each was a ProblemError ("expected a list of 2 numbers, got ndarray", "expected an integer, got int64")
    p = problem(name)
    got, want = p.replace(**numpy), p.replace(**python)
    assert got == want and got.to_dict() == want.to_dict()
    assert_plain(got.to_dict())
    assert json.dumps(got.to_dict()) == json.dumps(want.to_dict())


def test_problem_from_dict_takes_numpy_values():
    p = problem("pinned_pinned")
    data = p.to_dict()
    data["ends"]["end"]["position"] = np.array([0.5, 0.0])
    data["curve"]["length"] = np.float64(1.0)
    data["solver"]["max_iter"] = np.int64(500)
    back = oe.problem_from_dict(data)
    assert back.to_dict() == p.to_dict()
    assert_plain(back.to_dict())


def test_a_re_solve_takes_a_numpy_end_position():
    solver = oe.Solver(problem("pinned_pinned"))
    assert solver.solve(ends__end__position=np.array([0.4, 0.0])).ok
    sol = solver.solve(ends__end__position=np.array([1.0, 0.0]) / 2)
    # the end (0.5, 0): the closed form of NOTES.md, and a plain JSON
    assert sol.ok and sol.energy == pytest.approx(PINNED_ENERGY, rel=1e-8)
    assert sol.problem["ends"]["end"]["position"] == [0.5, 0.0]
    assert json.loads(sol.to_json())["problem"] == sol.problem


@pytest.mark.parametrize("key, numpy, python", [
    ("ends__end__position", np.array([0.5, 0.0, 0.0]), [0.5, 0.0, 0.0]),  # wrong length
    ("ends__end__position", np.array([[0.5, 0.0]]), [[0.5, 0.0]]),        # 2-D where a vector is expected
    ("ends__end__position", np.array([np.nan, 0.0]), [math.nan, 0.0]),
    ("ends__end__position", np.array([0.5 + 1j, 0.0]), [0.5 + 1j, 0.0]),
    ("ends__end__position", np.array([True, False]), [True, False]),
    ("curve__length", np.bool_(True), True),                               # a boolean where a number is expected
    ("curve__length", np.complex128(1.0), complex(1.0)),
    ("curve__length", np.float64(np.inf), math.inf),
    ("curve__length", np.array([1.0]), [1.0]),
    ("solver__intervals", np.float64(32.0), 32.0),
    ("solver__intervals", np.int64(0), 0),
    ("solver__refine", np.int64(1), 1),
])
def test_numpy_values_are_refused_as_the_python_values_with_the_same_message(key, numpy, python):
    p = problem("pinned_pinned")
    with pytest.raises(oe.ProblemError) as want:
        p.replace(**{key: python})
    with pytest.raises(oe.ProblemError) as got:
        p.replace(**{key: numpy})
    assert str(got.value) == str(want.value)


def test_vary_takes_numpy_numbers_and_keeps_python_ones():
    p = problem("pinned_pinned")
    vary = oe.Vary("ends.end.position[0]", np.float32(0.25), np.float64(0.5), np.int64(3))
    assert (type(vary.start), type(vary.stop), type(vary.count)) == (float, float, int)
    assert vary == oe.Vary("ends.end.position[0]", 0.25, 0.5, 3)
    plan = oe.plan_sweep(p, [vary])
    assert [pt.values["ends.end.position[0]"] for pt in plan.points] == [0.25, 0.375, 0.5]
    assert_plain([pt.changes for pt in plan.points])
    with pytest.raises(oe.SweepError) as got:
        oe.plan_sweep(p, [oe.Vary("stiffness.value", 1.0, 2.0, np.bool_(True))])
    with pytest.raises(oe.SweepError) as want:
        oe.plan_sweep(p, [oe.Vary("stiffness.value", 1.0, 2.0, True)])
    assert str(got.value) == str(want.value)


def test_continuation_arguments_take_numpy_numbers():
    # steps = np.int64(10) was "expected a whole number of steps from 1 to ..., got np.int64(10)"
    p = problem("pinned_pinned")
    par, target = check_continuation(p, "ends.end.position[0]", np.float64(0.6), np.int64(10), np.float32(0.05),
                                     np.int64(40))
    assert target == 0.6 and type(target) is float and par.start == 0.5
    with pytest.raises(oe.ContinuationError, match="--steps"):
        check_continuation(p, "ends.end.position[0]", 0.6, np.bool_(True))


def test_a_continuation_with_numpy_arguments_runs_and_writes_plain_json():
    p = problem("pinned_pinned")
    branch = oe.continue_branch(p, "ends.end.position[0]", np.float64(0.52), np.int64(2), np.float32(0.05),
                                stability=False, max_points=np.int64(3))
    assert branch.reached and branch.target == 0.52
    data = json.loads(json.dumps(branch.to_dict(), allow_nan=False))  # np.float32 is no JSON number
    assert data["points"][-1]["parameter"] == pytest.approx(0.52, abs=1e-12)
    cold = oe.Solver(p.replace(ends__end__position=[0.52, 0.0])).solve()  # the last point against a cold solve
    assert branch.points[-1].solution.energy == pytest.approx(cold.energy, rel=1e-8)
