"""The solve pipeline: validated problem → model → NLP → Ipopt → solution → certificate.

``Solver(problem)`` builds the guess, the model, the NLP and the Ipopt solver once (timed as
``build_seconds``); ``Solver.solve()`` runs Ipopt (``solve_seconds``), recovers the constants, samples the
curve from the collocation polynomials and certifies it by re-integration, all on one mesh;
:func:`ocp_elastica.refinement.solve` drives it over refined meshes to a requested accuracy.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import connections, equations as eq, progress
from .cache import cached_nlpsol, default_directory
from .certificate import holonomy_angle, necessary_condition_check, planar_certificate, spatial_certificate
from .collocation import scheme as make_scheme
from .interrupt import checkpoint, interruptible
from .mesh import Mesh, uniform_mesh  # noqa: F401  (uniform_mesh: re-exported)
from .guesses import (fit_planar_constants, fit_spatial_constants, parallel_frame, planar_guess,
                      spatial_guess)
from .models import Model, Scaling, planar_model, spatial_constants, spatial_model
from .problem import Problem, ProblemError
from .solution import Solution
from .status import (TIME_LIMIT, IpoptOutcome, certificate_passed, decide, failure_advice, ipopt_converged,  # noqa: F401
                     ipopt_tolerance)
from .stiffness import make_profile, reference_stiffness
from .trajectory import Trajectory
from .transcription import transcribe



class Solver:
    """Build once (guess, model, NLP, Ipopt) for a problem; :meth:`solve` runs and certifies it."""

    def __init__(self, problem: Problem, mesh: np.ndarray | None = None, start: "Solver | None" = None):
        """Build for ``problem`` on ``mesh`` (interval edges in σ = s/L, 0 = σ₀ < … < σ_N = 1; default: the
        problem's ``solver.intervals`` equal intervals). ``start``: a solved Solver of the same problem (any
        mesh) whose solution, interpolated, replaces the initial guess."""
        with interruptible():  # a Ctrl-C inside CasADi's build ends as KeyboardInterrupt, never as a failure
            self._build(problem, mesh, start)

    def _build(self, problem: Problem, mesh: np.ndarray | None, start: "Solver | None") -> None:
        t0 = time.perf_counter()
        opts = problem.solver
        self.planar = problem.dimension == 2
        self._warm: np.ndarray | None = None
        self._solves = 0
        self.scheme = make_scheme(opts["scheme"], opts["degree"])
        self.mesh = uniform_mesh(opts["intervals"]) if mesh is None else np.asarray(mesh, dtype=float)
        self.grid = Mesh(self.mesh, self.scheme)
        self.trajectory: Trajectory | None = None
        self.warm_trajectory: Trajectory | None = None
        self._bind(problem)
        start_traj = start.warm_trajectory if start is not None else None
        if start_traj is not None:
            self.guess = start.guess
            gauge = start.model.rotation_gauge
            self.model = self._make_model(problem, gauge, (start_traj.start, start_traj.xe))
        else:
            start = None
            try:
                self.guess = (planar_guess(problem, self.profile) if self.planar else
                              spatial_guess(problem, self.profile))
            except RuntimeError as exc:  # a shooting guess that cvodes cannot integrate over [0, L]
                raise ProblemError(problem.source, "initial", f"the shooting guess could not be integrated over "
                                   f"[0, L] ({exc}): choose other constants or another initial shape") from None
            gauge = (self._gauge_rotate_guess() if not self.planar and problem.closed and opts["mode"] == "stationary"
                     else None)
            self.model = self._make_model(problem, gauge, None)
        nlp, self.layout, self.energy_function, derivatives = transcribe(self.model, self.scheme, self.mesh,
                                                                         minimize=opts["mode"] == "minimize")
        self._start_w = self._interpolated_w(start_traj) if start is not None else None
        checkpoint("build")
        ipopt_tol = ipopt_tolerance(opts["tol"])
        # the NLP stays MX, with its exact derivatives assembled from one interval's (transcription): as fast
        # per Ipopt iteration as an NLP expanded to SX, at a fraction of the build (measured: 3-D minimize on
        # 64 intervals 0.09 s against 1.0 s expanded; 256 intervals 0.19 s against 4.9 s)
        self.nlpsol, self.cache_info = cached_nlpsol("elastica", nlp, {
            "expand": False, "print_time": False, **derivatives,
            "ipopt": {"tol": ipopt_tol, "constr_viol_tol": ipopt_tol, "acceptable_tol": 10 * ipopt_tol,
                      "max_iter": opts["max_iter"], "print_level": 0, "sb": "yes", "mumps_scaling": 0,
                      # 3-D: the adaptive barrier update with the probing oracle was the one setting that
                      # converged on every shipped space-curve problem (monotone stalls on some)
                      **({"mu_strategy": "monotone"} if self.planar else
                         {"mu_strategy": "adaptive", "mu_oracle": "probing"})}}, default_directory())
        self.build_seconds = time.perf_counter() - t0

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
        if _structure(problem) != _structure(self.problem):
            raise ValueError(f"these changes alter the NLP's structure ({_what_changed(self.problem, problem)}; only "
                             "the length, the turning number, the stiffness numbers and end positions are "
                             "parameters): build a new Solver for them")
        self._bind(problem)
        if self.warm_trajectory is None:
            self.guess = planar_guess(problem, self.profile) if self.planar else spatial_guess(problem, self.profile)
            self._start_w = None
            ends = None
        else:
            ends = (self.warm_trajectory.start, self.warm_trajectory.xe)
        self.model.boundary_params = self._make_model(problem, self.model.rotation_gauge, ends).boundary_params

    def _make_model(self, problem: Problem, gauge: str | None, ends: tuple | None) -> Model:
        """The problem's model; ``ends`` = (x(0), x(1)) of a previous solution (scaled), else the guess, picks
        the branch of the end conditions (end angle, directions of the natural conditions)."""
        if self.planar:
            end_angle = float(ends[1][0]) if ends is not None else float(self.guess.theta[-1])
            return planar_model(problem, self.scale, end_angle_guess=end_angle)
        tangents = ({"start": ends[0][3:6], "end": ends[1][3:6]} if ends is not None else
                    {"start": self.guess.tangent[0], "end": self.guess.tangent[-1]})
        return spatial_model(problem, self.scale, tangents, gauge)

    def _trajectory(self, w: np.ndarray, lam_g: np.ndarray | None = None) -> Trajectory:
        """The collocation polynomials of the variable vector ``w`` (globals: the first interval's copy) with the
        continuity multipliers from ``lam_g`` (zero without)."""
        X, xe, U, G = (np.asarray(v) for v in self.layout.split_w(ca.DM(w)))
        lam_c = (lam_g[self.layout.continuity_slice()].reshape(self.model.nx, self.layout.N, order="F")
                 if lam_g is not None else np.zeros((self.model.nx, self.layout.N)))
        return Trajectory(self.grid, X, xe.ravel(), U, G[:, 0] if G.size else np.zeros(0), lam_c)

    def _interpolated_w(self, start: Trajectory) -> np.ndarray:
        """The solution ``start`` (of another mesh) on this solver's mesh: its state polynomials at the new nodes,
        its controls interpolated at the new collocation points."""
        X = start.states(self.grid.nodes, derivatives=0)[0]
        return self.layout.join_w(X, start.xe, start.controls(self.grid.collocation_points), start.G)

    # ------------------------------------------------------------------ initial point
    def _constants_guess(self) -> np.ndarray:
        """The guess's Euler–Lagrange constants, scaled, in the layout of the model's globals."""
        L, rs = self.problem.length, self.scale.stiffness
        rho, _ = self.profile.evaluate(self.guess.s)
        if self.planar:
            k = self.guess.constants if self.guess.constants is not None else fit_planar_constants(self.guess, rho)
            return np.array([k[0] * L * L / rs, k[1] * L * L / rs, k[2] * L / rs])
        a, b = self.guess.constants if self.guess.constants is not None else fit_spatial_constants(self.guess, rho)
        a_hat, b_hat = np.asarray(a) * L * L / rs, np.asarray(b) * L / rs
        if self.model.rotation_gauge == "a2":
            return np.concatenate([[a_hat[0], a_hat[2]], b_hat])
        if self.model.rotation_gauge == "b2":
            return np.concatenate([a_hat, [b_hat[0], b_hat[2]]])
        return np.concatenate([a_hat, b_hat])

    def _gauge_rotate_guess(self) -> str:
        """Rotate a closed spatial guess about e₁ so that its fitted constants satisfy the stationary gauge,
        and return the gauge: a₂ = 0 when a has a component off the e₁ axis, else b₂ = 0."""
        g = self.guess
        rho, _ = self.profile.evaluate(g.s)
        a, b = g.constants if g.constants is not None else fit_spatial_constants(g, rho)
        L, rs = self.problem.length, self.scale.stiffness
        use_a = math.hypot(a[1], a[2]) * L * L / rs > 1e-6
        vec = a if use_a else b
        alpha = math.atan2(vec[1], vec[2])
        c, s = math.cos(alpha), math.sin(alpha)
        R = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        g.position, g.tangent, g.omega = g.position @ R.T, g.tangent @ R.T, g.omega @ R.T
        g.normal = parallel_frame(g.position, g.tangent, np.array([0.0, 1.0, 0.0]))
        g.constants = (R @ a, R @ b)
        return "a2" if use_a else "b2"

    def _initial_w(self) -> np.ndarray:
        L = self.problem.length
        s_nodes, s_points = L * self.grid.nodes, L * self.grid.collocation_points
        if self.planar:
            states, _ = self.guess.at(np.append(s_nodes, L))
            states = states / np.array([[1.0], [L], [L]])
            _, kappa = self.guess.at(s_points)
            controls = (kappa * L)[None, :] if self.model.nu else np.zeros((0, self.layout.n_points))
        else:
            at = self.guess.at(np.append(s_nodes, L))
            parts = [at["position"] / L, at["tangent"]] + ([at["normal"]] if self.model.nx == 9 else [])
            states = np.vstack(parts)
            at_points = self.guess.at(s_points)
            if self.model.nu == 2:  # curvature function in the parallel frame: κᵢ = −⟨T', Nᵢ⟩, T' = ω×T
                dt = np.cross(at_points["omega"].T, at_points["tangent"].T)
                frame = (at_points["normal"].T, np.cross(at_points["tangent"].T, at_points["normal"].T))
                controls = -np.vstack([np.sum(dt * n, axis=1) for n in frame]) * L
            elif self.model.nu == 3:
                controls = at_points["omega"] * L
            else:
                controls = np.zeros((0, self.layout.n_points))
        G = self._constants_guess() if self.model.ng else np.zeros(0)
        return self.layout.join_w(states[:, :-1], states[:, -1], controls, G)

    # ------------------------------------------------------------------ solve
    def solve(self, **changes) -> Solution:
        """Run Ipopt, extract, certify; never raises for a failed solve.

        The first call starts from the problem's initial guess. Later calls reuse the built NLP and start
        warm from the previous solution (in the scaled variables). ``changes`` (dotted fields with ``__``, as
        :meth:`Problem.replace`) may set new values of what enters the NLP as parameters: ``curve__length``,
        ``curve__turning_number``, the numbers of the stiffness profile (a table's values, not its knots),
        end positions (``ends__end={"position": [...], ...}`` with the same entries present). Anything else
        changes the NLP's structure and raises ``ValueError``: build a new ``Solver`` for it. A Ctrl-C anywhere
        in it (Ipopt, extraction, the certificate's cvodes) raises ``KeyboardInterrupt``."""
        with interruptible():
            return self._solve(changes)

    def _solve(self, changes: dict) -> Solution:
        t_update = time.perf_counter()
        if changes:
            self._reparametrise(self.problem.replace(**changes))
        reused = self._solves > 0
        self._build_reported = time.perf_counter() - t_update if reused else self.build_seconds
        self._solves += 1
        t0 = time.perf_counter()
        p = np.concatenate([self.rho_points, self.model.boundary_params])
        ubg = np.zeros(self.nlpsol.size1_out("g"))
        ubg[len(ubg) - self.model.n_branch:] = np.inf
        x0 = (self._warm if self._warm is not None else
              self._start_w if self._start_w is not None else self._initial_w())
        checkpoint("ipopt")
        result = None
        with progress.monitor(self.problem.solver["time_limit"]) as mon:
            mon.label = f"mesh of {self.layout.N} intervals"
            with progress.watching(self.nlpsol) as timed_out:
                result = self.nlpsol(x0=x0, p=p, lbg=0, ubg=ubg)
        solve_seconds = time.perf_counter() - t0
        if result is None:  # the time limit struck before Ipopt started
            result, stats = {"x": x0, "lam_g": np.zeros(len(ubg))}, {"iter_count": 0}
        else:
            stats = self.nlpsol.stats()
        if timed_out():
            stats = {**stats, "success": False, "return_status": TIME_LIMIT, "time_limit": mon.time_limit}
        w = np.asarray(result["x"]).ravel()
        raw = self._trajectory(w, np.asarray(result["lam_g"]).ravel())
        self.trajectory = raw
        if np.all(np.isfinite(w)) and ipopt_converged(stats):
            self._warm = w
            self.warm_trajectory = self._trajectory(w)
        ipopt = IpoptOutcome(stats.get("return_status", "unknown"), bool(stats.get("success")),
                             int(stats.get("iter_count", -1)), self.layout.N, stats.get("time_limit"))
        energy = float(self.energy_function(w, p)) * self.scale.energy
        t1 = time.perf_counter()
        checkpoint("certificate")
        fields = self._planar_fields(raw) if self.planar else self._spatial_fields(raw)
        fields["energy"] = energy
        certify_seconds = time.perf_counter() - t1
        return self._assemble(fields, ipopt, solve_seconds, certify_seconds)

    def interval_errors(self) -> np.ndarray:
        """Local error indicator of each mesh interval after a solve: h_k · max |x̂' − f(x̂, ϱ̂, k̂)|, the defect of
        the state polynomials in the Euler–Lagrange ODE (f: the Hafner theorem in 2-D, condition 4 in 3-D, with
        the solve's constants k̂) halfway between the nodes, where collocation does not impose it; relative to L
        (positions) and in radians (directions). It scales as h^(d+1) and says where to refine."""
        constants = self.scaled_constants
        split = 2 if self.planar else 3

        def rhs(x, rho):
            n = len(rho)
            a, b = (np.broadcast_to(part, (n, len(part))) for part in (constants[:split], constants[split:]))
            return eq.pointwise(eq.planar_el_rhs if self.planar else eq.spatial_el_rhs, x, rho, a, b)

        return self.trajectory.interval_defects(
            rhs, lambda sigma: self.profile.evaluate(self.problem.length * sigma)[0] / self.scale.stiffness)

    def certificate_grid(self) -> np.ndarray:
        """σ = s/L where the certificate compares the collocation curve with its re-integration: d + 2 equally
        spaced points on every mesh interval (its edges included), whatever ``output.samples`` is."""
        return self.grid.certificate_grid()

    def _planar_fields(self, raw: _Raw) -> dict:
        pr, sc = self.problem, self.scale
        L, d = pr.length, self.scheme.degree
        s = np.linspace(0.0, L, pr.output["samples"])
        values, slopes, second = raw.states(s / L, derivatives=2)
        theta, position, curvature = values[0], values[1:3].T * L, slopes[0] / L
        rho_s, drho_s = self.profile.evaluate(s)
        # constants: stationary mode has them as decision variables. In minimize mode they come from the
        # multipliers λ of the continuity constraints (Ipopt's Lagrangian f + λᵀg), which are minus the
        # costates p = (p_θ, p_γ) of H = ½ϱκ² + p_θκ + ⟨p_γ, T⟩ at the mesh points: H minimal in κ gives
        # ϱκ = −p_θ = λ_θ, and p_γ' = 0, p_θ' = ⟨p_γ, JT⟩ match the Hafner theorem with a = p_γ = −λ_γ.
        if pr.solver["mode"] == "stationary":
            a_hat, c_hat = raw.G[0:2], float(raw.G[2])
        else:
            a_hat = -np.mean(raw.lam_continuity[1:3, :], axis=1)
            mesh = raw.mesh_states()
            n = mesh.shape[1]
            c_hat = float(np.mean(raw.lam_continuity[0] - eq.pointwise(eq.planar_moment, mesh[1:3].T,
                                                                       np.broadcast_to(a_hat, (n, 2)),
                                                                       np.zeros(n)).ravel()))
        a, c = a_hat * sc.stiffness / L ** 2, c_hat * sc.stiffness / L
        # Euler–Lagrange residual at the collocation points (where the NLP imposes its equations)
        pts = raw.collocation_states()
        n = pts.shape[1]
        predicted = eq.pointwise(eq.planar_moment, pts[1:3].T, np.broadcast_to(a_hat, (n, 2)),
                                 np.full(n, c_hat)).ravel()
        moment = predicted if pr.solver["mode"] == "stationary" else self.rho_points * raw.U[0]
        el_res = float(np.max(np.abs(moment - predicted)) / max(np.max(np.abs(moment)), 1e-300))
        tangent = np.column_stack([np.cos(theta), np.sin(theta)])
        lam = eq.pointwise(eq.planar_lambda, rho_s, curvature, np.broadcast_to(a, (len(s), 2)), tangent).ravel()
        sigma = self.certificate_grid()
        at = raw.states(sigma, derivatives=0)[0]
        cert = planar_certificate(pr, self.profile, a, c, L * sigma, at[0], at[1:3].T * L)
        turning = (raw.xe[0] - raw.X[0, 0]) / (2 * math.pi) if pr.closed else None
        self.scaled_constants = np.array([a_hat[0], a_hat[1], c_hat])
        # the paper's connections: the pendulum theorem on the tangent angle, Hafner's inflection line
        pendulum = connections.pendulum_residual(rho_s, drho_s, theta, curvature, second[0] / L ** 2, a, L)
        sigma_inflection = connections.inflection_points(s / L, curvature,
                                                         lambda q: raw.states(q, derivatives=1)[1][0])
        inflections = raw.states(sigma_inflection, derivatives=0)[0][1:3].T * L
        line = connections.inflection_line_distance(inflections, a, c, L, sc.stiffness)
        return {"s": s, "position": position, "tangent": tangent, "curvature": curvature, "stiffness": rho_s,
                "multipliers": {"a": a, "c": c, "Lambda": lam}, "certificate": cert,
                "residuals": {"euler_lagrange": el_res, "pendulum": pendulum, "inflection_line": line},
                "turning_number": turning, "holonomy": None,
                "connections": {"pendulum": {"q": float(np.linalg.norm(a)), "phi": float(math.atan2(a[1], a[0])),
                                             "equation": "θ'' = −(q/ϱ) sin(θ − φ) − (ϱ'/ϱ)θ'"},
                                "inflection_points": {"s": (L * sigma_inflection).tolist(),
                                                      "position": inflections.tolist(),
                                                      "line": "⟨Ja, x⟩ = c"}}}

    def _spatial_fields(self, raw: _Raw) -> dict:
        pr, sc = self.problem, self.scale
        L, d = pr.length, self.scheme.degree
        framed = self.model.nx == 9
        s = np.linspace(0.0, L, pr.output["samples"])
        values, slopes, second = raw.states(s / L, derivatives=2)
        position, tangent = values[0:3].T * L, values[3:6].T
        dtangent, ddt = slopes[3:6].T / L, second[3:6].T / L ** 2
        rho_s, drho_s = self.profile.evaluate(s)
        # constants: stationary mode has them as decision variables. In minimize mode, from the continuity
        # multipliers λ = −p (costates): a = −p_γ = λ_γ and b = −(γ×p_γ + T×p_T + U×p_U), constant along the
        # curve (Noether: translations and rotations); averaged over the mesh points.
        if pr.solver["mode"] == "stationary":
            a_hat, b_hat = (np.asarray(v, dtype=float).ravel()
                            for v in spatial_constants(ca.DM(raw.G), self.model.rotation_gauge))
        else:
            lam, mesh = raw.lam_continuity, raw.mesh_states()
            a_hat = np.mean(lam[0:3], axis=1)
            b_all = np.cross(mesh[0:3].T, lam[0:3].T) + np.cross(mesh[3:6].T, lam[3:6].T)
            if framed:
                b_all += np.cross(mesh[6:9].T, lam[6:9].T)
            b_hat = np.mean(b_all, axis=0)
        a, b = a_hat * sc.stiffness / L ** 2, b_hat * sc.stiffness / L
        mu = float(eq.spatial_mu(position[0], tangent[0], a, b))
        # Euler–Lagrange residual (condition 3: ϱω = a×γ + b − μT) at the collocation points
        pts = raw.collocation_states()
        n = pts.shape[1]
        predicted = self.rho_points[:, None] * eq.pointwise(eq.spatial_omega, pts[0:3].T, pts[3:6].T,
                                                            np.broadcast_to(a_hat, (n, 3)),
                                                            np.broadcast_to(b_hat, (n, 3)), self.rho_points)
        if pr.solver["mode"] == "stationary":
            actual = predicted
        elif framed:
            actual = self.rho_points[:, None] * eq.pointwise(eq.parallel_frame_omega, pts[3:6].T, pts[6:9].T,
                                                             raw.U.T)
        else:
            actual = (self.rho_points * raw.U).T
        el_res = float(np.max(np.linalg.norm(actual - predicted, axis=1)) /
                       max(np.max(np.linalg.norm(actual, axis=1)), 1e-300))
        # parallel frame: the model's own when it carries one, else transported along the samples
        if framed:
            normal = values[6:9].T
        else:
            u0 = np.array([0.0, 1.0, 0.0]) if pr.closed else np.cross(tangent[0], np.eye(3)[int(np.argmin(np.abs(tangent[0])))])
            normal = parallel_frame(position, tangent, u0)
        binormal = np.cross(tangent, normal)
        curvature = np.column_stack([-np.sum(dtangent * normal, axis=1), -np.sum(dtangent * binormal, axis=1)])
        k2 = np.sum(dtangent ** 2, axis=1)
        n = len(s)
        lam_s = eq.pointwise(eq.spatial_lambda, rho_s, k2, np.broadcast_to(a, (n, 3)), tangent).ravel()
        # Equiv1: ϱT'' + (3/2)ϱ|T'|²T + ϱ'T' − ΛT − μ T×T' + a = 0 (T'' from the state polynomials)
        equiv1 = (rho_s[:, None] * ddt + 1.5 * (rho_s * k2)[:, None] * tangent + drho_s[:, None] * dtangent
                  - lam_s[:, None] * tangent - mu * np.cross(tangent, dtangent) + a[None, :])
        scale_force = max(np.max(np.abs(rho_s[:, None] * ddt)), np.linalg.norm(a), 1e-300)
        u0 = normal[0] if framed else (np.array([0.0, 1.0, 0.0]) if pr.closed else normal[0])
        sigma = self.certificate_grid()
        cert = spatial_certificate(pr, self.profile, a, b, L * sigma, raw.states(sigma, derivatives=0)[0][0:3].T * L,
                                   tangent[0], u0)
        kappa_max = float(np.max(k2))
        cert["necessary_condition"] = necessary_condition_check(rho_s, position, tangent, dtangent, a, b, mu)
        if framed:
            w_end = np.array([0.0, 1.0, 0.0]) if pr.closed else np.asarray(pr.ends["end"]["normal"])
            t_end = tangent[0] if pr.closed else np.asarray(pr.ends["end"]["tangent"])
            holonomy = holonomy_angle(raw.xe[6:9], w_end, t_end)
        else:
            holonomy = cert["holonomy"]
        self.scaled_constants = np.concatenate([a_hat, b_hat])
        filament = connections.filament_motion(s, position, tangent, dtangent, rho_s, drho_s, L)
        return {"s": s, "position": position, "tangent": tangent, "curvature": curvature, "stiffness": rho_s,
                "multipliers": {"a": a, "b": b, "mu": mu, "Lambda": lam_s}, "certificate": cert,
                "residuals": {"euler_lagrange": el_res,
                              "equiv1": float(np.max(np.linalg.norm(equiv1, axis=1)) / scale_force),
                              "mu_drift": cert["mu_drift"], "filament_rigidity": filament.pop("residual")},
                "turning_number": None, "holonomy": holonomy, "kappa_max": kappa_max,
                "connections": {"filament": {**filament, "c2": connections.C2,
                                             "velocity": "−ϱ T×T' − c₂ϱ'T, fitted modulo T by ω×x + v"}}}

    def _assemble(self, f: dict, ipopt: IpoptOutcome, solve_seconds: float, certify_seconds: float) -> Solution:
        pr = self.problem
        tol = pr.solver["tol"]
        cert = f["certificate"]
        numbers = [f["position"], f["curvature"], f["energy"]] + [np.ravel(v) for v in f["multipliers"].values()]
        finite = all(np.all(np.isfinite(np.asarray(v, dtype=float))) for v in numbers)
        verdict = decide(ipopt, cert, finite, pr)
        cert_ok = certificate_passed(cert, finite, tol)
        turning = None
        if f["turning_number"] is not None and math.isfinite(f["turning_number"]):
            turning = int(round(f["turning_number"]))
        multipliers = {k: (_clean(v) if np.ndim(v) else _num(v)) for k, v in f["multipliers"].items()}
        residuals = {**{k: None if v is None else _num(v) for k, v in f["residuals"].items()},
                     "reintegration": _num(cert["deviation"]), "closure": _num(cert["closure"])}
        cert_out = _finite({**cert, "tolerance": tol, "passed": bool(cert_ok), "certify_seconds": certify_seconds})
        return Solution(
            status=verdict.status.value, message=verdict.message, name=pr.name, dimension=pr.dimension, closed=pr.closed,
            length=pr.length, s=_clean(f["s"]), position=_clean(f["position"]), tangent=_clean(f["tangent"]),
            curvature=_clean(f["curvature"]), stiffness=_clean(f["stiffness"]), energy=_num(f["energy"]),
            turning_number=turning, holonomy=None if f["holonomy"] is None else _num(f["holonomy"]),
            ends_turning=self.model.ends_turning,
            multipliers=multipliers, residuals=residuals, certificate=cert_out,
            connections=_finite(f["connections"]),
            solver={"mode": pr.solver["mode"], "scheme": pr.solver["scheme"], "intervals": self.layout.N,
                    "degree": pr.solver["degree"], "tol": tol, "iterations": ipopt.iterations,
                    "ipopt_status": ipopt.return_status, "build_seconds": self._build_reported,
                    "solve_seconds": solve_seconds, "reused_build": self._solves > 1,
                    "solver_cache": self.cache_info["source"]},
            problem=pr.to_dict())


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
    for part in ("curve", "solver"):
        for key in sorted(set(getattr(old, part)) | set(getattr(new, part))):
            if getattr(old, part).get(key) != getattr(new, part).get(key) and (part, key) not in (
                    ("curve", "length"), ("curve", "turning_number")):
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
    return (c["dimension"], c["closed"], c["holonomy"], c["turning_number"] is None, st["profile"],
            len(st.get("bumps", ())), tuple(st.get("s", ())), ends,
            tuple(sorted((k, v) for k, v in problem.solver.items() if k != "time_limit")))


def _clean(values) -> list:
    return np.nan_to_num(np.asarray(values, dtype=float), nan=0.0, posinf=0.0, neginf=0.0).tolist()


def _num(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _finite(obj):
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite(v) for v in obj]
    if isinstance(obj, float):
        return _num(obj)
    return obj
