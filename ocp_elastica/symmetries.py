"""Symmetries and zero modes of the second variation: the generators of rigid motions and of the start point's
shift s → s + ε (closed curves), their combinations that satisfy the linearised constraints, and those whose
second variation vanishes (zero modes, on whose M-orthogonal complement the index is counted); ZERO_TOL is what
counts as a zero eigenvalue.
"""

from __future__ import annotations

import math

import numpy as np

from .banded import _Banded, tangent_columns
from .collocation import fixed_basis
from .eigen import _generalised
from .second_variation import KKT


CONSTRAINT_TOL = 1e-4  # a symmetry generator satisfies the linearised constraints to this (relative) accuracy
ZERO_TOL = 1e-6  # |eigenvalue| · L / ϱ_ref below this: a zero mode (symmetry) or, if not a symmetry, degenerate
SYMMETRY_TOL_MAX = 1e-3  # the largest zero_tolerance (the mesh check's tolerance: eigenvalues agree to no better)


def zero_tolerance(kkt: KKT) -> float:
    """|δ²B|·L/ϱ_ref below which a symmetry direction that satisfies the linearised constraints is a zero mode:
    ZERO_TOL, or 10·solver.tol for a looser tol (at most SYMMETRY_TOL_MAX). A symmetry of the continuous problem
    that the mesh breaks (the start point's slide on a closed curve of constant ϱ) keeps a second variation of
    the discretisation's size, and an exact one at the mesh check's interpolated (not solved) point one of that
    point's stationarity: 4e-5 … 8e-5 on the shipped zero-mode files at the draft preset (tol 1e-4), where a
    fixed 1e-6 counted the figure-eight's slide as an unstable direction."""
    tol = float(kkt.problem.solver["tol"])
    return min(max(ZERO_TOL, 10.0 * tol), SYMMETRY_TOL_MAX)


def _constraint_residuals(kkt: KKT, G: np.ndarray, JG: np.ndarray) -> np.ndarray:
    """|J_eq g|, each row scaled by its norm, relative to |g| (root mean square over the rows), of every column g
    of ``G`` (``JG``: J_eq G, already formed)."""
    J = kkt.jacobian
    scale_rows = np.sqrt(np.bincount(J.rows, J.values ** 2, minlength=J.shape[0]))
    res = JG / np.maximum(scale_rows, 1e-300)[:, None]
    return (np.linalg.norm(res, axis=0) / np.maximum(np.linalg.norm(G, axis=0), 1e-300)
            / math.sqrt(max(res.shape[0], 1)))


def _generators(kkt: KKT) -> tuple[np.ndarray, list[str]]:
    """The infinitesimal rigid motions and the shift s → s + ε (closed curves) as w-vectors (columns)."""
    rigid, names = _rigid_motions(kkt)
    if not kkt.closed:
        return rigid, names
    lay = kkt.layout
    nx, nu, N, d = lay.nx, lay.nu, lay.N, lay.d
    X, _, U, _ = lay.split_array(kkt.w)
    h = np.diff(kkt.mesh)
    nodes = X.reshape(nx, N, d + 1)
    tau = tuple(kkt.tau.tolist())
    dX = np.einsum("xkr,rq->xkq", nodes, fixed_basis(tau, tau, 1)) / h[None, :, None]
    dxe = nodes[:, -1, :] @ fixed_basis(tau, (1.0,), 1)[:, 0] / h[-1]
    Uk = U.reshape(nu, N, d)
    dU = (np.einsum("ukr,rq->ukq", Uk, fixed_basis(tau[1:], tau[1:], 1)) / h[None, :, None]
          if d > 1 else np.zeros_like(Uk))
    slide = lay.join_w(dX.reshape(nx, -1), dxe, dU.reshape(nu, -1), np.zeros(0))
    return np.column_stack([slide, rigid]), ["slide", *names]


