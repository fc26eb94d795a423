"""The data of the second variation at a solution (Maddocks 1984: the Hessian of the Lagrangian H on the null
space of the constraint Jacobian J): the KKT point (w, λ) of the energy-minimisation NLP, its H and J (J split by
mesh interval), the least-squares multipliers from the block-banded normal equations J Jᵀ λ = −J∇f.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import inertia
from .curves import geometry_for
from .curves.modes import MINIMIZE
from .transcription import PointDerivatives
from .mesh import Mesh, halved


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

    ``hessian``: the full symmetric Hessian of the Lagrangian f + λᵀg (a position may repeat: its values sum);
    ``jacobian``: the equality rows of ∂g/∂w;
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
    jacobian_blocks: tuple | None = None  # (local, nextb, rest) of :func:`_jacobian_blocks`, when already split

    @property
    def closed(self) -> bool:
        return bool(self.problem.closed)


def energy_gradient(nlp: dict) -> ca.Function:
    """``grad_f(w, p)``: the gradient of the energy NLP's objective, built once per structure."""
    return ca.Function("grad_f", [nlp["x"], nlp["p"]], [ca.gradient(nlp["f"], nlp["x"])])


def solver_kkt(solver, refined: bool = False) -> "KKT | None":
    """:meth:`Solver.kkt <ocp_elastica.solve.Solver.kkt>`: the :class:`KKT` of the minimize-mode NLP of
    ``solver``'s problem and mesh at its last converged solution (None before one), a stationary solve's at its
    curve with the controls of its Euler–Lagrange equation. With ``refined``, the same NLP on the mesh with every
    interval halved at the solution interpolated onto it (its collocation polynomials at the new nodes, its
    controls at the new collocation points; no solve): the mesh check's point. The derivatives are evaluated by
    :class:`~ocp_elastica.transcription.PointDerivatives` (the transcription's one-interval Functions over the
    mesh, no NLP built; for a minimize solve on its own mesh the same Functions as its NLP's, equal to the bit and
    1.3× faster than :func:`kkt_point` on them), made once per Solver and kept in ``solver._energy_nlp`` for its
    re-solves."""
    raw = solver.warm_trajectory
    if raw is None:
        return None
    own = solver.geometry.mode.minimize  # the mode is valid either way: no re-validation
    problem = solver.problem if own else dataclasses.replace(
        solver.problem, solver=type(solver.problem.solver)({**solver.problem.solver, "mode": MINIMIZE.name}))
    energy = solver.geometry if own else geometry_for(problem)
    model = solver.model if own else energy.model(problem, solver.scale, solver.guess, (raw.start, raw.xe), None)
    if solver._energy_nlp is None:  # one structure per Solver: re-solves and sweeps reuse it (values are in p)
        solver._energy_nlp = {}
    built = solver._energy_nlp
    mesh = halved(solver.mesh) if refined else solver.mesh
    controls = solver.geometry.energy_controls(solver, raw, model)
    if "point" not in built:
        built["point"] = PointDerivatives(model, solver.scheme)
    derivatives = built["point"]
    if refined:
        grid = Mesh(mesh, solver.scheme)
        curve = dataclasses.replace(raw, U=controls)
        w = derivatives.layout(len(mesh) - 1).join_w(curve.states(grid.nodes, derivatives=0)[0], raw.xe,
                                                     curve.controls(grid.collocation_points), np.zeros(0))
        rho = solver.profile.evaluate(problem.length * grid.collocation_points)[0] / solver.scale.stiffness
    else:
        w, rho = solver.layout.join_w(raw.X, raw.xe, controls, np.zeros(0)), solver.rho_points
    p = np.concatenate([rho, model.boundary_params])
    rows, cols, values, n_g, grad, layout = derivatives.jacobian(mesh, w, p)
    return _kkt(rows, cols, values, n_g, grad, lambda lam: derivatives.hessian(mesh, w, p, lam), layout, w, model,
                solver.scheme, mesh, solver.scale, problem, solver.geometry)


