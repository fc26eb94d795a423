"""The stability index and smallest eigenvalues along a branch, warm-started from the previous point's eigenvectors.

Between a branch's mesh-checked points (:mod:`ocp_elastica.continuation`) the second variation changes little
from one point to the next, and so do its smallest eigenpairs. :func:`analyse` computes what
:func:`ocp_elastica.stability.analyse` (without the verifying count and the zero-mode search) does, in the same
coordinates and by the same shift-and-invert block Krylov iteration with Rayleigh–Ritz (its ``_krylov``), but
starts it from the previous point's Ritz vectors (the wanted five and the next two, plus one random column) instead
of a random block, so it converges in a few block steps instead of about seven; it returns the new Ritz vectors
for the next point. (Seven vectors and one random column instead of five and three: the same block of 8, and on
pinned–pinned 2.1 block solves a point instead of 3.3; the 3-fold branch takes 3.05 either way.)

The index is never tracked: it is the inertia count of the KKT matrix of H + εM (ε = ZERO_TOL), the very
factorisation the shift-and-invert iteration needs, so every point's index is exact (Sylvester; Maddocks)
whatever the tracking does. The tracking is checked against it: Ritz values bound the eigenvalues from above
(Cauchy interlacing: the k-th Ritz value ≥ the k-th eigenvalue), so a Krylov space that holds every negative
eigendirection has exactly ``index`` Ritz values below −ε; fewer means an eigenvalue crossed zero outside the
tracked directions (or the tracking did not converge), and the point is then analysed from scratch
(:func:`ocp_elastica.stability.analyse`), as it is when the previous vectors do not fit the new point's mesh.
Coordinates: the vectors are carried in each interval's local columns (its node states and controls), which
do not depend on the per-interval null-space bases the Krylov coordinates are built from.
"""

from __future__ import annotations

import numpy as np

from . import inertia, stability
from .banded import _Banded
from .eigen import _krylov
from .second_variation import KKT
from .symmetries import ZERO_TOL

TRACKED_STEPS = 8  # block steps of a warm-started iteration before the point is analysed from scratch
COLD_STEPS = 16  # block steps from a random block (the first point after a mesh check), as stability's iteration
EXTRA = 1  # random columns added to the previous point's vectors in the start block
KEEP = 2  # Ritz vectors carried to the next point beyond the wanted ones (its start block: want + KEEP + EXTRA)


def analyse(kkt: KKT, previous: tuple[np.ndarray, np.ndarray] | None, want: int = stability.REPORTED,
            lowest: float | None = None) -> tuple[dict, tuple[np.ndarray, np.ndarray] | None]:
    """:func:`ocp_elastica.stability.analyse` (``verify`` and ``symmetries`` off) at ``kkt``, warm-started from
    ``previous`` (the vectors this returned at the branch's previous point, or None: a random start block):
    (the analysis, its ``method`` "inertia (tracked)" or the cold analysis's, the Ritz vectors for the next point
    or None). ``lowest``: the previous point's smallest eigenvalue (energy units), below which the iteration is
    shifted when the index is positive. The index is always the inertia count; the point is analysed from scratch
    when the tracked Ritz values do not hold every negative eigenvalue the count finds, when the iteration does not
    converge, or when no shift below the smallest eigenvalue is found (see the module docstring)."""
    unit = kkt.stiffness / kkt.length
    with inertia.one_blas_thread():
        try:
            got = _tracked(kkt, previous, want, None if lowest is None else lowest / unit)
        except inertia.SingularPivot:
            got = None
    if got is None:
        return stability.analyse(kkt, want=want, verify=False, symmetries=False), None
    out, vectors = got
    return ({**out, "eigenvalues": (np.asarray(out["eigenvalues"]) * unit).tolist(),
             "stationarity": kkt.stationarity, "intervals": int(kkt.layout.N)}, vectors)


def _tracked(kkt: KKT, previous: tuple[np.ndarray, np.ndarray] | None, want: int,
             lowest: float | None) -> tuple[dict, tuple[np.ndarray, np.ndarray]] | None:
    """:func:`analyse` in scaled units, None where the point must be analysed from scratch."""
    space = _Banded(kkt)
    rows = np.zeros((space.size, 0))
    f = space.shifted(-ZERO_TOL, rows)
    index = int(space.below(f, rows))
    dimension = space.size - space.n_rows + int(f.null)
    want = min(want, dimension)
    if index:  # shift-and-invert near −ε would find the eigenvalues near 0 first: shift below the smallest
        if lowest is None:
            return None
        sigma = min(lowest, -ZERO_TOL) - 0.05 * max(abs(lowest), 1.0)
        f = space.shifted(sigma, rows)
        if space.below(f, rows) != 0:
            return None
    y, xe = previous if previous is not None else (None, None)
    warm = (space.from_local(y, xe) if y is not None and y.shape[0] == space.N and y.shape[1] == space.T.shape[1]
            else None)  # None: no previous point, or another mesh's
    rng = np.random.default_rng(0)
    extra = rng.standard_normal((space.size, EXTRA if warm is not None else want + 1))
    start = extra if warm is None else np.hstack([warm, extra])
    vals, converged, vectors = _krylov(space, f, want, start.shape[1], TRACKED_STEPS if warm is not None
                                       else COLD_STEPS, start=start, fill=0, extrapolate=True)
    if (not converged or vectors is None or len(vals) < want
            or int(np.sum(vals < -ZERO_TOL)) != index):
        return None
    return ({"index": index, "eigenvalues": vals[:want], "zero_modes": [], "degenerate": None,
             "dimension": dimension, "method": "inertia (tracked)"}, space.local(vectors[:, :want + KEEP]))


class Tracker:
    """The tracked state along a branch: the last point's Ritz vectors and smallest eigenvalue."""

    def __init__(self) -> None:
        self.vectors: tuple[np.ndarray, np.ndarray] | None = None
        self.lowest: float | None = None

    def analyse(self, kkt: KKT) -> dict:
        """:func:`analyse` at ``kkt`` from the last point's vectors; keeps this point's for the next."""
        out, self.vectors = analyse(kkt, self.vectors, lowest=self.lowest)
        self.lowest = out["eigenvalues"][0] if out["eigenvalues"] else None
        return out
