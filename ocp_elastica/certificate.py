"""Independent certificate of a solve: re-integrate the Euler–Lagrange ODE with cvodes from the reported
start point, tangent and constants, and measure how far the re-integrated curve is from the collocation
curve and from the end conditions. Nothing here reads the collocation polynomials except for comparison.
"""

from __future__ import annotations

import math

import numpy as np

from . import equations as eq
from .integrate import INTEGRATOR, integrate
from .problem import Problem
from .stiffness import Profile, reference_stiffness


def _end_gaps(problem: Problem, position: np.ndarray, tangent: np.ndarray, moment_at, force: float,
              rho_ref: float) -> dict[str, float]:
    """Closure gaps (closed) or end-condition violations (open) of a re-integrated curve, dimensionless:
    positions / L, tangents, the bending moment |ϱT'| = ``moment_at(index)`` · L/ϱ_ref at a free tangent,
    the force |a| · L²/ϱ_ref at a free position."""
    L = problem.length
    if problem.closed:
        return {"position": float(np.linalg.norm(position[-1] - position[0]) / L),
                "tangent": float(np.linalg.norm(tangent[-1] - tangent[0]))}
    gaps: dict[str, float] = {}
    for index, which in ((0, "start"), (-1, "end")):
        e = problem.ends[which]
        if e["position"] is not None:
            gaps[f"{which}.position"] = float(np.linalg.norm(position[index] - e["position"]) / L)
        else:
            gaps[f"{which}.force"] = force * L * L / rho_ref
        if e["tangent"] is not None:
            gaps[f"{which}.tangent"] = float(np.linalg.norm(tangent[index] - e["tangent"]))
        else:
            gaps[f"{which}.moment"] = moment_at(index) * L / rho_ref
    return gaps


def failed(reason: str) -> dict:
    """The certificate of a curve whose re-integration failed: infinite figures and the reason."""
    return {"deviation": math.inf, "closure": math.inf, "gaps": {}, "turning_number": None, "end_position": None,
            "integrator": f"cvodes: {reason}"}


def planar_certificate(problem: Problem, profile: Profile, a: np.ndarray, c: float, s: np.ndarray,
                       theta: np.ndarray, position: np.ndarray) -> dict:
    """Certificate figures of a planar solution sampled at ``s`` (physical units).

    Returns ``deviation`` (max |γ_reint − γ| / L over the samples), ``closure`` (closed: max of
    |γ(L) − γ(0)|/L and |T(L) − T(0)|; open: largest violation of the end conditions — positions /L,
    tangents, and ϱκ·L/ϱ_ref at free tangents), ``turning_number`` of the re-integrated curve and
    the end values.
    """
    L = problem.length
    x0 = np.array([theta[0], position[0, 0], position[0, 1]])
    constants = np.array([a[0], a[1], c])
    try:
        re = integrate(eq.planar_el_rhs_packed, 3, profile, constants, x0, s)
    except RuntimeError as exc:
        return failed(str(exc))
    deviation = float(np.max(np.linalg.norm(re[:, 1:3] - position, axis=1)) / L)
    tangent = np.column_stack([np.cos(re[:, 0]), np.sin(re[:, 0])])
    rho_ref = reference_stiffness(profile, L)
    gaps = _end_gaps(problem, re[:, 1:3], tangent, lambda i: abs(float(eq.planar_moment(re[i, 1:3], a, c))),
                     float(np.linalg.norm(a)), rho_ref)
    turning = None
    if problem.closed:
        turning = (re[-1, 0] - re[0, 0]) / (2 * math.pi)
        gaps["turning_number"] = float(abs(turning - problem.curve["turning_number"]))
    return {"deviation": deviation, "closure": max(gaps.values()) if gaps else 0.0, "gaps": gaps,
            "turning_number": None if turning is None else float(turning),
            "end_position": re[-1, 1:3].tolist(), "integrator": INTEGRATOR}


def holonomy_angle(z: np.ndarray, w: np.ndarray, t: np.ndarray) -> float:
    """The angle h ∈ [0, 2π) with z = cos h·w + sin h·t×w (Definition of holonomy, z the transported normal)."""
    return float(math.atan2(np.dot(z, np.cross(t, w)), np.dot(z, w)) % (2 * math.pi))


def wrapped(angle: float) -> float:
    """|angle| reduced to [0, π]."""
    return abs((angle + math.pi) % (2 * math.pi) - math.pi)


