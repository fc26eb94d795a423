"""The polish benchmark of issue 10: the whole ``oe.solve`` call against scipy's ``solve_bvp`` at equal closure gap.

For each case a menu of runs of both methods is timed in one process (median of ``repeats`` rounds, each round
calling every run of the case once in turn, so that a change of the machine's load strikes both methods alike;
cache off), the closure gap of every run is measured the same way — re-integrate the Euler–Lagrange ODE with cvodes from the
run's start point and constants (:mod:`ocp_elastica.certificate`) and take max(|γ(L) − γ(0)|/L, |T(L) − T(0)|) —
and for every gap level the fastest run of each method reaching it is reported. ``python -m pytest -m benchmark
-s tests/test_newton.py`` prints the table (scipy: the ``bench`` or ``test`` extra).
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import cache, newton
from .baseline_bvp import solve_bvp_baseline
from .curves import geometry_for
from .problem import Problem, load_problem
from .refinement import solve
from .solve import Solver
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
    s = np.linspace(0.0, problem.length, 3)
    gaps = geometry_for(problem).certificate_from_origin(problem, profile, constants, s).gaps
    return max(gaps.get("position", math.inf), gaps.get("tangent", math.inf))


SLOW = 2.0
"""s: a run slower than this is not repeated (its noise is a small part of it)."""


def _median(run, repeats: int) -> tuple[float, object]:
    """The median wall time of up to ``repeats`` calls of ``run`` (one if it takes longer than :data:`SLOW`), each
    with the in-memory solver cache cleared, and the last result."""
    return _interleaved([run], repeats)[0]


def _interleaved(calls: list[Callable[[], object]], repeats: int) -> list[tuple[float, object]]:
    """(median wall time, last result) of each of ``calls``, timed in ``repeats`` rounds that call each once in
    turn (so a change of the machine's load strikes every call alike; a call slower than :data:`SLOW` is not
    repeated), each with the in-memory solver cache cleared."""
    times: list[list[float]] = [[] for _ in calls]
    out: list[object] = [None] * len(calls)
    for _ in range(repeats):
        for i, call in enumerate(calls):
            if times[i] and times[i][-1] > SLOW:
                continue
            cache.clear_memory()
            t0 = time.perf_counter()
            out[i] = call()
            times[i].append(time.perf_counter() - t0)
    return [(statistics.median(t), o) for t, o in zip(times, out)]


def _our_call(problem: Problem, tol: float, intervals: int, degree: int) -> tuple[Callable, Callable]:
    """(the whole ``oe.solve`` call at ``tol`` from a first mesh of ``intervals`` × ``degree``, its :class:`Run`
    from (seconds, solution))."""
    p = problem.replace(solver__tol=tol, solver__intervals=intervals, solver__degree=degree)

    def finish(seconds: float, sol) -> Run:
        constants = _constants(sol)
        if constants is None:  # the certificate re-integrates from the reported start point and constants
            gaps = sol.certificate["gaps"]
            gap = max(gaps.get("position") or math.inf, gaps.get("tangent") or math.inf)
        else:  # measured as solve_bvp's run is: from γ(0) = 0 along T(0)
            gap = closure_gap(problem, constants)
        return Run("ocp-elastica", f"tol {tol:g}, {intervals}×{degree}, {sol.mesh['intervals']} intervals",
                   seconds, gap, sol.energy if sol.energy is not None else math.nan, sol.status == "solved")

    return (lambda: solve(p)), finish


def _constants(sol) -> dict | None:
    """The solution's Euler–Lagrange constants as :func:`closure_gap` takes them (2-D: a, c and the start angle;
    3-D: a, b, when the curve starts along e₁, as the stationary gauge puts it), None when unknown or not finite."""
    m, t0 = sol.multipliers, sol.tangent[0] if sol.tangent else None
    if t0 is None or not all(x is not None and math.isfinite(x) for x in t0):
        return None
    if sol.dimension == 2:
        return {"a": m["a"], "c": m["c"], "theta0": math.atan2(t0[1], t0[0])} if m.get("c") is not None else None
    if m.get("b") is None or np.linalg.norm(np.asarray(t0) - (1.0, 0.0, 0.0)) > 1e-14:
        return None
    return {"a": m["a"], "b": m["b"]}


def _bvp_call(problem: Problem, tol: float, mu: float | None) -> tuple[Callable, Callable]:
    """(scipy's ``solve_bvp`` at ``tol``, build included, its :class:`Run` from (seconds, result))."""
    def finish(seconds: float, r) -> Run:
        return Run("solve_bvp", f"tol {tol:g}, {len(r.s)} nodes", seconds, closure_gap(problem, r.constants),
                   r.energy, r.status == "solved")

    return (lambda: solve_bvp_baseline(problem, tol, mu=mu)), finish


def ours(problem: Problem, tol: float, intervals: int, degree: int, repeats: int) -> Run:
    """The whole ``oe.solve`` call (refinement, error estimate, certificate) at ``tol`` from a first mesh of
    ``intervals`` × ``degree``."""
    call, finish = _our_call(problem, tol, intervals, degree)
    return finish(*_median(call, repeats))


def bvp(problem: Problem, tol: float, repeats: int, mu: float | None) -> Run:
    """scipy's ``solve_bvp`` (:func:`~ocp_elastica.baseline_bvp.solve_bvp_baseline`) at ``tol``, build included."""
    call, finish = _bvp_call(problem, tol, mu)
    return finish(*_median(call, repeats))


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


def _said(run: Run, progress) -> Run:
    if progress is not None:
        progress(run)
    return run


PLANAR_STATIONARY = "planar 3-fold k=1, stationary"
"""The planar case posed as solve_bvp poses it: the Euler–Lagrange boundary-value problem (stationary mode, Newton),
from the minimize file's circle guess."""


def cases() -> dict[str, Problem]:
    """The benchmark's problems by case name: the 3-D "right" stationary polish, the planar 3-fold k = 1 curve in
    its file's minimize mode (Ipopt) and in stationary mode (:data:`PLANAR_STATIONARY`)."""
    planar = load_problem(PROBLEMS / "paper_planar_3fold_k1.toml")
    return {"3-D right": load_problem(PROBLEMS / "paper_3d_right_stationary.toml"), "planar 3-fold k=1": planar,
            PLANAR_STATIONARY: planar.replace(solver__mode="stationary")}


def run(repeats: int = 3, our_menu: dict | None = None, bvp_menu: dict | None = None,
        progress: Callable[[Run], None] | None = None) -> tuple[list[Run], str]:
    """Every run of the menus and the markdown table: the :func:`cases`, each at :data:`LEVELS` (our runs cold:
    the in-memory solvers and transcriptions cleared before each call)."""
    problems = cases()
    planar_bvp = [1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10]
    our_menu = our_menu or {
        "3-D right": [(1e-6, 24, 6), (1e-7, 24, 8), (1e-8, 48, 8), (1e-10, 64, 8), (1e-11, 48, 8), (1e-11, 56, 9)],
        "planar 3-fold k=1": [(1e-6, 20, 6), (1e-7, 32, 5), (1e-8, 32, 6), (1e-10, 64, 5)],
        PLANAR_STATIONARY: [(1e-5, 20, 6), (1e-5, 16, 8), (1e-5, 20, 7), (1e-7, 32, 5), (1e-8, 32, 6),
                            (1e-10, 24, 8), (1e-10, 64, 5)]}
    bvp_menu = bvp_menu or {"3-D right": [1e-6, 1e-7, 1e-8, 1e-9], "planar 3-fold k=1": planar_bvp,
                            PLANAR_STATIONARY: planar_bvp}
    runs: dict[str, list[Run]] = {}
    for case in our_menu:
        problem = problems[case]
        mu = _mu(problem) if geometry_for(problem).bvp_fixes_mu else None
        pairs = ([_our_call(problem, *setting) for setting in our_menu[case]]
                 + [_bvp_call(problem, tol, mu) for tol in bvp_menu[case]])
        timed = _interleaved([call for call, _ in pairs], repeats)
        runs[case] = [_said(finish(*result), progress) for (_, finish), result in zip(pairs, timed)]
    lines = HEADER + [row for case in our_menu for row in table(case, runs[case], LEVELS)]
    every = ["", "| case | method | setting | s | gap | energy | ok |", "| --- | --- | --- | --- | --- | --- | --- |"]
    every += [f"| {case} | {r.method} | {r.setting} | {r.seconds:.3f} | {r.gap:.1e} | {r.energy:.15g} | {r.ok} |"
              for case, rs in runs.items() for r in rs]
    return [r for rs in runs.values() for r in rs], "\n".join(lines + every)


WARM = ((PLANAR_STATIONARY, (1e-5, 20, 6), 1e-5), (PLANAR_STATIONARY, (1e-7, 32, 5), 1e-5),
        ("planar 3-fold k=1", (1e-7, 32, 5), 1e-5))
"""The first and the second call of a structure: case, our (tol, intervals, degree), solve_bvp's tol."""


def first_and_second(repeats: int = 5, settings=WARM) -> str:
    """Markdown: the whole ``oe.solve`` call as the first of its structure in the process (every in-memory solver
    and transcription cleared before it, as the polish table times it) and as the second (right after it: the
    structure's transcription, Newton set-up and Ipopt solver are remembered; a re-solve in a sweep, the
    continuation, a second mesh of the same structure), with solve_bvp (build included) in the same rounds,
    medians of ``repeats`` rounds; then the first call's phases (:func:`phases`, medians of the same calls)."""
    problems = cases()
    lines = ["| case | ours: setting | first call s | second call s | solve_bvp: tol | s | solve_bvp ÷ first | "
             "solve_bvp ÷ second |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    breakdown = ["", "| case | ours: setting | first call: " + " s | ".join(PHASES) + " s |",
                 "| --- | --- | " + " | ".join("---" for _ in PHASES) + " |"]
    for case, (tol, intervals, degree), bvp_tol in settings:
        problem = problems[case]
        ours_call, _ = _our_call(problem, tol, intervals, degree)
        bvp_call, _ = _bvp_call(problem, bvp_tol, None)
        times: list[list[float]] = [[], [], []]
        first_phases = []
        for _ in range(repeats):
            for i, (call, clear) in enumerate(((ours_call, True), (ours_call, False), (bvp_call, True))):
                if clear:
                    cache.clear_memory()
                t0 = time.perf_counter()
                out = call()
                times[i].append(time.perf_counter() - t0)
                if i == 0:
                    first_phases.append(phases(out))
        first, second, peer = (statistics.median(t) for t in times)
        lines.append(f"| {case} | tol {tol:g}, {intervals}×{degree} | {first:.4f} | {second:.4f} | {bvp_tol:g} | "
                     f"{peer:.4f} | {peer / first:.2f} | {peer / second:.2f} |")
        breakdown.append(f"| {case} | tol {tol:g}, {intervals}×{degree} | " + " | ".join(
            f"{statistics.median(p[k] for p in first_phases):.4f}" for k in PHASES) + " |")
    return "\n".join(lines + breakdown)


PHASES = ("build", "solve", "certify", "estimate", "rest")
"""The phases of a whole ``oe.solve`` call that :func:`phases` reports."""


def phases(sol) -> dict[str, float]:
    """The phases (s) of the whole ``oe.solve`` call that returned ``sol``, from its own timings: build (guess,
    model, transcription, Newton's set-up or Ipopt's creation) and solve (Newton or Ipopt) summed over the
    call's solves, certify (fields, reconstruction, certificate) of the returned solve, estimate (the error
    estimates), rest (everything else: assembly, refinement, the other solves' certify)."""
    timing = sol.solver
    out = {"build": timing["build_seconds"], "solve": timing["solve_seconds"],
           "certify": sol.certificate.get("certify_seconds") or 0.0, "estimate": timing.get("estimate_seconds", 0.0)}
    out["rest"] = timing["total_seconds"] - sum(out.values())
    return out


def _mu(problem: Problem) -> float | None:
    """μ = ⟨b, e₁⟩ of our finest 3-D run (γ(0) = 0, T(0) = e₁): solve_bvp fixes it instead of the holonomy."""
    sol = solve(problem.replace(solver__tol=1e-10, solver__intervals=48, solver__degree=8))
    return float(sol.multipliers["b"][0]) if sol.status == "solved" else None


STATIONARY = ("paper_3d_right_stationary", "paper_planar_3fold_k1_shooting")
"""The shipped stationary problems."""


def before_after(repeats: int = 5) -> str:
    """Markdown: each shipped stationary problem by ``oe.solve`` with Ipopt only (Newton switched off, the path
    before issue 10) and with Newton, alternated in one process: median time, iterations, closure, the energy
    difference."""
    lines = ["| problem | Ipopt only: s | iterations | closure | Newton: s | Newton steps | closure | "
             "energy difference (relative) | speed-up |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name in STATIONARY:
        problem = load_problem(PROBLEMS / f"{name}.toml")
        times: dict[bool, list[float]] = {False: [], True: []}
        sols = {}
        for _ in range(repeats):
            for enabled in (False, True):
                newton.ENABLED = enabled
                try:
                    seconds, sols[enabled] = _median(lambda: solve(problem), 1)
                finally:
                    newton.ENABLED = True
                times[enabled].append(seconds)
        old, new = sols[False], sols[True]
        t_old, t_new = statistics.median(times[False]), statistics.median(times[True])
        its = (lambda sol: "+".join(str(h["iterations"]) for h in sol.mesh["history"]))
        lines.append(f"| `{name}` | {t_old:.3f} | {its(old)} | {old.certificate['closure']:.1e} | {t_new:.3f} | "
                     f"{its(new)} | {new.certificate['closure']:.1e} | "
                     f"{abs(new.energy - old.energy) / abs(old.energy):.1e} | {t_old / t_new:.2f} |")
    return "\n".join(lines)


RESOLVES = (("pinned_pinned", "ends__end__position", lambda i: [0.5 + 0.01 * (i % 5 + 1), 0.0]),
            ("paper_planar_3fold_k1", "stiffness__amplitude", lambda i: 1.0 + 0.01 * (i % 5 + 1)),
            ("paper_3d_right_stationary", "curve__length", lambda i: 18.9069 * (1 + 0.0005 * (i % 5 + 1))))
"""Re-solve cases: problem, the changed field, its i-th value."""


def resolves(repeats: int = 5) -> str:
    """Markdown: a cold solve (``oe.solve`` whole call; ``Solver(problem).solve()``) against a warm re-solve
    ``Solver.solve(**changes)`` with a small change, medians in one process."""
    lines = ["| problem | change | cold `oe.solve` s | cold `Solver` build + solve s | re-solve s | method, "
             "iterations | oe.solve ÷ re-solve | Solver ÷ re-solve |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, field, value in RESOLVES:
        problem = load_problem(PROBLEMS / f"{name}.toml")
        whole, _ = _median(lambda: solve(problem), repeats)
        cold, _ = _median(lambda: Solver(problem).solve(), repeats)
        solver = Solver(problem)
        solver.solve()
        count = iter(range(10 * repeats))
        times, again = [], None
        for _ in range(repeats):
            t0 = time.perf_counter()
            again = solver.solve(**{field: value(next(count))})
            times.append(time.perf_counter() - t0)
        warm = statistics.median(times)
        chords = again.solver.get("newton_chord_steps", 0)
        its = f"{again.solver['iterations']}" + (f" ({chords} chord)" if chords else "")
        lines.append(f"| `{name}` | {field} | {whole:.3f} | {cold:.3f} | {warm:.3f} | {again.solver['method']}, "
                     f"{its} | {whole / warm:.1f} | {cold / warm:.1f} |")
    return "\n".join(lines)


def single_solve(repeats: int = 5) -> str:
    """Markdown: the whole ``oe.solve`` call with its error estimate (the refinement: the solve on the file's
    mesh, estimated there) against the single-solve path (``Solver(problem).solve()``: one build, one solve, the
    certificate, no estimate), medians in one process, with the single solve's phases (build, solve, the rest:
    fields, reconstruction, certificate, assembly)."""
    lines = ["| problem | whole call s | single solve s | whole ÷ single | single: build s | solve s | rest s |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for name in ("paper_3d_right_stationary", "paper_planar_3fold_k1"):
        problem = load_problem(PROBLEMS / f"{name}.toml")
        whole, _ = _median(lambda: solve(problem), repeats)
        phases = []

        def once():
            t0 = time.perf_counter()
            sol = Solver(problem).solve()
            phases.append((sol.solver["build_seconds"], sol.solver["solve_seconds"], time.perf_counter() - t0))

        one, _ = _median(once, repeats)
        build, run_, total = (statistics.median(p[i] for p in phases) for i in range(3))
        lines.append(f"| `{name}` | {whole:.3f} | {one:.3f} | {whole / one:.2f} | {build:.3f} | {run_:.3f} | "
                     f"{total - build - run_:.3f} |")
    return "\n".join(lines)


def machine_line() -> str:
    """The machine and its load average (the runs share the cores with whatever else runs)."""
    import os

    from .bench import machine

    return f"{machine()}; load average at the end {os.getloadavg()[0]:.1f}"


def conditioning_floor(problem: Problem, constants: dict, samples: int = 16, seed: int = 0) -> list[float]:
    """The closure gaps (:func:`closure_gap`) of ``samples`` copies of ``constants`` whose every component is
    multiplied by 1 + ε·z (ε = 2⁻⁵², z standard normal, deterministic from ``seed``): how far rounding the
    constants to double precision alone moves the gap. No method that reports its constants in double precision
    can be measured below this spread."""
    rng = np.random.default_rng(seed)
    eps = np.finfo(float).eps
    return [closure_gap(problem, {k: np.asarray(v, dtype=float) * (1.0 + eps * rng.standard_normal(np.shape(v)))
                                  for k, v in constants.items()}) for _ in range(samples)]


def floor_line(samples: int = 16) -> str:
    """One sentence for the README: the 3-D "right" curve's gap (tol 1e-10, 64 × 8) and its conditioning floor."""
    problem = load_problem(PROBLEMS / "paper_3d_right_stationary.toml").replace(
        solver__tol=1e-10, solver__intervals=64, solver__degree=8)
    sol = solve(problem)
    constants = {k: np.asarray(sol.multipliers[k], dtype=float) for k in ("a", "b")}
    gaps = conditioning_floor(problem, constants, samples)
    return (f"3-D right, tol 1e-10 on 64×8: closure gap {closure_gap(problem, constants):.1e} from γ(0) = 0, "
            f"T(0) = e₁; with its constants a, b perturbed by 1 ulp ({samples} samples): median "
            f"{statistics.median(gaps):.1e}, min {min(gaps):.1e}, max {max(gaps):.1e}")
