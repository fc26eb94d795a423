"""Inertia and solves of a symmetric block-tridiagonal matrix with a dense border, by block cyclic reduction.

The matrix is K = [[T, Fᵀ...], [F..., G]] with T block tridiagonal: diagonal blocks ``D[i]`` (g × g), blocks
``E[i]`` = K[i, i+1] above the diagonal, ``F[i]`` = K[i, border] (g × nb) and ``G`` = K[border, border]. Odd–even
reduction eliminates every other block at once (the even ones: their blocks couple only to odd neighbours and the
border), leaving a block-tridiagonal matrix of half the size for the odd ones, until one block is left; the
border is eliminated last. Each pivot block's eigenvalues give its inertia (and its inverse is formed by LU), so
by Sylvester's law of inertia the number of negative eigenvalues of K is the sum of those of the pivot blocks and of the final
Schur complement on the border (the inertia of a symmetric matrix is that of any of its block LDLᵀ
factorisations, whatever the order of elimination). Cost: O(m g³) in log₂ m vectorised levels, and a solve
O(m g²) per right-hand side. Every array may carry leading batch dimensions (several matrices factorised at
once, e.g. several shifts of one matrix); a solve uses an unbatched factorisation. Indices of every block that
the super-diagonal blocks leave alone (``private``: coupled only inside their block and to the border, as an
interval's free directions ν_k in the second variation's KKT matrix) can be eliminated first, all blocks at once,
so that the levels run on the smaller blocks of the others. Once the blocks left hold at most DENSE_TAIL rows in
all they are merged into one pivot block: one level instead of the last few, each a handful of NumPy calls on a
few small blocks.
"""

from __future__ import annotations

import ctypes
import functools
from contextlib import contextmanager
from dataclasses import dataclass, field, replace

import numpy as np

PIVOT_TOL = 1e-13  # a pivot block with |eigenvalue| below this × its largest is singular: no factorisation
DENSE_TAIL = 48  # the last blocks, once they are at most this many rows in all, merged into one pivot block


@functools.cache
def _openblas() -> tuple:
    """(get, set) of the number of threads of every OpenBLAS loaded in the process (numpy's, and CasADi's own copy
    when it is loaded: both export the thread control under different names); empty when none is found (not
    Linux). Taking only the first library found held CasADi's copy to one thread and left numpy's on its default."""
    found = []
    try:
        with open("/proc/self/maps") as maps:
            paths = sorted({line.split()[-1] for line in maps if "openblas" in line.lower() and ".so" in line})
        for path in paths:
            lib = ctypes.CDLL(path)
            for prefix, suffix in (("scipy_", "64_"), ("scipy_", ""), ("", "64_"), ("", "")):
                get = getattr(lib, f"{prefix}openblas_get_num_threads{suffix}", None)
                put = getattr(lib, f"{prefix}openblas_set_num_threads{suffix}", None)
                if get is not None and put is not None:
                    found.append((get, put))
                    break
    except OSError:
        pass
    return tuple(found)


@contextmanager
def one_blas_thread():
    """Every OpenBLAS (numpy's first of all) on one thread inside the block: the elimination makes many small
    LAPACK calls, for which threads only add synchronisation (on a loaded machine 10–100× the call itself). A no-op
    where the libraries' thread control is not found."""
    libs = _openblas()
    before = [get() for get, _ in libs]
    for _, put in libs:
        put(1)
    try:
        yield
    finally:
        for (_, put), n in zip(libs, before):
            put(n)


class SingularPivot(ValueError):
    """A pivot block of the elimination is (numerically) singular: the elimination order breaks down here."""


def _t(a: np.ndarray) -> np.ndarray:
    return np.swapaxes(a, -1, -2)


