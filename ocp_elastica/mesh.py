"""The collocation mesh in σ = s/L ∈ [0, 1]: interval edges, the scheme's nodes and collocation points on it,
locating points in it, the certificate's grid, and the halved and refined meshes of the error control."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .collocation import Scheme

MAX_SPLIT = 8  # pieces one interval may be split into per refinement step
SAFETY = 0.25  # aim the refined mesh's estimate at SAFETY · tol


def uniform_mesh(intervals: int) -> np.ndarray:
    """Edges of ``intervals`` equal intervals of [0, 1]."""
    return np.linspace(0.0, 1.0, intervals + 1)


def checked_edges(mesh: object, caller: str) -> np.ndarray:
    """``mesh`` as interval edges in σ: a list of at least 2 finite numbers, strictly increasing from exactly 0
    to exactly 1; else a ``ValueError`` naming ``caller`` (a scalar, an empty list or unsorted edges reached
    numpy's IndexError, CasADi's "Dimensions must be non-negative" or 500 Ipopt iterations on negative
    intervals)."""
    expected = f"{caller}: mesh: expected interval edges in σ = s/L, at least 2 numbers strictly increasing from 0 to 1"
    try:
        edges = np.asarray(mesh, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{expected}, got {type(mesh).__name__} {str(mesh)[:60]!r}") from None
    if edges.ndim != 1 or len(edges) < 2 or not np.all(np.isfinite(edges)):
        raise ValueError(f"{expected}, got {np.array2string(edges, threshold=8)[:80]}")
    if edges[0] != 0.0 or edges[-1] != 1.0 or not np.all(np.diff(edges) > 0):
        raise ValueError(f"{expected}, got edges from {edges[0]:g} to {edges[-1]:g}"
                         + ("" if np.all(np.diff(edges) > 0) else f", not increasing at index "
                            f"{int(np.argmax(np.diff(edges) <= 0)) + 1}"))
    return edges


def halved(mesh: np.ndarray) -> np.ndarray:
    """The mesh with every interval split in two equal halves."""
    return np.sort(np.concatenate([mesh, 0.5 * (mesh[:-1] + mesh[1:])]))


def refined(mesh: np.ndarray, indicators: np.ndarray, estimate: float, tol: float, order: int) -> np.ndarray:
    """Split the intervals whose local indicator exceeds the target max(indicators) · SAFETY · tol / estimate
    into ⌈(indicator / target)^(1/order)⌉ ≤ MAX_SPLIT equal pieces (at least the worst interval is halved)."""
    target = float(np.max(indicators)) * min(1.0, SAFETY * tol / estimate)
    pieces = np.ceil((indicators / max(target, 1e-300)) ** (1.0 / order) - 1e-9).astype(int)
    pieces = np.clip(pieces, 1, MAX_SPLIT)
    pieces[np.argmax(indicators)] = max(2, pieces[np.argmax(indicators)])
    edges = [np.linspace(a, b, m + 1)[:-1] for a, b, m in zip(mesh[:-1], mesh[1:], pieces)]
    return np.append(np.concatenate(edges), 1.0)


@dataclass(frozen=True)
class Mesh:
    """Interval ``edges`` (0 = σ₀ < … < σ_N = 1) with a collocation ``scheme`` on every interval."""

    edges: np.ndarray
    scheme: Scheme

    @property
    def N(self) -> int:
        return len(self.edges) - 1

    @property
    def h(self) -> np.ndarray:
        return np.diff(self.edges)

    def points_at(self, t: np.ndarray) -> np.ndarray:
        """σ of the local coordinates ``t`` ∈ [0, 1] on every interval, interval by interval (N·len(t))."""
        return (self.edges[:-1, None] + self.h[:, None] * np.asarray(t)[None, :]).ravel()

    @property
    def nodes(self) -> np.ndarray:
        """σ of the d + 1 state nodes of every interval (N(d+1))."""
        return self.points_at(self.scheme.tau)

    @property
    def collocation_points(self) -> np.ndarray:
        """σ of the d collocation points of every interval (N·d)."""
        return self.points_at(self.scheme.tau[1:])

    def locate(self, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Interval index k and local coordinate t ∈ [0, 1] of the points ``sigma`` on the mesh."""
        k = np.clip(np.searchsorted(self.edges, sigma, side="right") - 1, 0, self.N - 1)
        return k, (sigma - self.edges[k]) / (self.edges[k + 1] - self.edges[k])

    def certificate_fractions(self) -> np.ndarray:
        """The local coordinates j/(d + 1), j = 0 … d, of the certificate grid on every interval."""
        return np.linspace(0.0, 1.0, self.scheme.degree + 2)[:-1]

    def certificate_grid(self) -> np.ndarray:
        """σ where the certificate compares the collocation curve with its re-integration: d + 2 equally spaced
        points on every mesh interval (its edges included)."""
        return np.append(self.points_at(self.certificate_fractions()), 1.0)

    def defect_points(self) -> np.ndarray:
        """σ halfway between consecutive nodes (and between the last node and the interval's end) of every
        interval, where collocation does not impose the ODE: the points of the local error indicator."""
        tau = self.scheme.tau
        return self.points_at(np.append(0.5 * (tau[:-1] + tau[1:]), 0.5 * (tau[-1] + 1.0)))
