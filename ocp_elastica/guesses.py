"""Initial guesses: a curve sampled on a fine arc-length grid (physical units), later interpolated onto
the collocation nodes. Shapes: circle with k turns, figure-eight, straight line, circular arc between the
ends, shooting from the Euler–Lagrange constants (the paper's way), or a previous solution file."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import equations as eq
from .curves.frames import parallel_frame, perpendicular  # noqa: F401  (parallel_frame: re-exported)
from .integrate import GUESS_STEPS, GUESS_TOL, integrate
from .problem import Problem
from .solution import read_guess_file
from .stiffness import Profile

FINE = 2001
SAMPLES_PER_TURN = 64  # a guess of many known turns is sampled at least this finely (its positions are integrated
# by the trapezoid rule and interpolated linearly: 6.7 samples a turn made a 300-turn circle 7 % too small)
J0_FIRST_ZERO = 2.404825557695773  # ∫₀¹ cos(A sin 2πσ) dσ = J₀(A) = 0 closes the figure-eight exactly


@dataclass
class Guess:
    """Samples of a guess: arc length ``s``, ``theta`` (planar tangent angle, unwrapped), ``position``
    (n × dim), ``curvature`` (n) and, when known, the Euler–Lagrange ``constants`` (a₁, a₂, c) in 2-D."""

    s: np.ndarray
    theta: np.ndarray
    position: np.ndarray
    curvature: np.ndarray
    constants: np.ndarray | None = None

    def at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(states (θ, x, y) of shape (3, n), curvature (n)) at the arc lengths ``s`` by linear interpolation."""
        states = np.vstack([np.interp(s, self.s, self.theta), np.interp(s, self.s, self.position[:, 0]),
                            np.interp(s, self.s, self.position[:, 1])])
        return states, np.interp(s, self.s, self.curvature)


def planned_turns(problem: Problem) -> float:
    """The turns of a guess shape that the problem file spells out: a circle's or a helix's ``turns``, a torus
    knot's max(p, q); 0 for the other shapes (a shooting guess's winding is the constants', a wild one's is no
    mesh to resolve)."""
    ini = problem.initial
    return float(abs({"circle": ini.get("turns"), "helix": ini.get("turns"),
                      "torus_knot": max(ini.get("p") or 0, ini.get("q") or 0)}.get(ini["shape"]) or 0))


def samples(problem: Problem) -> int:
    """How many arc-length samples the guess of ``problem`` has: :data:`FINE`, or :data:`SAMPLES_PER_TURN` per
    turn of :func:`planned_turns`."""
    return max(FINE, SAMPLES_PER_TURN * math.ceil(planned_turns(problem)) + 1)


def magnitude(guess: "Guess | SpatialGuess", length: float) -> float:
    """The largest scaled state of a guess (the NLP's variables: θ in radians, positions over L, unit vectors):
    max(1, max |θ|, max |γ|/L)."""
    theta = float(np.max(np.abs(guess.theta))) if isinstance(guess, Guess) else 0.0
    return max(1.0, theta, float(np.max(np.abs(guess.position))) / length)


def _from_theta(s: np.ndarray, theta: np.ndarray, kappa: np.ndarray, origin=(0.0, 0.0)) -> Guess:
    ds = np.diff(s)
    tx, ty = np.cos(theta), np.sin(theta)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (tx[1:] + tx[:-1]) * ds)]) + origin[0]
    y = np.concatenate([[0.0], np.cumsum(0.5 * (ty[1:] + ty[:-1]) * ds)]) + origin[1]
    return Guess(s, theta, np.column_stack([x, y]), kappa)


