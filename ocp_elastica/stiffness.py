"""Bending-stiffness profiles ϱ(s) > 0, written once as CasADi expressions of arc length s.

The same definition serves the collocation models (values at the nodes), the shooting guess and the
certificate's re-integration (a time-dependent ODE right-hand side), and the numeric output.
Profiles (paper, appendix "Notes on Visualizations"):

- ``constant``: ϱ = value
- ``sinusoid``: ϱ = amplitude·sin(wavenumber·s + phase) + offset
- ``gaussian``: ϱ = offset + Σ Aᵢ exp(−(s − ξᵢ)²/(2σᵢ²))
- ``table``:    C² cubic spline through (sᵢ, ϱᵢ); periodic for closed curves whose first and last value agree,
                not-a-knot otherwise
"""

from __future__ import annotations

from dataclasses import dataclass, field

import functools

import casadi as ca
import numpy as np


def spline_coefficients(knots: np.ndarray, values: np.ndarray, periodic: bool) -> np.ndarray:
    """Coefficients ``c[i] = (c0, c1, c2, c3)`` of the cubic c0 + c1 t + c2 t² + c3 t³, t = s − sᵢ, on each
    interval [sᵢ, sᵢ₊₁] of the C² interpolating spline; ``periodic`` closes it C² (values[0] must equal
    values[-1]), otherwise the not-a-knot end conditions (third derivative continuous at s₁ and s_{n−2})."""
    n = len(knots) - 1
    h = np.diff(knots)
    A = np.zeros((4 * n, 4 * n))
    rhs = np.zeros(4 * n)
    row = 0

    def put(i: int, coeffs: list[float]) -> None:
        A[row, 4 * i:4 * i + 4] += coeffs

    def value(t: float) -> list[float]:
        return [1.0, t, t * t, t ** 3]

    def d1(t: float) -> list[float]:
        return [0.0, 1.0, 2 * t, 3 * t * t]

    def d2(t: float) -> list[float]:
        return [0.0, 0.0, 2.0, 6 * t]

    d3 = [0.0, 0.0, 0.0, 6.0]
    for i in range(n):
        put(i, value(0.0)); rhs[row] = values[i]; row += 1
        put(i, value(h[i])); rhs[row] = values[i + 1]; row += 1
    joins = [(i, i + 1) for i in range(n - 1)] + ([(n - 1, 0)] if periodic else [])
    for i, j in joins:
        for deriv in (d1, d2):
            put(i, deriv(h[i])); put(j, [-c for c in deriv(0.0)]); row += 1
    if not periodic:
        put(0, d3); put(1, [-c for c in d3]); row += 1
        put(n - 2, d3); put(n - 1, [-c for c in d3]); row += 1
    return np.linalg.solve(A, rhs).reshape(n, 4)


