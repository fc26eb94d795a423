"""The solve pipeline: validated problem → model → NLP → Ipopt → solution → certificate.

``Solver(problem)`` builds the guess, the model, the NLP and the Ipopt solver once (timed as
``build_seconds``); ``Solver.solve()`` runs Ipopt (``solve_seconds``), recovers the constants, samples the
curve from the collocation polynomials and certifies it by re-integration, all on one mesh (the Solution is
assembled by :mod:`ocp_elastica.assembly`); :func:`ocp_elastica.refinement.solve` drives it over refined
meshes to a requested accuracy.
"""

from __future__ import annotations

import contextlib
import math
import time
from typing import TYPE_CHECKING

import numpy as np

from . import equations as eq, guesses, integrate, kkt, newton, progress
from .cache import cached_nlpsol, default_directory
from .collocation import scheme as make_scheme
from .curves import geometry_for, planar, spatial  # noqa: F401  (loaded with the solver, not in its first build)
from .interrupt import checkpoint, interruptible
from .mesh import Mesh, checked_edges, uniform_mesh  # noqa: F401  (uniform_mesh: re-exported)
from .models import Model
from .scaling import Scaling
from .problem import Problem, field_error, require_problem
from .assembly import _clean, assemble  # noqa: F401  (_clean: re-exported)
from .solution import Solution
from .status import (TIME_LIMIT, IpoptOutcome, certificate_passed, decide, failure_advice, ipopt_converged,  # noqa: F401
                     ipopt_tolerance, nlp_tolerance)
from .stiffness import make_profile, reference_stiffness
from .trajectory import Trajectory
from .transcription import transcribe


if TYPE_CHECKING:
    from .second_variation import KKT


NODES_PER_TURN = 18  # a default first mesh has at least this many nodes a turn of the guess (3 intervals of degree 5)
PREDICTOR_REACH = 8.0
"""A re-solve predicts its start from the last two solutions for a step of at most this many times theirs."""
PREDICTOR_ALIGNMENT = 0.05
"""... and when the parameters' step is off the line of the last two by at most this fraction of it (a change of L
moves ϱ̂ at the collocation points, ϱ(Lσ)/ϱ_ref, slightly off the line: 0.7 % on the 3-D "right" curve)."""


