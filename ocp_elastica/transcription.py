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

import threading
from collections import OrderedDict
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import cache
from .collocation import Scheme
from .equations import Buffered
from .models import Model

MEMORY_ENTRIES = 8
"""Transcriptions (and one-interval kits) kept in memory per thread, least recently used dropped first."""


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
    All rows of g are equalities (= 0) except the last ``model.n_branch`` (≥ 0).

    Built once per structure in each thread: a model whose point equations and end rows are the same SX graphs
    (:func:`_kit`) on the same scheme and mesh gets the same objects again (what varies between such problems,
    ϱ̂ at the collocation points and the boundary values, is in p); :func:`ocp_elastica.cache.clear_memory`
    forgets them."""
    mesh = np.asarray(mesh, dtype=float)
    kit = _kit(model, scheme, minimize)
    return _remembered(_built, (kit.key, mesh.tobytes()), lambda: _transcribe(kit, mesh))


def _transcribe(kit: "_Kit", mesh: np.ndarray) -> tuple[dict, Layout, ca.Function, "Derivatives"]:
    """:func:`transcribe` from the one-interval ``kit`` on ``mesh``."""
    N = len(mesh) - 1
    lay = kit.layout(N)
    d = lay.d
    w = ca.MX.sym("w", lay.n_w())
    X, xe, U, Gv = lay.split_w(w)
    R = ca.MX.sym("rho", 1, lay.n_points)
    pb = ca.MX.sym("pb", kit.n_boundary_params)
    H = ca.DM(np.diff(mesh)).T
    defect, ends, costs, path, symmetry_k = kit.mapped("interval", N)(X, U, R, H, Gv)
    starts = ca.horzcat(X[:, (d + 1)::(d + 1)], xe)
    G0 = Gv[:, 0]
    # the boundary and branch rows as one SX Function called on the MX variables (one node instead of a few MX
    # operations per row, the same arithmetic); the derivatives differentiate the same SX rows
    rows = kit.end_rows(X[:, 0], xe, G0, pb)
    n_b = kit.n_b
    g = ca.vertcat(ca.vec(defect), ca.vec(starts - ends), ca.vec(path), rows[:n_b], ca.vec(Gv[:, 1:] - Gv[:, :-1]))
    if kit.symmetry:
        g = ca.vertcat(g, ca.sum2(symmetry_k))
    if kit.n_branch:
        g = ca.vertcat(g, rows[n_b:])
    f = ca.sum2(costs) if kit.minimize else ca.MX(0)
    p = ca.vertcat(ca.vec(R), pb)
    nlp = {"x": w, "p": p, "f": f, "g": g}
    derivatives = _derivatives(kit, lay, nlp, (X, U, R, H, Gv))
    # the reported energy from the energy quadratures alone, not the whole interval map (f keeps the latter's)
    energy = ca.sum2(kit.mapped("energy_interval", N)(X, U, R, H, Gv))
    return nlp, lay, ca.Function("energy", [w, p], [energy]), derivatives


@dataclass
class _Kit:
    """What the transcription of one model structure on one scheme builds before it sees a mesh: the interval's
    Function and SX pieces (:func:`_interval`), the end rows' Function, the SX Jacobians of both with their
    sparsity triplets, the Hessians (on first use) and the maps over N intervals (once per N)."""

    key: tuple
    interval: ca.Function
    local: dict
    end_rows: ca.Function
    jac_interval: ca.Function
    jac_boundary: ca.Function
    jac_local: tuple[np.ndarray, np.ndarray]
    jac_ends: tuple[np.ndarray, np.ndarray]
    nx: int
    nu: int
    ng: int
    d: int
    n_path: int
    n_branch: int
    n_b: int
    n_boundary_params: int
    symmetry: bool
    minimize: bool
    _maps: dict = field(default_factory=dict)
    _hessians: tuple | None = None

    def layout(self, N: int) -> Layout:
        """The :class:`Layout` of the NLP on N intervals."""
        return Layout(self.nx, self.nu, self.ng, N, self.d, self.n_path)

    def mapped(self, which: str, N: int) -> ca.Function:
        """The Function ``which`` ("interval", "jac_interval", "hess_interval", "grad_interval", "energy_interval")
        mapped over N intervals."""
        if (which, N) not in self._maps:
            function = (self.hessians()[0] if which == "hess_interval" else self.gradient() if which == "grad_interval"
                        else self.energy() if which == "energy_interval" else getattr(self, which))
            self._maps[which, N] = function.map(N, "serial")
        return self._maps[which, N]

    def gradient(self) -> ca.Function:
        """``grad_interval(Xk, Uk, Rk, h, G)``: the gradient of the interval's cost in its variables z (dense)."""
        return ca.Function("grad_interval", self.local["args"], [ca.densify(ca.gradient(self.local["cost"],
                                                                                          self.local["z"]))])

    def energy(self) -> ca.Function:
        """``energy_interval(Xk, Uk, Rk, h, G)``: the interval's energy quadrature alone (the interval Function's
        cost output, by the same SX nodes), without its defects, end state and path rows: the reported energy of a
        solve costs a fifth of an evaluation of g instead of more than one (3-D "right", 48 × 8: 0.56 → 0.1 ms)."""
        return ca.Function("energy_interval", self.local["args"], [self.local["energy"]])

    def hessians(self) -> tuple[ca.Function, ca.Function]:
        """(hess_interval, hess_boundary) of :func:`_hessians`, built on first use."""
        if self._hessians is None:
            x0, x1, g0, pbs, y, b = self.local["ends"]
            self._hessians = _hessians(self.local, (x0, x1, g0, pbs), b, y)
        return self._hessians


