"""The second variation in interval coordinates v_k = (x_0^k, ν_k): each interval's collocation and path rows
eliminated through their null space, which leaves per-interval blocks of H and of the mass matrix M and a bordered
block-tridiagonal KKT matrix of H − σM (its inertia counts and solves by :mod:`ocp_elastica.inertia`); and the
interpolation of directions onto the mesh with every interval halved (the mesh check's start).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from . import inertia
from .collocation import lagrange_basis
from .mesh import halved
from .second_variation import KKT, Sparse, _blocks, _jacobian_blocks, _local_columns


@dataclass
class _Intervals:
    """The KKT data split by mesh interval. Interval k's local columns are its d + 1 node states (x_0^k first) and
    its d controls (``n_loc``); its dynamics rows are its defects and path rows (``n_dp``), then its continuity
    row (nx). ``particular`` [N, n_loc − nx, nx] and ``null`` [N, n_loc − nx, q]: y_k = P_k x_0^k + N_k ν_k (the
    interval's columns after x_0^k) solves the linearised defect and path rows for every ν_k (N_k orthonormal,
    N_kᵀ P_k = 0)."""

    local: np.ndarray  # [N, n_dp + nx, n_loc] the interval's dynamics rows on its own columns
    nextb: np.ndarray  # [N, nx, nx] the continuity row's block on x_0^(k+1) (x(1) for the last interval)
    particular: np.ndarray
    null: np.ndarray
    hessian: np.ndarray  # [N, n_loc, n_loc]
    extra: Sparse  # the Hessian's entries that are not inside one interval (those of x(1))
    tangent: np.ndarray  # the local columns of the tangent's node states (ascending): where the mass matrix lives
    tangent_mass: np.ndarray  # [N, len(tangent), len(tangent)] of ∫|δT|² dσ over the interval (exact Gauss–Legendre)
    rest: Sparse  # the boundary and gauge rows, numbered from 0

    @property
    def mass(self) -> np.ndarray:
        """[N, n_loc, n_loc]: the mass matrix on all of the interval's local columns (zero off the tangent's)."""
        N, n_loc = self.hessian.shape[:2]
        out = np.zeros((N, n_loc, n_loc))
        out[:, self.tangent[:, None], self.tangent[None, :]] = self.tangent_mass
        return out


def _interval_null_spaces(rows: np.ndarray, nx: int, d: int) -> tuple[np.ndarray, np.ndarray]:
    """(P_k, N_k) of :class:`_Intervals` from every interval's defect and path rows ``rows`` [N, (nx + n_path)·d,
    n_loc] (columns x_0^k, the node states 1 … d, the controls): the defects' block on the node states (the
    collocation matrix, invertible) eliminates them, y_s = −A_s⁻¹(A_u y_u + B_s x_0), which leaves the path rows
    R y_u = r x_0 on the controls (their null space and least-norm solution by a QR factorisation of the small
    Rᵀ); the basis of what the rows leave free is orthonormalised through its Gram matrix (Cholesky) and P_k is the
    least-norm solution y of A y = −B x_0 (a particular one minus its part in the null space): O(n³) batched LU
    and small products instead of a complete QR factorisation of each interval's (n_loc − nx)-square block."""
    ns = nx * d
    A_s, A_u, B_s = rows[:, :ns, nx:nx + ns], rows[:, :ns, nx + ns:], rows[:, :ns, :nx]
    E = np.linalg.solve(A_s, np.concatenate([A_u, B_s], axis=2))  # A_s⁻¹ [A_u, B_s]
    Eu, Ex = E[:, :, :A_u.shape[2]], E[:, :, A_u.shape[2]:]
    n_u = A_u.shape[2]
    if rows.shape[1] > ns:  # path rows: R y_u = r x_0 with R = P_u − P_s A_s⁻¹ A_u, r = P_s A_s⁻¹ B_s − B_x
        P_s, P_u, P_x = rows[:, ns:, nx:nx + ns], rows[:, ns:, nx + ns:], rows[:, ns:, :nx]
        R, r = P_u - P_s @ Eu, P_s @ Ex - P_x
        Q, T = np.linalg.qr(np.swapaxes(R, 1, 2), mode="complete")  # Rᵀ = Q T
        m = R.shape[1]
        diag = np.abs(np.diagonal(T[:, :m, :], axis1=1, axis2=2))
        if np.min(diag) <= 1e-13 * np.max(diag):
            raise ValueError("an interval's path rows are singular")
        Z, y_u = Q[:, :, m:], Q[:, :, :m] @ np.linalg.solve(np.swapaxes(T[:, :m, :], 1, 2), r)
    else:
        Z, y_u = np.broadcast_to(np.eye(n_u), (len(rows), n_u, n_u)), np.zeros((len(rows), n_u, nx))
    basis = np.concatenate([-Eu @ Z, Z], axis=1)
    gram = np.swapaxes(basis, 1, 2) @ basis
    L = np.linalg.cholesky(0.5 * (gram + np.swapaxes(gram, 1, 2)))
    null = np.swapaxes(np.linalg.solve(L, np.swapaxes(basis, 1, 2)), 1, 2)  # basis L⁻ᵀ: orthonormal
    y0 = np.concatenate([-Ex - Eu @ y_u, y_u], axis=1)
    return y0 - null @ (np.swapaxes(null, 1, 2) @ y0), null