def _rigid_motions(kkt: KKT) -> tuple[np.ndarray, list[str]]:
    """The infinitesimal rigid motions of the geometry (translations, rotations, a parallel frame's turn) as
    w-vectors (columns) and their names."""
    lay = kkt.layout
    X, xe, U, _ = lay.split_array(kkt.w)
    allx = np.concatenate([X, xe.reshape(-1, 1)], axis=1)
    motions = kkt.geometry.rigid_motions(kkt.problem, allx, U)
    cols = [lay.join_w(dx[:, :-1], dx[:, -1], np.asarray(du).reshape(lay.nu, -1), np.zeros(0))
            for _, dx, du in motions]
    return np.column_stack(cols), [name for name, _, _ in motions]


def gauged_rotations(kkt: KKT) -> np.ndarray:
    """The infinitesimal rotations that a closed curve's problem is invariant under and its gauge rows
    (T(0) = e₁; in 3-D also the rotation about e₁) fix, as w-vectors (columns); none for an open curve, whose end
    conditions fix them or leave them free (then a zero mode). Translations move no tangent: they do not enter the
    mass, modulo which the eigenvalues are taken (:attr:`ocp_elastica.banded._Banded.quotient`)."""
    if not kkt.closed:
        return np.zeros((kkt.w.size, 0))
    G, names = _rigid_motions(kkt)
    return G[:, [i for i, name in enumerate(names) if name.startswith("rotation")]]


def _symmetry_candidates(kkt: KKT) -> tuple:
    """The combinations of the symmetry generators (:func:`_generators`) that satisfy the linearised constraints:
    (an orthonormal basis Q of the generators' span, the generators' coefficients ``back`` of Q, the combinations
    as columns of coefficients of Q, the generators' names); no columns when none does (then no zero mode exists
    and no factorisation is needed to say so)."""
    G, names = _generators(kkt)
    # a generator that moves nothing is no direction (the rotation of a straight rod about its own line)
    norms = np.linalg.norm(G, axis=0)
    moving = norms > 1e-12 * max(float(np.max(norms, initial=0.0)), 1e-300)
    G, names = G[:, moving] / norms[moving], [name for name, keep in zip(names, moving) if keep]
    if not G.shape[1]:
        return np.zeros((G.shape[0], 0)), np.zeros((0, 0)), np.zeros((0, 0)), names
    # an orthonormal basis of their span (on a circle the slide is a rotation about its centre)
    u, sv, vt = np.linalg.svd(G, full_matrices=False)
    rank = int(np.sum(sv > 1e-8 * sv[0]))
    Q, back = u[:, :rank], vt[:rank].T / sv[:rank]  # G @ back = Q
    # combinations that satisfy the linearised constraints: smallest |Jg| on the unit sphere of the span
    R = np.column_stack([kkt.jacobian.matvec(Q[:, i]) for i in range(rank)])
    vals, vecs = np.linalg.eigh(R.T @ R)
    keep = np.flatnonzero(_constraint_residuals(kkt, Q @ vecs, R @ vecs) <= CONSTRAINT_TOL)  # J Q v = R v
    return Q, back, vecs[:, keep], names


LIKELY_ZERO = 10 * ZERO_TOL  # the unprojected candidates' smallest |Rayleigh quotient| below this: search first


def _unlikely_zero(space: "_Banded", candidates: tuple) -> bool:
    """Whether no combination of the symmetry ``candidates`` (:func:`_symmetry_candidates`) is likely a zero mode:
    the smallest |Rayleigh quotient| of the pencil (H, M) on their span, as w-vectors (not moved onto the
    constraints, so only an estimate) is above LIKELY_ZERO. It only chooses the order of the exact steps: the
    counts at ±ε first (no search when they agree), or the search first (where a symmetry likely is one)."""
    kkt = space.kkt
    Q, _, combos, _ = candidates
    X = Q @ combos
    yt = tangent_columns(kkt, space.iv, X)
    mass = np.einsum("kip,kij,kjq->pq", yt, space.iv.tangent_mass, yt)
    hess = X.T @ np.column_stack([kkt.hessian.matvec(X[:, i]) for i in range(X.shape[1])])
    try:
        q = _generalised(hess, mass)[0]
    except np.linalg.LinAlgError:  # a combination without a tangent variation: no estimate
        return False
    return bool(np.min(np.abs(q)) > LIKELY_ZERO)