def kkt_point(gradient: ca.Function, layout, derivatives: dict, w: np.ndarray, p: np.ndarray, model, scheme,
              mesh: np.ndarray, scale, problem, geometry) -> KKT:
    """The :class:`KKT` of the minimize-mode NLP (its objective's ``gradient`` from :func:`energy_gradient`, its
    exact ``derivatives`` from the transcription) at ``w`` with parameters ``p``; λ is the least-squares solution of
    ∇f + Jᵀλ = 0 (see :func:`_kkt`). The Jacobian from the transcription's unsorted
    :class:`~ocp_elastica.transcription.Triplets` where ``derivatives`` has them (distinct entries: the sorted
    sparse ``jac_g`` and its conversion to triplets took twice as long), else from ``jac_g``."""
    triplets = getattr(derivatives, "triplets", None)
    if triplets is not None:
        values = np.asarray(triplets.function(w, p)[1]).ravel()
        jac = Sparse(triplets.rows, triplets.cols, values, (triplets.function.size1_out(0), layout.n_w()))
    else:
        jac = Sparse.of(derivatives["jac_g"](w, p)[1])

    def hessian(lam: np.ndarray) -> tuple:
        h = Sparse.of(derivatives["hess_lag"](w, p, 1.0, lam))
        return h.rows, h.cols, h.values

    return _kkt(jac.rows, jac.cols, jac.values, jac.shape[0], np.asarray(gradient(w, p)).ravel(), hessian, layout,
                w, model, scheme, mesh, scale, problem, geometry)


@dataclass
class _Shape:
    """What :func:`_blocks` reads of a :class:`KKT`: the transcription's layout and number of path rows."""

    layout: object
    n_path: int


def _kkt(rows: np.ndarray, cols: np.ndarray, values: np.ndarray, n_g: int, grad: np.ndarray, hessian, layout,
         w: np.ndarray, model, scheme, mesh: np.ndarray, scale, problem, geometry) -> KKT:
    """The :class:`KKT` from the Jacobian of g (distinct entries at ``rows``, ``cols``; every row of g, the
    ``model.n_branch`` inequalities last; ``n_g`` rows), the objective's gradient and ``hessian(λ)`` → the
    triplets of the upper triangle of the Hessian of the Lagrangian (repeated positions summed). λ is the
    least-squares solution of ∇f + Jᵀλ = 0 over the equality rows: the normal equations J Jᵀ λ = −J∇f (and one
    step of refinement), whose matrix, rows in interval order, is block tridiagonal with the boundary rows as a
    border (:class:`_NormalEquations`); the products with J and Jᵀ by NumPy."""
    n_w = layout.n_w()
    n_eq = n_g - model.n_branch
    eq = rows < n_eq
    jacobian = Sparse(rows[eq], cols[eq], values[eq], (n_eq, n_w))
    blocks = _jacobian_blocks(_Shape(layout, model.n_path), jacobian)
    order = _interval_rows(layout, model.n_path, n_eq)
    position = np.empty(n_eq, dtype=int)
    position[order] = np.arange(n_eq)
    jac = Sparse(position[rows[eq]], cols[eq], values[eq], (n_eq, n_w))  # rows in interval order
    transposed = Sparse(jac.cols, jac.rows, jac.values, (n_w, n_eq))
    with inertia.one_blas_thread():
        normal = _NormalEquations(_Shape(layout, model.n_path), *blocks)
        lam = -normal.solve(jac.matvec(grad))
        lam -= normal.solve(jac.matvec(grad + transposed.matvec(lam)))
    residual = grad + transposed.matvec(lam)
    lam_rows = lam[position]
    hr, hc, hv = hessian(np.concatenate([lam_rows, np.zeros(model.n_branch)]))
    off = hr != hc  # repeated positions stay repeated: every use of the triplets sums them
    hess = Sparse(np.concatenate([hr, hc[off]]), np.concatenate([hc, hr[off]]), np.concatenate([hv, hv[off]]),
                  (n_w, n_w))
    return KKT(np.asarray(w, dtype=float).ravel(), lam_rows, hess, jacobian,
               float(np.linalg.norm(residual) / max(np.linalg.norm(grad), 1e-300)), layout, model.n_path,
               np.asarray(scheme.tau), np.asarray(mesh, dtype=float), scale.length, scale.stiffness, problem,
               geometry, blocks)


