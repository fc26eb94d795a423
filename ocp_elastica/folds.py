"""A fold of a continued branch located on its step, and the error of its parameter value.

Near a fold the branch is λ(s) = λ* + ½λ̈(s − s*)², λ̇(s) = λ̈(s − s*). :func:`locate` (on the branch's mesh) brings
a point near the zero of λ̇ by the secant method on the arclength (each iterate a corrector solve on the hyperplane
normal to the latest point's tangent), to within δ = ``DELTA`` of the step: the fold's point. It does not
iterate on λ̇ to the end: near a fold the tangent's λ̇ and the corrector's λ right at the fold are the least well
determined (on the symmetric clamped strip the corrector's λ there scatters by up to 1e-7 between starts,
residual 1e-13 or not: that fold is close to a bifurcation, ⟨u, ∂g/∂λ⟩ = 5e-8·|u||∂g/∂λ| with u the left null
vector of ∂g/∂w). The fold value λ* is read off λ alone, a few δ away from the fold (:func:`_vertex`): the
stationary value of the least-squares quartic through the corrected λ at the offsets ±δ, ±2δ, ±3δ from the point
on hyperplanes normal to the tangent of the step's end nearer the fold (at the point itself the tangent may be the
crossing branch's), its error the distance from the cubic's extreme plus the quartic's misfit. That value is the
event's parameter. :func:`mesh_error` reads the fold value of the halved mesh (the mesh check's Solver) the same
way from the interpolated point: its difference from the located one estimates the discretisation error of λ*
(Gauss–Legendre converges as h^(2d), so the halved mesh's fold is the far more accurate one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .continuation import _State
    from .corrector import _Bordered
    from .solve import Solver

FOLD_ITERATIONS = 12  # secant iterations that bring a point near a fold (each a corrector, no re-solve)
DELTA = 1e-2  # the fit's spacing of offsets, a fraction of the step (the secant stops within it)
RECENTRE = 2  # fits again around the extreme when it lies beyond the offsets ±3δ (and within a step)


@dataclass
class Fold:
    """A located fold on the branch's mesh: the corrector's point (w, λ), its unit tangent, the arclength ``s``
    from the step's first point, the corrector's iterations, λ̈ (dλ̇/ds over the step), the fit's spacing
    ``delta`` and ``direction``, the fold value ``vertex`` (:func:`_vertex`; None when it failed) and the
    location's own error bound ``algebraic`` (of the vertex, or of λ without one)."""

    w: np.ndarray
    lam: float
    tangent: tuple[np.ndarray, float]
    s: float
    iterations: int
    curvature: float
    delta: float
    direction: tuple[np.ndarray, float]
    vertex: float | None
    algebraic: float

    @property
    def parameter(self) -> float:
        """The fold value: the vertex, else the point's λ."""
        return self.lam if self.vertex is None else self.vertex