class Solver:
    """Build once (guess, model, NLP, Ipopt) for a problem; :meth:`solve` runs and certifies it.

    Attributes read by other modules: ``problem``, ``geometry`` (:func:`~ocp_elastica.curves.geometry_for`),
    ``profile``, ``scale``, ``mesh`` (edges in σ) and ``grid`` (:class:`~ocp_elastica.mesh.Mesh`), ``guess``,
    ``model``, the NLP's ``layout`` (:class:`~ocp_elastica.transcription.Layout`), ``nlpsol`` and
    ``energy_function``, ``rho_points`` (ϱ̂ at the collocation points); after a solve ``trajectory`` (its
    :class:`~ocp_elastica.trajectory.Trajectory`), ``warm_trajectory`` (the last converged one, the warm start of
    another mesh) and ``scaled_constants``."""

    def __init__(self, problem: Problem, mesh: np.ndarray | None = None, start: "Solver | None" = None,
                 ipopt_options: dict | None = None):
        """Build for ``problem`` on ``mesh`` (interval edges in σ = s/L, 0 = σ₀ < … < σ_N = 1; default: the
        problem's ``solver.intervals`` equal intervals). ``start``: a solved Solver of the same problem (any
        mesh) whose solution, interpolated, replaces the initial guess. ``ipopt_options``: Ipopt options over
        the geometry's."""
        require_problem(problem, "oe.Solver")
        with interruptible():  # a Ctrl-C inside CasADi's build ends as KeyboardInterrupt, never as a failure
            self._build(problem, mesh, start, ipopt_options or {})

    def _build(self, problem: Problem, mesh: np.ndarray | None, start: "Solver | None", ipopt_options: dict) -> None:
        t0 = time.perf_counter()
        opts = problem.solver
        self.geometry = geometry_for(problem)
        self._warm: np.ndarray | None = None
        self._warm_lam: np.ndarray | None = None  # the multipliers of the last converged solve (a KKT re-solve's start)
        self._kkt: kkt.KKTNewton | bool | None = None  # Newton on the minimize NLP's KKT system (first re-solve)
        # the last three converged (w, p, λ): the predictor's
        self._converged: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._solves = 0
        self.scheme = make_scheme(opts["scheme"], opts["degree"])
        self.mesh = uniform_mesh(opts["intervals"]) if mesh is None else checked_edges(mesh, "oe.Solver")
        self.grid = Mesh(self.mesh, self.scheme)
        self.trajectory: Trajectory | None = None
        self.polish: newton.NewtonResult | None = None  # the last solve's Newton run (None: Ipopt only)
        self._energy_nlp: dict | None = None  # the minimize transcriptions of kkt() (own mesh, refined), on first use
        self.warm_trajectory: Trajectory | None = None
        self._bind(problem)
        start_traj = start.warm_trajectory if start is not None else None
        if start_traj is not None:
            self.guess = start.guess
            rotation = start.model.rotation_gauge
            self.model = self._make_model(problem, rotation, (start_traj.start, start_traj.xe))
        else:
            start = None
            try:
                self.guess = self.geometry.guess(problem, self.profile)
            except RuntimeError as exc:  # a shooting guess that cvodes cannot integrate over [0, L]
                raise field_error(problem, "initial", f"the shooting guess could not be integrated over [0, L] "
                                  f"({exc}): choose other constants or another initial shape") from None
            if mesh is None:
                self._resolve_guess(problem)
            self.guess, rotation = self.geometry.orient(self)
            self.model = self._make_model(problem, rotation, None)
        nlp, self.layout, self.energy_function, derivatives = transcribe(self.model, self.scheme, self.mesh,
                                                                         minimize=self.geometry.mode.minimize)
        self._own_nlp = (nlp, self.layout, derivatives)  # kkt() analyses a minimize solve in the NLP it solved
        self._energy: eq.Buffered | None = None  # energy_function through the buffer interface (first solve)
        self._start_w = self._interpolated_w(start_traj) if start is not None else None
        # the tolerance of Newton and Ipopt: the request's, or the rounding floor of the defects at the start's size
        size = (guesses.magnitude(self.guess, problem.length) if start is None else
                float(np.max(np.abs(self._start_w[:self.layout.nx * (self.layout.n_nodes + 1)]))))
        self.nlp_tolerance = nlp_tolerance(opts["tol"], self.scheme.slope_norm, size)
        checkpoint("build")
        self.newton = _newton(nlp, derivatives, self.layout, self.model, self.geometry.mode.minimize)
        self._n_g = nlp["g"].numel()
        self._ipopt = newton.Lazy(lambda: _ipopt(nlp, derivatives, opts, self.nlp_tolerance,
                                                 {**self.geometry.ipopt_options, **ipopt_options}),
                                  eager=self.newton is None)
        self.build_seconds = time.perf_counter() - t0

    @property
    def nlpsol(self):
        """Ipopt's solver Function; in stationary mode created on first use (when Newton falls back to it)."""
        return self._ipopt.get()[0]

    @nlpsol.setter
    def nlpsol(self, function) -> None:
        self._ipopt.set((function, self.cache_info))

    @property
    def cache_info(self) -> dict:
        """Where the Ipopt solver came from (:func:`~ocp_elastica.cache.cached_nlpsol`); source "not built" while
        Newton has needed no Ipopt."""
        return self._ipopt.get()[1] if self._ipopt.ready else {"source": "not built"}

    def _resolve_guess(self, problem: Problem) -> None:
        """The default first mesh of :func:`first_intervals`, where that has more intervals than the preset's."""
        needed = first_intervals(problem)
        if needed > len(self.mesh) - 1:
            self.mesh = uniform_mesh(needed)
            self.grid = Mesh(self.mesh, self.scheme)
            self._bind(problem)

    def _bind(self, problem: Problem) -> None:
        """The values the NLP is solved for: the problem, its stiffness profile, the scales and ϱ̂ at the
        collocation points (an NLP parameter)."""
        self.problem = problem
        self.profile = make_profile(problem.stiffness, problem.closed)
        L = problem.length
        self.scale = Scaling(L, reference_stiffness(self.profile, L))
        self.rho_points = self.profile.evaluate(L * self.grid.collocation_points)[0] / self.scale.stiffness

    # ------------------------------------------------------------------ re-solves
    def _reparametrise(self, problem: Problem) -> None:
        """Switch to ``problem``, which must have the same NLP structure: new ϱ̂ at the collocation points and
        new boundary values; the built Ipopt solver is kept."""
        _check_same_structure(self.problem, problem)
        if problem.stiffness == self.problem.stiffness and problem.length == self.problem.length:
            self.problem = problem  # the same profile, scales and ϱ̂ at the collocation points (e.g. new end positions)
        else:
            self._bind(problem)
        if self.warm_trajectory is None:
            self.guess = self.geometry.guess(problem, self.profile)
            self._start_w = None
            ends = None
        else:
            ends = (self.warm_trajectory.start, self.warm_trajectory.xe)
        self.model.boundary_params = self._make_model(problem, self.model.rotation_gauge, ends).boundary_params

    def _make_model(self, problem: Problem, rotation: str | None, ends: tuple | None) -> Model:
        """The problem's model; ``ends`` = (x(0), x(1)) of a previous solution (scaled), else the guess, picks
        the branch of the end conditions (end angle, directions of the natural conditions)."""
        return self.geometry.model(problem, self.scale, self.guess, ends, rotation)

    def _interpolated_w(self, start: Trajectory) -> np.ndarray:
        """The solution ``start`` (of another mesh) on this solver's mesh: its state polynomials at the new nodes,
        its controls interpolated at the new collocation points."""
        X = start.states(self.grid.nodes, derivatives=0)[0]
        return self.layout.join_w(X, start.xe, start.controls(self.grid.collocation_points), start.G)

    def _predicted(self, p: np.ndarray) -> np.ndarray:
        """The warm start of a Newton re-solve at parameters ``p``: the extrapolation of the last converged
        solutions along their line of parameters (:meth:`_weights`: the secant w₂ + t (w₂ − w₁) of the last two,
        or the quadratic through the last three when they lie on the line too; its error is second or third order
        in the step, the previous solution's first order) when its residual is the smaller, else the previous
        solution w₂; with a factorisation kept by the Newton solver the prediction without comparing (its first chord
        step decides: :func:`ocp_elastica.newton.run`'s ``fallback``). Only the start changes: the solve converges to
        its tolerance from either. A warm start set
        from outside (``_warm`` replaced, as the continuation's corrector does) is used as it is, and so is w₂ in
        minimize mode (Ipopt from a predicted start may wander: on the degenerate family of a closed curve of
        constant ϱ it ran 500 iterations where it needs 4 from w₂; the KKT re-solve takes :meth:`_prediction`)."""
        weights = self._weights(p) if self.newton is not None else None
        if weights is None:
            return self._warm
        w2 = self._warm
        predicted = weights @ np.asarray([c[0] for c in self._converged[-len(weights):]])
        if self.newton.has_kept:  # its chord steps decide (newton.run's fallback): no residual evaluated here
            return predicted
        # kept only if its residual max |g| at p is below w₂'s (on a smooth branch O(step²) against O(step))
        residual = self.newton.residual
        return predicted if residual(predicted, p) < residual(w2, p) else w2

    def _weights(self, p: np.ndarray) -> np.ndarray | None:
        """The Lagrange weights at ``p`` of the last converged solves (oldest first) along the line of the last
        two parameters p₂ → p₃: p − p₃ ≈ t (p₃ − p₂) to :data:`PREDICTOR_ALIGNMENT`, 0 < |t| ≤
        :data:`PREDICTOR_REACH` (else None: no prediction; also when the warm start is not the last solution).
        Two weights (−t, 1 + t), the secant; three, the quadratic, when the solve before them lies on that line as
        well (at τ (p₃ − p₂) from p₃, |τ| ≤ :data:`PREDICTOR_REACH`, τ at least 0.1 away from −1 and 0)."""
        if len(self._converged) < 2 or self._warm is not self._converged[-1][0]:
            return None
        p2, p3 = self._converged[-2][1], self._converged[-1][1]
        before = p3 - p2
        size = float(before @ before)
        if size == 0.0:
            return None

        def along(q: np.ndarray) -> tuple[float, bool]:
            """(τ with q − p₃ ≈ τ (p₃ − p₂), whether q lies on the line to the alignment)."""
            tau = float((q - p3) @ before) / size
            return tau, bool(np.linalg.norm(q - p3 - tau * before) <= PREDICTOR_ALIGNMENT * np.linalg.norm(q - p3))

        t, aligned = along(p)
        if t == 0.0 or abs(t) > PREDICTOR_REACH or not aligned:
            return None
        nodes = [-1.0, 0.0]
        if len(self._converged) == 3:
            tau, aligned = along(self._converged[0][1])
            if aligned and abs(tau) <= PREDICTOR_REACH and min(abs(tau + 1.0), abs(tau)) >= 0.1:
                nodes.insert(0, tau)
        return np.array([math.prod((t - b) / (a - b) for j, b in enumerate(nodes) if j != i)
                         for i, a in enumerate(nodes)])

    def _prediction(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """The extrapolation (w, λ) at ``p`` of the last converged solves (:meth:`_weights`), or None: a minimize
        re-solve's second start (:func:`ocp_elastica.kkt.run`; Ipopt, if needed, starts at the last solution)."""
        weights = self._weights(p)
        if weights is None:
            return None
        kept = self._converged[-len(weights):]
        return weights @ np.asarray([c[0] for c in kept]), weights @ np.asarray([c[2] for c in kept])

    def _initial_w(self) -> np.ndarray:
        states, controls, G = self.geometry.initial_point(self)
        return self.layout.join_w(states[:, :-1], states[:, -1], controls, G)

    # ------------------------------------------------------------------ solve
    def solve(self, **changes) -> Solution:
        """Run Ipopt, extract, certify; never raises for a failed solve.

        The first call starts from the problem's initial guess. Later calls reuse the built NLP and start
        warm from the previous solution (in the scaled variables). ``changes`` (dotted fields with ``__``, as
        :meth:`Problem.replace`) may set new values of what enters the NLP as parameters: ``curve__length``,
        ``curve__turning_number``, ``curve__holonomy`` (when the problem has one), the numbers of the stiffness
        profile (a table's values, not its knots), end positions (``ends__end={"position": [...], ...}`` with the
        same entries present). Anything else changes the NLP's structure and raises ``ValueError``: build a new
        ``Solver`` for it. Changes persist: :attr:`problem` becomes the changed problem, and later calls change
        it further (a call without changes solves it again). A Ctrl-C anywhere in it (Ipopt, extraction, the certificate's cvodes) raises
        ``KeyboardInterrupt``."""
        with interruptible(), integrate.rescaling(self._solves > 0):  # a re-solve may reuse a scaled integrator
            return self._solve(changes)

    def _solve(self, changes: dict) -> Solution:
        t_update = time.perf_counter()
        if changes:
            self._reparametrise(self.problem.replace(**changes))
        reused = self._solves > 0
        build_reported = time.perf_counter() - t_update if reused else self.build_seconds
        self._solves += 1
        t0 = time.perf_counter()
        p = np.concatenate([self.rho_points, self.model.boundary_params])
        ubg = np.zeros(self._n_g)
        ubg[len(ubg) - self.model.n_branch:] = np.inf
        x0 = (self._predicted(p) if self._warm is not None else
              self._start_w if self._start_w is not None else self._initial_w())
        checkpoint("ipopt")
        result = None
        with progress.monitor(self.problem.solver["time_limit"]) as mon:
            mon.label = f"mesh of {self.layout.N} intervals"
            with np.errstate(all="ignore"):  # a diverging Newton iterate is judged by its finiteness: Ipopt then
                self.polish = newton.run(self.newton, x0, p, self.nlp_tolerance,
                                         frozen=self._warm is not None,
                                         fallback=self._warm if self._warm is not None and x0 is not self._warm
                                         and self.newton.has_kept else None)
                if self.polish is None:  # a minimize re-solve: Newton on the KKT system, Ipopt if it fails
                    self.polish = kkt.run(self, x0, p, self.nlp_tolerance)
            if self.polish is not None and self.polish.converged:
                result, stats, timed_out = self.polish.result(len(ubg)), self.polish.stats(), lambda: False
            else:
                with progress.watching(self.nlpsol) as timed_out:
                    result = self.nlpsol(x0=x0, p=p, lbg=0, ubg=ubg)
        solve_seconds = time.perf_counter() - t0
        if result is None:  # the time limit struck before Ipopt started
            result, stats = {"x": x0, "lam_g": np.zeros(len(ubg))}, {"iter_count": 0}
        elif self.polish is None or not self.polish.converged:
            stats = self.nlpsol.stats()
        if timed_out():
            stats = {**stats, "success": False, "return_status": TIME_LIMIT, "time_limit": mon.time_limit}
        w = np.asarray(result["x"]).ravel()
        raw = Trajectory.from_nlp(self.grid, self.layout, w, np.asarray(result["lam_g"]).ravel())
        self.trajectory = raw
        if np.all(np.isfinite(w)) and ipopt_converged(stats):
            self._warm, self._warm_lam = w, np.asarray(result["lam_g"], dtype=float).ravel()
            self._converged = [*self._converged[-2:], (w, p, self._warm_lam)]
            self.warm_trajectory = Trajectory.from_nlp(self.grid, self.layout, w)
        ipopt = IpoptOutcome(stats.get("return_status", "unknown"), bool(stats.get("success")),
                             int(stats.get("iter_count", -1)), self.layout.N, stats.get("time_limit"))
        if self._energy is None:
            self._energy = eq.Buffered(self.energy_function)  # no DM on the way: 0.27 → 0.10 ms a call (64 × 5)
        energy = float(self._energy(w, p)[0][0]) * self.scale.energy
        t1 = time.perf_counter()
        checkpoint("certificate")
        # an iterate Ipopt did not converge on may overflow in the fields: its numbers become inf/NaN, written as
        # null, and its status says not converged (no numpy warning on the way)
        with np.errstate(all="ignore") if not ipopt.converged else contextlib.nullcontext():
            fields = self.geometry.fields(self, raw)
        self.scaled_constants = fields.pop("scaled_constants")
        self.certificate = fields["certificate"]
        fields["energy"] = energy
        certify_seconds = time.perf_counter() - t1
        return assemble(self, fields, raw, ipopt, {"build": build_reported, "solve": solve_seconds,
                                                   "certify": certify_seconds}, reused)

    def interval_errors(self) -> np.ndarray:
        """Local error indicator of each mesh interval after a solve: h_k · max |x̂' − f(x̂, ϱ̂, k̂)|, the defect of
        the state polynomials in the Euler–Lagrange ODE (f: the Hafner theorem in 2-D, condition 4 in 3-D, with
        the solve's constants k̂) halfway between the nodes, where collocation does not impose it; relative to L
        (positions) and in radians (directions). It scales as h^(d+1) and says where to refine."""
        return _interval_errors(self)

    @property
    def stiffness_data(self) -> tuple:
        """(profile, L, ϱ_ref): what ϱ̂(σ) = ϱ(Lσ)/ϱ_ref is computed from."""
        return self.profile, self.problem.length, self.scale.stiffness

    def certificate_grid(self) -> np.ndarray:
        """σ = s/L where the certificate compares the collocation curve with its re-integration: d + 2 equally
        spaced points on every mesh interval (its edges included), whatever ``output.samples`` is."""
        return self.grid.certificate_grid()

    # ------------------------------------------------------------------ second variation
    def kkt(self) -> "KKT | None":
        """The KKT data of the energy-minimisation NLP at the last converged solution (None before one): the
        ``minimize`` transcription of this problem on this mesh (in minimize mode the NLP this Solver solved) —
        whose objective is the bending energy — at the solved curve, with its exact sparse Hessian of the
        Lagrangian and constraint Jacobian
        (:mod:`ocp_elastica.stability` reduces them). The controls are the geometry's
        :meth:`energy_controls` (a stationary solve's from its Euler–Lagrange equation); the multipliers are
        fitted by least squares (:func:`ocp_elastica.stability.kkt_point`)."""
        from .second_variation import solver_kkt

        return solver_kkt(self)


def first_intervals(problem: Problem) -> int:
    """The intervals of a Solver's default first mesh: ``solver.intervals``, or, where the file does not set it
    and the guess shape spells out more turns than that resolves (:func:`~ocp_elastica.guesses.planned_turns`),
    :data:`NODES_PER_TURN` nodes a turn (within ``solver.max_intervals``): 64 intervals of degree 5 alias a
    300-turn circle into another curve, from which Ipopt does not converge. A shooting guess that winds off
    (a = [50, 50] on the 3-fold file: 77 turns) keeps the preset's, on which it fails fast."""
    opts = problem.solver
    if "solver.intervals" in (problem.given or ()):
        return opts["intervals"]
    needed = math.ceil(NODES_PER_TURN * guesses.planned_turns(problem) / (opts["degree"] + 1))
    return max(opts["intervals"], min(needed, opts["max_intervals"]))


def _newton(nlp: dict, derivatives, layout, model: Model, minimize: bool) -> "newton.Newton | None":
    """Newton's solver of a stationary NLP (:func:`newton.for_stationary`), set up once per transcription (a
    Solver of a structure built before in this thread shares the transcription's) and given to each Solver without
    another's kept factorisation."""
    key = ("newton", newton.ENABLED, minimize)
    if key not in derivatives.shared:
        derivatives.shared[key] = newton.for_stationary(nlp, derivatives, layout, model, minimize)
    shared = derivatives.shared[key]
    return None if shared is None else shared.fresh()


def _ipopt(nlp: dict, derivatives, opts: dict, tol: float, options: dict) -> tuple:
    """Ipopt's solver Function of ``nlp`` (from the cache) and where it came from: the solver options ``opts``
    of the problem, Ipopt's tolerance ``tol`` (:func:`~ocp_elastica.status.nlp_tolerance`), the geometry's Ipopt
    ``options``."""
    # the NLP stays MX, with its exact derivatives assembled from one interval's (transcription): as fast
    # per Ipopt iteration as an NLP expanded to SX, at a fraction of the build (docs/design-measurements.md);
    # nothing reads the parameters' multipliers, so CasADi builds no gradient of the Lagrangian for them
    return cached_nlpsol("elastica", nlp, {
        "expand": False, "print_time": False, "calc_lam_p": False, "no_nlp_grad": True, **derivatives,
        "ipopt": {"tol": tol, "constr_viol_tol": tol, "acceptable_tol": 10 * tol, "max_iter": opts["max_iter"],
                  "print_level": 0, "sb": "yes", "mumps_scaling": 0, **options}}, default_directory())


def _interval_errors(solver: Solver) -> np.ndarray:
    """:meth:`Solver.interval_errors` of a solved ``solver``."""
    k = solver.scaled_constants
    return solver.trajectory.interval_defects(
        lambda x, rho: eq.pointwise(solver.geometry.el_rhs, x, rho, np.broadcast_to(k, (len(rho), len(k)))),
        lambda sigma: solver.profile.evaluate(solver.problem.length * sigma)[0] / solver.scale.stiffness)


def _check_same_structure(old: Problem, new: Problem) -> None:
    """Raise ValueError (naming what changed) when ``new`` needs another NLP than ``old``."""
    if _structure(new) != _structure(old):
        raise ValueError(f"these changes alter the NLP's structure ({_what_changed(old, new)}; only the length, "
                         "the turning number, the holonomy, the stiffness numbers and end positions are "
                         "parameters): build a new Solver for them")


def _what_changed(old: Problem, new: Problem) -> str:
    """The changed fields that fix the NLP's structure, e.g. "ends.end.tangent dropped"."""
    notes = []
    for which in ("start", "end"):
        for key in ("position", "tangent", "normal"):
            before = (old.ends.get(which) or {}).get(key)
            after = (new.ends.get(which) or {}).get(key)
            if (before is None) != (after is None):
                notes.append(f"ends.{which}.{key} {'dropped' if after is None else 'added'}")
            elif key != "position" and before is not None and list(before) != list(after):
                notes.append(f"ends.{which}.{key} changed")
    if any(n.endswith("dropped") for n in notes):
        notes.append("a table such as ends__end={...} replaces the whole end: change one entry with "
                     "ends__end__position=[...]")
    if (old.curve["holonomy"] is None) != (new.curve["holonomy"] is None):
        notes.append(f"curve.holonomy {'dropped' if new.curve['holonomy'] is None else 'added'}")
    for part in ("curve", "solver"):
        for key in sorted(set(getattr(old, part)) | set(getattr(new, part))):
            if getattr(old, part).get(key) != getattr(new, part).get(key) and (part, key) not in (
                    ("curve", "length"), ("curve", "turning_number"), ("curve", "holonomy")):
                notes.append(f"{part}.{key} changed")
    if old.stiffness["profile"] != new.stiffness["profile"]:
        notes.append("stiffness.profile changed")
    return "; ".join(notes) or "the stiffness table's knots or the number of bumps changed"


def _structure(problem: Problem) -> tuple:
    """What fixes the NLP (variables, constraints, baked-in constants); everything else is a parameter value."""
    st = problem.stiffness
    # positions and the end turning are boundary values (parameters); tangents and normals are baked in
    ends = tuple((which, tuple((key, None if value is None or key == "turning" else
                                (tuple(value) if key != "position" else "given"))
                               for key, value in sorted(e.items())))
                 for which, e in sorted(problem.ends.items()))
    c = problem.curve
    return (c["dimension"], c["closed"], c["holonomy"] is None, c["turning_number"] is None, st["profile"],
            len(st.get("bumps", ())), tuple(st.get("s", ())), ends,
            tuple(sorted((k, v) for k, v in problem.solver.items() if k not in ("time_limit", "stability"))))
