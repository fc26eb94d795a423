"""Planar elastic curves (R²): states (θ, x, y), signed curvature κ with T' = κJT, constants (a, c) of the
Hafner theorem, ϱκ = −⟨Ja, γ⟩ + c."""

from __future__ import annotations

import math
from typing import Callable

import casadi as ca
import numpy as np

from .. import connections, equations as eq
from ..certificate import planar_certificate
from ..integrate import certificate_tolerance
from ..guesses import Guess, fit_planar_constants, perturbed_angle, planar_guess
from ..models import Model, planar_model
from ..scaling import Scaling
from ..problem import Problem
from ..stiffness import Profile
from ..trajectory import Trajectory
from . import layouts
from .base import GeometryBase
from .shooting import ShootingSetup


def _shooting_setup(problem: Problem, profile: Profile, scale: Scaling) -> ShootingSetup:
    """The planar shooting problem of the baselines (:mod:`ocp_elastica.baseline`'s docstring)."""
    L, rs = scale.length, scale.stiffness
    guess = planar_guess(problem, profile)
    rho_guess, _ = profile.evaluate(guess.s)
    a1, a2, c = guess.constants if guess.constants is not None else fit_planar_constants(guess, rho_guess)
    a, c = np.array([a1, a2]) * L * L / rs, c * L / rs
    rhs = eq.planar_el_rhs_packed
    kappa2 = lambda dx: dx[0] ** 2  # noqa: E731  (θ' = κ̂)

    def physical(k: np.ndarray, theta0: float) -> dict:
        return {"a": [float(v) * rs / L ** 2 for v in k[0:2]], "c": float(k[2]) * rs / L, "theta0": float(theta0)}

    if problem.closed:
        turning = problem.curve["turning_number"]
        if problem.stiffness["profile"] == "constant" and turning == 0:
            # start at an inflection point (c = 0): the guess's first one, rotated to θ = 0 there (a ↦ R(−θ)a)
            i = int(np.argmax(np.sign(guess.curvature[1:]) != np.sign(guess.curvature[0]))) + 1
            phi = -guess.theta[i]
            z0 = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]]) @ a
            k = lambda z: ca.vertcat(z, 0)  # noqa: E731
        else:
            z0, k = np.append(a, c), (lambda z: z)
        return ShootingSetup(3, 3, rhs, kappa2, z0, k, lambda z: ca.DM.zeros(3),
                             lambda xe, z: ca.vertcat(xe[0] - 2 * math.pi * turning, xe[1], xe[2]),
                             lambda z: physical(np.append(z, 0.0)[:3], 0.0))  # (a₁, a₂, c) or (a₁, a₂, 0)

    start, end = problem.ends["start"], problem.ends["end"]
    if start["position"] is None:
        raise NotImplementedError("RK4 shooting of open planar curves needs a given start position")
    free_start = start["tangent"] is None
    fixed_theta0 = None if free_start else math.atan2(start["tangent"][1], start["tangent"][0])
    z0 = np.append(a, c) if not free_start else np.append(np.append(a, c), guess.theta[0])

    def x0(z):
        return ca.vertcat(z[3] if free_start else fixed_theta0, start["position"][0] / L, start["position"][1] / L)

    def residual(xe, z):
        rows = []
        if end["position"] is not None:
            rows += [xe[1] - end["position"][0] / L, xe[2] - end["position"][1] / L]
        else:
            rows += [z[0], z[1]]  # free end position: no force, a = 0
        if end["tangent"] is not None:
            target = math.atan2(end["tangent"][1], end["tangent"][0])
            target += 2 * math.pi * round((guess.theta[-1] - target) / (2 * math.pi))  # the guess's branch
            rows.append(xe[0] - target)
        else:
            rows.append(eq.planar_moment(xe[1:3], z[0:2], z[2]))  # free end tangent: ϱκ = 0
        if free_start:
            rows.append(eq.planar_moment(x0(z)[1:3], z[0:2], z[2]))
        return ca.vertcat(*rows)

    return ShootingSetup(3, 3, rhs, kappa2, z0, lambda z: z[0:3], x0, residual,
                         lambda z: physical(z, z[3] if free_start else fixed_theta0))


