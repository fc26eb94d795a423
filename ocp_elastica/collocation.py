"""Collocation scheme on the unit interval: nodes, differentiation, continuity, quadrature and
interpolation matrices of the Lagrange basis through τ₀ = 0 and the Gauss–Legendre or Gauss–Radau points."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Scheme:
    """Lagrange basis through ``tau = [0, τ₁, …, τ_d]`` on [0, 1].

    ``C[r, j]`` = l_r'(τ_j) for j = 1..d (so the derivative at the collocation points is ``X @ C``),
    ``D[r]`` = l_r(1) (the end value is ``X @ D``), ``B[j]`` = ∫₀¹ l_j over the collocation points
    (Gauss quadrature, exact to degree 2d−1 for Legendre and 2d−2 for Radau).
    """

    name: str
    degree: int
    tau: np.ndarray
    C: np.ndarray
    D: np.ndarray
    B: np.ndarray

    def basis(self, t: np.ndarray) -> np.ndarray:
        """Values l_r(t) of the d+1 state basis polynomials at the points ``t`` in [0, 1]; shape (d+1, len(t))."""
        return _lagrange(self.tau, np.atleast_1d(np.asarray(t, dtype=float)))

    def basis_derivative(self, t: np.ndarray) -> np.ndarray:
        """Values l_r'(t) at the points ``t``; shape (d+1, len(t))."""
        return _lagrange_derivative(self.tau, np.atleast_1d(np.asarray(t, dtype=float)))


def _lagrange(nodes: np.ndarray, t: np.ndarray) -> np.ndarray:
    out = np.ones((len(nodes), len(t)))
    for r, nr in enumerate(nodes):
        for q, nq in enumerate(nodes):
            if q != r:
                out[r] *= (t - nq) / (nr - nq)
    return out


def _lagrange_derivative(nodes: np.ndarray, t: np.ndarray) -> np.ndarray:
    n = len(nodes)
    out = np.zeros((n, len(t)))
    for r in range(n):
        for m in range(n):
            if m == r:
                continue
            term = np.full(len(t), 1.0 / (nodes[r] - nodes[m]))
            for q in range(n):
                if q not in (r, m):
                    term *= (t - nodes[q]) / (nodes[r] - nodes[q])
            out[r] += term
    return out


@lru_cache(maxsize=None)
def scheme(name: str, degree: int) -> Scheme:
    """The collocation scheme ``name`` ("legendre" or "radau") with ``degree`` collocation points."""
    points = np.array(ca.collocation_points(degree, name))
    tau = np.concatenate([[0.0], points])
    C = _lagrange_derivative(tau, points)
    D = _lagrange(tau, np.array([1.0]))[:, 0]
    # quadrature weights of the collocation points: exact integrals of their own Lagrange basis
    gl_x, gl_w = np.polynomial.legendre.leggauss(degree + 2)
    x, w = 0.5 * (gl_x + 1.0), 0.5 * gl_w
    B = _lagrange(points, x) @ w
    return Scheme(name, degree, tau, C, D, B)