def spatial_certificate(problem: Problem, profile: Profile, a: np.ndarray, b: np.ndarray, s: np.ndarray,
                        position: np.ndarray, tangent0: np.ndarray, normal0: np.ndarray) -> dict:
    """Certificate figures of a spatial solution sampled at ``s`` (physical units): re-integrate condition 4
    with a transported parallel normal from γ(0), T(0), U(0) and the constants.

    Returns ``deviation`` (max |γ_reint − γ|/L), ``closure`` (largest end-condition violation: positions /L,
    tangents, holonomy angle, ϱ|T'|·L/ϱ_ref at free tangents, |a|L²/ϱ_ref at free positions, |μ|L/ϱ_ref for an
    open curve without holonomy constraint), ``holonomy`` of the re-integrated curve (closed curves, or open
    ones with both end normals), ``mu_drift`` = max |μ(s) − μ(0)|·L/ϱ_ref along it."""
    L = problem.length
    x0 = np.concatenate([position[0], tangent0, normal0])
    try:
        re = integrate(eq.spatial_el_rhs_packed, 9, profile,
                       np.concatenate([a, b]), x0, s)
    except RuntimeError as exc:
        return {**failed(str(exc)), "holonomy": None, "mu_drift": math.inf}
    rho_ref = reference_stiffness(profile, L)
    deviation = float(np.max(np.linalg.norm(re[:, 0:3] - position, axis=1)) / L)
    n = len(re)
    mu = eq.pointwise(eq.spatial_mu, re[:, 0:3], re[:, 3:6], np.broadcast_to(a, (n, 3)),
                      np.broadcast_to(b, (n, 3))).ravel()
    mu_drift = float(np.max(np.abs(mu - mu[0])) * L / rho_ref)
    gaps = _end_gaps(problem, re[:, 0:3], re[:, 3:6],
                     lambda i: float(np.linalg.norm(np.cross(np.asarray(eq.spatial_moment(re[i, 0:3], a, b)).ravel(),
                                                             re[i, 3:6]))),
                     float(np.linalg.norm(a)), rho_ref)
    holonomy = None
    prescribed = problem.curve["holonomy"]
    ends = problem.ends
    if problem.closed:
        holonomy = holonomy_angle(re[-1, 6:9], re[0, 6:9], re[0, 3:6])
    else:
        if ends["start"]["normal"] is not None and ends["end"]["normal"] is not None:
            holonomy = holonomy_angle(re[-1, 6:9], np.asarray(ends["end"]["normal"]), re[-1, 3:6])
        if prescribed is None:
            gaps["twist.mu"] = abs(float(mu[0])) * L / rho_ref
    if prescribed is not None and holonomy is not None:
        gaps["holonomy"] = wrapped(holonomy - prescribed)
    return {"deviation": deviation, "closure": max(gaps.values()) if gaps else 0.0, "gaps": gaps,
            "holonomy": holonomy, "mu_drift": mu_drift, "end_position": re[-1, 0:3].tolist(),
            "integrator": INTEGRATOR}


def necessary_condition_check(rho: np.ndarray, position: np.ndarray, tangent: np.ndarray, dtangent: np.ndarray,
                              a: np.ndarray, b: np.ndarray, mu: float) -> dict:
    """The paper's necessary condition for a holonomy-constrained elastic curve, ϱ⟨γ'×γ'', a×γ + b − μT⟩ ≥ 0
    (corollary after the equivalence theorem, :func:`ocp_elastica.equations.necessary_condition`), on n
    samples: ``rho`` (n,), ``position``, ``tangent``, ``dtangent`` = T' (n, 3), the constants a, b (3,) and μ,
    all in the same (physical or scaled) units. Returns ``min`` (the smallest value), ``passed`` (min ≥ −1e-6
    of the largest |value|: rounding) and a ``note``."""
    n = len(rho)
    values = eq.pointwise(eq.necessary_condition, rho, position, tangent, dtangent, np.broadcast_to(a, (n, 3)),
                          np.broadcast_to(b, (n, 3)), np.full(n, mu)).ravel()
    return {"min": float(np.min(values)),
            "passed": bool(np.min(values) >= -1e-6 * max(np.max(np.abs(values)), 1e-300)),
            "note": "ϱ⟨γ'×γ'', a×γ + b − μT⟩ ≥ 0 (> 0 where κ ≠ 0), corollary after the equivalence theorem"}
