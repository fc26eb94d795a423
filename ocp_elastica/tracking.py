"""The stability index and smallest eigenvalues along a branch, warm-started from the previous point's eigenvectors.

Between a branch's mesh-checked points (:mod:`ocp_elastica.continuation`) the second variation changes little
from one point to the next, and so do its smallest eigenpairs. :func:`analyse` computes what
:func:`ocp_elastica.stability.analyse` (without the verifying count and the zero-mode search) does, in the same
coordinates and by the same shift-and-invert block Krylov iteration with Rayleigh–Ritz, but starts the iteration
from the previous point's Ritz vectors (plus three random columns) instead of a random block, so it converges in a
few block steps instead of about seven; it returns the new Ritz vectors for the next point.

The index is never tracked: it is the inertia count of the KKT matrix of H + εM (ε = ZERO_TOL), the very
factorisation the shift-and-invert iteration needs, so every point's index is exact (Sylvester; Maddocks)
whatever the tracking does. The tracking is checked against it: Ritz values bound the eigenvalues from above
(Cauchy interlacing: the k-th Ritz value ≥ the k-th eigenvalue), so a Krylov space that holds every negative
eigendirection has exactly ``index`` Ritz values below −ε; fewer means an eigenvalue crossed zero outside the
tracked directions (or the tracking did not converge), and the point is then analysed from scratch
(:func:`ocp_elastica.stability.analyse`), as it is when the previous vectors do not fit the new point's mesh.
Coordinates: the vectors are carried in each interval's local columns (its node states and controls), which
do not depend on the per-interval null-space bases the Krylov coordinates are built from.
"""

from __future__ import annotations

import numpy as np

from . import inertia, stability

TRACKED_STEPS = 8  # block steps of a warm-started iteration before the point is analysed from scratch
COLD_STEPS = 16  # block steps from a random block (the first point after a mesh check), as stability's iteration
TOL = 1e-9  # the wanted Ritz values change by less than this (relative) from one block step to the next
FLOOR = 1e-12  # a new direction is kept when more than 1e-6 of it is new (as in stability's iteration)
EXTRA = 3  # random columns added to the previous point's vectors in the start block