@dataclass(frozen=True)
class Profile:
    """A stiffness profile: ``kind``, the numeric parameter vector ``params`` (what may change between
    solves of one structure) and, for tables, the knots that fix the structure."""

    kind: str
    params: tuple[float, ...]
    knots: tuple[float, ...] = field(default=())
    periodic: bool = False

    def expression(self, s: ca.SX, p: ca.SX) -> ca.SX:
        """ϱ(s) as a CasADi expression of arc length ``s`` and the parameter vector ``p``."""
        if self.kind == "constant":
            return p[0] + 0 * s
        if self.kind == "sinusoid":
            amplitude, offset, phase, wavenumber = p[0], p[1], p[2], p[3]
            return amplitude * ca.sin(wavenumber * s + phase) + offset
        if self.kind == "gaussian":
            rho = p[0] + 0 * s
            for i in range((p.numel() - 1) // 3):
                amp, center, width = p[1 + 3 * i], p[2 + 3 * i], p[3 + 3 * i]
                rho += amp * ca.exp(-((s - center) ** 2) / (2 * width ** 2))
            return rho
        if self.kind == "table":
            knots = np.asarray(self.knots)
            coeffs = ca.reshape(p, 4, len(knots) - 1)
            def piece(i: int) -> ca.SX:
                t = s - knots[i]
                return coeffs[0, i] + t * (coeffs[1, i] + t * (coeffs[2, i] + t * coeffs[3, i]))
            rho = piece(len(knots) - 2)
            for i in range(len(knots) - 3, -1, -1):
                rho = ca.if_else(s < knots[i + 1], piece(i), rho)
            return rho
        raise ValueError(f"unknown stiffness profile {self.kind!r}")

    def critical_points(self, length: float) -> np.ndarray:
        """Arc lengths in [0, L] where ϱ can have an interior minimum: the troughs of a sinusoid, the centres
        of Gaussian bumps, the stationary points of each cubic piece of a table; with a fine grid they make
        the positivity check of the problem exact for sinusoids and tables."""
        p = np.asarray(self.params, dtype=float)
        if self.kind == "sinusoid" and p[3] != 0 and p[0] != 0:
            amplitude, _, phase, k = p
            trough = -np.pi / 2 if amplitude > 0 else np.pi / 2  # where sin(ks + phase) = −sign(A)
            lo, hi = sorted(((phase - trough) / (2 * np.pi), (k * length + phase - trough) / (2 * np.pi)))
            if hi - lo > 1e6:
                return np.zeros(0)  # a million periods: left to the grid
            m = np.arange(np.ceil(lo), np.floor(hi) + 1)
            pts = (trough + 2 * np.pi * m - phase) / k
            return pts[(pts >= 0) & (pts <= length)]
        if self.kind == "gaussian":
            pts = p[2::3]
            return pts[(pts >= 0) & (pts <= length)]
        if self.kind == "table":
            knots = np.asarray(self.knots)
            coeffs = np.asarray(p).reshape(len(knots) - 1, 4)
            out = []
            for i, (c0, c1, c2, c3) in enumerate(coeffs):
                for t in np.roots([3 * c3, 2 * c2, c1]) if abs(c3) + abs(c2) > 0 else []:
                    if abs(t.imag) < 1e-12 and 0 <= t.real <= knots[i + 1] - knots[i]:
                        out.append(knots[i] + t.real)
            pts = np.asarray(out)
            return pts[(pts >= 0) & (pts <= length)] if len(pts) else pts
        return np.zeros(0)

    @functools.cached_property
    def function(self) -> ca.Function:
        """CasADi Function ``rho(s, p) -> (ϱ, ϱ')``, built once per profile."""
        s = ca.SX.sym("s")
        p = ca.SX.sym("p", len(self.params))
        rho = self.expression(s, p)
        return ca.Function("rho", [s, p], [rho, ca.jacobian(rho, s)], ["s", "p"], ["rho", "drho"])

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ϱ and ϱ' at the arc-length values ``s`` (numpy, same shape as ``s``); the scalar Function is
        evaluated column by column on the row of all values."""
        s = np.asarray(s, dtype=float)
        rho, drho = self.function(s.reshape(1, -1), ca.DM(self.params))
        return np.asarray(rho).reshape(s.shape), np.asarray(drho).reshape(s.shape)


def reference_stiffness(profile: Profile, length: float) -> float:
    """ϱ_ref, the mean of ϱ over [0, L] (257 points): the stiffness scale of the nondimensionalisation and of
    the dimensionless certificate figures."""
    return float(np.mean(profile.evaluate(np.linspace(0.0, length, 257))[0]))


def periodic_table(values) -> bool:
    """Whether a closed curve's table is periodic (first and last value agree to 1e-12): then its spline is
    the periodic C² one; otherwise not-a-knot, and ϱ jumps at the closure point γ(0) = γ(L)."""
    return abs(values[0] - values[-1]) <= 1e-12 * max(abs(values[0]), 1.0)


def make_profile(spec: dict, closed: bool) -> Profile:
    """Build the :class:`Profile` of a validated ``[stiffness]`` table."""
    kind = spec["profile"]
    if kind == "constant":
        return Profile(kind, (spec["value"],))
    if kind == "sinusoid":
        return Profile(kind, (spec["amplitude"], spec["offset"], spec["phase"], spec["wavenumber"]))
    if kind == "gaussian":
        flat = [spec["offset"]]
        for bump in spec["bumps"]:
            flat += [bump["amplitude"], bump["center"], bump["width"]]
        return Profile(kind, tuple(flat))
    if kind == "table":
        knots = np.asarray(spec["s"], dtype=float)
        periodic = closed and periodic_table(spec["values"])
        coeffs = spline_coefficients(knots, np.asarray(spec["values"], dtype=float), periodic=periodic)
        return Profile(kind, tuple(coeffs.T.ravel(order="F")), tuple(knots), periodic)
    raise ValueError(f"unknown stiffness profile {kind!r}")