def _inverse(blocks: np.ndarray, definite: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Inverses of the symmetric ``blocks`` and their numbers of negative eigenvalues (over the last axis
    before the block). ``definite``: the blocks are positive definite, their inertia known: a Cholesky
    factorisation (its squared diagonal, the pivots, none below PIVOT_TOL × the largest) checks it instead of the
    eigenvalues, at a fraction of their cost."""
    if definite:
        try:
            e = np.diagonal(np.linalg.cholesky(blocks), axis1=-2, axis2=-1) ** 2
        except np.linalg.LinAlgError:
            raise SingularPivot("a pivot block of the block elimination is not positive definite") from None
    else:
        e = np.linalg.eigvalsh(blocks)  # values only, and an LU inverse: 2/3 of the time of eigh's vectors
    scale = np.max(np.abs(e), axis=-1, keepdims=True)
    if np.any(np.abs(e) <= PIVOT_TOL * np.maximum(scale, 1e-300)):
        raise SingularPivot("a pivot block of the block elimination is singular")
    inv = np.linalg.inv(blocks)
    return 0.5 * (inv + _t(inv)), np.sum(e < 0, axis=(-1, -2))


@dataclass
class _Level:
    inv: np.ndarray  # inverses of the eliminated (even) blocks
    left: np.ndarray  # A_t = K[2t, 2t+1] (even block t to the odd block after it)
    right: np.ndarray  # B_t = K[2t+1, 2t+2] (odd block t to the even block after it)
    border: np.ndarray  # F of the eliminated blocks
    m: int
    inv_left: np.ndarray  # inv_{2t} A_t (the elimination's products, reused by the back substitution)
    right_inv: np.ndarray  # B_t inv_{2t+2}
    inv_border: np.ndarray  # inv_{2t} F_{2t}
    merged: int = 0  # > 0: the level's one block is the previous level's ``merged`` blocks as one (a dense tail)


@dataclass
class _Private:
    """The private part of every block, eliminated before the levels (:func:`factorise` with ``private``)."""

    own: np.ndarray  # the private indices of a block
    keep: np.ndarray  # the others (coupled to the neighbouring blocks)
    inv: np.ndarray  # [..., m, p, p] inverses of the private blocks
    coupled: np.ndarray  # [..., m, p, k + nb] inv · [D[own, keep] | F[own]]


@dataclass
class Factorisation:
    """Block LDLᵀ of a bordered block-tridiagonal matrix: ``negative`` eigenvalues of the matrix, the rank
    deficiency ``null`` of its final border Schur complement (eigenvalues below ``tol`` once it is equilibrated:
    dependent constraint rows) and what a solve needs."""

    negative: np.ndarray
    null: np.ndarray
    levels: list = field(repr=False)
    schur: tuple = field(repr=False)  # eigen-decomposition (values, vectors) of the final border block
    private: _Private | None = field(default=None, repr=False)


def factorise(D: np.ndarray, E: np.ndarray, F: np.ndarray, G: np.ndarray, tol: float = 1e-12,
              definite: bool = False, private: np.ndarray | None = None) -> Factorisation:
    """Factorise the matrix with diagonal blocks ``D`` [..., m, g, g], super-diagonal blocks ``E``
    [..., m−1, g, g], border columns ``F`` [..., m, g, nb] and border block ``G`` [..., nb, nb]. Raises
    :class:`SingularPivot` when a pivot block is singular. ``definite``: the block-tridiagonal part is positive
    definite (so is every pivot block; e.g. a Gram matrix), which is checked by Cholesky factorisations instead
    of the pivots' eigenvalues (a pivot that is not raises :class:`SingularPivot`). ``private``: indices of every
    block that ``E`` leaves alone (coupled only inside their block and to the border): those are eliminated
    first, every block's at once (their blocks' inertia counted), and the levels run on the Schur complement's
    smaller blocks of the other indices (the elimination's cost goes with the cube of the block size)."""
    if private is not None:
        return _factorise_private(D, E, F, G, tol, definite, np.asarray(private, dtype=int))
    batch = np.broadcast_shapes(D.shape[:-3], E.shape[:-3], F.shape[:-3], G.shape[:-2])
    D = np.broadcast_to(D, batch + D.shape[-3:]).copy()
    E = np.broadcast_to(E, batch + E.shape[-3:]).copy()
    F = np.broadcast_to(F, batch + F.shape[-3:]).copy()
    G = np.broadcast_to(G, batch + G.shape[-2:]).copy()
    negative = np.zeros(batch, dtype=int)
    levels = []
    while D.shape[-3]:
        m = D.shape[-3]
        merged = 0
        if 1 < m and m * D.shape[-1] <= DENSE_TAIL:  # one pivot block for the rest: one level instead of log₂ m
            D, E, F, merged, m = *_merged(D, E, F), m, 1
        inv, neg = _inverse(D[..., 0::2, :, :], definite)
        negative += neg
        ne, no = inv.shape[-3], m // 2
        nr = min(no, ne - 1)  # odd blocks with an even block after them
        A, B = E[..., 0::2, :, :][..., :no, :, :], E[..., 1::2, :, :][..., :nr, :, :]
        Fe = F[..., 0::2, :, :]
        iF = inv @ Fe
        iA = inv[..., :no, :, :] @ A  # inv_{2t} A_t
        Bi = B @ inv[..., 1:nr + 1, :, :]  # B_t inv_{2t+2}
        levels.append(_Level(inv, A, B, Fe, m, iA, Bi, iF, merged))
        G = G - np.sum(_t(Fe) @ iF, axis=-3)
        if no == 0:
            break
        Do, Fo = D[..., 1::2, :, :], F[..., 1::2, :, :]
        Do = Do - _t(A) @ iA
        Fo = Fo - _t(iA) @ Fe[..., :no, :, :]
        Do[..., :nr, :, :] -= Bi @ _t(B)
        Fo[..., :nr, :, :] -= Bi @ Fe[..., 1:nr + 1, :, :]
        E = -(Bi[..., :no - 1, :, :] @ A[..., 1:no, :, :])
        D, F = Do, Fo
    # the border mixes scales (states, multipliers): equilibrate it (a congruence, so the inertia is kept) before
    # deciding which of its eigenvalues vanish
    d = np.max(np.abs(G), axis=-1) if G.shape[-1] else np.ones(batch + (0,))
    d = 1.0 / np.sqrt(np.where(d > 0, d, 1.0))
    e, v = np.linalg.eigh(d[..., :, None] * G * d[..., None, :])
    small = np.abs(e) <= tol
    negative += np.sum((e < 0) & ~small, axis=-1)
    return Factorisation(negative, np.sum(small, axis=-1), levels, (e, d[..., :, None] * v, small))


def _merged(D: np.ndarray, E: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The block-tridiagonal blocks ``D``, ``E`` (and border columns ``F``) of m blocks as one block of m·g rows:
    the last levels of the reduction, each a handful of small NumPy calls on fewer blocks, as one pivot (its
    inertia and inverse as any pivot's; by Sylvester's law the count is the same)."""
    m, g = D.shape[-3], D.shape[-1]
    T = np.zeros(D.shape[:-3] + (1, m * g, m * g))
    for i in range(m):
        T[..., 0, i * g:(i + 1) * g, i * g:(i + 1) * g] = D[..., i, :, :]
        if i < m - 1:
            T[..., 0, i * g:(i + 1) * g, (i + 1) * g:(i + 2) * g] = E[..., i, :, :]
            T[..., 0, (i + 1) * g:(i + 2) * g, i * g:(i + 1) * g] = _t(E[..., i, :, :])
    return (T, np.zeros(D.shape[:-3] + (0, m * g, m * g)),
            np.ascontiguousarray(F).reshape(F.shape[:-3] + (1, m * g, F.shape[-1])))


def _factorise_private(D: np.ndarray, E: np.ndarray, F: np.ndarray, G: np.ndarray, tol: float, definite: bool,
                       own: np.ndarray) -> Factorisation:
    """:func:`factorise` with the ``private`` indices ``own`` of every block eliminated first."""
    keep = np.setdiff1d(np.arange(D.shape[-1]), own)
    if np.any(E[..., own, :]) or np.any(E[..., :, own]):
        raise ValueError("the private indices are coupled to the neighbouring blocks")
    k = len(keep)
    order = np.concatenate([keep, own])  # one gathered copy, then views: the others first, the private last
    D = D[..., order[:, None], order]
    F = np.broadcast_to(F[..., order, :], D.shape[:-2] + (len(order), F.shape[-1]))
    K, C, F_own = D[..., k:, k:], D[..., :k, k:], F[..., k:, :]
    try:  # mostly positive definite (the Hessian on an interval's free directions): Cholesky, 1/8 of eigvalsh's time
        inv, neg = _inverse(K, True)
    except SingularPivot:
        if definite:
            raise
        inv, neg = _inverse(K)
    coupled = inv @ np.concatenate([_t(C), F_own], axis=-1)  # inv · [D[own, keep] | F[own]]
    Dk = D[..., :k, :k] - C @ coupled[..., :k]
    Fk = F[..., :k, :] - C @ coupled[..., k:]
    Gk = G - np.sum(_t(F_own) @ coupled[..., k:], axis=-3)
    inner = factorise(0.5 * (Dk + _t(Dk)), E[..., keep[:, None], keep], Fk, 0.5 * (Gk + _t(Gk)), tol, definite)
    return Factorisation(inner.negative + neg, inner.null, inner.levels, inner.schur,
                         _Private(own, keep, inv, coupled))


def part(f: Factorisation, i: int) -> Factorisation:
    """Matrix ``i`` of a factorisation batched over one leading axis (e.g. one of several shifts), unbatched: what
    :func:`solve` takes."""
    levels = [_Level(lev.inv[i], lev.left[i], lev.right[i], lev.border[i], lev.m, lev.inv_left[i], lev.right_inv[i],
                     lev.inv_border[i], lev.merged) for lev in f.levels]
    p = f.private
    private = None if p is None else _Private(p.own, p.keep, p.inv[i], p.coupled[i])
    return Factorisation(f.negative[i], f.null[i], levels, tuple(a[i] for a in f.schur), private)


def solve(f: Factorisation, r: np.ndarray, rb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The solution (x [m, g, p], x_b [nb, p]) of K x = (r, r_b) for an unbatched factorisation; on the
    final border block's null space (dependent constraint rows) the least-squares solution."""
    p = f.private
    if p is not None:  # the private parts first: u = inv r_own, their couplings off the others' right-hand sides
        k = len(p.keep)
        r_own = r[:, p.own]
        u = p.inv @ r_own
        c = _t(p.coupled) @ r_own  # [D[keep, own] | F[own]]ᵀ inv r_own, one product
        xk, xb = solve(replace(f, private=None), r[:, p.keep] - c[:, :k], rb - np.sum(c[:, k:], axis=0))
        x = np.empty(r.shape)
        x[:, p.keep] = xk
        x[:, p.own] = u - p.coupled[..., :k] @ xk - p.coupled[..., k:] @ xb
        return x, xb
    rb = rb.copy()
    saved = []
    for lev in f.levels:
        if lev.merged:
            r = r.reshape(1, -1, r.shape[-1])
        re, ro = r[0::2], r[1::2]
        u = lev.inv @ re
        rb -= _t(lev.inv_border.reshape(-1, rb.shape[0])) @ re.reshape(-1, rb.shape[1])  # Σ_t F_{2t}ᵀ u_t, one product
        no, nr = len(lev.left), len(lev.right)
        ro = ro - _t(lev.left) @ u[:no]
        ro[:nr] -= lev.right @ u[1:nr + 1]
        saved.append(u)
        r = ro
    e, v, small = f.schur
    coef = _t(v) @ rb
    coef = np.where(small[:, None], 0.0, coef / np.where(small, 1.0, e)[:, None])
    xb = v @ coef
    x = np.zeros((0,) + r.shape[1:])
    for lev, u in zip(reversed(f.levels), reversed(saved)):
        # inv_{2t} (r_{2t} − F_{2t} x_b − A_t x_t − B_{t−1}ᵀ x_{t−1}) from the elimination's products
        no, nr = len(lev.left), len(lev.right)
        xe = u - (lev.inv_border.reshape(-1, xb.shape[0]) @ xb).reshape(u.shape)
        xe[:no] -= lev.inv_left @ x
        xe[1:nr + 1] -= _t(lev.right_inv) @ x[:nr]
        full = np.empty((lev.m,) + xe.shape[1:])
        full[0::2], full[1::2] = xe, x
        x = full.reshape(lev.merged, -1, full.shape[-1]) if lev.merged else full
    return x, xb
