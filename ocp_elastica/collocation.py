"""Collocation scheme on the unit interval: nodes, differentiation, continuity, quadrature and
interpolation matrices of the Lagrange basis through τ₀ = 0 and the Gauss–Legendre or Gauss–Radau points."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np


@lru_cache(maxsize=None)
def _basis_coefficients(nodes: tuple[float, ...]) -> tuple[np.ndarray, ...]:
    """Monomial coefficients of the Lagrange basis polynomials through ``nodes``."""
    out = []
    for r, nr in enumerate(nodes):
        poly = np.polynomial.Polynomial([1.0])
        for q, nq in enumerate(nodes):
            if q != r:
                poly *= np.polynomial.Polynomial([-nq, 1.0]) / (nr - nq)
        out.append(poly.coef)
    return tuple(out)


def lagrange_basis(nodes: np.ndarray, t: np.ndarray, derivative: int = 0) -> np.ndarray:
    """The ``derivative``-th derivative of the Lagrange basis through ``nodes`` at ``t``; shape (len(nodes), len(t))."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    polys = [np.polynomial.Polynomial(c) for c in _basis_coefficients(tuple(float(x) for x in nodes))]
    return np.array([(p.deriv(derivative) if derivative else p)(t) for p in polys])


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

    def basis(self, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        """The ``derivative``-th derivative of the d+1 state basis polynomials at ``t`` in [0, 1]; (d+1, len(t))."""
        return lagrange_basis(self.tau, t, derivative)


@lru_cache(maxsize=None)
def scheme(name: str, degree: int) -> Scheme:
    """The collocation scheme ``name`` ("legendre" or "radau") with ``degree`` collocation points."""
    points = np.array(ca.collocation_points(degree, name))
    tau = np.concatenate([[0.0], points])
    B = np.array([np.polynomial.Polynomial(c).integ()(1.0) for c in _basis_coefficients(tuple(points))])
    return Scheme(name, degree, tau, lagrange_basis(tau, points, 1), lagrange_basis(tau, [1.0])[:, 0], B)
