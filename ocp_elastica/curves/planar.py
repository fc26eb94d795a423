"""Planar elastic curves (R²): states (θ, x, y), signed curvature κ with T' = κJT, constants (a, c) of the
Hafner theorem, ϱκ = −⟨Ja, γ⟩ + c."""

from __future__ import annotations

import math

import numpy as np

from .. import connections, equations as eq
from ..certificate import planar_certificate
from ..guesses import Guess, fit_planar_constants, planar_guess
from ..models import Model, planar_model
from ..scaling import Scaling
from ..problem import Problem
from ..stiffness import Profile
from ..trajectory import Trajectory


class Planar:
    """The planar geometry (see :class:`~ocp_elastica.curves.Geometry`)."""

    dimension = 2
    el_states = 3
    position = slice(1, 3)
    ipopt_options = {"mu_strategy": "monotone"}
    el_rhs = staticmethod(eq.planar_el_rhs_packed)
    conventions = ("arc length s; T = γ'; planar: T' = κ JT (J = +90° rotation), ϱκ = −⟨Ja, γ⟩ + c, "
                   "Λ = ½ϱκ² − ⟨a, T⟩; B = ½∫ϱ|T'|² ds")

    @staticmethod
    def curve(values: np.ndarray, slopes: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position (n × 2), tangent (n × 2), signed curvature κ (n)) from the scaled states (θ, x̂, ŷ) and
        their σ-derivatives (nx × n) of a curve of length L."""
        theta = values[0]
        return values[1:3].T * length, np.column_stack([np.cos(theta), np.sin(theta)]), slopes[0] / length

    @staticmethod
    def el_starts(raw: Trajectory) -> np.ndarray:
        """The Euler–Lagrange states (θ, x̂, ŷ) at the intervals' left edges (3 × N): the model's own."""
        return raw.interval_starts()

    def guess(self, problem: Problem, profile: Profile) -> Guess:
        return planar_guess(problem, profile)

    def orient(self, solver) -> tuple[Guess, None]:
        return solver.guess, None

    def model(self, problem: Problem, scale: Scaling, guess: Guess, ends: tuple | None, rotation: None) -> Model:
        end_angle = float(ends[1][0]) if ends is not None else float(guess.theta[-1])
        return planar_model(problem, scale, end_angle_guess=end_angle)

    def initial_point(self, solver) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        L, guess, grid = solver.problem.length, solver.guess, solver.grid
        states, _ = guess.at(np.append(L * grid.nodes, L))
        states = states / np.array([[1.0], [L], [L]])
        _, kappa = guess.at(L * grid.collocation_points)
        controls = (kappa * L)[None, :] if solver.model.nu else np.zeros((0, solver.layout.n_points))
        return states, controls, self._constants_guess(solver) if solver.model.ng else np.zeros(0)

    @staticmethod
    def _constants_guess(solver) -> np.ndarray:
        """The guess's (â₁, â₂, ĉ), scaled: its own constants, else fitted to it."""
        L, rs, guess = solver.problem.length, solver.scale.stiffness, solver.guess
        rho, _ = solver.profile.evaluate(guess.s)
        k = guess.constants if guess.constants is not None else fit_planar_constants(guess, rho)
        return np.array([k[0] * L * L / rs, k[1] * L * L / rs, k[2] * L / rs])

    @staticmethod
    def _constants(solver, raw: Trajectory) -> tuple[np.ndarray, float]:
        """(â, ĉ), scaled. Stationary mode has them as decision variables. In minimize mode they come from the
        multipliers λ of the continuity constraints (Ipopt's Lagrangian f + λᵀg), which are minus the costates
        p = (p_θ, p_γ) of H = ½ϱκ² + p_θκ + ⟨p_γ, T⟩ at the mesh points: H minimal in κ gives ϱκ = −p_θ = λ_θ, and
        p_γ' = 0, p_θ' = ⟨p_γ, JT⟩ match the Hafner theorem with a = p_γ = −λ_γ."""
        if solver.problem.solver["mode"] == "stationary":
            return raw.G[0:2], float(raw.G[2])
        a_hat = -np.mean(raw.lam_continuity[1:3, :], axis=1)
        mesh = raw.mesh_states()
        n = mesh.shape[1]
        return a_hat, float(np.mean(raw.lam_continuity[0] - eq.pointwise(eq.planar_moment, mesh[1:3].T,
                                                                        np.broadcast_to(a_hat, (n, 2)),
                                                                        np.zeros(n)).ravel()))

    @staticmethod
    def _el_residual(solver, raw: Trajectory, a_hat: np.ndarray, c_hat: float) -> float:
        """Euler–Lagrange residual at the collocation points (where the NLP imposes its equations), relative."""
        pts = raw.collocation_states()
        n = pts.shape[1]
        predicted = eq.pointwise(eq.planar_moment, pts[1:3].T, np.broadcast_to(a_hat, (n, 2)),
                                 np.full(n, c_hat)).ravel()
        moment = predicted if solver.problem.solver["mode"] == "stationary" else solver.rho_points * raw.U[0]
        return float(np.max(np.abs(moment - predicted)) / max(np.max(np.abs(moment)), 1e-300))

    def energy_controls(self, solver, raw: Trajectory, model: Model) -> np.ndarray:
        """The energy (minimize) model's controls κ̂ at the collocation points of a solved trajectory: its own in
        minimize mode, else the curvature of the Euler–Lagrange equation ϱ̂κ̂ = −⟨Jâ, γ̂⟩ + ĉ (Hafner theorem)."""
        if solver.problem.solver["mode"] == "minimize":
            return raw.U
        pts = raw.collocation_states()
        n = pts.shape[1]
        a_hat, c_hat = self._constants(solver, raw)
        moment = eq.pointwise(eq.planar_moment, pts[1:3].T, np.broadcast_to(a_hat, (n, 2)), np.full(n, c_hat))
        return (moment.ravel() / solver.rho_points)[None, :]

    tangent_states = (0,)  # θ: the state whose variation δθ measures a variation of the tangent

    @staticmethod
    def rigid_motions(problem: Problem, states: np.ndarray, controls: np.ndarray) -> list[tuple]:
        """The infinitesimal rigid motions of the plane as (name, δstates, δcontrols) at the given nodes:
        translations along e₁, e₂ and the rotation about e₃ (δθ = 1, δγ = Jγ)."""
        out = []
        for i in range(2):
            t = np.zeros_like(states)
            t[1 + i] = 1.0
            out.append((f"translation e{i + 1}", t, np.zeros_like(controls)))
        r = np.zeros_like(states)
        r[0], r[1], r[2] = 1.0, -states[2], states[1]
        out.append(("rotation e3", r, np.zeros_like(controls)))
        return out

    def fields(self, solver, raw: Trajectory) -> dict:
        pr, sc = solver.problem, solver.scale
        L = pr.length
        s = np.linspace(0.0, L, pr.output["samples"])
        polynomial = raw.states(s / L, derivatives=2)  # the pendulum check reads the polynomials themselves
        a_hat, c_hat = self._constants(solver, raw)
        a, c = a_hat * sc.stiffness / L ** 2, c_hat * sc.stiffness / L
        k_hat = np.array([a_hat[0], a_hat[1], c_hat])
        # every field from the superconvergent reconstruction (κ from the Hafner theorem itself), not the polynomials
        values, slopes = raw.reconstructed(s / L, self.el_rhs, k_hat, *solver.stiffness_data)
        theta = values[0]
        position, tangent, curvature = self.curve(values, slopes, L)
        rho_s, drho_s = solver.profile.evaluate(s)
        lam = eq.pointwise(eq.planar_lambda, rho_s, curvature, np.broadcast_to(a, (len(s), 2)), tangent).ravel()
        sigma = solver.grid.certificate_grid()
        at, at_slopes = raw.reconstructed(sigma, self.el_rhs, k_hat, *solver.stiffness_data)
        at_curve = self.curve(at, at_slopes, L)
        at_lam = eq.pointwise(eq.planar_lambda, solver.profile.evaluate(L * sigma)[0], at_curve[2],
                              np.broadcast_to(a, (len(sigma), 2)), at_curve[1]).ravel()
        cert = planar_certificate(pr, solver.profile, a, c, L * sigma, at[0], at_curve[0], at_curve[2], at_lam)
        turning = (raw.xe[0] - raw.X[0, 0]) / (2 * math.pi) if pr.closed else None
        # the paper's connections: the pendulum theorem on the tangent angle, Hafner's inflection line
        pendulum = connections.pendulum_residual(rho_s, drho_s, polynomial[0][0], polynomial[1][0] / L,
                                                 polynomial[2][0] / L ** 2, a, L)
        sigma_inflection = connections.inflection_points(s / L, curvature,
                                                         lambda q: raw.states(q, derivatives=1)[1][0])
        inflections = raw.states(sigma_inflection, derivatives=0)[0][1:3].T * L
        line = connections.inflection_line_distance(inflections, a, c, L, sc.stiffness)
        return {"s": s, "position": position, "tangent": tangent, "curvature": curvature, "stiffness": rho_s,
                "multipliers": {"a": a, "c": c, "Lambda": lam}, "certificate": cert,
                "residuals": {"euler_lagrange": self._el_residual(solver, raw, a_hat, c_hat), "pendulum": pendulum,
                              "inflection_line": line},
                "turning_number": turning, "holonomy": None,
                "scaled_constants": k_hat,
                "connections": {"pendulum": {"q": float(np.linalg.norm(a)), "phi": float(math.atan2(a[1], a[0])),
                                             "equation": "θ'' = −(q/ϱ) sin(θ − φ) − (ϱ'/ϱ)θ'"},
                                "inflection_points": {"s": (L * sigma_inflection).tolist(),
                                                      "position": inflections.tolist(),
                                                      "line": "⟨Ja, x⟩ = c"}}}

    @staticmethod
    def start(sol) -> tuple[np.ndarray, np.ndarray]:
        """(constants (a₁, a₂, c), start state (θ, x, y)) of a solution, physical units, for :meth:`el_rhs`."""
        m, p0, t0 = sol.multipliers, np.asarray(sol.position[0]), np.asarray(sol.tangent[0])
        return np.array([*m["a"], m["c"]]), np.array([math.atan2(t0[1], t0[0]), *p0])

    def shooting_setup(self, problem: Problem, profile: Profile, scale: Scaling):
        from ..baseline import planar_setup
        return planar_setup(problem, profile, scale)


PLANAR = Planar()
