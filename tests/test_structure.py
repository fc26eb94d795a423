"""The package's module structure: data flows one way (no module imports, at import time, one that imports it back),
and the names that moved out of ``stability.py`` and ``continuation.py`` into modules of their own stay
importable from their old homes (the public API and what the tests patch there) as the very same objects."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "ocp_elastica"

MOVED = {  # old module → {new module: names}
    "stability": {"second_variation": ("Sparse", "KKT", "energy_gradient", "solver_kkt", "kkt_point"),
                  "symmetries": ("CONSTRAINT_TOL", "ZERO_TOL", "LIKELY_ZERO", "_unlikely_zero"),
                  "eigen": ("_krylov",)},
    "continuation": {"parameter": ("ROOTS", "ContinuationError", "Parameter", "parameter"),
                     "corrector": ("NEWTON_ITERATIONS", "SINGULAR", "_Bordered"),
                     "branch": ("CONSTANTS", "BranchPoint", "Event", "Branch", "constants", "branch_csv",
                                "chosen_points", "write_branch")},
}


@pytest.mark.parametrize("old", sorted(MOVED))
def test_moved_names_are_the_same_objects_in_their_old_module(old):
    # _unlikely_zero and _krylov: test_stability patches them where the sparse analysis looks them up
    module = importlib.import_module(f"ocp_elastica.{old}")
    for new, names in MOVED[old].items():
        home = importlib.import_module(f"ocp_elastica.{new}")
        for name in names:
            assert getattr(module, name) is getattr(home, name), f"ocp_elastica.{old}.{name}"


def test_package_exports_follow_the_move():
    import ocp_elastica as oe
    from ocp_elastica import branch, parameter

    assert oe.Branch is branch.Branch and oe.ContinuationError is parameter.ContinuationError


def _import_graph() -> dict[str, set[str]]:
    """Module → the package modules it imports at import time (module-level ``from . import``, ``from .x import``;
    not those under ``if`` (TYPE_CHECKING) nor inside functions, which run after every module is loaded)."""
    modules = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    graph = {}
    for name, path in modules.items():
        package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        package = [p for p in package if p]
        deps = set()
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.ImportFrom) and node.level > 0:
                base = package[:len(package) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
                deps |= {m for m in [target] + [f"{target}.{a.name}".lstrip(".") for a in node.names] if m in modules}
        graph[name] = deps - {name}
    return graph


def test_module_level_imports_form_no_cycle():
    graph = _import_graph()
    assert {"stability", "second_variation", "banded", "eigen", "symmetries", "reduced_hessian", "continuation",
            "parameter", "corrector", "branch"} <= set(graph)
    assert "banded" in graph["stability"] and "second_variation" in graph["banded"]  # the graph sees the imports
    state: dict[str, int] = {}
    cycles = []

    def visit(u: str, path: list[str]) -> None:
        state[u] = 1
        for v in sorted(graph[u]):
            if state.get(v) == 1:
                cycles.append(" → ".join(path[path.index(v):] + [u, v]))  # v is on the stack: path + [u]
            elif v not in state:
                visit(v, path + [u])
        state[u] = 2

    for u in sorted(graph):
        if u not in state:
            visit(u, [])
    assert not cycles, cycles
