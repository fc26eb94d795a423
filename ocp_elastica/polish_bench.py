"""The polish benchmark of issue 10: the whole ``oe.solve`` call against scipy's ``solve_bvp`` at equal closure gap.

For each case a menu of runs of both methods is timed in one process (median of ``repeats``, cache off), the
closure gap of every run is measured the same way — re-integrate the Euler–Lagrange ODE with cvodes from the
run's start point and constants (:mod:`ocp_elastica.certificate`) and take max(|γ(L) − γ(0)|/L, |T(L) − T(0)|) —
and for every gap level the fastest run of each method reaching it is reported. ``python -m pytest -m benchmark
-s tests/test_newton.py`` prints the table (scipy: the ``bench`` or ``test`` extra).
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import cache
from .baseline_bvp import solve_bvp_baseline
from .certificate import planar_certificate, spatial_certificate
from .problem import Problem, load_problem
from .refinement import solve
from .stiffness import make_profile

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
LEVELS = (1e-8, 1e-9, 1e-10, 1e-11, 1e-12)
"""The closure-gap levels of the 3-D table."""


@dataclass(frozen=True)
class Run:
    """One timed configuration: ``method`` ("ocp-elastica" or "solve_bvp"), its ``setting`` (text), the median
    wall time (s), the closure gap, the energy and whether the method reported success."""

    method: str
    setting: str
    seconds: float
    gap: float
    energy: float
    ok: bool


def closure_gap(problem: Problem, constants: dict) -> float:
    """max(|γ(L) − γ(0)|/L, |T(L) − T(0)|) of the curve re-integrated (cvodes) from γ(0) = 0, T(0) = e₁ (2-D: the
    start angle ``theta0``) with the Euler–Lagrange ``constants`` of a closed curve."""
    profile = make_profile(problem.stiffness, problem.closed)
    L = problem.length
    s = np.linspace(0.0, L, 3)
    if problem.dimension == 2:
        theta0 = float(constants.get("theta0", 0.0))
        cert = planar_certificate(problem, profile, np.asarray(constants["a"], dtype=float), float(constants["c"]),
                                  s, np.full(3, theta0), np.zeros((3, 2)))
    else:
        cert = spatial_certificate(problem, profile, np.asarray(constants["a"], dtype=float),
                                   np.asarray(constants["b"], dtype=float), s, np.zeros((3, 3)),
                                   np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    gaps = cert["gaps"]
    return max(gaps.get("position", math.inf), gaps.get("tangent", math.inf))


def _median(run, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        cache.clear_memory()
        t0 = time.perf_counter()
        out = run()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def ours(problem: Problem, tol: float, intervals: int, degree: int, repeats: int) -> Run:
    """The whole ``oe.solve`` call (refinement, error estimate, certificate) at ``tol`` from a first mesh of
    ``intervals`` × ``degree``."""
    p = problem.replace(solver__tol=tol, solver__intervals=intervals, solver__degree=degree)
    seconds, sol = _median(lambda: solve(p), repeats)
    gaps = sol.certificate["gaps"]  # the certificate re-integrates from the reported start point and constants
    gap = max(gaps.get("position") or math.inf, gaps.get("tangent") or math.inf)
    return Run("ocp-elastica", f"tol {tol:g}, {intervals}×{degree}, {sol.mesh['intervals']} intervals",
               seconds, gap, sol.energy if sol.energy is not None else math.nan, sol.status == "solved")


def bvp(problem: Problem, tol: float, repeats: int, mu: float | None) -> Run:
    """scipy's ``solve_bvp`` (:func:`~ocp_elastica.baseline_bvp.solve_bvp_baseline`) at ``tol``, build included."""
    seconds, r = _median(lambda: solve_bvp_baseline(problem, tol, mu=mu), repeats)
    return Run("solve_bvp", f"tol {tol:g}, {len(r.s)} nodes", seconds, closure_gap(problem, r.constants), r.energy,
               r.status == "solved")


