"""Stability index of a solution: the second variation of the bending energy under the problem's constraints.

The curve's variations are those of the ``minimize`` transcription (the NLP whose objective is the energy B):
node states, end state and controls, subject to the collocation defects, continuity, path rows, boundary
conditions and gauge (the branch inequalities are inactive). At a KKT point (w, λ) of that NLP the second
variation is the Hessian of the Lagrangian H = ∇²(f + λᵀg) on the null space of the equality Jacobian J;
its number of negative eigenvalues is the index (Maddocks 1984; for a non-singular KKT matrix it equals the
number of negative eigenvalues of [[H, Jᵀ], [J, 0]] minus the number of constraints). A ``stationary``
solution is analysed in the same NLP at the same curve, its multipliers fitted by least squares.

Coordinates: every interval's defects (and path rows) determine its states and part of its controls from its
start state x_0^k; what they leave free (ν_k, from a QR factorisation of the interval's block) and x_0^k make
the interval's coordinates v_k, in which the Hessian and the mass matrix M of the tangent's variation are
per-interval blocks and the constraints are the continuity rows (v_k to x_0^(k+1)) and the few boundary and
gauge rows. The KKT matrix in these coordinates is block tridiagonal with a border (x(1), the boundary rows'
multipliers): its inertia, by block cyclic reduction (:mod:`ocp_elastica.inertia`), gives the number of
eigenvalues of the pencil (Zᵀ H Z, Zᵀ M Z) below any shift σ (the KKT matrix of H − σM), so the index is a
count at σ = −ZERO_TOL, in O(N) work. The smallest eigenvalues come from shift-and-invert block Krylov and
Rayleigh–Ritz, checked by an inertia count (the count at −ε itself where the index covers every wanted one).
Directions are normalised to (1/L)∫₀ᴸ |δT|² ds = 1 (a closed curve's modulo the rigid rotations that its gauge
fixes, :attr:`ocp_elastica.banded._Banded.quotient`: the eigenvalues do not depend on where γ(0) is), so the
eigenvalues are second variations δ²B in energy units. Continuous symmetries that the gauges leave free (the
start point sliding along a closed curve of constant ϱ, a rotation about an axis the end conditions leave
free) are found among the generators of rigid motions and of the shift s → s + ε: a combination that satisfies
the linearised constraints and has a vanishing Rayleigh quotient is a zero mode; the index is counted on the
M-orthogonal complement of the zero modes (their M z as extra rows of the KKT matrix). The dense reduction
(a null-space basis swept forward over the intervals, every eigenvalue of the reduced pencil) is kept as
:func:`dense_analysis`: the tests' reference, and the fallback when the elimination meets a singular pivot.

This module holds the two analyses, the report with its mesh check and the summary lines; the pieces, in the
order the data flows: :mod:`~ocp_elastica.second_variation` (the KKT data and the least-squares multipliers),
:mod:`~ocp_elastica.banded` (the interval coordinates and their KKT matrix), :mod:`~ocp_elastica.eigen` (block
Krylov, Rayleigh–Ritz), :mod:`~ocp_elastica.symmetries` (zero modes, ZERO_TOL), :mod:`~ocp_elastica.reduced_hessian`
(the dense reduction).
"""

from __future__ import annotations

import time

import numpy as np

from . import inertia
from .banded import _Banded, _prolonged
from .eigen import _generalised, _krylov
from .reduced_hessian import _eliminate, _pivots, _reduce
from .second_variation import KKT, solver_kkt
from .second_variation import Sparse, energy_gradient, kkt_point  # noqa: F401  (re-exported)
from .symmetries import ZERO_TOL, _symmetry_candidates, _unlikely_zero, _zero_modes, zero_tolerance
from .symmetries import CONSTRAINT_TOL, LIKELY_ZERO  # noqa: F401  (re-exported)

MESH_TOL = 1e-3  # smallest eigenvalues on the solution and refined meshes agree to this, relative to max(|λ|, ϱ_ref/L)
NORMALISATION = ("(1/L)∫₀ᴸ|δT|² ds = 1, for a closed curve modulo the rigid rotations (min over them); "
                 "eigenvalues = δ²B in energy units")
"""The JSON's ``stability.normalisation``: how a direction is normalised (README, Stability: Directions and units)."""
REPORTED = 5  # eigenvalues reported