_kits: OrderedDict = OrderedDict()  # (thread, key) → _Kit
_built: OrderedDict = OrderedDict()  # (thread, kit key, mesh) → transcribe's result
_lock = threading.Lock()


def _remembered(store: OrderedDict, key: tuple, make: Callable):
    """``store``'s entry for ``key`` in this thread, made by ``make()`` when missing (the CasADi Functions of one
    thread are never another's: see :func:`ocp_elastica.cache.cached_nlpsol`); at most :data:`MEMORY_ENTRIES`."""
    slot = (threading.get_ident(), key)
    with _lock:
        if slot in store:
            store.move_to_end(slot)
            return store[slot]
    value = make()
    with _lock:
        store[slot] = value
        while len(store) > MEMORY_ENTRIES:
            store.popitem(last=False)
    return value


@cache.on_clear_memory
def _forget() -> None:
    """Drop every remembered kit and transcription (the next build is cold)."""
    with _lock:
        _kits.clear()
        _built.clear()


def _kit(model: Model, scheme: Scheme, minimize: bool) -> _Kit:
    """The :class:`_Kit` of ``model`` on ``scheme``, shared by models that would build the same Functions: keyed by
    the model's :attr:`~ocp_elastica.models.Model.fingerprint` where its builder gives one, else by the serialised
    SX graphs of its point equations and end rows (every constant baked into them, to the last bit); with its
    sizes, the scheme and the mode."""
    common = _common_key(model, scheme, minimize)
    if model.fingerprint is not None:
        key = ("fingerprint", model.fingerprint, *common)
        return _remembered(_kits, key, lambda: _make_kit(key, model, scheme, minimize, _graphs(model)))
    graphs = _graphs(model)
    key = (graphs[0].serialize(), graphs[2].serialize(), *common)
    return _remembered(_kits, key, lambda: _make_kit(key, model, scheme, minimize, graphs))


def _common_key(model: Model, scheme: Scheme, minimize: bool) -> tuple:
    """What a kit's key holds besides the model's graphs: its sizes, the scheme and the mode."""
    sizes = (model.nx, model.nu, model.ng, model.n_path, model.n_branch, model.n_boundary_params,
             model.symmetry_integral is not None)
    return sizes, scheme.name, scheme.degree, minimize