def _pairs(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and B-orthonormal eigenvectors of the pencil (A, B), B positive definite
    (Cholesky) or, when it is only semi-definite to rounding, on the range of B."""
    A, B = 0.5 * (A + A.T), 0.5 * (B + B.T)
    try:
        W = np.linalg.inv(np.linalg.cholesky(B)).T
    except np.linalg.LinAlgError:
        s, U = np.linalg.eigh(B)
        keep = s > 1e-12 * max(s[-1], 1e-300)
        W = U[:, keep] / np.sqrt(s[keep])
    vals, Y = np.linalg.eigh(W.T @ A @ W)
    return vals, W @ Y


def _local(space, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The columns ``v`` in interval-local form: each interval's local columns [N, n_loc, p] (x_0^k, then
    y_k = P_k x_0^k + N_k ν_k), and x(1) [nx, p]."""
    V, xe = space.split(v)
    nx = space.nx
    x0, nu = V[:, :nx], V[:, nx:]
    return np.concatenate([x0, space.iv.particular @ x0 + space.iv.null @ nu], axis=1), xe


def _coordinates(space, local: tuple[np.ndarray, np.ndarray]) -> np.ndarray | None:
    """The Krylov coordinates v = (x_0^k, ν_k = N_kᵀ y_k, x(1)) of interval-local columns (the inverse of
    :func:`_local` on the linearised defect rows' solutions), None when they belong to another mesh."""
    loc, xe = local
    nx = space.nx
    if loc.shape[0] != space.N or loc.shape[1] != space.iv.null.shape[1] + nx:
        return None
    nu = np.swapaxes(space.iv.null, 1, 2) @ loc[:, nx:]
    return np.concatenate([np.concatenate([loc[:, :nx], nu], axis=1).reshape(space.N * space.n, -1), xe])


def _krylov(space, f: inertia.Factorisation, start: np.ndarray, want: int,
            steps: int = TRACKED_STEPS) -> tuple[np.ndarray, np.ndarray, bool]:
    """The smallest eigenpairs of the pencil (H, M) on the constraints' null space by Rayleigh–Ritz on the block
    Krylov space of (H − σM)⁻¹M (``f`` its factorised KKT matrix) from the block ``start``: (values, Ritz vectors
    [size, k], converged), converged within ``steps`` block steps when the ``want`` smallest change by less than
    :data:`TOL` relative, or when the last change squared over the one before is (the next change, at the
    observed rate of convergence) — one step fewer where the eigenvectors move more between points, and before
    the solves' rounding is most of what a new block adds (it then spoils the Ritz values: the point would be
    analysed from scratch). From a warm start the values converge in two or three block steps."""
    V = space.solve(f, space.mv(start))
    Q = np.zeros((space.size, 0))
    A, B = np.zeros((0, 0)), np.zeros((0, 0))
    previous, change = None, np.inf

    def pairs(k: int) -> tuple[np.ndarray, np.ndarray]:
        vals, Y = _pairs(A[:k, :k], B[:k, :k])
        return vals, Q[:, :k] @ Y

    for _ in range(steps):
        V = V / np.maximum(np.linalg.norm(V, axis=0), 1e-300)
        for _ in range(2):
            V = V - Q @ (Q.T @ V)
        V = stability._orthonormal(V, FLOOR)
        V = stability._orthonormal(V - Q @ (Q.T @ V), 0.5)
        if V.shape[1] == 0:  # the space is invariant: its Ritz pairs are exact
            return (*pairs(len(A)), previous is not None)
        MV = space.mv(V)
        A, B = (np.block([[P, Q.T @ PV], [PV.T @ Q, V.T @ PV]]) for P, PV in ((A, space.hv(V)), (B, MV)))
        Q = np.hstack([Q, V])
        vals = stability._ritz(A, B)  # the values only; the vectors once, at the end
        if previous is not None and len(previous) >= want and len(vals) > want:
            new = float(np.max(np.abs(vals[:want] - previous[:want]) / np.maximum(np.abs(vals[:want]), 1.0)))
            if new <= TOL or (new < change < np.inf and new * new / change <= TOL):  # or the next one would be
                return (*pairs(len(A)), True)
            change = new
        previous = vals
        V = space.solve(f, MV)
    return vals, Q, False


def analyse(kkt: stability.KKT, previous: tuple[np.ndarray, np.ndarray] | None, want: int = stability.REPORTED,
            lowest: float | None = None) -> tuple[dict, tuple[np.ndarray, np.ndarray] | None]:
    """:func:`ocp_elastica.stability.analyse` (``verify`` and ``symmetries`` off) at ``kkt``, warm-started from
    ``previous`` (the vectors this returned at the branch's previous point, or None: a random start block):
    (the analysis, its ``method`` "inertia (tracked)" or the cold analysis's, the Ritz vectors for the next point
    or None). ``lowest``: the previous point's smallest eigenvalue (energy units), below which the iteration is
    shifted when the index is positive. The index is always the inertia count; the point is analysed from scratch
    when the tracked Ritz values do not hold every negative eigenvalue the count finds, when the iteration does not
    converge, or when no shift below the smallest eigenvalue is found (see the module docstring)."""
    unit = kkt.stiffness / kkt.length
    with inertia.one_blas_thread():
        try:
            got = _tracked(kkt, previous, want, None if lowest is None else lowest / unit)
        except inertia.SingularPivot:
            got = None
    if got is None:
        return stability.analyse(kkt, want=want, verify=False, symmetries=False), None
    out, vectors = got
    return ({**out, "eigenvalues": (np.asarray(out["eigenvalues"]) * unit).tolist(),
             "stationarity": kkt.stationarity, "intervals": int(kkt.layout.N)}, vectors)


def _tracked(kkt: stability.KKT, previous: tuple[np.ndarray, np.ndarray] | None, want: int,
             lowest: float | None) -> tuple[dict, tuple[np.ndarray, np.ndarray]] | None:
    """:func:`analyse` in scaled units, None where the point must be analysed from scratch."""
    space = stability._Banded(kkt)
    rows = np.zeros((space.size, 0))
    f = space.shifted(-stability.ZERO_TOL, rows)
    index = int(space.below(f, rows))
    dimension = space.size - space.n_rows + int(f.null)
    want = min(want, dimension)
    if index:  # shift-and-invert near −ε would find the eigenvalues near 0 first: shift below the smallest
        if lowest is None:
            return None
        sigma = min(lowest, -stability.ZERO_TOL) - 0.05 * max(abs(lowest), 1.0)
        f = space.shifted(sigma, rows)
        if space.below(f, rows) != 0:
            return None
    warm = None if previous is None else _coordinates(space, previous)
    rng = np.random.default_rng(0)
    extra = rng.standard_normal((space.size, EXTRA if warm is not None else want + 1))
    start = extra if warm is None else np.hstack([warm, extra])
    vals, vectors, converged = _krylov(space, f, start, want, TRACKED_STEPS if warm is not None else COLD_STEPS)
    if not converged or len(vals) < want or int(np.sum(vals < -stability.ZERO_TOL)) != index:
        return None
    return ({"index": index, "eigenvalues": vals[:want], "zero_modes": [], "degenerate": None,
             "dimension": dimension, "method": "inertia (tracked)"}, _local(space, vectors[:, :want]))


class Tracker:
    """The tracked state along a branch: the last point's Ritz vectors and smallest eigenvalue."""

    def __init__(self) -> None:
        self.vectors: tuple[np.ndarray, np.ndarray] | None = None
        self.lowest: float | None = None

    def analyse(self, kkt: stability.KKT) -> dict:
        """:func:`analyse` at ``kkt`` from the last point's vectors; keeps this point's for the next."""
        out, self.vectors = analyse(kkt, self.vectors, lowest=self.lowest)
        self.lowest = out["eigenvalues"][0] if out["eigenvalues"] else None
        return out