def _normal_matrix(shape, local: np.ndarray, nextb: np.ndarray, rest: Sparse) -> tuple:
    """J Jᵀ with the equality rows in interval order (:func:`_interval_rows`) as the blocks (D, E, F, G) of
    :func:`ocp_elastica.inertia.factorise`: interval k's rows (its defects, path and continuity rows) touch its
    own columns and x_0^(k+1) only, so they couple to the rows of intervals k ± 1 and of the boundary (the
    border)."""
    N, g, n_loc = local.shape
    nx = nextb.shape[1]
    n_dp = g - nx
    kc, lc = _local_columns(shape, rest.cols)
    inner = kc < N
    bint, bx = np.zeros((rest.shape[0], N, n_loc)), np.zeros((rest.shape[0], nx))
    np.add.at(bint, (rest.rows[inner], kc[inner], lc[inner]), rest.values[inner])
    np.add.at(bx, (rest.rows[~inner], lc[~inner]), rest.values[~inner])
    D = local @ np.swapaxes(local, 1, 2)
    D[:, n_dp:, n_dp:] += nextb @ np.swapaxes(nextb, 1, 2)
    E = np.zeros((N - 1, g, g))
    E[:, n_dp:, :] = nextb[:-1] @ np.swapaxes(local[1:, :, :nx], 1, 2)
    F = local @ np.transpose(bint, (1, 2, 0))
    F[:-1, n_dp:, :] += nextb[:-1] @ np.transpose(bint[:, 1:, :nx], (1, 2, 0))
    F[-1, n_dp:, :] += nextb[-1] @ bx.T
    flat = bint.reshape(len(bint), -1)
    G = flat @ flat.T + bx @ bx.T
    return D, E, F, G


def _interval_rows(layout, n_path: int, n_eq: int) -> np.ndarray:
    """The equality rows of the transcription interval by interval (each interval's defects, path rows and
    continuity row), then the boundary and gauge rows: the order in which J Jᵀ is block banded."""
    nx, N, d = layout.nx, layout.N, layout.d
    r_cont = nx * N * d
    r_path = r_cont + nx * N
    r_bound = r_path + n_path * N * d
    k = np.arange(N)[:, None]
    rows = np.hstack([k * nx * d + np.arange(nx * d), r_path + k * n_path * d + np.arange(n_path * d),
                      r_cont + k * nx + np.arange(nx)])
    return np.concatenate([rows.ravel(), np.arange(r_bound, n_eq)])


class _NormalEquations:
    """J Jᵀ (:func:`_normal_matrix`) factorised: each interval's defect and path rows (their block P_k = A_k A_kᵀ
    positive definite, coupled only to the continuity rows of intervals k and k − 1 and to the border) are
    eliminated first, interval by interval, which leaves a block-tridiagonal matrix of the continuity rows (nx ×
    nx blocks) with the border, factorised by :func:`ocp_elastica.inertia.factorise`: O(N) work on the small
    blocks instead of block cyclic reduction on the (nx + n_path)·d + nx ones."""

    def __init__(self, shape, local: np.ndarray, nextb: np.ndarray, rest: Sparse):
        D, E, F, G = _normal_matrix(shape, local, nextb, rest)
        N, g = D.shape[:2]
        p = g - nextb.shape[1]
        self.N, self.g, self.p = N, g, p
        self.inv = np.linalg.inv(D[:, :p, :p])
        self.W = E[:, p:, :p]  # interval k's continuity rows × interval k + 1's defect and path rows
        Q, Fp = D[:, :p, p:], F[:, :p]
        self.PQ, self.PF = self.inv @ Q, self.inv @ Fp
        self.PW = self.inv[1:] @ np.swapaxes(self.W, 1, 2)
        Wt = np.swapaxes(self.PW, 1, 2)
        S = D[:, p:, p:] - np.swapaxes(Q, 1, 2) @ self.PQ
        S[:-1] -= Wt @ np.swapaxes(self.W, 1, 2)
        C = E[:, p:, p:] - Wt @ Q[1:]
        Fc = F[:, p:] - np.swapaxes(Q, 1, 2) @ self.PF
        Fc[:-1] -= Wt @ Fp[1:]
        G = G - np.sum(np.swapaxes(Fp, 1, 2) @ self.PF, axis=0)
        self.Q, self.Fp = Q, Fp
        self.reduced = inertia.factorise(0.5 * (S + np.swapaxes(S, 1, 2)), C, Fc, 0.5 * (G + G.T), definite=True)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """(J Jᵀ)⁻¹ ``rhs`` (rows in interval order, the boundary rows last)."""
        N, g, p = self.N, self.g, self.p
        r = rhs[:N * g].reshape(N, g, 1)
        u = self.inv @ r[:, :p]
        rc = r[:, p:] - np.swapaxes(self.Q, 1, 2) @ u
        rc[:-1] -= self.W @ u[1:]
        rb = rhs[N * g:, None] - np.sum(np.swapaxes(self.Fp, 1, 2) @ u, axis=0)
        c, mu = inertia.solve(self.reduced, rc, rb)
        lp = u - self.PQ @ c - self.PF @ mu
        lp[1:] -= self.PW @ c[:-1]
        return np.concatenate([np.concatenate([lp, c], axis=1).ravel(), mu.ravel()])


