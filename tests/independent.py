"""An independent checker of computed curves, for the tests: scipy and numpy only.

Nothing here imports the package's equations, stiffness profiles or integrators. The stiffness ϱ(s) is
evaluated from the problem's numbers (scipy's CubicSpline for tables: periodic on closed curves, not-a-knot
otherwise), the Euler–Lagrange ODE is written out again (NOTES.md conventions) and re-integrated with
scipy's DOP853 from the reported start point, tangent and constants:

- planar: θ' = κ, γ' = (cos θ, sin θ) with ϱκ = −⟨Ja, γ⟩ + c (Hafner theorem), J the +90° rotation;
- spatial: ϱγ'' = (a×γ + b)×γ' (condition 4 of the equivalence theorem), with a unit normal U transported
  parallel, U' = −⟨U, T'⟩T; the curvature function is κᵢ = −⟨T', Nᵢ⟩ in the frame N = (U, T×U); the holonomy
  h of a closed curve is defined by U(L) = cos h·U(0) + sin h·T(0)×U(0); μ = ⟨a×γ + b, T⟩ is conserved.

:func:`check` returns the differences between a solution and its re-integration (dimensionless: positions /L,
curvature relative to max |κ|, energy relative to B, μ and the constants in units of ϱ_ref/L) for the tests
to compare with their tolerances.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

RTOL = 1e-13  # the reference must be more accurate than the 1e-12 floor of the honesty checks
ATOL = 1e-14


def stiffness(spec: dict, closed: bool) -> Callable[[np.ndarray], np.ndarray]:
    """ϱ(s) of a validated ``[stiffness]`` table (numbers, not expressions), vectorised in s."""
    kind = spec["profile"]
    if kind == "constant":
        value = float(spec["value"])
        return lambda s: np.full_like(np.asarray(s, dtype=float), value)
    if kind == "sinusoid":
        A, c0, phase, k = (float(spec[key]) for key in ("amplitude", "offset", "phase", "wavenumber"))
        return lambda s: A * np.sin(k * np.asarray(s, dtype=float) + phase) + c0
    if kind == "gaussian":
        offset, bumps = float(spec["offset"]), [(b["amplitude"], b["center"], b["width"]) for b in spec["bumps"]]
        return lambda s: offset + sum(A * np.exp(-(np.asarray(s, dtype=float) - m) ** 2 / (2 * w * w))
                                      for A, m, w in bumps)
    if kind == "table":
        # README: a closed curve's table is periodic when its end values agree, else not-a-knot (ϱ jumps)
        values = np.asarray(spec["values"], dtype=float)
        periodic = closed and abs(values[0] - values[-1]) <= 1e-12 * max(abs(values[0]), 1.0)
        spline = CubicSpline(np.asarray(spec["s"], dtype=float), values,
                             bc_type="periodic" if periodic else "not-a-knot")
        return lambda s: spline(np.asarray(s, dtype=float))
    raise ValueError(kind)


def _wrapped(angle: float) -> float:
    """|angle| reduced to [0, π]."""
    return abs((angle + math.pi) % (2 * math.pi) - math.pi)


def planar_rhs(rho: Callable, a: np.ndarray, c: float) -> Callable:
    """Right-hand side in the state (θ, x, y, B): κ = (−⟨Ja, γ⟩ + c)/ϱ, B' = ½ϱκ²."""
    def f(s, x):
        r = rho(s)
        kappa = (a[1] * x[1] - a[0] * x[2] + c) / r  # −⟨Ja, γ⟩ = −(−a₂x + a₁y)
        return [kappa, math.cos(x[0]), math.sin(x[0]), 0.5 * r * kappa * kappa]
    return f


def spatial_rhs(rho: Callable, a: np.ndarray, b: np.ndarray) -> Callable:
    """Right-hand side in the state (γ, T, U, B): T' = (a×γ + b)×T/ϱ, U' = −⟨U, T'⟩T, B' = ½ϱ|T'|²."""
    def f(s, x):
        r = rho(s)
        g, t, u = x[0:3], x[3:6], x[6:9]
        dt = np.cross(np.cross(a, g) + b, t) / r
        du = -np.dot(u, dt) * t
        return np.concatenate([t, dt, du, [0.5 * r * np.dot(dt, dt)]])
    return f


