"""Pseudo-arclength continuation of a family of solutions in one parameter of the problem.

Data flow: problem + parameter name → :func:`continue_branch` (the parameter checked by
:mod:`ocp_elastica.parameter`, the start solved to ``solver.tol`` in ``stationary`` mode) → on the start's mesh,
predictor along the branch tangent and a Newton corrector on the bordered system {g(w, λ) = 0,
θ⟨w − w_pred, ẇ⟩ + (λ − λ_pred)λ̇ = 0} (:class:`~ocp_elastica.corrector._Bordered`, one per Solver, with CasADi's
sparse LU) → each accepted point re-solved by Ipopt at its λ (warm: the usual
:class:`~ocp_elastica.solution.Solution` and certificate) and its stability index
(:func:`ocp_elastica.stability.report` with its mesh check at the start, the events and the last point;
:func:`_mesh_stability` on the start's mesh between them, its eigenvalues warm-started from point to point by
:mod:`ocp_elastica.tracking`) → folds (sign change of λ̇) and index changes
located on the step → a :class:`Branch`. The command ``ocp-elastica continue`` writes it (:func:`command`).

Conventions: w are the NLP's scaled variables, λ the parameter in the problem file's units; the arclength
metric is ds² = dλ² + θ‖dw‖² with θ = 1/len(w) (the mean square of the scaled variables), so a step of size
h moves the parameter by at most h. Only ``stationary`` solutions are continued: a ``minimize`` problem is
solved as usual first and its minimiser polished as a stationary point, the start of the branch of stationary
points of its energy (the KKT points), whose stability index says which are minima.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .branch import Branch, BranchPoint, Event, write_branch
from .branch import CONSTANTS, branch_csv, chosen_points, constants  # noqa: F401  (re-exported)
from .corrector import _Bordered
from .corrector import NEWTON_ITERATIONS, SINGULAR  # noqa: F401  (re-exported)
from .curves import mode_for
from .curves.modes import STATIONARY
from . import interrupt
from .interrupt import checkpoint, interruptible
from .outputs import folder
from .parameter import ContinuationError, Parameter, parameter
from .parameter import ROOTS  # noqa: F401  (re-exported)
from .plain import plain
from .problem import Problem, ProblemError, require_problem
from .solution import Solution
from .tracking import Tracker

MAX_STEPS = 100_000
"""Largest ``steps`` accepted."""
DEFAULT_STEPS = 20
MAX_POINTS = 1000
"""Default cap of a branch's points."""
NEWTON_TOL = 1e-10  # largest residual of the scaled rows g accepted by the corrector
GROW, SHRINK = 1.5, 0.5  # step factors after a quick corrector / after a rejected step
QUICK = 3  # corrector iterations that count as quick (the step grows)
MIN_COSINE = 0.9  # consecutive tangents closer than this angle (≈ 26°), else the step shrinks
MAX_OFFSET = 0.25  # the corrector may move at most this fraction of the step away from the predictor
BIFURCATION_ITERATIONS = 8  # secant iterations that locate an index change (each a certified point and its index)
NATURAL = 0.2  # a step where |dλ/ds| is at least this is corrected at fixed λ (Newton), else on the bordered system


# ----------------------------------------------------------------------------------------- continuation
@dataclass
class _State:
    """An accepted point in the NLP's variables: w, λ, the unit tangent, the point's record, its eigenvalues and
    the change of the tangent per arclength over the step that reached it."""

    w: np.ndarray
    lam: float
    tangent: tuple[np.ndarray, float]
    point: BranchPoint
    eigenvalues: list = field(default_factory=list)
    bend: tuple[np.ndarray, float] | None = None  # d(tangent)/ds over the step that reached it (the predictor's)


