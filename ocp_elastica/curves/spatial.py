"""Spatial elastic curves (R³): states (γ, T) and, with a prescribed holonomy, a parallel normal U; constants
(a, b) of condition 4 of the equivalence theorem, ϱγ'' = (a×γ + b)×γ'."""

from __future__ import annotations

import dataclasses
import math
from typing import Callable

import casadi as ca
import numpy as np

from .. import connections, equations as eq
from ..certificate import Certificate, holonomy_angle, necessary_condition_check, spatial_certificate
from ..integrate import certificate_tolerance
from ..reconstruction import interval_of
from ..guesses import SpatialGuess, fit_spatial_constants, perturbed_tangent, spatial_guess
from ..models import Model, aligned_axis, axis_gauge_normal, spatial_constants, spatial_model
from ..scaling import Scaling
from ..problem import Problem
from ..stiffness import Profile, make_profile
from ..trajectory import Trajectory
from .frames import perpendicular, perpendicular_pair
from . import layouts
from .base import GeometryBase
from .shooting import ShootingSetup, rotation_about_e1

E2 = np.array([0.0, 1.0, 0.0])


def _framed(problem: Problem) -> bool:
    """Whether the model carries a parallel normal U (a prescribed holonomy)."""
    return problem.curve["holonomy"] is not None


def _chained_normal(edges: np.ndarray, starts: np.ndarray, ends: np.ndarray, sigma: np.ndarray,
                    restarted: np.ndarray, tangent: np.ndarray, u0: np.ndarray) -> np.ndarray:
    """The parallel normal U (n × 3) at the samples ``sigma`` of a model that carries no frame, to the accuracy of
    the reconstruction. There each interval k transports its own start normal P_k (``starts[6:9]``, ⊥ T), which
    gives the normals ``restarted`` (n × 3) at the samples (the interval of :func:`~ocp_elastica.reconstruction.
    interval_of`) and P_k's left limit at the next mesh point (``ends[6:9]``); the parallel frame started at ``u0``
    (made ⊥ T(0), unit) is U = cos φ_k P_k + sin φ_k T×P_k, with φ_0 the angle of u0 from P_0 and each φ_{k+1} − φ_k
    the angle of P_k's left limit from P_{k+1} about T (the transport is a rotation, linear in U)."""
    p, t = starts[6:9].T, starts[3:6].T
    q = np.cross(t, p)
    u0 = u0 - np.dot(u0, t[0]) * t[0]
    turns = np.arctan2(np.sum(ends[6:9, :-1].T * q[1:], axis=1), np.sum(ends[6:9, :-1].T * p[1:], axis=1))
    phi = np.arctan2(np.dot(u0, q[0]), np.dot(u0, p[0])) + np.concatenate([[0.0], np.cumsum(turns)])
    k = interval_of(edges, sigma)
    return np.cos(phi[k])[:, None] * restarted + np.sin(phi[k])[:, None] * np.cross(tangent, restarted)


def _certificate(geometry, solver, raw: Trajectory, constants: tuple, samples: tuple,
                 grid: tuple[np.ndarray, np.ndarray, np.ndarray]) -> tuple[Certificate, float]:
    """(certificate with its necessary-condition check, holonomy) of a solved trajectory; ``constants`` = (a, b,
    μ, k̂ the packed scaled constants), ``samples`` = (ϱ, γ, T, T', U) at the output samples, ``grid`` = (σ of
    the certificate grid, the reconstructed states there and their σ-derivatives). The certificate compares
    the superconvergent reconstruction on its own grid with the cvodes re-integration. The holonomy is the
    model's U(L) when it carries the frame, else the certificate's transported one."""
    pr, L, framed = solver.problem, solver.problem.length, _framed(solver.problem)
    a, b, mu, k_hat = constants
    rho_s, position, tangent, dtangent, normal = samples
    u0 = E2 if pr.closed and not framed else normal[0]
    sigma = grid[0]
    at = geometry.curve(grid[1], grid[2], L)
    at_rho = solver.profile.evaluate(L * sigma)[0]
    at_lam = eq.pointwise(eq.spatial_lambda, at_rho, np.sum(at[2] ** 2, axis=1),
                          np.broadcast_to(a, (len(sigma), 3)), at[1]).ravel()
    cert = spatial_certificate(pr, solver.profile, a, b, L * sigma, at[0], tangent[0], u0, at[1], at[2], at_lam,
                               certificate_tolerance(pr.solver["tol"]), rho=at_rho, rho_ref=solver.scale.stiffness)
    cert = cert.with_(necessary_condition=necessary_condition_check(rho_s, position, tangent, dtangent, a, b, mu))
    if framed:
        w_end = E2 if pr.closed else np.asarray(pr.ends["end"]["normal"])
        t_end = tangent[0] if pr.closed else np.asarray(pr.ends["end"]["tangent"])
        holonomy = holonomy_angle(raw.xe[6:9], w_end, t_end)
    else:
        holonomy = cert.holonomy
    return cert, holonomy