def planar_guess(problem: Problem, profile: Profile) -> Guess:
    """The initial guess of a planar problem, as chosen in its ``[initial]`` table."""
    L = problem.length
    s = np.linspace(0.0, L, samples(problem))
    ini = problem.initial
    shape = ini["shape"]
    if shape == "circle":
        k = ini["turns"]
        return _from_theta(s, 2 * math.pi * k * s / L, np.full_like(s, 2 * math.pi * k / L))
    if shape == "figure_eight":
        w = 2 * math.pi / L
        return _from_theta(s, J0_FIRST_ZERO * np.sin(w * s), J0_FIRST_ZERO * w * np.cos(w * s))
    if shape == "shooting":
        constants = np.array([ini["a"][0], ini["a"][1], ini["c"]])
        x0 = np.array([math.atan2(ini["tangent"][1], ini["tangent"][0]), *ini["position"]])
        states = integrate(eq.planar_el_rhs_packed, 3, profile, constants, x0, s, GUESS_TOL, GUESS_TOL,
                           GUESS_STEPS)
        rho, _ = profile.evaluate(s)
        n = len(s)
        kappa = eq.pointwise(eq.planar_moment, states[:, 1:3], np.broadcast_to(constants[0:2], (n, 2)),
                             np.full(n, constants[2])).ravel() / rho
        return Guess(s, states[:, 0], states[:, 1:3], kappa, constants)
    if shape == "file":
        return file_guess(ini["path"], L, s)
    start, end = problem.ends["start"], problem.ends["end"]
    p0 = np.array(start["position"] if start["position"] is not None else [0.0, 0.0])
    if start["position"] is not None and end["position"] is not None:
        chord = np.subtract(end["position"], start["position"])
    else:
        tangent = start["tangent"] or end["tangent"]
        chord = L * np.asarray(tangent)
    direction = math.atan2(chord[1], chord[0]) if np.linalg.norm(chord) > 0 else 0.0
    if shape == "line":
        guess = _from_theta(s, np.full_like(s, direction), np.zeros_like(s), p0)
    else:
        theta = _open_arc_angle(s, chord, start["tangent"], end["tangent"], end.get("turning"),
                                start["position"] is not None and end["position"] is not None)
        guess = _from_theta(s, theta, np.gradient(theta, s, edge_order=2), p0)
    if start["position"] is None:
        guess.position += np.asarray(end["position"]) - guess.position[-1]
    return guess


def _open_arc_angle(s: np.ndarray, chord: np.ndarray, t0: list | None, t1: list | None, turning: float | None,
                    meet_chord: bool) -> np.ndarray:
    """Tangent angle θ(s) of the ``arc`` guess of an open planar curve: θ(0) along the start tangent ``t0`` and
    θ(L) along the end tangent ``t1`` where given, and, when both positions are given (``meet_chord``),
    ∫₀ᴸ (cos θ, sin θ) ds = ``chord``. Without tangents: the circular arc over the chord. With tangents:
    θ = (the tangents' linear interpolation, or the given end angle) + p·φ₁ + q·φ₂ with two shape functions
    that keep the prescribed end angles, (p, q) solved for the chord (:func:`_meet_chord`). With both tangents
    the total turning (θ(L) − θ(0))/2π is ``turning`` (the file's ``ends.end.turning``) or, when None, the one
    of least ∫θ'² among the three branches nearest the tangents' angle difference: the least bent guess."""
    L = s[-1]
    sigma = s / L
    a0 = math.atan2(t0[1], t0[0]) if t0 is not None else None
    a1 = math.atan2(t1[1], t1[0]) if t1 is not None else None
    if a0 is None and a1 is None:
        phi = _arc_angle(min(np.linalg.norm(chord) / L, 1.0))
        return math.atan2(chord[1], chord[0]) - phi / 2 + phi * sigma
    if a0 is None or a1 is None:
        shapes = np.vstack([sigma, sigma ** 2]) if a0 is not None else np.vstack([1 - sigma, (1 - sigma) ** 2])
        bases = [np.full_like(s, a0 if a0 is not None else a1)]
    else:
        shapes = np.vstack([np.sin(np.pi * sigma), np.sin(2 * np.pi * sigma)])
        difference = (a1 - a0) / (2 * math.pi)
        least = difference - math.ceil(difference - 0.5)  # in (−½, ½]
        turnings = [turning] if turning is not None else [least, least - 1, least + 1]
        bases = [a0 + 2 * math.pi * k * sigma for k in turnings]
    if not meet_chord:
        return bases[0]
    best = None
    for base in bases:
        pq = _meet_chord(sigma, base, shapes, complex(chord[0], chord[1]) / L)
        if pq is not None:
            theta = base + pq @ shapes
            bend = float(np.sum(np.diff(theta) ** 2 / np.diff(sigma)))
            if best is None or bend < best[0] * (1 - 1e-9):
                best = (bend, theta)
    return best[1] if best is not None else bases[0]  # no solution in the family: the tangents only


