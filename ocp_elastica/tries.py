"""More than one answer: solves from several initial guesses (``[initial] tries``) and the distinct curves found.

Try 1 is the problem's own guess; then come the other shipped shapes that apply to the problem (open: ``arc``,
``line``; closed planar: ``circle``, ``figure_eight``; closed spatial: also ``torus_knot``), then low-mode
perturbations of the default guess (the geometry's ``perturbed``), each deterministic from
``[initial] seed`` and its number. Every try is refined and certified as a single solve is; the certified ones
are compared (:func:`same_curve`, modulo the symmetries that map a solution of the problem onto a solution of
the same problem) and each distinct curve gets its stability index (:func:`ocp_elastica.stability.report`).
The answer: in ``minimize`` mode the lowest-energy stable curve, in ``stationary`` mode the one from the
default guess; all distinct curves are listed in ``Solution.alternatives``, every try in ``Solution.tries``.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import interrupt, progress
from .curves import geometry_for, mode_for
from .curves.layouts import layout_for
from .interrupt import checkpoint
from .problem import Problem
from .solution import Solution
from .solve import Solver
from .status import Status
from .stiffness import make_profile

MODES = 3  # frequencies in a perturbation (two modes each: guesses.low_modes)
AMPLITUDE = 2.0  # radians: the perturbed mode's coefficient
NOISE = 0.2  # radians: the standard deviation of the other modes' coefficients
ENERGY_TOL = 1e-6  # relative energy difference below which two curves may be the same (also ≥ 100·tol)
SHAPE_TOL = 1e-3  # relative curvature difference (against max |κ|) below which two curves are the same
GRID = 512  # arc-length samples of the curvature comparison
PERIODS = 64  # the shortest period of ϱ looked for on a closed curve: L/64


@dataclass(frozen=True)
class Start:
    """One try: a ``label`` for the reports, the ``shape`` it replaces the guess with (None: the problem's own)
    and the low-mode ``coefficients`` that perturb the default guess (None: unperturbed)."""

    label: str
    shape: str | None = None
    coefficients: np.ndarray | None = None


def starts(problem: Problem, count: int, seed: int = 0) -> list[Start]:
    """The first ``count`` tries of ``problem``: its own guess, the other shapes that apply, then
    perturbations of its guess, the n-th drawn from ``numpy.random.default_rng([seed, n])``."""
    own, geometry = problem.initial["shape"], geometry_for(problem)
    shapes = list(geometry.closed_shapes) if problem.closed else ["arc", "line"]
    out = [Start(f"the guess ({own})")]
    out += [Start(f"shape {s}", shape=s) for s in shapes if s != own]
    n_modes = 2 * MODES
    n = 0
    while len(out) < count:
        # the n-th perturbation: ±AMPLITUDE in one mode (mode 1 up, mode 1 down, mode 2 up, …; in 3-D first
        # towards the normal U, then towards T × U) plus a little noise in every mode, drawn from [seed, n]
        k, n = n, n + 1
        rng = np.random.default_rng([seed, n])
        columns = geometry.perturbation_columns
        coefficients = rng.standard_normal((n_modes, columns)) * NOISE
        mode, column = (k // 2) % n_modes, (k // (2 * n_modes)) % columns
        coefficients[mode, column] += AMPLITUDE * (1 - 2 * (k % 2))
        out.append(Start(f"perturbation {n} (seed {seed})", coefficients=coefficients))
    return out[:count]


@dataclass
class Attempt:
    """A finished try: its start, the refined solution, the Solver that produced it and the solved check
    Solver on its halved mesh (None without one)."""

    start: Start
    solution: Solution
    solver: Solver | None
    check: Solver | None


def start_solver(problem: Problem, start: Start, mesh: np.ndarray | None = None) -> Solver:
    """A Solver of ``problem`` on ``mesh`` whose initial guess is that of ``start`` (its shape, or the problem's
    guess perturbed by its coefficients)."""
    if start.shape is not None:
        problem = problem.replace(initial__shape=start.shape)
    solver = Solver(problem, mesh)
    if start.coefficients is not None:
        solver.guess = solver.geometry.perturbed(solver.guess, start.coefficients, problem.closed)
    return solver


def attempt(problem: Problem, start: Start, warm: Any = None) -> Attempt:
    """Solve ``problem`` (refined, certified, without the stability analysis) from the guess of ``start``, or,
    with ``warm`` (what :class:`~ocp_elastica.solve.Solver` reads from a ``start`` Solver: ``warm_trajectory``,
    ``guess``, ``model``), from that solution. Only the problem's own guess is solved again on halved meshes
    when Ipopt does not converge on the first (:data:`ocp_elastica.refinement.RETRIES`): another try's guess that
    fails there is a poor start, not a coarse mesh, and the next try covers it (a deflated start from a
    solution, ``warm``, is retried like the own guess)."""
    from .refinement import RETRIES, solve

    pr = problem.replace(solver__stability=False)
    built: list[tuple[Solver, Solver | None]] = []

    def step(p: Problem, mesh: np.ndarray | None, previous: Solver | None) -> tuple[Solver, Solution]:
        if previous is None and warm is None:
            solver = start_solver(p, start, mesh)
        else:
            solver = Solver(p, mesh, start=previous if previous is not None else warm)
        built.append((solver, previous))
        return solver, solver.solve()

    own = start.shape is None and start.coefficients is None
    sol = solve(pr, step, RETRIES if own else 0)
    edges = np.asarray(sol.mesh["edges"]) / sol.length if sol.mesh else None
    final = next((s for s, _ in reversed(built) if edges is not None and len(s.mesh) == len(edges)
                  and np.allclose(s.mesh, edges, rtol=0, atol=1e-12)), None)
    check = next((s for s, prev in reversed(built) if final is not None and prev is final), None)
    return Attempt(start, sol, final, check)


def curvature_signature(sol: Solution, shift: float = 0.0) -> np.ndarray:
    """The curvature on a uniform grid of :data:`GRID` arc lengths (2-D: signed κ; 3-D: |T'|), as a
    function of σ = s/L: a description of the shape independent of rigid motions; with ``shift`` (a fraction of
    L, closed curves) that of the curve started at σ = ``shift``."""
    sigma = ((np.arange(GRID) + 0.5) / GRID + shift) % 1.0
    k = np.asarray(sol.evaluate(sigma * sol.length)["curvature"], dtype=float)
    return k if k.ndim == 1 else np.linalg.norm(k, axis=1)


def period_shifts(sol: Solution) -> list[float]:
    """The start-point shifts (fractions of L) that map ϱ onto itself on a closed curve: j/m, j = 0 … m − 1, for
    the largest m ≤ :data:`PERIODS` with ϱ(s + L/m) = ϱ(s) on the grid to 1e-9 of max ϱ (the paper's 3-fold
    files: m = 3); [0] for open curves and for ϱ of no such period. Found once per stiffness and length: every
    pair of tries compares against the same."""
    if not sol.closed:
        return [0.0]
    return list(_period_shifts(json.dumps(sol.problem["stiffness"], sort_keys=True), float(sol.length)))


@functools.lru_cache(maxsize=64)
def _period_shifts(stiffness: str, length: float) -> tuple[float, ...]:
    """:func:`period_shifts` of the stiffness table ``stiffness`` (JSON) on a closed curve of that length."""
    profile = make_profile(json.loads(stiffness), True)
    s = length * (np.arange(GRID) + 0.5) / GRID
    rho = profile.evaluate(s)[0]
    scale = np.max(np.abs(rho))
    for m in range(PERIODS, 1, -1):
        if np.max(np.abs(profile.evaluate((s + length / m) % length)[0] - rho)) <= 1e-9 * scale:
            return tuple(j / m for j in range(m))
    return (0.0,)


def _symmetric_stiffness(sol: Solution) -> tuple[bool, bool]:
    """(ϱ constant, ϱ(L − s) = ϱ(s)) on the solution's samples, to rounding."""
    rho = np.asarray(sol.stiffness, dtype=float)
    scale = np.max(np.abs(rho))
    return bool(np.ptp(rho) <= 1e-12 * scale), bool(np.max(np.abs(rho - rho[::-1])) <= 1e-9 * scale)


def same_curve(a: Solution, b: Solution, energy_tol: float = ENERGY_TOL, shape_tol: float = SHAPE_TOL) -> bool:
    """Whether the solutions ``a`` and ``b`` of one problem are the same curve: energies equal to
    ``energy_tol`` (relative) and curvature functions equal to ``shape_tol`` (relative to max |κ|) up to the
    symmetries that map a solution onto a solution of the same problem — rigid motions and reflections
    (the curvature is compared in 2-D up to its sign, in 3-D as |κ|), the reversal s → L − s where ϱ is
    symmetric, on a closed curve the shift of the start point by a period of ϱ (:func:`period_shifts`), and on
    a closed curve of constant ϱ any shift of the start point (then the magnitudes of the curvature's Fourier
    coefficients are compared, which no shift, reversal or sign changes)."""
    scale = max(abs(a.energy), abs(b.energy), 1e-300)
    if abs(a.energy - b.energy) > energy_tol * scale:
        return False
    ka, kb = curvature_signature(a), curvature_signature(b)
    unit = max(np.max(np.abs(ka)), np.max(np.abs(kb)), 1e-300)
    constant, symmetric = _symmetric_stiffness(a)
    if a.closed and constant:
        fa, fb = np.abs(np.fft.rfft(ka)) / GRID, np.abs(np.fft.rfft(kb)) / GRID
        return bool(np.max(np.abs(fa - fb)) <= shape_tol * unit)
    shifted = [kb] + [curvature_signature(b, shift) for shift in period_shifts(a)[1:]]  # a period of ϱ further on
    images = [m * k for k in shifted for m in ((1, -1) if layout_for(a.dimension).in_plane else (1,))]  # −κ: mirror
    if symmetric:
        images += [-k[::-1] for k in images]
    return any(np.max(np.abs(ka - k)) <= shape_tol * unit for k in images)


def entry(sol: Solution, stability: dict | None, found_by: list[str]) -> dict:
    """One distinct curve for ``Solution.alternatives``: energy, stability index and stable flag, constants,
    turning (number, end turning or holonomy), status, error estimate and the tries that reached it."""
    return {"energy": sol.energy, "index": None if stability is None else stability.get("index"),
            "stable": None if stability is None else stability.get("stable"),
            "eigenvalues": [] if stability is None else stability.get("eigenvalues", [])[:3],
            "constants": {k: v for k, v in sol.multipliers.items() if k != "Lambda"},
            "turning_number": sol.turning_number, "ends_turning": sol.ends_turning, "holonomy": sol.holonomy,
            "status": sol.status, "error_estimate": sol.error_estimate, "found_by": found_by, "answer": False}


def say(mon: progress.Monitor, text: str) -> None:
    """A line of progress that is never rate-limited: one per finished try."""
    if mon.stream is not None:
        try:
            print(f"ocp-elastica: [{time.perf_counter() - mon.started:5.1f} s] {text}", file=mon.stream,
                  flush=True)
        except OSError:
            pass


@dataclass
class Distinct:
    """A distinct certified curve: the first attempt that reached it, its stability, the tries that found it."""

    attempt: Attempt
    stability: dict | None
    found_by: list[str]


def collect(problem: Problem, attempts: list[Attempt], distinct: list[Distinct], mon: progress.Monitor) -> None:
    """Add the certified ones of ``attempts`` to ``distinct`` (a new curve gets its stability index; a curve
    already there gets the attempt's label)."""
    from .stability import report

    tol = max(ENERGY_TOL, 100 * problem.solver["tol"])
    for att in attempts:
        sol = att.solution
        if sol.status != Status.SOLVED.value or att.solver is None:
            continue
        known = next((d for d in distinct if same_curve(d.attempt.solution, sol, energy_tol=tol)), None)
        if known is not None:
            known.found_by.append(att.start.label)
            continue
        checkpoint("stability")
        distinct.append(Distinct(att, report(att.solver, att.check), [att.start.label]))
        say(mon, f"  a new curve: B = {sol.energy:.10g}, {_index_text(distinct[-1].stability)}")


def _index_text(stability: dict | None) -> str:
    if stability is None or stability.get("index") is None:
        return "index not computed"
    what = {True: "stable", False: f"index {stability['index']}", None: f"index {stability['index']}, undecided"}
    return what[stability["stable"]]


def choose(problem: Problem, distinct: list[Distinct]) -> Distinct | None:
    """The answer among the distinct curves: minimize → the lowest-energy stable one (else the lowest-energy one
    of index 0, else the lowest); stationary → the default guess's (else the first found)."""
    if not distinct:
        return None
    if not mode_for(problem).minimize:
        return distinct[0]
    by_energy = sorted(distinct, key=lambda d: d.attempt.solution.energy)
    for test in (lambda d: d.stability and d.stability.get("stable") is True,
                 lambda d: d.stability and d.stability.get("index") == 0):
        chosen = [d for d in by_energy if test(d)]
        if chosen:
            return chosen[0]
    return by_energy[0]


class TriesInterrupted(KeyboardInterrupt):
    """Ctrl-C during the tries after at least one of them gave a certified curve: ``solution`` is the answer
    among the tries that finished (its message and ``tries["interrupted"]`` say so)."""

    def __init__(self, solution: Solution):
        super().__init__("interrupted")
        self.solution = solution


def solve_tries(problem: Problem, count: int | None = None) -> Solution:
    """Solve ``problem`` from ``count`` guesses (default ``[initial] tries``) and return the answer (see the
    module) with ``alternatives`` (every distinct certified curve, by energy) and ``tries`` (every try: label,
    status, energy, which alternative). With ``solver.time_limit`` no try starts after the deadline. A Ctrl-C
    raises :class:`TriesInterrupted` with the answer among the finished tries (solved and compared) when one
    of them is certified, else ``KeyboardInterrupt``."""
    count = problem.initial.get("tries", 1) if count is None else count
    seed = problem.initial.get("seed", 0)
    t0 = time.perf_counter()
    attempts: list[Attempt] = []
    distinct: list[Distinct] = []
    plan = starts(problem, count, seed)
    try:
        with progress.monitor(problem.solver["time_limit"]) as mon:
            for i, start in enumerate(plan, 1):
                if attempts and mon.expired():
                    break
                if attempts:
                    checkpoint("tries")
                say(mon, f"try {i}/{len(plan)}: {start.label}")
                att = attempt(problem, start)
                energy = "" if att.solution.energy is None else f", B = {att.solution.energy:.10g}"
                say(mon, f"try {i}/{len(plan)} ({start.label}): {att.solution.status}{energy}")
                collect(problem, [att], distinct, mon)
                attempts.append(att)
    except KeyboardInterrupt:
        finished = _finished(attempts, distinct)
        if not finished:
            raise
        sol = assemble(problem, attempts, finished, time.perf_counter() - t0, len(plan))
        message = f"interrupted ({interrupt.cause()}) after {len(attempts)} of {len(plan)} tries; {sol.message}"
        raise TriesInterrupted(dataclasses.replace(sol, message=message,
                                                   tries={**sol.tries, "interrupted": True})) from None
    return assemble(problem, attempts, distinct, time.perf_counter() - t0, len(plan))


def _finished(attempts: list[Attempt], distinct: list[Distinct]) -> list[Distinct]:
    """The distinct curves of the finished ``attempts`` only (a Ctrl-C may land between a try's comparison and
    its record), each with the labels of finished tries."""
    labels = {a.start.label for a in attempts}
    return [dataclasses.replace(d, found_by=[x for x in d.found_by if x in labels])
            for d in distinct if d.attempt in attempts]


def assemble(problem: Problem, attempts: list[Attempt], distinct: list[Distinct], seconds: float,
             planned: int) -> Solution:
    """The answer's Solution with ``alternatives`` and ``tries`` filled in and its message saying what was found."""
    chosen = choose(problem, distinct)
    ordered = sorted(distinct, key=lambda d: d.attempt.solution.energy)
    alternatives = []
    for d in ordered:
        e = entry(d.attempt.solution, d.stability, d.found_by)
        e["answer"] = d is chosen
        alternatives.append(e)
    record = {"count": planned, "run": len(attempts), "seed": problem.initial.get("seed", 0), "interrupted": False,
              "certified": sum(a.solution.status == Status.SOLVED.value for a in attempts),
              "distinct": len(distinct), "seconds": seconds,
              "list": [{"label": a.start.label, "status": a.solution.status,
                        "energy": a.solution.energy if a.solution.status == Status.SOLVED.value else None,
                        "alternative": next((k for k, d in enumerate(ordered)
                                             if a.start.label in d.found_by), None)} for a in attempts]}
    if chosen is None:
        sol = attempts[0].solution
        message = (f"{sol.message}; none of the {len(attempts)} tries gave a certified curve")
        return dataclasses.replace(sol, message=message, alternatives=[], tries=record, problem=problem.to_dict())
    from .stability import saddle_warning

    sol = chosen.attempt.solution
    minimize = mode_for(problem).minimize
    why = ("the lowest-energy stable one" if minimize else
           "the one from the default guess" if chosen.attempt is attempts[0] else
           "the first found (the default guess gave none)")
    message = (f"{sol.message}; {found_text(alternatives)} — this is {why}"
               + saddle_warning(minimize, chosen.stability))
    return dataclasses.replace(sol, message=message, stability=chosen.stability, alternatives=alternatives,
                               tries=record, problem=problem.to_dict())  # the problem as given, not the try's


def found_text(alternatives: list[dict]) -> str:
    """"found 3 distinct curves: B = 32.17 (stable), 179.79 (index 2), ..." from ``Solution.alternatives``."""
    parts = []
    for e in alternatives:
        what = ("stable" if e["stable"] else "index not computed" if e["index"] is None else
                f"index {e['index']}" + ("" if e["stable"] is False else ", undecided"))
        parts.append(f"{e['energy']:.6g} ({what}{', the answer' if e['answer'] else ''})")
    n = len(alternatives)
    return f"found {n} distinct curve{'s' if n != 1 else ''}: B = " + ", ".join(parts)


def summary(sol: Solution) -> str | None:
    """The summary line of a solve with tries (None without)."""
    if not sol.tries:
        return None
    t = sol.tries
    return (f"{t['run']} of {t['count']} run, {t['certified']} certified; "
            + (found_text(sol.alternatives) if sol.alternatives else "no certified curve")
            + f"; {t['seconds']:.2f} s")
