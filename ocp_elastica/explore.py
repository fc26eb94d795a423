"""Several stationary curves of one problem by deflation, and the ``explore`` command.

Deflation (P. E. Farrell, Á. Birkisson, S. W. Funke, *Deflation techniques for finding distinct solutions of
nonlinear partial differential equations*, SIAM J. Sci. Comput. 37 (2015)): once a root w* of the stationary
system g(w) = 0 is known, the roots of M(w)·g(w) = 0 with M(w) = 1/‖w − w*‖ᵖ + σ are the other roots of g
(M > 0 everywhere, and M·g does not vanish as w → w*), so a solve from the same guess must go elsewhere. Here
M is a product over every curve found so far; the norm is the root mean square over the mesh-point states and
the constants (cheap gradient). :class:`Deflated` builds the deflated NLP once — the known solutions' values
and an on/off mask are NLP parameters — with M as one extra unknown μ and the row μ − M(w) = 0, so the Jacobian
stays sparse (a column for μ and one row over the deflated entries) instead of gaining the dense rank-one term
g∇Mᵀ. Every root it finds is then solved again on the undeflated problem, refined and certified like any solve
(:func:`ocp_elastica.tries.attempt` with this start), and only then counts; distinct curves are those that
:func:`ocp_elastica.tries.same_curve` does not identify, each with its stability index.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import progress
from .curves.modes import STATIONARY
from .interrupt import checkpoint
from .outputs import folder
from .problem import Problem, require_problem

# CasADi and the solver are imported where they are used, so that `ocp-elastica --help` does not load them

POWER = 2  # p of the deflation operator
SHIFT = 1.0  # σ of the deflation operator
MAX_COUNT = 64  # --count cap
MAX_STEP = 1.0  # largest change of a scaled variable in one deflated Newton step
ATTEMPTS_PER_CURVE = 3  # deflated solves allowed per curve asked for (mirror images and failures use some)


class Deflated:
    """Deflated Newton on the square stationary system of ``solver``'s problem and mesh, for up to ``slots``
    known roots.

    F(w) = M(w)·g(w) with M(w) = Π_k (1 + m_k (‖w − w_k‖⁻ᵖ + σ − 1)) over the slots (mask m_k ∈ {0, 1}); M and
    ∇M are one CasADi Function built once, with the known roots and the mask as inputs. Its Newton step solves
    (M J + g ∇Mᵀ) δ = −M g, which by Sherman–Morrison is the undeflated Newton step δ_N = −J⁻¹g scaled by
    1 / (1 − ∇Mᵀδ_N / M) (Farrell–Birkisson–Funke 2015, eq. 3.3): one sparse solve with the stationary
    transcription's own Jacobian per iteration, capped at :data:`MAX_STEP` in every scaled variable. (A
    monotone line search on ‖F‖ stalls where ∇Mᵀδ_N ≈ M; the capped full steps do not.)"""

    def __init__(self, solver: Any, slots: int):
        import casadi as ca

        from .status import ipopt_tolerance
        from .transcription import transcribe

        self.solver, self.slots = solver, slots
        lay = solver.layout
        _, _, _, derivatives = transcribe(solver.model, solver.scheme, solver.mesh, minimize=False)
        self.jacobian = derivatives["jac_g"]
        self.n_eq = solver.nlpsol.size1_out("g") - solver.model.n_branch  # the branch rows (≥ 0) are left out
        self.square = self.n_eq == lay.n_w()
        self.index = _deflated_entries(lay)
        x = ca.SX.sym("x", len(self.index))
        known = ca.SX.sym("known", len(self.index), slots)
        mask = ca.SX.sym("mask", slots)
        M = 1
        for k in range(slots):
            d2 = ca.sumsqr(x - known[:, k]) / len(self.index)
            M = M * (1 + mask[k] * (d2 ** (-POWER / 2) + SHIFT - 1))
        self.M = ca.Function("deflation", [x, known, mask], [M, ca.gradient(M, x)])
        self.tol = 1e3 * ipopt_tolerance(solver.problem.solver["tol"])  # the polish that follows tightens it
        self.max_iter = solver.problem.solver["max_iter"]
        self.known = np.full((len(self.index), slots), 1e6)
        self.mask = np.zeros(slots)
        self.count = 0

    def deflate(self, w: np.ndarray) -> None:
        """Add the root ``w`` (the solver's variable vector) to the known roots."""
        if self.count < self.slots:
            self.known[:, self.count] = w[self.index]
            self.mask[self.count] = 1.0
            self.count += 1

    def _residual(self, w: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, Any, float, np.ndarray]:
        g, J = self.jacobian(w, p)
        M, dM = self.M(w[self.index], self.known, self.mask)
        return np.asarray(g).ravel()[:self.n_eq], J[:self.n_eq, :], float(M), np.asarray(dM).ravel()

    def solve(self, w0: np.ndarray) -> np.ndarray | None:
        """A root of the deflated system from ``w0`` (the solver's variables): ‖g‖∞ ≤ the Ipopt tolerance of the
        problem's ``solver.tol`` (× 1000), within ``solver.max_iter`` capped Newton steps; None when it fails."""
        import casadi as ca

        if not self.square:
            return None
        s = self.solver
        p = np.concatenate([s.rho_points, s.model.boundary_params])
        w = np.array(w0, dtype=float)
        g, J, M, dM = self._residual(w, p)
        for _ in range(self.max_iter):
            checkpoint("ipopt")
            if np.max(np.abs(g)) <= self.tol:
                return w
            try:
                step = -np.asarray(ca.solve(J, ca.DM(g), "csparse")).ravel()
            except RuntimeError:  # a singular Jacobian (e.g. at a straight line): this start cannot go on
                return None
            if not np.all(np.isfinite(step)):
                return None
            grad = np.zeros_like(w)
            grad[self.index] = dM
            denominator = 1 - float(grad @ step) / M
            if abs(denominator) < 1e-12:
                return None
            step /= denominator
            step *= min(1.0, MAX_STEP / np.max(np.abs(step)))
            w = w + step
            g, J, M, dM = self._residual(w, p)
            if not np.all(np.isfinite(g)):
                return None
        return None


def _deflated_entries(lay) -> np.ndarray:
    """Indices in w of the mesh-point states (the first node of every interval and the end state) and of the
    first copy of the constants: the entries of the deflation norm."""
    nodes = np.arange(lay.N) * (lay.d + 1)
    states = (lay.nx * nodes[:, None] + np.arange(lay.nx)[None, :]).ravel()
    end = lay.nx * lay.n_nodes + np.arange(lay.nx)
    constants = lay.nx * (lay.n_nodes + 1) + lay.nu * lay.n_points + np.arange(lay.ng)
    return np.concatenate([states, end, constants])


@dataclass
class _WarmStart:
    """What :class:`~ocp_elastica.solve.Solver` reads from its ``start``: a trajectory to interpolate, the guess
    and the model (its rotation gauge)."""

    warm_trajectory: Any  # a Trajectory
    guess: Any
    model: Any


@dataclass
class Exploration:
    """The result of :func:`explore`: the distinct certified curves (``curves``, by energy, each with its
    stability index), every deflated solve (``log``), the count asked for and whether it was interrupted."""

    problem: Problem
    count: int
    curves: list = field(default_factory=list)
    log: list[dict] = field(default_factory=list)
    seconds: float = 0.0
    interrupted: bool = False

    @property
    def solutions(self) -> list:
        """The distinct curves' solutions, lowest energy first, with their stability in ``stability``."""
        import dataclasses

        return [dataclasses.replace(d.attempt.solution, stability=d.stability)
                for d in sorted(self.curves, key=lambda d: d.attempt.solution.energy)]

    def index(self, stem: str) -> dict:
        """The ``<stem>_explore.json`` index: one entry per curve (file, energy, index, stable, constants, …)."""
        from .tries import entry

        ordered = sorted(self.curves, key=lambda d: d.attempt.solution.energy)
        rows = []
        for k, d in enumerate(ordered, 1):
            row = entry(d.attempt.solution, d.stability, d.found_by)
            row.pop("answer")
            rows.append({"file": f"{stem}_{k}.json", **row})
        return {"name": self.problem.name, "count": self.count, "found": len(rows), "mode": STATIONARY.name,
                "deflation": {"power": POWER, "shift": SHIFT, "norm": "root mean square over the mesh-point "
                              "states and the constants (scaled)"},
                "interrupted": self.interrupted, "seconds": self.seconds, "curves": rows, "solves": self.log}


def explore(problem: Problem, count: int, *, attempts: int | None = None) -> Exploration:
    """Find up to ``count`` distinct certified stationary curves of ``problem`` (solved in ``stationary`` mode
    whatever its file says) by deflation from its guess, then from the other starts of
    :func:`ocp_elastica.tries.starts` when a deflated solve fails; at most ``attempts`` deflated solves
    (default :data:`ATTEMPTS_PER_CURVE` per curve asked for, plus 2). Progress goes to the active monitor; a
    Ctrl-C ends the search and returns what was found with ``interrupted`` set."""
    require_problem(problem, "explore")
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_COUNT:
        raise ValueError(f"explore: count: expected an integer from 1 to {MAX_COUNT}, got {count!r}")
    pr = problem.replace(solver__mode=STATIONARY.name, solver__stability=False)
    attempts = ATTEMPTS_PER_CURVE * count + 2 if attempts is None else attempts
    result = Exploration(pr, count)
    t0 = time.perf_counter()
    with progress.monitor(pr.solver["time_limit"]) as mon:
        try:
            _search(pr, count, attempts, result, mon)
        except KeyboardInterrupt:
            result.interrupted = True
    result.seconds = time.perf_counter() - t0
    return result


def _search(pr: Problem, count: int, attempts: int, result: Exploration, mon: progress.Monitor) -> None:
    from .trajectory import Trajectory
    from .tries import Start, attempt, collect, say, start_solver, starts

    plan = starts(pr, attempts, pr.initial.get("seed", 0))
    deflated: Deflated | None = None
    used = 0
    for start in plan:
        base = start_solver(pr, start)
        if deflated is None:
            deflated = Deflated(base, attempts)
        if not deflated.square:  # no square system to deflate: the tries' starts, undeflated
            used += 1
            collect(pr, [attempt(pr, start)], result.curves, mon)
            result.log.append({"start": start.label, "known": 0, "status": "undeflated"})
            if used >= attempts or len(result.curves) >= count or mon.expired():
                return
            continue
        states, controls, G = base.geometry.initial_point(base)
        w0 = base.layout.join_w(states[:, :-1], states[:, -1], controls, G)
        while used < attempts and len(result.curves) < count and not mon.expired():
            if deflated.count:
                checkpoint("deflation")  # a test hook: Ctrl-C once a curve is known
            used += 1
            say(mon, f"deflated solve {used} from {start.label} ({deflated.count} known roots)")
            w = deflated.solve(w0)
            if w is None:
                result.log.append({"start": start.label, "known": deflated.count, "status": "not_converged"})
                say(mon, f"  deflated solve {used}: the deflated Newton iteration did not converge; next start")
                break
            deflated.deflate(w)
            warm = _WarmStart(Trajectory.from_nlp(base.grid, base.layout, w), base.guess, base.model)
            att = attempt(pr, Start(f"deflation from {start.label}"), warm)
            before = len(result.curves)
            collect(pr, [att], result.curves, mon)
            status = "new" if len(result.curves) > before else (
                "known" if att.solution.status == "solved" else att.solution.status)
            result.log.append({"start": start.label, "known": deflated.count - 1, "status": status,
                               "energy": att.solution.energy})
            say(mon, f"  deflated solve {used}: B = {att.solution.energy:.10g}, {status}; "
                      f"{len(result.curves)} of {count} distinct curves")
        if used >= attempts or len(result.curves) >= count or mon.expired():
            return


HELP = """\
Find up to COUNT distinct stationary curves of a problem (solved in stationary mode whatever the file says) by
deflation: after each curve found, the stationary system is deflated by that solution and solved again from the
same guess, then from the other starts of [initial] tries (the shipped shapes, low-mode perturbations) when that
fails; every root is re-solved on the undeflated system, refined and certified before it counts, and gets its
stability index. Writes DIR/<stem>_<k>.json (the usual solution JSON, k = 1 … by energy), DIR/<stem>_explore.json
(the index: every curve's file, energy, index, constants; every deflated solve) and DIR/<stem>_explore.png (a
contact sheet of the curves, titled with B and the index).

exit codes: 0 at least one certified curve, 1 none, 2 invalid input (nothing written), 130 interrupted (the
curves found so far are written)
"""


def add_parser(sub: Any) -> None:
    """Register ``ocp-elastica explore`` on the subparsers ``sub``."""
    p = sub.add_parser("explore", help="find several distinct stationary curves of a problem (deflation)",
                       description=HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("problem", metavar="PROBLEM", help="problem definition file (TOML)")
    p.add_argument("--count", type=int, default=3, metavar="N",
                   help=f"distinct curves wanted (1 … {MAX_COUNT}; default 3)")
    p.add_argument("-o", "--output-dir", type=folder, required=True, metavar="DIR", help="directory for the curves' files")
    p.add_argument("--no-plot", action="store_true", help="do not write the contact sheet PNG")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")


def command(args: argparse.Namespace) -> int:
    """Run ``ocp-elastica explore`` from parsed options; returns the exit code."""
    from .outputs import OutputError, failure_exit, prepare_directory, remove_created, say_line as say
    from .problem import ProblemError, load_problem

    if not 1 <= args.count <= MAX_COUNT:
        say(f"ocp-elastica explore: invalid input: --count: expected an integer from 1 to {MAX_COUNT}, "
            f"got {args.count}")
        return 2
    path, out = Path(args.problem), Path(args.output_dir)
    try:
        problem = load_problem(path)
        created = prepare_directory(out)
    except ProblemError as exc:
        say(f"ocp-elastica explore: invalid input: {exc}")
        return 2
    except OutputError as exc:
        say(f"ocp-elastica explore: invalid input (-o): {exc}; nothing written")
        return 2
    except KeyboardInterrupt:
        say("ocp-elastica explore: interrupted; no output written")
        return 130
    written: list[Path] = []
    try:
        return _run(problem, path.stem, out, args, written, say)
    except (KeyboardInterrupt, Exception) as exc:  # never a traceback
        return failure_exit("explore", exc, " while writing")
    finally:
        if not written:
            remove_created(created)


def _run(problem: Problem, stem: str, out: Path, args: argparse.Namespace, written: list[Path], say) -> int:
    from .outputs import Staged, os_reason

    with progress.monitor(stream=None if args.quiet else sys.stderr):
        result = explore(problem, args.count)
    index = result.index(stem)
    solutions = result.solutions
    with Staged() as staged:
        try:
            for k, sol in enumerate(solutions, 1):
                staged.write_text(out / f"{stem}_{k}.json", sol.to_json())
            staged.write_text(out / f"{stem}_explore.json", json.dumps(index, indent=1, allow_nan=False) + "\n")
            if not args.no_plot:
                from .plotting import contact_sheet, png

                titles = [f"{k}: B = {row['energy']:.6g}, " + _stability_word(row)
                          for k, row in enumerate(index["curves"], 1)]
                staged.write_bytes(out / f"{stem}_explore.png", png(contact_sheet(solutions, titles, problem.name)))
            written.extend(staged.commit())
        except OSError as exc:
            say(f"ocp-elastica explore: cannot write the outputs to {out} ({os_reason(exc)}); nothing written")
            return 1
    found = ", ".join(f"{row['energy']:.10g} ({_stability_word(row)})" for row in index["curves"])
    head = "INTERRUPTED" if result.interrupted else "FOUND" if solutions else "FAILED"
    try:
        print(f"{head}: {len(solutions)} of {args.count} distinct curves of {problem.name}"
              + (f": B = {found}" if found else "") + f" in {result.seconds:.1f} s; wrote "
              + ", ".join(str(p) for p in written), flush=True)
    except OSError:
        pass
    if result.interrupted:
        say(f"ocp-elastica explore: interrupted; the {len(solutions)} curve(s) found so far are written")
        return 130
    return 0 if solutions else 1


def _stability_word(row: dict) -> str:
    if row["index"] is None:
        return "index not computed"
    return "stable" if row["stable"] else f"index {row['index']}" + ("" if row["stable"] is False else ", undecided")