def _intervals(kkt: KKT) -> _Intervals:
    nx, nu, N, d, npath, r_cont, r_path, r_bound, c_xe, c_u, n_dp, n_loc = _blocks(kkt)
    local, nextb, rest = kkt.jacobian_blocks or _jacobian_blocks(kkt, kkt.jacobian)
    particular, null = _interval_null_spaces(local[:, :n_dp], nx, d)
    H = kkt.hessian
    kr, lr = _local_columns(kkt, H.rows)
    kc, lc = _local_columns(kkt, H.cols)
    same = (kr == kc) & (kr < N)
    hloc = np.bincount((kr[same] * n_loc + lr[same]) * n_loc + lc[same], H.values[same],
                       minlength=N * n_loc * n_loc).reshape(N, n_loc, n_loc)  # repeated positions summed
    m_ref = _reference_mass(tuple(kkt.tau.tolist()))
    states = sorted(kkt.geometry.tangent_states)
    tangent = (np.arange(d + 1)[:, None] * nx + np.array(states, dtype=int)[None, :]).ravel()  # ascending
    # node j of state i is entry j·len(states) + (i's position): the blocks m_ref of each state, interleaved
    mloc = (np.diff(kkt.mesh)[:, None, None, None, None] * m_ref[None, :, None, :, None]
            * np.eye(len(states))[None, None, :, None, :]).reshape(N, len(tangent), len(tangent))
    return _Intervals(local, nextb, particular, null, hloc, Sparse(H.rows[~same], H.cols[~same], H.values[~same],
                                                                      H.shape), tangent, mloc, rest)


@functools.lru_cache(maxsize=16)
def _reference_mass(tau: tuple) -> np.ndarray:
    """∫₀¹ ℓ_i ℓ_j dt of the Lagrange basis through the nodes ``tau`` (Gauss–Legendre with len(tau) points: exact),
    once per scheme."""
    x, wq = np.polynomial.legendre.leggauss(len(tau))
    basis = lagrange_basis(np.array(tau), 0.5 * (x + 1.0))
    out = basis @ np.diag(0.5 * wq) @ basis.T
    out.flags.writeable = False
    return out


def tangent_columns(kkt: KKT, iv: _Intervals, X: np.ndarray) -> np.ndarray:
    """[N, len(iv.tangent), p]: the tangent's node states of every interval (its local columns ``iv.tangent``) of
    the w-vectors ``X`` (columns), where the mass matrix lives."""
    nx, nu, N, d = kkt.layout.nx, kkt.layout.nu, kkt.layout.N, kkt.layout.d
    c_u = nx * kkt.layout.n_nodes + nx
    y = np.concatenate([X[:nx * (d + 1) * N].reshape(N, nx * (d + 1), -1),
                        X[c_u:c_u + N * d * nu].reshape(N, nu * d, -1)], axis=1)  # interval k's local columns
    return y[:, iv.tangent]


