"""The solved collocation polynomials as one object (dense output, as scipy's ``solve_bvp`` returns a PPoly).

A :class:`Trajectory` holds the scaled node states of a solve on its :class:`~ocp_elastica.mesh.Mesh`, the
end state, the controls at the collocation points, the global constants and the continuity multipliers; it
evaluates the states (and σ-derivatives) at any σ, gives the mesh-point and collocation-point states, the
defects of an ODE between the nodes, and the variable vector of another mesh (the warm start of a refinement);
:meth:`Trajectory.dense` and :meth:`Trajectory.certificate_states` give the superconvergent states
(:mod:`ocp_elastica.reconstruction`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Callable

import numpy as np

from .collocation import lagrange_basis, scheme
from .mesh import Mesh
from .reconstruction import chained, hermite, second_derivatives, slopes_at
from .stiffness import Profile


CACHED_POINTS = 8192
"""Point sets up to this size have their bases (:meth:`Trajectory.states`) and dense-output weights
(:func:`~ocp_elastica.reconstruction.hermite`) cached: the samples, the defect points; a user's long array is not
kept."""


@dataclass(frozen=True)
class Trajectory:
    """Scaled collocation data on ``mesh``: node states ``X`` (nx × N(d+1)), end state ``xe`` (nx), controls
    ``U`` (nu × Nd), globals ``G`` (ng; their first interval's copy) and the multipliers of the continuity
    constraints ``lam_continuity`` (nx × N: column k sits at the end of interval k). ``chained_cache``: the last
    chained certificate-grid states and the intervals' right edges (:meth:`certificate_states`,
    :meth:`interval_ends`, :meth:`dense`) with the arguments they were made from, which these reuse only when
    their own arguments are equal."""

    mesh: Mesh
    X: np.ndarray
    xe: np.ndarray
    U: np.ndarray
    G: np.ndarray
    lam_continuity: np.ndarray
    chained_cache: list = field(default_factory=list, compare=False, repr=False)

    @classmethod
    def from_nlp(cls, mesh: Mesh, layout, w: np.ndarray, lam_g: np.ndarray | None = None) -> "Trajectory":
        """The collocation polynomials of the NLP variable vector ``w`` laid out by ``layout``
        (:class:`~ocp_elastica.transcription.Layout`; globals: the first interval's copy), with the continuity
        multipliers from the constraint multipliers ``lam_g`` (zero without)."""
        X, xe, U, G = layout.split_array(w)
        lam_c = (lam_g[layout.continuity_slice()].reshape(layout.nx, layout.N, order="F")
                 if lam_g is not None else np.zeros((layout.nx, layout.N)))
        return cls(mesh, X, xe.ravel(), U, G[:, 0] if G.size else np.zeros(0), lam_c)

    @property
    def nx(self) -> int:
        return self.X.shape[0]

    @property
    def start(self) -> np.ndarray:
        """The state at σ = 0."""
        return self.X[:, 0]

    def states(self, sigma: np.ndarray, derivatives: int = 1) -> list[np.ndarray]:
        """The state polynomials and their first ``derivatives`` σ-derivatives at ``sigma`` (each nx × n)."""
        mesh, d = self.mesh, self.mesh.scheme.degree
        sigma = np.atleast_1d(np.asarray(sigma, dtype=float))
        located = _located_bases if sigma.size <= CACHED_POINTS else _located_bases.__wrapped__
        k, h, bases = located(mesh.scheme.name, d, mesh.edges.tobytes(), sigma.tobytes(), derivatives)
        nodes = self.X.reshape(self.nx, mesh.N, d + 1)[:, k, :]
        return [np.einsum("xkr,rk->xk", nodes, basis) / h ** m for m, basis in enumerate(bases)]

    def interval_starts(self) -> np.ndarray:
        """States at the left edges σ_0 … σ_{N−1} of the intervals (nx × N)."""
        return self.X[:, ::self.mesh.scheme.degree + 1]

    def dense(self, sigma: np.ndarray, rhs: Callable, constants: np.ndarray, profile: Profile, length: float,
              stiffness_scale: float, starts: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The reconstructed states and their σ-derivatives (nx × n) at any ``sigma``, the dense output of the
        reported fields: each interval's chain through the certificate grid (:meth:`certificate_states`) and on to
        its right edge (:meth:`interval_ends`), with the ODE's first and second derivatives at those points, and
        at every σ the Hermite polynomial of degree 11 through the 4 chain points of its interval nearest to it
        (:func:`~ocp_elastica.reconstruction.hermite`), the σ-derivative from the ODE at that state. Between
        chain points h/(d + 1) apart its error is that of an order-12 method over them, below the chain's own
        (tests/test_field_accuracy.py), at a fraction of a step per point (arguments as :func:`~ocp_elastica.reconstruction.chained`)."""
        chain = self._chain(rhs, constants, profile, length, stiffness_scale, starts)
        if "curvatures" not in chain:
            edges = self.mesh.edges
            points = edges[:-1, None] + np.diff(edges)[:, None] * np.append(self.mesh.certificate_fractions(), 1.0)
            values = chain["values"]
            chain["curvatures"] = second_derivatives(values.reshape(values.shape[0], -1), points.ravel(), rhs,
                                                     constants, profile, length, stiffness_scale).reshape(values.shape)
        values = hermite(self.mesh.edges, chain["values"], chain["slopes"], chain["curvatures"], sigma,
                         cache=np.size(sigma) <= CACHED_POINTS)
        return values, slopes_at(values, sigma, rhs, constants, profile, length, stiffness_scale)

    def certificate_states(self, rhs: Callable, constants: np.ndarray, profile: Profile, length: float,
                           stiffness_scale: float, starts: np.ndarray | None = None
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(σ of the certificate grid (:meth:`Mesh.certificate_grid`), the reconstructed states there and their
        σ-derivatives (nx × its length)): on every interval from its left edge's state (``starts``, default
        :meth:`interval_starts`) by chained short steps (:func:`~ocp_elastica.reconstruction.chained`), σ = 1 one
        step more from the last interval's last point (arguments as :func:`~ocp_elastica.reconstruction.chained`)."""
        chain = self._chain(rhs, constants, profile, length, stiffness_scale, starts)
        # every interval's chain without its right edge, then σ = 1: the last interval's step to its right edge,
        # which the dense output and the estimate take too
        values, slopes = (np.hstack([v[:, :, :-1].reshape(v.shape[0], -1), v[:, -1, -1:]])
                          for v in (chain["values"], chain["slopes"]))
        return self.mesh.certificate_grid(), values, slopes

    def _chain(self, rhs: Callable, constants: np.ndarray, profile: Profile, length: float,
               stiffness_scale: float, starts: np.ndarray | None) -> dict:
        """:func:`~ocp_elastica.reconstruction.chained` through the certificate fractions and on to the intervals'
        right edges as {"values", "slopes"} (each nx × N × (d + 2): one order-8 step more from each interval's
        last certificate-grid point to its right edge): from :attr:`chained_cache` when that was made from equal
        arguments (the same ``rhs`` and ``profile``, equal constants, length, scale and starts), else computed and
        cached (the dict itself, so what is added to it later is cached too)."""
        starts = np.array(self.interval_starts() if starts is None else starts, dtype=float)
        key = (rhs, profile, float(length), float(stiffness_scale), np.array(constants, dtype=float), starts)
        for cached, result in self.chained_cache:
            if cached[:4] == key[:4] and np.array_equal(cached[4], key[4]) and np.array_equal(cached[5], key[5]):
                return result
        values, slopes = chained(self.mesh.edges, starts, self.mesh.certificate_fractions(), rhs, constants, profile,
                                 length, stiffness_scale)
        chain = {"values": values, "slopes": slopes}
        self.chained_cache[:] = [(key, chain)]
        return chain

    def interval_ends(self, rhs: Callable, constants: np.ndarray, profile: Profile, length: float,
                      stiffness_scale: float, starts: np.ndarray | None = None) -> np.ndarray:
        """The flows (nx × N) of the Euler–Lagrange ODE across every interval from its left edge's state
        (``starts``, default :meth:`interval_starts`) in d + 1 chained order-8 steps: the reconstructed curve's left
        limits at σ_1 … σ_N. The first d steps are those of :meth:`certificate_states` (reused when made from equal
        arguments), the last one from the interval's last certificate-grid point to its right edge (arguments as
        :func:`~ocp_elastica.reconstruction.chained`; the fields' :meth:`dense` made them already)."""
        return self._chain(rhs, constants, profile, length, stiffness_scale, starts)["values"][:, :, -1]

    def controls(self, sigma: np.ndarray) -> np.ndarray:
        """The controls interpolated (degree d − 1 through the collocation points of their interval) at ``sigma``."""
        nu, mesh, d = self.U.shape[0], self.mesh, self.mesh.scheme.degree
        if not nu:
            return np.zeros((0, len(sigma)))
        k, t = mesh.locate(sigma)
        blocks = self.U.reshape(nu, mesh.N, d)[:, k, :]
        return np.einsum("xkr,rk->xk", blocks, lagrange_basis(mesh.scheme.tau[1:], t))

    def mesh_states(self) -> np.ndarray:
        """States at the mesh points σ_1 … σ_N where the continuity multipliers live (nx × N)."""
        d = self.mesh.scheme.degree
        return np.concatenate([self.X[:, (d + 1)::(d + 1)], self.xe[:, None]], axis=1)

    def collocation_states(self) -> np.ndarray:
        """States at the collocation points (nx × Nd), where the NLP imposes its equations."""
        N, d = self.mesh.N, self.mesh.scheme.degree
        return self.X.reshape(self.nx, N, d + 1)[:, :, 1:].reshape(self.nx, N * d)

    def interval_defects(self, rhs: Callable[[np.ndarray, np.ndarray], np.ndarray],
                         rho: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """Local error indicator of each interval: h_k · max |x̂' − rhs(x̂, ϱ̂)| halfway between the nodes, where
        collocation does not impose the ODE (``rhs(states n × nx, ϱ̂ n)`` → n × nx, ``rho(σ)`` → ϱ̂). It scales as
        h^(d+1) and says where to refine."""
        sigma = self.mesh.defect_points()
        values, slopes = self.states(sigma)
        defect = np.abs(slopes - rhs(values.T, rho(sigma)).T)
        h = self.mesh.h
        return h * defect.max(axis=0).reshape(len(h), -1).max(axis=1)


@lru_cache(maxsize=16)
def _located_bases(scheme_name: str, degree: int, edges: bytes, sigma: bytes, derivatives: int
                   ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """(interval of each σ, its length, the state basis and its first ``derivatives`` derivatives there) on the
    mesh ``edges`` of the scheme (float64 bytes, as ``sigma``): they depend on the mesh and the points only, so
    the samples of a re-solve on the same mesh reuse them."""
    mesh = Mesh(np.frombuffer(edges), scheme(scheme_name, degree))
    k, t = mesh.locate(np.frombuffer(sigma))
    return k, mesh.edges[k + 1] - mesh.edges[k], mesh.scheme.bases(t, derivatives)