def _integrate(f: Callable, x0: np.ndarray, s: np.ndarray, rtol: float = RTOL) -> np.ndarray:
    out = solve_ivp(f, (s[0], s[-1]), x0, method="DOP853", t_eval=s, rtol=rtol, atol=min(ATOL, rtol))
    assert out.success, out.message
    return out.y.T


def planar_curve(rho: Callable, a: np.ndarray, c: float, theta0: float, start: np.ndarray,
                 s: np.ndarray, rtol: float = RTOL) -> np.ndarray:
    """The planar elastic curve with constants (a, c) from γ(s[0]) = ``start`` at tangent angle ``theta0``:
    the states (θ, x, y, B(s)) at the arc lengths ``s``, B the energy accumulated from s[0] (DOP853 at
    ``rtol``)."""
    return _integrate(planar_rhs(rho, np.asarray(a, dtype=float), c),
                      np.array([theta0, *np.asarray(start, dtype=float), 0.0]), np.asarray(s, dtype=float), rtol)


def spatial_closure(rho: Callable, a: np.ndarray, b: np.ndarray, length: float) -> np.ndarray:
    """(γ(L) − γ(0), T(L) − T(0)) of the spatial elastic curve with constants (a, b) from γ(0) = 0, T(0) = e₁."""
    x0 = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    end = _integrate(spatial_rhs(rho, np.asarray(a, dtype=float), np.asarray(b, dtype=float)), x0,
                     np.array([0.0, length]))[-1]
    return np.concatenate([end[0:3], end[3:6] - x0[3:6]])


def reference_stiffness(rho: Callable, length: float) -> float:
    """Mean of ϱ over [0, L] (trapezoid rule on 4001 points): the stiffness scale of the figures."""
    s = np.linspace(0.0, length, 4001)
    return float(np.trapezoid(rho(s), s) / length)


