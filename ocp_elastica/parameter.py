"""The continuation parameter λ: a numeric field of the problem file that the NLP takes as a parameter (a length,
a holonomy, a stiffness number, an end position component), checked to be one (:func:`parameter`), and the
problem at any of its values (:class:`Parameter`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from .problem import Fields, Problem, ProblemError, holonomy_in_range, thaw

ROOTS = ("curve", "stiffness", "ends")  # the parts of a problem file that hold NLP parameters
BAKED_IN = ("tangent", "normal")  # the end fields that fix the NLP's structure (solve._structure)


class ContinuationError(ValueError):
    """Invalid continuation input: ``argument`` (``--parameter``, ``--to``, ``--steps``, ``--max-step``) and
    the message."""

    def __init__(self, argument: str, message: str):
        self.argument, self.message = argument, message
        super().__init__(f"{argument}: {message}")


@dataclass(frozen=True)
class Parameter:
    """A numeric field of the problem that the NLP takes as a parameter: its dotted ``name``
    (``ends.end.position[0]``), the base problem and the value there."""

    name: str
    problem: Problem
    start: float

    def changes(self, value: float) -> dict[str, Any]:
        """The ``Problem.replace`` / ``Solver.solve`` changes that set the field to ``value``."""
        from .sweep import Vary, _point

        return _point(0, self.problem.to_dict(), [Vary(self.name, value, value, 1)], [value]).changes

    def problem_at(self, value: float) -> Problem:
        """The validated problem with the field at ``value`` (raises :class:`ProblemError`)."""
        return self.problem.replace(**self.changes(value))

    def unchecked_at(self, value: float) -> Problem:
        """The problem with the field at ``value``, not re-validated: for the values between the validated
        start and target (the full validation samples ϱ on a fine grid and costs more than a warm re-solve;
        the caller checks ϱ > 0 at the collocation points; a holonomy is stored reduced to [0, 2π), as validation
        stores it, while λ itself runs on)."""
        from .sweep import _tokens

        tokens = _tokens(self.name)
        table = thaw(getattr(self.problem, tokens[0]))
        parent = table
        for t in tokens[1:-1]:
            parent = parent[t]
        parent[tokens[-1]] = holonomy_in_range(float(value)) if tokens == ["curve", "holonomy"] else float(value)
        return dataclasses.replace(self.problem, **{tokens[0]: Fields(table)})


def _baked_in(tokens: list[str | int]) -> bool:
    """Whether the field of these name tokens is an end's tangent or normal (part of the NLP's structure)."""
    return tokens[0] == "ends" and len(tokens) > 2 and tokens[2] in BAKED_IN


def _accepted(problem: Problem, name: str) -> bool:
    """Whether :func:`parameter` takes the existing real field ``name`` (the list that an unknown name offers)."""
    try:
        parameter(problem, name)
    except ContinuationError:
        return False
    return True


def parameter(problem: Problem, name: str) -> Parameter:
    """Check that ``name`` is a continuous NLP parameter of ``problem``; raises :class:`ContinuationError`
    (argument ``--parameter``) naming what is wrong: an unknown field, not a number, an integer, a field that
    is no parameter of the NLP (the guess, the solver's or output's options) or one that changes its structure
    (a tangent, a table's knots). ``curve.holonomy`` is a parameter of a problem that prescribes one."""
    from .solve import _structure, _what_changed
    from .models import aligned_axis
    from .stiffness import periodic_table
    from .sweep import _lookup, _tokens, numeric_fields

    arg = f"--parameter {name}"
    data = problem.to_dict()
    try:
        value = _lookup(data, _tokens(name))
    except (ValueError, KeyError):
        names = [n for n in numeric_fields(data) if _accepted(problem, n)]
        raise ContinuationError(arg, f"no such field in this problem; real fields: {', '.join(names)}") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ContinuationError(arg, f"not a numeric field (it holds {type(value).__name__} {value!r})")
    if isinstance(value, int):
        raise ContinuationError(arg, "an integer field: a family is continued in a real number")
    if name.split(".")[0] not in ROOTS:
        raise ContinuationError(arg, "not a parameter of the NLP (only fields under curve, stiffness and ends are)")
    tokens = _tokens(name)
    if _baked_in(tokens):
        # a unit vector, normalised by the validation: a small move of one component may leave it unchanged,
        # so the trial moves below could not see that it is baked into the NLP (solve._structure)
        raise ContinuationError(arg, f"changes the NLP's structure (ends.{tokens[1]}.{tokens[2]} is baked into it), so "
                                "it is not a parameter of the NLP; continue the length, the holonomy, a stiffness "
                                "number or an end position component instead")
    par = Parameter(name, problem, float(value))
    why = ""
    for trial in (value * (1 + 1e-3) + 1e-3, value * (1 - 1e-3) - 1e-3):
        try:
            moved = par.problem_at(trial)
        except ProblemError as exc:
            why = f" ({name} = {trial:g}: {exc.field}: {exc.message})"
            continue
        if _structure(moved) != _structure(problem):
            raise ContinuationError(arg, f"changes the NLP's structure ({_what_changed(problem, moved)}), so it is "
                                    "not a parameter of the NLP; continue the length, the holonomy, a stiffness number "
                                    "or an end position component instead")
        if problem.closed and problem.stiffness["profile"] == "table" \
                and periodic_table(problem.stiffness["values"]) and not periodic_table(moved.stiffness["values"]):
            raise ContinuationError(arg, "moves an end value of the closed curve's periodic stiffness table (first and "
                                    "last value equal): the table becomes non-periodic and its spline switches from "
                                    "periodic to not-a-knot, so ϱ jumps at the start and the family is not continuous "
                                    "in it; continue an interior value, the length or an end position instead")
        if problem.dimension == 3 and not problem.closed and aligned_axis(problem.ends) is not None \
                and aligned_axis(moved.ends) is None:
            raise ContinuationError(arg, "moves a clamped end off the axis that both clamped ends and their tangents "
                                    "lie on, where the stationary model fixes the rotation about that axis by a gauge "
                                    "(README, Conventions); continue an end position along the axis, the length, the "
                                    "holonomy or a stiffness number instead")
        return par
    raise ContinuationError(arg, f"no valid problem near its value {value:g}{why}")