def fastest(runs: list[Run], method: str, level: float) -> Run | None:
    """The fastest successful run of ``method`` whose closure gap is ≤ ``level``."""
    hits = [r for r in runs if r.method == method and r.ok and r.gap <= level]
    return min(hits, key=lambda r: r.seconds) if hits else None


def table(case: str, runs: list[Run], levels) -> list[str]:
    """Markdown rows: per level, the fastest run of each method and the ratio solve_bvp ÷ ours."""
    rows = []
    for level in levels:
        a, b = fastest(runs, "ocp-elastica", level), fastest(runs, "solve_bvp", level)
        ratio = f"{b.seconds / a.seconds:.2f}" if a and b else "—"
        cell = (lambda r: f"{r.setting} | {r.seconds:.3f} | {r.gap:.1e}" if r else "not reached | — | —")
        rows.append(f"| {case} | {level:g} | {cell(a)} | {cell(b)} | {ratio} |")
    return rows


HEADER = ["| case | gap ≤ | ours: setting | s | gap | solve_bvp: setting | s | gap | solve_bvp ÷ ours |",
          "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]


def run(repeats: int = 3, our_menu: dict | None = None, bvp_menu: dict | None = None) -> tuple[list[Run], str]:
    """Every run of the menus and the markdown table: the 3-D "right" stationary polish at :data:`LEVELS` and the
    planar 3-fold k = 1 curve at the gap our default solve reaches (equal accuracy)."""
    right = load_problem(PROBLEMS / "paper_3d_right_stationary.toml")
    planar = load_problem(PROBLEMS / "paper_planar_3fold_k1.toml")
    our_menu = our_menu or {
        "3-D right": [(1e-8, 40, 8), (1e-8, 80, 5), (1e-9, 40, 8), (1e-10, 40, 8), (1e-10, 48, 8), (1e-11, 48, 8),
                      (1e-11, 64, 8)],
        "planar 3-fold k=1": [(1e-8, 64, 5)]}
    bvp_menu = bvp_menu or {"3-D right": [1e-7, 1e-8, 1e-9, 1e-10, 1e-11],
                            "planar 3-fold k=1": [1e-6, 1e-7, 1e-8, 1e-9, 1e-10]}
    runs: dict[str, list[Run]] = {}
    for case, problem in (("3-D right", right), ("planar 3-fold k=1", planar)):
        mu = None
        found = [ours(problem, *setting, repeats) for setting in our_menu[case]]
        if problem.dimension == 3:
            ref = found[-1]
            mu = None if not ref.ok else _mu(problem, ref)
        found += [bvp(problem, tol, repeats, mu) for tol in bvp_menu[case]]
        runs[case] = found
    lines = HEADER + table("3-D right", runs["3-D right"], LEVELS)
    planar_runs = runs["planar 3-fold k=1"]
    level = min(r.gap for r in planar_runs if r.method == "ocp-elastica")
    lines += table("planar 3-fold k=1", planar_runs, [float(f"{level:.1e}") * 1.0000001])
    every = ["", "| case | method | setting | s | gap | energy | ok |", "| --- | --- | --- | --- | --- | --- | --- |"]
    every += [f"| {case} | {r.method} | {r.setting} | {r.seconds:.3f} | {r.gap:.1e} | {r.energy:.15g} | {r.ok} |"
              for case, rs in runs.items() for r in rs]
    return [r for rs in runs.values() for r in rs], "\n".join(lines + every)


def _mu(problem: Problem, ref: Run) -> float | None:
    """μ = ⟨b, e₁⟩ of our finest 3-D run (γ(0) = 0, T(0) = e₁): solve_bvp fixes it instead of the holonomy."""
    sol = solve(problem.replace(solver__tol=1e-10, solver__intervals=48, solver__degree=8))
    return float(sol.multipliers["b"][0]) if sol.status == "solved" else None
