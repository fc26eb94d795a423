"""Direct collocation of a :class:`~ocp_elastica.models.Model` into one sparse NLP.

Variables: the states at the d+1 nodes of each of N intervals (of any lengths: the mesh is a list of
edges in [0, 1]), the end state, the controls at the collocation points and, per interval, a copy of the
model's global constants. Constraints: collocation defects, continuity between intervals, the model's
boundary conditions, equal copies of the globals. Parameters: ϱ̂ at the collocation points and the
boundary values, so a solver built once serves every problem of the same structure.
The per-interval equations are one CasADi Function mapped over the intervals; because every input of the
map is per-interval (the globals too, copied and linked by equality rows), CasADi's derivatives of the MX
graph stay mapped and the NLP is built without expanding it to one large SX graph.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .collocation import Scheme
from .models import Model


@dataclass
class Layout:
    """Where each block lives in the NLP vectors (all counts for N intervals of degree d)."""

    nx: int
    nu: int
    ng: int
    N: int
    d: int
    n_path: int = 0

    @property
    def n_nodes(self) -> int:
        return self.N * (self.d + 1)

    @property
    def n_points(self) -> int:
        return self.N * self.d

    def split_w(self, w) -> tuple:
        """(X nodes [nx × N(d+1)], X_end [nx], U [nu × Nd], G [ng × N], the globals' per-interval copies)
        from the variable vector ``w``."""
        i = 0
        X = ca.reshape(w[i:i + self.nx * self.n_nodes], self.nx, self.n_nodes); i += self.nx * self.n_nodes
        xe = w[i:i + self.nx]; i += self.nx
        U = ca.reshape(w[i:i + self.nu * self.n_points], self.nu, self.n_points); i += self.nu * self.n_points
        G = ca.reshape(w[i:i + self.ng * self.N], self.ng, self.N)
        return X, xe, U, G

    def split_array(self, w: np.ndarray) -> tuple[np.ndarray, ...]:
        """:meth:`split_w` of a NumPy vector (no CasADi on the way)."""
        sizes = np.cumsum([self.nx * self.n_nodes, self.nx, self.nu * self.n_points])
        X, xe, U, G = np.split(np.asarray(w, dtype=float), sizes)
        return (X.reshape(self.nx, self.n_nodes, order="F"), xe, U.reshape(self.nu, self.n_points, order="F"),
                G.reshape(self.ng, self.N, order="F"))

    def join_w(self, X: np.ndarray, xe: np.ndarray, U: np.ndarray, G: np.ndarray) -> np.ndarray:
        """The variable vector from node states, end state, controls and the globals' values [ng]."""
        return np.concatenate([np.asarray(X).ravel(order="F"), np.ravel(xe), np.asarray(U).ravel(order="F"),
                               np.tile(np.ravel(G), self.N)])

    def n_w(self) -> int:
        return self.nx * (self.n_nodes + 1) + self.nu * self.n_points + self.ng * self.N

    def interior_columns(self) -> np.ndarray:
        """[N × (nx + nu)·d] the columns of w private to each interval: its states at the collocation points
        (nodes 1 … d) and its controls."""
        k = np.arange(self.N)[:, None]
        nodes = self.nx * (self.d + 1) * k + self.nx + np.arange(self.nx * self.d)
        controls = self.nx * (self.n_nodes + 1) + self.nu * self.d * k + np.arange(self.nu * self.d)
        return np.hstack([nodes, controls])

    def interior_rows(self) -> np.ndarray:
        """[N × (nx + n_path)·d] the rows of g that involve one interval only: its collocation defects and its
        path rows."""
        k = np.arange(self.N)[:, None]
        defects = self.nx * self.d * k + np.arange(self.nx * self.d)
        paths = self.nx * (self.n_points + self.N) + self.n_path * self.d * k + np.arange(self.n_path * self.d)
        return np.hstack([defects, paths])

    def interval_columns(self) -> np.ndarray:
        """[N × (nx + ng)] the columns of each interval's mesh-point state (node 0) and its copy of the globals,
        the interval's unknowns that other rows of g share."""
        k = np.arange(self.N)[:, None]
        start = self.nx * (self.d + 1) * k + np.arange(self.nx)
        globals_ = self.nx * (self.n_nodes + 1) + self.nu * self.n_points + self.ng * k + np.arange(self.ng)
        return np.hstack([start, globals_])

    def continuity_slice(self) -> slice:
        """Rows of g holding the continuity constraints (interval k+1 start − interval k end), k = 0..N−1."""
        start = self.nx * self.n_points
        return slice(start, start + self.nx * self.N)


def transcribe(model: Model, scheme: Scheme, mesh: np.ndarray,
               minimize: bool) -> tuple[dict, Layout, ca.Function, dict[str, ca.Function]]:
    """The NLP ``{x, p, f, g}`` (MX) of ``model`` on the mesh with edges ``mesh`` (0 = σ₀ < … < σ_N = 1), its
    layout, the Function ``energy(w, p)`` (the scaled bending energy by the scheme's quadrature, in both
    modes) and the NLP's exact derivatives ``{"jac_g", "hess_lag"}`` for ``nlpsol`` (see :func:`_derivatives`).
    All rows of g are equalities (= 0) except the last ``model.n_branch`` (≥ 0)."""
    mesh = np.asarray(mesh, dtype=float)
    N = len(mesh) - 1
    lay = Layout(model.nx, model.nu, model.ng, N, scheme.degree, model.n_path)
    d = scheme.degree
    # one interval: defects, end state and cost
    Xk = ca.SX.sym("Xk", model.nx, d + 1)
    Uk = ca.SX.sym("Uk", model.nu, d)
    Rk = ca.SX.sym("Rk", 1, d)
    h = ca.SX.sym("h")
    G = ca.SX.sym("G", model.ng)
    slopes = ca.mtimes(Xk, ca.DM(scheme.C))
    dynamics, costs, path_block, symmetries = _at_points(model, d)(Xk[:, 1:], Uk, Rk, ca.repmat(G, 1, d))
    cost, symmetry = 0, 0
    for j in range(d):
        cost += h * scheme.B[j] * costs[0, j]
        if model.symmetry_integral is not None:
            symmetry += h * scheme.B[j] * symmetries[0, j]
    outputs = [h * dynamics - slopes, ca.mtimes(Xk, ca.DM(scheme.D)), cost, path_block, symmetry]
    interval = ca.Function("interval", [Xk, Uk, Rk, h, G], outputs)
    mapped = interval.map(N, "serial")

    w = ca.MX.sym("w", lay.n_w())
    X, xe, U, Gv = lay.split_w(w)
    R = ca.MX.sym("rho", 1, lay.n_points)
    pb = ca.MX.sym("pb", model.n_boundary_params)
    H = ca.DM(np.diff(mesh)).T
    defect, ends, costs, path, symmetry_k = mapped(X, U, R, H, Gv)
    starts = ca.horzcat(X[:, (d + 1)::(d + 1)], xe)
    G0 = Gv[:, 0]
    end_rows = _end_rows(model)
    boundary, branch = ca.Function("end_rows", *end_rows)(X[:, 0], xe, G0, pb)
    g = ca.vertcat(ca.vec(defect), ca.vec(starts - ends), ca.vec(path), boundary, ca.vec(Gv[:, 1:] - Gv[:, :-1]))
    if model.symmetry_integral is not None:
        g = ca.vertcat(g, ca.sum2(symmetry_k))
    if model.n_branch:
        g = ca.vertcat(g, branch)
    energy = ca.sum2(costs)
    f = energy if minimize else ca.MX(0)
    p = ca.vertcat(ca.vec(R), pb)
    nlp = {"x": w, "p": p, "f": f, "g": g}
    local = {"z": ca.vertcat(ca.vec(Xk), ca.vec(Uk), G), "args": [Xk, Uk, Rk, h, G],
             "c": ca.vertcat(ca.vec(outputs[0]), -outputs[1], ca.vec(path_block),
                             *([outputs[4]] if model.symmetry_integral is not None else [])),
             "cost": cost if minimize else ca.SX(0), "ends": end_rows}
    derivatives = _derivatives(model, lay, nlp, local, (X, U, R, H, Gv))
    return nlp, lay, ca.Function("energy", [w, p], [energy]), derivatives


def _end_rows(model: Model) -> tuple[list[ca.SX], list[ca.SX]]:
    """The model's boundary and branch rows on SX symbols: ([x(0), x(1), G₀, pb], [boundary, branch]). The NLP
    calls them as one Function on its MX variables (one node instead of a few MX operations per row, the same
    arithmetic); the derivatives differentiate the SX rows."""
    x0, x1 = ca.SX.sym("x0", model.nx), ca.SX.sym("x1", model.nx)
    g0, pb = ca.SX.sym("g0", model.ng), ca.SX.sym("pb", model.n_boundary_params)
    branch = model.branch(x0, x1, g0, pb) if model.n_branch else ca.SX(0, 1)
    return [x0, x1, g0, pb], [model.boundary(x0, x1, g0, pb), branch]


def _at_points(model: Model, d: int) -> ca.Function:
    """The model at one collocation point (x, u, ϱ̂, G) → (dynamics, cost, path rows, symmetry integrand), mapped
    over the d points of an interval: called on SX it inlines the same expressions as d separate evaluations,
    at a fifth of the Python-side graph building."""
    x, u, rho, G = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu), ca.SX.sym("rho"), ca.SX.sym("G", model.ng)
    outputs = [model.dynamics(x, u, rho, G), model.cost(x, u, rho, G),
               model.path(x, u, rho, G) if model.n_path else ca.SX(0, 1),
               model.symmetry_integral(x) if model.symmetry_integral is not None else ca.SX(1, 1)]
    return ca.Function("at_point", [x, u, rho, G], outputs).map(d)