def locate(bordered: "_Bordered", old: "_State", new: "_State", tol: float) -> Fold | None:
    """The fold between the accepted states ``old`` and ``new`` (λ̇ of opposite signs, ``new`` at arclength
    ``new.point.s``): secant iterations on the arclength from the end of the step with the smaller |λ̇|, each a
    corrector of residual ``tol`` from the latest point along its own tangent (second-order predictor, its bend
    from the last two tangents), kept inside the step's bracket (bisection otherwise), until a step is shorter
    than δ = ``DELTA``·step (or after ``FOLD_ITERATIONS``): that is the fold's point; then the fold value by
    :func:`_vertex` around it along the tangent of the step's end nearer the fold, fitted again around the
    extreme it finds when that lies beyond the offsets but within a step, and the fold's point moved to the
    extreme's offset when that brings its λ closer to the value (when the fit fails, the point's λ, its error
    bound λ̇²/(2|λ̈|) plus its corrector's next δλ). None if no corrector converged."""
    h = new.point.s - old.point.s
    delta = DELTA * abs(h)
    a = (old.w, old.lam, old.tangent, 0.0)
    b = (new.w, new.lam, new.tangent, h)
    q, p = (a, b) if abs(a[2][1]) >= abs(b[2][1]) else (b, a)  # p: the latest point, q: the one before
    direction = p[2]  # the fits' direction: a regular point's tangent (at the fold it may be the crossing branch's)
    (s_a, f_a), (s_b, _) = sorted([(a[3], a[2][1]), (b[3], b[2][1])])
    d = (p[2][1] - q[2][1]) / (p[3] - q[3])
    near, its = None, 0
    for _ in range(FOLD_ITERATIONS):
        s_next = p[3] - p[2][1] / d if d != 0 else 0.5 * (s_a + s_b)
        if not s_a < s_next < s_b:
            s_next = 0.5 * (s_a + s_b)
        sigma = s_next - p[3]
        bend = (p[2][0] - q[2][0]) / (p[3] - q[3])
        got = bordered.correct(p[0] + sigma * p[2][0] + 0.5 * sigma * sigma * bend,
                               p[1] + sigma * p[2][1] + 0.5 * sigma * sigma * d, p[2], tol)
        if got is None:
            break
        w, lam, its = got
        q, p = p, (w, lam, bordered.tangent(w, lam, p[2]), s_next)
        d, near = (p[2][1] - q[2][1]) / (p[3] - q[3]), p
        if p[2][1] * f_a > 0:
            s_a, f_a = s_next, p[2][1]
        else:
            s_b = s_next
        if abs(sigma) <= delta:
            break
    curvature = (b[2][1] - a[2][1]) / h  # λ̈ over the step (the secant's last one is noise near a degenerate fold)
    if near is None or curvature == 0:
        return None
    w, lam, tangent, s = near
    for _ in range(RECENTRE + 1):
        vertex = _vertex(bordered, w, lam, direction, curvature, delta, tol)
        if vertex is None or abs(vertex[2]) <= 3 * delta or abs(vertex[2]) > abs(h):
            break
        # the extreme lies beyond the offsets but within a step (the secant's point was still far): fit again there
        got = _along(bordered, w, lam, direction, curvature, vertex[2], tol)
        if got is None:
            vertex = None
            break
        w, lam, its = got
        tangent, s = bordered.tangent(w, lam, direction), s + vertex[2]
    if vertex is None or abs(vertex[2]) > 3 * delta:  # the point's λ, its error the λ̇ left there and its residual
        return Fold(w, lam, tangent, s, its, curvature, delta, direction, None,
                    tangent[1] ** 2 / (2 * abs(curvature)) + _next_step(bordered, w, lam, tangent))
    got = _along(bordered, w, lam, direction, curvature, vertex[2], tol)
    if got is not None and abs(got[1] - vertex[0]) < abs(lam - vertex[0]):  # the point at the extreme's offset
        w, lam, its = got
        tangent, s = bordered.tangent(w, lam, direction), s + vertex[2]
    return Fold(w, lam, tangent, s, its, curvature, delta, direction, vertex[0], vertex[1])


def _along(bordered: "_Bordered", w: np.ndarray, lam: float, direction: tuple[np.ndarray, float], curvature: float,
           sigma: float, tol: float) -> tuple[np.ndarray, float, int] | None:
    """The corrector on the hyperplane normal to ``direction`` at the offset ``sigma`` from (w, λ) (second-order
    predictor in λ with ``curvature`` λ̈)."""
    got = bordered.correct(w + sigma * direction[0], lam + sigma * direction[1] + 0.5 * sigma * sigma * curvature,
                           direction, tol)
    return None if got is None else (got[0], float(got[1]), got[2])


