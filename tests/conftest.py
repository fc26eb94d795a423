import math
import os
from pathlib import Path

import pytest

import ocp_elastica as oe

os.environ["OCP_ELASTICA_CACHE"] = "off"  # the suite never reads or writes the user's solver cache

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"


def problem(name: str, **changes) -> oe.Problem:
    p = oe.load_problem(PROBLEMS / f"{name}.toml")
    return p.replace(**changes) if changes else p


def shipped(dimension: int) -> list[str]:
    """Stems of the shipped problem files of the given dimension."""
    return sorted(p.stem for p in PROBLEMS.glob("*.toml") if oe.load_problem(p).dimension == dimension)


def solve_shipped(name: str) -> oe.Solution:
    """Solve a shipped problem at its own settings; it must certify."""
    sol = oe.solve(problem(name))
    assert sol.status == "solved", sol.message
    return sol


def constant_moment_exact(n: int, k: int, amplitude: float = 1.0, offset: float = 1.5) -> tuple[float, float]:
    """(c, B) of the constant-moment curve on n periods of ϱ = A sin(s + ξ) + c₀ with turning number k
    (NOTES.md): ∫ϱ⁻¹ ds = n·2π/√(c₀² − A²), c = 2πk/∫ϱ⁻¹, B = 2π²k²/∫ϱ⁻¹."""
    inv = n * 2 * math.pi / math.sqrt(offset ** 2 - amplitude ** 2)
    return 2 * math.pi * k / inv, 2 * math.pi ** 2 * k ** 2 / inv


@pytest.fixture
def tmp_problem(tmp_path):
    def write(text: str, name: str = "p.toml") -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path
    return write


@pytest.fixture
def fresh_memory(monkeypatch):
    """No disk cache, and the in-memory solvers and transcriptions forgotten before and after the test."""
    from ocp_elastica import cache

    monkeypatch.setenv(cache.ENV_DIRECTORY, "off")
    cache.clear_memory()
    yield
    cache.clear_memory()


@pytest.fixture
def overflowing_solves(monkeypatch):
    """``Solver.solve`` as after an Ipopt run that diverged to overflow: status not_converged and the position
    samples of the second half non-finite, held as None (as the assembly writes them). Which runs overflow
    depends on the machine's floating-point path (the 3-D saddle on radau 8 × 3 did on one, stayed finite on
    another), so the tests of that case make it happen."""
    import dataclasses

    real = oe.Solver.solve

    def solve(self, *args, **changes):
        sol = real(self, *args, **changes)
        half = len(sol.position) // 2
        position = [p if i < half else [None] * len(p) for i, p in enumerate(sol.position)]
        return dataclasses.replace(sol, status="not_converged", position=position)

    monkeypatch.setattr(oe.Solver, "solve", solve)


def bump_strip(y: float) -> oe.Problem:
    """A clamped–clamped strip (tangents e₁, end gap 0.6·L, end raised by y) with an off-centre stiffness
    bump: the bump breaks the mirror symmetry, so the branch folds (saddle-node) where it meets an unstable one
    (at y = 0.612429: tests/test_continuation.py, tests/test_fold_location.py)."""
    return problem("clamped_gaussian_bump").replace(
        stiffness={"profile": "gaussian", "offset": 1.0, "bumps": [{"amplitude": 1.0, "center": 0.3, "width": 0.1}]},
        ends__end={"position": [0.6, y], "tangent": [1.0, 0.0]}, initial__shape="arc", solver__accuracy="draft")


def bump_strip_file(path: Path) -> Path:
    """:func:`bump_strip` at y = 0.5 as a problem file at ``path``, for the command line."""
    path.write_text((PROBLEMS / "clamped_gaussian_bump.toml").read_text()
                    .replace("bumps = [{ amplitude = 4.0, center = 0.5, width = 0.08 }]",
                             "bumps = [{ amplitude = 1.0, center = 0.3, width = 0.1 }]")
                    .replace("end = { position = [0.6, 0.0]", "end = { position = [0.6, 0.5]")
                    + '\n[solver]\naccuracy = "draft"\n')
    return path