def _into_rotation_gauge(g: SpatialGuess, profile: Profile, L: float, rs: float) -> tuple[SpatialGuess, str]:
    """The guess ``g`` of a curve of length ``L`` (reference stiffness ``rs``) rotated about e₁ so that its
    constants (its own, else fitted) satisfy the stationary gauge (a new guess), with the gauge: a₂ = 0 when a
    has a component off the e₁ axis, else b₂ = 0."""
    rho, _ = profile.evaluate(g.s)
    a, b = g.constants if g.constants is not None else fit_spatial_constants(g, rho)
    use_a = math.hypot(a[1], a[2]) * L * L / rs > 1e-6
    vec = a if use_a else b
    R = rotation_about_e1(vec)
    position, tangent, normal = g.position @ R.T, g.tangent @ R.T, g.normal @ R.T
    # the guess's parallel normal, rotated with it, turned about T by the constant angle that starts it at e₂ (a
    # parallel frame stays parallel under both), instead of transporting e₂ again
    u0 = E2 - np.dot(E2, tangent[0]) * tangent[0]
    turn = math.atan2(np.dot(np.cross(tangent[0], normal[0]), u0), np.dot(normal[0], u0))
    normal = math.cos(turn) * normal + math.sin(turn) * np.cross(tangent, normal)
    rotated = dataclasses.replace(g, position=position, tangent=tangent, omega=g.omega @ R.T, normal=normal,
                                  constants=(R @ a, R @ b))
    return rotated, "a2" if use_a else "b2"


def _axis_normal(problem: Problem, guess: SpatialGuess, profile: Profile, scale: Scaling) -> np.ndarray | None:
    """The normal n of the axis gauge ⟨â, n⟩ = 0 of an open stationary curve whose clamped ends lie on one axis,
    from the guess's force (its own constants, else fitted), or None (ends not aligned, or the force along the
    axis: :func:`~ocp_elastica.models.axis_gauge_normal`)."""
    axis = aligned_axis(problem.ends)
    if axis is None or problem.closed:
        return None
    rho, _ = profile.evaluate(guess.s)
    a = guess.constants[0] if guess.constants is not None else fit_spatial_constants(guess, rho)[0]
    return axis_gauge_normal(axis, np.asarray(a, dtype=float) * scale.length ** 2 / scale.stiffness)


def _rigid_motions(problem: Problem, states: np.ndarray, controls: np.ndarray) -> list[tuple]:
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


