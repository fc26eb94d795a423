"""Spatial elastic curves (R³): states (γ, T) and, with a prescribed holonomy, a parallel normal U; constants
(a, b) of condition 4 of the equivalence theorem, ϱγ'' = (a×γ + b)×γ'."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np

from .. import connections, equations as eq
from ..certificate import holonomy_angle, necessary_condition_check, spatial_certificate
from ..guesses import SpatialGuess, fit_spatial_constants, spatial_guess
from ..models import Model, spatial_constants, spatial_model
from ..scaling import Scaling
from ..problem import Problem
from ..stiffness import Profile
from ..trajectory import Trajectory
from .frames import parallel_frame, perpendicular

E2 = np.array([0.0, 1.0, 0.0])


def _framed(problem: Problem) -> bool:
    """Whether the model carries a parallel normal U (a prescribed holonomy)."""
    return problem.curve["holonomy"] is not None


class Spatial:
    """The spatial geometry (see :class:`~ocp_elastica.curves.Geometry`)."""

    dimension = 3
    el_states = 9
    position = slice(0, 3)
    # the adaptive barrier update with the probing oracle converges on every shipped space-curve problem, the
    # monotone one stalls on some (docs/design-measurements.md)
    ipopt_options = {"mu_strategy": "adaptive", "mu_oracle": "probing"}
    el_rhs = staticmethod(eq.spatial_el_rhs_packed)
    conventions = ("arc length s; T = γ'; space: ϱγ'' = (a×γ + b)×γ' (condition 4), μ = ⟨a×γ + b, T⟩, "
                   "ϱ T×T' = a×γ + b − μT, Λ = ½ϱ|T'|² + ⟨a, T⟩; curvature (κ₁, κ₂) = (−⟨T', U⟩, −⟨T', T×U⟩) in a "
                   "parallel frame U; B = ½∫ϱ|T'|² ds")

    @staticmethod
    def curve(values: np.ndarray, slopes: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position (n × 3), tangent (n × 3), curvature vector T' (n × 3)) from the scaled states (γ̂, T[, U])
        and their σ-derivatives (nx × n) of a curve of length L."""
        return values[0:3].T * length, values[3:6].T, slopes[3:6].T / length

    def guess(self, problem: Problem, profile: Profile) -> SpatialGuess:
        return spatial_guess(problem, profile)

    def orient(self, solver) -> tuple[SpatialGuess, str | None]:
        """A closed stationary guess rotated about e₁ so that its fitted constants satisfy the stationary gauge
        (a new guess), with the gauge: a₂ = 0 when a has a component off the e₁ axis, else b₂ = 0. Other
        problems keep the guess and have no rotation gauge."""
        pr, g = solver.problem, solver.guess
        if not (pr.closed and pr.solver["mode"] == "stationary"):
            return g, None
        rho, _ = solver.profile.evaluate(g.s)
        a, b = g.constants if g.constants is not None else fit_spatial_constants(g, rho)
        L, rs = pr.length, solver.scale.stiffness
        use_a = math.hypot(a[1], a[2]) * L * L / rs > 1e-6
        vec = a if use_a else b
        alpha = math.atan2(vec[1], vec[2])
        c, s = math.cos(alpha), math.sin(alpha)
        R = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        position, tangent = g.position @ R.T, g.tangent @ R.T
        rotated = dataclasses.replace(g, position=position, tangent=tangent, omega=g.omega @ R.T,
                                      normal=parallel_frame(position, tangent, E2), constants=(R @ a, R @ b))
        return rotated, "a2" if use_a else "b2"

    def model(self, problem: Problem, scale: Scaling, guess: SpatialGuess, ends: tuple | None,
              rotation: str | None) -> Model:
        tangents = ({"start": ends[0][3:6], "end": ends[1][3:6]} if ends is not None else
                    {"start": guess.tangent[0], "end": guess.tangent[-1]})
        return spatial_model(problem, scale, tangents, rotation)

    def initial_point(self, solver) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        L, guess, grid, model = solver.problem.length, solver.guess, solver.grid, solver.model
        framed = _framed(solver.problem)
        at = guess.at(np.append(L * grid.nodes, L))
        states = np.vstack([at["position"] / L, at["tangent"]] + ([at["normal"]] if framed else []))
        at_points = guess.at(L * grid.collocation_points)
        if not model.nu:
            controls = np.zeros((0, solver.layout.n_points))
        elif framed:  # curvature function in the parallel frame: κᵢ = −⟨T', Nᵢ⟩, T' = ω×T
            dt = np.cross(at_points["omega"].T, at_points["tangent"].T)
            frame = (at_points["normal"].T, np.cross(at_points["tangent"].T, at_points["normal"].T))
            controls = -np.vstack([np.sum(dt * n, axis=1) for n in frame]) * L
        else:
            controls = at_points["omega"] * L
        return states, controls, self._constants_guess(solver) if model.ng else np.zeros(0)

    @staticmethod
    def _constants_guess(solver) -> np.ndarray:
        """The guess's (â, b̂), scaled, in the layout of the model's globals (its rotation gauge)."""
        L, rs, guess = solver.problem.length, solver.scale.stiffness, solver.guess
        rho, _ = solver.profile.evaluate(guess.s)
        a, b = guess.constants if guess.constants is not None else fit_spatial_constants(guess, rho)
        a_hat, b_hat = np.asarray(a) * L * L / rs, np.asarray(b) * L / rs
        if solver.model.rotation_gauge == "a2":
            return np.concatenate([[a_hat[0], a_hat[2]], b_hat])
        if solver.model.rotation_gauge == "b2":
            return np.concatenate([a_hat, [b_hat[0], b_hat[2]]])
        return np.concatenate([a_hat, b_hat])

    @staticmethod
    def _constants(solver, raw: Trajectory) -> tuple[np.ndarray, np.ndarray]:
        """(â, b̂), scaled. Stationary mode has them as decision variables. In minimize mode, from the continuity
        multipliers λ = −p (costates): a = −p_γ = λ_γ and b = −(γ×p_γ + T×p_T + U×p_U), constant along the curve
        (Noether: translations and rotations); averaged over the mesh points."""
        if solver.problem.solver["mode"] == "stationary":
            return tuple(np.asarray(v, dtype=float).ravel()
                         for v in spatial_constants(ca.DM(raw.G), solver.model.rotation_gauge))
        lam, mesh = raw.lam_continuity, raw.mesh_states()
        b_all = np.cross(mesh[0:3].T, lam[0:3].T) + np.cross(mesh[3:6].T, lam[3:6].T)
        if _framed(solver.problem):
            b_all += np.cross(mesh[6:9].T, lam[6:9].T)
        return np.mean(lam[0:3], axis=1), np.mean(b_all, axis=0)

    @staticmethod
    def _el_residual(solver, raw: Trajectory, a_hat: np.ndarray, b_hat: np.ndarray) -> float:
        """Euler–Lagrange residual (condition 3: ϱω = a×γ + b − μT) at the collocation points, relative."""
        pts, rho = raw.collocation_states(), solver.rho_points
        n = pts.shape[1]
        predicted = rho[:, None] * eq.pointwise(eq.spatial_omega, pts[0:3].T, pts[3:6].T,
                                                np.broadcast_to(a_hat, (n, 3)), np.broadcast_to(b_hat, (n, 3)), rho)
        if solver.problem.solver["mode"] == "stationary":
            actual = predicted
        elif _framed(solver.problem):
            actual = rho[:, None] * eq.pointwise(eq.parallel_frame_omega, pts[3:6].T, pts[6:9].T, raw.U.T)
        else:
            actual = (rho * raw.U).T
        return float(np.max(np.linalg.norm(actual - predicted, axis=1)) /
                     max(np.max(np.linalg.norm(actual, axis=1)), 1e-300))

    def energy_controls(self, solver, raw: Trajectory, model: Model) -> np.ndarray:
        """The energy (minimize) model's controls at the collocation points of a solved trajectory: its own in
        minimize mode, else those of the Darboux vector of condition 3, ϱ̂ω = â×γ̂ + b̂ − μ̂T (Equiv3): the
        parallel-frame curvature (κ₁, κ₂) with ω = −κ₁ T×U + κ₂ U when the model carries the frame, else ω."""
        if solver.problem.solver["mode"] == "minimize":
            return raw.U
        pts = raw.collocation_states()
        n = pts.shape[1]
        a_hat, b_hat = self._constants(solver, raw)
        omega = eq.pointwise(eq.spatial_omega, pts[0:3].T, pts[3:6].T, np.broadcast_to(a_hat, (n, 3)),
                             np.broadcast_to(b_hat, (n, 3)), solver.rho_points)
        if _framed(solver.problem):
            return np.vstack([-np.sum(omega * np.cross(pts[3:6].T, pts[6:9].T), axis=1),
                              np.sum(omega * pts[6:9].T, axis=1)])
        return omega.T

    tangent_states = (3, 4, 5)  # T: the states whose variation δT measures a variation of the tangent

    @staticmethod
    def rigid_motions(problem: Problem, states: np.ndarray, controls: np.ndarray) -> list[tuple]:
        """The infinitesimal rigid motions of space as (name, δstates, δcontrols) at the given nodes: translations
        along eᵢ, rotations about eᵢ (every vector state and a Darboux-vector control turn with them; the
        frame curvatures κ₁, κ₂ do not) and, with a parallel frame, its turn about T by a constant angle
        (U → U + φ T×U, κ → κ + φ(κ₂, −κ₁))."""
        out = []
        zero = np.zeros_like(controls)
        for i in range(3):
            t = np.zeros_like(states)
            t[i] = 1.0
            out.append((f"translation e{i + 1}", t, zero))
        framed = _framed(problem)
        for i in range(3):
            e = np.eye(3)[i][:, None]
            r = np.vstack([np.cross(e, states[3 * p:3 * p + 3], axis=0) for p in range(states.shape[0] // 3)])
            out.append((f"rotation e{i + 1}", r, zero if framed else np.cross(e, controls, axis=0)))
        if framed:
            spin = np.zeros_like(states)
            spin[6:9] = np.cross(states[3:6], states[6:9], axis=0)
            out.append(("frame spin", spin, np.vstack([controls[1], -controls[0]])))
        return out

    @staticmethod
    def el_starts(raw: Trajectory) -> np.ndarray:
        """The Euler–Lagrange states (γ̂, T, U) at the intervals' left edges (9 × N): the model's own, with a unit
        normal ⊥ T appended where the model carries no frame (the reconstruction then drops it)."""
        starts = raw.interval_starts()
        if starts.shape[0] == 9:
            return starts
        normals = np.array([perpendicular(t) for t in starts[3:6].T])
        return np.vstack([starts, (normals / np.linalg.norm(normals, axis=1)[:, None]).T])

    def fields(self, solver, raw: Trajectory) -> dict:
        pr, sc = solver.problem, solver.scale
        L, framed = pr.length, _framed(pr)
        s = np.linspace(0.0, L, pr.output["samples"])
        ddt = raw.states(s / L, derivatives=2)[2][3:6].T / L ** 2
        a_hat, b_hat = self._constants(solver, raw)
        a, b = a_hat * sc.stiffness / L ** 2, b_hat * sc.stiffness / L
        k_hat = np.concatenate([a_hat, b_hat])
        # every field from the superconvergent reconstruction (T' from condition 4 itself), not the polynomials
        values, slopes = raw.reconstructed(s / L, self.el_rhs, k_hat, *solver.stiffness_data, self.el_starts(raw))
        position, tangent, dtangent = self.curve(values, slopes, L)
        rho_s, drho_s = solver.profile.evaluate(s)
        mu = float(eq.spatial_mu(position[0], tangent[0], a, b))
        # parallel frame: the model's own when it carries one, else transported along the samples
        if framed:
            normal = values[6:9].T
        else:
            normal = parallel_frame(position, tangent, E2 if pr.closed else perpendicular(tangent[0]))
        binormal = np.cross(tangent, normal)
        curvature = np.column_stack([-np.sum(dtangent * normal, axis=1), -np.sum(dtangent * binormal, axis=1)])
        k2 = np.sum(dtangent ** 2, axis=1)
        n = len(s)
        lam_s = eq.pointwise(eq.spatial_lambda, rho_s, k2, np.broadcast_to(a, (n, 3)), tangent).ravel()
        equiv1 = eq.pointwise(eq.equiv1_residual, rho_s, drho_s, tangent, dtangent, ddt, lam_s, np.full(n, mu),
                              np.broadcast_to(a, (n, 3)))  # T'' from the state polynomials
        scale_force = max(np.max(np.abs(rho_s[:, None] * ddt)), np.linalg.norm(a), 1e-300)
        u0 = E2 if pr.closed and not framed else normal[0]
        sigma = solver.grid.certificate_grid()
        at = self.curve(*raw.reconstructed(sigma, self.el_rhs, k_hat, *solver.stiffness_data, self.el_starts(raw)), L)
        at_lam = eq.pointwise(eq.spatial_lambda, solver.profile.evaluate(L * sigma)[0], np.sum(at[2] ** 2, axis=1),
                              np.broadcast_to(a, (len(sigma), 3)), at[1]).ravel()
        cert = spatial_certificate(pr, solver.profile, a, b, L * sigma, at[0], tangent[0], u0, at[1], at[2], at_lam)
        cert = cert.with_(necessary_condition=necessary_condition_check(rho_s, position, tangent, dtangent, a, b, mu))
        if framed:
            w_end = E2 if pr.closed else np.asarray(pr.ends["end"]["normal"])
            t_end = tangent[0] if pr.closed else np.asarray(pr.ends["end"]["tangent"])
            holonomy = holonomy_angle(raw.xe[6:9], w_end, t_end)
        else:
            holonomy = cert.holonomy
        filament = connections.filament_motion(s, position, tangent, dtangent, rho_s, drho_s, L)
        return {"s": s, "position": position, "tangent": tangent, "curvature": curvature, "stiffness": rho_s,
                "multipliers": {"a": a, "b": b, "mu": mu, "Lambda": lam_s}, "certificate": cert,
                "residuals": {"euler_lagrange": self._el_residual(solver, raw, a_hat, b_hat),
                              "equiv1": float(np.max(np.linalg.norm(equiv1, axis=1)) / scale_force),
                              "mu_drift": cert.mu_drift, "filament_rigidity": filament.pop("residual")},
                "turning_number": None, "holonomy": holonomy, "scaled_constants": k_hat,
                "connections": {"filament": {**filament, "c2": connections.C2,
                                             "velocity": "−ϱ T×T' − c₂ϱ'T, fitted modulo T by ω×x + v"}}}

    @staticmethod
    def start(sol) -> tuple[np.ndarray, np.ndarray]:
        """(constants (a, b), start state (γ, T, U)) of a closed solution, physical units, for :meth:`el_rhs`
        (U(0) = e₂, the closed gauge)."""
        if not sol.closed:
            raise NotImplementedError("reference curves of open space curves")
        m, p0, t0 = sol.multipliers, np.asarray(sol.position[0]), np.asarray(sol.tangent[0])
        return np.array([*m["a"], *m["b"]]), np.concatenate([p0, t0, E2])

    def shooting_setup(self, problem: Problem, profile: Profile, scale: Scaling):
        from ..baseline import spatial_setup
        return spatial_setup(problem, profile, scale)


SPATIAL = Spatial()
