"""``Problem.replace`` acts as an edit of the problem file: the fields the file set are kept, every default is
filled in anew (so a default that depends on a changed field follows it), a field set to None is removed, and a
new stiffness profile or guess shape starts its table afresh. Truth: the edited file, loaded."""

import pytest

import ocp_elastica as oe
from conftest import PROBLEMS

# a closed planar curve that leaves its turning number (default 1), guess and solver options to the defaults
CLOSED = """name = "loop"
[curve]
dimension = 2
closed = true
length = 6.0
[stiffness]
profile = "sinusoid"
amplitude = 0.5
offset = 1.5
phase = 0.0
wavenumber = 1
"""


def same(a: oe.Problem, b: oe.Problem) -> bool:
    """The same problem (every table and the fields set), wherever each came from."""
    return a.to_dict() == b.to_dict() and a.given == b.given


def edited(tmp_problem, text: str, old: str, new: str) -> oe.Problem:
    """The problem of ``text`` with the line ``old`` replaced by ``new``, loaded as a file."""
    assert old in text
    return oe.load_problem(tmp_problem(text.replace(old, new), "edited.toml"))


@pytest.mark.parametrize("old, new, changes", [
    # the turning number's default (1, closed planar curves only) follows the curve
    ("dimension = 2", "dimension = 3", {"curve__dimension": 3}),
    ("closed = true\nlength = 6.0", "closed = false\nlength = 6.0\n[ends]\nstart = { position = [0.0, 0.0] }\nend = { position = [3.0, 0.0] }",
     {"curve__closed": False, "ends__start__position": [0.0, 0.0], "ends__end__position": [3.0, 0.0]}),
    # a new profile's parameters only: the sinusoid's do not carry over
    ('profile = "sinusoid"\namplitude = 0.5\noffset = 1.5\nphase = 0.0\nwavenumber = 1', 'profile = "constant"\n'
     "value = 2.0", {"stiffness__profile": "constant", "stiffness__value": 2.0}),
    # a mode's own iteration limit, when the file sets none
    ("[stiffness]", '[solver]\nmode = "minimize"\n[stiffness]', {"solver__mode": "minimize"}),
])
def test_replace_equals_the_edited_file(tmp_problem, old, new, changes):
    base = oe.load_problem(tmp_problem(CLOSED, "loop.toml"))
    assert same(base.replace(**changes), edited(tmp_problem, CLOSED, old, new))


def test_replace_keeps_what_the_file_set(tmp_problem):
    """A field the file set stays set through a change of the field its default depends on (as in the edited
    file): the iteration limit through a change of mode, the turning number through a change of closedness —
    which makes the problem wrong, and the error says how to remove the field."""
    text = CLOSED.replace("length = 6.0", "length = 6.0\nturning_number = 2") + "[solver]\nmax_iter = 40\n"
    base = oe.load_problem(tmp_problem(text, "loop.toml"))
    stationary = base.replace(solver__mode="stationary")
    assert stationary.solver["max_iter"] == 40 and stationary.curve["turning_number"] == 2
    assert same(stationary, edited(tmp_problem, text, "max_iter = 40", 'max_iter = 40\nmode = "stationary"'))
    with pytest.raises(oe.ProblemError) as err:
        base.replace(curve__closed=False)
    assert err.value.field == "curve.turning_number"
    assert "the problem sets curve.turning_number; replace(curve__turning_number=None) removes it" in str(err.value)
    with pytest.raises(oe.ProblemError) as err:  # the field changed is the user's own: no such hint
        base.replace(curve__closed=False, curve__turning_number=3)
    assert "removes it" not in str(err.value)


def test_none_removes_a_field_or_a_table(tmp_problem):
    text = CLOSED.replace("length = 6.0", "length = 6.0\nturning_number = 2")
    base = oe.load_problem(tmp_problem(text, "loop.toml"))
    assert same(base.replace(curve__turning_number=None), oe.load_problem(tmp_problem(CLOSED, "plain.toml")))
    assert base.replace(curve__turning_number=None).curve["turning_number"] == 1
    # an open file closed: its ends and its open guess removed, the closed curve's defaults filled in
    pinned = oe.load_problem(PROBLEMS / "pinned_pinned.toml")
    closed = pinned.replace(curve__closed=True, ends=None, initial__shape=None)
    pinned_text = (PROBLEMS / "pinned_pinned.toml").read_text()
    as_file = pinned_text.replace("closed = false", "closed = true").replace(
        "[ends]\nstart = { position = [0.0, 0.0] }\nend = { position = [0.5, 0.0] }\n", "").replace(
        '[initial]\nshape = "arc"\n', "")
    assert same(closed, oe.load_problem(tmp_problem(as_file, "pinned_pinned.toml")))
    assert closed.initial["shape"] == "circle" and closed.curve["turning_number"] == 1 and closed.ends == {}
    assert same(pinned.replace(ends__end__tangent=None), pinned)  # removing what is not there changes nothing


def test_a_local_replace_records_what_it_set():
    """The re-solve path (stiffness and ends only) keeps track of the fields set, like the whole validation."""
    base = oe.load_problem(PROBLEMS / "pinned_pinned.toml")
    moved = base.replace(ends__end__position=[0.4, 0.0], ends__end__tangent=[1.0, 0.0])
    assert "ends.end.tangent" in moved.given and "curve.length" in moved.given
    assert "solver.max_iter" not in moved.given
    assert moved.replace(solver__mode="stationary").solver["max_iter"] == \
        base.replace(solver__mode="stationary").solver["max_iter"]
    assert same(moved.replace(ends__end__tangent=None), base.replace(ends__end__position=[0.4, 0.0]))


def test_a_turning_number_change_moves_guess_turns_the_file_spells_out_as_its_default():
    """``circle_3fold`` sets turns = 3 with turning_number = 3, the default spelled out: a new turning number moves
    them, as the default would move (turns the file sets to anything else stay)."""
    base = oe.load_problem(PROBLEMS / "circle_3fold.toml")
    assert base.initial["turns"] == 3 and "initial.turns" in base.given
    assert base.replace(curve__turning_number=2).initial["turns"] == 2
    assert base.replace(initial__turns=5).replace(curve__turning_number=2).initial["turns"] == 5
