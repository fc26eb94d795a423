"""Stability index of a solution: the second variation of the bending energy under the problem's constraints.

The curve's variations are those of the ``minimize`` transcription (the NLP whose objective is the energy B):
node states, end state and controls, subject to the collocation defects, continuity, path rows, boundary
conditions and gauge (the branch inequalities are inactive). At a KKT point (w, λ) of that NLP the second
variation is the Hessian of the Lagrangian H = ∇²(f + λᵀg) on the null space of the equality Jacobian J;
its number of negative eigenvalues is the index (Maddocks 1984; for a non-singular KKT matrix it equals the
number of negative eigenvalues of [[H, Jᵀ], [J, 0]] minus the number of constraints). A ``stationary``
solution is analysed in the same NLP at the same curve, its multipliers fitted by least squares.

Null space: every interval's defects (and path rows) determine its states and part of its controls from its
start state; what they leave free (ν_k, from an SVD of the interval's block) and the start state x(0)
parametrise the solutions of the linearised dynamics, swept forward interval by interval; the few boundary
and gauge rows are then eliminated with pivots. Eigenvalues are those of the pencil (Zᵀ H Z, Zᵀ M Z) with
M the mass matrix of the tangent's variation: directions are normalised to (1/L)∫₀ᴸ |δT|² ds = 1, so the
eigenvalues are second variations δ²B in energy units. Continuous symmetries that the gauges leave free (the
start point sliding along a closed curve of constant ϱ, a rotation about an axis the end conditions leave
free) are found among the generators of rigid motions and of the shift s → s + ε: a combination that satisfies
the linearised constraints and has a vanishing Rayleigh quotient is a zero mode; the index is counted on the
M-orthogonal complement of the zero modes.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .collocation import lagrange_basis

CONSTRAINT_TOL = 1e-4  # a symmetry generator satisfies the linearised constraints to this (relative) accuracy
ZERO_TOL = 1e-6  # |eigenvalue| · L / ϱ_ref below this: a zero mode (symmetry) or, if not a symmetry, degenerate
MESH_TOL = 1e-3  # smallest eigenvalues on the solution and refined meshes agree to this, relative to max(|λ|, ϱ_ref/L)
REPORTED = 5  # eigenvalues reported


@dataclass
class Sparse:
    """A sparse matrix as triplets (rows, cols, values) of the given shape."""

    rows: np.ndarray
    cols: np.ndarray
    values: np.ndarray
    shape: tuple[int, int]

    @classmethod
    def of(cls, m: ca.DM) -> "Sparse":
        r, c = m.sparsity().get_triplet()
        return cls(np.asarray(r, dtype=int), np.asarray(c, dtype=int), np.asarray(m.nonzeros(), dtype=float),
                   m.shape)

    def matvec(self, x: np.ndarray) -> np.ndarray:
        return np.bincount(self.rows, self.values * x[self.cols], minlength=self.shape[0])


@dataclass
class KKT:
    """The energy-minimisation NLP at a solution (scaled variables: σ = s/L, γ̂ = γ/L, B̂ = B·L/ϱ_ref).

    ``hessian``: the full symmetric Hessian of the Lagrangian f + λᵀg; ``jacobian``: the equality rows of ∂g/∂w;
    ``lam``: their multipliers; ``stationarity``: |∇f + Jᵀλ| / |∇f| (0 up to Ipopt's tolerance in minimize
    mode; the discretisation's consistency for a stationary solution). ``layout``, ``n_path``, ``tau``,
    ``mesh`` locate the blocks of w; ``length``, ``stiffness`` the scales; ``tangent`` the state rows of T."""

    w: np.ndarray
    lam: np.ndarray
    hessian: Sparse
    jacobian: Sparse
    stationarity: float
    layout: object
    n_path: int
    tau: np.ndarray
    mesh: np.ndarray
    length: float
    stiffness: float
    problem: object
    geometry: object

    @property
    def closed(self) -> bool:
        return bool(self.problem.closed)


def energy_gradient(nlp: dict) -> ca.Function:
    """``grad_f(w, p)``: the gradient of the energy NLP's objective, built once per structure."""
    return ca.Function("grad_f", [nlp["x"], nlp["p"]], [ca.gradient(nlp["f"], nlp["x"])])


def kkt_point(gradient: ca.Function, layout, derivatives: dict, w: np.ndarray, p: np.ndarray, model, scheme,
              mesh: np.ndarray, scale, problem, geometry) -> KKT:
    """The :class:`KKT` of the minimize-mode NLP (its objective's ``gradient`` from :func:`energy_gradient`, its
    exact ``derivatives`` from the transcription) at ``w`` with parameters ``p``; λ is the least-squares solution of ∇f + Jᵀλ = 0 (normal equations by sparse
    Cholesky, one step of refinement)."""
    _, jac = derivatives["jac_g"](w, p)
    n_eq = jac.shape[0] - model.n_branch
    jeq = jac[:n_eq, :]
    grad = gradient(w, p)
    normal = ca.mtimes(jeq, jeq.T)
    lam = -ca.solve(normal, ca.mtimes(jeq, grad), "csparsecholesky")
    residual = grad + ca.mtimes(jeq.T, lam)
    lam -= ca.solve(normal, ca.mtimes(jeq, residual), "csparsecholesky")
    residual = np.asarray(grad + ca.mtimes(jeq.T, lam)).ravel()
    lam_full = ca.vertcat(lam, ca.DM.zeros(model.n_branch))
    upper = Sparse.of(derivatives["hess_lag"](w, p, 1.0, lam_full))
    off = upper.rows != upper.cols
    hessian = Sparse(np.concatenate([upper.rows, upper.cols[off]]), np.concatenate([upper.cols, upper.rows[off]]),
                     np.concatenate([upper.values, upper.values[off]]), upper.shape)
    return KKT(np.asarray(w, dtype=float).ravel(), np.asarray(lam).ravel(), hessian, Sparse.of(jeq),
               float(np.linalg.norm(residual) / max(np.linalg.norm(np.asarray(grad)), 1e-300)), layout,
               model.n_path, np.asarray(scheme.tau), np.asarray(mesh, dtype=float), scale.length, scale.stiffness,
               problem, geometry)


# ----------------------------------------------------------------------------- the reduced second variation
@dataclass
class _Reduced:
    hessian: np.ndarray  # Zᵀ H Z on the null space (free coordinates after eliminating the boundary rows)
    mass: np.ndarray  # Zᵀ M Z
    coordinates: object  # w-vector → reduced coordinates (least squares through the dynamics)
    constraint_residual: object  # w-vector → |J_eq g| relative to the size of its rows


def _blocks(kkt: KKT):
    """Per-interval dense blocks of the dynamics rows (defects, path, continuity) of J."""
    lay = kkt.layout
    nx, nu, N, d, npath = lay.nx, lay.nu, lay.N, lay.d, kkt.n_path
    r_cont = nx * N * d
    r_path = r_cont + nx * N
    r_bound = r_path + npath * N * d
    c_xe = nx * lay.n_nodes
    c_u = c_xe + nx
    n_dp = (nx + npath) * d
    n_loc = nx * (d + 1) + nu * d
    return nx, nu, N, d, npath, r_cont, r_path, r_bound, c_xe, c_u, n_dp, n_loc


def _local_columns(kkt: KKT, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(interval, local column) of the w-columns ``c``; the end state x(1) has interval N, local column 0…nx−1."""
    nx, nu, N, d, _, _, _, _, c_xe, c_u, _, _ = _blocks(kkt)
    k = np.where(c < c_xe, (c // nx) // (d + 1), np.where(c < c_u, N, ((c - c_u) // max(nu, 1)) // d))
    local = np.where(c < c_xe, c - k * (d + 1) * nx, np.where(c < c_u, c - c_xe, nx * (d + 1) + (c - c_u) - k * d * nu))
    return k, local


def _reduce(kkt: KKT) -> _Reduced:
    nx, nu, N, d, npath, r_cont, r_path, r_bound, c_xe, c_u, n_dp, n_loc = _blocks(kkt)
    J = kkt.jacobian
    # ---- the dynamics rows, interval by interval: [defects; path; continuity] × [x_0^k, nodes 1…d, U_k]
    dyn = J.rows < r_bound
    r, c, v = J.rows[dyn], J.cols[dyn], J.values[dyn]
    k_row = np.where(r < r_cont, r // (nx * d), np.where(r < r_path, (r - r_cont) // nx,
                                                           ((r - r_path) // max(npath, 1)) // d))
    l_row = np.where(r < r_cont, r % (nx * d), np.where(r < r_path, n_dp + (r - r_cont) % nx,
                                                         nx * d + (r - r_path) - k_row * d * npath))
    k_col, l_col = _local_columns(kkt, c)
    nxt = (k_col == k_row + 1) & (l_col < nx)
    if np.any(~nxt & (k_col != k_row)):
        raise ValueError("the Jacobian does not have the transcription's interval structure")
    local = np.zeros((N, n_dp + nx, n_loc))
    np.add.at(local, (k_row[~nxt], l_row[~nxt], l_col[~nxt]), v[~nxt])
    nextb = np.zeros((N, nx, nx))
    np.add.at(nextb, (k_row[nxt], l_row[nxt] - n_dp, l_col[nxt]), v[nxt])
    A, B = local[:, :n_dp, nx:], local[:, :n_dp, :nx]
    u_s, s_s, vt = np.linalg.svd(A)
    if np.min(s_s) <= 1e-13 * np.max(s_s):
        raise ValueError("an interval's collocation block is singular")
    pinv = np.einsum("kji,kj,klj->kil", vt[:, :n_dp, :], 1.0 / s_s, u_s)
    null = np.transpose(vt[:, n_dp:, :], (0, 2, 1))  # (N, m, q): what the interval's rows leave free
    q = null.shape[2]
    particular = -pinv @ B
    nF = nx + N * q
    Z = np.zeros((N, n_loc, nF))
    phi = np.zeros((nx, nF))
    phi[:, :nx] = np.eye(nx)
    for k in range(N):
        used = nx + (k + 1) * q
        Z[k, :nx, :used] = phi[:, :used]
        Z[k, nx:, :used] = particular[k] @ phi[:, :used]
        Z[k, nx:, nx + k * q:used] += null[k]
        phi = np.zeros((nx, nF))
        phi[:, :used] = -np.linalg.solve(nextb[k], local[k, n_dp:] @ Z[k, :, :used])
    z_end = phi
    flat = Z.reshape(N * n_loc, nF)

    def rows_of(cols: np.ndarray) -> np.ndarray:
        kk, ll = _local_columns(kkt, cols)
        out = np.empty((len(cols), nF))
        end = kk == N
        out[~end] = flat[kk[~end] * n_loc + ll[~end]]
        out[end] = z_end[ll[end]]
        return out

    # ---- the boundary and gauge rows on the free coordinates, eliminated with pivots
    rest = ~dyn
    C = np.zeros((int(J.shape[0] - r_bound), nF))
    np.add.at(C, J.rows[rest] - r_bound, J.values[rest][:, None] * rows_of(J.cols[rest]))
    basic, free, K = _pivots(C)
    # ---- Hessian: per-interval blocks (+ the few entries that couple x(1) with anything)
    H = kkt.hessian
    kr, lr = _local_columns(kkt, H.rows)
    kc, lc = _local_columns(kkt, H.cols)
    same = (kr == kc) & (kr < N)
    Hloc = np.zeros((N, n_loc, n_loc))
    np.add.at(Hloc, (kr[same], lr[same], lc[same]), H.values[same])
    used = nx + (np.arange(N) + 1) * q
    hess = _sandwich(Hloc, Z, used)
    if np.any(~same):
        hess += rows_of(H.rows[~same]).T @ (H.values[~same][:, None] * rows_of(H.cols[~same]))
    # ---- mass matrix of δT over each interval's state polynomial (exact Gauss–Legendre quadrature)
    x, wq = np.polynomial.legendre.leggauss(d + 1)
    basis = lagrange_basis(kkt.tau, 0.5 * (x + 1.0))
    m_ref = basis @ np.diag(0.5 * wq) @ basis.T
    Mloc = np.zeros((N, n_loc, n_loc))
    h = np.diff(kkt.mesh)
    for i in kkt.geometry.tangent_states:
        idx = np.arange(d + 1) * nx + i
        Mloc[:, idx[:, None], idx[None, :]] += h[:, None, None] * m_ref[None]
    mass = _sandwich(Mloc, Z, used)
    hess, mass = (_eliminate(0.5 * (m + m.T), basic, free, K) for m in (hess, mass))
    # ---- coordinates of a w-vector and its violation of the linearised constraints
    lay = kkt.layout

    def coordinates(g: np.ndarray) -> np.ndarray:
        X, xe, U, _ = (np.asarray(b) for b in lay.split_w(ca.DM(g)))
        nodes = X.reshape(nx, N, d + 1)
        y = np.concatenate([nodes[:, :, 1:].transpose(1, 2, 0).reshape(N, nx * d),
                            U.reshape(nu, N, d).transpose(1, 2, 0).reshape(N, nu * d)], axis=1)
        f = np.concatenate([nodes[:, 0, 0], np.einsum("kmq,km->kq", null, y).ravel()])
        return f[free]

    scale_rows = np.sqrt(np.bincount(J.rows, J.values ** 2, minlength=J.shape[0]))

    def constraint_residual(g: np.ndarray) -> float:
        res = J.matvec(g) / np.maximum(scale_rows, 1e-300)
        return float(np.linalg.norm(res) / max(np.linalg.norm(g), 1e-300) / math.sqrt(max(len(res), 1)))

    return _Reduced(hess, mass, coordinates, constraint_residual)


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


# ----------------------------------------------------------------------------- symmetries
def _generators(kkt: KKT) -> tuple[np.ndarray, list[str]]:
    """The infinitesimal rigid motions and the shift s → s + ε (closed curves) as w-vectors (columns)."""
    lay = kkt.layout
    nx, nu, N, d = lay.nx, lay.nu, lay.N, lay.d
    X, xe, U, _ = (np.asarray(b) for b in lay.split_w(ca.DM(kkt.w)))
    xe = xe.ravel()
    h = np.diff(kkt.mesh)
    nodes = X.reshape(nx, N, d + 1)
    dX = np.einsum("xkr,rq->xkq", nodes, lagrange_basis(kkt.tau, kkt.tau, 1)) / h[None, :, None]
    dxe = nodes[:, -1, :] @ lagrange_basis(kkt.tau, [1.0], 1)[:, 0] / h[-1]
    Uk = U.reshape(nu, N, d)
    dU = (np.einsum("ukr,rq->ukq", Uk, lagrange_basis(kkt.tau[1:], kkt.tau[1:], 1)) / h[None, :, None]
          if d > 1 else np.zeros_like(Uk))
    cols, names = [], []

    def add(name, x, e, u):
        cols.append(lay.join_w(np.asarray(x).reshape(nx, -1), e, np.asarray(u).reshape(nu, -1), np.zeros(0)))
        names.append(name)

    if kkt.closed:
        add("slide", dX.reshape(nx, -1), dxe, dU.reshape(nu, -1))
    allx = np.concatenate([X, xe[:, None]], axis=1)
    for name, dx, du in kkt.geometry.rigid_motions(kkt.problem, allx, U):
        add(name, dx[:, :-1], dx[:, -1], du)
    return np.column_stack(cols), names


def _zero_modes(kkt: KKT, red: _Reduced) -> tuple[np.ndarray, list[dict]]:
    """Reduced coordinates of the symmetry directions (columns) and their descriptions."""
    G, names = _generators(kkt)
    G = G / np.linalg.norm(G, axis=0)
    # an orthonormal basis of their span (on a circle the slide is a rotation about its centre)
    u, sv, vt = np.linalg.svd(G, full_matrices=False)
    rank = int(np.sum(sv > 1e-8 * sv[0]))
    Q, back = u[:, :rank], vt[:rank].T / sv[:rank]  # G @ back = Q
    # combinations that satisfy the linearised constraints: smallest |Jg| on the unit sphere of the span
    R = np.column_stack([kkt.jacobian.matvec(Q[:, i]) for i in range(rank)])
    vals, vecs = np.linalg.eigh(R.T @ R)
    keep = [i for i in range(len(vals)) if red.constraint_residual(Q @ vecs[:, i]) <= CONSTRAINT_TOL]
    if not keep:
        return np.zeros((red.hessian.shape[0], 0)), []
    combos = vecs[:, keep]
    X = np.column_stack([red.coordinates(Q @ combos[:, i]) for i in range(combos.shape[1])])
    q, y = _generalised(X.T @ red.hessian @ X, X.T @ red.mass @ X)
    modes, out = [], []
    for i in range(len(q)):
        if abs(q[i]) <= ZERO_TOL:
            alpha = back @ combos @ y[:, i]
            alpha /= np.max(np.abs(alpha))
            main = sorted(range(len(names)), key=lambda j: -abs(alpha[j]))
            what = ", ".join(f"{alpha[j]:+.3g}·{names[j]}" for j in main if abs(alpha[j]) > 1e-6)
            modes.append(X @ y[:, i])
            out.append({"generator": what, "eigenvalue": float(q[i]) * kkt.stiffness / kkt.length})
    return (np.column_stack(modes) if modes else np.zeros((red.hessian.shape[0], 0))), out


def _generalised(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and B-orthonormal eigenvectors of the symmetric pencil (A, B), B positive
    definite."""
    L = np.linalg.cholesky(0.5 * (B + B.T))
    Li = np.linalg.inv(L)
    vals, vecs = np.linalg.eigh(Li @ (0.5 * (A + A.T)) @ Li.T)
    return vals, Li.T @ vecs


def analyse(kkt: KKT) -> dict:
    """The index, the smallest eigenvalues (energy units, directions with (1/L)∫|δT|² ds = 1) and the zero
    modes of the second variation at ``kkt``."""
    red = _reduce(kkt)
    modes, zero = _zero_modes(kkt, red)
    H, M = red.hessian, red.mass
    if modes.shape[1]:
        basic, free, K = _pivots((M @ modes).T)
        H, M = _eliminate(H, basic, free, K), _eliminate(M, basic, free, K)
    L = np.linalg.cholesky(M)
    Li = np.linalg.inv(L)
    vals = np.linalg.eigvalsh(Li @ H @ Li.T)
    index = int(np.sum(vals < -ZERO_TOL))
    degenerate = int(np.sum(np.abs(vals) <= ZERO_TOL))
    unit = kkt.stiffness / kkt.length
    return {"index": index, "eigenvalues": (vals[:REPORTED] * unit).tolist(), "zero_modes": zero,
            "degenerate": degenerate, "dimension": int(len(vals) + len(zero)),
            "stationarity": kkt.stationarity, "intervals": int(kkt.layout.N)}


def report(solver, refined=None) -> dict | None:
    """``Solution.stability`` of ``solver``'s last solution: :func:`analyse` on its mesh and on ``refined`` (a
    solved Solver of the same problem on a finer mesh; default: every interval halved, warm-started), compared.
    None when the solve did not converge."""
    t0 = time.perf_counter()
    kkt = solver.kkt()
    if kkt is None:
        return None
    try:
        main = analyse(kkt)
    except (ValueError, IndexError, np.linalg.LinAlgError) as exc:
        return {"index": None, "stable": None, "eigenvalues": [], "zero_modes": [], "mesh_check": None,
                "message": f"not computed: {exc}", "seconds": time.perf_counter() - t0}
    if refined is None:
        from .refinement import halved
        from .solve import Solver

        refined = Solver(solver.problem, halved(solver.mesh), start=solver)
        refined.solve()
    fine_kkt = refined.kkt()
    fine = None
    if fine_kkt is not None:
        try:
            fine = analyse(fine_kkt)
        except (ValueError, IndexError, np.linalg.LinAlgError):
            fine = None
    unit = kkt.stiffness / kkt.length
    check = None
    if fine is not None:
        n = min(3, len(main["eigenvalues"]), len(fine["eigenvalues"]))
        a, b = np.array(main["eigenvalues"][:n]), np.array(fine["eigenvalues"][:n])
        diff = float(np.max(np.abs(a - b) / np.maximum(np.maximum(np.abs(a), np.abs(b)), unit))) if n else 0.0
        agree = (main["index"] == fine["index"] and len(main["zero_modes"]) == len(fine["zero_modes"])
                 and diff <= MESH_TOL)
        check = {"intervals": fine["intervals"], "index": fine["index"], "eigenvalues": fine["eigenvalues"],
                 "zero_modes": len(fine["zero_modes"]), "difference": diff, "tolerance": MESH_TOL,
                 "converged": bool(agree)}
    # undecided when the index is not mesh-converged or a zero eigenvalue is not explained by a symmetry
    stable = None
    if check is not None and check["converged"]:
        stable = False if main["index"] > 0 else (True if main["degenerate"] == 0 else None)
    return {**main, "stable": stable, "mesh_check": check,
            "normalisation": "(1/L)∫₀ᴸ|δT|² ds = 1; eigenvalues = δ²B in energy units",
            "seconds": time.perf_counter() - t0}


def saddle_warning(mode: str, stability: dict | None) -> str:
    """The text appended to the message of a ``minimize`` result with index > 0 (else "")."""
    if mode != "minimize" or not stability or not stability.get("index"):
        return ""
    return (f"; WARNING: index {stability['index']}: not a minimum but a saddle of the energy that Ipopt stopped "
            "at (a lower-energy curve exists nearby under the same constraints); try another initial guess or "
            "perturb this one")


def summary(stability: dict | None) -> str:
    """One line for the command line's summary."""
    if stability is None:
        return "not computed (solver.stability = false, or the solve did not converge)"
    if stability.get("index") is None:
        return stability.get("message", "not computed")
    what = {True: "stable", False: "UNSTABLE", None: "stability undecided"}[stability["stable"]]
    zero = stability["zero_modes"]
    check = stability["mesh_check"]
    mesh = ("no mesh check" if check is None else
            f"same on {check['intervals']} intervals (eigenvalues agree to {check['difference']:.1e})"
            if check["converged"] else f"NOT mesh-converged: index {check['index']} on {check['intervals']} intervals")
    eig = ", ".join(f"{v:.6g}" for v in stability["eigenvalues"][:3])
    return (f"index {stability['index']} ({what}); smallest δ²B {eig}; {len(zero)} zero mode(s)"
            + (f" ({'; '.join(z['generator'] for z in zero)})" if zero else "") + f"; {mesh}; "
            f"{stability['seconds']:.2f} s")