class Planar(GeometryBase):
    """The planar geometry (see :class:`~ocp_elastica.curves.Geometry`)."""

    dimension = 2
    closed_shapes = ("circle", "figure_eight")  # the shipped closed initial shapes of this dimension
    perturbation_columns = 1  # a perturbation turns the tangent angle θ
    perturbed = staticmethod(perturbed_angle)
    el_states = 3
    position = slice(1, 3)
    # constraint multipliers start at zero, not at Ipopt's least-squares estimate: that estimate costs a factorisation
    # of its own and, from the shipped guesses, an iteration more (3 → 2 on the paper's closed planar curves)
    ipopt_options = {"mu_strategy": "monotone", "constr_mult_init_max": 0.0}
    descent = False  # planar minimize solves take a few Ipopt iterations from the shipped guesses
    el_rhs = staticmethod(eq.planar_el_rhs_packed)
    conventions = layouts.PLANAR.conventions

    @staticmethod
    def curve(values: np.ndarray, slopes: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position (n × 2), tangent (n × 2), signed curvature κ (n)) from the scaled states (θ, x̂, ŷ) and
        their σ-derivatives (nx × n) of a curve of length L."""
        theta = values[0]
        return values[1:3].T * length, np.column_stack([np.cos(theta), np.sin(theta)]), slopes[0] / length

    @staticmethod
    def arc_multiplier(rho: np.ndarray, curvature: np.ndarray, a: np.ndarray, tangent: np.ndarray) -> np.ndarray:
        """Λ (n) at n points from ϱ, the signed κ, the constant a and T (physical units; Hafner theorem)."""
        return eq.pointwise(eq.planar_lambda, rho, curvature, np.broadcast_to(a, (len(rho), 2)), tangent).ravel()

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
        return planar_model(problem, scale, end_angle_guess=end_angle, mode=self.mode)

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
        k = (guess.constants if guess.constants is not None
             else fit_planar_constants(guess, solver.profile.evaluate(guess.s)[0]))
        return np.array([k[0] * L * L / rs, k[1] * L * L / rs, k[2] * L / rs])

    @staticmethod
    def constants_from_globals(solver, raw: Trajectory) -> tuple[np.ndarray, float]:
        """(â, ĉ), scaled: the stationary model's decision variables."""
        return raw.G[0:2], float(raw.G[2])

    @staticmethod
    def constants_from_multipliers(solver, raw: Trajectory) -> tuple[np.ndarray, float]:
        """(â, ĉ), scaled, from the multipliers λ of the continuity constraints (Ipopt's Lagrangian f + λᵀg),
        which are minus the costates p = (p_θ, p_γ) of H = ½ϱκ² + p_θκ + ⟨p_γ, T⟩ at the mesh points: H minimal
        in κ gives ϱκ = −p_θ = λ_θ, and p_γ' = 0, p_θ' = ⟨p_γ, JT⟩ match the Hafner theorem with
        a = p_γ = −λ_γ."""
        a_hat = -np.mean(raw.lam_continuity[1:3, :], axis=1)
        mesh = raw.mesh_states()
        n = mesh.shape[1]
        return a_hat, float(np.mean(raw.lam_continuity[0] - eq.pointwise(eq.planar_moment, mesh[1:3].T,
                                                                        np.broadcast_to(a_hat, (n, 2)),
                                                                        np.zeros(n)).ravel()))

    @staticmethod
    def _predicted_moment(raw: Trajectory, a_hat: np.ndarray, c_hat: float) -> np.ndarray:
        """ϱ̂κ̂ = −⟨Jâ, γ̂⟩ + ĉ (Hafner theorem) at the collocation points."""
        pts = raw.collocation_states()
        n = pts.shape[1]
        return eq.pointwise(eq.planar_moment, pts[1:3].T, np.broadcast_to(a_hat, (n, 2)), np.full(n, c_hat)).ravel()

    @staticmethod
    def control_moment(solver, raw: Trajectory) -> np.ndarray:
        """ϱ̂κ̂ of the minimize model's controls at the collocation points."""
        return solver.rho_points * raw.U[0]

    def _el_residual(self, solver, raw: Trajectory, a_hat: np.ndarray, c_hat: float) -> float:
        """Euler–Lagrange residual at the collocation points (where the NLP imposes its equations), relative."""
        predicted = self._predicted_moment(raw, a_hat, c_hat)
        moment = self.mode.moment(self, solver, raw, predicted)
        return float(np.max(np.abs(moment - predicted)) / max(np.max(np.abs(moment)), 1e-300))

    def el_controls(self, solver, raw: Trajectory) -> np.ndarray:
        """κ̂ at the collocation points from the Euler–Lagrange equation ϱ̂κ̂ = −⟨Jâ, γ̂⟩ + ĉ (Hafner theorem)
        with the trajectory's constants."""
        moment = self._predicted_moment(raw, *self.constants(solver, raw))
        return (moment / solver.rho_points)[None, :]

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
        a_hat, c_hat = self.constants(solver, raw)
        a, c = a_hat * sc.stiffness / L ** 2, c_hat * sc.stiffness / L
        k_hat = np.array([a_hat[0], a_hat[1], c_hat])
        # every field from the superconvergent reconstruction (κ from the Hafner theorem itself), not the polynomials:
        # on the certificate grid chained from the mesh points, at the samples its dense output (Hermite, degree 11)
        sigma, at, at_slopes = raw.certificate_states(self.el_rhs, k_hat, *solver.stiffness_data)
        values, slopes = raw.dense(s / L, self.el_rhs, k_hat, *solver.stiffness_data)
        position, tangent, curvature = self.curve(values, slopes, L)
        rho_s, drho_s = solver.profile.evaluate(s)
        lam = eq.pointwise(eq.planar_lambda, rho_s, curvature, np.broadcast_to(a, (len(s), 2)), tangent).ravel()
        at_curve = self.curve(at, at_slopes, L)
        at_rho = solver.profile.evaluate(L * sigma)[0]
        at_lam = eq.pointwise(eq.planar_lambda, at_rho, at_curve[2], np.broadcast_to(a, (len(sigma), 2)),
                              at_curve[1]).ravel()
        cert = planar_certificate(pr, solver.profile, a, c, L * sigma, at[0], at_curve[0], at_curve[2], at_lam,
                                  certificate_tolerance(pr.solver["tol"]), rho=at_rho, rho_ref=sc.stiffness,
                                  ends_turning=solver.model.ends_turning)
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

    bvp_fixes_mu = False  # solve_bvp poses the plane curve as it is

    @staticmethod
    def certificate_from_origin(problem: Problem, profile: Profile, constants: dict, s: np.ndarray):
        """The certificate of the curve re-integrated from γ(0) = 0 at the angle ``constants["theta0"]`` (default
        0) with the constants {a, c} (physical units) at ``s`` (its gaps are the end conditions')."""
        theta0 = float(constants.get("theta0", 0.0))
        return planar_certificate(problem, profile, np.asarray(constants["a"], dtype=float), float(constants["c"]),
                                  s, np.full(len(s), theta0), np.zeros((len(s), 2)))

    @staticmethod
    def known_solution(problem: Problem) -> str | None:
        """The closed form this problem has, for the bench's reference (NOTES.md, "Known exact solutions"):
        "constant_moment" (closed, ϱ a sinusoid), "figure_eight" (closed, turning number 0, constant ϱ), else
        None."""
        if problem.closed and problem.stiffness["profile"] == "sinusoid":
            return "constant_moment"
        if problem.closed and problem.curve["turning_number"] == 0 and problem.stiffness["profile"] == "constant":
            return "figure_eight"
        return None

    shooting_setup = staticmethod(_shooting_setup)

    @staticmethod
    def bvp_setup(setup: ShootingSetup, scale: Scaling, mu: float | None) -> tuple[int, Callable, Callable]:
        """(states, boundary rows (y(0), y(1), p) ↦ g, branch y(1) ↦ (> 0)) of the solve_bvp baseline: the
        shooting set-up's start state, B̂(0) = 0 and its end rows; ``mu`` is not used in the plane."""
        nx = setup.nx

        def rows(ya, yb, p):
            return ca.vertcat(ya[:nx] - setup.x0(p), ya[nx], setup.residual(yb[:nx], p))

        return nx, rows, lambda y_end: np.asarray(ca.DM(setup.branch(ca.DM(y_end)))).ravel()