def check(sol) -> dict:
    """Re-integrate a :class:`Solution` (or anything with its fields) and compare. Keys (all ≥ 0):

    ``position`` max |γ − γ_re|/L; ``tangent`` max |T − T_re|; ``curvature`` max |κ − κ_re| / max |κ_re|
    (spatial: κ₁, κ₂ after the best constant rotation of the start normal, which the output may choose
    freely; ``frame_angle`` is that rotation); ``energy`` |B − B_re| / B_re; ``stiffness`` max |ϱ − ϱ_re| / ϱ_ref;
    ``closure`` the largest end-condition violation of the re-integrated curve (positions /L, tangents,
    turning number, holonomy); ``Lambda`` max |Λ − Λ_re| / max |Λ_re| (Hafner: Λ = ½ϱκ² − ⟨a, T⟩; spatial:
    ½ϱ|T'|² + ⟨a, T⟩); spatial also ``mu`` |μ − μ_re|·L/ϱ_ref, ``mu_drift`` of the re-integration and
    ``holonomy`` the wrapped difference of the holonomy angles; ``kappa_max`` max |κ_re| (1/length)."""
    s = np.asarray(sol.s, dtype=float)
    L = float(sol.length)
    problem = sol.problem
    closed = bool(problem["curve"]["closed"])
    rho = stiffness(problem["stiffness"], closed)
    rho_ref = reference_stiffness(rho, L)
    position = np.asarray(sol.position, dtype=float)
    tangent = np.asarray(sol.tangent, dtype=float)
    curvature = np.asarray(sol.curvature, dtype=float)
    m = sol.multipliers
    out = {"stiffness": float(np.max(np.abs(np.asarray(sol.stiffness) - rho(s))) / rho_ref)}
    gaps: list[float] = []
    if sol.dimension == 2:
        a, c = np.asarray(m["a"], dtype=float), float(m["c"])
        re = planar_curve(rho, a, c, math.atan2(tangent[0, 1], tangent[0, 0]), position[0], s)
        t_re = np.column_stack([np.cos(re[:, 0]), np.sin(re[:, 0])])
        kappa_re = (a[1] * re[:, 1] - a[0] * re[:, 2] + c) / rho(s)
        out["kappa_max"] = float(np.max(np.abs(kappa_re)))
        out["curvature"] = float(np.max(np.abs(curvature - kappa_re)) / out["kappa_max"])
        lam_re = 0.5 * rho(s) * kappa_re ** 2 - t_re @ a
        g_re = re[:, 1:3]
        if closed:
            turning = (re[-1, 0] - re[0, 0]) / (2 * math.pi)
            gaps.append(abs(turning - problem["curve"]["turning_number"]))
            if sol.turning_number is not None:
                gaps.append(abs(turning - sol.turning_number))
    else:
        a, b = np.asarray(m["a"], dtype=float), np.asarray(m["b"], dtype=float)
        t0 = tangent[0] / np.linalg.norm(tangent[0])
        ends = problem.get("ends", {})
        if closed or ends.get("start", {}).get("normal") is None:
            helper = np.eye(3)[int(np.argmin(np.abs(t0)))]
            u0 = np.cross(t0, helper)
            u0 /= np.linalg.norm(u0)
        else:
            u0 = np.asarray(ends["start"]["normal"], dtype=float)
        re = _integrate(spatial_rhs(rho, a, b), np.concatenate([position[0], t0, u0, [0.0]]), s)
        g_re, t_re, u_re = re[:, 0:3], re[:, 3:6], re[:, 6:9]
        dt_re = np.cross(np.cross(a, g_re) + b, t_re) / rho(s)[:, None]
        v_re = np.cross(t_re, u_re)
        kappa_re = -np.column_stack([np.sum(dt_re * u_re, axis=1), np.sum(dt_re * v_re, axis=1)])
        # the output's start normal may differ by a rotation φ about T(0): κ then rotates by φ as well
        # (κ₁ + iκ₂ → e^{−iφ}(κ₁ + iκ₂) up to the sign convention); fit φ, then compare componentwise
        z_out = curvature[:, 0] + 1j * curvature[:, 1]
        z_re = kappa_re[:, 0] + 1j * kappa_re[:, 1]
        phase = np.sum(z_out * np.conj(z_re))
        rotation = phase / abs(phase) if abs(phase) > 0 else 1.0
        out["frame_angle"] = float(np.angle(rotation))
        scale = out["kappa_max"] = float(np.max(np.abs(z_re)))
        out["curvature"] = float(np.max(np.abs(z_out - rotation * z_re)) / scale) if scale > 0 else \
            float(np.max(np.abs(z_out)))
        mu_re = np.sum((np.cross(a, g_re) + b) * t_re, axis=1)
        out["mu"] = abs(float(m["mu"]) - mu_re[0]) * L / rho_ref
        out["mu_drift"] = float(np.max(np.abs(mu_re - mu_re[0]))) * L / rho_ref
        lam_re = 0.5 * rho(s) * np.sum(dt_re ** 2, axis=1) + t_re @ a
        h_re = None
        if closed:
            h_re = math.atan2(np.dot(u_re[-1], np.cross(t_re[0], u_re[0])), np.dot(u_re[-1], u_re[0]))
        elif ends.get("start", {}).get("normal") is not None and ends.get("end", {}).get("normal") is not None:
            w = np.asarray(ends["end"]["normal"], dtype=float)
            h_re = math.atan2(np.dot(u_re[-1], np.cross(t_re[-1], w)), np.dot(u_re[-1], w))
        if h_re is not None:
            out["holonomy"] = _wrapped(float(sol.holonomy) - h_re)
            if problem["curve"].get("holonomy") is not None:
                gaps.append(_wrapped(problem["curve"]["holonomy"] - h_re))
    out["position"] = float(np.max(np.linalg.norm(position - g_re, axis=1)) / L)
    out["tangent"] = float(np.max(np.linalg.norm(tangent - t_re, axis=1)))
    energy_re = float(re[-1, -1])
    out["energy"] = abs(float(sol.energy) - energy_re) / energy_re
    out["energy_value"] = energy_re
    out["Lambda"] = float(np.max(np.abs(np.asarray(m["Lambda"]) - lam_re)) / max(np.max(np.abs(lam_re)), 1e-300))
    if closed:
        gaps += [float(np.linalg.norm(g_re[-1] - g_re[0]) / L), float(np.linalg.norm(t_re[-1] - t_re[0]))]
    else:
        for index, which in ((0, "start"), (-1, "end")):
            e = problem["ends"].get(which, {})
            if e.get("position") is not None:
                gaps.append(float(np.linalg.norm(g_re[index] - np.asarray(e["position"])) / L))
            if e.get("tangent") is not None:
                t = np.asarray(e["tangent"], dtype=float)
                gaps.append(float(np.linalg.norm(t_re[index] - t / np.linalg.norm(t))))
    out["closure"] = max(gaps) if gaps else 0.0
    return out


