"""Newton's method on the square stationary system g(w, p) = 0, with each interval's interior unknowns condensed.

In stationary mode the NLP has no objective and as many equality rows as unknowns (the last ``n_branch`` rows
of g are inequalities that only pick a branch: they are checked after convergence). Its solution is the root of
the collocation equations, which Newton's method finds in a few steps from a good guess. Each step solves
J δw = −g with the transcription's exact Jacobian (its entries, the same CasADi expressions Ipopt uses). The rows
and columns of J split into

* the interior of each interval k: its collocation defects (and path rows) E_k, and the unknowns only they and
  the interval's own rows touch, the states at its collocation points (and its controls) I_k; the block
  A_k = J[E_k, I_k] is square and dense;
* the rest: continuity, boundary and link rows R; mesh-point states, end state and the globals' copies B.

Eliminating δI_k = −A_k⁻¹ (g_E,k + J[E_k, B] δb) — one batch of small dense solves — leaves the Schur complement
S = J[R, B] − Σ_k J[R, I_k] A_k⁻¹ J[E_k, B] on the mesh-point unknowns, a sparse block-bidiagonal matrix of
about (nx + ng)·N rows, factored by CasADi's sparse QR. A backtracking line search on ½|g|² damps the steps.

A warm re-solve (a small change of the parameters) may ask for chord steps (``frozen``): it solves with the
Jacobian factorisation kept by the previous such solve, frozen (one evaluation of g, small products and the
Schur solve: a quarter of a full step), as long as each step cuts max |g| by :data:`CHORD_CONTRACTION`; a step
that does not is discarded, and one full step, which also keeps A_k⁻¹, the coupling A_k⁻¹ J[E_k, B] and the
Schur complement (about twice a plain step), refreshes the factorisation for the next chord steps.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

from . import progress
from .equations import Buffered
from .transcription import Layout, Triplets

MAX_ITERATIONS = 12
"""Newton steps before giving up (the caller then falls back to Ipopt): from a guess in the basin the iteration
converges quadratically in a handful of steps, or not at all."""
MIN_STEP = 2.0 ** -8
"""Smallest step length the line search tries before it gives up."""
ARMIJO = 1e-4
"""Sufficient decrease of ½|g|² asked of a step of length α: a factor 1 − ARMIJO·α."""
ROUNDING_RESIDUAL, ROUNDING_STEP = 100.0, 1e-12
"""A tol below what double precision reaches: max |g| ≤ ROUNDING_RESIDUAL·tol and a Newton step below
ROUNDING_STEP·max(1, |w|∞) (a root to rounding, the residual no longer falling) also count as converged."""
CHORD_CONTRACTION = 0.25
"""A chord step (frozen Jacobian) is kept when it cuts max |g| at least by this factor; else full steps resume."""
MAX_CHORD_STEPS = 2 * MAX_ITERATIONS
"""Chord steps of one solve at most (they converge linearly, at least by :data:`CHORD_CONTRACTION` a step)."""
CONVERGED = "Newton_Converged"
"""The solve's ``solver.ipopt_status`` when Newton converged (and Ipopt was not run)."""


@dataclass(frozen=True)
class NewtonResult:
    """The outcome of :meth:`Newton.solve`: the last iterate ``w``, whether max |g| over the equality rows reached
    the tolerance with every branch row ≥ −tolerance (``converged``), the number of Newton steps taken, the
    final max |g| (``residual``, scaled NLP units) and, when not converged, why (``reason``)."""

    w: np.ndarray
    converged: bool
    iterations: int
    residual: float
    reason: str
    chord_steps: int = 0
    """How many of the ``iterations`` were chord steps (the Jacobian of an earlier step, frozen)."""
    lam: np.ndarray | None = None
    """The constraint multipliers (Newton on a KKT system, :mod:`ocp_elastica.kkt`); None: zero."""
    method: str = "newton"
    """The JSON ``solver.method`` when converged."""

    def result(self, n_g: int) -> dict:
        """The solve's result in the shape of Ipopt's: the root and the ``n_g`` constraint multipliers (zero for
        the stationary NLP, which has no objective)."""
        return {"x": self.w, "lam_g": np.zeros(n_g) if self.lam is None else self.lam}

    def stats(self) -> dict:
        """The solve's statistics in the shape of Ipopt's ``stats()``."""
        return {"success": self.converged, "return_status": CONVERGED if self.converged else self.reason,
                "iter_count": self.iterations}