def remembered_end_rows(model: Model, scheme: Scheme, minimize: bool
                        ) -> Callable[..., tuple[np.ndarray, np.ndarray]] | None:
    """The end rows of a fingerprinted ``model`` from the kit this thread built for it (a transcription of its
    structure on ``scheme`` in mode ``minimize``), without building anything: ``rows(x(0), x(1), G, pb)`` → (the
    boundary rows b (n_b), their dense Jacobian in (x(0), x(1), G) (n_b × (2nx + ng))), the branch rows left
    out; None when the model has no fingerprint or no such kit is remembered (then the caller builds its own)."""
    if model.fingerprint is None:
        return None
    slot = (threading.get_ident(), ("fingerprint", model.fingerprint, *_common_key(model, scheme, minimize)))
    with _lock:
        kit = _kits.get(slot)
    if kit is None:
        return None

    def rows(x0, x1, g0, pb) -> tuple[np.ndarray, np.ndarray]:
        b = np.asarray(kit.end_rows(x0, x1, g0, pb)).ravel()
        return b[:kit.n_b], np.asarray(ca.densify(kit.jac_boundary(x0, x1, g0, pb)))[:kit.n_b]

    return rows


def _graphs(model: Model) -> tuple[ca.Function, tuple, ca.Function]:
    """(the point Function, the end rows of :func:`_boundary_rows`, their Function) of ``model``."""
    x0, x1, g0, pbs, y, b = ends = _boundary_rows(model)
    return _point_function(model), ends, ca.Function("end_rows", [x0, x1, g0, pbs], [b])


def _make_kit(key: tuple, model: Model, scheme: Scheme, minimize: bool, graphs: tuple) -> _Kit:
    point, ends, end_rows = graphs
    interval, local = _interval(model, scheme, minimize, point.map(scheme.degree), ends)
    x0, x1, g0, pbs, y, b = ends
    z, c = local["z"], local["c"]
    jac_local, jac_b = ca.jacobian(c, z), ca.jacobian(b, y)
    triplet = (lambda m: tuple(np.asarray(v, dtype=int) for v in m.sparsity().get_triplet()))
    return _Kit(key, interval, local, end_rows, ca.Function("jac_interval", local["args"], [jac_local]),
                ca.Function("jac_boundary", [x0, x1, g0, pbs], [jac_b]), triplet(jac_local), triplet(jac_b),
                model.nx, model.nu, model.ng, scheme.degree, model.n_path, model.n_branch,
                b.numel() - model.n_branch, model.n_boundary_params, model.symmetry_integral is not None, minimize)


def _interval(model: Model, scheme: Scheme, minimize: bool, at_points: ca.Function | None = None,
              ends: tuple | None = None) -> tuple[ca.Function, dict]:
    """One interval's Function ``interval(Xk, Uk, Rk, h, G)`` → (defects, end state, cost, path rows, symmetry
    integral) and its SX pieces ``{z, args, c, cost, energy, ends}`` for the derivatives: the interval's variables z,
    the Function's arguments, its constraint rows c (defects, −end state, path rows, symmetry integral), its cost
    (0 in stationary mode), its energy quadrature (the cost output, in both modes) and the end rows of
    :func:`_boundary_rows`. ``at_points``, ``ends``: the model's point
    Function mapped over the d collocation points and its end rows, if already built."""
    d = scheme.degree
    Xk = ca.SX.sym("Xk", model.nx, d + 1)
    Uk = ca.SX.sym("Uk", model.nu, d)
    Rk = ca.SX.sym("Rk", 1, d)
    h = ca.SX.sym("h")
    G = ca.SX.sym("G", model.ng)
    # slopes and end state from the differences x_j − x_0 (the columns of C sum to 0, the weights D to 1): the same
    # polynomial, with the rounding of the combinations relative to the interval's change instead of |x| (θ̂ of a
    # 300-turn circle is 1885, a curve 10⁴·L from the origin has γ̂ ≈ 10⁴: |x|·Σ|C|·ε was above Ipopt's tolerance)
    x0 = Xk[:, 0]
    change = Xk[:, 1:] - ca.repmat(x0, 1, d)
    slopes = ca.mtimes(change, ca.DM(scheme.C[1:, :]))
    at_points = _point_function(model).map(d) if at_points is None else at_points
    dynamics, costs, path_block, symmetries = at_points(Xk[:, 1:], Uk, Rk, ca.repmat(G, 1, d))
    # the quadrature Σ_j (h·B_j)·f_j in one elementwise product and one row sum (the same operations, in the same
    # order, as a loop over j)
    weights = h * ca.DM(scheme.B).T
    cost = ca.sum2(weights * costs)
    symmetry = ca.sum2(weights * symmetries) if model.symmetry_integral is not None else 0
    outputs = [h * dynamics - slopes, x0 + ca.mtimes(change, ca.DM(scheme.D[1:])), cost, path_block, symmetry]
    interval = ca.Function("interval", [Xk, Uk, Rk, h, G], outputs)
    local = {"z": ca.vertcat(ca.vec(Xk), ca.vec(Uk), G), "args": [Xk, Uk, Rk, h, G],
             "c": ca.vertcat(ca.vec(outputs[0]), -outputs[1], ca.vec(path_block),
                             *([outputs[4]] if model.symmetry_integral is not None else [])),
             "cost": cost if minimize else ca.SX(0), "energy": cost,
             "ends": _boundary_rows(model) if ends is None else ends}
    return interval, local


