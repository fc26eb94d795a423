"""The dense reduced Hessian: Zᵀ H Z and Zᵀ M Z on a null-space basis Z of every constraint (the linearised
dynamics swept forward over the intervals, then the boundary rows eliminated by pivoting) — the classical
projected-Hessian check of a constrained minimum, kept as the reference (and fallback) of the inertia count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .banded import _interval_coordinates, _intervals, quotient_directions
from .second_variation import KKT, _blocks, _local_columns


@dataclass
class _Reduced:
    hessian: np.ndarray  # Zᵀ H Z on the null space (free coordinates after eliminating the boundary rows)
    mass: np.ndarray  # Zᵀ M Z
    coordinates: object  # w-vector → reduced coordinates (least squares through the dynamics)


def _reduce(kkt: KKT) -> _Reduced:
    """Null-space basis Z of all constraints: every solution of the linearised dynamics, swept forward from x(0)
    and the intervals' free parameters, then the boundary rows eliminated by pivoting."""
    nx, nu, N, d, npath, r_cont, r_path, r_bound, c_xe, c_u, n_dp, n_loc = _blocks(kkt)
    iv = _intervals(kkt)
    q = iv.null.shape[2]
    nF = nx + N * q
    Z = np.zeros((N, n_loc, nF))
    phi = np.zeros((nx, nF))
    phi[:, :nx] = np.eye(nx)
    for k in range(N):
        used = nx + (k + 1) * q
        Z[k, :nx, :used] = phi[:, :used]
        Z[k, nx:, :used] = iv.particular[k] @ phi[:, :used]
        Z[k, nx:, nx + k * q:used] += iv.null[k]
        phi = np.zeros((nx, nF))
        phi[:, :used] = -np.linalg.solve(iv.nextb[k], iv.local[k, n_dp:] @ Z[k, :, :used])
    z_end = phi
    flat = Z.reshape(N * n_loc, nF)

    def rows_of(cols: np.ndarray) -> np.ndarray:
        kk, ll = _local_columns(kkt, cols)
        out = np.empty((len(cols), nF))
        end = kk == N
        out[~end] = flat[kk[~end] * n_loc + ll[~end]]
        out[end] = z_end[ll[end]]
        return out

    rest = iv.rest
    C = np.zeros((rest.shape[0], nF))
    np.add.at(C, rest.rows, rest.values[:, None] * rows_of(rest.cols))
    basic, free, K = _pivots(C)
    used = nx + (np.arange(N) + 1) * q
    hess = _sandwich(iv.hessian, Z, used)
    if len(iv.extra.rows):
        hess += rows_of(iv.extra.rows).T @ (iv.extra.values[:, None] * rows_of(iv.extra.cols))
    mass = _sandwich(iv.mass, Z, used)
    yq = quotient_directions(kkt, iv)  # the mass modulo the gauged rotations (closed curves), as the inertia count's
    if yq.shape[2]:
        C = np.einsum("kin,kij,kjr->nr", Z[:, iv.tangent, :], iv.tangent_mass, yq)
        mass = mass - C @ C.T
    hess, mass = (_eliminate(0.5 * (m + m.T), basic, free, K) for m in (hess, mass))

    def coordinates(g: np.ndarray) -> np.ndarray:
        x0, nu_k, _ = _interval_coordinates(kkt, iv, g)
        return np.concatenate([x0[0], nu_k.ravel()])[free]

    return _Reduced(hess, mass, coordinates)


def _sandwich(blocks: np.ndarray, Z: np.ndarray, used: np.ndarray) -> np.ndarray:
    """Σ_k Z_kᵀ A_k Z_k over the rows where the blocks A_k are nonzero; Z_k vanishes beyond column used[k]
    (interval k depends on the start state and the free parameters of intervals 0…k only)."""
    idx = np.nonzero(np.any(blocks != 0, axis=(0, 2)) | np.any(blocks != 0, axis=(0, 1)))[0]
    n = Z.shape[2]
    out = np.zeros((n, n))
    if len(idx) == 0:
        return out
    A = blocks[:, idx][:, :, idx]
    for k in range(Z.shape[0]):
        zk = Z[k, idx, :used[k]]
        out[:used[k], :used[k]] += zk.T @ (A[k] @ zk)
    return out


def _pivots(C: np.ndarray, rtol: float = 1e-10) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reduced row echelon form of C by complete pivoting: C ξ = 0 ⇔ ξ[basic] = −K ξ[free]. Dependent rows
    (redundant constraints) are dropped."""
    A = np.array(C, dtype=float)
    n = A.shape[1]
    scale = np.max(np.abs(A)) if A.size else 0.0
    basic: list[int] = []
    rows: list[int] = []
    for _ in range(A.shape[0]):
        R = A.copy()
        R[rows, :] = 0.0
        R[:, basic] = 0.0
        i, j = np.unravel_index(np.argmax(np.abs(R)), R.shape)
        if np.abs(R[i, j]) <= rtol * max(scale, 1e-300):
            break
        A[i] /= A[i, j]
        others = np.arange(A.shape[0]) != i
        A[others] -= np.outer(A[others, j], A[i])
        basic.append(int(j)); rows.append(int(i))
    free = np.setdiff1d(np.arange(n), basic)
    K = A[rows][:, free] if rows else np.zeros((0, len(free)))
    return np.asarray(basic, dtype=int), free, K


def _eliminate(S: np.ndarray, basic: np.ndarray, free: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Eᵀ S E for ξ = E ξ_free, ξ[basic] = −K ξ_free."""
    Sff = S[np.ix_(free, free)]
    if len(basic) == 0:
        return Sff
    Sfb = S[np.ix_(free, basic)] @ K
    return Sff - Sfb - Sfb.T + K.T @ S[np.ix_(basic, basic)] @ K
