"""The paper's connections with dynamics, computed on a sampled curve (numpy; the equations are in
:mod:`ocp_elastica.equations`):

* vortex filament flow (section Vortex Filament Flow, corollary): the filament velocity −ϱT×T' − c₂ϱ'T of a
  holonomy-constrained elastic curve is, modulo T, the velocity field x ↦ ω×x + v of one infinitesimal
  Euclidean motion: :func:`filament_motion` fits (ω, v) by least squares and reports the fit's residual and
  the screw axis;
* pendulum analogy (pendulum theorem): :func:`pendulum_residual` of the tangent angle;
* Hafner's theorem: the inflection points lie on ⟨Ja, x⟩ = c: :func:`inflection_points` (sign changes of κ,
  located on the curve's own interpolant) and :func:`inflection_line_distance`.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from . import equations as eq

C2 = 1.0
"""c₂ of the filament's tangential velocity (Padilla et al.'s constant). The fit is modulo T, so the residual
and the motion do not depend on it."""
KAPPA_FLOOR = 1e-6
"""|κ| below this fraction of max |κ| is taken as zero when looking for sign changes: κ is read off the
derivatives of the collocation polynomials, accurate to about h^d, so a zero imposed by the problem (a pinned
end) comes out at that level, not exactly."""
ROOT_STEPS = 30  # at most, per inflection point (regula falsi, Illinois)


def trapezoid_weights(s: np.ndarray) -> np.ndarray:
    """Weights of the trapezoidal rule on the samples ``s``."""
    h = np.diff(s)
    w = np.zeros_like(s)
    w[:-1] += h / 2
    w[1:] += h / 2
    return w


def filament_motion(s: np.ndarray, position: np.ndarray, tangent: np.ndarray, dtangent: np.ndarray,
                    rho: np.ndarray, drho: np.ndarray, length: float) -> dict:
    """Least-squares fit of an infinitesimal Euclidean motion x ↦ ω×x + v to the filament velocity
    V = −ϱT×T' − c₂ϱ'T modulo T: minimise ∫|P(V − ω×γ − v)|² ds, P = I − TTᵀ, over (ω, v).

    Returns ``residual`` = √(∫|P(V − ω×γ − v)|²) / √(∫|PV|²) (≈ 0 on an elastic curve, where ω = −a and
    v = −b), ``rotation`` ω (1/length · stiffness/length: V has units of stiffness/length), ``translation`` v,
    and the screw ``axis``: its unit ``direction`` (ω/|ω|, or v/|v| for a pure translation, when
    |ω|·L ≤ 1e-8·|v|), a ``point`` on it (ω×v/|ω|², None for a translation) and the ``pitch`` ⟨ω, v⟩/|ω|²
    (length; None for a translation). Non-finite samples (a solve that diverged): every number NaN, the axis
    unknown (None), so that the solution reports them as null instead of raising."""
    n = len(s)
    if not all(np.all(np.isfinite(x)) for x in (position, tangent, dtangent, rho, drho)):
        nan = [math.nan] * 3
        return {"residual": math.nan, "rotation": nan, "translation": nan,
                "axis": {"direction": None, "point": None, "pitch": None}}
    velocity = eq.pointwise(eq.filament_velocity, rho, drho, tangent, dtangent, np.full(n, C2))
    centre = np.mean(position, axis=0)
    x = position - centre
    unit = tangent / np.linalg.norm(tangent, axis=1)[:, None]  # |T| = 1 to the interpolant's accuracy only
    proj = np.eye(3)[None, :, :] - unit[:, :, None] * unit[:, None, :]
    cross = np.zeros((n, 3, 3))  # ω×x = −[x]ₓ ω
    cross[:, 0, 1], cross[:, 0, 2], cross[:, 1, 2] = x[:, 2], -x[:, 1], x[:, 0]
    cross[:, 1, 0], cross[:, 2, 0], cross[:, 2, 1] = -x[:, 2], x[:, 1], -x[:, 0]
    design = np.concatenate([cross, np.broadcast_to(np.eye(3), (n, 3, 3))], axis=2)  # [ω; v'] ↦ ω×x + v'
    root_w = np.sqrt(trapezoid_weights(s))[:, None, None]
    lhs = (root_w * proj @ design).reshape(3 * n, 6)
    rhs = (root_w[:, :, 0] * np.einsum("nij,nj->ni", proj, velocity)).reshape(3 * n)
    scale = np.ones(6)
    scale[:3] = 1.0 / length  # columns of ω carry positions: equilibrate them against those of v
    z, *_ = np.linalg.lstsq(lhs * scale, rhs, rcond=1e-12)
    z *= scale
    norm = float(np.linalg.norm(rhs))
    residual = float(np.linalg.norm(lhs @ z - rhs) / norm) if norm > 0 else 0.0
    omega = z[:3]
    v = z[3:] - np.cross(omega, centre)  # the motion about the origin: ω×(x − centre) + v' = ω×x + v
    w2 = float(omega @ omega)
    if np.sqrt(w2) * length > 1e-8 * np.linalg.norm(v) and w2 > 0:
        axis = {"direction": (omega / np.sqrt(w2)).tolist(), "point": (np.cross(omega, v) / w2).tolist(),
                "pitch": float(omega @ v / w2)}
    else:
        nv = float(np.linalg.norm(v))
        axis = {"direction": (v / nv).tolist() if nv > 0 else None, "point": None, "pitch": None}
    return {"residual": residual, "rotation": omega.tolist(), "translation": v.tolist(), "axis": axis}


def pendulum_residual(rho: np.ndarray, drho: np.ndarray, theta: np.ndarray, dtheta: np.ndarray,
                      ddtheta: np.ndarray, a: np.ndarray, length: float) -> float:
    """max |ϱθ'' + ϱ'θ' − ⟨a, JT⟩| over the samples, relative to the largest of max |ϱθ''|, max |ϱ'θ'|, |a|
    and mean(ϱ)/L² (pendulum theorem, :func:`ocp_elastica.equations.pendulum_residual`)."""
    n = len(theta)
    defect = eq.pointwise(eq.pendulum_residual, rho, drho, theta, dtheta, ddtheta,
                          np.broadcast_to(np.asarray(a, dtype=float), (n, 2))).ravel()
    scale = max(float(np.max(np.abs(rho * ddtheta))), float(np.max(np.abs(drho * dtheta))),
                float(np.linalg.norm(a)), float(np.mean(rho)) / length ** 2)
    return float(np.max(np.abs(defect)) / scale)


def sign_changes(curvature: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Brackets (i, j), i < j, of the sign changes of κ over the samples: consecutive samples of strictly
    opposite signs once the samples at the level of κ's accuracy (|κ| ≤ :data:`KAPPA_FLOOR`·max |κ|) are set
    aside, so that a zero that falls on a sample is found once, and neither a straight stretch nor a pinned
    end (κ = 0 there, to the discretisation's accuracy) counts as an inflection."""
    k = np.asarray(curvature, dtype=float)
    if k.size == 0:
        return np.zeros(0, int), np.zeros(0, int)
    kept = np.nonzero(np.abs(k) > KAPPA_FLOOR * float(np.max(np.abs(k))))[0]
    flips = np.nonzero(k[kept[:-1]] * k[kept[1:]] < 0)[0]
    return kept[flips], kept[flips + 1]