def _vertex(bordered: "_Bordered", w: np.ndarray, lam: float, direction: tuple[np.ndarray, float], curvature: float,
            delta: float, tol: float) -> tuple[float, float, float] | None:
    """(λ_v, error, offset): the extreme value of λ along the branch near (w, λ), from the corrected λ at the
    arclength offsets ±δ, ±2δ, ±3δ along ``direction`` (each a corrector on the hyperplane normal to it;
    ``curvature`` λ̈ the predictor's): the stationary value of their least-squares quartic in the offset, as its
    error the distance from the least-squares cubic's extreme plus the quartic's largest misfit, and the
    extreme's offset. The point (w, λ) itself is not among them: right at the fold the hyperplane's corrector is
    the least well conditioned. None when a corrector fails or the values have no maximum or minimum."""
    x = np.array([-3.0, -2.0, -1.0, 1.0, 2.0, 3.0])
    values = []
    for sigma in x * delta:
        got = _along(bordered, w, lam, direction, curvature, sigma, tol)
        if got is None:
            return None
        values.append(got[1] - lam)
    quadratic = np.polyfit(x, values, 2)
    if quadratic[0] == 0:
        return None
    quartic = np.polyfit(x, values, 4)
    slope, bend = np.polyder(quartic), np.polyder(quartic, 2)
    top = parabola_top = -quadratic[1] / (2 * quadratic[0])
    for _ in range(8):  # Newton on the quartic's derivative from the parabola's vertex
        top -= np.polyval(slope, top) / np.polyval(bend, top)
    if not abs(top) <= 3.0:  # beyond the offsets: the parabola's vertex says where (the quartic may not)
        return (math.nan, math.inf, parabola_top * delta) if math.isfinite(parabola_top) else None
    value = float(np.polyval(quartic, top))
    cubic = np.polyfit(x, values, 3)
    lower = top
    for _ in range(8):  # the cubic's extreme next to the quartic's
        lower -= np.polyval(np.polyder(cubic), lower) / np.polyval(np.polyder(cubic, 2), lower)
    misfit = float(np.max(np.abs(np.polyval(quartic, x) - values)))
    return lam + value, abs(value - float(np.polyval(cubic, lower))) + misfit, top * delta


def _next_step(bordered: "_Bordered", w: np.ndarray, lam: float, tangent: tuple[np.ndarray, float]) -> float:
    """|δλ| of one more Newton step of the bordered system at the corrector's point (the arclength row held at
    zero): the λ error its residual leaves."""
    p = bordered.values(lam)
    r = np.asarray(bordered.g(w, p)).ravel()
    z = bordered.solve(w, lam, p, bordered.slope(lam), tangent[0], tangent[1], -np.append(r, 0.0))
    return abs(float(z[-1])) if np.all(np.isfinite(z)) else math.inf


def mesh_error(coarse: "Solver", fine: "Solver", fine_bordered: "_Bordered", fold: Fold, tol: float) -> float | None:
    """|λ*_h/2 − λ*_h| plus its fit's error: the fold value of the halved mesh (the Solver ``fine`` and its
    corrector ``fine_bordered``) against the located one (``fold``'s vertex, on the Solver ``coarse``'s mesh). A
    corrector from the interpolated fold on the hyperplane normal to the interpolated direction of its fit, then
    :func:`_vertex` along it (the maximum or minimum of λ on the branch, whatever the parametrisation);
    None when a corrector fails or ``fold`` has no vertex."""
    from .trajectory import Trajectory

    def on_fine(w: np.ndarray) -> np.ndarray:
        return fine._interpolated_w(Trajectory.from_nlp(coarse.grid, coarse.layout, w))

    w0 = on_fine(fold.w)
    tw = on_fine(fold.w + fold.direction[0]) - w0  # the interpolation is linear in w
    norm = math.sqrt(fine_bordered.theta * float(tw @ tw) + fold.direction[1] ** 2)
    tangent = (tw / norm, fold.direction[1] / norm)
    got = fine_bordered.correct(w0, fold.lam, tangent, tol)
    if got is None:
        return None
    vertex = _vertex(fine_bordered, got[0], got[1], tangent, fold.curvature, fold.delta, tol)
    if vertex is None or fold.vertex is None or abs(vertex[2]) > 3 * fold.delta:
        return None
    return abs(vertex[0] - fold.vertex) + vertex[1]
