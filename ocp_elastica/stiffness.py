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

from .equations import batch


def _slopes(h: np.ndarray, delta: np.ndarray, periodic: bool) -> np.ndarray:
    """First derivatives of the C² cubic spline at the n + 1 knots, from the interval lengths ``h`` and the
    secant slopes ``delta`` (n each): the tridiagonal system of C² continuity (cyclic when ``periodic``; else
    the not-a-knot rows at both ends, as in scipy's CubicSpline), solved as one sparse LU (CasADi csparse):
    3n nonzeros, time and memory linear in n."""
    n = len(h)
    if periodic:
        # unknowns s_0 … s_{n−1} (s_n = s_0); row i: C² at knot i between intervals i − 1 (mod n) and i
        i = np.arange(n)
        prev = (i - 1) % n
        rows = np.concatenate([i, i, i])
        cols = np.concatenate([prev, i, (i + 1) % n])
        vals = np.concatenate([h, 2 * (h[prev] + h), h[prev]])
        rhs = 3 * (h * delta[prev] + h[prev] * delta)
    else:
        i = np.arange(1, n)
        d0, d1 = h[0] + h[1], h[-2] + h[-1]
        rows = np.concatenate([[0, 0], i, i, i, [n, n]])
        cols = np.concatenate([[0, 1], i - 1, i, i + 1, [n - 1, n]])
        vals = np.concatenate([[h[1], d0], h[1:], 2 * (h[:-1] + h[1:]), h[:-1], [d1, h[-2]]])
        rhs = np.concatenate([[((h[0] + 2 * d0) * h[1] * delta[0] + h[0] ** 2 * delta[1]) / d0],
                              3 * (h[1:] * delta[:-1] + h[:-1] * delta[1:]),
                              [(h[-1] ** 2 * delta[-2] + (2 * d1 + h[-1]) * h[-2] * delta[-1]) / d1]])
    size = n if periodic else n + 1
    # entries of one (row, column) summed: with two intervals the cyclic neighbours coincide
    flat, where = np.unique(rows * size + cols, return_inverse=True)
    A = ca.DM.triplet((flat // size).tolist(), (flat % size).tolist(),
                      np.bincount(where, weights=vals).tolist(), size, size)
    slopes = np.asarray(ca.solve(A, ca.DM(rhs), "csparse")).ravel()
    return np.append(slopes, slopes[0]) if periodic else slopes


def spline_coefficients(knots: np.ndarray, values: np.ndarray, periodic: bool) -> np.ndarray:
    """Coefficients ``c[i] = (c0, c1, c2, c3)`` of the cubic c0 + c1 t + c2 t² + c3 t³, t = s − sᵢ, on each
    interval [sᵢ, sᵢ₊₁] of the C² interpolating spline; ``periodic`` closes it C² (values[0] must equal
    values[-1]), otherwise the not-a-knot end conditions (third derivative continuous at s₁ and s_{n−2}).
    Time and memory are linear in the number of knots."""
    knots, values = np.asarray(knots, dtype=float), np.asarray(values, dtype=float)
    h = np.diff(knots)
    delta = np.diff(values) / h
    slopes = _slopes(h, delta, periodic)
    c2 = (3 * delta - 2 * slopes[:-1] - slopes[1:]) / h
    c3 = (slopes[:-1] + slopes[1:] - 2 * delta) / h ** 2
    return np.column_stack([values[:-1], slopes[:-1], c2, c3])


def bspline_form(knots: np.ndarray, coeffs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The piecewise cubic ``coeffs`` (as from :func:`spline_coefficients`) on ``knots`` as a cubic B-spline:
    (knot vector, B-spline coefficients), the same C² spline. Control point j is the blossom of a piece over
    its support at (u_{j+1}, u_{j+2}, u_{j+3}). The end pieces are continued polynomially for one length of the
    table beyond each end (as the piecewise form extrapolates), so that an integrator stepping slightly past
    s = L sees the same smooth ϱ."""
    n = len(knots) - 1
    pad = knots[-1] - knots[0]
    breaks = np.concatenate([[knots[0] - pad], knots, [knots[-1] + pad]])
    u = np.concatenate([[breaks[0]] * 3, breaks, [breaks[-1]] * 3])
    j = np.arange(len(u) - 4)
    piece = _control_piece(n, len(j))
    c = coeffs[piece]
    a, b, d = (u[j + m] - knots[piece] for m in (1, 2, 3))
    ctrl = c[:, 0] + c[:, 1] * (a + b + d) / 3 + c[:, 2] * (a * b + a * d + b * d) / 3 + c[:, 3] * a * b * d
    return u, ctrl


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
            if not isinstance(s, ca.MX):
                raise TypeError("a table's ϱ(s) is a B-spline node: call it with MX symbols (Profile.symbol)")
            u, to_control = self._bspline
            control = ca.mtimes(to_control, p if isinstance(p, ca.MX) else ca.DM(p))
            return ca.bspline(s, control, [u], [3], 1, {"lookup_mode": ["binary"]})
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
            knots = self._knot_array
            c1, c2, c3 = (np.asarray(p).reshape(len(knots) - 1, 4)[:, m] for m in (1, 2, 3))
            # roots of ϱ' = c1 + 2c2 t + 3c3 t² on each piece, all pieces at once
            qa, qb = 3 * c3, 2 * c2
            disc = qb * qb - 4 * qa * c1
            root = np.sqrt(np.where(disc >= 0, disc, np.nan))
            with np.errstate(divide="ignore", invalid="ignore"):
                # the numerically stable pair: q = −(b + sign(b)√disc)/2, t = q/a and c/q; linear when a = 0
                q = -0.5 * (qb + np.where(qb >= 0, root, -root))
                t = np.concatenate([np.where(qa != 0, q / qa, -c1 / qb), np.where(q != 0, c1 / q, np.nan)])
            left = np.concatenate([knots[:-1], knots[:-1]])
            width = np.concatenate([np.diff(knots)] * 2)
            inside = np.isfinite(t) & (t >= 0) & (t <= width)
            pts = left[inside] + t[inside]
            return pts[(pts >= 0) & (pts <= length)]
        return np.zeros(0)

    @property
    def symbol(self) -> type:
        """The CasADi symbol class that :meth:`expression` takes for ``s``: MX for tables (a B-spline node,
        cheap at any number of knots), SX for the analytic profiles."""
        return ca.MX if self.kind == "table" else ca.SX

    @functools.cached_property
    def _knot_array(self) -> np.ndarray:
        return np.asarray(self.knots, dtype=float)

    @functools.cached_property
    def _bspline(self) -> tuple[list[float], ca.DM]:
        """A table's B-spline knot vector and the sparse linear map (four nonzeros a row) from its piece
        coefficients, the parameter vector, to its control points: the blossom is linear in the coefficients,
        so column m of the map comes from the unit monomial tᵐ on every piece."""
        knots = self._knot_array
        n = len(knots) - 1
        rows, cols, vals = [], [], []
        for m in range(4):
            unit = np.zeros((n, 4))
            unit[:, m] = 1.0
            u, weights = bspline_form(knots, unit)
            rows.append(np.arange(len(weights))); cols.append(4 * _control_piece(n, len(weights)) + m)
            vals.append(weights)
        r, c, v = (np.concatenate(x) for x in (rows, cols, vals))
        return u.tolist(), ca.DM.triplet(r.tolist(), c.tolist(), v.tolist(), len(rows[0]), 4 * n)

    @functools.cached_property
    def function(self) -> ca.Function:
        """CasADi Function ``rho(s, p) -> (ϱ, ϱ')``, built once per kind and number of parameters (a table's once
        per profile: its knots are part of it)."""
        return _rho_function(self) if self.kind == "table" else _analytic_function(self.kind, len(self.params))

    def evaluate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ϱ and ϱ' at the arc-length values ``s`` (numpy, same shape as ``s``). Tables: the piece of each s by
        binary search, Horner's rule (linear in len(s), logarithmic in the knots); a constant: its
        :meth:`expression` evaluated on the array (ϱ' = 0); the other analytic profiles: the scalar Function
        mapped over the row of all values (a constant ϱ called unmapped on a row takes 0.17 s for 4001 values)."""
        s = np.asarray(s, dtype=float)
        if self.kind == "table":
            knots = self._knot_array
            coeffs = np.asarray(self.params, dtype=float).reshape(len(knots) - 1, 4)
            i = np.clip(np.searchsorted(knots, s, side="right") - 1, 0, len(knots) - 2)
            t = s - knots[i]
            c0, c1, c2, c3 = (coeffs[i, m] for m in range(4))
            return c0 + t * (c1 + t * (c2 + t * c3)), c1 + t * (2 * c2 + 3 * t * c3)
        if s.size == 0:
            return np.zeros(s.shape), np.zeros(s.shape)
        if self.kind == "constant":  # its expression on the array itself, the same floating-point operation as the
            # mapped Function's (0.03–0.1 ms a call saved, a re-solve of pinned–pinned makes seven)
            return np.asarray(self.expression(s, np.asarray(self.params, dtype=float))), np.zeros(s.shape)
        rho, drho = batch(self.function, s.size, (1,))(s, np.asarray(self.params, dtype=float))
        return rho.reshape(s.shape), drho.reshape(s.shape)


def _rho_function(profile: Profile) -> ca.Function:
    """:attr:`Profile.function` of ``profile``."""
    s = profile.symbol.sym("s")
    p = profile.symbol.sym("p", len(profile.params))
    rho = profile.expression(s, p)
    # dense outputs: a structurally zero ϱ' (constant ϱ) evaluated on a row of n values costs O(n²) otherwise
    return ca.Function("rho", [s, p], [ca.densify(rho), ca.densify(ca.jacobian(rho, s))], ["s", "p"],
                       ["rho", "drho"])


@functools.lru_cache(maxsize=None)
def _analytic_function(kind: str, n_params: int) -> ca.Function:
    """:attr:`Profile.function` of the analytic profiles of ``kind`` with ``n_params`` parameters (shared: the
    parameters are an input)."""
    return _rho_function(Profile(kind, (0.0,) * n_params))


def _control_piece(n: int, count: int) -> np.ndarray:
    """The table piece whose polynomial :func:`bspline_form` blossoms for each of its ``count`` control points."""
    piece = np.clip(np.arange(n + 2) - 1, 0, n - 1)
    return piece[np.clip(np.arange(count) - 2, 0, n + 1)]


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