def continue_branch(problem: Problem, parameter_name: str, to: float, steps: int | None = None,
                    max_step: float | None = None, *, stability: bool = True, max_points: int = MAX_POINTS,
                    progress: Callable[[str], None] | None = None,
                    on_point: Callable[[Branch], None] | None = None) -> Branch:
    """Follow the branch of stationary solutions of ``problem`` through its current value of the field
    ``parameter_name`` (dotted, ``[i]`` for a vector component: ``ends.end.position[0]``,
    ``stiffness.amplitude``, ``curve.length``, ``curve.holonomy``) until the field reaches ``to``, by pseudo-arclength
    continuation: around folds in the parameter, with an adaptive step (the first moves the parameter by
    ``|to − start|/steps``, default 20 steps; every step's arclength, in the metric ds² = dλ² + θ‖dw‖² of the
    module's docstring, is at most ``max_step``, default the first step's); a step whose corrector fails, lands far from the predictor or turns the tangent sharply is
    halved (never a silent jump to another branch). Every accepted point is re-solved by Ipopt on the start's
    mesh and certified; with ``stability`` its index and smallest eigenvalues are computed on that mesh (and
    with the mesh check on the halved mesh at the start, at each event and at the last point), and folds (sign
    change of dλ/ds) and index changes are located by the secant method on the step and reported as events. The branch stops at the target, after ``max_points`` points, when the step falls below 10⁻⁴ of the
largest, or when it closes on itself (a loop that does not reach the target). ``progress(line)`` receives one line per accepted point; ``on_point(branch)`` is called after
    each. Raises :class:`ContinuationError` for bad input and ``KeyboardInterrupt`` on Ctrl-C (the branch so
    far is in the exception's ``branch`` attribute)."""
    require_problem(problem, "continue_branch")
    par, target = check(problem, parameter_name, to, steps, max_step, max_points)
    for name, hook, takes in (("progress", progress, "a line (str)"), ("on_point", on_point, "the branch")):
        if hook is not None and not callable(hook):  # it failed after the first point was solved, not callable
            raise TypeError(f"continue_branch: {name} must be a function of {takes} or None, got "
                            f"{type(hook).__name__} {hook!r:.60}")
    span = abs(target - par.start)
    runner = _Runner(par, target, span / (steps or DEFAULT_STEPS), max_step, max_points, stability,
                     progress or (lambda line: None), on_point or (lambda branch: None))
    return runner.run()


def check(problem: Problem, parameter_name: str, to: float, steps: int | None = None,
          max_step: float | None = None, max_points: int = MAX_POINTS) -> tuple[Parameter, float]:
    """The checked parameter and target of a continuation (nothing is solved); raises
    :class:`ContinuationError` naming the argument; numpy numbers are read as Python ones."""
    to, steps, max_step, max_points = (plain(x) for x in (to, steps, max_step, max_points))
    if not isinstance(parameter_name, str):
        raise ContinuationError("--parameter", f"expected a dotted field name (a string), got {parameter_name!r}")
    par = parameter(problem, parameter_name)
    target = _check_target(par, to)
    if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int) or not 1 <= steps <= MAX_STEPS):
        raise ContinuationError("--steps", f"expected a whole number of steps from 1 to {MAX_STEPS}, got {steps!r}")
    if max_step is not None and (isinstance(max_step, bool) or not (isinstance(max_step, (int, float))
                                                                   and math.isfinite(max_step) and max_step > 0)):
        raise ContinuationError("--max-step", f"expected a positive finite step, got {max_step!r}")
    if isinstance(max_points, bool) or not isinstance(max_points, int) or not 2 <= max_points <= MAX_STEPS:
        raise ContinuationError("--max-points", f"expected a whole number from 2 to {MAX_STEPS}, got {max_points!r}")
    return par, target


def _check_target(par: Parameter, to: float) -> float:
    if isinstance(to, bool):
        raise ContinuationError("--to", f"expected a number, got {to!r}")
    try:
        to = float(to)
    except (TypeError, ValueError):
        raise ContinuationError("--to", f"expected a number, got {to!r}") from None
    if not math.isfinite(to):
        raise ContinuationError("--to", f"expected a finite number, got {to!r}")
    if abs(to - par.start) <= 1e-12 * max(1.0, abs(par.start)):
        raise ContinuationError("--to", f"equal to the start value {par.start:g} of {par.name}: nothing to continue")
    try:
        par.problem_at(to)
    except ProblemError as exc:
        raise ContinuationError("--to", f"{par.name} = {to:g} is not a valid problem ({exc.field}: {exc.message})") from None
    return to


class ContinuationInterrupted(KeyboardInterrupt):
    """Ctrl-C during a continuation; ``branch`` holds the points accepted so far."""

    def __init__(self, branch: Branch):
        super().__init__("interrupted")
        self.branch = branch