def _meet_chord(sigma: np.ndarray, base: np.ndarray, shapes: np.ndarray, target: complex) -> np.ndarray | None:
    """(p, q) with ∫₀¹ exp(i(base + p·φ₁ + q·φ₂)) dσ = ``target`` (trapezoidal rule on ``sigma``, the rule that
    builds the positions), of least ∫θ'²: Newton from a grid of starts on every tenth sample, the least bent
    solution polished on all samples; None when no start converges."""
    coarse = slice(None, None, 10) if (len(sigma) - 1) % 10 == 0 else slice(None)
    candidates = []
    grid = np.linspace(-3 * np.pi, 3 * np.pi, 13)
    starts = np.stack(np.meshgrid(grid, grid), axis=-1).reshape(-1, 2)
    f_coarse = _chord_residual(sigma[coarse], base[coarse], shapes[:, coarse], target)
    w = f_coarse.weights
    phis = shapes[:, coarse]
    # (complex matrix) · (real vector) takes a slow path in numpy: multiply and sum instead
    misses = np.abs((np.exp(1j * (base[coarse] + starts[:, :1] * phis[0] + starts[:, 1:] * phis[1])) * w).sum(axis=1)
                    - target)
    for pq in starts[np.argsort(misses)[:12]]:
        pq = _newton(f_coarse, pq, 1e-11, 40)
        if pq is not None:
            theta = base[coarse] + pq @ shapes[:, coarse]
            bend = float(np.sum(np.diff(theta) ** 2 / np.diff(sigma[coarse])))
            # rounded, so that a tie (a shape and its mirror image, equally bent) is not broken by rounding noise:
            # the chord of a moved problem, end − start, differs in its last bits
            candidates.append((round(bend, 6), round(float(np.linalg.norm(pq)), 6), tuple(np.round(pq, 6)), tuple(pq)))
    for *_, pq in sorted(candidates):
        polished = _newton(_chord_residual(sigma, base, shapes, target), np.array(pq), 1e-13, 10)
        if polished is not None:
            return polished
    return None