def _shooting_setup(problem: Problem, profile: Profile, scale: Scaling) -> ShootingSetup:
    """The spatial shooting problem of the baselines (:mod:`ocp_elastica.baseline`'s docstring)."""
    holonomy = problem.curve["holonomy"]
    if not problem.closed or holonomy is None:
        raise NotImplementedError("RK4 shooting in 3-D is implemented for closed curves with a prescribed holonomy")
    L, rs = scale.length, scale.stiffness
    guess = spatial_guess(problem, profile)
    rho_guess, _ = profile.evaluate(guess.s)
    a, b = guess.constants if guess.constants is not None else fit_spatial_constants(guess, rho_guess)
    a_hat, b_hat = np.asarray(a) * L * L / rs, np.asarray(b) * L / rs
    # the collocation's rotation gauge about e₁: a₂ = 0 with a₃ > 0, or b₂ = 0 when a ∥ e₁
    gauge = "a2" if math.hypot(a_hat[1], a_hat[2]) > 1e-6 else "b2"
    vec = a_hat if gauge == "a2" else b_hat
    R = rotation_about_e1(vec)
    a_hat, b_hat = R @ a_hat, R @ b_hat
    z0 = np.concatenate([a_hat[[0, 2]], b_hat]) if gauge == "a2" else np.concatenate([a_hat, b_hat[[0, 2]]])
    e1, e2, e3 = np.eye(3)
    # U(L) of holonomy h is cos h·e₂ + sin h·e₃ (NOTES.md); the row below is its component along
    # −sin h·e₂ + cos h·e₃, the branch check its component along U(L) itself
    u_end = math.cos(holonomy) * e2 + math.sin(holonomy) * e3
    u_perp = -math.sin(holonomy) * e2 + math.cos(holonomy) * e3

    def residual(xe, z):
        b = spatial_constants(z, gauge)[1]
        return ca.vertcat(xe[0:3], ca.dot(xe[3:6], ca.cross(ca.DM(e1), b)), ca.dot(xe[6:9], ca.DM(u_perp)))

    def physical(z):
        ah, bh = (np.asarray(v, dtype=float).ravel() for v in spatial_constants(ca.DM(z), gauge))
        return {"a": (ah * rs / L ** 2).tolist(), "b": (bh * rs / L).tolist()}

    return ShootingSetup(9, 6, eq.spatial_el_rhs_packed,
                         lambda dx: ca.dot(dx[3:6], dx[3:6]), z0, lambda z: ca.vertcat(*spatial_constants(z, gauge)),
                         lambda z: ca.DM(np.concatenate([np.zeros(3), e1, e2])), residual, physical,
                         lambda xe: ca.vertcat(xe[3], ca.dot(xe[6:9], ca.DM(u_end))))


def _bvp_setup(setup: ShootingSetup, scale: Scaling, mu: float | None) -> tuple[int, Callable, Callable]:
    """(states, boundary rows (y(0), y(1), p) ↦ g, branch y(1) ↦ (> 0)) of the solve_bvp baseline, posed as
    an expert would (NOTES.md, "a peer for the polish"): states (γ, T) without the frame; γ(0) = 0,
    T(0) = e₁, B̂(0) = 0, γ(1) = 0, ⟨T(1), e₁×b⟩ = 0 and, instead of the holonomy, μ = ⟨b, e₁⟩ fixed to
    ``mu`` (physical units; None: the start constants')."""
    e1 = ca.DM([1.0, 0.0, 0.0])
    mu_hat = float(setup.k(ca.DM(setup.z0))[3]) if mu is None else mu * scale.length / scale.stiffness

    def rows(ya, yb, p):
        b = setup.k(p)[3:6]
        return ca.vertcat(ya[0:3], ya[3:6] - e1, ya[6], yb[0:3], ca.dot(yb[3:6], ca.cross(e1, b)), b[0] - mu_hat)

    return 6, rows, lambda y_end: y_end[3:4]