ENABLED = True
"""Whether stationary solves try Newton first (the benchmark switches it off to time the Ipopt-only path)."""


def for_stationary(nlp: dict, derivatives: dict, layout: Layout, model, minimize: bool) -> "Newton | None":
    """The Newton solver of a stationary NLP (``minimize`` false: no objective) whose structure admits the
    condensation, else None (Ipopt only; also when :data:`ENABLED` is off)."""
    if minimize or not ENABLED:
        return None
    solver = Newton(nlp, derivatives.triplets, layout, model.n_branch)
    return solver if solver.square else None


def run(solver: "Newton | None", w0: np.ndarray, p: np.ndarray, tol: float, frozen: bool = False,
        fallback: np.ndarray | None = None) -> NewtonResult | None:
    """:meth:`Newton.solve` when there is a Newton solver, else None."""
    return None if solver is None else solver.solve(w0, p, tol, frozen=frozen, fallback=fallback)


def report(result: NewtonResult | None) -> dict:
    """The JSON ``solver`` entries of a solve: ``method`` ("newton" when Newton converged — "kkt-newton" for Newton
    on a minimize NLP's KKT system, :mod:`ocp_elastica.kkt` — else "ipopt"),
    ``newton_iterations`` (0 without a Newton run; chord steps included), ``newton_chord_steps`` (how many of
    them reused a kept factorisation) and, after a fallback to Ipopt, ``newton_failure`` (why)."""
    if result is None:
        return {"method": "ipopt", "newton_iterations": 0, "newton_chord_steps": 0}
    out = {"method": result.method if result.converged else "ipopt", "newton_iterations": result.iterations,
           "newton_chord_steps": result.chord_steps}
    if not result.converged:
        out["newton_failure"] = result.reason
    return out


def _classify(interior: np.ndarray, n: int, shared: np.ndarray) -> tuple[np.ndarray, ...]:
    """For indices 0 … n−1 (rows of g or columns of w) given each interval's ``interior`` ones [N × n_i]: the
    interval of each (−1: outer), its place in the interval, its place among the outer ones (−1: interior), and
    the interval and place of each interval's ``shared`` ones [N × nb] (−1: none)."""
    N = interior.shape[0]
    k, j = np.full(n, -1), np.zeros(n, dtype=int)
    k[interior] = np.arange(N)[:, None]
    j[interior] = np.arange(interior.shape[1])[None, :]
    outer = np.full(n, -1)
    outer[k < 0] = np.arange(np.count_nonzero(k < 0))
    shared_k, shared_j = np.full(n, -1), np.zeros(n, dtype=int)
    shared_k[shared] = np.arange(shared.shape[0])[:, None]
    shared_j[shared] = np.arange(shared.shape[1])[None, :]
    return k, j, outer, shared_k, shared_j


class Lazy:
    """A value made on first :meth:`get` (at once with ``eager``), then kept."""

    def __init__(self, make: Callable[[], tuple], eager: bool = False):
        self._make, self._value = make, None
        if eager:
            self.get()

    @property
    def ready(self) -> bool:
        return self._value is not None

    def get(self) -> tuple:
        if self._value is None:
            self._value = self._make()
        return self._value

    def set(self, value: tuple) -> None:
        self._value = value