def _derivatives(model: Model, lay: Layout, nlp: dict, local: dict, blocks: tuple) -> "Derivatives":
    """Exact Jacobian of g and Hessian of the Lagrangian σf + λᵀg, assembled from per-interval blocks.

    Every row of g belongs to one interval (its defects, path rows, −end in the continuity row, its share of
    the symmetry integral) or to the few boundary and branch rows of (x(0), x(1), G₀); every interval's variables
    z_k = (X_k, U_k, G_k) are its own. So the Jacobian is the SX Jacobian of one interval, mapped over the
    mesh, scattered into place, plus the constant ±1 of the continuity and globals-link rows and the small
    boundary block; the Hessian is the interval Hessian of λ_kᵀc_k + σ·cost_k, mapped, plus the boundary
    block. Building them costs one interval's derivatives, not the derivatives of the whole graph (which is
    what CasADi's generic ``nlpsol`` set-up spends its time on, docs/design-measurements.md)"""
    # one function on purpose: the Jacobian and the (lazy) Hessian share the row and column maps set up first (a
    # dozen offsets and index arrays that a split would have to pass around)
    nx, nu, ng, N, d = lay.nx, lay.nu, lay.ng, lay.N, lay.d
    w, p, g = nlp["x"], nlp["p"], nlp["g"]
    n_g, n_w = g.numel(), lay.n_w()
    X, U, R, H, Gv = blocks
    # boundary and branch rows on y = (x(0), x(1), G₀)
    (x0, x1, g0, pbs), (boundary, branch) = local["ends"]
    y = ca.vertcat(x0, x1, g0)
    b = ca.vertcat(boundary, *([branch] if model.n_branch else []))
    n_b = boundary.numel()
    # global offsets of the rows of g and of the variable blocks of w
    r_cont = nx * N * d
    r_path = r_cont + nx * N
    r_bound = r_path + model.n_path * N * d
    r_link = r_bound + n_b
    r_symmetry = r_link + ng * (N - 1)
    r_branch = r_symmetry + (1 if model.symmetry_integral is not None else 0)
    c_xe = nx * lay.n_nodes
    c_u = c_xe + nx
    c_g = c_u + nu * lay.n_points
    k = np.arange(N)
    # local rows → global rows (per interval k), local z → global columns
    n_def, n_path = nx * d, model.n_path * d
    row_of = np.concatenate([np.arange(n_def), r_cont + np.arange(nx), r_path + np.arange(n_path)])
    row_step = np.concatenate([np.full(n_def, n_def), np.full(nx, nx), np.full(n_path, n_path)])
    if model.symmetry_integral is not None:
        row_of, row_step = np.append(row_of, r_symmetry), np.append(row_step, 0)
    col_of = np.concatenate([np.arange(nx * (d + 1)), c_u + np.arange(nu * d), c_g + np.arange(ng)])
    col_step = np.concatenate([np.full(nx * (d + 1), nx * (d + 1)), np.full(nu * d, nu * d), np.full(ng, ng)])
    args = local["args"]
    z, c = local["z"], local["c"]
    b_rows = np.concatenate([r_bound + np.arange(n_b), r_branch + np.arange(model.n_branch)])
    y_cols = np.concatenate([np.arange(nx), c_xe + np.arange(nx), c_g + np.arange(ng)])
    X0, Xe, G0 = X[:, 0], w[c_xe:c_xe + nx], Gv[:, 0]
    pb = p[lay.n_points:]

    # Jacobian
    jac_local = ca.jacobian(c, z)
    Jk = ca.Function("jac_interval", args, [jac_local]).map(N, "serial")(X, U, R, H, Gv)
    lr, lc = jac_local.sparsity().get_triplet()
    lr, lc = np.asarray(lr, dtype=int), np.asarray(lc, dtype=int)
    rows = [(row_of[lr][None, :] + k[:, None] * row_step[lr][None, :]).ravel()]
    cols = [(col_of[lc][None, :] + k[:, None] * col_step[lc][None, :]).ravel()]
    values = [_nonzeros(Jk)]
    # continuity: + the next interval's first node (x(1) for the last interval)
    r = r_cont + np.arange(nx * N)
    nxt = np.where(np.repeat(k, nx) < N - 1, np.tile(np.arange(nx), N) + nx * (d + 1) * (np.repeat(k, nx) + 1),
                   c_xe + np.tile(np.arange(nx), N))
    rows.append(r); cols.append(nxt); values.append(ca.DM.ones(nx * N))
    # globals links G_{k+1} − G_k
    r = r_link + np.arange(ng * (N - 1))
    gk = c_g + np.arange(ng * (N - 1))
    rows += [r, r]; cols += [gk + ng, gk]; values += [ca.DM.ones(len(r)), -ca.DM.ones(len(r))]
    jac_b = ca.jacobian(b, y)
    br, bc = (np.asarray(v, dtype=int) for v in jac_b.sparsity().get_triplet())
    rows.append(b_rows[br]); cols.append(y_cols[bc])
    values.append(_nonzeros(ca.Function("jac_boundary", [x0, x1, g0, pbs], [jac_b])(X0, Xe, G0, pb)))
    entries = _column(values)
    triplets = Triplets(np.concatenate(rows).astype(int), np.concatenate(cols).astype(int),
                        ca.Function("nlp_jac_g_entries", [w, p], [g, entries]))

    def jacobian() -> ca.Function:
        """The sparse Jacobian of g (for Ipopt and the analyses), built when first asked for."""
        jac = _sparse(n_g, n_w, triplets.rows, triplets.cols, entries)
        return ca.Function("nlp_jac_g", [w, p], [g, jac], ["x", "p"], ["g", "jac_g_x"])

    def hessian() -> ca.Function:
        """The Hessian of the Lagrangian (upper triangle), built when first asked for."""
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", n_g)
        lam_c, sigma = ca.SX.sym("lam_c", c.numel()), ca.SX.sym("sigma")
        hess_local = ca.triu(ca.hessian(ca.dot(lam_c, c) + sigma * local["cost"], z)[0])
        lam_blocks = [ca.reshape(lam_g[:r_cont], n_def, N), ca.reshape(lam_g[r_cont:r_path], nx, N),
                      ca.reshape(lam_g[r_path:r_bound], n_path, N)]
        if model.symmetry_integral is not None:
            lam_blocks.append(ca.repmat(lam_g[r_symmetry], 1, N))
        Hk = ca.Function("hess_interval", args + [lam_c, sigma], [hess_local]).map(N, "serial")(
            X, U, R, H, Gv, ca.vertcat(*lam_blocks), ca.repmat(lam_f, 1, N))
        hr, hc = (np.asarray(v, dtype=int) for v in hess_local.sparsity().get_triplet())
        rows = [(col_of[hr][None, :] + k[:, None] * col_step[hr][None, :]).ravel()]
        cols = [(col_of[hc][None, :] + k[:, None] * col_step[hc][None, :]).ravel()]
        values = [_nonzeros(Hk)]
        lam_b = ca.SX.sym("lam_b", b.numel())
        hess_b = ca.triu(ca.hessian(ca.dot(lam_b, b), y)[0])
        br, bc = (np.asarray(v, dtype=int) for v in hess_b.sparsity().get_triplet())
        rows.append(y_cols[br]); cols.append(y_cols[bc])
        lam_bv = ca.vertcat(lam_g[r_bound:r_bound + n_b], lam_g[r_branch:r_branch + model.n_branch])
        values.append(_nonzeros(ca.Function("hess_boundary", [x0, x1, g0, pbs, lam_b], [hess_b])(X0, Xe, G0, pb, lam_bv)))
        hess = _sparse(n_w, n_w, np.concatenate(rows).astype(int), np.concatenate(cols).astype(int),
                       _column(values))
        return ca.Function("nlp_hess_l", [w, p, lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"],
                           ["triu_hess_gamma_x_x"])

    return Derivatives(triplets, jacobian, hessian)


@dataclass(frozen=True)
class Triplets:
    """The Jacobian of g as unsorted entries: ``function(w, p)`` → (g, the values of the entries) at (``rows``,
    ``cols``), entries at the same position summed; what Newton's condensation reads, without the sorted sparse
    matrix that ``nlpsol`` needs."""

    rows: np.ndarray
    cols: np.ndarray
    function: ca.Function


class Derivatives(Mapping):
    """``{"jac_g", "hess_lag"}`` for ``nlpsol``, each built on first access (Newton's stationary solves read the
    Jacobian's :class:`Triplets` only), and ``triplets``."""

    def __init__(self, triplets: Triplets, jacobian: Callable[[], ca.Function], hessian: Callable[[], ca.Function]):
        self.triplets = triplets
        self._values: dict[str, ca.Function] = {}
        self._make = {"jac_g": jacobian, "hess_lag": hessian}

    def __getitem__(self, key: str) -> ca.Function:
        if key not in self._values:
            self._values[key] = self._make[key]()
        return self._values[key]

    def __iter__(self) -> Iterator[str]:
        return iter(("jac_g", "hess_lag"))

    def __len__(self) -> int:
        return 2


def _column(values: list) -> ca.MX:
    """The MX and DM columns ``values`` stacked into one MX column."""
    return ca.vertcat(*[ca.MX(x) if isinstance(x, ca.DM) else x for x in values])


def _nonzeros(m) -> ca.MX:
    """The structural nonzeros of ``m`` as a column, in CCS order."""
    return m.nz[:] if m.nnz() else ca.MX(0, 1)


def _sparse(n_rows: int, n_cols: int, r: np.ndarray, c: np.ndarray, v: ca.MX) -> ca.MX:
    """The sparse n_rows × n_cols MX matrix with entries v[i] at (r[i], c[i]), duplicates summed."""
    key = c * n_rows + r  # CCS order: by column, then row
    order = np.argsort(key, kind="stable")
    ordered = key[order]
    first = np.diff(ordered, prepend=ordered[:1] - 1) != 0  # the first entry of each position
    unique = ordered[first]
    colind = np.searchsorted(unique // n_rows, np.arange(n_cols + 1))
    sp = ca.Sparsity(n_rows, n_cols, colind.tolist(), (unique % n_rows).tolist())
    if np.all(first):  # no duplicates: a permutation of the values
        return ca.MX(sp, v[order.tolist()])
    group = np.cumsum(first) - 1  # the position of each ordered entry among the unique ones
    combine = ca.DM(ca.Sparsity.triplet(len(unique), len(key), group.tolist(), order.tolist()), np.ones(len(key)))
    return ca.MX(sp, ca.mtimes(combine, v))