def _sparse_analysis(kkt: KKT, want: int = REPORTED, verify: bool = True, lowest: float | None = None,
                     symmetries: bool = True, start: tuple | None = None, zero_tol: float | None = None) -> dict:
    """:func:`analyse` by inertia counts: index = (negative eigenvalues of the KKT matrix of H + ε·M, ε = ZERO_TOL,
    with the zero modes' M-orthogonality as extra rows) − (independent rows); the smallest eigenvalues by
    :func:`_krylov` at −ε (again below the lowest Ritz value if they do not converge), checked by a count at the
    first gap after them
    (every eigenvalue below it found; skipped with ``verify`` false, and ``degenerate`` is then None); ``degenerate``:
    those within ZERO_TOL of 0. ``lowest``: an estimate of the smallest eigenvalue (scaled units; the solution
    mesh's, for the mesh check): with a positive index the first shift goes below it. Without ``symmetries`` no
    zero modes are sought: their eigenvalues (≈ 0) are among the smallest returned. ``start``: the ``directions``
    of a coarser mesh's analysis (below), whose interpolation onto this mesh starts the Krylov iteration when
    this mesh is that one halved (:func:`_prolonged`). ``directions``: the final Ritz vectors as (mesh edges,
    local columns, x(1)), or None. ``zero_tol``: the symmetries' zero-mode tolerance (default
    :func:`~ocp_elastica.symmetries.zero_tolerance`)."""
    space = _Banded(kkt)
    first = _prolonged(space, start)
    modes, zero, near = np.zeros((space.size, 0)), [], None
    candidates = _symmetry_candidates(kkt) if symmetries else None
    f = None
    if candidates is not None and candidates[2].shape[1]:
        counts = None
        if _unlikely_zero(space, candidates):
            # the counts at ±ε' (ε' = zero_tolerance: what a symmetry's second variation may be) in one batched
            # factorisation: equal, no eigenvalue lies within ε' of 0, so there is no zero mode to seek (and none
            # is degenerate)
            eps = zero_tolerance(kkt) if zero_tol is None else zero_tol
            pair = space.shifted(np.array([-eps, eps]), modes)
            counts = space.below(pair, modes)
        if counts is not None and counts[0] == counts[1]:
            f, near = inertia.part(pair, 0), 0
        else:
            near_zero = space.shifted(-ZERO_TOL, modes)  # inverse iteration on the candidates, towards 0
            modes, zero = _zero_modes(kkt, space.coordinates, space.forms, space.size, candidates,
                                      refine=lambda X: space.solve(near_zero, space.mv(X)), tolerance=zero_tol)
    rows = space.mv(modes)
    if f is None:
        f = space.shifted(-ZERO_TOL, rows)
    index = int(space.below(f, rows))
    dimension = space.size - space.n_rows + int(f.null)  # f.null: dependent constraint rows
    want = min(want, dimension - len(zero))
    if index and lowest is not None and lowest < -ZERO_TOL:  # far below the shift, as on the solution's mesh
        start, converged, vectors = lowest, False, None
    else:  # with negative eigenvalues, a few steps to locate them (the count says whether any lie below 0)
        vals, converged, vectors = _krylov(space, f, want, steps=16 if index == 0 else 4, start=first)
        start = vals[0]
    if not converged:  # eigenvalues far below the shift: shift below the lowest Ritz value (counts say when)
        for step in 0.05 * 4.0 ** np.arange(6):
            sigma = start - step * max(abs(start), 1.0)
            f = space.shifted(sigma, rows)
            if space.below(f, rows) == 0:
                break
        else:
            raise inertia.SingularPivot("no shift below the smallest eigenvalue found")
        # started from the located eigenvectors (the mesh check's from the solution mesh's)
        vals, _, vectors = _krylov(space, f, want, start=vectors if first is None else first)
    if len(vals) < want:  # the verifying count needs a gap after the wanted ones: without them it cannot check
        raise inertia.SingularPivot(f"the Krylov iteration found {len(vals)} of the {want} eigenvalues wanted")
    directions = None if vectors is None else (kkt.mesh, *space.local(vectors))
    if not verify:
        return {"index": index, "eigenvalues": vals[:want], "zero_modes": zero, "degenerate": None,
                "dimension": dimension, "method": "inertia", "directions": directions}
    if near is not None and want <= index == int(np.sum(vals < -ZERO_TOL)):
        # every wanted eigenvalue lies below −ε, where the index was counted, and as many Ritz values (each above
        # its eigenvalue) as the count: none was missed, and the ±ε counts gave ``degenerate``
        return {"index": index, "eigenvalues": vals[:want], "zero_modes": zero, "degenerate": near,
                "dimension": dimension, "method": "inertia", "directions": directions}
    gaps = np.nonzero(np.diff(vals) > 1e-6 * np.maximum(np.abs(vals[1:]), 1.0))[0]
    gaps = gaps[gaps >= want - 1]
    cut = 0.5 * (vals[gaps[0]] + vals[gaps[0] + 1]) if len(gaps) else None
    if near is not None:  # the counts at ±ε were taken: only the one at the cut is left
        points = [cut] if cut is not None else []
    else:
        points = [cut] if cut is not None and cut > ZERO_TOL else [ZERO_TOL] + ([cut] if cut is not None else [])
    counts = space.below(space.shifted(np.array(points), rows), rows) if points else np.zeros(0, dtype=int)
    if cut is not None and int(counts[-1]) != gaps[0] + 1:
        raise inertia.SingularPivot("the Krylov eigenvalues missed one (inertia count)")
    if near is not None:
        degenerate = near
    elif points[0] == cut:
        degenerate = int(np.sum(np.abs(vals[:gaps[0] + 1]) <= ZERO_TOL))
    else:
        degenerate = int(counts[0]) - index
    return {"index": index, "eigenvalues": vals[:want], "zero_modes": zero, "degenerate": degenerate,
            "dimension": dimension, "method": "inertia", "directions": directions}