def _chord_residual(sigma: np.ndarray, base: np.ndarray, shapes: np.ndarray, target: complex):
    """(p, q) ↦ (∫₀¹ exp(iθ) dσ − target as (re, im), its 2 × 2 Jacobian), θ = base + p·φ₁ + q·φ₂, trapezoidal."""
    w = np.empty_like(sigma)
    w[1:-1] = 0.5 * (sigma[2:] - sigma[:-2])
    w[0], w[-1] = 0.5 * (sigma[1] - sigma[0]), 0.5 * (sigma[-1] - sigma[-2])

    def residual(pq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        e = np.exp(1j * (base + pq[0] * shapes[0] + pq[1] * shapes[1])) * w
        f = e.sum() - target
        jac = 1j * (e * shapes).sum(axis=1)
        return np.array([f.real, f.imag]), np.array([jac.real, jac.imag])
    residual.weights = w
    return residual


def _newton(residual, pq: np.ndarray, tol: float, iterations: int) -> np.ndarray | None:
    """Damped Newton (step halving) on a 2 × 2 system; the root, or None if |f| does not fall below ``tol``."""
    f, jac = residual(pq)
    size = math.hypot(*f)
    for _ in range(iterations):
        if size < tol:
            return pq
        det = jac[0, 0] * jac[1, 1] - jac[0, 1] * jac[1, 0]
        if abs(det) > 1e-14 * (np.abs(jac).max() ** 2 + 1e-300):
            step = np.array([jac[0, 1] * f[1] - jac[1, 1] * f[0], jac[1, 0] * f[0] - jac[0, 0] * f[1]]) / det
        else:  # singular (e.g. a straight line shortened): least squares
            step = np.linalg.lstsq(jac, -f, rcond=None)[0]
        t = 1.0
        while t > 1e-3:
            trial = pq + t * step
            f_trial, jac_trial = residual(trial)
            if math.hypot(*f_trial) < size:
                pq, f, jac, size = trial, f_trial, jac_trial, math.hypot(*f_trial)
                break
            t *= 0.5
        else:
            return None
    return pq if size < tol else None


def _arc_angle(ratio: float) -> float:
    """Turning angle φ of a circular arc of length 1 whose chord is ``ratio``: sin(φ/2)/(φ/2) = ratio."""
    if ratio > 1 - 1e-12:
        return 0.0
    lo, hi = 1e-9, math.pi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if math.sin(mid) / mid > ratio else (lo, mid)
    return 2 * lo if ratio > 0 else 2 * math.pi  # coincident ends: the full circle, closed exactly


def file_guess(path: str, length: float, s: np.ndarray) -> Guess:
    """A previous planar solution file, rescaled in arc length to ``length`` and resampled at ``s`` (the file
    is checked by :func:`ocp_elastica.solution.read_guess_file`, as the problem's validation did)."""
    data = read_guess_file(path, 2)
    scale = length / data["s"][-1]
    tangent = data["tangent"]
    theta = np.unwrap(np.arctan2(tangent[:, 1], tangent[:, 0]))
    guess = Guess(data["s"] * scale, theta, data["position"] * scale, data["curvature"] / scale)
    states, curv = guess.at(s)
    constants = None
    m = data["multipliers"]
    if "a" in m and "c" in m:
        constants = np.array([m["a"][0] / scale ** 2, m["a"][1] / scale ** 2, m["c"] / scale])
    return Guess(s, states[0], states[1:3].T, curv, constants)


def fit_planar_constants(guess: Guess, rho: np.ndarray) -> np.ndarray:
    """Least-squares (a₁, a₂, c) of ϱκ = −⟨Ja, γ⟩ + c = a₂x − a₁y + c over the guess (for stationary mode)."""
    x, y = guess.position[:, 0], guess.position[:, 1]
    A = np.column_stack([-y, x, np.ones_like(x)])
    return np.linalg.lstsq(A, rho * guess.curvature, rcond=None)[0]


# ----------------------------------------------------------------------------- spatial (R³)
@dataclass
class SpatialGuess:
    """Samples of a space-curve guess: ``s``, ``position`` and ``tangent`` (n × 3), the Darboux vector
    ``omega`` = T×T' (n × 3), a parallel normal ``normal`` (n × 3) and, when known, ``constants`` (a, b)."""

    s: np.ndarray
    position: np.ndarray
    tangent: np.ndarray
    omega: np.ndarray
    normal: np.ndarray
    constants: tuple[np.ndarray, np.ndarray] | None = None

    def at(self, s: np.ndarray) -> dict[str, np.ndarray]:
        """Linear interpolation of every sampled field at ``s``; each value has shape (3, len(s))."""
        return {name: np.vstack([np.interp(s, self.s, getattr(self, name)[:, i]) for i in range(3)])
                for name in ("position", "tangent", "omega", "normal")}


def _spatial_from_tangent(s: np.ndarray, tangent: np.ndarray, u0: np.ndarray | None = None,
                          origin=np.zeros(3)) -> SpatialGuess:
    tangent = tangent / np.linalg.norm(tangent, axis=1, keepdims=True)
    ds = np.diff(s)[:, None]
    position = np.vstack([np.zeros(3), np.cumsum(0.5 * (tangent[1:] + tangent[:-1]) * ds, axis=0)]) + origin
    dt = np.gradient(tangent, s, axis=0, edge_order=2)
    omega = np.cross(tangent, dt)
    if u0 is None:
        u0 = perpendicular(tangent[0])
    return SpatialGuess(s, position, tangent, omega, parallel_frame(position, tangent, u0))


def _rotation_to(t: np.ndarray, target: np.ndarray) -> np.ndarray:
    """A rotation matrix taking unit vector ``t`` to unit vector ``target``."""
    v = np.cross(t, target)
    c = float(np.dot(t, target))
    if np.linalg.norm(v) < 1e-14:
        if c > 0:
            return np.eye(3)
        axis = perpendicular(t)
        axis /= np.linalg.norm(axis)
        return 2 * np.outer(axis, axis) - np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def spatial_guess(problem: Problem, profile: Profile) -> SpatialGuess:
    """The initial guess of a spatial problem, as chosen in its ``[initial]`` table; closed curves are placed
    in the gauge γ(0) = 0, T(0) = e₁, U(0) = e₂; open ones start at the start position (and tangent)."""
    L = problem.length
    s = np.linspace(0.0, L, samples(problem))
    shape = problem.initial["shape"]
    if shape == "shooting":
        return _spatial_shooting(problem, profile, s)
    if shape == "file":
        return _spatial_file(problem, s)
    if shape in ("circle", "figure_eight", "torus_knot"):
        return _spatial_closed_shape(problem, s)
    return _spatial_open_shape(problem, s)


def _spatial_shooting(problem: Problem, profile: Profile, s: np.ndarray) -> SpatialGuess:
    """Condition 4 integrated from the file's constants, start position and tangent."""
    ini, e1, e2 = problem.initial, np.eye(3)[0], np.eye(3)[1]
    a, b = np.asarray(ini["a"]), np.asarray(ini["b"])
    t0 = np.asarray(ini["tangent"])
    u0 = perpendicular(t0)
    u0 /= np.linalg.norm(u0)
    if problem.closed and abs(np.dot(t0, e1)) > 1 - 1e-12:
        u0 = e2
    x0 = np.concatenate([ini["position"], t0, u0])
    states = integrate(eq.spatial_el_rhs_packed, 9, profile, np.concatenate([a, b]), x0, s, GUESS_TOL, GUESS_TOL,
                       GUESS_STEPS)
    rho, _ = profile.evaluate(s)
    n = len(s)
    omega = eq.pointwise(eq.spatial_omega, states[:, 0:3], states[:, 3:6], np.broadcast_to(a, (n, 3)),
                         np.broadcast_to(b, (n, 3)), rho)
    return SpatialGuess(s, states[:, 0:3], states[:, 3:6], omega, states[:, 6:9], (a, b))


def _spatial_file(problem: Problem, s: np.ndarray) -> SpatialGuess:
    """A previous solution (2-D or 3-D), scaled to the length, with its constants when it has them."""
    L, ini, e2 = problem.length, problem.initial, np.eye(3)[1]
    data = read_guess_file(ini["path"], 3)
    src_s = data["s"]
    scale = L / src_s[-1]
    pos, tan = data["position"] * scale, data["tangent"]
    pad = np.zeros((len(pos), 3 - pos.shape[1]))  # a plane curve embedded in R³ at z = 0
    pos, tan = np.hstack([pos, pad]), np.hstack([tan, pad])
    tangent = np.column_stack([np.interp(s, src_s * scale, tan[:, i]) for i in range(3)])
    # the parallel normal starts where the model's does: e₂ (closed), the prescribed start normal (open), else any
    normal = None if problem.closed else (problem.ends.get("start") or {}).get("normal")
    u0 = e2 if problem.closed else None if normal is None else np.asarray(normal, dtype=float)
    guess = _spatial_from_tangent(s, tangent, u0, pos[0])
    m = data["multipliers"]
    if data["dimension"] == 3 and "a" in m and "b" in m:
        guess.constants = (np.asarray(m["a"]) / scale ** 2, np.asarray(m["b"]) / scale)
    return guess


def _spatial_closed_shape(problem: Problem, s: np.ndarray) -> SpatialGuess:
    """A tilted, perturbed circle of k turns, a figure-eight or a (p, q) torus knot, in the closed gauge."""
    L, ini, e1, e2 = problem.length, problem.initial, np.eye(3)[0], np.eye(3)[1]
    shape = ini["shape"]
    sigma = s / L
    if shape == "torus_knot":
        p, q = ini["p"], ini["q"]
        t = np.linspace(0, 2 * np.pi, 20 * len(s))
        R, r = 1.0, 0.45
        curve = np.column_stack([(R + r * np.cos(q * t)) * np.cos(p * t), (R + r * np.cos(q * t)) * np.sin(p * t),
                                 r * np.sin(q * t)])
        arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(curve, axis=0), axis=1))])
        d = np.gradient(curve, arc, axis=0)
        tangent = np.column_stack([np.interp(sigma * arc[-1], arc, d[:, i]) for i in range(3)])
        tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
        if ini["perturbation"]:  # tilted toward e₃ by ψ(s) = perturbation·sin(2π(p + q)s/L)
            up = np.eye(3)[2] - tangent[:, 2:3] * tangent
            up /= np.maximum(np.linalg.norm(up, axis=1, keepdims=True), 1e-300)
            psi = ini["perturbation"] * np.sin(2 * np.pi * (p + q) * sigma)[:, None]
            tangent = np.cos(psi) * tangent + np.sin(psi) * up
        tangent = tangent @ _rotation_to(tangent[0], e1).T
    else:
        if shape == "circle":
            k = ini["turns"]
            theta = 2 * np.pi * k * sigma
            psi = ini["tilt"] * np.sin(2 * np.pi * sigma) + ini["perturbation"] * np.sin(2 * np.pi * (k + 1) * sigma)
        else:
            theta = J0_FIRST_ZERO * np.sin(2 * np.pi * sigma)
            psi = ini["perturbation"] * np.sin(4 * np.pi * sigma)
        tangent = np.column_stack([np.cos(psi) * np.cos(theta), np.cos(psi) * np.sin(theta), np.sin(psi)])
    return _spatial_from_tangent(s, tangent, e2)