class Spatial(GeometryBase):
    """The spatial geometry (see :class:`~ocp_elastica.curves.Geometry`)."""

    dimension = 3
    closed_shapes = ("circle", "figure_eight", "torus_knot")  # the shipped closed initial shapes of this dimension
    perturbation_columns = 2  # a perturbation tilts T towards U and towards T × U
    perturbed = staticmethod(perturbed_tangent)
    el_states = 9
    position = slice(0, 3)
    # the adaptive barrier update with the probing oracle converges on every shipped space-curve problem, the
    # monotone one stalls on some (docs/design-measurements.md)
    ipopt_options = {"mu_strategy": "adaptive", "mu_oracle": "probing"}
    descent = True
    el_rhs = staticmethod(eq.spatial_el_rhs_packed)
    conventions = layouts.SPATIAL.conventions

    @staticmethod
    def curve(values: np.ndarray, slopes: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position (n × 3), tangent (n × 3), curvature vector T' (n × 3)) from the scaled states (γ̂, T[, U])
        and their σ-derivatives (nx × n) of a curve of length L."""
        return values[0:3].T * length, values[3:6].T, slopes[3:6].T / length

    @staticmethod
    def arc_multiplier(rho: np.ndarray, curvature: np.ndarray, a: np.ndarray, tangent: np.ndarray) -> np.ndarray:
        """Λ (n) at n points from ϱ, the curvature vector T', the constant a and T (physical units; Equiv1)."""
        return eq.pointwise(eq.spatial_lambda, rho, np.sum(curvature ** 2, axis=1),
                            np.broadcast_to(a, (len(rho), 3)), tangent).ravel()

    def guess(self, problem: Problem, profile: Profile) -> SpatialGuess:
        return spatial_guess(problem, profile)

    def orient(self, solver) -> tuple[SpatialGuess, str | None]:
        """A closed stationary guess rotated about e₁ so that its fitted constants satisfy the stationary gauge
        (a new guess), with the gauge: a₂ = 0 when a has a component off the e₁ axis, else b₂ = 0. An open
        stationary curve with clamped ends on one axis (:func:`~ocp_elastica.models.aligned_axis`) keeps its
        guess, with the gauge "axis" when the guess's force has a component off the axis (the model's row
        ⟨â, n⟩ = 0, see :func:`_axis_normal`). Other problems keep the guess and have no rotation gauge."""
        pr = solver.problem
        if not self.mode.carries_constants:
            return solver.guess, None
        if not pr.closed:
            aligned = _axis_normal(pr, solver.guess, solver.profile, solver.scale) is not None
            return solver.guess, "axis" if aligned else None
        return _into_rotation_gauge(solver.guess, solver.profile, pr.length, solver.scale.stiffness)

    def model(self, problem: Problem, scale: Scaling, guess: SpatialGuess, ends: tuple | None,
              rotation: str | None) -> Model:
        tangents = ({"start": ends[0][3:6], "end": ends[1][3:6]} if ends is not None else
                    {"start": guess.tangent[0], "end": guess.tangent[-1]})
        normal, axis = None, aligned_axis(problem.ends) if rotation == "axis" else None
        if axis is not None:
            normal = _axis_normal(problem, guess, make_profile(problem.stiffness, problem.closed), scale)
            if normal is None:
                # a re-solve whose new guess has no force off the axis (its model gives only the row values, which
                # do not depend on n): any n ⊥ d
                normal = perpendicular_pair(axis)[0]
        return spatial_model(problem, scale, tangents, rotation, mode=self.mode, axis_normal=normal)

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
    def constants_from_globals(solver, raw: Trajectory) -> tuple[np.ndarray, np.ndarray]:
        """(â, b̂), scaled: the stationary model's decision variables in its rotation gauge."""
        return tuple(np.asarray(v, dtype=float).ravel()
                     for v in spatial_constants(ca.DM(raw.G), solver.model.rotation_gauge))

    @staticmethod
    def constants_from_multipliers(solver, raw: Trajectory) -> tuple[np.ndarray, np.ndarray]:
        """(â, b̂), scaled, from the continuity multipliers λ = −p (costates): a = −p_γ = λ_γ and
        b = −(γ×p_γ + T×p_T + U×p_U), constant along the curve (Noether: translations and rotations); averaged
        over the mesh points."""
        lam, mesh = raw.lam_continuity, raw.mesh_states()
        b_all = np.cross(mesh[0:3].T, lam[0:3].T) + np.cross(mesh[3:6].T, lam[3:6].T)
        if _framed(solver.problem):
            b_all += np.cross(mesh[6:9].T, lam[6:9].T)
        return np.mean(lam[0:3], axis=1), np.mean(b_all, axis=0)

    @staticmethod
    def _omega(solver, raw: Trajectory, a_hat: np.ndarray, b_hat: np.ndarray) -> np.ndarray:
        """The Darboux vector of condition 3, ϱ̂ω = â×γ̂ + b̂ − μ̂T (Equiv3), at the collocation points (n × 3)."""
        pts = raw.collocation_states()
        n = pts.shape[1]
        return eq.pointwise(eq.spatial_omega, pts[0:3].T, pts[3:6].T, np.broadcast_to(a_hat, (n, 3)),
                            np.broadcast_to(b_hat, (n, 3)), solver.rho_points)

    @staticmethod
    def control_moment(solver, raw: Trajectory) -> np.ndarray:
        """ϱ̂ω of the minimize model's controls at the collocation points (n × 3): ω itself, or from the
        parallel-frame curvature when the model carries the frame."""
        rho = solver.rho_points
        if _framed(solver.problem):
            pts = raw.collocation_states()
            return rho[:, None] * eq.pointwise(eq.parallel_frame_omega, pts[3:6].T, pts[6:9].T, raw.U.T)
        return (rho * raw.U).T

    def _el_residual(self, solver, raw: Trajectory, a_hat: np.ndarray, b_hat: np.ndarray) -> float:
        """Euler–Lagrange residual (condition 3: ϱω = a×γ + b − μT) at the collocation points, relative."""
        predicted = solver.rho_points[:, None] * self._omega(solver, raw, a_hat, b_hat)
        actual = self.mode.moment(self, solver, raw, predicted)
        return float(np.max(np.linalg.norm(actual - predicted, axis=1)) /
                     max(np.max(np.linalg.norm(actual, axis=1)), 1e-300))

    def el_controls(self, solver, raw: Trajectory) -> np.ndarray:
        """The controls of the Darboux vector of condition 3 (Equiv3) with the trajectory's constants: the
        parallel-frame curvature (κ₁, κ₂) with ω = −κ₁ T×U + κ₂ U when the model carries the frame, else ω."""
        omega = self._omega(solver, raw, *self.constants(solver, raw))
        if _framed(solver.problem):
            pts = raw.collocation_states()
            return np.vstack([-np.sum(omega * np.cross(pts[3:6].T, pts[6:9].T), axis=1),
                              np.sum(omega * pts[6:9].T, axis=1)])
        return omega.T

    tangent_states = (3, 4, 5)  # T: the states whose variation δT measures a variation of the tangent

    rigid_motions = staticmethod(_rigid_motions)

    @staticmethod
    def el_starts(raw: Trajectory) -> np.ndarray:
        """The Euler–Lagrange states (γ̂, T, U) at the intervals' left edges (9 × N): the model's own, with a unit
        normal ⊥ T appended where the model carries no frame (the reconstruction then drops it)."""
        starts = raw.interval_starts()
        if starts.shape[0] == 9:
            return starts
        normals = np.array([perpendicular(t) for t in starts[3:6].T])
        return np.vstack([starts, (normals / np.linalg.norm(normals, axis=1)[:, None]).T])

    @staticmethod
    def parallel_normal(raw: Trajectory, sigma: np.ndarray, values: np.ndarray, tangent: np.ndarray,
                        starts: np.ndarray, chain: tuple, closed: bool, start_normal=None) -> np.ndarray:
        """The parallel normal U (n × 3) of the curvature function (κ₁, κ₂) at ``sigma``, from the reconstructed
        states ``values`` (9 × n, :meth:`Trajectory.dense` from ``starts``, :meth:`el_starts`) and the unit tangents
        there: the model's own U when it carries one, else the reconstruction's normal chained across the mesh
        points (:func:`_chained_normal`) from U(0) = e₂ (closed), the start normal given, or T(0)×e_i normalised
        (README Conventions). ``chain``: (rhs, constants, profile, length, stiffness scale) of the dense output."""
        if raw.nx == 9:
            return values[6:9].T
        u0 = (E2 if closed else perpendicular(starts[3:6, 0]) if start_normal is None else
              np.asarray(start_normal, dtype=float))
        ends = raw.interval_ends(*chain, starts)
        return _chained_normal(raw.mesh.edges, starts, ends, sigma, values[6:9].T, tangent, u0)

    def fields(self, solver, raw: Trajectory) -> dict:
        pr, sc = solver.problem, solver.scale
        L, framed = pr.length, _framed(pr)
        s = np.linspace(0.0, L, pr.output["samples"])
        polynomial = raw.states(s / L, derivatives=2)  # the filament check reads the polynomials themselves
        ddt = polynomial[2][3:6].T / L ** 2
        a_hat, b_hat = self.constants(solver, raw)
        a, b = a_hat * sc.stiffness / L ** 2, b_hat * sc.stiffness / L
        k_hat = np.concatenate([a_hat, b_hat])
        # every field from the superconvergent reconstruction (T' from condition 4 itself), not the polynomials:
        # on the certificate grid chained from the mesh points, at the samples its dense output (Hermite, degree 11)
        starts = self.el_starts(raw)
        sigma, at, at_slopes = raw.certificate_states(self.el_rhs, k_hat, *solver.stiffness_data, starts)
        values, slopes = raw.dense(s / L, self.el_rhs, k_hat, *solver.stiffness_data, starts)
        position, tangent, dtangent = self.curve(values, slopes, L)
        rho_s, drho_s = solver.profile.evaluate(s)
        mu = float(eq.pointwise(eq.spatial_mu, position[:1], tangent[:1], a[None, :], b[None, :])[0, 0])
        start_normal = None if pr.closed else (pr.ends.get("start") or {}).get("normal")
        normal = self.parallel_normal(raw, s / L, values, tangent, starts, (self.el_rhs, k_hat, *solver.stiffness_data),
                                      pr.closed, start_normal)
        binormal = np.cross(tangent, normal)
        curvature = np.column_stack([-np.sum(dtangent * normal, axis=1), -np.sum(dtangent * binormal, axis=1)])
        k2 = np.sum(dtangent ** 2, axis=1)
        n = len(s)
        lam_s = eq.pointwise(eq.spatial_lambda, rho_s, k2, np.broadcast_to(a, (n, 3)), tangent).ravel()
        equiv1 = eq.pointwise(eq.equiv1_residual, rho_s, drho_s, tangent, dtangent, ddt, lam_s, np.full(n, mu),
                              np.broadcast_to(a, (n, 3)))  # T'' from the state polynomials
        scale_force = max(np.max(np.abs(rho_s[:, None] * ddt)), np.linalg.norm(a), 1e-300)
        cert, holonomy = _certificate(self, solver, raw, (a, b, mu, k_hat), (rho_s, position, tangent, dtangent, normal),
                                      (sigma, at, at_slopes))
        filament = connections.filament_motion(s, *self.curve(polynomial[0], polynomial[1], L), rho_s, drho_s, L)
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

    bvp_fixes_mu = True  # solve_bvp poses a closed space curve without a frame: μ fixed instead of the holonomy

    @staticmethod
    def certificate_from_origin(problem: Problem, profile: Profile, constants: dict, s: np.ndarray) -> Certificate:
        """The certificate of the curve re-integrated from γ(0) = 0, T(0) = e₁, U(0) = e₂ with the constants {a, b}
        (physical units) at ``s`` (its gaps are the end conditions')."""
        return spatial_certificate(problem, profile, np.asarray(constants["a"], dtype=float),
                                   np.asarray(constants["b"], dtype=float), s, np.zeros((len(s), 3)),
                                   np.array([1.0, 0.0, 0.0]), E2)

    @staticmethod
    def known_solution(problem: Problem) -> None:
        """No closed form is used as the bench's reference in space."""
        return None

    shooting_setup = staticmethod(_shooting_setup)

    bvp_setup = staticmethod(_bvp_setup)
