"""The smallest eigenvalues of the second variation's pencil (H, M): shift-and-invert block Krylov with
Rayleigh–Ritz on the banded coordinates (:class:`ocp_elastica.banded._Banded`), and the dense symmetric-definite
pencil eigenproblems it and the dense reference reduce to.
"""

from __future__ import annotations

import numpy as np

from . import inertia
from .banded import _Banded


def _ritz(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Eigenvalues (ascending) of the pencil (A, B), B positive definite (Cholesky), or on the range of B when it
    is only semi-definite to rounding."""
    try:
        Li = np.linalg.inv(np.linalg.cholesky(0.5 * (B + B.T)))
        return np.linalg.eigvalsh(Li @ (0.5 * (A + A.T)) @ Li.T)
    except np.linalg.LinAlgError:
        s, U = np.linalg.eigh(0.5 * (B + B.T))
        W = U[:, s > 1e-12 * max(s[-1], 1e-300)]
        W = W / np.sqrt(s[s > 1e-12 * max(s[-1], 1e-300)])
        return np.linalg.eigvalsh(W.T @ (0.5 * (A + A.T)) @ W)


def _generalised(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and B-orthonormal eigenvectors of the symmetric pencil (A, B), B positive
    definite."""
    L = np.linalg.cholesky(0.5 * (B + B.T))
    Li = np.linalg.inv(L)
    vals, vecs = np.linalg.eigh(Li @ (0.5 * (A + A.T)) @ Li.T)
    return vals, Li.T @ vecs


def _orthonormal(V: np.ndarray, floor: float) -> np.ndarray:
    """An orthonormal basis of the columns of ``V`` from the eigen-decomposition of their Gram matrix, without
    the directions whose squared length is below ``floor``: only matrix products on the tall side. (LAPACK's
    Householder QR of these blocks runs 100× slower than on random data of the same shape.)"""
    if V.shape[1] == 0:
        return V
    s, U = np.linalg.eigh(V.T @ V)
    keep = s > floor
    return V @ (U[:, keep] / np.sqrt(s[keep]))


def _krylov(space: _Banded, f: inertia.Factorisation, want: int, block: int = 6, steps: int = 16,
            start: np.ndarray | None = None, fill: int = 1, extrapolate: bool = False
            ) -> tuple[np.ndarray, bool, np.ndarray | None]:
    """The smallest eigenvalues of the pencil (H, M) on the constraints' null space by Rayleigh–Ritz on the block
    Krylov space of the shift-and-invert operator (H − σM)⁻¹M (``f``: the factorised KKT matrix of H − σM, σ below
    the wanted eigenvalues, or near them), until the ``want`` smallest change by less than 1e-9 relative (the
    flag: whether they did within ``steps``), and the Ritz vectors of the ``block`` smallest (columns in v; None
    when the Rayleigh–Ritz mass matrix is only semi-definite). ``start``: the first block (e.g. the eigenvectors
    of a coarser mesh, :func:`ocp_elastica.banded._prolonged`: at most ``block`` − ``fill`` of them), filled up
    with fixed pseudo-random columns (``fill`` = 0 and a start of ``block`` columns: the caller's block as it is,
    :mod:`ocp_elastica.tracking`).
    ``extrapolate``: converged also when the last change squared over the one before is below 1e-9 (the next
    change at the observed rate: one block step fewer from a warm start, before the solves' rounding is most of
    what a new block adds)."""
    V = _pseudo_random(space.size, block)
    if start is not None:  # its columns first; at least ``fill`` pseudo-random ones, for what the start misses
        used = min(start.shape[1], block - fill)
        V[:, :used] = start[:, :used]
    V = space.solve(f, space.mv(V))
    Q = np.zeros((space.size, 0))
    A, B = np.zeros((0, 0)), np.zeros((0, 0))  # Qᵀ H Q and Qᵀ M Q, grown by the new block's rows and columns
    previous, change = None, np.inf
    vals, converged = np.zeros(0), False
    for _ in range(steps):
        # the new directions: the parts of the unit columns orthogonal to Q (twice, for rounding) longer than 1e-6,
        # orthonormalised twice (the second time to rounding); none left: the space is invariant
        V = V / np.maximum(np.linalg.norm(V, axis=0), 1e-300)
        for _ in range(2):
            V = V - Q @ (Q.T @ V)
        V = _orthonormal(V, 1e-12)
        V = _orthonormal(V - Q @ (Q.T @ V), 0.5)
        if V.shape[1] == 0:
            # invariant, or the block collapsed in rounding (an eigenvalue next to the shift swamps the solves):
            # converged only with the wanted eigenvalues among the Ritz values
            converged = previous is not None and len(vals) >= want
            break
        MV = space.mv(V)
        A, B = (_bordered(P, Q.T @ PV, V.T @ PV) for P, PV in ((A, space.hv(V)), (B, MV)))
        Q = np.hstack([Q, V])
        vals = _ritz(A, B)
        if previous is not None and len(previous) >= want and len(vals) > want:
            new = float(np.max(np.abs(vals[:want] - previous[:want]) / np.maximum(np.abs(vals[:want]), 1.0)))
            if new <= 1e-9 or (extrapolate and new < change < np.inf and new * new / change <= 1e-9):
                converged = True
                break
            change = new
        previous = vals
        V = space.solve(f, MV)
    if not len(vals):
        return vals, False, None
    try:
        vectors = Q @ _generalised(A, B)[1][:, :block]
    except np.linalg.LinAlgError:
        vectors = None
    return vals, converged, vectors


def _bordered(P: np.ndarray, C: np.ndarray, S: np.ndarray) -> np.ndarray:
    """The symmetric matrix [[P, C], [Cᵀ, S]] (numpy's ``block`` costs more than the products at these sizes)."""
    k = P.shape[0]
    out = np.empty((k + S.shape[0],) * 2)
    out[:k, :k], out[:k, k:], out[k:, :k], out[k:, k:] = P, C, C.T, S
    return out


def _pseudo_random(rows: int, cols: int) -> np.ndarray:
    """A fixed matrix of uniformly scattered numbers in (−1, 1) (the fractional part of a scaled sine, a classic
    hash): the Krylov iteration's start, without importing numpy.random (≈10 ms on the first analysis of a
    process)."""
    x = np.sin(np.arange(1, rows * cols + 1, dtype=float) * 12.9898) * 43758.5453
    return (2.0 * (x - np.floor(x)) - 1.0).reshape(rows, cols)