def inflection_points(sigma: np.ndarray, curvature: np.ndarray,
                      curvature_at: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """Parameters of the inflection points: each sign change of ``curvature`` over the samples ``sigma``
    (:func:`sign_changes`) narrowed on ``curvature_at`` (the curve's own κ, vectorised over points) by the
    Illinois variant of regula falsi, which keeps the bracket and converges superlinearly (to rounding in a
    dozen steps from a sample spacing)."""
    i, j = sign_changes(curvature)
    k = np.asarray(curvature, dtype=float)
    lo, hi = np.asarray(sigma, dtype=float)[i], np.asarray(sigma, dtype=float)[j]
    f_lo, f_hi = k[i], k[j]
    for _ in range(ROOT_STEPS if len(i) else 0):
        if np.max(np.abs(hi - lo)) <= 1e-15:
            break
        with np.errstate(divide="ignore", invalid="ignore"):  # a converged bracket: fall back to its middle
            x = hi - f_hi * (hi - lo) / (f_hi - f_lo)
        x = np.where(np.isfinite(x) & (x > np.minimum(lo, hi)) & (x < np.maximum(lo, hi)), x, 0.5 * (lo + hi))
        f_x = curvature_at(x)
        flip = np.sign(f_x) != np.sign(f_hi)  # the root is between hi and x: hi becomes the other end
        lo, f_lo = np.where(flip, hi, lo), np.where(flip, f_hi, 0.5 * f_lo)
        hi, f_hi = x, f_x
        done = f_x == 0
        lo, f_lo = np.where(done, x, lo), np.where(done, f_x, f_lo)
    return 0.5 * (lo + hi)


def inflection_line_distance(points: np.ndarray, a: np.ndarray, c: float, length: float,
                             stiffness: float) -> float | None:
    """Largest distance of ``points`` from the line ⟨Ja, x⟩ = c, relative to L (Hafner theorem); None without
    points, or when a vanishes (|a|·L²/ϱ_ref ≤ 1e-12: then there is no line)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    a = np.asarray(a, dtype=float)
    if len(pts) == 0 or np.linalg.norm(a) * length ** 2 / stiffness <= 1e-12:
        return None
    n = len(pts)
    offsets = eq.pointwise(eq.inflection_line_offset, pts, np.broadcast_to(a, (n, 2)), np.full(n, float(c)))
    return float(np.max(np.abs(offsets)) / length)
