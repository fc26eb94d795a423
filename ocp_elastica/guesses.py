"""Initial guesses: a curve sampled on a fine arc-length grid (physical units), later interpolated onto
the collocation nodes. Shapes: circle with k turns, figure-eight, straight line, circular arc between the
ends, shooting from the Euler–Lagrange constants (the paper's way), or a previous solution file."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from . import equations as eq
from .integrate import integrate
from .problem import Problem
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
    """A previous solution file, rescaled in arc length to ``length`` and resampled at ``s``."""
    with open(path, encoding="utf-8") as fh:
        data = json.load(fh)
    src_s = np.asarray(data["s"], dtype=float)
    scale = length / src_s[-1]
    src_s = src_s * scale
    position = np.asarray(data["position"], dtype=float) * scale
    tangent = np.asarray(data["tangent"], dtype=float)
    theta = np.unwrap(np.arctan2(tangent[:, 1], tangent[:, 0]))
    kappa = np.asarray(data["curvature"], dtype=float) / scale
    guess = Guess(src_s, theta, position, kappa)
    states, curv = guess.at(s)
    constants = None
    m = data.get("multipliers") or {}
    if m.get("a") is not None and m.get("c") is not None and len(m["a"]) == 2:
        constants = np.array([m["a"][0] / scale ** 2, m["a"][1] / scale ** 2, m["c"] / scale])
    return Guess(s, states[0], states[1:3].T, curv, constants)


def fit_planar_constants(guess: Guess, rho: np.ndarray) -> np.ndarray:
    """Least-squares (a₁, a₂, c) of ϱκ = −⟨Ja, γ⟩ + c = a₂x − a₁y + c over the guess (for stationary mode)."""
    x, y = guess.position[:, 0], guess.position[:, 1]
    A = np.column_stack([-y, x, np.ones_like(x)])
    return np.linalg.lstsq(A, rho * guess.curvature, rcond=None)[0]
