"""Collocation scheme on the unit interval: nodes, differentiation, continuity, quadrature and
interpolation matrices of the Lagrange basis through τ₀ = 0 and the Gauss–Legendre or Gauss–Radau points."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np


def lagrange_basis(nodes: np.ndarray, t: np.ndarray, derivative: int = 0) -> np.ndarray:
    """The ``derivative``-th derivative (0, 1 or 2) of the Lagrange basis through ``nodes`` at the points ``t``;
    shape (len(nodes), len(t)). Evaluated in product form, multiplying the linear factors one by one with
    the product rule (stable; monomial coefficients lose digits fast with the degree)."""
    return lagrange_bases(nodes, t, derivative)[derivative]


@lru_cache(maxsize=64)
def fixed_basis(nodes: tuple, t: tuple, derivative: int = 0) -> np.ndarray:
    """:func:`lagrange_basis` at fixed points (tuples, e.g. a scheme's own nodes), computed once and read-only:
    the stability analysis asks for the same few on every call."""
    out = lagrange_basis(np.array(nodes), np.array(t), derivative)
    out.flags.writeable = False
    return out


def lagrange_bases(nodes: np.ndarray, t: np.ndarray, derivatives: int = 2) -> list[np.ndarray]:
    """The Lagrange basis through ``nodes`` at ``t`` and its first ``derivatives`` (at most 2) derivatives, each
    (len(nodes), len(t)), from one pass of :func:`lagrange_basis`'s product form (the products of the lower
    derivatives are needed for the higher ones anyway)."""
    nodes = np.asarray(nodes, dtype=float)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    out = [np.empty((len(nodes), len(t))) for _ in range(derivatives + 1)]
    for r, nr in enumerate(nodes):
        p, dp, ddp = np.ones_like(t), np.zeros_like(t), np.zeros_like(t)
        for q, nq in enumerate(nodes):
            if q == r:
                continue
            slope = 1.0 / (nr - nq)
            g = (t - nq) * slope
            if derivatives >= 2:
                ddp = ddp * g + 2 * dp * slope
            if derivatives >= 1:
                dp = dp * g + p * slope
            p = p * g
        for m in range(derivatives + 1):
            out[m][r] = (p, dp, ddp)[m]
    return out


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

    @property
    def slope_norm(self) -> float:
        """max_j ‖C_j‖₂: how much the rounding of the node values can move a collocation slope, per unit of
        their rounding (:func:`~ocp_elastica.status.nlp_tolerance`)."""
        return float(np.max(np.linalg.norm(self.C, axis=0)))

    def basis(self, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        """The ``derivative``-th derivative (0–2) of the d+1 state basis polynomials at ``t`` in [0, 1]."""
        return lagrange_basis(self.tau, t, derivative)

    def bases(self, t: np.ndarray, derivatives: int) -> list[np.ndarray]:
        """The d+1 state basis polynomials at ``t`` in [0, 1] and their first ``derivatives`` (0–2) derivatives."""
        return lagrange_bases(self.tau, t, derivatives)


@lru_cache(maxsize=None)
def scheme(name: str, degree: int) -> Scheme:
    """The collocation scheme ``name`` ("legendre" or "radau") with ``degree`` collocation points."""
    points = np.array(ca.collocation_points(degree, name))
    tau = np.concatenate([[0.0], points])
    # not ca.collocation_coeff: its matrices lose digits with the degree (the weights of d = 5 sum to
    # 1 − 3e-14, D of d = 9 is off by 1e-10), which shows up directly in the energy
    x, w = np.polynomial.legendre.leggauss(degree + 2)
    B = lagrange_basis(points, 0.5 * (x + 1.0)) @ (0.5 * w)
    return Scheme(name, degree, tau, lagrange_basis(tau, points, 1), lagrange_basis(tau, [1.0])[:, 0], B)