def _blocks(kkt: KKT):
    """Sizes and offsets of the transcription's row and column blocks."""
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
    sizes = _blocks(kkt)
    k, local = _column_table(*sizes)
    if c.size and int(np.max(c)) >= len(k):  # past the controls (globals): computed
        return _column_formula(sizes, c)
    return k[c], local[c]


def _column_formula(sizes: tuple, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_local_columns` computed for every entry of ``c``."""
    nx, nu, N, d, _, _, _, _, c_xe, c_u, _, _ = sizes
    k = np.where(c < c_xe, (c // nx) // (d + 1), np.where(c < c_u, N, ((c - c_u) // max(nu, 1)) // d))
    local = np.where(c < c_xe, c - k * (d + 1) * nx, np.where(c < c_u, c - c_xe, nx * (d + 1) + (c - c_u) - k * d * nu))
    return k, local


@functools.lru_cache(maxsize=8)
def _column_table(*sizes) -> tuple:
    """(interval, local column) of every column of w up to the controls' last (:func:`_blocks`' ``sizes``):
    looked up by :func:`_local_columns` instead of computed for every entry (10⁵ of them on the 3-D saddle's
    halved mesh)."""
    nx, nu, N, d, _, _, _, _, c_xe, c_u, _, _ = sizes
    k, local = _column_formula(sizes, np.arange(c_u + nu * d * N))
    for a in (k, local):
        a.flags.writeable = False
    return k, local


@functools.lru_cache(maxsize=8)
def _row_table(nx, nu, N, d, npath, r_cont, r_path, r_bound, c_xe, c_u, n_dp, n_loc) -> tuple:
    """(interval, local row) of every dynamics row of g (defects, continuity, path rows: those before r_bound),
    as :func:`_jacobian_blocks` numbers them."""
    r = np.arange(r_bound)
    k = np.where(r < r_cont, r // (nx * d), np.where(r < r_path, (r - r_cont) // nx, ((r - r_path) // max(npath, 1)) // d))
    local = np.where(r < r_cont, r % (nx * d), np.where(r < r_path, n_dp + (r - r_cont) % nx,
                                                         nx * d + (r - r_path) - k * d * npath))
    for a in (k, local):
        a.flags.writeable = False
    return k, local


def _jacobian_blocks(kkt, J: Sparse) -> tuple[np.ndarray, np.ndarray, Sparse]:
    """The equality Jacobian ``J`` split by interval (``kkt``: a :class:`KKT` or :class:`_Shape`): ``local``
    [N, n_dp + nx, n_loc] (interval k's defect, path and continuity rows on its own columns), ``nextb``
    [N, nx, nx] (its continuity rows on x_0^(k+1), x(1) for the last) and the boundary and gauge rows, numbered
    from 0."""
    sizes = _blocks(kkt)
    nx, nu, N, d, npath, r_cont, r_path, r_bound, c_xe, c_u, n_dp, n_loc = sizes
    dyn = J.rows < r_bound
    r, c, v = J.rows[dyn], J.cols[dyn], J.values[dyn]
    k_row, l_row = (a[r] for a in _row_table(*sizes))
    k_col, l_col = _local_columns(kkt, c)
    nxt = (k_col == k_row + 1) & (l_col < nx)
    if np.any(~nxt & (k_col != k_row)):
        raise ValueError("the Jacobian does not have the transcription's interval structure")
    own = ~nxt
    local = np.zeros(N * (n_dp + nx) * n_loc)
    local[(k_row[own] * (n_dp + nx) + l_row[own]) * n_loc + l_col[own]] = v[own]  # the triplets are distinct entries
    local = local.reshape(N, n_dp + nx, n_loc)
    nextb = np.zeros((N, nx, nx))
    nextb[k_row[nxt], l_row[nxt] - n_dp, l_col[nxt]] = v[nxt]
    rest = Sparse(J.rows[~dyn] - r_bound, J.cols[~dyn], J.values[~dyn], (int(J.shape[0] - r_bound), J.shape[1]))
    return local, nextb, rest