class _Runner:
    """One continuation run (the state of :func:`continue_branch`)."""

    def __init__(self, par: Parameter, target: float, first: float, max_step: float | None, max_points: int,
                 stability: bool, progress: Callable[[str], None], on_point: Callable[[Branch], None]):
        self.par, self.target, self.first, self.max_step = par, target, first, max_step
        self.max_points = max_points
        self.h = self.h_max = self.h_min = 0.0  # set from the start's tangent
        self.stability, self.say, self.on_point = stability, progress, on_point
        self.direction = 1.0 if target > par.start else -1.0
        self.branch = Branch(par.name, par.start, target, problem=par.problem.to_dict())
        self.solver = self.fine = self.bordered = self.fine_bordered = None
        self.symmetries = True  # whether the points between the mesh checks seek zero modes (as the start has)
        self.tracker = Tracker()  # the smallest eigenpairs, warm-started from point to point between mesh checks

    # -- set-up
    def run(self) -> Branch:
        t0 = time.perf_counter()
        try:
            with interruptible():
                self._run()
        except KeyboardInterrupt:
            self.branch.interrupted, self.branch.reason = True, f"interrupted ({interrupt.cause()})"
            self.branch.seconds = time.perf_counter() - t0
            raise ContinuationInterrupted(self.branch) from None
        self.branch.seconds = time.perf_counter() - t0
        return self.branch

    def _run(self) -> None:
        start = _start_state(self)
        if start is None:
            return
        self._check_last(self._follow(start))

    def _follow(self, start: _State) -> _State:
        """Step from ``start`` until the branch stops (its reason set); the last accepted state."""
        state = start
        while True:
            checkpoint("continuation")
            if len(self.branch.points) >= self.max_points:
                self.branch.reason = (f"stopped after {self.max_points} points at {self.par.name} = {state.lam:.6g} "
                                      "without reaching the target (raise --max-points, or --max-step for longer steps)")
                return state
            done = self._advance(state)
            if done is None:
                return state
            state, finished = done
            if finished:
                self.branch.reached = True
                self.branch.reason = f"reached {self.par.name} = {self.target:g}"
                return state
            if self._closed(start, state):
                self.branch.reason = (f"the branch is a closed loop: it came back to the start without reaching "
                                      f"{self.par.name} = {self.target:g} (the target is not on this branch)")
                return state

    def _closed(self, start: _State, state: _State) -> bool:
        """Whether the last step came back to the start: within half a step of it, after a fold."""
        if not any(e.kind == "fold" for e in self.branch.events):
            return False
        dw = state.w - start.w
        distance = math.sqrt(self.bordered.theta * float(dw @ dw) + (state.lam - start.lam) ** 2)
        return distance <= 0.5 * state.point.step

    def _newton_tol(self) -> float:
        from .status import ipopt_tolerance

        # Newton converges quadratically: a tight residual costs one iteration and keeps located folds sharp
        return min(0.1 * ipopt_tolerance(self.solver.problem.solver["tol"]), NEWTON_TOL)

    # -- one step
    def _advance(self, state: _State) -> tuple[_State, bool] | None:
        """Take one accepted step from ``state`` (shrinking it as needed); None when the step falls below its
        minimum (the branch stops, with the reason)."""
        uncertified = None  # the certificate's message when the last shrink was a point that did not certify
        while True:
            if self.h < self.h_min:
                self.branch.reason = (f"stopped at {self.par.name} = {state.lam:.12g}: the step fell below "
                                      f"{self.h_min:.3g} ({self._why_shrunk(uncertified)})")
                return None
            h = self.h
            tw, tl = state.tangent
            bw, bl = state.bend if state.bend is not None else (0.0, 0.0)
            lam_pred = state.lam + h * tl + 0.5 * h * h * bl
            crossed = (max((lam_pred - self.target) * self.direction, (state.lam + h * tl - self.target) *
                           self.direction) >= 0 and tl * self.direction > 0)
            if crossed:  # the last step lands on the target
                h = (self.target - state.lam) / tl
                lam_pred = self.target
            # the predictor: second order along the branch, its bend from the last step's change of tangent
            w_pred = state.w + h * tw + 0.5 * h * h * bw
            found = self._natural(state, w_pred, lam_pred, h) or self._corrected(state, w_pred, lam_pred, h,
                                                                                 exact=crossed)
            if found is None:
                self.h, uncertified = self.h * SHRINK, None
                continue
            w, lam, its, tangent = found
            finished = crossed and abs(lam - self.target) <= 1e-12 * max(1.0, abs(self.target))
            sol, eig = self._certify(w, lam, check=finished)  # the last point with its mesh check
            if sol.status != "solved" or self.solver._warm is None:
                self.h, uncertified = self.h * SHRINK, sol.message
                continue
            w = self.solver._warm.copy()
            kind = "end" if finished else "point"
            point = BranchPoint(lam, sol, kind, tangent[1], state.point.s + h, h, its)
            new = _State(w, lam, tangent, point, eig, ((tangent[0] - tw) / h, (tangent[1] - tl) / h))
            self._events(state, new)
            self._accept(point)
            if its <= QUICK:
                self.h = min(self.h * GROW, self.h_max)
            return new, finished

    def _why_shrunk(self, uncertified: str | None) -> str:
        """Why the step fell below its minimum: corrector failures or sharp turns, or (``uncertified``, the last
        rejected point's certificate message) points that converge but do not certify on the start's mesh."""
        if uncertified is None:
            return "corrector failures or sharp turns of the branch"
        return (f"the points beyond do not certify on the start's mesh of {int(self.solver.layout.N)} intervals, on "
                f"which the whole branch is solved; the last: {uncertified.rstrip('.')}")

    def _natural(self, state: _State, w_pred: np.ndarray, lam_pred: float,
                 h: float) -> tuple[np.ndarray, float, int, tuple] | None:
        """The point of a step where the branch is steep in λ (|λ̇| ≥ ``NATURAL``), corrected at λ = λ_pred by the
        Solver's own Newton iteration on g(w, p(λ_pred)) = 0 (the square stationary system its re-solve runs;
        cheaper than the bordered corrector, which stays for folds, symmetric branches and whatever this
        rejects; the new tangent by the same condensed solve, :meth:`_Bordered.regular_tangent`): (w, λ_pred, iterations, tangent), or None when Newton does not converge, lands more than
        ``MAX_OFFSET`` of the step away from the predictor, or the new tangent turns sharply or reverses λ̇."""
        from . import newton

        if self.solver.newton is None or self.bordered.null is not None or abs(state.tangent[1]) < NATURAL:
            return None
        got = newton.run(self.solver.newton, w_pred, self.bordered.values(lam_pred), self.tol)
        if got is None or not got.converged:
            return None
        w = got.w
        if math.sqrt(self.bordered.theta * float((w - w_pred) @ (w - w_pred))) > MAX_OFFSET * abs(h):
            return None
        try:
            tangent = self.bordered.regular_tangent(self.solver.newton, w, lam_pred, state.tangent)
        except (RuntimeError, np.linalg.LinAlgError):  # ∂g/∂w singular here: the bordered corrector decides
            return None
        if not np.all(np.isfinite(tangent[0])):
            return None
        cosine = self.bordered.theta * float(tangent[0] @ state.tangent[0]) + tangent[1] * state.tangent[1]
        if cosine < MIN_COSINE or tangent[1] * state.tangent[1] <= 0:
            return None
        return w, lam_pred, got.iterations, tangent

    def _corrected(self, state: _State, w_pred: np.ndarray, lam_pred: float, h: float,
                   exact: bool) -> tuple[np.ndarray, float, int, tuple] | None:
        """The corrected point of a step: (w, λ, iterations, tangent) or None when it must shrink. ``exact``:
        the corrector keeps λ = λ_pred (the last step lands on the target)."""
        tangent = (np.zeros_like(state.w), 1.0) if exact else state.tangent
        got = self.bordered.correct(w_pred, lam_pred, tangent, self.tol)
        if got is None:
            return None
        w, lam, its = got
        offset = math.sqrt(self.bordered.theta * float((w - w_pred) @ (w - w_pred)) + (lam - lam_pred) ** 2)
        if offset > MAX_OFFSET * abs(h):
            return None
        new_tangent = self.bordered.tangent(w, lam, state.tangent)
        cosine = self.bordered.theta * float(new_tangent[0] @ state.tangent[0]) + new_tangent[1] * state.tangent[1]
        if cosine < MIN_COSINE:
            return None
        return w, lam, its, new_tangent

    def _certify(self, w: np.ndarray, lam: float, check: bool = False) -> tuple[Solution, list]:
        """The Ipopt re-solve at λ warm from w (the point's Solution and certificate) and its stability: with
        ``check`` the full report with the mesh check on the halved mesh (the start, each event, the last point),
        else the index and smallest eigenvalues on the solution's mesh only (:func:`_mesh_stability`)."""
        from . import stability

        problem = self.par.unchecked_at(lam)
        self.solver._reparametrise(problem)
        self.solver._warm = w
        sol = self.solver.solve()
        self.branch.solves += 1
        if not np.all(self.solver.rho_points > 0):
            sol = dataclasses.replace(sol, status="not_certified", message=f"the stiffness is not positive at "
                                      f"{self.par.name} = {lam:g}")
        eig: list = []
        if self.stability and sol.status == "solved":
            if check:
                # the mesh check's solve starts from this point (interpolated), not from its own previous one,
                # which may lie on the other branch after a fold
                self.fine._reparametrise(problem)
                self.fine._warm = self.fine._interpolated_w(self.solver.warm_trajectory)
                self.fine.solve()
                st = stability.report(self.solver, self.fine)
            else:
                st = _mesh_stability(self.solver, self.symmetries, self.tracker)
            sol = dataclasses.replace(sol, stability=st)
            eig = list((st or {}).get("eigenvalues") or [])
        return sol, eig

    def _check_last(self, state: _State) -> None:
        """Re-solve the branch's last point with the full stability report (mesh check included) when it has
        none (a branch that stopped before its target; the target's point is checked when accepted)."""
        last = self.branch.points[-1]
        if not self.stability or last is not state.point or last.status != "solved" or \
                (last.solution.stability or {}).get("mesh_check") is not None:
            return
        sol, eig = self._certify(state.w, state.lam, check=True)
        if sol.status == "solved":
            state.point.solution, state.eigenvalues = sol, eig

    def _accept(self, point: BranchPoint) -> None:
        self.branch.points.append(point)
        k = len(self.branch.points) - 1
        index = "—" if point.index is None else str(point.index)
        energy = "—" if point.energy is None else f"{point.energy:.10g}"
        self.say(f"point {k}: {self.par.name} = {point.parameter:.8g}, energy {energy}, index {index}, "
                 f"step {point.step:.3g}, {point.status}" + ("" if point.kind in ("point", "end") else f" ({point.kind})"))
        self.on_point(self.branch)

    # -- events
    def _events(self, old: _State, new: _State) -> None:
        """Locate a fold (sign change of dλ/ds) or an index change between two accepted points; the located
        point is recorded before ``new``."""
        fold = old.tangent[1] * new.tangent[1] < 0
        i0, i1 = old.point.index, new.point.index
        changed = i0 is not None and i1 is not None and i0 != i1
        if not (fold or changed):
            return
        k = len(self.branch.points) - 1
        value = error = None  # a fold's value (a bifurcation's: its point's λ) and the error estimate
        if fold:
            located, value, error = self._fold(old, new)
            kind = "fold"
        else:
            n = min(i0, i1)
            f0, f1 = _eigen(old.eigenvalues, n), _eigen(new.eigenvalues, n)
            located = None if f0 is None or f1 is None else _locate(self, old, new.point.step, f0, f1, n)
            error = None if located is None else self._crossing_error(located, n, (f1 - f0) / (new.lam - old.lam))
            kind = "bifurcation"
        point = None
        if located is not None:
            point = dataclasses.replace(located.point, kind=kind)
            self._accept(point)
        if point is None:
            value = error = None
        lam = value if value is not None else (point.parameter if point is not None else 0.5 * (old.lam + new.lam))
        event = Event(kind, lam, (k, k + 1 + (point is not None)), i0, i1, point, error)
        self.branch.events.append(event)
        self.say(f"{kind} at {self.par.name} ≈ {event.located(8)}")

    def _fold(self, old: _State, new: _State) -> tuple[_State | None, float | None, float | None]:
        """The fold between ``old`` and ``new`` (:func:`ocp_elastica.folds.locate`): its point, certified with its
        mesh check, the fold value and the estimate of its error: the location's own bound plus the fold's shift
        on the halved mesh (:func:`ocp_elastica.folds.mesh_error`; None when its correctors fail or the branch
        has a free symmetry)."""
        from . import folds

        found = folds.locate(self.bordered, old, new, self.tol)
        if found is None:
            return None, None, None
        sol, eig = self._certify(found.w, found.lam, check=True)  # the located point with its mesh check
        point = BranchPoint(found.lam, sol, "point", found.tangent[1], old.point.s + found.s, found.s,
                            found.iterations)
        mesh = None if self.bordered.null is not None else folds.mesh_error(self.solver, *self._halved(), found,
                                                                             self.tol)
        return (_State(found.w, found.lam, found.tangent, point, eig), found.parameter,
                None if mesh is None else found.algebraic + mesh)

    def _crossing_error(self, located: _State, n: int, rate: float) -> float | None:
        """The error estimate of a bifurcation's parameter value at ``located`` (its mesh check just solved on the
        halved mesh), from the crossing eigenvalue μ (the (n+1)-th smallest) and its rate dμ/dλ over the step:
        |μ|/|rate| (the secant's own error, to first order) plus |μ_h/2 − μ|/|rate| (the crossing's shift on the
        halved mesh, its eigenvalues computed again there without the mesh check's filter of values near 0).
        None without the eigenvalues."""
        from . import stability

        mu = _eigen(located.eigenvalues, n)
        kkt = None if mu is None or rate == 0 or not self.stability else self.fine.kkt()
        if kkt is None:
            return None
        try:
            fine = _eigen(stability.analyse(kkt, want=n + 2, verify=False, symmetries=self.symmetries)["eigenvalues"],
                          n)
        except (ValueError, IndexError, np.linalg.LinAlgError):
            return None
        return None if fine is None else (abs(mu) + abs(fine - mu)) / abs(rate)

    def _fine_solver(self):
        """The Solver on the halved start mesh (the mesh check's and the folds' error estimate's), built once."""
        if self.fine is None:
            from .mesh import halved
            from .solve import Solver

            self.fine = Solver(self.solver.problem, halved(self.solver.mesh), start=self.solver)
        return self.fine

    def _halved(self):
        """The halved mesh's Solver and its bordered corrector, built once per branch."""
        if self.fine_bordered is None:
            self.fine_bordered = _Bordered(self._fine_solver(), self.par)
            self.fine_bordered.fit_line(self.par.start, self.target)
        return self.fine, self.fine_bordered