def assert_agrees(sol, position_tol: float | None = None) -> dict:
    """Assert that a solved :class:`Solution` agrees with its independent re-integration, to bounds that its
    discretisation justifies; returns the figures of :func:`check`.

    The refinement certifies the distance between the collocation curve and a re-integration at the samples
    (``position``), the closure, holonomy and energy to the requested tol (the energy error is h^(2d), far
    below). Tangent and curvature are the first and second derivatives of the degree-d state polynomials on
    intervals of length ≥ L/N: by Markov's inequality, differentiating a polynomial error e of degree d on such
    an interval multiplies it by at most M = 2d²N, so |ΔT| ≤ M·tol and |Δκ|·L ≤ M²·tol (Λ = ½ϱκ² ∓ ⟨a, T⟩:
    relative to max |Λ| at most twice the relative κ bound plus the tangent bound). The stiffness is the same
    function evaluated twice (rounding), μ the same formula at the same start point (rounding), and μ is
    conserved by the exact flow, so its drift is the integrator's error (rtol 1e-12 on O(1) numbers)."""
    tol = float(sol.solver["tol"])
    N, d = int(sol.solver["intervals"]), int(sol.solver["degree"])
    markov = 2 * d * d * N
    r = check(sol)
    kappa_L = max(r["kappa_max"] * sol.length, 1e-12)
    bounds = {"position": tol if position_tol is None else position_tol, "closure": tol, "energy": tol,
              "stiffness": 1e-12, "tangent": markov * tol, "curvature": markov ** 2 * tol / kappa_L,
              "Lambda": 2 * markov ** 2 * tol / kappa_L + markov * tol,
              "mu": 1e-12, "mu_drift": 1e-9, "holonomy": tol}
    for key, bound in bounds.items():
        if key in r:
            assert r[key] <= bound, f"{sol.name}: independent {key} difference {r[key]:.3g} > {bound:.3g} ({r})"
    return r


# ----------------------------------------------------------------------------------------- second variation
# An independent discretisation of planar open rods and of their second variation (numpy and scipy only): the
# curve as its tangent angle θ(s) at N + 1 equally spaced points, B = ½∫ϱθ'² ds by the midpoint rule on the
# differences, the end gap ∫(cos θ, sin θ) ds by the trapezoid rule (both O(h²)); clamped ends fix θ there,
# pinned ends leave it free (the natural condition ϱθ' = 0 comes out of the discrete stationarity).


@dataclass
class ThetaRod:
    """A stationary planar rod on the θ grid: ``theta`` at the N + 1 points s_i = iL/N, the end-gap multipliers
    ``a`` (∇B = a₁∇X + a₂∇Y with X, Y the end gap's components), its energy and Newton's last residual."""

    s: np.ndarray
    theta: np.ndarray
    a: np.ndarray
    energy: float
    residual: float


