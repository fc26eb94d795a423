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
from .collocation import lagrange_basis, scheme as make_scheme
from .interrupt import checkpoint, interruptible
from .guesses import (fit_planar_constants, fit_spatial_constants, parallel_frame, planar_guess,
                      spatial_guess)
from .models import Model, Scaling, planar_model, spatial_constants, spatial_model
from .problem import CERTIFIABLE_TOL, Problem, ProblemError
from .solution import Solution
from .stiffness import make_profile, reference_stiffness
from .transcription import transcribe

CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
TIME_LIMIT = "Stopped_At_Time_Limit"  # our status for an Ipopt run stopped by solver.time_limit (not Ipopt's)


@dataclass
class _Raw:
    """Scaled collocation data: node states X (nx × N(d+1)), end state, controls, globals and the
    multipliers of the continuity constraints (nx × N: column k sits at the end of interval k)."""

    X: np.ndarray
    xe: np.ndarray
    U: np.ndarray
    G: np.ndarray
    lam_continuity: np.ndarray

    def mesh_states(self, d: int) -> np.ndarray:
        """States at the mesh points s_1 … s_N where the continuity multipliers live (nx × N)."""
        return np.concatenate([self.X[:, (d + 1)::(d + 1)], self.xe[:, None]], axis=1)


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
        h = np.diff(self.mesh)
        self.sigma_nodes = (self.mesh[:-1, None] + h[:, None] * self.scheme.tau[None, :]).ravel()
        self.sigma_points = (self.mesh[:-1, None] + h[:, None] * self.scheme.tau[None, 1:]).ravel()
        self._bind(problem)
        if start is not None and start._warm is not None:
            self.guess = start.guess
            gauge = start.model.rotation_gauge
            start_raw = start._raw(start._warm)
            self.model = self._make_model(problem, gauge, (start_raw.X[:, 0], start_raw.xe))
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
        self._start_w = self._interpolated_w(start, start_raw) if start is not None else None
        checkpoint("build")
        ipopt_tol = max(1e-14, min(1e-12, 1e-3 * opts["tol"]))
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
        self.rho_points = self.profile.evaluate(L * self.sigma_points)[0] / self.scale.stiffness

    # ------------------------------------------------------------------ re-solves
    def _reparametrise(self, problem: Problem) -> None:
        """Switch to ``problem``, which must have the same NLP structure: new ϱ̂ at the collocation points and
        new boundary values; the built Ipopt solver is kept."""
        if _structure(problem) != _structure(self.problem):
            raise ValueError(f"these changes alter the NLP's structure ({_what_changed(self.problem, problem)}; only "
                             "the length, the turning number, the stiffness numbers and end positions are "
                             "parameters): build a new Solver for them")
        self._bind(problem)
        if self._warm is None:
            self.guess = planar_guess(problem, self.profile) if self.planar else spatial_guess(problem, self.profile)
            self._start_w = None
            ends = None
        else:
            raw = self._raw(self._warm)
            ends = (raw.X[:, 0], raw.xe)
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

    def _raw(self, w: np.ndarray, lam_g: np.ndarray | None = None) -> _Raw:
        """The blocks of the variable vector ``w`` (globals: their value, the first interval's copy)."""
        X, xe, U, G = (np.asarray(v) for v in self.layout.split_w(ca.DM(w)))
        lam_c = (lam_g[self.layout.continuity_slice()].reshape(self.model.nx, self.layout.N, order="F")
                 if lam_g is not None else np.zeros((self.model.nx, self.layout.N)))
        return _Raw(X, xe.ravel(), U, G[:, 0] if G.size else np.zeros(0), lam_c)

    def _interpolated_w(self, start: "Solver", raw: _Raw) -> np.ndarray:
        """``start``'s solution ``raw`` on this solver's mesh: its state polynomials at the new nodes, its
        controls interpolated (degree d−1 through the collocation points of their interval) at the new points."""
        X = start._sample(raw, self.sigma_nodes, derivatives=0)[0]
        k, t = start._locate(self.sigma_points)
        d = start.scheme.degree
        U = np.zeros((start.model.nu, len(self.sigma_points)))
        if start.model.nu:
            blocks = raw.U.reshape(start.model.nu, start.layout.N, d)[:, k, :]
            U = np.einsum("xkr,rk->xk", blocks, lagrange_basis(start.scheme.tau[1:], t))
        return self.layout.join_w(X, raw.xe, U, raw.G)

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
        s_nodes, s_points = L * self.sigma_nodes, L * self.sigma_points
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
        if np.all(np.isfinite(w)) and (stats.get("success") or stats.get("return_status") in CONVERGED):
            self._warm = w
        raw = self._raw(w, np.asarray(result["lam_g"]).ravel())
        status_ipopt = stats.get("return_status", "unknown")
        converged = bool(stats.get("success")) or status_ipopt in CONVERGED
        energy = float(self.energy_function(w, p)) * self.scale.energy
        t1 = time.perf_counter()
        checkpoint("certificate")
        fields = self._planar_fields(raw) if self.planar else self._spatial_fields(raw)
        fields["energy"] = energy
        certify_seconds = time.perf_counter() - t1
        return self._assemble(fields, converged, status_ipopt, stats, solve_seconds, certify_seconds)

    def _locate(self, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Interval index k and local coordinate t ∈ [0, 1] of the points ``sigma`` on the mesh."""
        k = np.clip(np.searchsorted(self.mesh, sigma, side="right") - 1, 0, self.layout.N - 1)
        return k, (sigma - self.mesh[k]) / (self.mesh[k + 1] - self.mesh[k])

    def _sample(self, raw: _Raw, sigma: np.ndarray, derivatives: int = 1) -> list[np.ndarray]:
        """The state polynomials and their first ``derivatives`` σ-derivatives (scaled states) at ``sigma``."""
        N, d = self.layout.N, self.scheme.degree
        k, t = self._locate(sigma)
        h = self.mesh[k + 1] - self.mesh[k]
        nodes = raw.X.reshape(self.model.nx, N, d + 1)[:, k, :]
        return [np.einsum("xkr,rk->xk", nodes, self.scheme.basis(t, m)) / h ** m for m in range(derivatives + 1)]

    def interval_errors(self) -> np.ndarray:
        """Local error indicator of each mesh interval after a solve: h_k · max |x̂' − f(x̂, ϱ̂, k̂)|, the defect of
        the state polynomials in the Euler–Lagrange ODE (f: the Hafner theorem in 2-D, condition 4 in 3-D, with
        the solve's constants k̂) halfway between the nodes, where collocation does not impose it; relative to L
        (positions) and in radians (directions). It scales as h^(d+1) and says where to refine."""
        raw, constants = self._last
        tau = self.scheme.tau
        test = np.append(0.5 * (tau[:-1] + tau[1:]), 0.5 * (tau[-1] + 1.0))
        h = np.diff(self.mesh)
        sigma = (self.mesh[:-1, None] + h[:, None] * test[None, :]).ravel()
        values, slopes = self._sample(raw, sigma)
        rho = self.profile.evaluate(self.problem.length * sigma)[0] / self.scale.stiffness
        n, split = len(sigma), 2 if self.planar else 3
        a, b = (np.broadcast_to(part, (n, len(part))) for part in (constants[:split], constants[split:]))
        rhs = eq.pointwise(eq.planar_el_rhs if self.planar else eq.spatial_el_rhs, values.T, rho, a, b)
        defect = np.abs(slopes - rhs.T)
        return h * defect.max(axis=0).reshape(len(h), len(test)).max(axis=1)

    def certificate_grid(self) -> np.ndarray:
        """σ = s/L where the certificate compares the collocation curve with its re-integration: d + 2 equally
        spaced points on every mesh interval (its edges included), whatever ``output.samples`` is."""
        t = np.linspace(0.0, 1.0, self.scheme.degree + 2)[:-1]
        h = np.diff(self.mesh)
        return np.append((self.mesh[:-1, None] + h[:, None] * t[None, :]).ravel(), 1.0)

    def _collocation_points(self, raw: _Raw) -> np.ndarray:
        N, d = self.layout.N, self.scheme.degree
        return raw.X.reshape(self.model.nx, N, d + 1)[:, :, 1:].reshape(self.model.nx, N * d)

    def _planar_fields(self, raw: _Raw) -> dict:
        pr, sc = self.problem, self.scale
        L, d = pr.length, self.scheme.degree
        s = np.linspace(0.0, L, pr.output["samples"])
        values, slopes, second = self._sample(raw, s / L, derivatives=2)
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
            mesh = raw.mesh_states(d)
            n = mesh.shape[1]
            c_hat = float(np.mean(raw.lam_continuity[0] - eq.pointwise(eq.planar_moment, mesh[1:3].T,
                                                                       np.broadcast_to(a_hat, (n, 2)),
                                                                       np.zeros(n)).ravel()))
        a, c = a_hat * sc.stiffness / L ** 2, c_hat * sc.stiffness / L
        # Euler–Lagrange residual at the collocation points (where the NLP imposes its equations)
        pts = self._collocation_points(raw)
        n = pts.shape[1]
        predicted = eq.pointwise(eq.planar_moment, pts[1:3].T, np.broadcast_to(a_hat, (n, 2)),
                                 np.full(n, c_hat)).ravel()
        moment = predicted if pr.solver["mode"] == "stationary" else self.rho_points * raw.U[0]
        el_res = float(np.max(np.abs(moment - predicted)) / max(np.max(np.abs(moment)), 1e-300))
        tangent = np.column_stack([np.cos(theta), np.sin(theta)])
        lam = eq.pointwise(eq.planar_lambda, rho_s, curvature, np.broadcast_to(a, (len(s), 2)), tangent).ravel()
        sigma = self.certificate_grid()
        at = self._sample(raw, sigma, derivatives=0)[0]
        cert = planar_certificate(pr, self.profile, a, c, L * sigma, at[0], at[1:3].T * L)
        turning = (raw.xe[0] - raw.X[0, 0]) / (2 * math.pi) if pr.closed else None
        self._last = (raw, np.array([a_hat[0], a_hat[1], c_hat]))
        # the paper's connections: the pendulum theorem on the tangent angle, Hafner's inflection line
        pendulum = connections.pendulum_residual(rho_s, drho_s, theta, curvature, second[0] / L ** 2, a, L)
        sigma_inflection = connections.inflection_points(s / L, curvature,
                                                         lambda q: self._sample(raw, q, derivatives=1)[1][0])
        inflections = self._sample(raw, sigma_inflection, derivatives=0)[0][1:3].T * L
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
        values, slopes, second = self._sample(raw, s / L, derivatives=2)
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
            lam, mesh = raw.lam_continuity, raw.mesh_states(d)
            a_hat = np.mean(lam[0:3], axis=1)
            b_all = np.cross(mesh[0:3].T, lam[0:3].T) + np.cross(mesh[3:6].T, lam[3:6].T)
            if framed:
                b_all += np.cross(mesh[6:9].T, lam[6:9].T)
            b_hat = np.mean(b_all, axis=0)
        a, b = a_hat * sc.stiffness / L ** 2, b_hat * sc.stiffness / L
        mu = float(eq.spatial_mu(position[0], tangent[0], a, b))
        # Euler–Lagrange residual (condition 3: ϱω = a×γ + b − μT) at the collocation points
        pts = self._collocation_points(raw)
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
        cert = spatial_certificate(pr, self.profile, a, b, L * sigma, self._sample(raw, sigma, derivatives=0)[0][0:3].T * L,
                                   tangent[0], u0)
        kappa_max = float(np.max(k2))
        cert["necessary_condition"] = necessary_condition_check(rho_s, position, tangent, dtangent, a, b, mu)
        if framed:
            w_end = np.array([0.0, 1.0, 0.0]) if pr.closed else np.asarray(pr.ends["end"]["normal"])
            t_end = tangent[0] if pr.closed else np.asarray(pr.ends["end"]["tangent"])
            holonomy = holonomy_angle(raw.xe[6:9], w_end, t_end)
        else:
            holonomy = cert["holonomy"]
        self._last = (raw, np.concatenate([a_hat, b_hat]))
        filament = connections.filament_motion(s, position, tangent, dtangent, rho_s, drho_s, L)
        return {"s": s, "position": position, "tangent": tangent, "curvature": curvature, "stiffness": rho_s,
                "multipliers": {"a": a, "b": b, "mu": mu, "Lambda": lam_s}, "certificate": cert,
                "residuals": {"euler_lagrange": el_res,
                              "equiv1": float(np.max(np.linalg.norm(equiv1, axis=1)) / scale_force),
                              "mu_drift": cert["mu_drift"], "filament_rigidity": filament.pop("residual")},
                "turning_number": None, "holonomy": holonomy, "kappa_max": kappa_max,
                "connections": {"filament": {**filament, "c2": connections.C2,
                                             "velocity": "−ϱ T×T' − c₂ϱ'T, fitted modulo T by ω×x + v"}}}

    def _assemble(self, f: dict, converged: bool, status_ipopt: str, stats: dict, solve_seconds: float,
                  certify_seconds: float) -> Solution:
        pr = self.problem
        tol = pr.solver["tol"]
        cert = f["certificate"]
        numbers = [f["position"], f["curvature"], f["energy"]] + [np.ravel(v) for v in f["multipliers"].values()]
        finite = all(np.all(np.isfinite(np.asarray(v, dtype=float))) for v in numbers)
        mu_ok = cert.get("mu_drift", 0.0) <= tol
        cert_ok = finite and cert["deviation"] <= tol and cert["closure"] <= tol and mu_ok
        if status_ipopt == TIME_LIMIT:
            status = "not_converged"
            message = (f"stopped at the time limit (solver.time_limit = {stats['time_limit']:g} s) after "
                       f"{stats.get('iter_count')} Ipopt iterations on {self.layout.N} intervals: the result is not "
                       "a solution. Raise solver.time_limit (--time-limit), or ask for less: a coarser first mesh "
                       "(solver.accuracy = \"draft\"), a looser solver.tol, a closer initial guess.")
        elif not converged or not finite:
            status = "not_converged"
            message = (f"Ipopt stopped with {status_ipopt} after {stats.get('iter_count')} iterations: the result is "
                       f"not a solution. {failure_advice(pr)}")
        elif not cert_ok:
            status = "not_certified"
            worst = max(cert["gaps"], key=cert["gaps"].get) if cert["gaps"] else "-"
            advice = []
            if max(cert["deviation"], cert["closure"]) > 10 * CERTIFIABLE_TOL:
                advice.append("Increase solver.intervals or solver.degree, or loosen solver.tol")
            if tol < CERTIFIABLE_TOL:
                advice.append(f"solver.tol = {tol:g} is below the ≈{CERTIFIABLE_TOL:g} that double precision and "
                              f"the certificate can verify: use tol ≥ {CERTIFIABLE_TOL:g}")
            advice = ". ".join(advice)
            message = (f"Ipopt converged but the certificate failed: re-integration deviation "
                       f"{cert['deviation']:.3g}·L, end-condition gap {cert['closure']:.3g} ({worst})"
                       + (f", μ drift {cert['mu_drift']:.3g}" if "mu_drift" in cert else "")
                       + f" (tolerance {tol:g}). {advice}.")
        else:
            status = "solved"
            message = (f"converged ({status_ipopt}) and certified: re-integration deviation {cert['deviation']:.2e}·L, "
                       f"end-condition gap {cert['closure']:.2e} (tolerance {tol:g})")
        turning = None
        if f["turning_number"] is not None and math.isfinite(f["turning_number"]):
            turning = int(round(f["turning_number"]))
        multipliers = {k: (_clean(v) if np.ndim(v) else _num(v)) for k, v in f["multipliers"].items()}
        residuals = {**{k: None if v is None else _num(v) for k, v in f["residuals"].items()},
                     "reintegration": _num(cert["deviation"]), "closure": _num(cert["closure"])}
        cert_out = _finite({**cert, "tolerance": tol, "passed": bool(cert_ok), "certify_seconds": certify_seconds})
        return Solution(
            status=status, message=message, name=pr.name, dimension=pr.dimension, closed=pr.closed,
            length=pr.length, s=_clean(f["s"]), position=_clean(f["position"]), tangent=_clean(f["tangent"]),
            curvature=_clean(f["curvature"]), stiffness=_clean(f["stiffness"]), energy=_num(f["energy"]),
            turning_number=turning, holonomy=None if f["holonomy"] is None else _num(f["holonomy"]),
            ends_turning=self.model.ends_turning,
            multipliers=multipliers, residuals=residuals, certificate=cert_out,
            connections=_finite(f["connections"]),
            solver={"mode": pr.solver["mode"], "scheme": pr.solver["scheme"], "intervals": self.layout.N,
                    "degree": pr.solver["degree"], "tol": tol, "iterations": int(stats.get("iter_count", -1)),
                    "ipopt_status": status_ipopt, "build_seconds": self._build_reported,
                    "solve_seconds": solve_seconds, "reused_build": self._solves > 1,
                    "solver_cache": self.cache_info["source"]},
            problem=pr.to_dict())

    # ------------------------------------------------------------------ second variation
    def kkt(self) -> "KKT | None":
        """The KKT data of the energy-minimisation NLP at the last converged solution (None before one): the
        ``minimize`` transcription of this problem on this mesh — whose objective is the bending energy — at
        the solved curve, with its exact sparse Hessian of the Lagrangian and constraint Jacobian
        (:mod:`ocp_elastica.stability` reduces them). In ``stationary`` mode the controls are the curvature
        that the Euler–Lagrange equation gives at the collocation points and the multipliers are fitted by
        least squares (:func:`ocp_elastica.stability.kkt_point`)."""
        from .stability import kkt_point

        if self._warm is None:
            return None
        pr = self.problem
        stationary = pr.solver["mode"] == "stationary"
        problem = pr.replace(solver__mode="minimize") if stationary else pr
        raw = self._raw(self._warm)
        model = self._make_model(problem, None, (raw.X[:, 0], raw.xe))
        nlp, layout, _, derivatives = transcribe(model, self.scheme, self.mesh, minimize=True)
        U = raw.U
        if stationary:
            pts = self._collocation_points(raw)
            n = pts.shape[1]
            if self.planar:
                U = (eq.pointwise(eq.planar_moment, pts[1:3].T, np.broadcast_to(raw.G[0:2], (n, 2)),
                                  np.full(n, raw.G[2])).ravel() / self.rho_points)[None, :]
            else:
                a, b = (np.asarray(v, dtype=float).ravel()
                        for v in spatial_constants(ca.DM(raw.G), self.model.rotation_gauge))
                omega = eq.pointwise(eq.spatial_omega, pts[0:3].T, pts[3:6].T, np.broadcast_to(a, (n, 3)),
                                     np.broadcast_to(b, (n, 3)), self.rho_points)
                if model.nu == 2:  # ω = −κ₁ T×U + κ₂ U (parallel_frame_omega)
                    U = np.vstack([-np.sum(omega * np.cross(pts[3:6].T, pts[6:9].T), axis=1),
                                   np.sum(omega * pts[6:9].T, axis=1)])
                else:
                    U = omega.T
        w = layout.join_w(raw.X, raw.xe, U, np.zeros(0))
        p = np.concatenate([self.rho_points, model.boundary_params])
        return kkt_point(nlp, layout, derivatives, w, p, model, self.scheme, self.mesh,
                         self.scale, self.problem.closed)


def failure_advice(problem: Problem) -> str:
    """What to try after Ipopt did not converge, fitted to the run: another guess, more intervals; a
    ``minimize`` run to get a starting curve only for a stationary run; the trefoil guess for a closed space
    curve with a holonomy near π started from another shape."""
    advice = "Try another initial guess ([initial] shape, or a previous solution file)"
    h = problem.curve["holonomy"]
    if problem.closed and h is not None and abs(h - math.pi) < 0.5 and problem.initial["shape"] != "torus_knot":
        advice += ("; for a holonomy near π, [initial] shape = \"torus_knot\" (a trefoil) reaches it where a tilted "
                   "circle does not")
    advice += ", or more intervals"
    if problem.solver["mode"] == "stationary":
        advice += ", or solver.mode = \"minimize\" to get a starting curve (then shape = \"file\")"
    return advice + "."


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


def uniform_mesh(intervals: int) -> np.ndarray:
    """Edges of ``intervals`` equal intervals of [0, 1]."""
    return np.linspace(0.0, 1.0, intervals + 1)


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