def _start_state(runner: "_Runner") -> _State | None:
    from .refinement import solve
    from .solve import Solver

    original = runner.par.problem
    stationary = original.replace(solver__mode=STATIONARY.name, solver__stability=False)
    problem = stationary
    built: list = []

    def step(pr, mesh, start):
        s = Solver(pr, mesh, start=start)
        built.append(s)
        return s, s.solve()

    least = None  # a minimize file's own solve
    with tempfile.TemporaryDirectory() as folder:
        if mode_for(original).minimize:
            # the branch starts at the file's answer: its minimiser, polished as a stationary point
            least = solve(original.replace(solver__stability=False))
            if least.status == "solved":
                path = least.save_guess(Path(folder) / "start.json")
                problem = problem.replace(initial={"shape": "file", "path": str(path)})
        sol = solve(problem, step)
    problem = stationary  # the file's own guess again (a minimize file's start was its minimiser)
    runner.par = dataclasses.replace(runner.par, problem=problem)
    edges = np.asarray(sol.collocation["edges"])
    solver = next((s for s in reversed(built) if len(s.mesh) == len(edges) and np.allclose(s.mesh, edges)), None)
    if sol.status != "solved" or solver is None:
        # where the file's minimize solve failed, that is the cause (the stationary solve from the file's guess
        # that follows advises minimize mode, the file's own)
        why = sol.message if least is None or least.status == "solved" else f"its minimize solve: {least.message}"
        runner.branch.reason = f"the start ({runner.par.name} = {runner.par.start:g}) is not certified: {why}"
        runner.branch.points.append(BranchPoint(runner.par.start, sol, "start", 0.0, 0.0, 0.0))
        return None
    runner.solver = solver
    runner.branch.solves += solver._solves
    runner.bordered = _Bordered(solver, runner.par)
    runner.bordered.fit_line(runner.par.start, runner.target)
    if runner.stability:
        runner._fine_solver()
    w = solver._warm.copy()
    tol = runner._newton_tol()
    runner.tol = tol
    sol, eig = runner._certify(w, runner.par.start, check=True)
    # the zero modes are those of the problem's symmetries (its structure, the same along the branch): where the
    # start has none, the points between the mesh checks do not seek them (the index is the same either way)
    runner.symmetries = bool((sol.stability or {}).get("zero_modes"))
    tangent = runner.bordered.tangent(w, runner.par.start, (np.zeros_like(w), runner.direction))
    # the first step moves the parameter by |to − start|/steps; by default no step is longer
    runner.h = runner.first / max(abs(tangent[1]), 1e-3)
    runner.h_max = runner.max_step if runner.max_step is not None else runner.h
    runner.h = min(runner.h, runner.h_max)
    runner.h_min = 1e-4 * runner.h_max
    point = BranchPoint(runner.par.start, sol, "start", tangent[1], 0.0, 0.0)
    runner._accept(point)
    return _State(runner.solver._warm.copy(), runner.par.start, tangent, point, eig)