def _spatial_open_shape(problem: Problem, s: np.ndarray) -> SpatialGuess:
    """A line, arc or helix between the ends, in the plane of the chord and the start tangent."""
    L, ini, shape, e1 = problem.length, problem.initial, problem.initial["shape"], np.eye(3)[0]
    start, end = problem.ends["start"], problem.ends["end"]
    p0 = np.asarray(start["position"] if start["position"] is not None else np.zeros(3), dtype=float)
    if start["position"] is not None and end["position"] is not None:
        chord = np.subtract(end["position"], start["position"])
    else:
        chord = L * np.asarray(start["tangent"] or end["tangent"])
    e = chord / np.linalg.norm(chord) if np.linalg.norm(chord) > 0 else np.asarray(start["tangent"] or e1)
    ref = np.asarray(start["tangent"]) if start["tangent"] is not None else None
    f = ref - np.dot(ref, e) * e if ref is not None else np.zeros(3)
    if np.linalg.norm(f) < 1e-9:
        f = perpendicular(e)
    f /= np.linalg.norm(f)
    if shape == "helix":
        n = ini["turns"]  # n < 0: left-handed (φ turns the other way), the same advance along the chord
        advance = ini["pitch"] * abs(n) if ini["pitch"] else np.linalg.norm(chord)  # along the chord by default
        climb = math.asin(min(advance / L, 1.0))
        phi = 2 * np.pi * n * s / L
        g = np.cross(e, f)
        tangent = (np.sin(climb) * e[None, :] + np.cos(climb) * (np.cos(phi)[:, None] * f + np.sin(phi)[:, None] * g))
    else:
        phi = _arc_angle(min(np.linalg.norm(chord) / L, 1.0)) if shape == "arc" else 0.0
        angle = phi / 2 - phi * s / L  # leaves towards f, the start tangent's side of the chord
        tangent = np.cos(angle)[:, None] * e + np.sin(angle)[:, None] * f
        if shape == "arc":
            tangent = _spatial_end_tangents(s, tangent, start["tangent"], end["tangent"],
                                            chord if start["position"] is not None and end["position"] is not None
                                            else None)
    u0 = np.asarray(start["normal"]) if start["normal"] is not None else None
    guess = _spatial_from_tangent(s, tangent, u0, p0)
    if start["position"] is None:
        guess.position += np.asarray(end["position"]) - guess.position[-1]
    return guess