def quotient_directions(kkt: KKT, iv: _Intervals) -> np.ndarray:
    """[N, len(iv.tangent), r]: the rotations that a closed curve's gauge fixes
    (:func:`~ocp_elastica.symmetries.gauged_rotations`) on the tangent's node states, made orthonormal in the mass
    (Σ_k y_kᵀ M_k y_k = I; a rotation that turns no tangent dropped). The mass of a variation v modulo them is
    vᵀMv − |Σ_k y_kᵀ M_k v_k|²: the smallest mass of v + ρ over the rotations ρ (no columns for an open curve)."""
    from .symmetries import gauged_rotations

    R = gauged_rotations(kkt)
    yt = tangent_columns(kkt, iv, R)
    if not R.shape[1]:
        return yt
    gram = np.einsum("kip,kij,kjq->pq", yt, iv.tangent_mass, yt)
    s, V = np.linalg.eigh(0.5 * (gram + gram.T))
    keep = s > 1e-12 * max(float(s[-1]), 1e-300)
    return yt @ (V[:, keep] / np.sqrt(s[keep]))


def _interval_coordinates(kkt: KKT, iv: _Intervals, g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x_0^k [N, nx], ν_k = N_kᵀ y_k [N, q], x(1) [nx]) of the w-vector ``g``."""
    lay = kkt.layout
    nx, nu, N, d = lay.nx, lay.nu, lay.N, lay.d
    X, xe, U, _ = lay.split_array(g)
    nodes = X.reshape(nx, N, d + 1)
    y = np.concatenate([nodes[:, :, 1:].transpose(1, 2, 0).reshape(N, nx * d),
                        U.reshape(nu, N, d).transpose(1, 2, 0).reshape(N, nu * d)], axis=1)
    return nodes[:, :, 0].T, np.einsum("kmq,km->kq", iv.null, y), xe.ravel()


class _Banded:
    """The second variation in the coordinates v = (v_0, …, v_{N−1}, x(1)), v_k = (x_0^k, ν_k) (interval k's
    start state and the free parameters of its defect rows): per-interval blocks ``h``, ``m`` of the Hessian of
    the Lagrangian and of the mass matrix, the couplings ``hx``, ``hxx`` of x(1), the continuity rows
    c_k v_k + nextb_k x_0^(k+1) = 0 and the boundary rows ``cb`` v + ``cbx`` x(1) = 0. Its KKT matrix, ordered
    interval by interval (v_k with the multipliers of its continuity row) with x(1), the boundary rows' and the
    zero modes' multipliers as a border, is block tridiagonal (:mod:`ocp_elastica.inertia`)."""

    def __init__(self, kkt: KKT):
        iv = _intervals(kkt)
        nx, N = kkt.layout.nx, kkt.layout.N
        n_loc, q = iv.hessian.shape[1], iv.null.shape[2]
        n = nx + q
        T = np.zeros((N, n_loc, n))
        T[:, :nx, :nx] = np.eye(nx)
        T[:, nx:, :nx] = iv.particular
        T[:, nx:, nx:] = iv.null
        sym = lambda a: 0.5 * (a + np.swapaxes(a, 1, 2))  # noqa: E731
        self.h = sym(np.swapaxes(T, 1, 2) @ iv.hessian @ T)
        Tt = T[:, iv.tangent]  # the mass matrix lives on the tangent's rows
        self.m = sym(np.swapaxes(Tt, 1, 2) @ iv.tangent_mass @ Tt)
        self.c = iv.local[:, -nx:, :] @ T
        self.nextb = iv.nextb
        self.hx, self.hxx = np.zeros((N, n, nx)), np.zeros((nx, nx))
        e = iv.extra
        ka, la = _local_columns(kkt, e.rows)
        kb, lb = _local_columns(kkt, e.cols)
        if np.any((ka < N) & (kb < N)):
            raise ValueError("the Hessian couples two intervals")
        for i in np.nonzero(kb == N)[0]:  # the (x(1), interval) entries are the transposes of these
            if ka[i] == N:
                self.hxx[la[i], lb[i]] += e.values[i]
            else:
                self.hx[ka[i], :, lb[i]] += e.values[i] * T[ka[i], la[i]]
        rest = iv.rest
        kc, lc = _local_columns(kkt, rest.cols)
        inner = kc < N
        self.cb, self.cbx = np.zeros((rest.shape[0], N, n)), np.zeros((rest.shape[0], nx))
        np.add.at(self.cb, (rest.rows[inner], kc[inner]), rest.values[inner][:, None] * T[kc[inner], lc[inner]])
        np.add.at(self.cbx, (rest.rows[~inner], lc[~inner]), rest.values[~inner])
        self.kkt, self.iv, self.N, self.n, self.nx, self.T = kkt, iv, N, n, nx, T
        self.size = N * n + nx
        self.n_rows = N * nx + rest.shape[0]  # equality rows in these coordinates

    def split(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return v[:-self.nx].reshape(self.N, self.n, v.shape[1]), v[-self.nx:]

    def hv(self, v: np.ndarray) -> np.ndarray:
        """The Hessian of the Lagrangian times the columns of ``v``."""
        V, xe = self.split(v)
        top = self.h @ V
        k, hx = self._coupled  # x(1) couples to a few intervals only (the last; the first on a closed curve)
        top[k] += hx @ xe
        end = np.einsum("kni,knp->ip", hx, V[k]) + self.hxx @ xe
        return np.concatenate([top.reshape(self.N * self.n, v.shape[1]), end])

    @functools.cached_property
    def _coupled(self) -> tuple[np.ndarray, np.ndarray]:
        """(the intervals whose blocks ``hx`` couple them to x(1), those blocks)."""
        k = np.flatnonzero(np.any(self.hx != 0, axis=(1, 2)))
        return k, self.hx[k]

    def mv(self, v: np.ndarray) -> np.ndarray:
        """The mass matrix times the columns of ``v``: M_q = M − QQᵀ, the mass modulo the gauged rotations
        (:attr:`quotient`)."""
        V, xe = self.split(v)
        out = np.concatenate([(self.m @ V).reshape(self.N * self.n, v.shape[1]), np.zeros_like(xe)])
        Q = self.quotient
        return out - Q @ (Q.T @ v) if Q.shape[1] else out

    @functools.cached_property
    def quotient(self) -> np.ndarray:
        """[size, r]: Q with M_q = M − QQᵀ in these coordinates, Q = M R for the mass-orthonormal rotations R that a
        closed curve's gauge fixes (:func:`quotient_directions`); vᵀM_qv is the mass of v modulo them, so that an
        eigenvalue does not depend on where on the curve the gauge put γ(0) and T(0) (on a circle of constant ϱ the
        gauged mass gave 4.14 and 37.8 for the closed forms 15.8 and 63.2). No columns for an open curve."""
        yt = quotient_directions(self.kkt, self.iv)
        q = np.swapaxes(self.T[:, self.iv.tangent], 1, 2) @ (self.iv.tangent_mass @ yt)  # [N, n, r]
        return np.concatenate([q.reshape(self.N * self.n, -1), np.zeros((self.nx, q.shape[2]))])

    def forms(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return X.T @ self.hv(X), X.T @ self.mv(X)

    def residual(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The continuity rows [N, nx, p] and the boundary rows [n_r, p] at the columns of ``v``."""
        V, xe = self.split(v)
        following = np.concatenate([V[1:, :self.nx], xe[None]], axis=0)
        return (self.c @ V + self.nextb @ following,
                np.einsum("rkn,knp->rp", self.cb, V) + self.cbx @ xe)

    def matrix(self, blocks: np.ndarray, hx: np.ndarray, hxx: np.ndarray, rows: np.ndarray):
        """The bordered block-tridiagonal KKT matrix (D, E, F, G of :func:`ocp_elastica.inertia.factorise`) with
        the Hessian blocks ``blocks`` [..., N, n, n] (a leading batch axis: one matrix per shift), x(1)'s
        couplings ``hx``, ``hxx`` and the extra rows ``rows``ᵀ v = 0 (the zero modes' M z)."""
        N, n, nx = self.N, self.n, self.nx
        g, nr, nz = n + nx, self.cb.shape[0], rows.shape[1]
        D = np.zeros(blocks.shape[:-3] + (N, g, g))
        D[..., :n, :n] = blocks
        D[..., :n, n:] = np.swapaxes(self.c, 1, 2)
        D[..., n:, :n] = self.c
        E = np.zeros((N - 1, g, g))
        E[:, n:, :nx] = self.nextb[:-1]
        Z, Zx = self.split(rows)
        F = np.zeros((N, g, nx + nr + nz))
        F[:, :n, :nx] = hx
        F[:, :n, nx:nx + nr] = np.transpose(self.cb, (1, 2, 0))
        F[:, :n, nx + nr:] = Z
        F[-1, n:, :nx] = self.nextb[-1]
        G = np.zeros((nx + nr + nz,) * 2)
        G[:nx, :nx] = hxx
        G[:nx, nx:nx + nr], G[nx:nx + nr, :nx] = self.cbx.T, self.cbx
        G[:nx, nx + nr:], G[nx + nr:, :nx] = Zx, Zx.T
        return D, E, F, G

    def shifted(self, sigma, rows: np.ndarray) -> inertia.Factorisation:
        """The factorised KKT matrix of H − σM (σ a number, or an array of them: a batch)."""
        sigma = np.asarray(sigma, dtype=float)
        blocks = self.h - sigma[..., None, None, None] * self.m
        D, E, F, G = self.matrix(blocks, self.hx, self.hxx, rows)
        Q = self.quotient
        if not Q.shape[1]:
            return inertia.factorise(D, E, F, G, private=self._private)
        # H − σM_q = H − σM + σQQᵀ as the Schur complement of the border block −s·I (s = ±1, the sign of σ) in
        # [[H − σM, √|σ|·Q], [√|σ|·Qᵀ, −s·I]]: its inertia is that of H − σM_q plus r negatives where s = 1
        r, sign = Q.shape[1], np.where(sigma >= 0, 1.0, -1.0)
        Qk, _ = self.split(Q)  # Q vanishes on x(1), where no mass is
        C = np.zeros(sigma.shape + (self.N, F.shape[-2], r))
        C[..., :self.n, :] = np.sqrt(np.abs(sigma))[..., None, None, None] * Qk
        F = np.concatenate([np.broadcast_to(F, sigma.shape + F.shape), C], axis=-1)
        nb = G.shape[-1]
        Gq = np.zeros(sigma.shape + (nb + r, nb + r))
        Gq[..., :nb, :nb] = G
        Gq[..., nb:, nb:] = -sign[..., None, None] * np.eye(r)
        f = inertia.factorise(D, E, F, Gq, private=self._private)
        return dataclasses.replace(f, negative=f.negative - r * (sign > 0))

    @functools.cached_property
    def _private(self) -> np.ndarray:
        """The indices of ν_k in a block of :meth:`matrix`: coupled only inside their interval and to the border,
        eliminated first (:func:`ocp_elastica.inertia.factorise`), which leaves the levels (x_0^k, its
        continuity row's multipliers), 2·nx square, instead of n + nx."""
        return np.arange(self.nx, self.n)

    def below(self, f: inertia.Factorisation, rows: np.ndarray) -> np.ndarray:
        """The number of eigenvalues of the pencil (H, M) below the shift σ of ``f`` = :meth:`shifted` (σ, rows),
        on the null space of the constraints and of ``rows``ᵀ: the negative eigenvalues of the KKT matrix minus
        its independent rows (Sylvester; Maddocks)."""
        return f.negative - (self.n_rows + rows.shape[1] - f.null)

    def solve(self, f: inertia.Factorisation, rhs: np.ndarray, continuity=None, boundary=None) -> np.ndarray:
        """The v-part of the KKT solve with right-hand side ``rhs`` (the Hessian rows) and the constraint rows'
        values (default 0)."""
        N, n, nx = self.N, self.n, self.nx
        p = rhs.shape[1]
        V, xe = self.split(rhs)
        r = np.zeros((N, n + nx, p))
        r[:, :n] = V
        if continuity is not None:
            r[:, n:] = continuity
        rb = np.zeros((f.schur[0].shape[0], p))
        rb[:nx] = xe
        if boundary is not None:
            rb[nx:nx + len(boundary)] = boundary
        x, xb = inertia.solve(f, r, rb)
        return np.concatenate([x[:, :n].reshape(-1, p), xb[:nx]])

    def local(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The columns of ``v`` as every interval's local columns [N, n_loc, p] (node states, controls) and x(1)."""
        V, xe = self.split(v)
        return self.T @ V, xe

    def from_local(self, y: np.ndarray, xe: np.ndarray) -> np.ndarray:
        """The coordinates (x_0^k, ν_k = N_kᵀ y_k; x(1)) of local columns ``y`` [N, n_loc, p] and x(1) ``xe``
        (not moved onto the constraints' null space)."""
        nx = self.nx
        v = np.concatenate([y[:, :nx], np.swapaxes(self.iv.null, 1, 2) @ y[:, nx:]], axis=1)
        return np.concatenate([v.reshape(self.N * self.n, -1), xe])

    def coordinates(self, g: np.ndarray) -> np.ndarray:
        """The coordinates of the w-vector ``g``, moved onto the constraints' null space by the smallest
        correction (Euclidean norm in v)."""
        x0, nu, xe = _interval_coordinates(self.kkt, self.iv, g)
        v = np.concatenate([np.concatenate([x0, nu], axis=1).ravel(), xe])[:, None]
        cont, bound = self.residual(v)
        return (v + self.solve(self._projector, np.zeros_like(v), -cont, -bound))[:, 0]

    @functools.cached_property
    def _projector(self) -> inertia.Factorisation:
        """The factorised KKT matrix of the identity: the smallest correction onto the constraints."""
        eye = np.broadcast_to(np.eye(self.n), self.h.shape)
        return inertia.factorise(*self.matrix(eye, np.zeros_like(self.hx), np.eye(self.nx), np.zeros((self.size, 0))),
                                 private=self._private)


@functools.lru_cache(maxsize=16)
def _halving(tau: tuple, nx: int, nu: int) -> tuple[np.ndarray, np.ndarray]:
    """The maps of one interval's local columns (node states, controls) onto those of its two halves: the
    Lagrange polynomials through the nodes ``tau`` (states) and the collocation points (controls) at the halves'
    nodes and points."""
    t = np.asarray(tau)
    maps = []
    for half in (0, 1):
        P = np.zeros(((len(t)) * nx + (len(t) - 1) * nu,) * 2)
        n = len(t) * nx
        P[:n, :n] = np.kron(lagrange_basis(t, 0.5 * (half + t)).T, np.eye(nx))
        P[n:, n:] = np.kron(lagrange_basis(t[1:], 0.5 * (half + t[1:])).T, np.eye(nu))
        maps.append(P)
    return maps[0], maps[1]


def _prolonged(space: _Banded, coarse: tuple[np.ndarray, np.ndarray, np.ndarray] | None) -> np.ndarray | None:
    """The coarse mesh's Ritz vectors ``coarse`` = (its mesh edges, local columns [N_c, n_loc, p], x(1) [nx, p])
    interpolated onto ``space``'s mesh when that is the coarse one with every interval halved (each half's nodes
    and collocation points on the coarse interval's state and control polynomials), as coordinates of
    ``space``; None otherwise."""
    if coarse is None:
        return None
    mesh, y, xe = coarse
    kkt = space.kkt
    if (y.shape[1] != space.T.shape[1] or len(kkt.mesh) != 2 * len(mesh) - 1
            or not np.allclose(kkt.mesh, halved(mesh), rtol=0, atol=1e-14)):
        return None
    fine = np.empty((2 * len(y),) + y.shape[1:])
    for half, P in enumerate(_halving(tuple(kkt.tau.tolist()), kkt.layout.nx, kkt.layout.nu)):
        fine[half::2] = P @ y
    return space.from_local(fine, xe)