def _locate(runner: "_Runner", old: _State, h: float, f0: float, f1: float, eigen: int) -> _State | None:
    """The point of the step from ``old`` (arclength ``h``) where the (eigen+1)-th smallest eigenvalue f of the
    second variation changes sign (each iteration certified with its stability): regula falsi with the Illinois
    modification on the arclength, each iterate a corrector from ``old``. The located point is certified.
    (Folds: :mod:`ocp_elastica.folds`.)"""
    a, b, fa, fb, side, found = 0.0, h, f0, f1, 0, None
    for _ in range(BIFURCATION_ITERATIONS):
        s = (a * fb - b * fa) / (fb - fa) if fb != fa else 0.5 * (a + b)
        if not min(a, b) < s < max(a, b):
            s = 0.5 * (a + b)
        # between two accepted points the branch is known: the corrector's only check is convergence
        got = runner.bordered.correct(old.w + s * old.tangent[0], old.lam + s * old.tangent[1], old.tangent,
                                    runner.tol)
        if got is None:
            break
        w, lam, its = got
        # at a bifurcation the kernel of [∂g/∂w, ∂g/∂λ] is two-dimensional (two branches cross): the branch
        # passes through along the step's tangent
        tangent = old.tangent
        value = _eigen(runner._certify(w, lam)[1], eigen)
        found = (w, lam, its, tangent, s)
        if value is None:
            break
        if value * fa > 0:
            a, fa = s, value
            fb, side = (fb / 2 if side == -1 else fb), -1
        else:
            b, fb = s, value
            fa, side = (fa / 2 if side == 1 else fa), 1
        if abs(value) <= 1e-10 * max(abs(f0), abs(f1)):
            break
    if found is None:
        return None
    w, lam, its, tangent, s = found
    sol, eig = runner._certify(w, lam, check=True)  # the located point with its mesh check
    return _State(w, lam, tangent, BranchPoint(lam, sol, "point", tangent[1], old.point.s + s, s, its), eig)