def _spatial_end_tangents(s: np.ndarray, tangent: np.ndarray, t0: list | None, t1: list | None,
                          chord: np.ndarray | None) -> np.ndarray:
    """The arc's tangents (n × 3) bent to leave along ``t0`` and arrive along ``t1`` where given, still meeting
    ``chord`` (when not None): v = arc + (t0 − arc(0))(1 − σ)³ + (t1 − arc(1))σ³ + Σ φₘ(σ)cₘ, T = v/|v|, with
    two shape functions φₘ that vanish at the prescribed ends and cₘ ∈ R³ from least-norm Gauss–Newton on
    ∫T ds = chord (trapezoidal, the rule that builds the positions). If that fails, the arc unchanged."""
    L = s[-1]
    sigma = (s / L)[:, None]
    v = tangent.copy()
    if t0 is not None:
        v += (1 - sigma) ** 3 * (np.asarray(t0) - tangent[0])
    if t1 is not None:
        v += sigma ** 3 * (np.asarray(t1) - tangent[-1])
    if (t0 is None and t1 is None) or np.any(np.linalg.norm(v, axis=1) < 1e-6):
        return tangent
    if chord is None:
        return v / np.linalg.norm(v, axis=1, keepdims=True)
    if t0 is not None and t1 is not None:
        shapes = np.hstack([sigma * (1 - sigma), sigma ** 2 * (1 - sigma)])
    elif t0 is not None:
        shapes = np.hstack([sigma, sigma ** 2])
    else:
        shapes = np.hstack([1 - sigma, (1 - sigma) ** 2])
    w = np.empty(len(s))
    w[1:-1] = 0.5 * (s[2:] - s[:-2]) / L
    w[0], w[-1] = 0.5 * (s[1] - s[0]) / L, 0.5 * (s[-1] - s[-2]) / L
    target = np.asarray(chord) / L

    def residual(c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        vc = v + shapes @ c.reshape(2, 3)
        norm = np.linalg.norm(vc, axis=1, keepdims=True)
        t = vc / norm
        project = (np.eye(3)[None] - t[:, :, None] * t[:, None, :]) / norm[:, :, None]  # ∂T/∂v
        jac = np.einsum("k,kij,km->imj", w, project, shapes).reshape(3, 6)  # columns (c₁, c₂) component-wise
        return w @ t - target, jac, t

    c = np.zeros(6)
    f, jac, t = residual(c)
    for _ in range(40):
        if np.linalg.norm(f) < 1e-13:
            return t
        step = np.linalg.lstsq(jac, -f, rcond=None)[0]
        h = 1.0
        while h > 1e-3:
            f_new, jac_new, t_new = residual(c + h * step)
            if np.linalg.norm(f_new) < np.linalg.norm(f):
                c, f, jac, t = c + h * step, f_new, jac_new, t_new
                break
            h *= 0.5
        else:
            break
    return t if np.linalg.norm(f) < 1e-13 else tangent


def fit_spatial_constants(guess: SpatialGuess, rho: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares (a, b) (and μ) of condition 3, ϱω = a×γ + b − μT, over the guess."""
    rows, rhs = [], []
    for g, t, w, r in zip(guess.position, guess.tangent, guess.omega, rho):
        gx = np.array([[0, -g[2], g[1]], [g[2], 0, -g[0]], [-g[1], g[0], 0]])
        rows.append(np.hstack([-gx, np.eye(3), -t[:, None]]))
        rhs.append(r * w)
    sol = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    return sol[0:3], sol[3:6]


# ----------------------------------------------------------------------------- perturbations ([initial] tries)
def low_modes(sigma: np.ndarray, coefficients: np.ndarray, closed: bool) -> np.ndarray:
    """Σ_j c_j φ_j(σ) at σ = s/L over 2m low modes, in pairs of rising frequency: open curves sin(jπσ),
    cos(jπσ) (the sines keep both end angles, the cosines turn them: pinned ends), closed curves sin(2πjσ),
    1 − cos(2πjσ) (periodic and zero at σ = 0 and 1: a perturbed angle keeps the start gauge and the turning
    number), j = 1 … m. ``coefficients``: (2m,) or (2m, n) for n perturbed fields; returns (len(σ),) or
    (len(σ), n)."""
    c = np.asarray(coefficients, dtype=float)
    j = np.repeat(np.arange(1, len(c) // 2 + 1), 2)
    arg = (2 if closed else 1) * np.pi * np.outer(sigma, j)
    even = np.arange(len(c)) % 2 == 0
    cosine = np.cos(arg)
    modes = np.where(even, np.sin(arg), 1 - cosine if closed else cosine)
    return modes @ c


def _modes_along(guess: "Guess | SpatialGuess", coefficients: np.ndarray, closed: bool) -> np.ndarray:
    s = guess.s
    return low_modes((s - s[0]) / (s[-1] - s[0]), coefficients, closed)


def perturbed_angle(guess: Guess, coefficients: np.ndarray, closed: bool) -> Guess:
    """The planar ``guess`` with its tangent angle turned by the low modes of :func:`low_modes` (radians):
    θ + Σ c_j φ_j, ``coefficients`` (m, 1). The start point is kept; the positions are re-integrated from the
    angle and the guess's constants are dropped (they are fitted again)."""
    theta = guess.theta + _modes_along(guess, coefficients, closed)[:, 0]
    return _from_theta(guess.s, theta, np.gradient(theta, guess.s, edge_order=2), guess.position[0])


def perturbed_tangent(guess: SpatialGuess, coefficients: np.ndarray, closed: bool) -> SpatialGuess:
    """The spatial ``guess`` with T tilted towards its parallel normal U and T × U by two sums of the low modes of
    :func:`low_modes` (radians; ``coefficients`` (m, 2)), renormalised. The start point is kept; the positions
    are re-integrated from the tangent and the guess's constants are dropped (they are fitted again)."""
    s = guess.s
    delta = _modes_along(guess, coefficients, closed)
    t, u = guess.tangent, guess.normal
    tangent = t + delta[:, :1] * u + delta[:, 1:2] * np.cross(t, u)
    return _spatial_from_tangent(s, tangent, u[0], guess.position[0])