def dense_analysis(kkt: KKT, zero_tol: float | None = None) -> dict:
    """:func:`analyse` by the dense reduced Hessian (every eigenvalue of Zᵀ H Z against Zᵀ M Z): the reference
    the inertia count is tested against, and the fallback when the block elimination meets a singular pivot.
    Cost O((d·N·controls)³). ``zero_tol`` as for :func:`_sparse_analysis`."""
    red = _reduce(kkt)
    H, M = red.hessian, red.mass
    modes, zero = _zero_modes(kkt, red.coordinates, lambda X: (X.T @ H @ X, X.T @ M @ X), H.shape[0],
                              refine=lambda X: np.linalg.solve(H + ZERO_TOL * M, M @ X), tolerance=zero_tol)
    if modes.shape[1]:
        basic, free, K = _pivots((M @ modes).T)
        H, M = _eliminate(H, basic, free, K), _eliminate(M, basic, free, K)
    vals = _generalised(H, M)[0]
    return {"index": int(np.sum(vals < -ZERO_TOL)), "eigenvalues": vals[:REPORTED], "zero_modes": zero,
            "degenerate": int(np.sum(np.abs(vals) <= ZERO_TOL)), "dimension": int(len(vals) + len(zero)),
            "method": "dense", "all_eigenvalues": vals}


def analyse(kkt: KKT, want: int = REPORTED, verify: bool = True, lowest: float | None = None,
            symmetries: bool = True, start: tuple | None = None, directions: bool = False,
            zero_tol: float | None = None) -> dict:
    """The index, the ``want`` smallest eigenvalues (energy units, directions with (1/L)∫|δT|² ds = 1) and the
    zero modes of the second variation at ``kkt``: the index by the inertia of the KKT matrix (block elimination
    over the mesh intervals), the eigenvalues by shift-and-invert, checked by one more inertia count (``verify``);
    the dense reduction (:func:`dense_analysis`) when the elimination meets a singular pivot (``method`` says
    which). ``lowest``: an estimate of the smallest eigenvalue in energy units (where the shift-and-invert starts
    when the index is positive); without ``symmetries`` the zero modes are not sought (their ≈ 0 eigenvalues are
    among those returned). With ``directions`` the result carries the Ritz vectors of the smallest eigenvalues
    (``directions``: None after the dense fallback), which as ``start`` of the analysis of the same problem on
    this mesh with every interval halved start its Krylov iteration there (the mesh check). ``zero_tol``: the
    |δ²B|·L/ϱ_ref below which a symmetry direction is a zero mode (default
    :func:`~ocp_elastica.symmetries.zero_tolerance`)."""
    unit = kkt.stiffness / kkt.length
    with inertia.one_blas_thread():
        try:
            out = _sparse_analysis(kkt, want, verify, None if lowest is None else lowest / unit, symmetries, start,
                                   zero_tol)
        except inertia.SingularPivot as exc:
            out = {**dense_analysis(kkt, zero_tol), "method": f"dense ({exc})", "directions": None}
            out.pop("all_eigenvalues")
    if not directions:
        out.pop("directions")
    return {**out, "eigenvalues": (np.asarray(out["eigenvalues"]) * unit).tolist(),
            "stationarity": kkt.stationarity, "intervals": int(kkt.layout.N)}