def _mesh_stability(solver, symmetries: bool = True, tracker: Tracker | None = None) -> dict | None:
    """``Solution.stability`` of a point between a branch's mesh-checked ones: the index (inertia count), the
    smallest eigenvalues and the zero modes on the solution's mesh only (:func:`ocp_elastica.stability.analyse`
    without its verifying count; without ``symmetries`` no zero modes are sought: a branch whose start has
    none, and with a ``tracker`` the eigenvalues are warm-started from the last point's,
    :mod:`ocp_elastica.tracking`), ``mesh_check`` null; ``degenerate`` counts the computed eigenvalues within ZERO_TOL of 0, and
    ``stable`` follows from the index (null when such an eigenvalue is left)."""
    from . import stability
    from .symmetries import ZERO_TOL

    t0 = time.perf_counter()
    kkt = solver.kkt()
    if kkt is None:
        return None
    try:
        out = (tracker.analyse(kkt) if tracker is not None and not symmetries else
               stability.analyse(kkt, verify=False, symmetries=symmetries))
    except (ValueError, IndexError, np.linalg.LinAlgError) as exc:
        return {"index": None, "stable": None, "eigenvalues": [], "zero_modes": [], "mesh_check": None,
                "message": f"not computed: {exc}", "seconds": time.perf_counter() - t0}
    unit = kkt.stiffness / kkt.length
    near = sum(abs(v) <= ZERO_TOL * unit for v in out["eigenvalues"])
    stable = False if out["index"] > 0 else (True if near == 0 else None)
    return {**out, "degenerate": near, "stable": stable, "mesh_check": None,
            "normalisation": stability.NORMALISATION,
            "seconds": time.perf_counter() - t0}