class Newton:
    """Damped Newton with condensed linear algebra for the stationary NLP ``nlp`` of layout ``layout``.

    ``jacobian``: the transcription's :class:`~ocp_elastica.transcription.Triplets` of the Jacobian of g;
    ``n_branch``: the number of inequality rows at the end of g. :attr:`square` says whether the structure admits
    the condensation (each interval's interior block square, as many remaining rows as remaining unknowns); if
    not, :meth:`solve` must not be called."""

    def __init__(self, nlp: dict, jacobian: Triplets, layout: Layout, n_branch: int):
        self.g = ca.Function("newton_g", [nlp["x"], nlp["p"]], [nlp["g"]])
        self._g = Buffered(self.g)
        self._g_and_jac = Buffered(jacobian.function)
        self._recent: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # the last two (w, p, g) of :meth:`residual`
        n_g, n_w = nlp["g"].numel(), nlp["x"].numel()
        self.n_eq = n_g - n_branch
        interior_cols, interior_rows = layout.interior_columns(), layout.interior_rows()
        N, n_i = interior_cols.shape
        self._kept: _Frozen | None = None  # the factorisation of the last full step of a frozen solve
        self.square = interior_rows.shape[1] == n_i and n_g - n_branch - interior_rows.size == n_w - interior_cols.size
        if not self.square:
            return
        self.N, self.n_i, self.n_w = N, n_i, n_w
        self.I, self.E = interior_cols, interior_rows
        shared = layout.interval_columns()
        nb = shared.shape[1]
        self.nb = nb
        col_k, col_j, col_o, shared_k, shared_j = _classify(interior_cols, n_w, shared)
        self.outer_cols = np.flatnonzero(col_k < 0)
        self.shared_o = col_o[shared]  # [N × nb] outer index of each interval's shared columns
        row_k, row_i, row_o, _, _ = _classify(interior_rows, n_g, np.zeros((1, 0), dtype=int))
        row_o[self.n_eq:] = -1  # the branch rows: checked after convergence, not solved for
        self.outer_rows = np.flatnonzero(row_o >= 0)
        row_o[self.outer_rows] = np.arange(len(self.outer_rows))
        m = len(self.outer_rows)
        self.m = m
        r, c = jacobian.rows, jacobian.cols
        nz = np.arange(len(r))
        rk, ck = row_k[r], col_k[c]
        inner = (rk >= 0) & (ck >= 0)
        if np.any(inner & (rk != ck)) or np.any((rk >= 0) & (ck < 0) & (shared_k[c] != rk)):
            self.square = False  # an interior row reaches into another interval: not condensable
            return
        self.a_nz = nz[inner]
        self.a_at = (rk[inner] * n_i + row_i[r[inner]]) * n_i + col_j[c[inner]]
        sel = (rk >= 0) & (ck < 0)
        self.b_nz = nz[sel]
        self.b_at = (rk[sel] * n_i + row_i[r[sel]]) * (nb + 1) + shared_j[c[sel]]
        outer_row = (rk < 0) & (row_o[r] >= 0)
        sel = outer_row & (ck < 0)
        self.s_nz = nz[sel]
        direct_keys = col_o[c[sel]] * m + row_o[r[sel]]
        sel = outer_row & (ck >= 0)
        self.c_nz, self.c_row, self.c_k, self.c_j = nz[sel], row_o[r[sel]], ck[sel], col_j[c[sel]]
        fill_keys = self.shared_o[self.c_k] * m + self.c_row[:, None]  # [n_C × nb]
        keys, slots = np.unique(np.concatenate([direct_keys, fill_keys.ravel()]), return_inverse=True)
        self.s_slot = slots[:len(direct_keys)]
        self.c_slot = slots[len(direct_keys):]
        self.schur_sparsity = ca.Sparsity.triplet(m, m, (keys % m).tolist(), (keys // m).tolist())
        entries, right = ca.MX.sym("S", self.schur_sparsity.nnz()), ca.MX.sym("b", m)
        self._schur_solve = Buffered(ca.Function("schur_solve", [entries, right], [
            ca.solve(ca.MX(self.schur_sparsity, entries), right, "qr")]))

    # ------------------------------------------------------------------ one step
    def step(self, g: np.ndarray, values: np.ndarray) -> np.ndarray:
        """The Newton step δw solving J δw = −g on the equality rows, for the values of J's entries ``values``
        (in the :class:`~ocp_elastica.transcription.Triplets`' order) and the residual ``g`` (the branch rows ignored)."""
        return self._full_step(g, values, keep=False)[0]

    def _full_step(self, g: np.ndarray, values: np.ndarray, keep: bool) -> tuple[np.ndarray, "_Frozen | None"]:
        """:meth:`step` and, with ``keep``, its factorisation for chord steps (A_k⁻¹ solved for as well)."""
        N, n_i, nb = self.N, self.n_i, self.nb
        A = np.bincount(self.a_at, values[self.a_nz], minlength=N * n_i * n_i)
        rhs = np.bincount(self.b_at, values[self.b_nz], minlength=N * n_i * (nb + 1)).reshape(N, n_i, nb + 1)
        rhs[:, :, nb] = g[self.E]
        if keep:
            rhs = np.concatenate([rhs, np.broadcast_to(np.eye(n_i), (N, n_i, n_i))], axis=2)
        Y = np.linalg.solve(A.reshape(N, n_i, n_i), rhs)  # A_k⁻¹ [J(E_k, shared_k) | g(E_k) (| I)]
        coupling = values[self.c_nz]
        n_slots = self.schur_sparsity.nnz()
        schur = (np.bincount(self.s_slot, values[self.s_nz], minlength=n_slots)
                 - np.bincount(self.c_slot, (coupling[:, None] * Y[self.c_k, self.c_j, :nb]).ravel(),
                               minlength=n_slots))
        frozen = _Frozen(Y[:, :, nb + 1:], Y[:, :, :nb], coupling, schur) if keep else None
        return self._back_substitute(g, Y[:, :, nb], Y[:, :, :nb], coupling, schur), frozen

    def _chord_step(self, g: np.ndarray, frozen: "_Frozen") -> np.ndarray:
        """The step δw solving J₀ δw = −g with the Jacobian J₀ of an earlier full step (``frozen``)."""
        return self._back_substitute(g, np.matmul(frozen.inverse, g[self.E][:, :, None])[:, :, 0], frozen.coupled,
                                     frozen.coupling, frozen.schur)

    def _back_substitute(self, g: np.ndarray, y: np.ndarray, coupled: np.ndarray, coupling: np.ndarray,
                         schur: np.ndarray) -> np.ndarray:
        """δw from y = A_k⁻¹ g(E_k), ``coupled`` = A_k⁻¹ J(E_k, shared_k), the coupling entries J(R, I_k) and the
        Schur complement's entries: the mesh-point unknowns from S δb = −g_R + J(R, I) y, then the interiors."""
        b = -g[self.outer_rows] + np.bincount(self.c_row, coupling * y[self.c_k, self.c_j], minlength=self.m)
        db = self._schur_solve(schur, b)[0]
        dw = np.zeros(self.n_w)
        dw[self.outer_cols] = db
        dw[self.I] = -y - np.matmul(coupled, db[self.shared_o][:, :, None])[:, :, 0]
        return dw

    # ------------------------------------------------------------------ the iteration
    @property
    def has_kept(self) -> bool:
        """Whether a frozen solve kept a factorisation (the next frozen solve starts with chord steps)."""
        return self._kept is not None

    def solve(self, w0: np.ndarray, p: np.ndarray, tol: float, max_iter: int | None = None,
              frozen: bool = False, fallback: np.ndarray | None = None) -> NewtonResult:
        """Damped Newton from ``w0`` for parameters ``p`` until max |g| ≤ ``tol`` on the equality rows (then the
        branch rows must be ≥ −tol), at most ``max_iter`` full steps (default :data:`MAX_ITERATIONS`); stops early,
        not converged, when a step is not finite, the line search fails or the active progress monitor's deadline
        has passed. ``frozen``: after the first full step, chord steps with its Jacobian while they contract (a warm
        re-solve, where the Jacobian hardly changes), from the start with the factorisation kept by the last frozen solve
        if there is one (a Jacobian of a nearby point: it converges more slowly, to the same root). ``fallback``: the
        start taken instead when the residual at ``w0`` is not finite or the first chord step from it fails (a
        re-solve from a prediction falls back on the last solution, whose g is evaluated only then); ignored without
        a kept factorisation."""
        max_iter = MAX_ITERATIONS if max_iter is None else max_iter
        w = np.array(w0, dtype=float)
        mon = progress.current()
        kept = self._kept if frozen else None
        refreshed = False
        if kept is None:
            g, values, fallback = *self._evaluate(w, p), None
        else:  # the Jacobian only if a chord step fails
            g, values = self._g_at(w, p), None
        merit = 0.5 * float(g[:self.n_eq] @ g[:self.n_eq])
        full = chords = 0
        while True:
            residual = float(np.max(np.abs(g[:self.n_eq]))) if self.n_eq else 0.0
            if fallback is not None and not np.isfinite(residual):
                w, fallback = np.array(fallback, dtype=float), None
                g = self._g_at(w, p)
                merit = 0.5 * float(g[:self.n_eq] @ g[:self.n_eq])
                continue
            if not np.isfinite(residual):
                return NewtonResult(w, False, full + chords, residual, "non-finite residual", chords)
            if residual <= tol:
                return self._finish(w, g, full + chords, residual, tol, chords)
            if mon is not None and mon.expired():
                return NewtonResult(w, False, full + chords, residual, "time limit", chords)
            if kept is not None and chords < MAX_CHORD_STEPS:
                trial = w + self._chord_step(g, kept)
                g_trial = self._g(trial, p)[0]
                if np.all(np.isfinite(trial)) and np.max(np.abs(g_trial[:self.n_eq])) <= CHORD_CONTRACTION * residual:
                    w, g, values, chords, fallback = trial, g_trial, None, chords + 1, None
                    merit = 0.5 * float(g[:self.n_eq] @ g[:self.n_eq])
                    continue
                if fallback is not None:  # the first chord step from w0 failed: from the fallback
                    w, fallback = np.array(fallback, dtype=float), None
                    g = self._g_at(w, p)
                    merit = 0.5 * float(g[:self.n_eq] @ g[:self.n_eq])
                    continue
            kept = None
            if full == max_iter:
                break
            if values is None:  # after chord steps: the Jacobian at the current point
                g, values = self._evaluate(w, p)
            try:
                dw, kept = self._full_step(g, values, keep=frozen and not refreshed)
            except (RuntimeError, np.linalg.LinAlgError) as exc:  # a singular interval block or Schur complement
                return NewtonResult(w, False, full + chords, residual, f"linear solve failed ({exc})", chords)
            if not np.all(np.isfinite(dw)):
                return NewtonResult(w, False, full + chords, residual, "non-finite step", chords)
            if residual <= ROUNDING_RESIDUAL * tol and np.max(np.abs(dw)) <= ROUNDING_STEP * max(1.0, np.max(np.abs(w))):
                return self._finish(w, g, full + chords, residual, tol, chords)  # a root to rounding: tol is below double precision
            alpha = 1.0
            while True:
                trial = w + alpha * dw
                g_trial = self._g(trial, p)[0]
                merit_trial = 0.5 * float(g_trial[:self.n_eq] @ g_trial[:self.n_eq])
                if np.isfinite(merit_trial) and merit_trial <= (1 - ARMIJO * alpha) * merit:
                    break
                alpha *= 0.5
                if alpha < MIN_STEP:
                    return NewtonResult(w, False, full + chords, residual, "line search failed", chords)
            if kept is not None:
                self._kept, refreshed = kept, True
            if alpha < 1.0:
                kept = None  # a damped step: far from the root, where a frozen Jacobian does not pay
            w, merit, full = trial, merit_trial, full + 1
            if kept is None:
                g, values = self._evaluate(w, p)
            else:
                g, values = g_trial, None
        return NewtonResult(w, False, full + chords, residual, f"not converged in {max_iter} Newton steps", chords)

    def solve_linear(self, w: np.ndarray, p: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """z with J z = ``rhs`` on the equality rows, J the Jacobian of g at (w, p) (``rhs`` over every row of g,
        the branch rows ignored): one condensed step's linear algebra, e.g. a branch's tangent."""
        return self.step(-np.asarray(rhs, dtype=float), self._evaluate(w, p)[1])

    def residual(self, w: np.ndarray, p: np.ndarray) -> float:
        """max |g(w, p)| over the equality rows (g kept for the start of a :meth:`solve` at one of the last two
        points asked for: the re-solve's predictor compares two starts, then the solve begins at one of them)."""
        g = self._g(w, p)[0]
        self._recent = [*self._recent[-1:], (np.array(w, dtype=float), np.array(p, dtype=float), g)]
        return float(np.max(np.abs(g[:self.n_eq]), initial=0.0))

    def _g_at(self, w: np.ndarray, p: np.ndarray) -> np.ndarray:
        """g(w, p), from the points :meth:`residual` evaluated when it is one of them."""
        for w_, p_, g in self._recent:
            if np.array_equal(w_, w) and np.array_equal(p_, p):
                return g
        return self._g(w, p)[0]

    def _finish(self, w: np.ndarray, g: np.ndarray, iterations: int, residual: float, tol: float,
                chords: int = 0) -> NewtonResult:
        """The result at a root of the equality rows: converged unless a branch row is below −tol."""
        branch = g[self.n_eq:]
        if branch.size and np.min(branch) < -tol:
            return NewtonResult(w, False, iterations, residual, "converged to the wrong branch of the end conditions",
                                chords)
        return NewtonResult(w, True, iterations, residual, "", chords)

    def _evaluate(self, w: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """g and the non-zeros of its Jacobian at ``w``."""
        g, values = self._g_and_jac(w, p)
        return g, values

    def fresh(self) -> "Newton":
        """A Newton solver sharing this one's set-up (its Functions, buffers and index maps: a structure built
        before); the factorisation it keeps for chord steps is its own (set by its own solves)."""
        return copy.copy(self)


@dataclass(frozen=True)
class _Frozen:
    """The factorisation of one full Newton step kept for chord steps: A_k⁻¹ [N × n_i × n_i], A_k⁻¹ J(E_k, shared_k)
    (``coupled``), the coupling entries J(R, I_k) and the Schur complement's entries."""

    inverse: np.ndarray
    coupled: np.ndarray
    coupling: np.ndarray
    schur: np.ndarray