def _boundary_rows(model: Model) -> tuple:
    """(x0, x1, g0, pb, y, b): the boundary and branch rows b (SX) on y = (x(0), x(1), G₀) and parameters pb."""
    x0, x1, g0 = ca.SX.sym("x0", model.nx), ca.SX.sym("x1", model.nx), ca.SX.sym("g0", model.ng)
    pbs = ca.SX.sym("pb", model.n_boundary_params)
    b = ca.vertcat(model.boundary(x0, x1, g0, pbs), *([model.branch(x0, x1, g0, pbs)] if model.n_branch else []))
    return x0, x1, g0, pbs, ca.vertcat(x0, x1, g0), b


def _point_function(model: Model) -> ca.Function:
    """The model at one collocation point (x, u, ϱ̂, G) → (dynamics, cost, path rows, symmetry integrand); mapped
    over the d points of an interval and called on SX it inlines the same expressions as d separate evaluations,
    at a fifth of the Python-side graph building."""
    x, u, rho, G = ca.SX.sym("x", model.nx), ca.SX.sym("u", model.nu), ca.SX.sym("rho"), ca.SX.sym("G", model.ng)
    outputs = [model.dynamics(x, u, rho, G), model.cost(x, u, rho, G),
               model.path(x, u, rho, G) if model.n_path else ca.SX(0, 1),
               model.symmetry_integral(x) if model.symmetry_integral is not None else ca.SX(1, 1)]
    return ca.Function("at_point", [x, u, rho, G], outputs)


def _hessians(local: dict, boundary_args: tuple, b: ca.SX, y: ca.SX) -> tuple[ca.Function, ca.Function]:
    """``hess_interval(Xk, Uk, Rk, h, G, λ_c, σ)``: the upper triangle of one interval's Hessian of
    λ_cᵀc + σ·cost in z; ``hess_boundary(x0, x1, g0, pb, λ_b)``: that of λ_bᵀb in y."""
    c, z = local["c"], local["z"]
    lam_c, sigma = ca.SX.sym("lam_c", c.numel()), ca.SX.sym("sigma")
    hess_local = ca.triu(ca.hessian(ca.dot(lam_c, c) + sigma * local["cost"], z)[0])
    lam_b = ca.SX.sym("lam_b", b.numel())
    hess_b = ca.triu(ca.hessian(ca.dot(lam_b, b), y)[0])
    return (ca.Function("hess_interval", local["args"] + [lam_c, sigma], [hess_local]),
            ca.Function("hess_boundary", [*boundary_args, lam_b], [hess_b]))


