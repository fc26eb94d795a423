"""A re-solve's Python work around its CasADi evaluations (branch resolve13, issue 10), each cut checked against
what it replaces: the same numbers, to the bit, from the path it shortcuts."""

from __future__ import annotations

import json

import numpy as np

from conftest import problem
from ocp_elastica import assembly
from ocp_elastica.solution import Samples
from ocp_elastica.solve import Solver


def test_the_assembly_hands_the_solution_read_only_samples_it_keeps_as_they_are(monkeypatch):
    handed = {}
    original = assembly.Solution

    def record(**fields):
        handed.update(fields)
        return original(**fields)

    monkeypatch.setattr(assembly, "Solution", record)
    solver = Solver(problem("pinned_pinned"))
    solver.solve()
    sol = solver.solve(ends__end__position=[0.52, 0.0])
    names = ("s", "position", "tangent", "curvature", "stiffness")
    for name in names:  # already the Solution's read-only lists, rows too: kept as the very objects handed in
        assert type(handed[name]) is Samples and getattr(sol, name) is handed[name]
    assert all(type(row) is Samples for row in handed["position"]) and len(handed["position"][0]) == 2
    nodes = handed["collocation"]["nodes"]
    assert type(nodes) is Samples and all(type(row) is Samples for row in nodes)
    assert sol.collocation["nodes"] is nodes
    # the same numbers as the arrays they come from, and the same JSON as plain lists give
    assert np.array_equal(np.asarray(sol.position), np.asarray(handed["position"], dtype=float))
    plain = json.loads(sol.to_json())
    assert plain["position"] == [list(row) for row in sol.position]
    assert plain["collocation"]["nodes"] == np.asarray(solver.trajectory.X).tolist()
    # a non-finite number is still written as null (a plain list: the Solution's freeze wraps it)
    assert assembly._clean([[1.0, float("nan")]]) == [[1.0, None]]
