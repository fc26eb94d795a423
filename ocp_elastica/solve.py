"""The solve pipeline: validated problem → model → NLP → Ipopt → solution → certificate.

``Solver(problem)`` builds the NLP and the Ipopt solver once (timed as ``build_seconds``);
``Solver.solve()`` runs Ipopt (``solve_seconds``), recovers the constants, samples the curve, and
certifies it by re-integration. :func:`solve` does both.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import equations as eq
from .certificate import planar_certificate
from .collocation import scheme as make_scheme
from .guesses import fit_planar_constants, planar_guess
from .models import Model, Scaling, planar_model
from .problem import Problem
from .solution import Solution
from .stiffness import make_profile
from .transcription import transcribe

CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass
class _Raw:
    """Unscaled collocation data: node arc lengths and states, controls and globals."""

    X: np.ndarray
    xe: np.ndarray
    U: np.ndarray
    G: np.ndarray
    lam_continuity: np.ndarray


class Solver:
    """Build once (model, NLP, Ipopt) for a problem; :meth:`solve` runs and certifies it."""

    def __init__(self, problem: Problem):
        if problem.dimension != 2:
            raise NotImplementedError("only planar problems (dimension = 2) are supported in this version")
        t0 = time.perf_counter()
        self.problem = problem
        opts = problem.solver
        self.profile = make_profile(problem.stiffness, problem.closed)
        L = problem.length
        rho_grid, _ = self.profile.evaluate(np.linspace(0.0, L, 257))
        self.scale = Scaling(L, float(np.mean(rho_grid)))
        self.scheme = make_scheme(opts["scheme"], opts["degree"])
        N, d = opts["intervals"], opts["degree"]
        self.sigma_nodes = ((np.arange(N)[:, None] + self.scheme.tau[None, :]) / N).ravel()
        self.sigma_points = ((np.arange(N)[:, None] + self.scheme.tau[None, 1:]) / N).ravel()
        self.guess = planar_guess(problem, self.profile)
        self.model: Model = planar_model(problem, self.scale, end_angle_guess=float(self.guess.theta[-1]))
        nlp, self.layout = transcribe(self.model, self.scheme, N, minimize=opts["mode"] == "minimize")
        ipopt_tol = max(1e-14, min(1e-12, 1e-3 * opts["tol"]))
        self.nlpsol = ca.nlpsol("elastica", "ipopt", nlp, {
            "expand": True, "print_time": False,
            "ipopt": {"tol": ipopt_tol, "constr_viol_tol": ipopt_tol, "acceptable_tol": 10 * ipopt_tol,
                      "max_iter": opts["max_iter"], "print_level": 0, "sb": "yes", "mumps_scaling": 0}})
        self.rho_points = self.profile.evaluate(L * self.sigma_points)[0] / self.scale.stiffness
        self.build_seconds = time.perf_counter() - t0

    # ------------------------------------------------------------------ initial point
    def _initial_w(self) -> np.ndarray:
        L, sc = self.problem.length, self.scale
        states, _ = self.guess.at(L * self.sigma_nodes)
        X = states / np.array([[1.0], [L], [L]])
        end_states, _ = self.guess.at(np.array([L]))
        xe = end_states[:, 0] / np.array([1.0, L, L])
        _, kappa = self.guess.at(L * self.sigma_points)
        U = (kappa * L)[None, :] if self.model.nu else np.zeros((0, self.layout.n_points))
        G = np.zeros(self.model.ng)
        if self.model.ng:
            constants = self.guess.constants
            if constants is None:
                rho, _ = self.profile.evaluate(self.guess.s)
                constants = fit_planar_constants(self.guess, rho)
            G = np.array([constants[0] * L * L / sc.stiffness, constants[1] * L * L / sc.stiffness,
                          constants[2] * L / sc.stiffness])
        return self.layout.join_w(X, xe, U, G)

    # ------------------------------------------------------------------ solve
    def solve(self) -> Solution:
        """Run Ipopt from the initial guess, extract, certify; never raises for a failed solve."""
        t0 = time.perf_counter()
        p = np.concatenate([self.rho_points, self.model.boundary_params])
        result = self.nlpsol(x0=self._initial_w(), p=p, lbg=0, ubg=0)
        solve_seconds = time.perf_counter() - t0
        stats = self.nlpsol.stats()
        w = np.asarray(result["x"]).ravel()
        lam_g = np.asarray(result["lam_g"]).ravel()
        X, xe, U, G = (np.asarray(v) for v in self.layout.split_w(ca.DM(w)))
        lam_c = lam_g[self.layout.continuity_slice()].reshape(self.model.nx, self.layout.N, order="F")
        raw = _Raw(X, xe.ravel(), U, G.ravel(), lam_c)
        status_ipopt = stats.get("return_status", "unknown")
        converged = bool(stats.get("success")) or status_ipopt in CONVERGED
        t1 = time.perf_counter()
        fields = self._planar_fields(raw)
        cert = planar_certificate(self.problem, self.profile, np.array(fields["multipliers"]["a"]),
                                  fields["multipliers"]["c"], fields["s_array"], fields["theta"],
                                  fields["position_array"])
        certify_seconds = time.perf_counter() - t1
        return self._assemble(fields, cert, converged, status_ipopt, stats, solve_seconds, certify_seconds)

    def _planar_fields(self, raw: _Raw) -> dict:
        pr, sc, sch = self.problem, self.scale, self.scheme
        L, N, d = pr.length, self.layout.N, sch.degree
        samples = pr.output["samples"]
        s = np.linspace(0.0, L, samples)
        sigma = s / L
        k = np.minimum((sigma * N).astype(int), N - 1)
        t = sigma * N - k
        basis, dbasis = sch.basis(t), sch.basis_derivative(t)
        nodes = raw.X.reshape(3, N, d + 1)
        values = np.einsum("xkr,rk->xk", nodes[:, k, :], basis)
        slopes = np.einsum("xkr,rk->xk", nodes[:, k, :], dbasis) * N
        theta, position = values[0], values[1:3].T * L
        curvature = slopes[0] / L
        rho_s, _ = self.profile.evaluate(s)

        # constants: stationary mode has them as decision variables. In minimize mode they come from the
        # multipliers λ of the continuity constraints (Ipopt's Lagrangian f + λᵀg), which are minus the
        # costates p = (p_θ, p_γ) of H = ½ϱκ² + p_θκ + ⟨p_γ, T⟩ at the mesh points: H minimal in κ gives
        # ϱκ = −p_θ = λ_θ, and p_γ' = 0, p_θ' = ⟨p_γ, JT⟩ match the Hafner theorem with a = p_γ = −λ_γ.
        if pr.solver["mode"] == "stationary":
            a_hat, c_hat = raw.G[0:2], float(raw.G[2])
        else:
            a_hat = -np.mean(raw.lam_continuity[1:3, :], axis=1)
            mesh_nodes = np.concatenate([raw.X[:, (d + 1)::(d + 1)], raw.xe[:, None]], axis=1)
            c_mesh = [raw.lam_continuity[0, j] - float(eq.planar_moment(mesh_nodes[1:3, j], a_hat, 0.0))
                      for j in range(N)]
            c_hat = float(np.mean(c_mesh))
        a = a_hat * sc.stiffness / L ** 2
        c = c_hat * sc.stiffness / L

        # Euler–Lagrange residual at the collocation points (where the NLP imposes the equations)
        pts = raw.X.reshape(3, N, d + 1)[:, :, 1:].reshape(3, N * d)
        if pr.solver["mode"] == "stationary":
            kappa_hat = np.array([float(eq.planar_moment(pts[1:3, j], a_hat, c_hat)) for j in range(N * d)]) / self.rho_points
        else:
            kappa_hat = raw.U[0]
        moment_pts = self.rho_points * kappa_hat
        predicted = np.array([float(eq.planar_moment(pts[1:3, j], a_hat, c_hat)) for j in range(N * d)])
        el_res = float(np.max(np.abs(moment_pts - predicted)) / max(np.max(np.abs(moment_pts)), 1e-300))
        energy_hat = float(np.sum(np.tile(sch.B, N) / N * eq.energy_density(self.rho_points, kappa_hat ** 2)))
        tangent = np.column_stack([np.cos(theta), np.sin(theta)])
        lam = np.array([float(eq.planar_lambda(rho_s[i], curvature[i], a, tangent[i])) for i in range(samples)])
        turning = (raw.xe[0] - raw.X[0, 0]) / (2 * math.pi) if pr.closed else None
        return {"s_array": s, "theta": theta, "position_array": position, "tangent": tangent,
                "curvature": curvature, "stiffness": rho_s, "energy": energy_hat * sc.energy,
                "multipliers": {"a": a.tolist(), "c": c, "Lambda": lam.tolist()},
                "euler_lagrange": el_res, "turning_number": turning}

    def _assemble(self, f: dict, cert: dict, converged: bool, status_ipopt: str, stats: dict,
                  solve_seconds: float, certify_seconds: float) -> Solution:
        pr = self.problem
        tol = pr.solver["tol"]
        finite = all(np.all(np.isfinite(np.asarray(v, dtype=float))) for v in
                     (f["position_array"], f["curvature"], f["multipliers"]["a"], [f["energy"], f["multipliers"]["c"]]))
        cert_ok = finite and cert["deviation"] <= tol and cert["closure"] <= tol
        if not converged or not finite:
            status = "not_converged"
            message = (f"Ipopt stopped with {status_ipopt} after {stats.get('iter_count')} iterations: the result is "
                       "not a solution. Try another initial guess ([initial] shape, or a previous solution file), "
                       "more intervals, or solver.mode = \"minimize\" to get a starting curve.")
        elif not cert_ok:
            status = "not_certified"
            message = (f"Ipopt converged but the certificate failed: re-integration deviation "
                       f"{cert['deviation']:.3g}·L, end-condition gap {cert['closure']:.3g} (tolerance {tol:g}). "
                       "Increase solver.intervals or solver.degree, or loosen solver.tol.")
        else:
            status = "solved"
            message = (f"converged ({status_ipopt}) and certified: re-integration deviation {cert['deviation']:.2e}·L, "
                       f"end-condition gap {cert['closure']:.2e} (tolerance {tol:g})")
        turning = None
        if pr.closed and f["turning_number"] is not None and math.isfinite(f["turning_number"]):
            turning = int(round(f["turning_number"]))
        clean = lambda arr: np.nan_to_num(np.asarray(arr, dtype=float), nan=0.0, posinf=0.0, neginf=0.0).tolist()
        cert_out = {**cert, "tolerance": tol, "passed": bool(cert_ok), "certify_seconds": certify_seconds}
        cert_out = _finite(cert_out)
        return Solution(
            status=status, message=message, name=pr.name, dimension=pr.dimension, closed=pr.closed,
            length=pr.length, s=clean(f["s_array"]), position=clean(f["position_array"]),
            tangent=clean(f["tangent"]), curvature=clean(f["curvature"]), stiffness=clean(f["stiffness"]),
            energy=_num(f["energy"]), turning_number=turning, holonomy=None,
            multipliers={"a": clean(f["multipliers"]["a"]), "c": _num(f["multipliers"]["c"]),
                         "Lambda": clean(f["multipliers"]["Lambda"])},
            residuals={"euler_lagrange": _num(f["euler_lagrange"]), "reintegration": _num(cert["deviation"]),
                       "closure": _num(cert["closure"])},
            certificate=cert_out,
            solver={"mode": pr.solver["mode"], "scheme": pr.solver["scheme"], "intervals": pr.solver["intervals"],
                    "degree": pr.solver["degree"], "tol": tol, "iterations": int(stats.get("iter_count", -1)),
                    "ipopt_status": status_ipopt, "build_seconds": self.build_seconds,
                    "solve_seconds": solve_seconds},
            problem=pr.to_dict())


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


def solve(problem: Problem) -> Solution:
    """Build and solve ``problem``; the returned :class:`Solution` carries status, message and certificate."""
    return Solver(problem).solve()
