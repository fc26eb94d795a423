"""The pseudo-arclength corrector: Newton on the NLP's equality rows g(w, p(λ)) = 0 bordered by the arclength
condition (Keller's bordered system, sparse LU), the branch tangent, and the Moore–Spence bordering with a phase
condition where a free symmetry makes ∂g/∂w singular.
"""

from __future__ import annotations

import math

import numpy as np

from .parameter import Parameter

NEWTON_ITERATIONS = 8  # corrector iterations before a step counts as failed
SINGULAR = 1e-9  # ∂g/∂w counts as singular (a free symmetry) when |∂g/∂w·v|/|v| ≤ this × its largest entry


class _Bordered:
    """The NLP's equality rows g(w, p) and the bordered solve [[∂g/∂w, ∂g/∂p·t], [cᵀ, c_λ]] z = b (sparse
    LU, CasADi csparse) of one Solver; ``values(λ)`` is p(λ) (the Solver re-parametrised).

    A continuous symmetry that the gauges leave free (the start point sliding along a closed space curve of
    constant ϱ) makes ∂g/∂w singular: its solutions form a curve through each point of the branch, and the
    bordered matrix is singular too. The first tangent detects it (:meth:`_kernel`); then the system is
    bordered once more (the Moore–Spence / Keller treatment of a known null vector): a phase condition
    ⟨v, w − w_pred⟩ = 0 on the right null vector v picks one point of each orbit, and an unfolding term ε·u
    with the left null vector u keeps the system square, {g(w, λ) + εu = 0, phase, arclength}; the solution has
    ε = 0 (the corrector accepts only max|g| ≤ tol)."""

    def __init__(self, solver, par: Parameter):
        import casadi as ca

        from .transcription import transcribe

        self.solver, self.par = solver, par
        if solver.geometry.mode.minimize:
            nlp, _, _, derivatives = transcribe(solver.model, solver.scheme, solver.mesh, minimize=False)
        else:  # the Solver's own NLP (a branch's start always is stationary)
            nlp, _, derivatives = solver._own_nlp
        n_w = nlp["x"].numel()
        self.n_eq = nlp["g"].numel() - solver.model.n_branch
        self.theta = 1.0 / n_w
        w, p = ca.MX.sym("w", n_w), ca.MX.sym("p", nlp["p"].numel())
        t, c, cl = ca.MX.sym("t", p.numel()), ca.MX.sym("c", n_w), ca.MX.sym("cl")
        b = ca.MX.sym("b", self.n_eq + 1)
        g_of = ca.Function("g", [nlp["x"], nlp["p"]], [nlp["g"][:self.n_eq]])
        g, jac = derivatives["jac_g"](w, p)
        J = jac[:self.n_eq, :]
        column = ca.jtimes(g_of(w, p), p, t)
        A = ca.vertcat(ca.horzcat(J, column), ca.horzcat(c.T, cl))
        self.g = g_of
        self.dg_dlam = ca.Function("dg_dlam", [w, p, t], [column])
        self.bordered = ca.Function("bordered", [w, p, t, c, cl, b], [ca.solve(A, b, "csparse")])
        self.g_all = ca.Function("g_all", [w, p], [g])
        # the symmetry's treatment: u, v the left and right null vectors of ∂g/∂w (see the class docstring)
        u, v = ca.MX.sym("u", self.n_eq), ca.MX.sym("v", n_w)
        A2 = ca.vertcat(ca.horzcat(J, column, u), ca.horzcat(c.T, cl, 0), ca.horzcat(v.T, 0, 0))
        b2 = ca.MX.sym("b2", self.n_eq + 2)
        self.augmented = ca.Function("augmented", [w, p, t, c, cl, u, v, b2], [ca.solve(A2, b2, "csparse")])
        self.square = self.n_eq == n_w
        if self.square:
            r1, r2 = ca.MX.sym("r1", self.n_eq), ca.MX.sym("r2", n_w)
            K = ca.vertcat(ca.horzcat(J, r1), ca.horzcat(r2.T, 0))
            e = ca.DM.zeros(self.n_eq + 1)
            e[-1] = 1.0
            self.kernel = ca.Function("kernel", [w, p, r1, r2], [ca.solve(K, e, "csparse"), ca.solve(K.T, e, "csparse"),
                                                                 ca.mmax(ca.fabs(J))])
        self.null: tuple[np.ndarray, np.ndarray] | None = None  # (u, v) when ∂g/∂w is singular
        self._probed = False
        self.line: tuple[float, np.ndarray, np.ndarray] | None = None  # see fit_line
        self._last: tuple[float, np.ndarray] | None = None  # the last λ evaluated and its p

    def values(self, lam: float) -> np.ndarray:
        """p(λ): ϱ̂ at the collocation points and the boundary values of the problem at λ (on the line found by
        :meth:`fit_line` when p is affine in λ, else evaluated; either way the Solver's own parameters are not
        changed: the re-solve at a point binds its problem itself)."""
        if self.line is not None:
            lam0, p0, dp = self.line
            return p0 + (lam - lam0) * dp
        return self._evaluate(lam)

    def _evaluate(self, lam: float) -> np.ndarray:
        if self._last is not None and self._last[0] == lam:  # the corrector's last λ is the tangent's
            return self._last[1]
        self.solver._reparametrise(self.par.unchecked_at(lam))
        p = np.concatenate([self.solver.rho_points, self.solver.model.boundary_params])
        self._last = (lam, p)
        return p

    def slope(self, lam: float) -> np.ndarray:
        """dp/dλ: the line's, or by central differences (p(λ) is a numpy evaluation of the stiffness and end
        values)."""
        if self.line is not None:
            return self.line[2]
        h = 1e-6 * max(1.0, abs(lam))
        return (self._evaluate(lam + h) - self._evaluate(lam - h)) / (2 * h)

    def fit_line(self, lam0: float, target: float) -> None:
        """Use p(λ) = p(λ₀) + (λ − λ₀)·dp/dλ from now on, dp/dλ the secant from λ₀ to the target, when that line
        reproduces p to rounding (1e-12 of max|p|) halfway and half a span beyond both ends (end positions,
        amplitudes, offsets and table values enter p linearly): the corrector then evaluates no stiffness
        profile. The Solver is left bound to λ₀."""
        span = target - lam0
        p0 = self._evaluate(lam0)
        dp = (self._evaluate(target) - p0) / span
        scale = max(1.0, float(np.max(np.abs(p0))))
        try:
            off = max(float(np.max(np.abs(self._evaluate(lam) - p0 - (lam - lam0) * dp)))
                      for lam in (lam0 + 0.5 * span, target + 0.5 * span, lam0 - 0.5 * span))
        except (ValueError, ArithmeticError):  # a value beyond the ends that the profile cannot take
            off = math.inf
        if off <= 1e-12 * scale:
            self.line = (lam0, p0, dp)
        self._last = None
        self._evaluate(lam0)

    def _kernel(self, w: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """The unit left and right null vectors (u, v) of ∂g/∂w at (w, p) when it is singular, else None: v from
        the bordered system [[∂g/∂w, r₁], [r₂ᵀ, 0]] (v, ε) = (0, 1) with fixed pseudo-random r₁, r₂ (then
        ∂g/∂w·v = −εr₁), u from its transpose; singular when |ε|·|r₁|/|v| ≤ ``SINGULAR``·max|∂g/∂w|."""
        if not self.square:
            return None
        rng = np.random.default_rng(20240404)
        r1, r2 = rng.standard_normal(self.n_eq), rng.standard_normal(len(w))
        right, left, largest = self.kernel(w, p, r1, r2)
        right, left = np.asarray(right).ravel(), np.asarray(left).ravel()
        v, u = right[:-1], left[:-1]
        if not (np.all(np.isfinite(right)) and np.all(np.isfinite(left))):
            return None
        ratio = abs(right[-1]) * np.linalg.norm(r1) / max(np.linalg.norm(v), 1e-300)
        if ratio > SINGULAR * float(largest):
            return None
        return u / np.linalg.norm(u), v / np.linalg.norm(v)

    def solve(self, w: np.ndarray, lam: float, p: np.ndarray, t: np.ndarray, c: np.ndarray, cl: float,
              b: np.ndarray) -> np.ndarray:
        """The bordered solve for (δw, δλ) with right-hand side ``b`` = (rows of g, arclength row); with a
        symmetry, bordered by the phase row and the unfolding column too (their right-hand side and ε dropped)."""
        if self.null is None:
            return np.asarray(self.bordered(w, p, t, c * self.theta, cl, b)).ravel()
        u, v = self.null
        return np.asarray(self.augmented(w, p, t, c * self.theta, cl, u, v, np.append(b, 0.0))).ravel()[:-1]

    def tangent(self, w: np.ndarray, lam: float, previous: tuple[np.ndarray, float]) -> tuple[np.ndarray, float]:
        """The unit tangent (ẇ, λ̇) of the branch at (w, λ), oriented along ``previous`` (its inner product
        with it is positive): the kernel of [∂g/∂w, ∂g/∂λ] bordered by the previous tangent (and, with a
        symmetry, orthogonal to its orbit: ⟨v, ẇ⟩ = 0, the null vectors refreshed at (w, λ))."""
        p, t = self.values(lam), self.slope(lam)
        if not self._probed or self.null is not None:
            self.null = self._kernel(w, p) or self.null
            self._probed = True
        b = np.zeros(self.n_eq + 1)
        b[-1] = 1.0
        z = self.solve(w, lam, p, t, previous[0], previous[1], b)
        return self._unit(z)

    def regular_tangent(self, newton, w: np.ndarray, lam: float,
                        previous: tuple[np.ndarray, float]) -> tuple[np.ndarray, float]:
        """:meth:`tangent` where ∂g/∂w is regular (no symmetry; away from folds), by the Solver's ``newton``
        condensed solve instead of the bordered LU: ẇ = λ̇·z with ∂g/∂w·z = −∂g/∂λ, normalised and oriented
        along ``previous`` (the same kernel of [∂g/∂w, ∂g/∂λ])."""
        p = self.values(lam)
        rhs = np.zeros(self.n_eq + self.solver.model.n_branch)
        rhs[:self.n_eq] = -np.asarray(self.dg_dlam(w, p, self.slope(lam))).ravel()
        z = np.append(newton.solve_linear(w, p, rhs), 1.0)
        sign = 1.0 if self.theta * float(z[:-1] @ previous[0]) + previous[1] >= 0 else -1.0
        return self._unit(sign * z)

    def _unit(self, z: np.ndarray) -> tuple[np.ndarray, float]:
        n = math.sqrt(self.theta * float(z[:-1] @ z[:-1]) + z[-1] ** 2)
        return z[:-1] / n, float(z[-1] / n)

    def correct(self, w_pred: np.ndarray, lam_pred: float, tangent: tuple[np.ndarray, float],
                tol: float) -> tuple[np.ndarray, float, int] | None:
        """Newton on {g(w, p(λ)) = 0, θ⟨w − w_pred, ẇ⟩ + (λ − λ_pred)λ̇ = 0} from the predictor (with a symmetry:
        {g + εu = 0, the arclength row, ⟨v, w − w_pred⟩ = 0}); (w, λ, iterations) when max|g| ≤ ``tol`` (scaled
        rows), None when it diverges or does not converge."""
        w, lam, eps = w_pred.copy(), lam_pred, 0.0
        tw, tl = tangent
        t = self.slope(lam)
        last = math.inf
        for it in range(NEWTON_ITERATIONS + 1):
            p = self.values(lam)
            r = np.asarray(self.g(w, p)).ravel()
            norm = float(np.max(np.abs(r))) if len(r) else 0.0
            if not math.isfinite(norm) or (it >= 2 and norm > last):
                return None
            if norm <= tol:
                return w, lam, it
            if it == NEWTON_ITERATIONS:
                return None
            arc = self.theta * float(tw @ (w - w_pred)) + tl * (lam - lam_pred)
            if self.null is None:
                z = self.solve(w, lam, p, t, tw, tl, -np.append(r, arc))
            else:
                u, v = self.null
                rhs = -np.concatenate([r + eps * u, [arc, float(v @ (w - w_pred))]])
                z = np.asarray(self.augmented(w, p, t, tw * self.theta, tl, u, v, rhs)).ravel()
                eps += float(z[-1])
                z = z[:-1]
            if not np.all(np.isfinite(z)):
                return None
            w, lam, last = w + z[:-1], lam + float(z[-1]), norm
        return None