class _Maps:
    """Where one interval's local rows and columns (those of :func:`_interval`'s c and z) and the boundary rows
    (of :func:`_boundary_rows`' b and y) sit in the NLP's g and w, for N intervals: row r of interval k is
    ``row_of[r] + k·row_step[r]`` (the symmetry integral's row is shared: step 0), column j is
    ``col_of[j] + k·col_step[j]``."""

    def __init__(self, lay: Layout, n_b: int, n_branch: int, symmetry: bool):
        nx, nu, ng, N, d, n_path = lay.nx, lay.nu, lay.ng, lay.N, lay.d, lay.n_path
        self.N, self.n_b = N, n_b
        self.r_cont = nx * N * d
        self.r_path = self.r_cont + nx * N
        self.r_bound = self.r_path + n_path * N * d
        self.r_link = self.r_bound + self.n_b
        self.r_symmetry = self.r_link + ng * (N - 1)
        self.r_branch = self.r_symmetry + (1 if symmetry else 0)
        self.n_g = self.r_branch + n_branch
        self.c_xe = nx * lay.n_nodes
        self.c_u = self.c_xe + nx
        self.c_g = self.c_u + nu * lay.n_points
        n_def, n_path = nx * d, n_path * d
        self.row_of = np.concatenate([np.arange(n_def), self.r_cont + np.arange(nx), self.r_path + np.arange(n_path)])
        self.row_step = np.concatenate([np.full(n_def, n_def), np.full(nx, nx), np.full(n_path, n_path)])
        if symmetry:
            self.row_of, self.row_step = np.append(self.row_of, self.r_symmetry), np.append(self.row_step, 0)
        self.col_of = np.concatenate([np.arange(nx * (d + 1)), self.c_u + np.arange(nu * d), self.c_g + np.arange(ng)])
        self.col_step = np.concatenate([np.full(nx * (d + 1), nx * (d + 1)), np.full(nu * d, nu * d), np.full(ng, ng)])
        self.b_rows = np.concatenate([self.r_bound + np.arange(self.n_b), self.r_branch + np.arange(n_branch)])
        self.y_cols = np.concatenate([np.arange(nx), self.c_xe + np.arange(nx), self.c_g + np.arange(ng)])
        self._nx, self._ng, self._d = nx, ng, d

    def rows(self, local: np.ndarray) -> np.ndarray:
        """The rows of g of the local rows ``local``, interval by interval ([N × len(local)], flattened)."""
        return (self.row_of[local][None, :] + np.arange(self.N)[:, None] * self.row_step[local][None, :]).ravel()

    def cols(self, local: np.ndarray) -> np.ndarray:
        """The columns of w of the local columns ``local``, interval by interval (flattened)."""
        return (self.col_of[local][None, :] + np.arange(self.N)[:, None] * self.col_step[local][None, :]).ravel()

    def interval_multipliers(self) -> np.ndarray:
        """The rows of g whose multipliers form each interval's λ_c (the local rows' multipliers), column by
        column (interval k's λ_c is entries [k·n_c, (k+1)·n_c))."""
        return self.rows(np.arange(len(self.row_of)))

    def constant_entries(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rows, cols, values) of the Jacobian's constant entries: +1 on the next interval's first node in each
        continuity row (x(1) for the last interval), ±1 in the globals' link rows G_{k+1} − G_k."""
        nx, ng, N, d = self._nx, self._ng, self.N, self._d
        k = np.repeat(np.arange(N), nx)
        nxt = np.where(k < N - 1, np.tile(np.arange(nx), N) + nx * (d + 1) * (k + 1),
                       self.c_xe + np.tile(np.arange(nx), N))
        r = self.r_link + np.arange(ng * (N - 1))
        gk = self.c_g + np.arange(ng * (N - 1))
        return (np.concatenate([self.r_cont + np.arange(nx * N), r, r]), np.concatenate([nxt, gk + ng, gk]),
                np.concatenate([np.ones(nx * N), np.ones(len(r)), -np.ones(len(r))]))