def _eigen(eigenvalues: list, n: int) -> float | None:
    """The (n+1)-th smallest eigenvalue, the one that crosses zero when the index goes from n to n+1."""
    return float(eigenvalues[n]) if len(eigenvalues) > n and eigenvalues[n] is not None else None


# ----------------------------------------------------------------------------------------- command line
HELP = """\
Follow the family of solutions of PROBLEM through one of its numbers, --parameter NAME (the dotted field
name of the problem file, [i] for a vector component: ends.end.position[0], stiffness.amplitude,
curve.length, curve.holonomy), from its value in the file to --to VALUE, by pseudo-arclength continuation: around folds,
with an adaptive step, every point certified and (unless --no-stability) its stability index computed.
Folds (the parameter turns back) and changes of the index (bifurcations) are located and reported.
The solutions followed are the stationary points of the energy (solver.mode = "stationary"; a minimize file
is continued in stationary mode, and the index says which points are minima).

Writes DIR/<stem>_branch.json and DIR/<stem>_branch.csv (one row per point: parameter, energy, index,
status, kind, ..., the constants), DIR/<stem>_point<k>.json (the start, the folds and bifurcations, the last
point), DIR/<stem>_branch.png (parameter against energy, coloured by stability) and DIR/<stem>_strip.png.

exit codes: 0 the target was reached and every point is certified, 1 the branch stopped early or a point is
            not certified (the branch so far is written; the summary says why), 2 invalid input (nothing
            written), 130 interrupted (the branch so far is written)
"""


