"""Newton's method on the KKT system of a minimize-mode NLP: a warm re-solve without Ipopt.

A minimize re-solve (``Solver.solve(**changes)`` after a converged solve) starts at the previous minimiser (w, λ)
of the NLP min f(w, p) subject to g(w, p) = 0 (the last ``n_branch`` rows of g are inequalities that only pick
a branch: inactive, checked after convergence). For a small change of p the new minimiser is the root near it of
the square KKT system

    F(w, λ) = (∇f + Jᵀλ, g) = 0,

with the Newton matrix K = [[H, Jᵀ], [J, 0]], H = ∇²(f + λᵀg) the Hessian of the Lagrangian (CasADi's sign
convention: Ipopt's ``lam_g``), built once per Solver (at its first re-solve) from the transcription's own exact
derivatives — the Hessian and Jacobian Ipopt uses — and evaluated through the buffer interface. K is factorised
by interval (:class:`_Blocks`: each interval's private unknowns and defect multipliers eliminated by the
null-space method, the rest block tridiagonal for :func:`ocp_elastica.inertia.factorise`), which also gives its
inertia. A full step factorises K; the following steps are chord steps with that factorisation (a residual
evaluation and the solve) while each cuts max |F| at least by ``CHORD_CONTRACTION``, and a converged re-solve
keeps it for the next one, which starts with chord steps (a sweep's re-solves then factorise only when a chord
step stops contracting; a kept factorisation solves by explicit inverses, :meth:`_Blocks.densify`) —
Anderson-accelerated (:class:`Anderson`), from the extrapolation of the last solutions (w and λ: secant or
quadratic) unless its first chord step fails (pinned–pinned: 4 chord steps instead of 7); a backtracking line
search on ½|F|² damps the full steps. Converged: max |F| ≤ the tolerance
Ipopt is given (after chord steps ≤ :data:`POLISH` times it, or where a chord step stops contracting; or a full step at rounding level with the
residual within 100× of it), every branch row ≥ −tol, and the inertia of the last factorised K — at the last
full step's point (possibly of an earlier re-solve), from which the chord steps converged with contraction ≤ 1/4: the spectral radius of
K₀⁻¹(K₀ − K) below 1 keeps K₀ + t(K − K₀) non-singular on the way, so the inertia is K's too (empirically: the
contraction estimates that radius) — that of a strict local minimiser on the constraint manifold: n_neg(K) = the
number of equality rows, no zero pivot. Anything else — not converged in :data:`MAX_ITERATIONS` full steps, a
failed line search, a saddle or a degenerate point — and the caller runs Ipopt from the same start.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import progress
from .equations import Buffered
from .transcription import Layout
from . import inertia
from .newton import ARMIJO, CHORD_CONTRACTION, MAX_CHORD_STEPS, MIN_STEP, ROUNDING_RESIDUAL, ROUNDING_STEP, NewtonResult

MAX_ITERATIONS = 8
"""Full Newton steps before giving up (then Ipopt): a re-solve from the previous minimiser takes 1–2 and chord
steps."""
METHOD = "kkt-newton"
"""The JSON ``solver.method`` of a re-solve that Newton on the KKT system finished."""
POLISH = 1e-1
"""After chord steps a re-solve ends at max |F| ≤ POLISH·tol (or where a chord step stops contracting): a linearly
converging iteration stops just below tol, and the energy's error is first order in the residual (stopping at tol
itself moved pinned–pinned energies by up to 1.1e-11 relative). At Ipopt's tolerance 1e-12 of the shipped files the
residual's rounding floor is 1.1–8e-14, so 1e-2 (1e-14) was never reached and every re-solve ended with a chord
step that failed to contract, one residual and solve wasted; 1e-1 stops at that same point (24 re-solves of
pinned–pinned and the 3-fold: bit for bit the same results)."""
ENABLED = True
"""Whether minimize re-solves try Newton on the KKT system first (the benchmark switches it off)."""
ANDERSON_MEMORY = 3
"""Chord steps are Anderson-accelerated over this many earlier steps of the same solve (0: plain chord steps)."""
DENSE_LIMIT = 600
"""A factorisation carried into a later re-solve has its chord solves done with explicit inverses
(:meth:`_Blocks.densify`) when the Schur complement of the private blocks has at most this many unknowns. Measured
(load 3): 2-D, 64 intervals, 391 unknowns: a solve 0.56 → 0.14 ms, formed once in 3–17 ms (a sweep's re-solves
keep one factorisation); 3-D, 64 intervals, 783: 0.66 → 0.49 ms for 69 ms, not worth it."""


class Anderson:
    """Anderson acceleration (type II, memory :data:`ANDERSON_MEMORY`) of the chord iteration z ← z + d(z),
    d(z) = −K₀⁻¹F(z) with a kept factorisation K₀. With the accepted iterates z_j and their steps d_j of the last
    m steps, the next iterate from z (step d) is z + d − (ΔZ + ΔD)γ, ΔZ = [z − z_j], ΔD = [d − d_j], γ minimising
    |d − ΔDγ| (least squares): on a linear F that is GMRES on K₀⁻¹F = 0, which removes the few eigenvalues of
    I − K₀⁻¹K that slow the plain iteration (K's change since K₀) one per step. No evaluation beyond the plain
    iteration's; the first step of a solve is the plain chord step."""

    def __init__(self, memory: int | None = None):
        self.memory = ANDERSON_MEMORY if memory is None else memory
        self._z: list[np.ndarray] = []
        self._d: list[np.ndarray] = []

    def propose(self, z: np.ndarray, d: np.ndarray) -> np.ndarray | None:
        """The accelerated next iterate from ``z`` and its chord step ``d``; None without history (then z + d)."""
        if not self._z:
            return None
        dD = d - np.asarray(self._d)  # [k × n], one row a difference
        gamma = np.linalg.lstsq(dD @ dD.T, dD @ d, rcond=None)[0]  # the normal equations: k ≤ 3 unknowns
        return z + d - gamma @ (z - np.asarray(self._z) + dD)

    def accept(self, z: np.ndarray, d: np.ndarray) -> None:
        """Remember the iterate ``z`` and its step ``d`` once the step from it was taken."""
        if self.memory:
            self._z, self._d = [*self._z[1 - self.memory:], z], [*self._d[1 - self.memory:], d]

    def reset(self) -> None:
        """Forget the history (the next proposal is the plain chord step)."""
        self._z, self._d = [], []



class KKTNewton:
    """Damped Newton on the KKT system of the minimize NLP ``nlp`` (exact ``derivatives`` of the transcription:
    ``{"jac_g", "hess_lag"}``); ``n_branch`` inequality rows at the end of g. Built on the first minimize
    re-solve."""

    def __init__(self, nlp: dict, derivatives, layout: Layout, n_branch: int):
        w, p = nlp["x"], nlp["p"]
        n_g, n_w = nlp["g"].numel(), w.numel()
        self.n_eq, self.n_w, self.n_branch = n_g - n_branch, n_w, n_branch
        lam = ca.MX.sym("lam", self.n_eq)
        lam_g = ca.vertcat(lam, ca.MX(n_branch, 1))
        upper = derivatives["hess_lag"](w, p, 1.0, lam_g)
        hessian = upper + ca.triu(upper, False).T
        g, jac = derivatives["jac_g"](w, p)
        jac = jac[:self.n_eq, :]
        residual = ca.vertcat(ca.gradient(nlp["f"], w) + ca.mtimes(jac.T, lam), g[:self.n_eq])
        matrix = ca.blockcat([[hessian, jac.T], [jac, ca.MX(self.n_eq, self.n_eq)]])
        # a chord step's residual without the Jacobian: ∇_w(f + λᵀg) by one reverse sweep (0.7× the time of
        # ∇f + Jᵀλ through the assembled Jacobian; equal to rounding)
        g_rows = nlp["g"]
        lagrangian = ca.gradient(nlp["f"] + ca.dot(lam_g, g_rows), w)
        self._residual = Buffered(ca.Function("kkt_residual", [w, p, lam], [ca.vertcat(lagrangian, g_rows[:self.n_eq]),
                                                                             g_rows[self.n_eq:]]))
        self._matrix = Buffered(ca.Function("kkt_matrix", [w, p, lam], [matrix.nz[:], residual, g[self.n_eq:]]))
        self.sparsity = matrix.sparsity()
        self._blocks = _Blocks(self.sparsity, layout, self.n_eq)
        self._kept: _Factors | None = None  # the factorisation whose inertia the last converged solve checked

    def residual(self, w: np.ndarray, lam: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(F = (∇f + Jᵀλ, g_eq), the branch rows) at (w, λ_eq)."""
        return tuple(self._residual(w, p, lam))

    def solve(self, w0: np.ndarray, lam0: np.ndarray, p: np.ndarray, tol: float,
              max_iter: int = MAX_ITERATIONS, predicted: tuple[np.ndarray, np.ndarray] | None = None) -> NewtonResult:
        """Damped Newton from (``w0``, ``lam0``: every row of g's multipliers) for parameters ``p`` until
        max |F| ≤ ``tol``; the result's ``lam`` holds every row's multiplier (the branch rows' zero). ``predicted``:
        another start (w, λ), taken instead when a factorisation is kept, unless its residual is not finite or the
        first chord step from it does not contract (then from (w0, λ0)): the last solution's residual, first order
        in the change of p where the prediction's is second or third, is evaluated only then."""
        n_w = self.n_w
        z = np.concatenate([np.asarray(w0, dtype=float), np.asarray(lam0, dtype=float)[:self.n_eq]])
        mon = progress.current()
        steps = chords = 0
        accel = Anderson()
        # the last factorisation, while chord steps with it contract: at first the one kept by the last converged
        # re-solve (its inertia checked there), so a re-solve may need no new factorisation at all
        factors = counted = self._kept
        self._kept = None
        if factors is not None:  # kept across re-solves: its chord solves by explicit inverses from now on
            self._blocks.densify(factors)
        # with a kept factorisation and a prediction: chord steps from the prediction, unless its residual is not
        # finite or its first chord step fails, then from the last solution (``fallback``, not evaluated before)
        fallback = None
        if factors is None:
            values, F, branch = self._matrix(z[:n_w], p, z[n_w:])
        else:
            if predicted is not None:
                fallback, z = z, np.concatenate([np.asarray(predicted[0], dtype=float),
                                                 np.asarray(predicted[1], dtype=float)[:self.n_eq]])
            values, (F, branch) = None, self._residual(z[:n_w], p, z[n_w:])
            if fallback is not None and not np.all(np.isfinite(F)):
                z, fallback = fallback, None
                F, branch = self._residual(z[:n_w], p, z[n_w:])
        merit = 0.5 * float(F @ F)
        while True:
            residual = float(np.max(np.abs(F)))
            if not np.isfinite(residual):
                return self._result(z, False, steps, residual, "non-finite residual", chords)
            # chord steps converge linearly, ending just below tol: they continue to POLISH·tol while they contract
            if residual <= tol and (factors is None or residual <= POLISH * tol or chords >= MAX_CHORD_STEPS):
                return self._finish(z, p, values, branch, counted, steps, residual, tol, chords)
            if mon is not None and mon.expired():
                return self._result(z, False, steps, residual, "time limit", chords)
            if factors is not None and chords < MAX_CHORD_STEPS:
                with inertia.one_blas_thread():
                    d = -self._blocks.apply(factors, F)
                # at residual ≤ tol a failed proposal ends the solve (rounding): no plain step tried after it
                accepted = self._chord(accel, z, d, p, CHORD_CONTRACTION * residual, retry=residual > tol)
                if accepted is not None:
                    (z, F, branch), values, chords, fallback = accepted, None, chords + 1, None
                    merit = 0.5 * float(F @ F)
                    continue
                if fallback is not None and residual > tol:  # the prediction's first chord step failed
                    z, fallback = fallback, None
                    F, branch = self._residual(z[:n_w], p, z[n_w:])
                    merit = 0.5 * float(F @ F)
                    accel.reset()
                    continue
                if residual <= tol:  # converged; the chord step no longer contracts (rounding)
                    return self._finish(z, p, values, branch, counted, steps, residual, tol, chords)
            factors = None
            accel.reset()
            if steps == max_iter:
                return self._result(z, False, steps, residual, f"not converged in {max_iter} KKT Newton steps", chords)
            if values is None:  # after chord steps: the KKT matrix at the current point
                values, F, branch = self._matrix(z[:n_w], p, z[n_w:])
            try:
                with inertia.one_blas_thread():
                    factors = counted = self._blocks.factorise(values)
                    dz = -self._blocks.apply(factors, F)
            except inertia.SingularPivot:
                return self._result(z, False, steps, residual, "singular KKT matrix (not a strict minimiser)", chords)
            if not np.all(np.isfinite(dz)):
                return self._result(z, False, steps, residual, "non-finite step", chords)
            if residual <= ROUNDING_RESIDUAL * tol and np.max(np.abs(dz)) <= ROUNDING_STEP * max(1.0, np.max(np.abs(z))):
                return self._finish(z, p, values, branch, counted, steps, residual, tol, chords)
            alpha = 1.0
            while True:
                trial = z + alpha * dz
                F_trial, branch_trial = self._residual(trial[:n_w], p, trial[n_w:])
                merit_trial = 0.5 * float(F_trial @ F_trial)
                if np.isfinite(merit_trial) and merit_trial <= (1 - ARMIJO * alpha) * merit:
                    break
                alpha *= 0.5
                if alpha < MIN_STEP:
                    return self._result(z, False, steps, residual, "line search failed", chords)
            if alpha < 1.0:
                factors = None  # a damped step: far from the root, where a frozen matrix does not pay
            z, F, branch, values, merit, steps = trial, F_trial, branch_trial, None, merit_trial, steps + 1

    def _chord(self, accel: Anderson, z: np.ndarray, d: np.ndarray, p: np.ndarray, bound: float, retry: bool
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """A chord step from ``z`` (its plain step ``d``) to max |F| ≤ ``bound``: the Anderson proposal of ``accel``
        or, if that does not get there and ``retry``, the plain step; (new z, its F, its branch rows), None when
        none does."""
        proposal = accel.propose(z, d)
        for trial in (z + d,) if proposal is None else (proposal, z + d) if retry else (proposal,):
            F, branch = self._residual(trial[:self.n_w], p, trial[self.n_w:])
            if np.all(np.isfinite(F)) and np.max(np.abs(F)) <= bound:
                accel.accept(z, d)
                return trial, F, branch
            accel.reset()
        return None

    def _finish(self, z: np.ndarray, p: np.ndarray, values: np.ndarray | None, branch: np.ndarray,
                counted: "_Factors | None", steps: int, residual: float, tol: float, chords: int) -> NewtonResult:
        """The result at a root of F (there the KKT matrix's non-zeros ``values`` and the ``branch`` rows; ``counted``
        the last factorisation, whose inertia is checked, None without one: then that of ``values``): converged
        unless a branch row is below −tol or the KKT matrix is singular or has another number of negative
        eigenvalues than equality rows. A converged solve keeps ``counted`` for the next re-solve's chord steps."""
        if branch.size and np.min(branch) < -tol:
            return self._result(z, False, steps, residual, "converged to the wrong branch of the end conditions",
                                chords)
        if counted is None:
            if values is None:
                values = self._matrix(z[:self.n_w], p, z[self.n_w:])[0]
            try:
                with inertia.one_blas_thread():
                    counted = self._blocks.factorise(values)
            except inertia.SingularPivot:
                return self._result(z, False, steps, residual, "singular KKT matrix (not a strict minimiser)", chords)
        negative, null = counted.negative, counted.null
        if null or negative != self.n_eq:
            return self._result(z, False, steps, residual, f"not a minimiser: the KKT matrix has {negative} negative "
                                f"and {null} zero eigenvalues for {self.n_eq} equality rows (a saddle or degenerate)",
                                chords)
        self._kept = counted
        return self._result(z, True, steps, residual, "", chords)

    def _result(self, z: np.ndarray, converged: bool, steps: int, residual: float, reason: str,
                chords: int) -> NewtonResult:
        lam = np.concatenate([z[self.n_w:], np.zeros(self.n_branch)])
        return NewtonResult(z[:self.n_w].copy(), converged, steps + chords, residual, reason, chords, lam, METHOD)


def run(solver, w0: np.ndarray, p: np.ndarray, tol: float) -> NewtonResult | None:
    """A minimize re-solve of ``solver`` (:class:`~ocp_elastica.solve.Solver`) by :class:`KKTNewton` from
    ``w0`` and the last converged solve's multipliers, the Newton solver built on first use (``solver._kkt``;
    False when the KKT matrix lacks the interval structure); None (Ipopt only) for a first solve, in stationary
    mode, without that structure or with :data:`ENABLED` off."""
    if not (ENABLED and solver.geometry.mode.minimize and solver._warm is not None and solver._warm_lam is not None):
        return None
    if solver._kkt is None:
        nlp, _, derivatives = solver._own_nlp
        try:
            solver._kkt = KKTNewton(nlp, derivatives, solver.layout, solver.model.n_branch)
        except ValueError:
            solver._kkt = False
    if not solver._kkt:
        return None
    return solver._kkt.solve(w0, solver._warm_lam, p, tol, predicted=solver._prediction(p) if w0 is solver._warm
                             else None)


class _Blocks:
    """The KKT matrix (sparsity ``sparsity``, unknowns z = (w, λ_eq)) split by mesh interval. Interval k's
    private part — the states at its collocation points, its controls and the multipliers of its defect and path
    rows — couples only to its own outer part — its mesh-point state (and globals' copy) and the multiplier of its
    continuity row — and to the border (the end state, the boundary, gauge and symmetry rows' multipliers); the
    outer parts form a block-tridiagonal matrix (a continuity row reaches the next mesh-point state). So the
    private blocks are eliminated first (a batch of small dense inverses; their inertia from their rows and reduced Hessians),
    and their Schur complement, block tridiagonal with the border, is factorised by
    :func:`ocp_elastica.inertia.factorise`; by Sylvester's law the negative eigenvalues of K are those of the
    private blocks plus those of the complement."""

    def __init__(self, sparsity: ca.Sparsity, layout: Layout, n_eq: int):
        n_w, N = layout.n_w(), layout.N
        n = n_w + n_eq
        block, place = np.full(n, -1), np.zeros(n, dtype=int)
        cont = np.arange(n_w + layout.continuity_slice().start, n_w + layout.continuity_slice().stop).reshape(N, -1)
        private = np.hstack([layout.interior_columns(), n_w + layout.interior_rows()])
        members = np.hstack([private, layout.interval_columns(), cont])
        block[members] = np.arange(N)[:, None]
        place[members] = np.arange(members.shape[1])[None, :]
        border = np.flatnonzero(block < 0)
        place[border] = np.arange(len(border))
        self.N, self.g, self.m, self.nb = N, members.shape[1], private.shape[1], len(border)
        self.members, self.border, self.n_i = members, border, layout.interior_columns().shape[1]
        self.square = layout.n_path == 0  # the defect rows on the collocation states: a square block
        rows, cols = (np.asarray(v, dtype=int) for v in sparsity.get_triplet())
        br, bc = block[rows], block[cols]
        nz = np.arange(len(rows))
        inner, border_r, border_c = (br >= 0) & (bc >= 0), br < 0, bc < 0
        outer = place >= self.m
        if (np.any(inner & (br != bc) & ~(outer[rows] & outer[cols])) or np.any(inner & (np.abs(br - bc) > 1))):
            raise ValueError("the KKT matrix does not have the transcription's interval structure")
        g = self.g
        sel = inner & (br == bc)
        self.d_nz, self.d_at = nz[sel], (br[sel] * g + place[rows[sel]]) * g + place[cols[sel]]
        sel = inner & (bc == br + 1)
        self.e_nz, self.e_at = nz[sel], (br[sel] * g + place[rows[sel]]) * g + place[cols[sel]]
        sel = ~border_r & border_c
        self.f_nz, self.f_at = nz[sel], (br[sel] * g + place[rows[sel]]) * self.nb + place[cols[sel]]
        sel = border_r & border_c
        self.g_nz, self.g_at = nz[sel], place[rows[sel]] * self.nb + place[cols[sel]]

    def factorise(self, values: np.ndarray) -> "_Factors":
        """The factorisation of the KKT matrix with non-zeros ``values``, with its number of negative eigenvalues and
        the rank deficiency of the border's final complement (dependent rows: then :meth:`apply` gives a
        least-squares solution); raises :class:`~ocp_elastica.inertia.SingularPivot` when a private block or a
        pivot of the complement is singular."""
        N, g, nb, m = self.N, self.g, self.nb, self.m
        n_out = g - m
        D = np.zeros(N * g * g)
        D[self.d_at] = values[self.d_nz]
        D = D.reshape(N, g, g)
        E = np.zeros(N * g * g)
        E[self.e_at] = values[self.e_nz]
        F = np.zeros(N * g * nb)
        F[self.f_at] = values[self.f_nz]
        F = F.reshape(N, g, nb)
        G = np.zeros(nb * nb)
        G[self.g_at] = values[self.g_nz]
        C, Fp = D[:, :m, m:], F[:, :m]
        negative, private = self._private(D[:, :m, :m])
        coupled = self._private_solve(private, np.concatenate([C, Fp], axis=2))  # K_k⁻¹ [C_k | F_k]
        Ct, Ft = np.swapaxes(C, 1, 2), np.swapaxes(Fp, 1, 2)
        kc, kf = coupled[:, :, :n_out], coupled[:, :, n_out:]
        reduced = inertia.factorise(D[:, m:, m:] - Ct @ kc, E.reshape(N, g, g)[:-1, m:, m:], F[:, m:] - Ct @ kf,
                                    G.reshape(nb, nb) - np.sum(Ft @ kf, axis=0))
        return _Factors(negative + int(reduced.negative), int(reduced.null), private, reduced, Ct, Ft, kc, kf)

    def apply(self, f: "_Factors", right: np.ndarray) -> np.ndarray:
        """K⁻¹ ``right`` (in the order of z) with the factorisation ``f`` (by its explicit inverses once
        :meth:`densify` formed them)."""
        m = self.m
        if f.dense:
            return self._apply_dense(f, right)
        r = right[self.members]
        u = self._private_solve(f.private, r[:, :m, None])
        x, xb = inertia.solve(f.reduced, r[:, m:, None] - f.Ct @ u, right[self.border][:, None] - np.sum(f.Ft @ u, axis=0))
        out = np.empty_like(right)
        out[self.members] = np.concatenate([(u - f.kc @ x - f.kf @ xb)[:, :, 0], x[:, :, 0]], axis=1)
        out[self.border] = xb[:, 0]
        return out

    def densify(self, f: "_Factors") -> None:
        """Form, once, the explicit inverses of ``f``'s private blocks K_k and of the Schur complement S of them
        (block tridiagonal with the border, ≤ :data:`DENSE_LIMIT` unknowns; its columns by the block solve of the
        identity): :meth:`apply` is then K⁻¹r = (u − K_k⁻¹C_k x − K_k⁻¹F_k x_b, x, x_b) with u = K_k⁻¹r_k and
        (x, x_b) = S⁻¹(r_outer − C_kᵀu, r_b − Σ F_kᵀu) by dense products, a few NumPy calls instead of the
        elimination's levels (the same solve to rounding: an error ≈ cond · eps either way)."""
        n_out = self.g - self.m
        n = self.N * n_out + self.nb
        if f.dense or n > DENSE_LIMIT:
            return
        with inertia.one_blas_thread():
            private = self._private_solve(f.private, np.broadcast_to(np.eye(self.m), (self.N, self.m, self.m)).copy())
            unit = np.eye(n)
            x, xb = inertia.solve(f.reduced, unit[:self.N * n_out].reshape(self.N, n_out, n), unit[self.N * n_out:])
        f.dense[:] = [private, np.vstack([x.reshape(self.N * n_out, n), xb])]

    def _apply_dense(self, f: "_Factors", right: np.ndarray) -> np.ndarray:
        """:meth:`apply` with the explicit inverses of :meth:`densify`."""
        m, N = self.m, self.N
        private, schur = f.dense
        r = right[self.members]
        u = private @ r[:, :m, None]
        y = schur @ np.concatenate([(r[:, m:, None] - f.Ct @ u).ravel(),
                                    right[self.border] - np.sum(f.Ft @ u, axis=0)[:, 0]])
        x, xb = y[:N * (self.g - m)].reshape(N, self.g - m, 1), y[N * (self.g - m):]
        out = np.empty_like(right)
        out[self.members] = np.concatenate([(u - f.kc @ x - f.kf @ xb[:, None])[:, :, 0], x[:, :, 0]], axis=1)
        out[self.border] = xb
        return out

    def _private(self, K: np.ndarray) -> tuple[int, tuple]:
        """The negative eigenvalues of the private blocks K_k = [[H_k, A_kᵀ], [A_k, 0]] (A_k: the interval's defect
        and path rows on its private columns, full row rank) — the rows' count plus those of the reduced Hessian
        Z_kᵀ H_k Z_k on the null space of A_k (Gould 1985) — and what :meth:`_private_solve` needs. Null-space
        method: A_k = [A_x, A_u] with A_x the defect rows on the states at the collocation points (square when
        there are no path rows), Z_k = [−A_x⁻¹ A_u; I]; with path rows Z_k comes from a QR factorisation of A_kᵀ
        and K_k is inverted as a whole. Raises SingularPivot when A_k is rank deficient or a reduced Hessian
        singular."""
        n_i = self.n_i
        H, A = K[:, :n_i, :n_i], K[:, n_i:, :n_i]
        n_r = A.shape[1]
        if self.square:
            try:
                Ti = np.linalg.inv(A[:, :, :n_r])
            except np.linalg.LinAlgError:
                raise inertia.SingularPivot("an interval's defect rows are rank deficient") from None
            Z = np.concatenate([-Ti @ A[:, :, n_r:], np.broadcast_to(np.eye(n_i - n_r), (len(A), n_i - n_r, n_i - n_r))],
                               axis=1)
        else:
            Q, R = np.linalg.qr(np.swapaxes(A, 1, 2), mode="complete")
            diag = np.abs(np.diagonal(R[:, :n_r], axis1=1, axis2=2))
            if np.min(diag) <= inertia.PIVOT_TOL * np.max(diag):
                raise inertia.SingularPivot("an interval's defect and path rows are rank deficient")
            Z = Q[:, :, n_r:]
        Zt = np.swapaxes(Z, 1, 2)
        reduced = Zt @ H @ Z
        eig = np.linalg.eigvalsh(reduced)
        if np.any(np.abs(eig) <= inertia.PIVOT_TOL * np.max(np.abs(eig), axis=1, keepdims=True)):
            raise inertia.SingularPivot("an interval's reduced Hessian is singular")
        negative = len(A) * n_r + int(np.sum(eig < 0))
        if not self.square:
            return negative, (np.linalg.inv(K),)
        return negative, (H, Ti, Z, Zt, np.linalg.inv(reduced))

    def _private_solve(self, factors: tuple, right: np.ndarray) -> np.ndarray:
        """K_k⁻¹ ``right`` [N, m, p] with the private factors of :meth:`_private`."""
        if len(factors) == 1:
            return factors[0] @ right
        H, Ti, Z, Zt, reduced_inverse = factors
        n_i, n_r = self.n_i, Ti.shape[1]
        a, b = right[:, :n_i], right[:, n_i:]
        x = np.zeros_like(a)
        x[:, :n_r] = Ti @ b  # A x = b
        x += Z @ (reduced_inverse @ (Zt @ (a - H @ x)))  # and the reduced Hessian's rows
        y = np.swapaxes(Ti, 1, 2) @ (a - H @ x)[:, :n_r]  # A_xᵀ y = (a − H x) on the states
        return np.concatenate([x, y], axis=1)


@dataclass(frozen=True)
class _Factors:
    """:meth:`_Blocks.factorise`: the number of negative eigenvalues of K and the rank deficiency of the border's
    final complement (``null``), the private blocks' factors, the complement's factorisation, the couplings
    C_kᵀ, F_kᵀ of the private parts to their outer parts and the border, K_k⁻¹ C_k, K_k⁻¹ F_k, and the explicit
    inverses of :meth:`_Blocks.densify` once formed."""

    negative: int
    null: int
    private: tuple
    reduced: inertia.Factorisation
    Ct: np.ndarray
    Ft: np.ndarray
    kc: np.ndarray
    kf: np.ndarray
    dense: list = field(default_factory=list, compare=False, repr=False)  # [K_k⁻¹, S⁻¹] once densified