def _derivatives(kit: _Kit, lay: Layout, nlp: dict, blocks: tuple) -> "Derivatives":
    """Exact Jacobian of g and Hessian of the Lagrangian σf + λᵀg, assembled from per-interval blocks.

    Every row of g belongs to one interval (its defects, path rows, −end in the continuity row, its share of
    the symmetry integral) or to the few boundary and branch rows of (x(0), x(1), G₀); every interval's variables
    z_k = (X_k, U_k, G_k) are its own. So the Jacobian is the SX Jacobian of one interval, mapped over the
    mesh, scattered into place, plus the constant ±1 of the continuity and globals-link rows and the small
    boundary block; the Hessian is the interval Hessian of λ_kᵀc_k + σ·cost_k, mapped, plus the boundary
    block. Building them costs one interval's derivatives (once per structure: the ``kit``'s), not the derivatives
    of the whole graph (which is what CasADi's generic ``nlpsol`` set-up spends its time on,
    docs/design-measurements.md)"""
    nx, N = lay.nx, lay.N
    w, p, g = nlp["x"], nlp["p"], nlp["g"]
    n_g, n_w = g.numel(), lay.n_w()
    X, U, R, H, Gv = blocks
    m = _Maps(lay, kit.n_b, kit.n_branch, kit.symmetry)
    X0, Xe, G0 = X[:, 0], w[m.c_xe:m.c_xe + nx], Gv[:, 0]
    pb = p[lay.n_points:]

    # Jacobian
    Jk = kit.mapped("jac_interval", N)(X, U, R, H, Gv)
    lr, lc = kit.jac_local
    rows, cols, values = [m.rows(lr)], [m.cols(lc)], [_nonzeros(Jk)]
    r, cl, v = m.constant_entries()  # continuity (+ the next interval's first node) and the globals' links
    rows.append(r); cols.append(cl); values.append(ca.DM(v))
    br, bc = kit.jac_ends
    rows.append(m.b_rows[br]); cols.append(m.y_cols[bc])
    values.append(_nonzeros(kit.jac_boundary(X0, Xe, G0, pb)))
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
        hess_interval, hess_boundary = kit.hessians()
        Hk = kit.mapped("hess_interval", N)(X, U, R, H, Gv, ca.reshape(lam_g[m.interval_multipliers().tolist()],
                                                                       kit.local["c"].numel(), N),
                                            ca.repmat(lam_f, 1, N))
        hr, hc = (np.asarray(v, dtype=int) for v in hess_interval.sparsity_out(0).get_triplet())
        rows, cols, values = [m.cols(hr)], [m.cols(hc)], [_nonzeros(Hk)]
        br, bc = (np.asarray(v, dtype=int) for v in hess_boundary.sparsity_out(0).get_triplet())
        rows.append(m.y_cols[br]); cols.append(m.y_cols[bc])
        values.append(_nonzeros(hess_boundary(X0, Xe, G0, pb, lam_g[m.b_rows.tolist()])))
        hess = _sparse(n_w, n_w, np.concatenate(rows).astype(int), np.concatenate(cols).astype(int),
                       _column(values))
        return ca.Function("nlp_hess_l", [w, p, lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"],
                           ["triu_hess_gamma_x_x"])

    def gradient() -> ca.Function:
        """The objective and its gradient (for Ipopt in minimize mode), built when first asked for: the interval's
        SX gradient of its cost, mapped, in its intervals' own columns (no two intervals share one)."""
        grad = kit.mapped("grad_interval", N)(X, U, R, H, Gv)
        columns = m.cols(np.arange(len(m.col_of)))
        dense = ca.densify(_sparse(n_w, 1, columns, np.zeros_like(columns), ca.vec(grad)))  # Ipopt reads it dense
        return ca.Function("nlp_grad_f", [w, p], [nlp["f"], dense], ["x", "p"], ["f", "grad_f_x"])

    return Derivatives(triplets, jacobian, hessian, gradient if kit.minimize else None)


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

    def __init__(self, triplets: Triplets, jacobian: Callable[[], ca.Function], hessian: Callable[[], ca.Function],
                 gradient: Callable[[], ca.Function] | None = None):
        self.triplets = triplets
        self.shared: dict = {}
        """Objects built from this NLP once for every Solver that shares it (:func:`transcribe` remembers it): the
        Newton set-up."""
        self._values: dict[str, ca.Function] = {}
        self._make = {"jac_g": jacobian, "hess_lag": hessian, **({"grad_f": gradient} if gradient else {})}

    def __getitem__(self, key: str) -> ca.Function:
        if key not in self._values:
            self._values[key] = self._make[key]()
        return self._values[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._make)

    def __len__(self) -> int:
        return len(self._make)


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


class PointDerivatives:
    """The exact derivatives of :func:`transcribe`'s NLP evaluated numerically at a point, on any mesh of the same
    structure, without building the NLP: the one-interval SX Functions that the transcription maps (its
    Jacobian, the gradient of its cost, its Hessian; those of the boundary rows) evaluated over the mesh's
    intervals and placed by the same row and column maps. Built once per model and scheme; what the stability
    analysis of a solution needs on its own mesh and on the halved one."""

    def __init__(self, model: Model, scheme: Scheme, minimize: bool = True):
        # the kit's own Functions and maps (its interval Jacobian and cost gradient, its Hessians; once per N for
        # every user of the kit): building the interval's SX Jacobians again took 14 ms of the 3-D saddle's
        # first analysis
        kit = _kit(model, scheme, minimize)
        self._kit = kit
        self._hess, self._hess_b = kit.hessians()
        self._local = [*kit.jac_local, *kit.jac_ends, *(np.asarray(v, dtype=int) for f in (self._hess, self._hess_b)
                                                        for v in f.sparsity_out(0).get_triplet())]
        b = kit.local["ends"][5]
        self.model, self.d, self.n_c, self.n_b = model, scheme.degree, kit.local["c"].numel(), b.numel() - model.n_branch
        self._buffered: dict[tuple[str, int], Buffered] = {}

    def _mapped(self, which: str, N: int, *args: np.ndarray) -> np.ndarray:
        """The non-zeros (CasADi's order) of the kit's map ``which`` over N intervals at the 2-D ``args`` (each
        [rows, N·columns]), evaluated through CasADi's buffers (:class:`~ocp_elastica.equations.Buffered`, one per
        Function and N): with DM arguments and the non-zeros read as a Python list the Jacobian on
        paper_planar_5fold_k3's halved mesh took 2.0 ms, through the buffers 0.15 ms."""
        if (which, N) not in self._buffered:
            self._buffered[which, N] = Buffered(self._kit.mapped(which, N))
        return self._buffered[which, N](*(np.transpose(a) for a in args))[0]  # column-major, as CasADi stores them

    def layout(self, N: int) -> Layout:
        """The :class:`Layout` of the NLP on N intervals."""
        m = self.model
        return Layout(m.nx, m.nu, m.ng, N, self.d, m.n_path)

    def _args(self, mesh: np.ndarray, w: np.ndarray, p: np.ndarray) -> tuple[Layout, _Maps, list, list]:
        lay = self.layout(len(mesh) - 1)
        X, xe, U, G = lay.split_array(w)
        interval = [X, U, p[None, :lay.n_points], np.diff(mesh)[None, :], G]
        return lay, _Maps(lay, self.n_b, self.model.n_branch, self.model.symmetry_integral is not None), interval, [X[:, 0], xe, G[:, 0], p[lay.n_points:]]

    def jacobian(self, mesh: np.ndarray, w: np.ndarray, p: np.ndarray) -> tuple:
        """(rows, cols, values) of the Jacobian of g (distinct entries), the number of rows of g, the objective's
        gradient and the layout, at ``w`` with parameters ``p`` on the mesh with edges ``mesh``."""
        lay, m, interval, boundary = self._args(mesh, w, p)
        jac = self._mapped("jac_interval", lay.N, *interval)
        grad = self._mapped("grad_interval", lay.N, *interval)
        jb = self._kit.jac_boundary(*boundary)
        r, c, v = m.constant_entries()
        lr, lc, br, bc = self._local[:4]
        gradient = np.zeros(lay.n_w())
        np.add.at(gradient, m.cols(np.arange(len(m.col_of))), grad)
        return (np.concatenate([m.rows(lr), r, m.b_rows[br]]), np.concatenate([m.cols(lc), c, m.y_cols[bc]]),
                np.concatenate([jac, v, np.asarray(jb.nonzeros())]), m.n_g, gradient, lay)

    def hessian(self, mesh: np.ndarray, w: np.ndarray, p: np.ndarray, lam: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rows, cols, values) of the upper triangle of the Hessian of the Lagrangian f + λᵀg (``lam``: one
        multiplier per row of g), entries at the same position not yet summed."""
        lay, m, interval, boundary = self._args(mesh, w, p)
        lam_c = lam[m.interval_multipliers()].reshape(lay.N, self.n_c).T
        hk = self._mapped("hess_interval", lay.N, *interval, lam_c, np.ones((1, lay.N)))
        hb = self._hess_b(*boundary, lam[m.b_rows])
        hr, hc, br, bc = self._local[4:]
        return (np.concatenate([m.cols(hr), m.y_cols[br]]), np.concatenate([m.cols(hc), m.y_cols[bc]]),
                np.concatenate([hk, np.asarray(hb.nonzeros())]))