def add_parser(sub: Any) -> None:
    """Register ``ocp-elastica continue`` on the subparsers ``sub``."""
    p = sub.add_parser("continue", help="follow a family of solutions through a parameter (continuation)",
                       description=HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("problem", metavar="PROBLEM", help="problem definition file (TOML)")
    p.add_argument("--parameter", required=True, metavar="NAME", help="dotted field name, e.g. stiffness.amplitude")
    p.add_argument("--to", required=True, metavar="VALUE", help="final value of the parameter (arithmetic like 2*pi)")
    p.add_argument("--steps", metavar="N", help=f"the first step moves the parameter by |to − start|/N "
                   f"(default {DEFAULT_STEPS}); by default no step is longer")
    p.add_argument("--max-step", metavar="H", help="longest arclength step (ds² = dλ² + θ‖dw‖²)")
    p.add_argument("--max-points", metavar="N", help=f"stop after N points (default {MAX_POINTS})")
    p.add_argument("-o", "--output-dir", type=folder, required=True, metavar="DIR", help="directory of the branch's files")
    p.add_argument("--no-stability", action="store_true", help="skip the stability index (faster; no bifurcations)")
    p.add_argument("--no-plot", action="store_true", help="do not write the PNG files")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines, only the summary")


def _number(argument: str, text: str, integer: bool = False) -> float | int:
    from . import expr

    if integer:
        try:
            return int(text.strip())
        except ValueError:
            raise ContinuationError(argument, f"expected a whole number, got {text!r}") from None
    try:
        return expr.evaluate(text)
    except ValueError as exc:
        raise ContinuationError(argument, f"expected a number or arithmetic like 2*pi ({exc})") from None


def command(args: argparse.Namespace) -> int:
    """Run ``ocp-elastica continue`` from parsed options; returns the exit code."""
    from .outputs import OutputError, prepare_directory, remove_created, say_line as say
    from .problem import load_problem

    path, out = Path(args.problem), Path(args.output_dir)
    try:
        with interruptible():
            problem = load_problem(path)
            to = _number("--to", args.to)
            steps = None if args.steps is None else _number("--steps", args.steps, integer=True)
            max_step = None if args.max_step is None else _number("--max-step", args.max_step)
            max_points = MAX_POINTS if args.max_points is None else _number("--max-points", args.max_points, True)
            check(problem, args.parameter, to, steps, max_step, max_points)
    except (ProblemError, ContinuationError) as exc:
        say(f"ocp-elastica continue: invalid input: {exc}")
        return 2
    except KeyboardInterrupt:
        say("ocp-elastica continue: interrupted; no output written")
        return 130
    try:
        created = prepare_directory(out)
    except OutputError as exc:
        say(f"ocp-elastica continue: invalid input (-o): {exc}; nothing written")
        return 2
    written: list[Path] = []
    try:
        return _run_and_write(problem, args, (to, steps, max_step, max_points), out, path.stem, written, say)
    finally:
        if not written:
            remove_created(created)


def _run_and_write(problem: Problem, args: argparse.Namespace, numbers: tuple, out: Path, stem: str,
                   written: list[Path], say: Callable[[str], None]) -> int:
    """Continue (``numbers`` = to, steps, max_step, max_points), write the branch, print the summary."""
    from .outputs import failure_exit, os_reason

    to, steps, max_step, max_points = numbers
    code, branch = 0, None
    try:
        branch = continue_branch(problem, args.parameter, to, steps, max_step, stability=not args.no_stability,
                                 max_points=max_points,
                                 progress=(lambda line: None) if args.quiet else
                                 (lambda line: say(f"ocp-elastica continue: {line}")))
        code = 0 if branch.ok else 1
    except ContinuationInterrupted as exc:
        branch, code = exc.branch, 130
    except (KeyboardInterrupt, Exception) as exc:  # never a traceback
        return failure_exit("continue", exc)
    try:
        with interruptible():
            written += write_branch(branch, out, stem, plot=not args.no_plot)
    except KeyboardInterrupt:
        say("ocp-elastica continue: interrupted while writing; no output written")
        return 130
    except OSError as exc:
        say(f"ocp-elastica continue: could not write the outputs in {out} ({os_reason(exc)}); nothing written")
        return 1
    bad = sum(p.status != "solved" for p in branch.points)
    events = ", ".join(f"{e.kind} at {e.located(6)}" for e in branch.events) or "no folds or bifurcations"
    head = {0: "REACHED", 1: "FAILED", 130: "INTERRUPTED"}[code]
    rate = len(branch.points) / branch.seconds if branch.seconds > 0 else 0.0
    count = f"{len(branch.points)} point{'s' if len(branch.points) != 1 else ''}"
    line = (f"ocp-elastica continue: {head}: {count} ({bad} not certified), {branch.reason.rstrip('.')}; "
            f"{events}; {branch.seconds:.1f} s ({rate:.2f} points/s); wrote {len(written)} files in {out}")
    try:  # the summary on stdout, as solve, explore and sweep print theirs
        print(line, flush=True)
    except BrokenPipeError:  # stdout closed early: not an error of the run (the files are written)
        pass
    return code
