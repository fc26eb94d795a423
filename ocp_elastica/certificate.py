"""Independent certificate of a solve: re-integrate the Euler–Lagrange ODE with cvodes from the reported
start point, tangent and constants, and measure how far the re-integrated curve is from the collocation
curve and from the end conditions, field by field (position, tangent, curvature, Λ). Nothing here reads the
collocation polynomials except for comparison. A :class:`Certificate` is immutable; its :meth:`to_json` is the
``certificate`` table of the solution file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from . import equations as eq
from .curves.layouts import layout_for
from .integrate import RTOL, integrate, integrator_text
from .problem import Problem
from .stiffness import Profile, reference_stiffness


@dataclass(frozen=True)
class Certificate:
    """The figures of a re-integration, dimensionless: ``deviation`` max |γ − γ_re| / L, ``tangent``
    max |T − T_re|, ``curvature`` max |κ − κ_re| / max |κ_re| (3-D: the curvature vector T'), ``Lambda``
    max |Λ − Λ_re| / Λ_scale with Λ_scale = max ½ϱ|κ_re|² + |a| — each between the reported (reconstructed) curve
    and the re-integrated one on the certificate's grid (NaN where the caller gave no such field); ``closure``
    the largest end-condition violation with each one in ``gaps``; ``integrator``; 2-D: ``turning_number`` of
    the re-integrated curve; ``rtol`` the cvodes rtol = atol used; 3-D: ``holonomy`` (radians or None), ``mu_drift`` (max |μ(s) − μ(0)|·L/ϱ_ref; None
    for a plane curve) and
    ``necessary_condition`` (set by the geometry). ``reintegrated``: the re-integrated fields on the grid
    (``sigma``, ``position``, ``tangent``, ``curvature``, ``Lambda``, physical units; not written to JSON),
    compared by the refinement across meshes."""

    dimension: int
    deviation: float
    closure: float
    gaps: dict
    integrator: str
    tangent: float = math.nan
    curvature: float = math.nan
    Lambda: float = math.nan
    end_position: list | None = None
    turning_number: float | None = None
    holonomy: float | None = None
    mu_drift: float | None = None
    rtol: float = RTOL
    necessary_condition: dict | None = None
    reintegrated: dict | None = field(default=None, repr=False, compare=False)

    def fields(self) -> dict[str, float]:
        """The per-field deviations {position, tangent, curvature, Lambda} that were measured (not NaN)."""
        out = {"position": self.deviation, "tangent": self.tangent, "curvature": self.curvature,
               "Lambda": self.Lambda}
        return {k: v for k, v in out.items() if not math.isnan(v)}

    def worst(self) -> float:
        """The largest figure the verdict compares with tol: every field's deviation, the closure, the μ drift."""
        return max([*self.fields().values(), self.closure] + ([] if self.mu_drift is None else [self.mu_drift]))

    def with_(self, **changes) -> "Certificate":
        """A copy with ``changes``."""
        return replace(self, **changes)

    def to_json(self) -> dict:
        """The solution file's ``certificate`` table (today's keys; per-field deviations added; NaN → None)."""
        out = {"deviation": self.deviation, "closure": self.closure, "gaps": self.gaps,
               "end_position": self.end_position, "integrator": self.integrator, "rtol": self.rtol,
               **{k: (None if math.isnan(v) else v) for k, v in
                  (("tangent", self.tangent), ("curvature", self.curvature), ("Lambda", self.Lambda))}}
        for key in layout_for(self.dimension).certificate_keys:  # 2-D: the turning number; 3-D: holonomy, μ drift
            out[key] = getattr(self, key)
        if self.necessary_condition is not None:
            out["necessary_condition"] = self.necessary_condition
        return out


def _field_deviations(reported: dict, re: dict, a: np.ndarray, L: float) -> dict[str, float]:
    """Per-field deviations of the ``reported`` fields from the re-integrated ones ``re`` (both with
    ``tangent`` (n × m), optionally ``curvature`` and ``Lambda``): see :class:`Certificate`."""
    out = {"tangent": float(np.max(np.linalg.norm(reported["tangent"] - re["tangent"], axis=1)))}
    if reported.get("curvature") is not None:
        k_re = re["curvature"].reshape(len(re["rho"]), -1)
        diff = np.linalg.norm(np.asarray(reported["curvature"]).reshape(k_re.shape) - k_re, axis=1)
        out["curvature"] = float(np.max(diff) / max(np.max(np.linalg.norm(k_re, axis=1)), 1e-300 / L))
        scale = np.max(0.5 * re["rho"] * np.sum(k_re ** 2, axis=1)) + float(np.linalg.norm(a))
        out["Lambda"] = float(np.max(np.abs(reported["Lambda"] - re["Lambda"])) / max(scale, 1e-300))
    return out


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


def failed(reason: str, dimension: int) -> Certificate:
    """The certificate of a curve whose re-integration failed: infinite figures and the reason."""
    return Certificate(dimension, math.inf, math.inf, {}, f"cvodes: {reason}", math.inf, math.inf, math.inf,
                       mu_drift=math.inf)


def planar_certificate(problem: Problem, profile: Profile, a: np.ndarray, c: float, s: np.ndarray,
                       theta: np.ndarray, position: np.ndarray, curvature: np.ndarray | None = None,
                       lam: np.ndarray | None = None, rtol: float = RTOL, rho: np.ndarray | None = None,
                       rho_ref: float | None = None, ends_turning: float | None = None) -> Certificate:
    """Certificate of a planar solution sampled at ``s`` (physical units): re-integrate the Hafner theorem's
    ODE from θ(0), γ(0) with (a, c) by cvodes at rtol = atol = ``rtol`` and compare ``theta``, ``position`` and,
    when given, the signed ``curvature`` κ and ``lam`` (Λ) with it. ``rho``, ``rho_ref``: ϱ at ``s`` and
    :func:`~ocp_elastica.stiffness.reference_stiffness` when the caller has them (else computed here).

    ``deviation`` is max |γ_reint − γ| / L over the samples, ``closure`` (closed: max of |γ(L) − γ(0)|/L,
    |T(L) − T(0)| and the turning number's; open: largest violation of the end conditions — positions /L,
    tangents, and ϱκ·L/ϱ_ref at free tangents, and with ``ends_turning`` — the turning (θ(L) − θ(0))/2π that an
    open curve's two prescribed tangents impose — the re-integrated curve's distance from it in turns, which the
    tangents alone cannot see: a curve with one loop more has the same end tangents), ``turning_number`` that of
    the re-integrated curve.
    """
    L = problem.length
    x0 = np.array([theta[0], position[0, 0], position[0, 1]])
    constants = np.array([a[0], a[1], c])
    try:
        re = integrate(eq.planar_el_rhs_packed, 3, profile, constants, x0, s, rtol, rtol)
    except RuntimeError as exc:
        return failed(str(exc), 2)
    n = len(s)
    deviation = float(np.max(np.linalg.norm(re[:, 1:3] - position, axis=1)) / L)
    tangent = np.column_stack([np.cos(re[:, 0]), np.sin(re[:, 0])])
    rho = profile.evaluate(s)[0] if rho is None else rho
    kappa = eq.pointwise(eq.planar_el_rhs_packed, re, rho, np.broadcast_to(constants, (n, 3)))[:, 0]
    reint = {"sigma": s / L, "position": re[:, 1:3], "tangent": tangent, "curvature": kappa, "rho": rho,
             "Lambda": eq.pointwise(eq.planar_lambda, rho, kappa, np.broadcast_to(a, (n, 2)), tangent).ravel()}
    reported = {"tangent": np.column_stack([np.cos(theta), np.sin(theta)]), "curvature": curvature, "Lambda": lam}
    rho_ref = reference_stiffness(profile, L) if rho_ref is None else rho_ref
    moments = np.abs(eq.pointwise(eq.planar_moment, re[[0, -1], 1:3], np.broadcast_to(a, (2, 2)), np.full(2, c)))
    gaps = _end_gaps(problem, re[:, 1:3], tangent, lambda i: float(moments[i, 0]), float(np.linalg.norm(a)), rho_ref)
    turning = None
    if problem.closed:
        turning = (re[-1, 0] - re[0, 0]) / (2 * math.pi)
        gaps["turning_number"] = float(abs(turning - problem.curve["turning_number"]))
    elif ends_turning is not None:
        gaps["end.turning"] = float(abs((re[-1, 0] - re[0, 0]) / (2 * math.pi) - ends_turning))
    return Certificate(2, deviation, max(gaps.values()) if gaps else 0.0, gaps, integrator_text(rtol),
                       **_field_deviations(reported, reint, a, L), end_position=re[-1, 1:3].tolist(),
                       turning_number=None if turning is None else float(turning), rtol=rtol, reintegrated=reint)


def holonomy_angle(z: np.ndarray, w: np.ndarray, t: np.ndarray) -> float:
    """The angle h ∈ [0, 2π) with z = cos h·w + sin h·t×w (Definition of holonomy, z the transported normal)."""
    h = math.atan2(np.dot(z, np.cross(t, w)), np.dot(z, w)) % (2 * math.pi)
    return float(h) if h < 2 * math.pi else 0.0  # a sine of −1e-17 reduces to 2π in floating point


def wrapped(angle: float) -> float:
    """|angle| reduced to [0, π]."""
    return abs((angle + math.pi) % (2 * math.pi) - math.pi)


def spatial_certificate(problem: Problem, profile: Profile, a: np.ndarray, b: np.ndarray, s: np.ndarray,
                        position: np.ndarray, tangent0: np.ndarray, normal0: np.ndarray,
                        tangent: np.ndarray | None = None, dtangent: np.ndarray | None = None,
                        lam: np.ndarray | None = None, rtol: float = RTOL, rho: np.ndarray | None = None,
                        rho_ref: float | None = None) -> Certificate:
    """Certificate figures of a spatial solution sampled at ``s`` (physical units): re-integrate condition 4
    with a transported parallel normal from γ(0), T(0), U(0) and the constants by cvodes at rtol = atol =
    ``rtol``.

    Returns ``deviation`` (max |γ_reint − γ|/L), ``closure`` (largest end-condition violation: positions /L,
    tangents, holonomy angle, ϱ|T'|·L/ϱ_ref at free tangents, |a|L²/ϱ_ref at free positions, |μ|L/ϱ_ref for an
    open curve without holonomy constraint), ``holonomy`` of the re-integrated curve (closed curves, or open
    ones with both end normals), ``mu_drift`` = max |μ(s) − μ(0)|·L/ϱ_ref along it; with ``tangent`` (n × 3),
    ``dtangent`` T' (n × 3) and ``lam`` (Λ) at ``s`` their deviations too (:class:`Certificate`); ``rho``,
    ``rho_ref`` as in :func:`planar_certificate`."""
    L = problem.length
    x0 = np.concatenate([position[0], tangent0, normal0])
    try:
        re = integrate(eq.spatial_el_rhs_packed, 9, profile, np.concatenate([a, b]), x0, s, rtol, rtol)
    except RuntimeError as exc:
        return failed(str(exc), 3)
    rho_ref = reference_stiffness(profile, L) if rho_ref is None else rho_ref
    deviation = float(np.max(np.linalg.norm(re[:, 0:3] - position, axis=1)) / L)
    n = len(re)
    rho = profile.evaluate(s)[0] if rho is None else rho
    dt_re = eq.pointwise(eq.spatial_el_rhs_packed, re, rho, np.broadcast_to(np.concatenate([a, b]), (n, 6)))[:, 3:6]
    reint = {"sigma": s / L, "position": re[:, 0:3], "tangent": re[:, 3:6], "curvature": dt_re, "rho": rho,
             "Lambda": eq.pointwise(eq.spatial_lambda, rho, np.sum(dt_re ** 2, axis=1), np.broadcast_to(a, (n, 3)),
                                    re[:, 3:6]).ravel()}
    measured = (_field_deviations({"tangent": tangent, "curvature": dtangent, "Lambda": lam}, reint, a, L)
                if tangent is not None else {})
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
    return Certificate(3, deviation, max(gaps.values()) if gaps else 0.0, gaps, integrator_text(rtol), **measured,
                       end_position=re[-1, 0:3].tolist(), holonomy=holonomy, mu_drift=mu_drift, rtol=rtol,
                       reintegrated=reint)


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
