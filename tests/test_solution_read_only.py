"""A Solution is read-only throughout (README "Using it"): its records and samples refuse writes, so that
evaluate, export, save and comparisons read the solve's own numbers; to_dict() and dataclasses.replace give
changed copies, and the JSON is the same as a plain dict's."""

import copy
import dataclasses
import json
import pickle
from pathlib import Path

import numpy as np
import pytest

import ocp_elastica as oe

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
PINNED_ENERGY = 5.700591761515525  # NOTES.md: pinned–pinned, g = L/2
S = np.linspace(0.0, 1.0, 13)


@pytest.fixture(scope="module")
def pinned():
    sol = oe.solve(oe.load_problem(PROBLEMS / "pinned_pinned.toml"))
    assert sol.ok and sol.energy == pytest.approx(PINNED_ENERGY, rel=1e-10)
    return sol


@pytest.mark.parametrize("write", [
    lambda sol: sol.position[0].__setitem__(0, 99.0),           # a row of the samples
    lambda sol: sol.position.append([0.0, 0.0]),
    lambda sol: sol.s.sort(reverse=True),
    lambda sol: sol.tangent.__iadd__([[1.0, 0.0]]),
    lambda sol: sol.multipliers["a"].__setitem__(0, 5.0),       # the constants
    lambda sol: sol.collocation["nodes"][1].__setitem__(3, 1.0),  # what evaluate reads
    lambda sol: sol.collocation["edges"].reverse(),
    lambda sol: sol.collocation.update(degree=2),
    lambda sol: sol.mesh["history"].clear(),
    lambda sol: sol.mesh["history"][0].pop("energy"),
    lambda sol: sol.solver.__setitem__("tol", 1.0),
    lambda sol: sol.problem["stiffness"].__setitem__("value", 2.0),  # what evaluate's ϱ(s) is made of
    lambda sol: sol.problem["ends"]["end"]["position"].__setitem__(0, 0.1),
    lambda sol: sol.certificate.__delitem__("passed"),
    lambda sol: sol.extra.setdefault("x", 1),
])
def test_a_solution_refuses_writes_into_its_records_and_samples(pinned, write):
    # they went through and corrupted the later evaluate, export, save and comparisons without a word
    text, curve = pinned.to_json(), pinned.evaluate(S)
    with pytest.raises(TypeError, match=r"read-only.*dataclasses\.replace\(sol, .*sol\.to_dict\(\)"):
        write(pinned)
    assert pinned.to_json() == text and pinned.energy == pytest.approx(PINNED_ENERGY, rel=1e-10)
    again = pinned.evaluate(S)
    assert all(np.array_equal(again[k], curve[k]) for k in curve)


def test_a_solution_read_from_a_dict_does_not_share_it(pinned):
    data = json.loads(pinned.to_json())
    back = oe.Solution.from_dict(data)
    data["collocation"]["edges"].reverse()  # the caller's dict is its own: edges reversed there, not in back
    data["position"][0][0] = 99.0
    assert back.position[0] == pinned.position[0] and back.to_json() == pinned.to_json()
    assert np.array_equal(back.evaluate(S)["position"], pinned.evaluate(S)["position"])


def test_changed_copies_come_from_to_dict_and_dataclasses_replace(pinned):
    data, first = pinned.to_dict(), list(pinned.position[0])
    data["position"][0][0] = 99.0  # plain, writable copies
    data["multipliers"]["a"][0] = 5.0
    data["mesh"]["history"].clear()
    assert pinned.position[0] == first and pinned.multipliers["a"][0] != 5.0 and pinned.mesh["history"]
    assert type(data["position"]) is list and type(data["position"][0]) is list and type(data["mesh"]) is dict
    changed = oe.Solution.from_dict(data)
    assert changed.position[0][0] == 99.0 and changed.multipliers["a"][0] == 5.0
    moved = dataclasses.replace(pinned, position=[[x + 1.0, y] for x, y in pinned.position])
    assert moved.position[0] == [first[0] + 1.0, first[1]] and pinned.position[0] == first
    with pytest.raises(TypeError, match="read-only"):
        moved.position[0][0] = 3.0  # a replaced field is read-only too


def test_a_read_only_solution_copies_pickles_and_compares_as_plain_data(pinned, tmp_path):
    for again in (pickle.loads(pickle.dumps(pinned)), copy.deepcopy(pinned), copy.copy(pinned)):
        assert again == pinned and again.to_json() == pinned.to_json()
    assert pinned.position[0] == list(pinned.position[0]) and isinstance(pinned.multipliers, dict)
    path = pinned.save(tmp_path / "a.json")
    assert oe.Solution.load(path).save(tmp_path / "b.json").read_bytes() == path.read_bytes()