ZERO_MODE_COSINE = 0.99  # a refined symmetry direction stays this close (M-cosine) to the generators' span


def _zero_modes(kkt: KKT, coordinates, forms, size: int, candidates: tuple | None = None, refine=None,
                tolerance: float | None = None) -> tuple[np.ndarray, list[dict]]:
    """The symmetry directions with a vanishing second variation, as columns in the coordinates of a reduced
    space (``coordinates``: w-vector → its coordinates on the constraints' null space; ``forms``: columns X →
    (XᵀHX, XᵀMX); ``size``: its dimension), and their descriptions. ``candidates``: those of
    :func:`_symmetry_candidates` when already found. ``refine``: columns X → (H + εM)⁻¹MX, one step of inverse
    iteration (ε = ZERO_TOL): a generator that the mesh only approximates (the slide, read off the polynomials'
    derivatives) is off the discrete zero mode by the discretisation, which puts its Rayleigh quotient far above
    the mode's eigenvalue (2e-3 against 6.5e-10 on the torus knot at 32 × 4); the step removes that, and a
    direction counts only while it stays within :data:`ZERO_MODE_COSINE` of the generators' span (so it cannot
    become another low eigenvector). ``tolerance``: the |δ²B|·L/ϱ_ref below which a direction is a zero mode
    (default :func:`zero_tolerance`)."""
    tolerance = zero_tolerance(kkt) if tolerance is None else tolerance
    Q, back, combos, names = _symmetry_candidates(kkt) if candidates is None else candidates
    if not combos.shape[1]:
        return np.zeros((size, 0)), []
    X = np.column_stack([coordinates(Q @ combos[:, i]) for i in range(combos.shape[1])])
    n = X.shape[1]
    if refine is None:
        Y = X
        hy, my = forms(X)
        mxx, mxy = my, my
    else:
        Y = refine(X)
        Y = Y / np.maximum(np.linalg.norm(Y, axis=0), 1e-300)
        hb, mb = forms(np.hstack([X, Y]))
        # the steps of several candidates may all turn to one mode: an M-orthonormal basis of what they span
        w, V = np.linalg.eigh(0.5 * (mb[n:, n:] + mb[n:, n:].T))
        keep = w > 1e-12 * max(float(w[-1]), 1e-300)
        T = V[:, keep] / np.sqrt(w[keep])
        Y, hy, my = Y @ T, T.T @ hb[n:, n:] @ T, np.eye(int(np.sum(keep)))
        mxx, mxy = mb[:n, :n], mb[:n, n:] @ T
    q, y = _generalised(hy, my)
    modes, out = [], []
    for i in range(len(q)):
        c = np.linalg.solve(mxx, mxy @ y[:, i])  # the M-projection of the direction onto the generators' span
        cosine = math.sqrt(max(float(c @ mxx @ c), 0.0) / max(float(y[:, i] @ my @ y[:, i]), 1e-300))
        if abs(q[i]) <= tolerance and cosine >= ZERO_MODE_COSINE:
            alpha = back @ combos @ c
            alpha /= np.max(np.abs(alpha))
            main = sorted(range(len(names)), key=lambda j: -abs(alpha[j]))
            what = ", ".join(f"{alpha[j]:+.3g}·{names[j]}" for j in main if abs(alpha[j]) > 1e-6)
            modes.append(Y @ y[:, i])
            out.append({"generator": what, "eigenvalue": float(q[i]) * kkt.stiffness / kkt.length})
    return (np.column_stack(modes) if modes else np.zeros((size, 0))), out