def _theta_parts(rho: Callable, length: float, n: int):
    s = np.linspace(0.0, length, n + 1)
    h = length / n
    r = np.asarray(rho(0.5 * (s[1:] + s[:-1])), dtype=float)  # ϱ at the midpoints
    w = np.full(n + 1, h)
    w[[0, -1]] = 0.5 * h  # trapezoid weights
    K = np.zeros((n + 1, n + 1))
    i = np.arange(n)
    np.add.at(K, (i, i), r / h)
    np.add.at(K, (i + 1, i + 1), r / h)
    np.add.at(K, (i, i + 1), -r / h)
    np.add.at(K, (i + 1, i), -r / h)
    return s, w, r, K


def _free(n: int, clamped: tuple[bool, bool]) -> np.ndarray:
    """The grid points whose θ is unknown: all but the clamped ends."""
    free = np.ones(n + 1, dtype=bool)
    free[0], free[-1] = not clamped[0], not clamped[1]
    return free


def theta_rod(rho: Callable, length: float, n: int, gap: tuple[float, float], theta: np.ndarray,
              clamped: tuple[bool, bool], a: np.ndarray | None = None, tol: float = 1e-12) -> ThetaRod:
    """Newton on the stationarity of B − a·(∫(cos θ, sin θ) − gap) over θ (the clamped ends' values kept
    from ``theta``, the N + 1 initial values) and a; raises RuntimeError when it does not converge."""
    s, w, r, K = _theta_parts(rho, length, n)
    free = _free(n, clamped)
    th = np.asarray(theta, dtype=float).copy()
    a = np.zeros(2) if a is None else np.asarray(a, dtype=float).copy()
    g = np.asarray(gap, dtype=float)
    m = int(free.sum())
    for _ in range(60):
        J = np.vstack([-w * np.sin(th), w * np.cos(th)])[:, free]  # ∇X, ∇Y
        grad = (K @ th)[free] - J.T @ a
        c = np.array([w @ np.cos(th), w @ np.sin(th)]) - g
        F = np.concatenate([grad, c])
        res = float(np.max(np.abs(F)))
        if res <= tol:
            return ThetaRod(s, th, a, float(0.5 * np.sum(r * np.diff(th) ** 2) / (length / n)), res)
        H = K[np.ix_(free, free)] + np.diag((a[0] * w * np.cos(th) + a[1] * w * np.sin(th))[free])
        A = np.block([[H, -J.T], [J, np.zeros((2, 2))]])
        step = np.linalg.solve(A, -F)
        th[free] += step[:m]
        a += step[m:]
    raise RuntimeError(f"theta_rod: Newton did not converge (residual {res:.3g})")


def theta_second_variation(rho: Callable, length: float, rod: ThetaRod, clamped: tuple[bool, bool],
                           count: int = 4) -> np.ndarray:
    """The ``count`` smallest eigenvalues of the second variation of B at the stationary ``rod`` on the
    linearised end-gap constraints (and the clamped ends): Zᵀ(∇²_θ Lagrangian)Z against the mass of the
    tangent's variation (1/L)∫δθ² ds (trapezoid), Z an orthonormal basis of the constraints' null space; energy
    units, directions normalised as the package's report does (so the two can be compared)."""
    n = len(rod.theta) - 1
    s, w, r, K = _theta_parts(rho, length, n)
    free = _free(n, clamped)
    th, a = rod.theta, rod.a
    H = K + np.diag(a[0] * w * np.cos(th) + a[1] * w * np.sin(th))
    J = np.vstack([-w * np.sin(th), w * np.cos(th)])[:, free]
    Z = np.linalg.qr(J.T, mode="complete")[0][:, 2:]  # orthonormal basis of the null space of J
    A = Z.T @ H[np.ix_(free, free)] @ Z
    C = np.linalg.cholesky(Z.T @ (w[free, None] / length * Z))
    Ci = np.linalg.inv(C)
    return np.linalg.eigvalsh(Ci @ A @ Ci.T)[:count]