def report(solver, refined=None) -> dict | None:
    """``Solution.stability`` of ``solver``'s last solution: :func:`analyse` on its mesh and on a refined one,
    compared (the mesh check). The refined mesh is ``refined``'s (a solved Solver of the same problem on a finer
    mesh) or by default the solution's with every interval halved, at the solution interpolated onto it
    (:func:`solver_kkt` with ``refined``: no solve). None when the solve did not converge. (Every OpenBLAS on one
    thread throughout: :func:`ocp_elastica.inertia.one_blas_thread`.)"""
    with inertia.one_blas_thread():
        return _report(solver, refined, time.perf_counter())


def _report(solver, refined, t0: float) -> dict | None:
    """:func:`report`, started at ``t0``."""
    kkt = solver.kkt()
    if kkt is None:
        return None
    try:
        main = analyse(kkt, directions=True)
        coarse = main.pop("directions")
    except (ValueError, IndexError, np.linalg.LinAlgError) as exc:
        return {"index": None, "stable": None, "eigenvalues": [], "zero_modes": [], "mesh_check": None,
                "message": f"not computed: {exc}", "seconds": time.perf_counter() - t0}
    fine = None
    try:
        fine_kkt = solver_kkt(solver, refined=True) if refined is None else refined.kkt()
        if fine_kkt is not None:
            # what the comparison needs: the index, the three smallest eigenvalues, the zero modes (sought only
            # where the solution mesh has some; a zero eigenvalue elsewhere is among the three and counted), the
            # Krylov iteration started from the solution mesh's eigenvectors. The interpolated point is stationary
            # on the halved mesh only to the discretisation, and a symmetry's second variation there is of that
            # size (3e-6 … 2e-3·ϱ_ref/L at degree 4 on the shipped zero-mode files, where the solution mesh has
            # ≤ 1e-8): within the check's own tolerance of 0 it agrees with the solution mesh's zero mode
            zero_tol = max(zero_tolerance(fine_kkt), MESH_TOL) if refined is None else None
            fine = analyse(fine_kkt, want=3, verify=False, symmetries=bool(main["zero_modes"]),
                           lowest=main["eigenvalues"][0] if main["eigenvalues"] else None, start=coarse,
                           zero_tol=zero_tol)
    except (ValueError, IndexError, np.linalg.LinAlgError):
        fine = None
    unit = kkt.stiffness / kkt.length
    check = None
    if fine is not None:
        # like with like: a zero eigenvalue that no symmetry explains (a fold's) stays among both meshes' smallest
        # and is counted with the zero modes on both (on the solution mesh it is `degenerate`)
        zeros, main_zeros = (len(r["zero_modes"]) + sum(abs(v) <= ZERO_TOL * unit for v in r["eigenvalues"][:3])
                             for r in (fine, main))
        n = min(3, len(main["eigenvalues"]), len(fine["eigenvalues"]))
        a, b = np.array(main["eigenvalues"][:n]), np.array(fine["eigenvalues"][:n])
        diff = float(np.max(np.abs(a - b) / np.maximum(np.maximum(np.abs(a), np.abs(b)), unit))) if n else 0.0
        agree = main["index"] == fine["index"] and main_zeros == zeros and diff <= MESH_TOL
        check = {"intervals": fine["intervals"], "index": fine["index"], "eigenvalues": fine["eigenvalues"][:3],
                 "zero_modes": zeros, "difference": diff, "tolerance": MESH_TOL,
                 "converged": bool(agree), "point": "interpolated" if refined is None else "solved"}
    # undecided when the index is not mesh-converged or a zero eigenvalue is not explained by a symmetry
    stable = None
    if check is not None and check["converged"]:
        stable = False if main["index"] > 0 else (True if main["degenerate"] == 0 else None)
    return {**main, "stable": stable, "mesh_check": check,
            "normalisation": NORMALISATION,
            "seconds": time.perf_counter() - t0}


def saddle_warning(minimize: bool, stability: dict | None) -> str:
    """The text appended to the message of a ``minimize`` result (``minimize`` true) with index > 0 (else "")."""
    if not minimize or not stability or not stability.get("index"):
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
