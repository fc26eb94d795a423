"""Initial guesses: a curve sampled on a fine arc-length grid (physical units), later interpolated onto
the collocation nodes. Shapes: circle with k turns, figure-eight, straight line, circular arc between the
ends, shooting from the Euler–Lagrange constants (the paper's way), or a previous solution file."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import equations as eq
from .integrate import integrate
from .problem import Problem
from .solution import read_guess_file
from .stiffness import Profile

FINE = 2001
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


def _from_theta(s: np.ndarray, theta: np.ndarray, kappa: np.ndarray, origin=(0.0, 0.0)) -> Guess:
    ds = np.diff(s)
    tx, ty = np.cos(theta), np.sin(theta)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (tx[1:] + tx[:-1]) * ds)]) + origin[0]
    y = np.concatenate([[0.0], np.cumsum(0.5 * (ty[1:] + ty[:-1]) * ds)]) + origin[1]
    return Guess(s, theta, np.column_stack([x, y]), kappa)


def planar_guess(problem: Problem, profile: Profile) -> Guess:
    """The initial guess of a planar problem, as chosen in its ``[initial]`` table."""
    L = problem.length
    s = np.linspace(0.0, L, FINE)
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
        states = integrate(lambda x, rho, k: eq.planar_el_rhs(x, rho, k[0:2], k[2]), 3, profile, constants, x0, s)
        rho, _ = profile.evaluate(s)
        kappa = (constants[1] * states[:, 1] - constants[0] * states[:, 2] + constants[2]) / rho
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
        phi = _arc_angle(min(np.linalg.norm(chord) / L, 1.0))
        tangent = start["tangent"]
        if tangent is not None and chord[0] * tangent[1] - chord[1] * tangent[0] < 0:
            phi = -phi  # bulge to the side the start tangent points to
        kappa = phi / L
        guess = _from_theta(s, direction - phi / 2 + kappa * s, np.full_like(s, kappa), p0)
    if start["position"] is None:
        guess.position += np.asarray(end["position"]) - guess.position[-1]
    return guess


def _arc_angle(ratio: float) -> float:
    """Turning angle φ of a circular arc of length 1 whose chord is ``ratio``: sin(φ/2)/(φ/2) = ratio."""
    if ratio > 1 - 1e-12:
        return 0.0
    lo, hi = 1e-9, math.pi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if math.sin(mid) / mid > ratio else (lo, mid)
    return 2 * lo if ratio > 0 else 2 * math.pi - 1e-3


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


def parallel_frame(position: np.ndarray, tangent: np.ndarray, u0: np.ndarray) -> np.ndarray:
    """Parallel (rotation-minimising) unit normals along a sampled curve, from ``u0`` ⊥ T[0]: the double
    reflection method (Wang, Jüttler, Zheng, Liu 2008), fourth-order accurate in the sample spacing."""
    u = np.zeros_like(tangent)
    u[0] = u0 - np.dot(u0, tangent[0]) * tangent[0]
    u[0] /= np.linalg.norm(u[0])
    for i in range(len(tangent) - 1):
        v1 = position[i + 1] - position[i]
        c1 = np.dot(v1, v1)
        if c1 < 1e-300:
            u[i + 1] = u[i]
            continue
        r = u[i] - (2 / c1) * np.dot(v1, u[i]) * v1
        tl = tangent[i] - (2 / c1) * np.dot(v1, tangent[i]) * v1
        v2 = tangent[i + 1] - tl
        c2 = np.dot(v2, v2)
        u[i + 1] = r - (2 / c2) * np.dot(v2, r) * v2 if c2 > 1e-300 else r
    return u


def _spatial_from_tangent(s: np.ndarray, tangent: np.ndarray, u0: np.ndarray | None = None,
                          origin=np.zeros(3)) -> SpatialGuess:
    tangent = tangent / np.linalg.norm(tangent, axis=1, keepdims=True)
    ds = np.diff(s)[:, None]
    position = np.vstack([np.zeros(3), np.cumsum(0.5 * (tangent[1:] + tangent[:-1]) * ds, axis=0)]) + origin
    dt = np.gradient(tangent, s, axis=0, edge_order=2)
    omega = np.cross(tangent, dt)
    if u0 is None:
        u0 = np.cross(tangent[0], np.eye(3)[int(np.argmin(np.abs(tangent[0])))])
    return SpatialGuess(s, position, tangent, omega, parallel_frame(position, tangent, u0))


def _rotation_to(t: np.ndarray, target: np.ndarray) -> np.ndarray:
    """A rotation matrix taking unit vector ``t`` to unit vector ``target``."""
    v = np.cross(t, target)
    c = float(np.dot(t, target))
    if np.linalg.norm(v) < 1e-14:
        if c > 0:
            return np.eye(3)
        axis = np.cross(t, np.eye(3)[int(np.argmin(np.abs(t)))])
        axis /= np.linalg.norm(axis)
        return 2 * np.outer(axis, axis) - np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def spatial_guess(problem: Problem, profile: Profile) -> SpatialGuess:
    """The initial guess of a spatial problem, as chosen in its ``[initial]`` table; closed curves are placed
    in the gauge γ(0) = 0, T(0) = e₁, U(0) = e₂; open ones start at the start position (and tangent)."""
    L = problem.length
    s = np.linspace(0.0, L, FINE)
    ini, shape = problem.initial, problem.initial["shape"]
    e1, e2 = np.eye(3)[0], np.eye(3)[1]
    if shape == "shooting":
        a, b = np.asarray(ini["a"]), np.asarray(ini["b"])
        t0 = np.asarray(ini["tangent"])
        u0 = np.cross(t0, np.eye(3)[int(np.argmin(np.abs(t0)))])
        u0 /= np.linalg.norm(u0)
        if problem.closed and abs(np.dot(t0, e1)) > 1 - 1e-12:
            u0 = e2
        x0 = np.concatenate([ini["position"], t0, u0])
        states = integrate(lambda x, rho, k: eq.spatial_el_rhs(x, rho, k[0:3], k[3:6]), 9, profile,
                           np.concatenate([a, b]), x0, s)
        rho, _ = profile.evaluate(s)
        n = len(s)
        omega = eq.pointwise(eq.spatial_omega, states[:, 0:3], states[:, 3:6], np.broadcast_to(a, (n, 3)),
                             np.broadcast_to(b, (n, 3)), rho)
        return SpatialGuess(s, states[:, 0:3], states[:, 3:6], omega, states[:, 6:9], (a, b))
    if shape == "file":
        data = read_guess_file(ini["path"], 3)
        src_s = data["s"]
        scale = L / src_s[-1]
        pos, tan = data["position"] * scale, data["tangent"]
        if pos.shape[1] == 2:
            pos, tan = np.column_stack([pos, np.zeros(len(pos))]), np.column_stack([tan, np.zeros(len(tan))])
        tangent = np.column_stack([np.interp(s, src_s * scale, tan[:, i]) for i in range(3)])
        guess = _spatial_from_tangent(s, tangent, e2 if problem.closed else None, pos[0])
        m = data["multipliers"]
        if data["dimension"] == 3 and "a" in m and "b" in m:
            guess.constants = (np.asarray(m["a"]) / scale ** 2, np.asarray(m["b"]) / scale)
        return guess
    if shape in ("circle", "figure_eight", "torus_knot"):
        sigma = s / L
        if shape == "torus_knot":
            p, q = ini["p"], ini["q"]
            t = np.linspace(0, 2 * np.pi, 20 * FINE)
            R, r = 1.0, 0.45
            curve = np.column_stack([(R + r * np.cos(q * t)) * np.cos(p * t), (R + r * np.cos(q * t)) * np.sin(p * t),
                                     r * np.sin(q * t)])
            arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(curve, axis=0), axis=1))])
            d = np.gradient(curve, arc, axis=0)
            tangent = np.column_stack([np.interp(sigma * arc[-1], arc, d[:, i]) for i in range(3)])
            tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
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
    # open curves: line, arc, helix — in the plane of the chord and the start tangent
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
        f = np.cross(e, np.eye(3)[int(np.argmin(np.abs(e)))])
    f /= np.linalg.norm(f)
    if shape == "helix":
        n = ini["turns"]
        advance = ini["pitch"] * n if ini["pitch"] else np.linalg.norm(chord)  # along the chord by default
        climb = math.asin(min(advance / L, 1.0))
        phi = 2 * np.pi * n * s / L
        g = np.cross(e, f)
        tangent = (np.sin(climb) * e[None, :] + np.cos(climb) * (np.cos(phi)[:, None] * f + np.sin(phi)[:, None] * g))
    else:
        phi = _arc_angle(min(np.linalg.norm(chord) / L, 1.0)) if shape == "arc" else 0.0
        angle = phi / 2 - phi * s / L  # leaves towards f, the start tangent's side of the chord
        tangent = np.cos(angle)[:, None] * e + np.sin(angle)[:, None] * f
    u0 = np.asarray(start["normal"]) if start["normal"] is not None else None
    guess = _spatial_from_tangent(s, tangent, u0, p0)
    if start["position"] is None:
        guess.position += np.asarray(end["position"]) - guess.position[-1]
    return guess


def fit_spatial_constants(guess: SpatialGuess, rho: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares (a, b) (and μ) of condition 3, ϱω = a×γ + b − μT, over the guess."""
    rows, rhs = [], []
    for g, t, w, r in zip(guess.position, guess.tangent, guess.omega, rho):
        gx = np.array([[0, -g[2], g[1]], [g[2], 0, -g[0]], [-g[1], g[0], 0]])
        rows.append(np.hstack([-gx, np.eye(3), -t[:, None]]))
        rhs.append(r * w)
    sol = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    return sol[0:3], sol[3:6]
