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

    def join_w(self, X: np.ndarray, xe: np.ndarray, U: np.ndarray, G: np.ndarray) -> np.ndarray:
        """The variable vector from node states, end state, controls and the globals' values [ng]."""
        return np.concatenate([np.asarray(X).ravel(order="F"), np.ravel(xe), np.asarray(U).ravel(order="F"),
                               np.tile(np.ravel(G), self.N)])

    def n_w(self) -> int:
        return self.nx * (self.n_nodes + 1) + self.nu * self.n_points + self.ng * self.N

    def continuity_slice(self) -> slice:
        """Rows of g holding the continuity constraints (interval k+1 start − interval k end), k = 0..N−1."""
        start = self.nx * self.n_points
        return slice(start, start + self.nx * self.N)


def transcribe(model: Model, scheme: Scheme, mesh: np.ndarray, minimize: bool) -> tuple[dict, Layout, ca.Function]:
    """The NLP ``{x, p, f, g}`` (MX) of ``model`` on the mesh with edges ``mesh`` (0 = σ₀ < … < σ_N = 1), its
    layout, and the Function ``energy(w, p)`` (the scaled bending energy by the scheme's quadrature, in both
    modes). All rows of g are equalities (= 0) except the last ``model.n_branch`` (≥ 0)."""
    mesh = np.asarray(mesh, dtype=float)
    N = len(mesh) - 1
    lay = Layout(model.nx, model.nu, model.ng, N, scheme.degree)
    d = scheme.degree
    # one interval: defects, end state and cost
    Xk = ca.SX.sym("Xk", model.nx, d + 1)
    Uk = ca.SX.sym("Uk", model.nu, d)
    Rk = ca.SX.sym("Rk", 1, d)
    h = ca.SX.sym("h")
    G = ca.SX.sym("G", model.ng)
    slopes = ca.mtimes(Xk, ca.DM(scheme.C))
    defects, paths, cost, gauge = [], [], 0, 0
    for j in range(d):
        x, u, rho = Xk[:, j + 1], Uk[:, j], Rk[0, j]
        defects.append(h * model.dynamics(x, u, rho, G) - slopes[:, j])
        cost += h * scheme.B[j] * model.cost(x, u, rho, G)
        if model.n_path:
            paths.append(model.path(x, u, rho, G))
        if model.gauge is not None:
            gauge += h * scheme.B[j] * model.gauge(x)
    path_block = ca.horzcat(*paths) if paths else ca.SX(0, d)
    interval = ca.Function("interval", [Xk, Uk, Rk, h, G],
                           [ca.horzcat(*defects), ca.mtimes(Xk, ca.DM(scheme.D)), cost, path_block, gauge])
    mapped = interval.map(N, "serial")

    w = ca.MX.sym("w", lay.n_w())
    X, xe, U, Gv = lay.split_w(w)
    R = ca.MX.sym("rho", 1, lay.n_points)
    pb = ca.MX.sym("pb", model.n_boundary_params)
    H = ca.DM(np.diff(mesh)).T
    defect, ends, costs, path, gauge = mapped(X, U, R, H, Gv)
    starts = ca.horzcat(X[:, (d + 1)::(d + 1)], xe)
    G0 = Gv[:, 0]
    g = ca.vertcat(ca.vec(defect), ca.vec(starts - ends), ca.vec(path), model.boundary(X[:, 0], xe, G0, pb),
                   ca.vec(Gv[:, 1:] - Gv[:, :-1]))
    if model.gauge is not None:
        g = ca.vertcat(g, ca.sum2(gauge))
    if model.n_branch:
        g = ca.vertcat(g, model.branch(X[:, 0], xe, G0))
    energy = ca.sum2(costs)
    f = energy if minimize else ca.MX(0)
    p = ca.vertcat(ca.vec(R), pb)
    return {"x": w, "p": p, "f": f, "g": g}, lay, ca.Function("energy", [w, p], [energy])
