"""Independent certificate of a solve: re-integrate the Euler–Lagrange ODE with cvodes from the reported
start point, tangent and constants, and measure how far the re-integrated curve is from the collocation
curve and from the end conditions. Nothing here reads the collocation polynomials except for comparison.
"""

from __future__ import annotations

import math

import numpy as np

from . import equations as eq
from .integrate import integrate
from .problem import Problem
from .stiffness import Profile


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
    re = integrate(lambda x, rho, k: eq.planar_el_rhs(x, rho, k[0:2], k[2]), 3, profile, constants, x0, s)
    deviation = float(np.max(np.linalg.norm(re[:, 1:3] - position, axis=1)) / L)
    tangent = np.column_stack([np.cos(re[:, 0]), np.sin(re[:, 0])])
    rho, _ = profile.evaluate(np.array([0.0, L]))
    rho_ref = float(np.mean(profile.evaluate(np.linspace(0.0, L, 257))[0]))
    gaps: dict[str, float] = {}
    turning = None
    if problem.closed:
        gaps["position"] = float(np.linalg.norm(re[-1, 1:3] - re[0, 1:3]) / L)
        gaps["tangent"] = float(np.linalg.norm(tangent[-1] - tangent[0]))
        turning = (re[-1, 0] - re[0, 0]) / (2 * math.pi)
        gaps["turning_number"] = float(abs(turning - problem.curve["turning_number"]))
    else:
        for index, which in ((0, "start"), (-1, "end")):
            e = problem.ends[which]
            if e["position"] is not None:
                gaps[f"{which}.position"] = float(np.linalg.norm(re[index, 1:3] - e["position"]) / L)
            if e["tangent"] is not None:
                gaps[f"{which}.tangent"] = float(np.linalg.norm(tangent[index] - e["tangent"]))
            else:
                moment = float(eq.planar_moment(re[index, 1:3], a, c))
                gaps[f"{which}.moment"] = abs(moment) * L / rho_ref
            if e["position"] is None:
                gaps[f"{which}.force"] = float(np.linalg.norm(a)) * L * L / rho_ref
    return {"deviation": deviation, "closure": max(gaps.values()) if gaps else 0.0, "gaps": gaps,
            "turning_number": None if turning is None else float(turning),
            "end_position": re[-1, 1:3].tolist(), "integrator": "cvodes (BDF), rtol = atol = 1e-13"}
