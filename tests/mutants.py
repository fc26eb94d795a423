"""Plant small bugs in ocp_elastica/ one at a time and check that the test suite catches each of them.

Run from the repository root:  python tests/mutants.py [--list] [--only ID ...] [--timeout SECONDS]

For every mutant the listed replacements are made in the source (each old text must occur exactly once), the
suite runs as ``python -m pytest -x -q`` with PYTHONPATH set to the repository root (the mutated tree), the
tests most likely to catch the bug first (a run of their own), and the first failure stops it. Every touched file is restored from
an in-memory copy (bytes and modification time) after each mutant, also on Ctrl-C or SIGTERM. A table and,
as the last line, ``caught K of N`` are printed; the exit code is 0 only if every mutant was caught.
Extend the list whenever a new equation or output field lands. (If the process is killed with SIGKILL,
``git checkout ocp_elastica`` restores the sources.)
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "ocp_elastica"


@dataclass(frozen=True)
class Mutant:
    """``edits``: (file under ocp_elastica/, old text, new text); ``first``: test files or node ids run first."""

    id: str
    what: str
    edits: tuple[tuple[str, str, str], ...]
    first: tuple[str, ...] = field(default=())


def m(id: str, what: str, file: str, old: str, new: str, *first: str) -> Mutant:
    return Mutant(id, what, ((file, old, new),), tuple(first))


INDEPENDENT = "tests/test_independent.py"
SHIPPED_2D = "tests/test_planar_known.py::test_shipped_planar_problems_certify"
SHIPPED_3D = "tests/test_spatial.py::test_shipped_spatial_problems_certify"
NEWTON = "tests/test_newton.py"
CONTINUATION = "tests/test_continuation.py"
BIFURCATION = "tests/test_bifurcation.py"
FOLDS = "tests/test_fold_location.py"
FIELDS = "tests/test_field_accuracy.py"
DESCENT = "tests/test_descent.py"
ESTIMATE = "tests/test_accuracy.py"
THREADS = "tests/test_threads.py"
BUILD_CACHE = "tests/test_build_cache.py"
FIRST_CALL = "tests/test_first_call.py"

SHARED_EVALUATIONS = "tests/test_shared_evaluations.py"

MUTANTS = [
    # ----------------------------------------------------- per-solve costs cut (issue 10): ϱ and μ evaluated once
    m("shared-certificate-rho-ref", "the planar certificate handed twice the solver's ϱ_ref", "curves/planar.py",
      "rho=at_rho, rho_ref=sc.stiffness,", "rho=at_rho, rho_ref=2 * sc.stiffness,", SHARED_EVALUATIONS),
    m("shared-certificate-rho", "the planar certificate handed ϱ at its grid reversed", "curves/planar.py",
      "rho=at_rho, rho_ref=sc.stiffness,", "rho=at_rho[::-1], rho_ref=sc.stiffness,", SHARED_EVALUATIONS),
    m("shared-spatial-certificate-rho", "the 3-D certificate handed ϱ at its grid 1 % too large", "curves/spatial.py",
      "rho=at_rho, rho_ref=solver.scale.stiffness)", "rho=1.01 * at_rho, rho_ref=solver.scale.stiffness)",
      SHARED_EVALUATIONS),
    m("shared-sinusoid-bound-sign", "a sinusoid's lower bound taken as offset + |amplitude|", "problem.py",
      "return offset - amplitude >= 1 / HUGE and", "return offset + amplitude >= 1 / HUGE and", SHARED_EVALUATIONS,
      "tests/test_cli.py"),
    m("shared-mu-last-sample", "3-D μ from the last sample's tangent", "curves/spatial.py",
      "tangent[:1], a[None, :]", "tangent[-1:], a[None, :]", SHARED_EVALUATIONS),
    # ------------------------------------------------------------------ the estimate's reuse of the fields' states
    m("stale-chained-constants", "the cached chained states reused for other constants", "trajectory.py",
      "np.array_equal(cached[4], key[4]) and ", "", "tests/test_trajectory.py"),
    m("stale-chained-starts", "the cached chained states reused for other starts", "trajectory.py",
      " and np.array_equal(cached[5], key[5])", "", "tests/test_trajectory.py"),
    m("stale-chained-length", "the cached chained states reused for another length and scale", "trajectory.py",
      "if cached[:4] == key[:4] and", "if cached[:2] == key[:2] and", "tests/test_fields_cost.py"),
    # ------------------------------------------------------------------ the chain in one call (issue 10, fields4)
    m("chain-step-order-12", "the chain's state step cut from the order-12 step instead of the order-8 one",
      "reconstruction.py", "full = _step_function(rhs, nx, nk, kind, n_params, DENSE_STEPS)",
      "full = _step_function(rhs, nx, nk, kind, n_params)", "tests/test_fields_cost.py"),
    m("chain-table-columns", "a table's ϱ̂ at the substeps handed to the chain's steps in the wrong order",
      "reconstruction.py", "q = q.reshape(-1, N, m).transpose(1, 2, 0).reshape(N, -1)",
      "q = q.reshape(-1, N, m).transpose(1, 0, 2).reshape(N, -1)", "tests/test_fields_cost.py"),
    # ------------------------------------------------------------------ the paper's equations
    m("rotate90-sign", "J rotates by −90° instead of +90°", "equations.py",
      "return ca.vertcat(-v[1], v[0])", "return ca.vertcat(v[1], -v[0])", SHIPPED_2D),
    m("moment-drop-c", "planar moment without its constant c", "equations.py",
      "return -ca.dot(rotate90(a), gamma) + c", "return -ca.dot(rotate90(a), gamma)", SHIPPED_2D),
    m("moment-sign", "planar moment +⟨Ja, γ⟩ instead of −", "equations.py",
      "return -ca.dot(rotate90(a), gamma) + c", "return ca.dot(rotate90(a), gamma) + c", SHIPPED_2D),
    m("lambda2d-sign", "planar Λ = ½ϱκ² + ⟨a, T⟩", "equations.py",
      "return 0.5 * rho * kappa ** 2 - ca.dot(a, tangent)", "return 0.5 * rho * kappa ** 2 + ca.dot(a, tangent)",
      SHIPPED_2D),
    m("energy-factor", "energy density ϱ|T'|² without the ½", "equations.py",
      "return 0.5 * rho * curvature_squared\n", "return rho * curvature_squared\n", "tests/test_planar_known.py"),
    m("moment3d-sign", "spatial moment γ×a + b instead of a×γ + b", "equations.py",
      "return ca.cross(a, gamma) + b", "return ca.cross(gamma, a) + b", SHIPPED_3D),
    m("mu-sign", "μ = −⟨a×γ + b, T⟩", "equations.py",
      "return ca.dot(spatial_moment(gamma, a, b), tangent)", "return -ca.dot(spatial_moment(gamma, a, b), tangent)",
      SHIPPED_3D),
    m("omega-drop-mu", "Darboux vector without the −μT term (the frame twists)", "equations.py",
      "return (m - ca.dot(m, tangent) * tangent) / rho", "return m / rho", SHIPPED_3D),
    m("frame-omega-sign", "parallel-frame Darboux vector with +κ₁ T×U", "equations.py",
      "return -kappa[0] * ca.cross(tangent, normal) + kappa[1] * normal",
      "return kappa[0] * ca.cross(tangent, normal) + kappa[1] * normal", INDEPENDENT),
    m("lambda3d-sign", "spatial Λ = ½ϱ|T'|² − ⟨a, T⟩", "equations.py",
      "return 0.5 * rho * curvature_squared + ca.dot(a, tangent)",
      "return 0.5 * rho * curvature_squared - ca.dot(a, tangent)", SHIPPED_3D),
    m("necessary-sign", "necessary condition with the moment's sign flipped", "equations.py",
      "return rho * ca.dot(ca.cross(tangent, dtangent), spatial_moment(gamma, a, b) - mu * tangent)",
      "return -rho * ca.dot(ca.cross(tangent, dtangent), spatial_moment(gamma, a, b) - mu * tangent)", INDEPENDENT),
    # ------------------------------------------------------------------ stiffness
    Mutant("spline-natural", "closed tables with a natural instead of a periodic spline", (
        ("stiffness.py", "    if periodic:\n        # unknowns",
         "    natural, periodic = periodic, False\n    if periodic:\n        # unknowns"),
        ("stiffness.py", "(2 * d1 + h[-1]) * h[-2] * delta[-1]) / d1]])\n",
         "(2 * d1 + h[-1]) * h[-2] * delta[-1]) / d1]])\n        if natural:\n"
         "            vals[[0, 1, -2, -1]] = [2.0, 1.0, 1.0, 2.0]\n"
         "            rhs[[0, -1]] = 3 * delta[0], 3 * delta[-1]\n")), (INDEPENDENT,)),
    m("spline-not-a-knot-closed", "closed tables with the open curves' not-a-knot spline", "stiffness.py",
      "periodic = closed and periodic_table(spec[\"values\"])", "periodic = False", INDEPENDENT),
    m("table-drop-cubic", "table pieces without their cubic term", "stiffness.py",
      "return c0 + t * (c1 + t * (c2 + t * c3)), c1 + t * (2 * c2 + 3 * t * c3)",
      "return c0 + t * (c1 + t * c2), c1 + t * 2 * c2", INDEPENDENT, "tests/test_stiffness.py"),
    m("sinusoid-cos", "sinusoid profile with cos instead of sin", "stiffness.py",
      "amplitude * ca.sin(wavenumber * s + phase) + offset", "amplitude * ca.cos(wavenumber * s + phase) + offset",
      SHIPPED_2D),
    m("gaussian-width", "Gaussian bump exp(−(s − ξ)²/σ²) instead of /(2σ²)", "stiffness.py",
      "(2 * width ** 2)", "(width ** 2)", SHIPPED_2D),
    # ------------------------------------------------------------------ certificate
    m("necessary-forced", "necessary_condition.passed forced to True", "certificate.py",
      '"passed": bool(np.min(values) >= -1e-6 * max(np.max(np.abs(values)), 1e-300)),', '"passed": True,',
      INDEPENDENT),
    m("deviation-zero", "planar certificate's re-integration deviation forced to 0", "certificate.py",
      "deviation = float(np.max(np.linalg.norm(re[:, 1:3] - position, axis=1)) / L)", "deviation = 0.0",
      "tests/test_accuracy.py"),
    m("holonomy-sign", "holonomy angle measured the other way round", "certificate.py",
      "h = math.atan2(np.dot(z, np.cross(t, w)), np.dot(z, w)) % (2 * math.pi)",
      "h = math.atan2(np.dot(z, np.cross(w, t)), np.dot(z, w)) % (2 * math.pi)", INDEPENDENT),
    m("cvodes-loose", "certificate's cvodes at rtol 1e-6", "integrate.py", "RTOL = 1e-14", "RTOL = 1e-6",
      SHIPPED_2D),
    m("cert-rtol-factor", "certificate's cvodes rtol 100× looser for a given tol", "integrate.py",
      "CERTIFICATE_FACTOR = 3e-6", "CERTIFICATE_FACTOR = 3e-4",
      "tests/test_certificate_tolerance.py::test_certificate_own_error_below_a_hundredth_of_tol"),
    m("cert-rtol-unclamped", "certificate's cvodes rtol not clamped to [1e-14, 1e-9]", "integrate.py",
      "return min(max(CERTIFICATE_FACTOR * tol, low), high)", "return CERTIFICATE_FACTOR * tol",
      "tests/test_certificate_tolerance.py"),
    # ------------------------------------------------------------------ outputs
    m("equiv1-drop-a", "the +a term dropped from the Equiv1 residual", "equations.py",
      "- lam * tangent - mu * ca.cross(tangent, dtangent) + a)", "- lam * tangent - mu * ca.cross(tangent, dtangent))",
      INDEPENDENT),
    m("kappa-swap", "spatial κ₁ and κ₂ swapped in the output", "curves/spatial.py",
      "curvature = np.column_stack([-np.sum(dtangent * normal, axis=1), -np.sum(dtangent * binormal, axis=1)])",
      "curvature = np.column_stack([-np.sum(dtangent * binormal, axis=1), -np.sum(dtangent * normal, axis=1)])",
      INDEPENDENT),
    m("mu-output-sign", "the reported μ with the wrong sign", "curves/spatial.py",
      '"multipliers": {"a": a, "b": b, "mu": mu, "Lambda": lam_s}',
      '"multipliers": {"a": a, "b": b, "mu": -mu, "Lambda": lam_s}', INDEPENDENT),
    m("a2d-from-multipliers-sign", "planar minimize: a = +mean(λ_γ) instead of −", "curves/planar.py",
      "a_hat = -np.mean(raw.lam_continuity[1:3, :], axis=1)", "a_hat = np.mean(raw.lam_continuity[1:3, :], axis=1)",
      SHIPPED_2D),
    m("b3d-from-multipliers-sign", "spatial minimize: b with the wrong sign", "curves/spatial.py",
      "return np.mean(lam[0:3], axis=1), np.mean(b_all, axis=0)", "return np.mean(lam[0:3], axis=1), -np.mean(b_all, axis=0)",
      SHIPPED_3D),
    m("tangent2d-swap", "planar output tangent (sin θ, cos θ)", "curves/planar.py",
      "np.column_stack([np.cos(theta), np.sin(theta)]), slopes[0] / length",
      "np.column_stack([np.sin(theta), np.cos(theta)]), slopes[0] / length", SHIPPED_2D),
    m("curvature2d-units", "planar curvature without the 1/L of the scaling", "curves/planar.py",
      "np.sin(theta)]), slopes[0] / length", "np.sin(theta)]), slopes[0]", SHIPPED_2D),
    # ------------------------------------------------------------------ model, refinement, validation
    m("turning-off-by-one", "closure θ(L) − θ(0) = 2π(k + 1)", "models.py",
      'add("closure.theta", 2 * math.pi * k,', 'add("closure.theta", 2 * math.pi * (k + 1),',
      "tests/test_planar_known.py"),
    m("no-halving", "a first mesh on which Ipopt fails is not halved", "refinement.py",
      "solver, sol = _retry_halved(problem, mon, step, solver, sol, history, spent, retries)",
      "solver, sol = _retry_halved(problem, mon, step, solver, sol, history, spent, 0)", "tests/test_accuracy.py"),
    m("estimate-zero", "the position error estimate forced to 0", "refinement.py",
      '    estimate["energy"] = float(de)\n    return estimate\n',
      '    estimate["energy"] = float(de)\n    estimate["position"] = 0.0\n    return estimate\n',
      "tests/test_accuracy.py::test_the_halved_mesh_fallback_is_honest", FIELDS),
    m("accept-far-ends", "end points further apart than L accepted", "problem.py",
      "        if gap > length * (1 + 1e-12):\n", "        if False:\n", "tests/test_mutations.py"),
    m("accept-nonpositive", "a non-positive stiffness accepted", "problem.py",
      "    if np.any(bad):\n", "    if False:\n", "tests/test_mutations.py"),
    m("accept-unsorted-table", "an unsorted table accepted", "problem.py",
      "    if np.any(steps <= 0):\n", "    if False:\n", "tests/test_mutations.py"),
    # ------------------------------------------------------------------ added with the guesses, connections, exports
    m("arc-turning-branch", "the arc guess takes the most bent of its turning branches", "guesses.py",
      "if best is None or bend < best[0] * (1 - 1e-9):", "if best is None or bend > best[0] * (1 + 1e-9):",
      "tests/test_guesses.py"),
    m("pendulum-drop-damping", "pendulum residual without the ϱ'θ' term", "equations.py",
      "return rho * ddtheta + drho * dtheta - ca.dot(a, rotate90(tangent))",
      "return rho * ddtheta - ca.dot(a, rotate90(tangent))", "tests/test_connections.py"),
    m("filament-sign", "filament velocity +ϱ T×T'", "equations.py",
      "return -rho * ca.cross(tangent, dtangent) - c2 * drho * tangent",
      "return rho * ca.cross(tangent, dtangent) - c2 * drho * tangent", "tests/test_connections.py"),
    m("inflection-line-sign", "inflection line ⟨Ja, x⟩ = −c", "equations.py",
      "return (ca.dot(rotate90(a), point) - c) / ca.norm_2(a)",
      "return (ca.dot(rotate90(a), point) + c) / ca.norm_2(a)", "tests/test_connections.py"),
    m("filament-nan-raises", "the filament fit of NaN samples left to lstsq (LinAlgError out of Solver.solve)",
      "connections.py", "    if not all(np.all(np.isfinite(x)) for x in (position, tangent, dtangent, rho, drho)):",
      "    if False:", "tests/test_connections.py"),
    m("obj-radius-law", "OBJ round wire with r ∝ ϱ^(1/3)", "export.py",
      '"quartic-root": 0.25', '"quartic-root": 1 / 3', "tests/test_export.py"),
    m("inertia-no-constraints", "stability index without subtracting the KKT matrix's constraint rows", "banded.py",
      "return f.negative - (self.n_rows + rows.shape[1] - f.null)", "return f.negative - (rows.shape[1] - f.null)",
      "tests/test_stability.py"),
    m("inertia-hessian-sign", "stability analysis of −H instead of the Hessian of the Lagrangian", "banded.py",
      "self.h = sym(np.swapaxes(T, 1, 2) @ iv.hessian @ T)", "self.h = -sym(np.swapaxes(T, 1, 2) @ iv.hessian @ T)",
      "tests/test_stability.py"),
    m("normal-equations-coupling-dropped", "least-squares multipliers without the defect rows' coupling to the "
      "previous interval's continuity rows (back substitution)", "second_variation.py",
      "        lp[1:] -= self.PW @ c[:-1]\n", "", "tests/test_stability.py::test_multipliers_are_the_dense_least_squares_solution"),
    m("null-space-sign", "the interval null spaces with the node states' elimination of the wrong sign",
      "banded.py", "basis = np.concatenate([-Eu @ Z, Z], axis=1)", "basis = np.concatenate([Eu @ Z, Z], axis=1)",
      "tests/test_stability.py"),
    m("prolongation-halves", "the mesh check's Krylov start interpolated onto the wrong half of each interval",
      "banded.py", "lagrange_basis(t, 0.5 * (half + t)).T", "lagrange_basis(t, 0.5 * (1 - half + t)).T",
      "tests/test_stability.py::test_prolonged_ritz_vectors_are_the_halved_mesh_eigenvectors"),
    m("one-blas-thread-first-library", "only the first OpenBLAS found (CasADi's copy) held to one thread",
      "inertia.py", "                    found.append((get, put))\n                    break\n",
      "                    return ((get, put),)\n", "tests/test_stability.py::test_one_blas_thread_holds_numpys_openblas"),
    m("zero-modes-skipped-unequal", "no zero-mode search whenever the count at +ε is not below the one at −ε "
      "(instead of only when they agree)", "stability.py", "        if counts is not None and counts[0] == counts[1]:\n",
      "        if counts is not None and counts[0] <= counts[1]:\n",
      "tests/test_stability.py::test_zero_modes_found_whichever_step_comes_first"),
    m("likely-zero-inverted", "the counts at ±ε taken first where a symmetry is likely a zero mode, the search first "
      "elsewhere", "symmetries.py", "return bool(np.min(np.abs(q)) > LIKELY_ZERO)",
      "return bool(np.min(np.abs(q)) <= LIKELY_ZERO)",
      "tests/test_stability.py::test_zero_modes_found_whichever_step_comes_first"),
    m("negative-verify-unchecked", "the count at −ε taken as the verification of the wanted negative eigenvalues "
      "without checking that as many Ritz values lie below it", "stability.py",
      "    if near is not None and want <= index == int(np.sum(vals < -ZERO_TOL)):",
      "    if near is not None and want <= index:",
      "tests/test_stability.py::test_a_missed_negative_eigenvalue_is_refused"),
    m("batch-part-first", "one matrix of a batched factorisation taken with the first matrix's couplings",
      "inertia.py", "_Level(lev.inv[i], lev.left[i], lev.right[i], lev.border[i], lev.m, lev.inv_left[i], lev.right_inv[i],",
      "_Level(lev.inv[i], lev.left[0], lev.right[0], lev.border[0], lev.m, lev.inv_left[0], lev.right_inv[0],",
      "tests/test_stability.py::test_block_elimination_inertia_and_solve_against_numpy"),
    m("definite-pivots-unchecked", "the Cholesky-checked (definite) elimination accepting indefinite pivots",
      "inertia.py", "            raise SingularPivot(\"a pivot block of the block elimination is not positive definite\") from None",
      "            e = np.abs(np.linalg.eigvalsh(blocks))",
      "tests/test_stability.py::test_block_elimination_inertia_and_solve_against_numpy"),
    m("inertia-pivots-uncounted", "block elimination counting only the border's negative eigenvalues", "inertia.py",
      "        negative += neg\n", "        negative += 0 * neg\n", "tests/test_stability.py"),
    m("hv-end-coupling-sign", "the Hessian product subtracting the end state's couplings to the intervals",
      "banded.py", "        top[k] += hx @ xe\n", "        top[k] -= hx @ xe\n",
      "tests/test_stability.py::test_hessian_product_with_end_state_couplings_against_the_assembled_matrix"),
    m("dense-tail-one-sided", "the merged tail block of the reduction without the transposes of its super-diagonal "
      "blocks", "inertia.py",
      "            T[..., 0, (i + 1) * g:(i + 2) * g, i * g:(i + 1) * g] = _t(E[..., i, :, :])\n", "            pass\n",
      "tests/test_stability.py::test_block_elimination_inertia_and_solve_against_numpy"),
    m("private-pivots-uncounted", "the private blocks (ν_k) eliminated before the levels without their negative "
      "eigenvalues counted", "inertia.py", "return Factorisation(inner.negative + neg, inner.null",
      "return Factorisation(inner.negative + 0 * neg, inner.null",
      "tests/test_stability.py::test_block_elimination_with_private_parts_against_numpy"),
    m("private-solve-border-skipped", "a solve with private parts leaving their couplings off the border's "
      "right-hand side", "inertia.py",
      "r[:, p.keep] - c[:, :k], rb - np.sum(c[:, k:], axis=0))", "r[:, p.keep] - c[:, :k], rb)", "tests/test_stability.py::test_block_elimination_with_private_parts_against_numpy"),
    m("mesh-check-controls-misplaced", "the mesh check's controls interpolated at the wrong points of the halved mesh",
      "second_variation.py", "curve.controls(grid.collocation_points)", "curve.controls(np.sqrt(grid.collocation_points))",
      "tests/test_stability.py"),
    m("mesh-check-zero-modes-uncounted", "the mesh check forgets the refined mesh's zero modes found by the search",
      "stability.py", '(len(r["zero_modes"]) + sum(',
      '((len(r["zero_modes"]) if r is main else 0) + sum(', "tests/test_stability.py"),
    m("split-re-export-dropped", "ocp_elastica.stability.kkt_point no longer importable after its move to "
      "second_variation.py", "stability.py",
      "from .second_variation import Sparse, energy_gradient, kkt_point  # noqa: F401  (re-exported)",
      "from .second_variation import Sparse, energy_gradient  # noqa: F401  (re-exported)", "tests/test_structure.py"),
    m("split-import-cycle", "the KKT data module importing the analysis that imports it (an import cycle)",
      "second_variation.py", "from .mesh import Mesh, halved\n",
      "from .mesh import Mesh, halved\nfrom . import stability  # noqa: F401\n", "tests/test_structure.py"),
    m("point-derivatives-no-boundary-hessian", "the analysis' Hessian of the Lagrangian without the boundary rows' "
      "curvature (PointDerivatives)", "transcription.py",
      "np.concatenate([hk, np.asarray(hb.nonzeros())]))",
      "np.concatenate([hk, 0 * np.asarray(hb.nonzeros())]))", "tests/test_stability.py"),
    m("gauge-rotation-sign", "the rotation into the closed space gauge turns the other way", "curves/shooting.py",
      "return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])", "return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])",
      "tests/test_geometry.py"),
    m("stationary-max-iter", "stationary mode with the minimize mode's iteration limit", "curves/modes.py",
      "max_iter=STATIONARY_MAX_ITER,", "max_iter=None,", "tests/test_geometry.py"),
    m("known-figure-eight-any-profile", "the figure-eight closed form named for any stiffness", "curves/planar.py",
      'problem.curve["turning_number"] == 0 and problem.stiffness["profile"] == "constant"',
      'problem.curve["turning_number"] == 0', "tests/test_geometry.py"),
    m("layout-kappa-swap", "the CSV's 3-D curvature columns swapped", "curves/layouts.py",
      '("kappa1", "kappa2")', '("kappa2", "kappa1")',
      "tests/test_export.py::test_csv_curvature_columns_are_what_their_names_say"),
    m("bvp-energy-start", "solve_bvp peer with the energy quadrature started off zero", "curves/planar.py",
      "return ca.vertcat(ya[:nx] - setup.x0(p), ya[nx],", "return ca.vertcat(ya[:nx] - setup.x0(p), ya[nx] - 1e-6,",
      "tests/test_baseline_bvp.py"),
    m("newton-schur-sign", "Schur complement J_RB + J_RI A⁻¹ J_EB", "newton.py",
      "                 - np.bincount(self.c_slot,", "                 + np.bincount(self.c_slot,", NEWTON),
    m("newton-drop-coupling", "Newton's back-substitution without the mesh-point coupling", "newton.py",
      "dw[self.I] = -y - np.matmul(coupled, db[self.shared_o][:, :, None])[:, :, 0]",
      "dw[self.I] = -y", NEWTON),
    m("newton-drop-direct", "Schur complement without the direct block J_RB", "newton.py",
      "schur = (np.bincount(self.s_slot, values[self.s_nz], minlength=n_slots)",
      "schur = (0 * np.bincount(self.s_slot, values[self.s_nz], minlength=n_slots)", NEWTON),
    m("newton-chord-sign", "a chord step (the kept factorisation) solves J₀ δw = +g", "newton.py",
      "np.matmul(frozen.inverse, g[self.E][:, :, None])", "np.matmul(frozen.inverse, -g[self.E][:, :, None])",
      "tests/test_newton.py::test_predicted_re_solves_give_the_cold_solution_at_the_new_parameter"),
    m("resolve-predictor-sign", "the re-solve's predictor extrapolates backwards (its weights at −t)", "solve.py",
      "math.prod((t - b) / (a - b)", "math.prod((-t - b) / (a - b)",
      "tests/test_newton.py::test_the_secant_predictor_is_second_order_in_the_step"),
    m("newton-branch-unchecked", "Newton accepts a root on the wrong branch of the end conditions", "newton.py",
      "if branch.size and np.min(branch) < -tol:", "if branch.size and np.min(branch) < -np.inf:", NEWTON),
    m("sparse-duplicates-lost", "repeated entries of an assembled sparse matrix all added into its first",
      "transcription.py", "group = np.cumsum(first) - 1", "group = np.cumsum(first) * 0", NEWTON),
    m("bases-second-derivative", "the one-pass Lagrange basis's second derivative without the product rule's 2",
      "collocation.py", "ddp = ddp * g + 2 * dp * slope", "ddp = ddp * g + dp * slope", "tests/test_trajectory.py"),
    m("defects-drop-h", "collocation defects without the interval's width h (x' = f instead of x' = h·f in τ)",
      "transcription.py", "outputs = [h * dynamics - slopes,", "outputs = [dynamics - slopes,", SHIPPED_2D),
    m("orient-normal-turn", "the rotated guess's normal turned the wrong way about T", "curves/spatial.py",
      "normal = math.cos(turn) * normal + math.sin(turn) * np.cross(tangent, normal)",
      "normal = math.cos(turn) * normal - math.sin(turn) * np.cross(tangent, normal)", NEWTON),
    # ------------------------------------------------------------------ added with tries, deflation and explore
    m("deflation-step-sign", "deflated Newton step scaled by 1/(1 + ∇Mᵀδ/M)", "explore.py",
      "denominator = 1 - float(grad @ step) / M", "denominator = 1 + float(grad @ step) / M", "tests/test_explore.py"),
    m("deflation-off", "a found root is never deflated (mask stays 0)", "explore.py",
      "self.mask[self.count] = 1.0", "self.mask[self.count] = 0.0", "tests/test_explore.py"),
    m("tries-retry-every-guess", "every try's guess is solved again on halved meshes when Ipopt fails on the first",
      "tries.py", "sol = solve(pr, step, RETRIES if own else 0)", "sol = solve(pr, step, RETRIES)",
      "tests/test_explore.py::test_only_the_own_guess_is_retried_on_halved_meshes"),
    m("field-error-no-line", "a refusal found after validation (the shooting guess) without its line", "problem.py",
      '        text = Path(problem.source).read_text(encoding="utf-8")', "        text = None",
      "tests/test_cli.py::test_unintegrable_shooting_guess_is_an_input_error"),
    m("torus-knot-common-factor", "a torus_knot guess with p and q sharing a factor (the (1, 2) knot traced twice) accepted",
      "problem.py", "        if common > 1:  # the curve would run", "        if False:  # the curve would run",
      "tests/test_cli.py::test_bad_spatial_input_exit_2"),
    m("tuple-refused", "a tuple where the file has a list (ends__end__position=(0.4, 0)) refused as 'got tuple'",
      "plain.py", "if isinstance(value, (list, tuple)):  # a tuple", "if isinstance(value, list):  # a tuple",
      "tests/test_numpy_values.py"),
    m("empty-output-folder", "-o '' accepted: every command wrote into the current folder", "outputs.py",
      "    if not text.strip():\n", "    if False:\n", "tests/test_cli.py::test_an_empty_output_folder_is_refused"),
    m("branch-legend-inside", "the bifurcation diagram's legend inside the axes (\"best\"), over points when they fill them",
      "branch_plot.py", 'fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=8, frameon=False)',
      'ax.legend(handles, labels, loc="best", fontsize=8)',
      "tests/test_continuation.py::test_the_diagrams_legend_covers_no_point_of_the_branch"),
    m("helix-left-handed-advance", "a left-handed helix (turns < 0) with a pitch advances against the chord",
      "guesses.py", 'advance = ini["pitch"] * abs(n) if ini["pitch"] else', 'advance = ini["pitch"] * n if ini["pitch"] else',
      "tests/test_guesses.py::test_a_helix_of_negative_turns_is_the_mirror_image_of_the_positive_one"),
    m("tries-no-slide", "closed curves of constant ϱ compared without the shift quotient", "tries.py",
      "if a.closed and constant:", "if False:", "tests/test_explore.py"),
    m("tries-no-mirror", "planar curves compared without the reflection κ → −κ", "tries.py",
      "for m in ((1, -1) if layout_for(a.dimension).in_plane else (1,))]", "for m in (1,)]", "tests/test_explore.py"),
    m("tries-highest-energy", "minimize answers the highest-energy stable curve", "tries.py",
      "by_energy = sorted(distinct, key=lambda d: d.attempt.solution.energy)",
      "by_energy = sorted(distinct, key=lambda d: -d.attempt.solution.energy)", "tests/test_explore.py"),
    m("tries-stationary-last", "stationary mode answers the last distinct curve, not the default guess's", "tries.py",
      "        return distinct[0]\n", "        return distinct[-1]\n", "tests/test_explore.py"),
    m("tries-accept-zero", "[initial] tries = 0 accepted", "problem.py",
      'low=1 if key == "tries" else 0', "low=0", "tests/test_explore.py"),
    m("perturbation-no-cosine", "open-curve perturbations without the cosines that turn pinned ends", "guesses.py",
      "1 - cosine if closed else cosine", "1 - cosine", "tests/test_explore.py"),
    # ------------------------------------------------------------------ minimize re-solves: Newton on the KKT system
    m("kkt-hessian-sign", "the Hessian of the Lagrangian enters the KKT matrix with the wrong sign", "kkt.py",
      "hessian = upper + ca.triu(upper, False).T", "hessian = -(upper + ca.triu(upper, False).T)", "tests/test_kkt.py"),
    m("kkt-inertia-unchecked", "a KKT point with too many negative eigenvalues accepted as a minimiser", "kkt.py",
      "if null or negative != self.n_eq:", "if null:", "tests/test_kkt.py"),
    m("kkt-null-space-sign", "the reduced Hessian's correction of a private block's solve subtracted", "kkt.py",
      "x += Z @ (reduced_inverse", "x -= Z @ (reduced_inverse", "tests/test_kkt.py"),
    # ------------------------------------------------------------------ cheaper re-solves
    m("kkt-anderson-sign", "the Anderson proposal adds the combination of earlier steps instead of subtracting it",
      "kkt.py", "return z + d - gamma @ (z - np.asarray(self._z) + dD)",
      "return z + d + gamma @ (z - np.asarray(self._z) + dD)", "tests/test_resolve_cost.py"),
    m("kkt-dense-border-dropped", "the dense chord solve forgets the private parts' coupling to the border",
      "kkt.py", "(u - f.kc @ x - f.kf @ xb[:, None])", "(u - f.kc @ x)", "tests/test_kkt.py"),
    m("kkt-never-densified", "a factorisation carried into later re-solves keeps solving by the block elimination",
      "kkt.py", "            self._blocks.densify(factors)\n", "            pass\n", "tests/test_resolve_cost.py"),
    m("kkt-polish-below-rounding", "the chord steps polish to 1e-2 × tol, below the residual's rounding floor",
      "kkt.py", "POLISH = 1e-1\n", "POLISH = 1e-2\n", "tests/test_resolve_cost.py"),
    m("kkt-no-fallback", "a prediction whose first chord step fails is kept (full steps from it)", "kkt.py",
      "if fallback is not None and residual > tol:", "if False:", "tests/test_resolve_cost.py"),
    m("kkt-start-unevaluated-fallback", "a re-solve with a prediction still evaluates the last solution's residual",
      "kkt.py", "            if fallback is not None and not np.all(np.isfinite(F)):\n",
      "            if fallback is not None:\n                self._residual(fallback[:n_w], p, fallback[n_w:])\n"
      "            if fallback is not None and not np.all(np.isfinite(F)):\n", "tests/test_resolve_cost.py"),
    m("kkt-nan-prediction-kept", "a prediction with a non-finite residual is not replaced by the last solution",
      "kkt.py", "            if fallback is not None and not np.all(np.isfinite(F)):\n",
      "            if False:\n", "tests/test_resolve_cost.py"),
    m("certificate-end-moment-of-start", "a planar certificate's end moment gap is the start's", "certificate.py",
      "lambda i: float(moments[i, 0])", "lambda i: float(moments[0, 0])", "tests/test_certificate_tolerance.py"),
    m("newton-no-fallback", "a stationary prediction whose first chord step fails is kept (full steps from it)",
      "newton.py", "if fallback is not None:  # the first chord step", "if False:  # the first chord step",
      "tests/test_resolve_cost.py"),
    m("newton-nan-prediction-kept", "a stationary prediction with a non-finite residual is not replaced",
      "newton.py", "if fallback is not None and not np.isfinite(residual):", "if False:", "tests/test_resolve_cost.py"),
    m("newton-prediction-compared", "a stationary re-solve with a kept factorisation still compares two residuals",
      "solve.py", "if self.newton.has_kept:  # its chord steps decide", "if False:  # its chord steps decide",
      "tests/test_resolve_cost.py"),
    m("integrate-buffer-order", "cvodes' states read from the buffer in the wrong order (nx × n as n × nx)",
      "integrate.py", "[0].reshape(len(grid) - 1, nx)", "[0].reshape(nx, len(grid) - 1).T",
      "tests/test_resolve_cost.py"),
    m("resolve-stiffness-kept", "a re-solve with new stiffness numbers keeps the old profile", "solve.py",
      "if problem.stiffness == self.problem.stiffness and problem.length == self.problem.length:",
      "if problem.length == self.problem.length:", "tests/test_kkt.py"),
    m("resolve-length-kept", "a re-solve at a new length keeps the old scales and ϱ̂", "solve.py",
      "if problem.stiffness == self.problem.stiffness and problem.length == self.problem.length:",
      "if problem.stiffness == self.problem.stiffness:", "tests/test_resolve_cost.py"),
    m("kkt-secant-lambda-kept", "the prediction extrapolates w but keeps the last multipliers", "solve.py",
      "weights @ np.asarray([c[2] for c in kept])", "kept[-1][2]",
      "tests/test_resolve_cost.py"),
    m("integrator-unscaled-reuse", "a scaled grid reuses the integrator without scaling the ODE", "integrate.py",
      '"ode": c * ode if scaled else ode', '"ode": ode', "tests/test_resolve_cost.py"),
    m("rescaling-in-cold-solves", "a cold solve may reuse an integrator built for a scaled grid (history-dependent)",
      "solve.py", "integrate.rescaling(self._solves > 0)", "integrate.rescaling(True)", "tests/test_resolve_cost.py"),
    m("rescaling-never", "a re-solve at a new length builds a new integrator", "solve.py",
      "integrate.rescaling(self._solves > 0)", "integrate.rescaling(False)", "tests/test_resolve_cost.py"),
    m("rescaling-scope-ignored", "outside rescaling() a scaled grid reuses the integrator", "integrate.py",
      'scaled = getattr(_scope, "rescaling", False)', "scaled = True", "tests/test_resolve_cost.py"),
    m("resolve-quadratic-dropped", "three solves on a line predict by the secant of the last two only", "solve.py",
      "                nodes.insert(0, tau)\n", "                pass\n", "tests/test_resolve_cost.py"),
    m("replace-local-no-positivity", "a stiffness change by replace() not checked for ϱ > 0 on [0, L]", "problem.py",
      "            _check_stiffness_positive(check, problem)\n", "            pass\n", "tests/test_resolve_cost.py"),
    # ------------------------------------------------------------------ continuation
    m("natural-parameter", "the corrector at fixed λ (natural-parameter continuation, stuck at folds)",
      "corrector.py", "z = self.solve(w, lam, p, t, tw, tl, -np.append(r, arc))",
      "z = self.solve(w, lam, p, t, 0 * tw, tl, -np.append(r, tl * (lam - lam_pred)))", CONTINUATION),
    m("guess-file-without-tangent", "the continuation's start guess file written without the tangents",
      "solution.py", '("dimension", *GUESS_SAMPLES, "multipliers")', '("dimension", "s", "position", "curvature", "multipliers")',
      "tests/test_continuation.py"),
    m("natural-steps-only-near-folds", "the fixed-λ Newton correction taken where the branch is flat in λ, not steep",
      "continuation.py", "abs(state.tangent[1]) < NATURAL:", "abs(state.tangent[1]) >= NATURAL:", CONTINUATION),
    m("parameter-column-sign", "the bordered matrix with −∂g/∂λ", "corrector.py",
      "return (self._evaluate(lam + h) - self._evaluate(lam - h)) / (2 * h)",
      "return (self._evaluate(lam - h) - self._evaluate(lam + h)) / (2 * h)", CONTINUATION),
    m("fold-test-sign", "folds detected where λ̇ keeps its sign", "continuation.py",
      "fold = old.tangent[1] * new.tangent[1] < 0", "fold = old.tangent[1] * new.tangent[1] > 0", CONTINUATION),
    m("fold-locate-midpoint", "a fold's value the mean of its step's end values", "folds.py",
      "return Fold(w, lam, tangent, s, its, curvature, delta, direction, vertex[0], vertex[1])",
      "return Fold(w, lam, tangent, s, its, curvature, delta, direction, 0.5 * (old.lam + new.lam), vertex[1])",
      FOLDS),
    m("bifurcation-locate-midpoint", "a bifurcation placed at the middle of its step", "continuation.py",
      "s = (a * fb - b * fa) / (fb - fa) if fb != fa else 0.5 * (a + b)", "s = 0.5 * h", BIFURCATION),
    m("bifurcation-error-wrong-eigenvalue", "a bifurcation's parameter_error from the halved mesh's eigenvalue above "
      "the crossing one", "continuation.py", 'symmetries=self.symmetries)["eigenvalues"],\n                          n)',
      'symmetries=self.symmetries)["eigenvalues"],\n                          n + 1)', BIFURCATION),
    m("continue-summary-without-error", "the continue summary's (and progress line's) events without their "
      "parameter_error", "branch.py", 'bound = "" if self.error is None else f" ± {self.error:.2g}"', 'bound = ""',
      FOLDS),
    m("fold-value-at-the-point", "a fold's value the λ of the corrector's point nearest to it, not the fit's extreme "
      "(1.4e-9 off on the symmetric strip, where the fold is close to a bifurcation)", "folds.py",
      "return self.lam if self.vertex is None else self.vertex", "return self.lam", FOLDS),
    m("fold-error-without-mesh", "a fold's parameter_error without the halved mesh's shift of the fold",
      "continuation.py", "None if mesh is None else found.algebraic + mesh)", "None if mesh is None else found.algebraic)",
      FOLDS),
    m("fold-fit-along-the-points-tangent", "a fold's fit along the tangent at the secant's point (at a fold close to "
      "a bifurcation, the crossing branch's), not the step end's", "folds.py",
      "vertex = _vertex(bordered, w, lam, direction, curvature, delta, tol)",
      "vertex = _vertex(bordered, w, lam, tangent, curvature, delta, tol)", FOLDS),
    m("fold-parabola-value", "a fold's value the parabola's vertex, not the quartic's extreme", "folds.py",
      "value = float(np.polyval(quartic, top))", "value = float(np.polyval(quadratic, parabola_top))", CONTINUATION),
    m("mesh-check-own-start", "the mesh check's solve started from its own previous point", "continuation.py",
      "                self.fine._warm = self.fine._interpolated_w(self.solver.warm_trajectory)\n", "", CONTINUATION),
    m("closed-loop-ignored", "a branch that closes on itself is never stopped", "continuation.py",
      "return distance <= 0.5 * state.point.step", "return False", CONTINUATION),
    m("holonomy-row-sign", "the holonomy row ⟨U(1), +sin h·W + cos h·T×W⟩ (holonomy −h)", "models.py",
      "-ca.sin(h) * w + ca.cos(h) * tw", "ca.sin(h) * w + ca.cos(h) * tw",
      "tests/test_continuation_3d.py::test_solver_re_solves_a_new_holonomy_warm_on_its_branch"),
    m("holonomy-branch-baked", "the holonomy's branch row keeps the built value of h", "models.py",
      "ca.cos(pb[i]) * w + ca.sin(pb[i]) * tw", "ca.cos(holonomy) * w + ca.sin(holonomy) * tw",
      "tests/test_continuation_3d.py::test_solver_re_solves_a_new_holonomy_warm_on_its_branch"),
    m("closure-branch-sign-only", "closed 3-D stationary: the branch row ⟨T(L), e₁⟩ (blind to T(L)'s reflection about b)",
      "models.py", "closure_tangent_branch(xe[3:6], constants(G)[1])", "xe[3]", "tests/test_closure_branch.py"),
    m("phase-condition-off", "no phase condition when a free symmetry makes ∂g/∂w singular", "corrector.py",
      "self.null = self._kernel(w, p) or self.null", "self.null = None",
      "tests/test_continuation_3d.py::test_constant_stiffness_holonomy_curve_continues_through_its_slide_symmetry"),
    m("tries-interrupt-not-acknowledged", "the tries' Ctrl-C not acknowledged before writing the best curve",
      "cli.py", "        acknowledge()\n", "", "tests/test_explore.py::test_tries_ctrl_c_writes_the_best_of_the_finished_tries"),
    m("tracking-trusts-its-ritz-values", "tracked eigenvalues kept when they miss a negative one the inertia count finds",
      "tracking.py", " or int(np.sum(vals < -ZERO_TOL)) != index", "", "tests/test_tracking.py"),
    m("tracking-regular-tangent-sign", "a steep step's tangent not oriented along the previous one",
      "corrector.py", "sign = 1.0 if self.theta * float(z[:-1] @ previous[0]) + previous[1] >= 0 else -1.0",
      "sign = 1.0", CONTINUATION),
    m("index-change-ignored", "a change of the index without a fold is not reported", "continuation.py",
      "changed = i0 is not None and i1 is not None and i0 != i1", "changed = False", BIFURCATION),
    m("bifurcation-wrong-eigenvalue", "a bifurcation located on the eigenvalue above the crossing one",
      "continuation.py", "return float(eigenvalues[n]) if", "return float(eigenvalues[n + 1]) if", BIFURCATION),
    m("bifurcation-few-iterations", "a bifurcation located by one secant step", "continuation.py",
      "BIFURCATION_ITERATIONS = 8", "BIFURCATION_ITERATIONS = 1", BIFURCATION),
    m("branch-points-all-stable", "points between the mesh checks called stable whatever their index",
      "continuation.py", 'stable = False if out["index"] > 0 else (True if near == 0 else None)', "stable = True",
      BIFURCATION),
    Mutant("no-mesh-check-at-the-end", "the branch's last point keeps its one-mesh analysis (neither checked when "
           "accepted on the target nor re-solved at the end)",
           (("continuation.py", "self._certify(w, lam, check=finished)", "self._certify(w, lam)"),
            ("continuation.py", "self._check_last(self._follow(start))", "self._follow(start)")), (BIFURCATION,)),
    m("affine-line-sign", "p(λ) on the line with the slope's sign flipped", "corrector.py",
      "return p0 + (lam - lam0) * dp", "return p0 - (lam - lam0) * dp", CONTINUATION),
    # ------------------------------------------------------------------ every field within tol (issue 10 §1)
    m("gbs-no-extrapolation", "the reconstruction's midpoint rule without its extrapolation (order 2)",
      "reconstruction.py", "    x, correction = table[-1][:nx],", "    x, correction = table[0][:nx],", FIELDS),
    m("fields-from-polynomials", "planar samples read off the polynomials again", "curves/planar.py",
      "values, slopes = raw.dense(s / L, self.el_rhs, k_hat, *solver.stiffness_data)",
      "values, slopes = raw.states(s / L)", FIELDS),
    m("chain-stiffness-shifted", "the certificate grid's chained steps take ϱ̂ from one grid point further on",
      "reconstruction.py", "lefts, H = left[:, None] + through[None, :-1] * h[:, None],",
      "lefts, H = left[:, None] + through[None, 1:] * h[:, None],", FIELDS),
    m("hermite-value-weight-sign", "the dense output's value weights with the first-order term's sign flipped",
      "reconstruction.py", "out[0, :, i] = cube * (1 - alpha * e[i] +", "out[0, :, i] = cube * (1 + alpha * e[i] +",
      "tests/test_trajectory.py", FIELDS),
    m("hermite-without-stiffness-slope", "the chain points' second derivatives without the ϱ̂' term",
      "reconstruction.py", "[ca.jtimes(f, x, f) + ca.jacobian(f, rho) * drho]", "[ca.jtimes(f, x, f)]",
      "tests/test_trajectory.py", FIELDS),
    m("newton-start-residual-of-another-point", "a re-solve's Newton starts from the g of whichever point the "
      "predictor evaluated last", "newton.py", "if np.array_equal(w_, w) and np.array_equal(p_, p):",
      "if np.array_equal(p_, p):", "tests/test_newton.py"),
    m("evaluate-from-polynomials", "Solution.evaluate reads the polynomials", "solution.py",
      'if arrays["constants"] is None:', "if True:", FIELDS),
    m("certificate-tangent-zero", "the certificate's tangent deviation forced to 0", "certificate.py",
      'out = {"tangent": float(np.max(np.linalg.norm(reported["tangent"] - re["tangent"], axis=1)))}',
      'out = {"tangent": 0.0}', FIELDS),
    m("verdict-position-only", "the verdict ignores the tangent, curvature and Λ deviations", "certificate.py",
      "return max([*self.fields().values(), self.closure]", "return max([self.deviation, self.closure]",
      "tests/test_status.py"),
    m("estimate-deviation-only", "the fields' estimates without the between-mesh share", "refinement.py",
      "estimate = {k: float(deviations.get(k, 0.0) + np.max(", "estimate = {k: float(deviations.get(k, 0.0) + 0 * np.max(",
      "tests/test_accuracy.py::test_the_halved_mesh_fallback_is_honest", FIELDS),
    # ------------------------------------------------------------------ the estimate from one solve (issue 10)
    m("ms-jump-sign", "the multiple-shooting jumps with the wrong sign", "estimate.py",
      "    jumps = flow - x[:, 1:]\n", "    jumps = x[:, 1:] - flow\n", ESTIMATE, FIELDS),
    m("ms-no-constant-sensitivity", "the correction ignores the constants' effect on the flows", "estimate.py",
      "            M[i + 1, :, nx:nx + nk] += B[i]\n", "", ESTIMATE, FIELDS),
    m("ms-energy-doubled", "the corrected curve's energy density ϱκ² instead of ½ϱκ²", "estimate.py",
      "float(np.sum(energy[list(solver.geometry.tangent_states)]))",
      "float(2 * np.sum(energy[list(solver.geometry.tangent_states)]))", ESTIMATE, FIELDS),
    m("ms-sensitivity-sign", "the Newton matrix's state sensitivities with ∂f/∂x of the wrong sign", "reconstruction.py",
      "        ds = jx @ z[:, :, 1:]\n", "        ds = -jx @ z[:, :, 1:]\n", ESTIMATE),
    m("ms-energy-without-stiffness", "the flows' energy density ½κ̂² without ϱ̂", "reconstruction.py",
      "energy_density(rho, slope ** 2)", "energy_density(1.0, slope ** 2)", ESTIMATE, FIELDS),
    m("ms-energy-every-state", "the corrected curve's energy summed over every state, not the tangent's",
      "estimate.py", "float(np.sum(energy[list(solver.geometry.tangent_states)]))", "float(np.sum(energy))",
      ESTIMATE, FIELDS),
    m("ms-left-limits-dropped", "the reported curve before each mesh point taken as the mesh-point state",
      "estimate.py", "now = _fields(solver, np.concatenate([starts, ends], axis=1), k, rho)",
      "now = _fields(solver, np.concatenate([starts, x[:, 1:]], axis=1), k, rho)", ESTIMATE, FIELDS),
    m("ms-solved-flow-one-step", "the flows at the solve's point (the left limits and the first Newton flows) in one "
      "order-8 step per interval instead of d + 1", "trajectory.py",
      'return self._chain(rhs, constants, profile, length, stiffness_scale, starts)["values"][:, :, -1]',
      "return chained(self.mesh.edges, self.interval_starts() if starts is None else starts, np.zeros(1), rhs, "
      "constants, profile, length, stiffness_scale)[0][:, :, -1]",
      ESTIMATE, FIELDS),
    m("fixed-never-gated", "Λ and the constants never gated", "status.py",
      "    return GATED if family else GATED + FIXED\n", "    return GATED\n", ESTIMATE),
    m("buffer-unlocked", "the shared buffered evaluations without their lock", "equations.py",
      "        with self._lock:\n", "        if True:\n",
      "tests/test_building_blocks.py::test_a_shared_batch_gives_every_thread_its_own_answer"),
    m("stall-ignored", "a refinement whose estimate sits at its rounding floor goes on to the cap", "refinement.py",
      "        if stalls >= STALLS:\n", "        if False:\n",
      "tests/test_accuracy.py::test_an_estimate_at_its_rounding_floor_stops_the_refinement_with_advice"),
    m("interrupt-swallowed", "a SIGINT swallowed by CasADi's conversions is forgotten until the block ends",
      "interrupt.py", '    if _pending[0]:\n        raise KeyboardInterrupt("interrupted")\n', "",
      "tests/test_progress.py"),
    m("timeup-swallowed", "a deadline swallowed by CasADi's conversions ends as an internal error", "progress.py",
      '                if not flag["hit"]:\n                    raise\n', "                raise\n",
      "tests/test_progress.py"),
    # ------------------------------------------------------------------ added with the coarse descent
    m("descent-elsewhere", "the descent on 12 × 5 instead of the measured 16 × 4", "descent.py",
      "COARSE = (16, 4)", "COARSE = (12, 5)", DESCENT),
    m("descent-unconverged-start", "the fine solve starts from a descent that did not converge", "descent.py",
      "if descent is None or descent[1].status == Status.NOT_CONVERGED:", "if descent is None:", DESCENT),
    m("descent-cost-dropped", "the descent's build time left out of the reported timings", "descent.py",
      'timing = {**sol.solver, "build_seconds": sol.solver["build_seconds"] + s["build_seconds"],',
      'timing = {**sol.solver, "build_seconds": sol.solver["build_seconds"],', DESCENT),
    m("descent-on-families", "closed curves of constant ϱ descend too (the coarse NLP is degenerate)", "descent.py",
      "and not (problem.closed and problem.stiffness[\"profile\"] == \"constant\"))", ")", DESCENT),
    m("solver-cache-shared-by-threads", "threads get the same Ipopt Function from the in-memory solver cache",
      "cache.py", "slot = (threading.get_ident(), key)", "slot = (0, key)", THREADS),
    m("integrator-shared-by-threads", "threads call the same cvodes integrator", "integrate.py",
      "rtol, atol, max_steps, threading.get_ident())", "rtol, atol, max_steps, 0)", THREADS),
    # ------------------------------------------------------------------ the transcriptions remembered per structure
    m("transcription-key-without-mesh", "a remembered transcription reused on another mesh of the same structure",
      "transcription.py", "(kit.key, mesh.tobytes())", "(kit.key,)", BUILD_CACHE),
    m("kit-key-without-end-rows", "a one-interval kit reused for other end rows (another baked-in end tangent)",
      "transcription.py", "key = (graphs[0].serialize(), graphs[2].serialize(), *common)",
      "key = (graphs[0].serialize(), *common)",
      BUILD_CACHE),
    m("transcription-shared-by-threads", "threads share the remembered transcriptions", "transcription.py",
      "slot = (threading.get_ident(), key)", "slot = (0, key)", BUILD_CACHE),
    m("planar-fingerprint-without-rows", "planar models keyed by their mode alone (not the names of their end rows)",
      "models.py", 'fingerprint=("planar", stationary, tuple(rows.names))', 'fingerprint=("planar", stationary)',
      BUILD_CACHE),
    m("newton-shared-by-solvers", "Solvers of one structure share one Newton solver (and its kept factorisation)",
      "solve.py", "return None if shared is None else shared.fresh()", "return shared", BUILD_CACHE),
    m("clear-memory-keeps-transcriptions", "cache.clear_memory leaves the remembered transcriptions (no cold build)",
      "cache.py", "    for forget in _forgetters:\n        forget()\n", "", BUILD_CACHE),
    # ------------------------------------------------------------------ the planar first call (issue 10)
    m("kit-end-rows-ends-swapped", "the estimate's end rows from the kit with ∂g/∂x(0) and ∂g/∂x(1) swapped",
      "estimate.py", "return g, jac[:, :nx], jac[:, nx:2 * nx], jac[:, 2 * nx:]",
      "return g, jac[:, nx:2 * nx], jac[:, :nx], jac[:, 2 * nx:]", FIRST_CALL),
    m("kit-end-rows-without-values", "the estimate's end rows from the kit without the row values (closure, ends)",
      "estimate.py", "g, jac = kit(x0, xe, k, values)", "g, jac = kit(x0, xe, k, 0 * values)", FIRST_CALL),
    m("kit-end-rows-keyed-without-mode", "the kit's end rows looked up for a minimize transcription",
      "transcription.py",
      'slot = (threading.get_ident(), ("fingerprint", model.fingerprint, *_common_key(model, scheme, minimize)))',
      'slot = (threading.get_ident(), ("fingerprint", model.fingerprint, *_common_key(model, scheme, True)))',
      FIRST_CALL),
    m("memory-key-without-objective", "the in-memory solver key (no disk cache) blind to the objective",
      "cache.py", 'parts = tuple(nlp.get(k) for k in ("x", "p", "f", "g")) + tuple(',
      'parts = tuple(nlp.get(k) for k in ("x", "p", "g")) + tuple(',
      FIRST_CALL),
    m("memory-key-without-option-functions", "the in-memory solver key (no disk cache) blind to the derivatives given",
      "cache.py", "v for _, v in sorted(options.items()) if isinstance(v, ca.Function))",
      "v for _, v in sorted(options.items()) if False)", FIRST_CALL),
    m("grad-f-doubled", "Ipopt's objective gradient twice the objective's", "transcription.py",
      'ca.densify(ca.gradient(self.local["cost"],', 'ca.densify(ca.gradient(2 * self.local["cost"],', FIRST_CALL),
    # ----------------------------------------------------- fresh-user QA pass (qa5)
    m("replace-rejoins-guess-path", "Problem.replace joins the problem's folder to the resolved initial.path again",
      "problem.py", 'base_dir=Path("."))  # initial.path is resolved already', "base_dir=Path(self.source).parent)",
      "tests/test_cli.py::test_guess_file_of_a_problem_in_another_folder_survives_command_line_options"),
    m("table-error-without-header-line", "an error on a table names no line (its header's is not looked up)",
      "problem.py", "if current == parts:  # the field is this table", "if False:  # the field is this table",
      "tests/test_cli.py::test_error_without_a_line_of_its_own_names_its_table_header"),
    m("time-out-struck-once", "a time-out exception that CasADi discards is not raised again",
      "progress.py", "signal.setitimer(signal.ITIMER_REAL, RETRY)  # again, should this one be lost",
      "pass  # again, should this one be lost",
      "tests/test_progress.py::test_a_lost_time_out_strikes_again_until_ipopt_stops"),
    m("bench-none-samples", "the benchmark's errors of a solution with None samples as an object array",
      "bench.py", "position = np.asarray(position, dtype=float)  # a solution's", "position = np.asarray(position)  # a solution's",
      "tests/test_baseline.py::test_a_diverged_collocation_run_is_a_row_not_a_crash"),
    m("figure-of-non-finite-samples", "solve draws the figure of a solution whose samples are not finite",
      "cli.py", 'plot = problem.output["plot"] and _drawable(solution)', 'plot = problem.output["plot"]',
      "tests/test_cli.py::test_a_diverged_solve_writes_its_json_without_a_figure_and_without_a_traceback"),
    m("scheduler-address-unchecked", "a malformed --scheduler address goes straight to dask's Client",
      "sweep.py", "        get_address_host_port(address)\n", "        pass\n", "tests/test_sweep.py"),
    m("problem-file-with-bom", "a problem file's UTF-8 byte order mark read as text", "problem.py",
      'read_text(encoding="utf-8-sig")  # a byte order mark', 'read_text(encoding="utf-8")  # a byte order mark',
      "tests/test_cli.py::test_a_byte_order_mark_is_not_a_syntax_error"),
    m("vary-typo-without-closest-match", "an unknown --vary NAME gets only the suffix matches, no closest field",
      "sweep.py", "difflib.get_close_matches(vary.name, names, n=1, cutoff=0.8)", "[]", "tests/test_sweep.py"),
    m("continue-tangent-component-accepted", "a continuation parameter in an end tangent or normal left to the trial "
      "moves, which the normalisation hides", "parameter.py", 'and tokens[2] in BAKED_IN\n', 'and tokens[2] in ()\n',
      "tests/test_continuation.py::test_bad_input_exits_2_naming_the_argument_and_writes_nothing"),
    m("continue-lists-integer-fields", "an unknown --parameter lists curve.dimension, which it then refuses",
      "parameter.py", "if _accepted(problem, n)]", "]",
      "tests/test_continuation.py::test_an_unknown_parameter_lists_only_the_real_fields"),
    m("continue-summary-on-stderr", "the continuation's summary line on stderr instead of stdout", "continuation.py",
      "        print(line, flush=True)\n", "        say(line)\n",
      "tests/test_continuation.py::test_command_writes_the_branch_its_table_points_and_figures"),
    m("solution-load-missing-unchecked", "Solution.from_dict of another JSON object raises Solution's TypeError",
      "solution.py", "        if missing:\n", "        if False:\n",
      "tests/test_building_blocks.py::test_loading_a_json_that_is_no_solution_says_so"),
    m("option-error-names-the-file", "a refused command-line value reported against the (valid) problem file",
      "cli.py", "        if option is None or exc.field", "        if True or exc.field",
      "tests/test_cli.py::test_a_bad_option_value_names_the_option_not_the_valid_file"),
    m("aligned-gauge-dropped", "the stationary twisted rod (clamped ends on one axis) without the axis gauge: singular",
      "curves/spatial.py", 'return solver.guess, "axis" if aligned else None',
      "return solver.guess, None", "tests/test_aligned_gauge.py"),
    m("aligned-gauge-keeps-implied-row", "the axis gauge drops the end position across the axis instead of the implied "
      "component along n", "models.py", "across = np.cross(axis[0], axis[1])", "across = axis[1]",
      "tests/test_aligned_gauge.py"),
    m("file-guess-normal-ignored", "an open framed curve's file guess starts its parallel normal at any perpendicular, "
      "not at the prescribed start normal", "guesses.py",
      "u0 = e2 if problem.closed else None if normal is None else np.asarray(normal, dtype=float)",
      "u0 = e2 if problem.closed else None", "tests/test_aligned_gauge.py"),
    m("continue-off-axis-accepted", "a continuation parameter that moves a clamped end off the aligned ends' axis is "
      "accepted (the gauged model then raises mid-branch)", "parameter.py", "and aligned_axis(moved.ends) is None:",
      "and aligned_axis(moved.ends) is None and False:", "tests/test_aligned_gauge.py"),
    m("axis-gauge-needs-the-guess-force", "a re-solve whose new guess has no force off the aligned ends' axis gets no "
      "gauge normal (the continuation's halved-mesh solver raised)", "curves/spatial.py",
      "normal = perpendicular_pair(axis)[0]", "normal = None", "tests/test_aligned_gauge.py"),
    m("torus-knot-perturbation-ignored", "the torus_knot guess validates its perturbation and ignores it",
      "guesses.py", '        if ini["perturbation"]:  # tilted toward', '        if False:  # tilted toward',
      "tests/test_guesses.py::test_torus_knot_guess_takes_its_perturbation"),
    m("guess-steps-unbounded", "a shooting guess that winds too fast integrated with the certificate's step budget "
      "(seconds to minutes before Ipopt fails on it)", "guesses.py",
      "from .integrate import GUESS_STEPS, GUESS_TOL, integrate",
      "from .integrate import MAX_STEPS as GUESS_STEPS, GUESS_TOL, integrate",
      "tests/test_cli.py::test_a_shooting_guess_that_winds_too_fast_is_refused_at_once"),
    m("no-estimate-reason-blames-the-check", "a run on which no solve converged says its refinement stopped before a "
      "converged check solve", "cli.py", "    if tried and all(level", "    if False and all(level",
      "tests/test_cli.py::test_summary_says_why_there_is_no_estimate_and_what_is_gated"),
    m("cap-below-mesh-unexplained", "a max_intervals below the first mesh refused as 'expected an integer from 64' "
      "without saying that 64 is solver.intervals", "problem.py", "and 1 <= cap < intervals:", "and False:",
      "tests/test_cli.py::test_bad_spatial_input_exit_2"),
    m("export-option-typo-typeerror", "oe.export with a misspelt option raises render()'s TypeError",
      "export.py", "        if key not in OPTIONS:\n", "        if False:\n",
      "tests/test_export.py::test_an_unknown_option_of_the_api_is_an_export_error_naming_it"),
    m("diverged-fields-warn", "the fields of an iterate Ipopt did not converge on print numpy's overflow warnings",
      "solve.py", 'with np.errstate(all="ignore") if not ipopt.converged else contextlib.nullcontext():',
      "with contextlib.nullcontext():",
      "tests/test_status.py::test_a_diverged_start_is_not_converged_without_numpy_warnings"),
    m("diverging-newton-warns", "a diverging Newton iterate prints numpy's overflow warnings before Ipopt takes over",
      "solve.py", 'with np.errstate(all="ignore"):  # a diverging Newton', "with contextlib.nullcontext():  # a diverging Newton",
      "tests/test_status.py::test_a_diverged_start_is_not_converged_without_numpy_warnings"),
    m("unrefined-not-estimated", "refine = false answers solved on the certificate alone (its closure does not bound "
      "the constants)", "refinement.py", "        return _unrefined(problem, mon, step, solver, sol, t0, energy_scale)",
      "        return _finish(sol, solver, None, [_level(solver, sol, None)], [sol], t0, None)",
      "tests/test_accuracy.py::test_no_refine_on_a_mesh_too_coarse_for_tol_is_not_converged"),
    m("unrefined-failure-unexplained", "an unrefined answer above tol without the advice that refine = false keeps "
      "its mesh", "refinement.py", "and not worst_estimate(estimate, keys) <= tol:  # (a failed",
      "and False:  # (a failed", "tests/test_accuracy.py::test_no_refine_on_a_mesh_too_coarse_for_tol_is_not_converged"),
    m("estimate-overflow-trusted", "an estimate whose corrected flows overflow goes on to the next Newton step",
      "estimate.py", "        if not np.isfinite(after):", "        if False:",
      "tests/test_honesty_scan.py::test_no_newton_step_from_an_overflowed_correction"),
    m("near-family-dropped", "the estimate drops a near-family's direction (singular value in [1e-13, 1e-9) of the "
      "condensed system, a problem not in a family) as a family's: the reproducer solved with a's estimate 5e-12",
      "estimate.py", "return RCOND if in_family(solver.problem.to_dict()) else SYMMETRY", "return RCOND",
      "tests/test_near_family.py"),
    m("evaluate-off-the-curve", "Solution.evaluate extrapolates the polynomials past [0, L] (s = -1 gave positions "
      "of 680·L) instead of refusing", "solution.py", "        _check_arc_lengths(s, self.length, float(", "        (lambda *a: None)(s, self.length, float(",
      "tests/test_evaluate.py::test_an_arc_length_off_the_curve_is_refused"),
    m("sweep-table-key-no-suggestion", "a typo of a [sweep] key lists the allowed keys without the closest one",
      "sweep.py", 'raise SweepError(key, f"unknown key; did you mean \'{close[0]}\'?" if close else',
      'raise SweepError(key, "unknown key" if close else',
      "tests/test_sweep.py::test_sweep_table_in_the_problem_file"),
    m("zero-tolerance-fixed", "a symmetry's second variation is a zero mode only below the fixed 1e-6, whatever tol (at "
      "the draft preset the figure-eight's slide was an unstable direction, with the saddle WARNING)", "symmetries.py",
      "    return min(max(ZERO_TOL, 10.0 * tol), SYMMETRY_TOL_MAX)", "    return ZERO_TOL",
      "tests/test_stability.py::test_zero_modes_at_the_draft_preset"),
    m("max-points-advice-api-name", "a branch stopped by --max-points advises raising 'max_points' (the Python name)",
      "continuation.py", "(raise --max-points, or --max-step for longer steps)", "(raise max_points or --max-step)",
      "tests/test_continuation.py::test_a_branch_stopped_by_max_points_names_the_options_to_raise"),
    m("krylov-collapse-converged", "a Krylov block that collapsed to fewer Ritz values than wanted (an eigenvalue "
      "next to the shift) counts as converged", "eigen.py",
      "            converged = previous is not None and len(vals) >= want\n",
      "            converged = previous is not None\n",
      "tests/test_stability.py::test_an_eigenvalue_next_to_the_shift_does_not_hide_the_others"),
    m("closed-shapes-offer-torus-knot-in-2d", "a planar closed file given an open shape is offered torus_knot (a space "
      "curve, refused next)", "problem.py",
      'others = "circle, figure_eight, torus_knot" if dim == 3 else "circle, figure_eight"',
      'others = "circle, figure_eight, torus_knot"',
      "tests/test_guesses.py::test_a_shape_of_the_other_closedness_offers_the_shapes_of_this_dimension"),
    m("one-end-keyerror", "the aligned-ends test indexes both ends of the problem dict, which leaves a free end out "
      "(a cantilever with one [ends] entry: internal error)", "models.py",
      'start, end = ends.get("start") or {}, ends.get("end") or {}', 'start, end = ends["start"], ends["end"]',
      "tests/test_aligned_gauge.py::test_a_rod_with_one_end_given_solves"),
    m("zero-generator-kept", "a symmetry generator that moves nothing (a straight rod's rotation about itself) is "
      "normalised (0/0: the SVD fails, no stability)", "symmetries.py",
      "    G, names = G[:, moving] / norms[moving], [name for name, keep in zip(names, moving) if keep]\n",
      "    G = G / norms\n",
      "tests/test_stability.py::test_a_straight_space_rod_has_its_two_bending_planes"),
    m("paper-portrait-colour-bar-dropped", "the paper style's phase portrait coloured by ϱ without its colour bar",
      "plotting.py", "    _colourbar(fig, mappable if mappable is not None else portrait)",
      "    _colourbar(fig, mappable)", "tests/test_plotting.py::test_paper_style_band_width_follows_rho"),
    m("zero-mode-unrefined", "the symmetry candidates' Rayleigh quotients taken without the inverse-iteration step "
      "(the torus knot's slide at draft, 2e-3 against its 6.5e-10, undecided)", "stability.py",
      "refine=lambda X: space.solve(near_zero, space.mv(X)), tolerance=zero_tol)",
      "refine=None, tolerance=zero_tol)",
      "tests/test_stability.py::test_zero_modes_at_the_draft_preset"),
    m("refined-candidates-not-orthonormalised", "the inverse-iteration steps of several candidates used as they are "
      "(all turned to one mode: a singular mass matrix)", "symmetries.py",
      "        keep = w > 1e-12 * max(float(w[-1]), 1e-300)\n", "        keep = w > -np.inf\n",
      "tests/test_stability.py::test_refined_candidates_that_turn_to_one_mode_give_one_zero_mode"),
    m("interpolated-check-strict-zero", "the mesh check at the interpolated point takes the solution mesh's zero-mode "
      "tolerance (degree 4, tol 1e-8: 'NOT mesh-converged: index 1')", "stability.py",
      "            zero_tol = max(zero_tolerance(fine_kkt), MESH_TOL) if refined is None else None\n",
      "            zero_tol = None\n",
      "tests/test_stability.py::test_mesh_check_at_the_interpolated_point_keeps_the_zero_mode"),
    m("continue-start-minimize-failure-hidden", "a minimize file whose own solve failed reports the stationary "
      "polish's message (advising minimize mode, the file's own)", "continuation.py",
      'why = sol.message if least is None or least.status == "solved" else f"its minimize solve: {least.message}"',
      "why = sol.message",
      "tests/test_continuation.py::test_a_start_whose_minimize_solve_fails_names_that_failure"),
    m("summary-negative-zero", "the summary prints an exactly zero constant as -0", "cli.py",
      'return f"{value + 0.0:{spec}}"', 'return f"{value:{spec}}"',
      "tests/test_cli.py::test_zero_constants_are_printed_without_a_sign"),
    m("evaluate-empty-s", "Solution.evaluate([]) reaches the dense output's map over no points (CasADi's RuntimeError "
      "'Degenerate map operation') instead of returning empty fields", "solution.py",
      "        if s.size == 0:", "        if False:",
      "tests/test_evaluate.py::test_any_shape_of_s_is_read_flat_and_none_gives_empty_fields"),
    m("evaluate-s-not-flat", "Solution.evaluate gives s back in its own shape (2 × 2) beside 4 rows of positions",
      "solution.py", "        s = given.astype(float).ravel()\n",
      "        s = np.atleast_1d(given.astype(float))\n",
      "tests/test_evaluate.py::test_any_shape_of_s_is_read_flat_and_none_gives_empty_fields"),
    m("solve-takes-a-path", "oe.solve given a path (or a dict) fails deep inside with AttributeError: 'str' object has "
      "no attribute 'initial'", "problem.py", "    if not isinstance(value, Problem):\n", "    if False:\n",
      "tests/test_building_blocks.py::test_the_entry_points_refuse_what_is_not_a_problem_by_name"),
    m("stall-order-one-rounding", "a refinement stalled at an estimate of order 1 (2.0 in the tangent) is called a "
      "rounding floor with the advice 'loosen tol to 4', a tol the problem file refuses", "refinement.py",
      "    if 2 * estimate[field] > MAX_TOL:\n", "    if False:\n",
      "tests/test_accuracy.py::test_an_estimate_that_stalls_at_order_one_is_not_called_a_rounding_floor"),
    m("read-npz-no-missing-check", "oe.read_npz of an archive without the metadata array raises numpy's KeyError "
      "instead of an ExportError naming the file", "export.py",
      "        if missing:\n", "        if False:\n",
      "tests/test_export.py::test_read_npz_refuses_what_is_no_export_naming_the_file"),
    m("export-energy-unchecked", "export of a solution JSON whose energy is not a number (\"x\") writes it into "
      "the CSV header and crashes the VTP writer with a traceback instead of exit 2 naming the field", "export.py",
      '    for name in ("energy", "holonomy"):\n', '    for name in ("holonomy",):\n',
      "tests/test_export.py::test_cli_export_non_numeric_energy_or_holonomy_exit_2"),
    m("rename-names-temporary", "a failed rename of the staged outputs names the hidden temporary (export: 'cannot "
      "write out/.b.csv.1a2b3c4d.tmp.csv') or only the -o folder (solve: 'cannot write the outputs to out (Is a "
      "directory)'), not the output file that is in the way", "outputs.py",
      "raise OSError(exc.errno, exc.strerror, str(final)) from None", "raise",
      "tests/test_cli.py::test_a_failed_rename_names_the_output_file_not_the_folder",
      "tests/test_export.py::test_cli_export_onto_a_folder_names_that_target_not_a_temporary"),
    m("sweep-output-in-the-way", "a folder named DIR/sweep.csv is found only after every point is computed and "
      "written, as 'invalid input: -o DIR: cannot write there (Is a directory)', exit 2", "sweep.py",
      "            if (self.path / name).is_dir():\n", "            if False:\n",
      "tests/test_sweep.py::test_a_folder_or_file_in_the_way_of_the_outputs_is_refused_before_any_point"),
    m("continue-max-points-one", "continue --max-points 1 is accepted (a branch of the start alone) where the README "
      "says whole numbers from 2", "continuation.py",
      "not 2 <= max_points <= MAX_STEPS", "not 1 <= max_points <= MAX_STEPS",
      "tests/test_continuation.py::test_bad_input_exits_2_naming_the_argument_and_writes_nothing"),
    m("export-takes-a-path", "oe.export given the solution file's path fails inside with AttributeError: 'str' "
      "object has no attribute 'name'", "export.py",
      "    if not isinstance(solution, Solution):\n", "    if False:\n",
      "tests/test_export.py::test_export_of_what_is_not_a_solution_is_a_type_error_naming_the_loader"),
    m("export-all-single-path", "oe.export_all(sol, 'out/a.csv') reads the string as a list of one-character paths and "
      "says '/: no file extension'", "export.py",
      "    if isinstance(paths, (str, Path)):\n", "    if False:\n",
      "tests/test_export.py::test_export_all_of_a_single_path_is_a_type_error"),
    m("vary-types-unchecked", "oe.Vary('curve.length', 'a', 25, 3) in plan_sweep fails with Python's ValueError "
      "\"Unknown format code 'g' for object of type 'str'\" instead of a SweepError naming START", "sweep.py",
      "            if isinstance(x, bool) or not isinstance(x, kind):\n", "            if False:\n",
      "tests/test_sweep.py::test_a_vary_of_the_api_with_wrong_types_is_a_sweep_error"),
    m("sweep-single-spec", "oe.run_sweep(problem, 'curve.length=15:25:3', ...) parses the string character by "
      "character ('--vary c: expected NAME=START:STOP:COUNT'); a single Vary is a TypeError from len()", "sweep.py",
      "    if isinstance(vary, (str, Vary)):\n", "    if False:\n",
      "tests/test_sweep.py::test_a_single_spec_instead_of_a_list_is_a_sweep_error_saying_so"),
    m("run-sweep-workers-unchecked", "oe.run_sweep(..., workers=0) runs on all cores and workers=-1 in this process "
      "(the CLI refuses both); workers=2.5 is a TypeError after sweep.json is written", "sweep.py",
      "    if workers is not None and (isinstance(workers, bool)", "    if False and (isinstance(workers, bool)",
      "tests/test_sweep.py::test_run_sweep_refuses_a_worker_count_that_is_not_positive_before_writing"),
    m("explore-count-unchecked", "explore(problem, 0) or (problem, 65) searches (the CLI refuses both: 1 … 64); a "
      "count of '2' or 2.5 fails inside with a TypeError", "explore.py",
      "    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_COUNT:\n",
      "    if False:\n",
      "tests/test_explore.py::test_explore_of_the_api_refuses_a_count_outside_1_to_64"),
    m("closed-obj-few-samples", "solve --samples 3 --formats csv,obj of a closed curve exits 0 with none of the "
      "exports written (the OBJ tube needs 4 samples), instead of exit 2 naming --samples before the solve",
      "problem.py", 'and "obj" in out["formats"] and out["samples"] < 4:', 'and False:',
      "tests/test_export.py::test_obj_of_a_closed_curve_with_fewer_than_4_samples_exit_2_before_the_solve"),
    m("quiet-full-summary", "solve -q prints the whole summary, not only its status line", "cli.py",
      "    print(f\"{status}: {sol.name} — {sol.message}\")\n    if quiet:\n",
      "    print(f\"{status}: {sol.name} — {sol.message}\")\n    if False:\n",
      "tests/test_cli.py::test_quiet_prints_only_the_status_line_of_the_summary"),
    m("sundials-messages-on", "a cvodes failure (the refused shooting guess) prints SUNDIALS's own 'At t = …, mxstep "
      "steps taken before reaching tout.' line before the one message", "integrate.py",
      '            "disable_internal_warnings": True}', '            "disable_internal_warnings": False}',
      "tests/test_cli.py::test_a_refused_shooting_guess_prints_one_line_and_no_sundials_message"),
    m("stopped-at-rounded", "a branch whose step vanished at 0.9999999992 on the way to 1 says 'stopped at "
      "ends.end.position[0] = 1', the target, as if reached", "continuation.py",
      'f"stopped at {self.par.name} = {state.lam:.12g}: the step fell below "',
      'f"stopped at {self.par.name} = {state.lam:.6g}: the step fell below "',
      "tests/test_continuation.py::test_a_branch_stopped_short_of_the_target_does_not_name_the_target_as_where_it_stopped"),
    m("try-energy-of-no-curve", "a try that gave no certified curve lists its iterate's energy (0.0 for the line)",
      "tries.py", "a.solution.energy if a.solution.status == Status.SOLVED.value else None", "a.solution.energy",
      "tests/test_explore.py::test_a_try_without_a_certified_curve_lists_no_energy"),
    m("sweep-table-combine-kept", "--vary on the command line replaces the [sweep] table's specs but keeps its "
      "combine = \"zip\": two --vary without --zip run zipped, unequal COUNTs refused as '--zip: ...'", "sweep.py",
      '    combine = combine or "grid"\n', '    combine = combine or table.get("combine", "grid")\n',
      "tests/test_sweep.py::test_command_line_specs_replace_the_whole_sweep_table_combine_included"),
    m("sweep-plot-singleton-axis", "a grid of two fields, one of a single value (START = STOP), is drawn as a heat "
      "map one cell high: an empty figure", "sweep_plot.py", "enumerate(plan.shape) if n > 1]",
      "enumerate(plan.shape) if n > 0]",
      "tests/test_sweep.py::test_the_figure_draws_every_solved_energy_over_the_fields_that_move"),
    m("sweep-ignores-tries", "[initial] tries is ignored inside a sweep: one warm re-solve per point, the point "
      "files without tries and alternatives", "sweep.py", 'or problem.initial.get("tries", 1) > 1:',
      "or False:", "tests/test_sweep.py::test_a_sweep_honours_the_files_tries_as_a_single_solve_does"),
    m("sweep-solver-kept-per-layout", "a sweep's kept solvers keyed by the variable layout, not the NLP structure: "
      "a point with another end tangent re-solves the previous point's NLP", "sweep.py",
      "            key = (structure, intervals)\n", "            key = (layout, intervals)\n",
      "tests/test_sweep.py::test_a_field_baked_into_the_nlp_gets_a_new_build_at_every_value"),
    m("sweep-workers-outlive-coordinator", "a sweep killed by SIGTERM or SIGKILL leaves its workers running: they "
      "solve the rest of their chunks and then wait for tasks for ever", "sweep.py",
      "    while os.getppid() == coordinator:\n", "    while True:\n",
      "tests/test_sweep.py::test_workers_end_when_their_coordinator_is_killed"),
    m("sweep-ignores-varied-guess", "a sweep of an initial.* field re-solves the previous point's curve: the varied "
      "guess has no effect (initial.turns = 2 on holonomy_circle_constant: B = 4.76, not the fresh solve's 8.79)",
      "sweep.py", "if guessed or", "if False or",
      "tests/test_sweep.py::test_a_varied_initial_guess_is_each_points_own_start"),
    m("sweep-replaces-dying-workers", "workers that die at start-up (a script without the main guard) are replaced "
      "for ever: the sweep hangs", "sweep.py", "        if self.heard or len(self.startup_exits) < max(2, self.workers):",
      "        if True:", "tests/test_sweep.py::test_workers_that_die_at_start_up_end_the_sweep_with_the_reason"),
    m("branch-point-file-unnamed", "the branch JSON does not say which point files are this run's",
      "branch.py", '        point["solution"] = f"{stem}_point{k}.json" if k in chosen else None',
      '        point["solution"] = None', "tests/test_continuation.py::test_command_writes_the_branch_its_table_points_and_figures"),
    m("usage-block-on-error", "a malformed command line prints argparse's usage block above the error",
      "cli.py", "    parser = _Parser(prog=", "    parser = argparse.ArgumentParser(prog=",
      "tests/test_cli.py::test_a_malformed_command_line_is_one_line_naming_the_argument"),
    m("filament-fit-of-its-own-constants", "the filament fit is fed T' from condition 4 with the solve's a, b (exact by construction)",
      "curves/spatial.py", "connections.filament_motion(s, *self.curve(polynomial[0], polynomial[1], L), rho_s, drho_s, L)",
      "connections.filament_motion(s, position, tangent, dtangent, rho_s, drho_s, L)",
      "tests/test_connections.py::test_filament_rigidity_reads_the_polynomials_and_converges_as_h_to_the_degree"),
    m("replace-through-a-scalar", "Problem.replace walks through a field that is no table (TypeError: 'float' object does not support item assignment)",
      "problem.py", "            if not isinstance(target, dict):", "            if False:",
      "tests/test_building_blocks.py::test_replace_through_a_field_that_is_no_table_names_it"),
    m("evaluate-reads-none-as-nan", "Solution.evaluate converts s to float unchecked: None reported as 's = nan', a string or complex without context",
      "solution.py", '        if not real:', '        if False:',
      "tests/test_evaluate.py::test_an_arc_length_that_is_no_real_number_is_one_value_error"),
    m("planar-axis-family", "a planar rod with clamped ends on one axis is taken for a family: its constants and Λ go ungated",
      "models.py", 'return problem["curve"]["dimension"] == 3 and aligned_axis(', 'return aligned_axis(',
      "tests/test_accuracy.py::test_a_planar_rod_with_clamped_ends_on_one_axis_has_its_constants_gated"),
    m("holonomy-two-pi", "holonomy_angle reduces a sine of -1e-17 to 2*pi: a planar loop's holonomy 6.283185307179586, outside [0, 2*pi)",
      "certificate.py", "    return float(h) if h < 2 * math.pi else 0.0", "    return float(h)",
      "tests/test_independent.py::test_holonomy_angle_of_a_planar_loop_is_zero_not_two_pi"),
    m("evaluate-revalidates-problem", "Solution.evaluate re-validates the whole problem: a loaded file whose initial.path guess is gone raises",
      "solution.py", 'profile, scale = make_profile(self.problem["stiffness"], self.closed)',
      'profile, scale = make_profile(__import__("ocp_elastica.problem", fromlist=["p"]).problem_from_dict(self.problem).stiffness, self.closed)',
      "tests/test_evaluate.py::test_a_loaded_solution_evaluates_without_the_guess_file_it_started_from"),
    m("frame-ignores-start-normal", "an open space curve's sample frame starts at T(0)xe_i, not at its start normal: free-twist holonomy off by pi/2, kappa1/kappa2 in another frame",
      "curves/spatial.py", "        start_normal = None if pr.closed else (pr.ends.get(\"start\") or {}).get(\"normal\")",
      "        start_normal = None",
      "tests/test_spatial.py::test_free_twist_with_end_normals_is_measured_from_the_start_normal"),
    m("continue-periodic-table-end", "continuation accepts values[0] of a closed periodic table: its spline switches to not-a-knot (rho jumps) and the branch stops at its start",
      "parameter.py", 'and periodic_table(problem.stiffness["values"]) and not periodic_table(moved.stiffness["values"]):',
      'and False:',
      "tests/test_continuation.py::test_an_end_value_of_a_periodic_closed_table_is_refused_an_interior_one_continued"),
    m("continue-no-valid-problem-silent", "a parameter with no valid problem near its value is refused without the rule the moved problem breaks",
      "parameter.py", 'f"no valid problem near its value {value:g}{why}"', 'f"no valid problem near its value {value:g}"',
      "tests/test_continuation.py::test_a_parameter_with_no_valid_problem_near_it_says_why"),
    m("constant-note-fixed-point", "a constant panel's note prints 1e50 in fixed point: 51 digits, the last 35 the double's binary expansion",
      "plotting.py", "elif not 1e-4 <= abs(value) < 1e6:", "elif False:",
      "tests/test_plotting.py::test_constant_notes_at_extreme_stiffness_are_readable"),
    m("planar-circle-guess-one-turn", "the planar circle guess ignores initial.turns and always turns once",
      "guesses.py", "return _from_theta(s, 2 * math.pi * k * s / L, np.full_like(s, 2 * math.pi * k / L))",
      "return _from_theta(s, 2 * math.pi * s / L, np.full_like(s, 2 * math.pi / L))",
      "tests/test_extremes.py::test_a_far_circle_guess_reaches_the_curve_the_readme_names"),
    m("helix-zero-pitch-flat", "the helix takes its pitch even when 0 (absent or written): a flat coil at the start instead of the default pitch spanning the chord",
      "guesses.py", 'advance = ini["pitch"] * abs(n) if ini["pitch"] else np.linalg.norm(chord)',
      'advance = ini["pitch"] * abs(n) if "pitch" in ini else np.linalg.norm(chord)',
      "tests/test_guesses.py::test_helix_guess_advances_along_the_chord_by_turns_times_pitch"),
    m("bench-output-checked-late", "bench -o FILE runs the whole benchmark, then ends in an internal error (FileExistsError) instead of exit 2 at once",
      "bench.py", "created = prepare_directory(out_dir)", "created = []",
      "tests/test_cli.py::test_bench_refuses_an_unusable_output_folder_before_the_run"),
    m("circle-turns-zero-default", "the circle guess's turns default to the turning number even when it is 0: a circle guess for a turning number 0 is refused",
      "problem.py", 'turns = curve["turning_number"] if curve["turning_number"] else 1', 'turns = curve["turning_number"] or 0',
      "tests/test_guesses.py::test_circle_guess_turns_default_to_the_turning_number_and_to_one_for_zero"),
    m("constant-note-zero-decimals", "a constant note of a field that is exactly 0 (the straight segment's kappa) prints 308 decimals",
      "plotting.py", "if value == 0.0:  # κ ≡ 0", "if False:  # κ ≡ 0",
      "tests/test_plotting.py::test_straight_segment_notes_say_zero"),
    m("bench-problems-dir-unnamed", "bench --problems DIR without the files does not say which folder lacks which files",
      "bench.py", "where = f\" ({problems} has no {', '.join(missing)})\" if missing else \"\"", "where = \"\"",
      "tests/test_cli.py::test_bench_without_the_problem_files_says_where_to_run_it"),
    m("arc-guess-circle-short", "the arc guess between coincident pinned ends is the circle less 1e-3 rad: 1.6e-4 L short of the end position",
      "guesses.py", "else 2 * math.pi  # coincident ends", "else 2 * math.pi - 1e-3  # coincident ends",
      "tests/test_guesses.py::test_arc_guess_between_coincident_pinned_ends_is_the_full_circle_through_them"),
    m("inertia-back-substitution-right-dropped", "the block elimination's back substitution without the coupling to the "
      "odd block before (B_{t−1}ᵀ x_{t−1}, from the kept product B inv)", "inertia.py",
      "        xe[1:nr + 1] -= _t(lev.right_inv) @ x[:nr]\n", "",
      "tests/test_stability.py::test_block_elimination_inertia_and_solve_against_numpy"),
    m("kkt-point-triplets-shape-rows", "kkt_point's Jacobian from the triplets with as many rows as x has entries "
      "(the size of the wrong output of the triplets' function)", "second_variation.py",
      "(triplets.function.size1_out(0), layout.n_w())", "(triplets.function.size1_in(0), layout.n_w())",
      "tests/test_stability.py::test_kkt_point_from_the_jacobians_triplets_equals_the_sparse_jacobians"),
    m("kkt-point-triplets-values-misplaced", "kkt_point's Jacobian values from the triplets placed in sorted order "
      "(those of the sorted sparse jac_g) against the triplets' unsorted positions", "second_variation.py",
      "        values = np.asarray(triplets.function(w, p)[1]).ravel()\n",
      "        values = np.sort(np.asarray(triplets.function(w, p)[1]).ravel())\n",
      "tests/test_stability.py::test_kkt_point_from_the_jacobians_triplets_equals_the_sparse_jacobians"),
    m("jacobian-blocks-flat-stride", "the interval blocks of the Jacobian filled through flat indices with the "
      "stride of the defect and path rows only (the continuity rows land in the next interval's)", "second_variation.py",
      "local[(k_row[own] * (n_dp + nx) + l_row[own]) * n_loc + l_col[own]] = v[own]",
      "local[(k_row[own] * n_dp + l_row[own]) * n_loc + l_col[own]] = v[own]",
      "tests/test_stability.py::test_the_jacobians_interval_blocks_rebuild_it"),
    m("row-table-continuity-offset", "the row table numbers an interval's continuity rows from 0 (over its defects) "
      "instead of after its defect and path rows", "second_variation.py",
      "np.where(r < r_path, n_dp + (r - r_cont) % nx,", "np.where(r < r_path, (r - r_cont) % nx,",
      "tests/test_stability.py::test_the_jacobians_interval_blocks_rebuild_it"),
    m("tangent-mass-coupled-components", "the interval mass matrix coupling different components of the 3-D "
      "tangent (a block of ones where the identity keeps them apart)", "banded.py",
      "* np.eye(len(states))[None, None, :, None, :]", "* np.ones((len(states),) * 2)[None, None, :, None, :]",
      "tests/test_stability.py::test_the_interval_mass_matrix_is_the_tangents_mean_square"),
    m("point-derivatives-gradient-lost", "PointDerivatives' objective gradient (from the kit's mapped cost gradient) "
      "dropped: a stationary solve's and the halved mesh's multipliers fitted to ∇f = 0", "transcription.py",
      '        grad = self._mapped("grad_interval", lay.N, *interval)\n',
      '        grad = 0 * self._mapped("grad_interval", lay.N, *interval)\n',
      "tests/test_stability.py::test_point_derivatives_equal_casadi_ad_of_the_transcribed_nlp"),
    m("point-derivatives-row-major-arguments", "PointDerivatives' buffered maps given their matrix arguments row by "
      "row (NumPy's order) where CasADi reads them column by column", "transcription.py",
      "return self._buffered[which, N](*(np.transpose(a) for a in args))[0]",
      "return self._buffered[which, N](*args)[0]",
      "tests/test_stability.py::test_point_derivatives_equal_casadi_ad_of_the_transcribed_nlp"),
    m("inertia-forward-border-without-inverse", "the block elimination's forward pass updating the border's right-hand "
      "side with F_{2t}ᵀ r_{2t} instead of F_{2t}ᵀ inv_{2t} r_{2t}", "inertia.py",
      "rb -= _t(lev.inv_border.reshape(-1, rb.shape[0]))", "rb -= _t(lev.border.reshape(-1, rb.shape[0]))",
      "tests/test_stability.py::test_block_elimination_inertia_and_solve_against_numpy"),
    m("reference-mass-inexact-rule", "the reference mass matrix by a Gauss rule of d points (exact to degree 2d − 1, "
      "not the 2d of the basis' products)", "banded.py",
      "    x, wq = np.polynomial.legendre.leggauss(len(tau))\n", "    x, wq = np.polynomial.legendre.leggauss(len(tau) - 1)\n",
      "tests/test_stability.py::test_fixed_collocation_matrices_are_the_lagrange_basis_once"),
    m("fixed-basis-no-derivative", "the cached collocation matrices ignoring the derivative asked for (the slide "
      "generator from the basis itself)", "collocation.py",
      "    out = lagrange_basis(np.array(nodes), np.array(t), derivative)\n",
      "    out = lagrange_basis(np.array(nodes), np.array(t), 0)\n",
      "tests/test_stability.py::test_fixed_collocation_matrices_are_the_lagrange_basis_once"),
    m("problem-tables-writable", "a problem's tables take item and attribute writes: p.stiffness['value'] = -1 is solved unvalidated (B = −5.7, \"solved\"), p.curve.length = 0.3 is silently ignored",
      "readonly.py", "__setitem__ = __delitem__ = __setattr__ = __delattr__ = __ior__ = _read_only",
      "__delitem__ = __delattr__ = __ior__ = _read_only",
      "tests/test_building_blocks.py::test_a_problem_is_read_only_its_tables_and_vectors_too"),
    m("problem-vectors-writable", "a vector of a problem (an end position) takes item writes: p.ends.end.position[0] = 5 bypasses the validation",
      "readonly.py", "__setitem__ = __delitem__ = __iadd__ = __imul__ = _read_only",
      "__delitem__ = __iadd__ = __imul__ = _read_only",
      "tests/test_building_blocks.py::test_a_problem_is_read_only_its_tables_and_vectors_too"),
    m("missing-list-none-numbers", "a missing table s or values is reported as 'missing required list of None numbers'",
      "problem.py", 'f"missing required {what[2:]}"', 'f"missing required list of {size} numbers"',
      "tests/test_stiffness.py::test_bad_tables_are_input_errors"),
    m("export-status-unchecked", "export of a solution file with a null or unknown status: a traceback (after writing an NPZ) or a file headed STATUS GREAT",
      "export.py", "if sol.status not in STATUSES:", "if False:",
      "tests/test_export.py::test_cli_export_mistyped_fields_exit_2"),
    m("export-dimension-type-unchecked", "export of a solution file whose dimension is a list or 2.0: a traceback (unhashable type) instead of exit 2",
      "export.py", "if isinstance(sol.dimension, bool) or not isinstance(sol.dimension, int):", "if False:",
      "tests/test_export.py::test_cli_export_mistyped_fields_exit_2"),
    m("export-closed-unchecked", "export of a solution file whose closed is \"x\" or null: written, as closed or open by its truthiness",
      "export.py", "if not isinstance(sol.closed, bool):", "if False:",
      "tests/test_export.py::test_cli_export_mistyped_fields_exit_2"),
    m("problem-none-not-a-table", "oe.problem_from_dict(None) is a TypeError (\"argument of type 'NoneType' is not iterable\") instead of a ProblemError",
      "problem.py", "if value is None and field:  # the whole problem", "if value is None:  # the whole problem",
      "tests/test_building_blocks.py::test_problem_from_what_is_no_dict_names_what_it_got"),
    m("collocation-edges-unchecked", "Solution.evaluate of a file whose mesh edges are reversed: positions of 1e10·L without a word",
      "solution.py", 'raise bad("edges", "increasing mesh edges from 0 to 1 (σ = s/L)")', "pass",
      "tests/test_evaluate.py::test_a_malformed_collocation_record_is_one_value_error_naming_the_entry"),
    m("collocation-nodes-shape-unchecked", "Solution.evaluate of a file with a node row missing: an IndexError or a CasADi assertion, not a ValueError naming collocation.nodes",
      "solution.py", "if nodes.ndim != 2 or nodes.shape[0] not in rows or nodes.shape[1] != columns:", "if nodes.ndim != 2:",
      "tests/test_evaluate.py::test_a_malformed_collocation_record_is_one_value_error_naming_the_entry"),
    m("solution-repr-every-sample", "repr(solution) is the dataclass's: every sample and record, 86 kB at 401 samples, 20 MB at 100 001",
      "solution.py", "def __repr__(self) -> str:", "def _summary(self) -> str:",
      "tests/test_building_blocks.py::test_a_solution_repr_is_a_short_summary_not_every_sample"),
    m("estimate-overflow-lapack", "an error estimate whose condensed multiple-shooting system overflows goes on to LAPACK: LinAlgError, an internal error of the CLI",
      "estimate.py", "if not (np.all(np.isfinite(system)) and np.all(np.isfinite(rhs)) and np.all(np.isfinite(M))):", "if False:",
      "tests/test_extremes.py::test_an_error_estimate_whose_linearisation_overflows_is_not_an_internal_error"),
    m("solution-records-writable", "a Solution's records and samples take writes: sol.collocation['edges'].reverse() or "
      "sol.multipliers['a'][0] = 5 silently change the later evaluate, export and save",
      "solution.py", "frozen = freeze(value, Record.kinds)", "frozen = value",
      "tests/test_solution_read_only.py::test_a_solution_refuses_writes_into_its_records_and_samples"),
    m("solution-sample-rows-writable", "the rows of a Solution's samples (a position, a node row) take writes: "
      "sol.position[0][0] = 99 goes into the saved file",
      "readonly.py", "return kinds[1](map(kinds[1], value))", "return kinds[1](value)",
      "tests/test_solution_read_only.py::test_a_solution_refuses_writes_into_its_records_and_samples"),
    m("solution-to-dict-shares-records", "Solution.to_dict() hands out the read-only records themselves: the copy "
      "to change refuses every write",
      "solution.py", "data = {f.name: thaw(getattr(self, f.name)) for f in fields(self)}",
      "data = {f.name: getattr(self, f.name) for f in fields(self)}",
      "tests/test_solution_read_only.py::test_changed_copies_come_from_to_dict_and_dataclasses_replace"),
    m("numpy-arrays-refused", "a numpy array where a list of numbers is expected refused: "
      "problem.replace(ends__end__position=np.array([0.5, 0])) is 'expected a list of 2 numbers, got ndarray'",
      "plain.py", "return plain(value.tolist())", "return value",
      "tests/test_numpy_values.py::test_replace_takes_numpy_values_as_the_python_values"),
    m("numpy-scalars-kept", "numpy scalars kept as they are: curve__turning_number=np.int64(3) is 'expected an integer, "
      "got int64', np.bool_ 'expected true or false, got bool'",
      "plain.py", "return value.item()", "return value",
      "tests/test_numpy_values.py::test_replace_takes_numpy_values_as_the_python_values"),
    m("replace-numpy-unconverted", "Problem.replace (and Solver.solve(**changes)) passes numpy values to the validation "
      "unconverted", "problem.py", "changes = {key: plain(value) for key, value in changes.items()}",
      "changes = dict(changes)", "tests/test_numpy_values.py::test_replace_takes_numpy_values_as_the_python_values"),
    m("problem-from-dict-numpy", "oe.problem_from_dict refuses a numpy array or np.int64 in the dict",
      "problem.py", "return validate(plain(copy.deepcopy(data)),", "return validate(copy.deepcopy(data),",
      "tests/test_numpy_values.py::test_problem_from_dict_takes_numpy_values"),
    m("vary-numpy-kept", "oe.Vary keeps numpy numbers: its count an np.int64 (no JSON number)",
      "sweep.py", "object.__setattr__(self, key, plain(getattr(self, key)))", "pass",
      "tests/test_numpy_values.py::test_vary_takes_numpy_numbers_and_keeps_python_ones"),
    m("continuation-numpy-refused", "the continuation's steps = np.int64(10) refused ('expected a whole number of "
      "steps')", "continuation.py", "    to, steps, max_step, max_points = (plain(x) for x in (to, steps, max_step, max_points))\n",
      "", "tests/test_numpy_values.py::test_continuation_arguments_take_numpy_numbers"),
    m("stability-of-not-converged", "a refined result that stopped short of tol (not_converged) gets a stability index",
      "refinement.py", 'and verdict.status != Status.NOT_CONVERGED:', 'and sol.status != Status.NOT_CONVERGED:',
      "tests/test_stability.py::test_no_stability_index_for_a_result_that_did_not_converge"),
    m("continuation-to-true", "continue_branch(problem, name, True) continues to 1.0 (True read as a number)",
      "continuation.py", "    if isinstance(to, bool):\n", "    if False:\n",
      "tests/test_continuation.py::test_check_refuses_what_the_api_cannot_continue"),
    m("continuation-max-step-true", "continue_branch(..., max_step=True) takes a step of 1",
      "continuation.py", "(isinstance(max_step, bool) or not (", "(False or not (",
      "tests/test_continuation.py::test_check_refuses_what_the_api_cannot_continue"),
    m("continuation-name-unchecked", "continue_branch(problem, 3, ...) an AttributeError instead of the --parameter message",
      "continuation.py", "    if not isinstance(parameter_name, str):\n", "    if False:\n",
      "tests/test_continuation.py::test_check_refuses_what_the_api_cannot_continue"),
    m("continuation-uncertified-unsaid", "a branch stopped by points that do not certify on the start's mesh blames "
      "corrector failures or sharp turns", "continuation.py", "self.h, uncertified = self.h * SHRINK, sol.message",
      "self.h, uncertified = self.h * SHRINK, None",
      "tests/test_continuation.py::test_a_branch_stopped_by_points_that_do_not_certify_on_the_start_mesh_says_so"),
    m("continuation-lists-tangents", "the 'no such field' message lists real fields that --parameter refuses: "
      "end tangent components, off-axis ends, a closed table's knots and end values",
      "parameter.py", "if _accepted(problem, n)]",
      "if n.split('.')[0] in ROOTS and isinstance(_lookup(data, _tokens(n)), float)]",
      "tests/test_continuation.py::test_an_unknown_parameter_lists_only_the_real_fields"),
    m("mesh-check-fold-zero-unmatched", "the mesh check counts the halved mesh's unexplained zero eigenvalue as a zero "
      "mode but not the solution mesh's (a located fold: 'NOT mesh-converged')", "stability.py",
      'for r in (fine, main))', 'for r in (fine, {**main, "eigenvalues": []}))',
      "tests/test_continuation.py::test_the_folds_mesh_check_compares_its_zero_eigenvalue_with_the_halved_meshs"),
    m("event-index-none-printed", "a fold located with --no-stability is summarised '(index None → None)'",
      "branch.py", "        if self.index_before is None and self.index_after is None:\n", "        if False:\n",
      "tests/test_continuation.py::test_a_fold_without_the_index_says_so_in_the_summary"),
    # ------------------------------------------------- QA 15: mirror cases of the conventions (tests/test_mirror_cases.py)
    m("replace-turns-stale", "replace(curve__turning_number=-1) keeps the old default circle turns (+1)", "problem.py",
      'initial.pop("turns", None)', "pass", "tests/test_replace_given.py::test_a_turning_number_change_moves_guess_turns_the_file_spells_out_as_its_default"),
    m("replace-shape-stale", "replace(curve__turning_number=0) keeps the old default circle shape", "problem.py",
      'initial.pop("shape", None)', "pass", "tests/test_mirror_cases.py"),
    # ------------------------------------------------- replace as an edit of the file (tests/test_replace_given.py)
    m("replace-keeps-filled-defaults", "replace starts from every field of to_dict, the defaults validation filled in "
      "among them (a closed planar curve's turning number 1 survives curve.dimension = 3)", "problem.py",
      "    if given is None:\n        return data", "    if True:\n        return data", "tests/test_replace_given.py"),
    m("replace-profile-params-carry", "a new stiffness profile keeps the old profile's parameters", "problem.py",
      '(("initial", "shape"), ("stiffness", "profile"))', '(("initial", "shape"),)', "tests/test_replace_given.py"),
    m("replace-none-not-removed", "replace(field=None) sets None instead of removing the field", "problem.py",
      "        if value is None:  # the field removed: as if the file had not set it", "        if False:",
      "tests/test_replace_given.py"),
    m("replace-no-removal-hint", "an error of a field the problem set does not say replace(field=None) removes it",
      "problem.py", "if exc.field not in (self.given or ()) or key in changes:", "if True:",
      "tests/test_replace_given.py"),
    m("local-replace-forgets-set-fields", "the re-solve path's replace keeps the old problem's set fields, not its "
      "own changes'", "problem.py", "given=None if self.given is None else kept | _paths(data)", "given=self.given",
      "tests/test_replace_given.py"),
    m("branch-point-holonomy-raw", "a branch point's problem keeps a holonomy past 2π raw (validation reduces it)",
      "parameter.py", 'holonomy_in_range(float(value)) if tokens == ["curve", "holonomy"] else float(value)',
      "float(value)", "tests/test_continuation_3d.py::test_a_branch_point_problem_is_the_validated_problem_at_its_value"),
    m("end-turning-unchecked", "the certificate of an open planar curve does not compare its turning with the imposed one",
      "certificate.py", "    elif ends_turning is not None:\n", "    elif False:\n",
      "tests/test_end_turning.py::test_a_curve_off_the_imposed_branch_fails_its_certificate"),
    m("end-theta-row-a-turn-off", "the end angle row imposes one turn more than the model's ends_turning says",
      "models.py", 'add("end.theta", target, lambda x0, xe, G: xe[0])',
      'add("end.theta", target, lambda x0, xe, G: xe[0] - 2 * math.pi)', "tests/test_end_turning.py"),
    # ------------------------------------- eigenvalues modulo the gauged rotations (tests/test_stability.py)
    m("stability-no-quotient", "a closed curve's directions normalised as gauged (δT(0) = 0), not modulo rotations",
      "symmetries.py", "    if not kkt.closed:\n        return np.zeros((kkt.w.size, 0))",
      "    if True:\n        return np.zeros((kkt.w.size, 0))",
      "tests/test_stability.py::test_planar_circle_eigenvalues_are_the_closed_form"),
    m("stability-quotient-mv-only-shift", "the Krylov space's mass without the quotient (the shifts keep it)",
      "banded.py", "return out - Q @ (Q.T @ v) if Q.shape[1] else out", "return out",
      "tests/test_stability.py::test_planar_circle_eigenvalues_are_the_closed_form"),
    m("stability-quotient-count", "the quotient border's r negative pivots counted as eigenvalues below σ > 0",
      "banded.py", "negative=f.negative - r * (sign > 0)", "negative=f.negative",
      "tests/test_stability.py::test_planar_circle_eigenvalues_are_the_closed_form"),
    m("dense-reference-gauged", "the dense reference's mass without the quotient", "reduced_hessian.py",
      "    if yq.shape[2]:\n", "    if False:\n", "tests/test_stability.py"),
    # ------------------------------------------------- a re-solve's Python work (branch resolve13, tests/test_resolve_overhead.py)
    m("assembly-plain-rows", "the assembly hands the Solution plain sample rows (its freeze checks every number again)",
      "assembly.py", "        return Samples(map(Samples, values.tolist()))\n", "        return values.tolist()\n",
      "tests/test_resolve_overhead.py"),
    m("hermite-stencil-curvature-spacing", "the cached Hermite weights of the second derivatives scaled by the spacing once",
      "reconstruction.py", "weights[2] * spacing ** 2)", "weights[2] * spacing)", "tests/test_resolve_overhead.py"),
    m("constant-stiffness-slope", "a constant ϱ evaluated on the array gets the slope ϱ' = 1", "stiffness.py",
      "np.asarray(self.params, dtype=float))), np.zeros(s.shape)", "np.asarray(self.params, dtype=float))), np.ones(s.shape)",
      "tests/test_resolve_overhead.py"),
    m("energy-zero-when-stationary", "the reported energy's quadrature follows the NLP cost (zero in stationary mode)",
      "transcription.py", '"energy": cost,', '"energy": cost if minimize else ca.SX(0),', "tests/test_golden.py"),
    # ------------------------------------------------- QA 16: the README read top to bottom
    m("summary-null-constant", "the summary formats a non-finite (null) constant as a number: a TypeError traceback",
      "cli.py", 'if value is not None else "n/a"', 'if True else "n/a"',
      "tests/test_cli.py::test_a_solve_whose_constants_are_not_finite_prints_its_summary_without_a_traceback"),
    m("closure-branch-unscaled", "the stationary closure's branch row of a closed space curve not divided by 1 + |b|²: "
      "126 at explore's root on holonomy_circle_constant, whose Ipopt polish then does not converge",
      "models.py", "return (ca.dot(b, b) * t_end[0] - b[0] ** 2) / (1 + ca.dot(b, b))",
      "return ca.dot(b, b) * t_end[0] - b[0] ** 2",
      "tests/test_closure_branch.py::test_row_is_of_order_one_for_large_moments",
      "tests/test_explore.py::test_explore_finds_the_holonomy_loop_from_its_own_circle"),
    # ------------------------------------- constants' estimates referred to the start point (tests/test_mirror_cases.py)
    m("estimate-constants-at-origin", "the single-mesh estimate of c, b taken at the file's origin, not at the start point",
      "estimate.py",
      '            was = referred.at_point(k[:dim] / L, k[dim:dim + size], now["position"][0])\n'
      '            fixed = referred.at_point((k + dk)[:dim] / L, (k + dk)[dim:dim + size], corrected["position"][0])\n',
      "            was, fixed = k[dim:dim + size], (k + dk)[dim:dim + size]\n",
      "tests/test_mirror_cases.py::test_a_problem_far_from_the_origin_is_estimated_and_certified_as_near_it"),
    m("difference-constants-at-origin", "the halved-mesh estimate of c, b taken at the file's origin",
      "refinement.py", 'if key != "a":', "if False:",
      "tests/test_mirror_cases.py::test_a_problem_far_from_the_origin_is_estimated_and_certified_as_near_it"),
    m("arc-guess-tie-unrounded", "the arc guess's tie between mirror images broken by the unrounded (p, q)",
      "guesses.py", "round(float(np.linalg.norm(pq)), 6), tuple(np.round(pq, 6)), tuple(pq)))",
      "float(np.linalg.norm(pq)), tuple(pq), tuple(pq)))",
      "tests/test_mirror_cases.py::test_the_arc_guess_of_a_moved_problem_is_the_moved_guess"),
    m("tries-no-period-shift", "a closed curve started one period of ϱ later counted as another curve",
      "tries.py", "            return tuple(j / m for j in range(m))", "            return (0.0,)",
      "tests/test_explore.py::test_a_curve_started_one_stiffness_period_later_is_the_same_curve"),
    Mutant("slopes-from-node-values", "the collocation slopes and end state from the node values, not their changes "
           "x_j − x_0 (either alone keeps the 10⁴·L rod within the floor)",
           (("transcription.py", "    slopes = ca.mtimes(change, ca.DM(scheme.C[1:, :]))",
             "    slopes = ca.mtimes(Xk, ca.DM(scheme.C))"),
            ("transcription.py", "x0 + ca.mtimes(change, ca.DM(scheme.D[1:]))", "ca.mtimes(Xk, ca.DM(scheme.D))")),
           ("tests/test_large_states.py::test_a_curve_far_from_the_origin_is_solved_as_near_it",
            "tests/test_planar_known.py::test_paper_examples_are_constant_moment_curves")),
    m("nlp-tolerance-no-floor", "Newton and Ipopt held to the request's tolerance below the defects' rounding floor",
      "status.py", "    return base if floor <= base else 2.0 ** math.ceil(math.log2(floor))", "    return base",
      "tests/test_large_states.py::test_the_nlp_tolerance_is_the_requests_unless_rounding_forbids_it"),
    m("nlp-tolerance-no-theta", "the size of a planar guess without its tangent angle θ (positions only)",
      "guesses.py", "    theta = float(np.max(np.abs(guess.theta))) if isinstance(guess, Guess) else 0.0",
      "    theta = 0.0", "tests/test_large_states.py::test_a_300_turn_circle_is_solved_on_its_first_mesh"),
    m("guess-samples-fixed", "a guess of many turns sampled at the fixed 2001 points",
      "guesses.py", "    return max(FINE, SAMPLES_PER_TURN * math.ceil(planned_turns(problem)) + 1)", "    return FINE",
      "tests/test_large_states.py::test_the_guess_of_many_turns_is_sampled_finely_enough_to_be_that_circle"),
    m("first-mesh-not-resolved", "the default first mesh kept however many turns the guess has",
      "solve.py", "        if needed > len(self.mesh) - 1:", "        if False:",
      "tests/test_large_states.py::test_the_guess_of_many_turns_is_sampled_finely_enough_to_be_that_circle"),
    m("first-mesh-given-ignored", "a first mesh the problem file sets is replaced by the guess's resolution",
      "solve.py", '    if "solver.intervals" in (problem.given or ()):\n        return opts["intervals"]\n', "",
      "tests/test_large_states.py::test_the_guess_of_many_turns_is_sampled_finely_enough_to_be_that_circle"),
    m("estimate-rounding-absolute", "the linearised estimate's rounding level absolute (1e-12), whatever the states' size",
      "estimate.py", "    rounding = max(ROUNDING, ROUNDING_STATES * np.finfo(float).eps * float(np.max(np.abs(x0))))",
      "    rounding = ROUNDING", "tests/test_large_states.py::test_the_estimate_of_large_states_is_trusted_at_their_rounding_floor"),
    # ------------------------------------------------- QA 19: the mechanics read off a solution (tests/test_mechanics.py)
    m("conventions-planar-force-end", "the planar conventions put a on the rod's s = L end (it acts at s = 0)",
      "curves/layouts.py", "a = force on the rod at s = 0 (−a at s = L)", "a = force on the rod at s = L (−a at s = 0)",
      "tests/test_mechanics.py::test_the_conventions_say_where_the_constants_act"),
    m("conventions-spatial-force-end", "the 3-D conventions give a the planar sign (force on the rod at s = 0)",
      "curves/layouts.py", "a = force on the rod at s = L (−a at s = 0; the", "a = force on the rod at s = 0 (−a at s = L; the",
      "tests/test_mechanics.py::test_the_conventions_say_where_the_constants_act"),
    m("csv-constants-rounded", "the CSV's constants line rounds a, c (b, μ) to 6 digits", "export.py",
      'return repr(float(v)) if math.isfinite(v) else "null"', 'return f"{float(v):.6g}" if math.isfinite(v) else "null"',
      "tests/test_export.py::test_csv_and_vtp_carry_the_end_reactions"),
    m("vtp-constants-missing", "the VTP's field data without the constants", "export.py",
      "    field += [array(name, value.reshape(-1), value.size) for name, value in _constants(sol).items()\n"
      "              if np.all(np.isfinite(value))]\n", "",
      "tests/test_export.py::test_csv_and_vtp_carry_the_end_reactions"),
    m("vtp-constant-nan-kept", "the VTP writes a constant that is not finite as nan, which VTK's ASCII reader cannot read",
      "export.py", "              if np.all(np.isfinite(value))]", "              ]",
      "tests/test_export.py::test_csv_and_vtp_carry_the_end_reactions"),
    m("sigterm-said-ctrl-c", "the messages of a command stopped by SIGTERM say it was interrupted by Ctrl-C",
      "interrupt.py", '    return "SIGTERM" if terminated() else "Ctrl-C"', '    return "Ctrl-C"',
      "tests/test_explore.py::test_tries_ctrl_c_from_outside_keeps_the_tries_that_finished",
      "tests/test_cli.py::test_a_sigterm_ends_explore_and_continue_as_their_ctrl_c_in_143"),
    m("gaussian-bump-off-centre", "a Gaussian bump centred 0.01 further along than its file says", "stiffness.py",
      "rho += amp * ca.exp(-((s - center) ** 2)", "rho += amp * ca.exp(-((s - center - 0.01) ** 2)",
      "tests/test_mechanics.py::test_the_bump_strip_file_states_its_own_curvatures"),
    m("planar-a-reported-at-end", "the planar JSON's a is the force on the rod at s = L (−a), the solve's own a kept",
      "curves/planar.py", '"multipliers": {"a": a, "c": c, "Lambda": lam}', '"multipliers": {"a": -a, "c": c, "Lambda": lam}',
      "tests/test_mechanics.py::test_a_cantilever_under_a_tip_load_is_the_clamped_pinned_rod_through_its_tip"),
    m("end-force-key-unexplained", "an end's force / moment key refused without saying that loading is rigid",
      "problem.py", "explained=dict.fromkeys(_LOADS, _RIGID_LOADING))", "explained=None)",
      "tests/test_cli.py::test_bad_input_exit_2_with_message"),
    m("reaction-planar-end-moment-sign", "the 2-D end reaction's moment −ϱκ(L) (the part before L on the support)",
      "reactions.py", '"moment": moment(end)}}', '"moment": 0.0 - moment(end)}}',
      "tests/test_mechanics.py::test_planar_constants_are_the_end_reactions_by_virtual_work"),
    m("reaction-spatial-force-planar-sign", "the 3-D end reaction's force −a, the planar sign", "reactions.py",
      '"end": {"force": a, "moment": moment3(end)}}', '"end": {"force": [0.0 - v for v in a], "moment": moment3(end)}}',
      "tests/test_mechanics.py::test_spatial_constants_are_the_end_reactions_by_virtual_work"),
    m("reaction-spatial-moment-cross-order", "the 3-D reaction moment's first component from γ×a instead of a×γ",
      "reactions.py", "a[1] * x[2] - a[2] * x[1] + b[0]", "a[2] * x[1] - a[1] * x[2] + b[0]",
      "tests/test_mechanics.py::test_spatial_constants_are_the_end_reactions_by_virtual_work"),
    m("reaction-planar-moment-about-origin", "the 2-D reaction moments c − ⟨Ja, γ⟩ taken at the origin, not at the ends",
      "reactions.py", "return c + a[1] * x[0] - a[0] * x[1]", "return c + 0 * x[0]",
      "tests/test_mechanics.py::test_reaction_moments_are_the_bending_moments_at_the_ends_of_a_rod_away_from_the_origin"),
    m("reaction-spatial-moment-second-sign", "the 3-D reaction moment's second component with (a×γ)₂ negated",
      "reactions.py", "a[2] * x[0] - a[0] * x[2] + b[1]", "a[0] * x[2] - a[2] * x[0] + b[1]",
      "tests/test_mechanics.py::test_reaction_moments_are_the_bending_moments_at_the_ends_of_a_rod_away_from_the_origin"),
    m("energy-text-floor-ignored", "the message calls the energy estimate relative also where B < ϱ_ref/L",
      "status.py", "if energy is None or floor is None or not abs(energy) < floor:", "if True:",
      "tests/test_mechanics.py::test_a_nearly_straight_rods_energy_estimate_says_what_it_is_relative_to"),
    m("energy-text-of-b-unscaled", "the energy error 'of B' printed as the floor's figure", "status.py",
      "relative * floor / abs(energy):.1e} of B", "relative:.1e} of B",
      "tests/test_mechanics.py::test_a_nearly_straight_rods_energy_estimate_says_what_it_is_relative_to"),
    m("straight-segment-refused", "end points exactly L apart refused as further than L", "problem.py",
      "if gap > length * (1 + 1e-12):", "if gap > length * (1 - 1e-12):",
      "tests/test_mechanics.py::test_a_rod_held_straight_at_its_length_reports_no_force_its_buckled_neighbour_eulers"),
    m("max-iter-advice-lost", "a solve that used up solver.max_iter advised only another guess or more intervals",
      "status.py", "if ipopt is not None and ipopt.return_status == MAX_ITERATIONS:", "if False:",
      "tests/test_status.py::test_used_up_iterations_advise_raising_max_iter_first"),
    m("dict-key-not-string", "a problem dict with a non-string key: a TypeError from difflib, not a ProblemError",
      "problem.py", "if not isinstance(key, str):  # a dict's key", "if False:  # a dict's key",
      "tests/test_building_blocks.py::test_a_dict_key_that_is_no_string_is_named"),
    m("replace-preset-unhashable", "replace(solver__accuracy=[...]) looked the list up among the presets: a TypeError",
      "problem.py", "        if isinstance(preset, str):  # a new preset", "        if preset is not None:  # a new preset",
      "tests/test_building_blocks.py::test_replace_with_an_accuracy_that_is_no_name_says_what_was_expected"),
    m("wrong-table-unnamed", "a key of another table (samples in [stiffness]) got a far-fetched did-you-mean",
      "problem.py", "homes = [_table_name(t) for t, keys in TABLE_FIELDS.items() if key in keys and t]", "homes = []",
      "tests/test_cli.py::test_bad_input_exit_2_with_message"),
    m("toml-recursion-uncaught", "a TOML file nested thousands of levels deep: tomllib's RecursionError, unnamed",
      "problem.py", "    except RecursionError:  # tomllib parses", "    except ArithmeticError:  # tomllib parses",
      "tests/test_cli.py::test_bad_input_exit_2_with_message"),
    m("sigterm-not-handled", "SIGTERM killed solve at once (exit -15), leaving the -o folder it had created",
      "cli.py", "        with terminable(), interruptible():", "        with interruptible():",
      "tests/test_cli.py::test_a_real_signal_inside_ipopt_ends_cleanly"),
    m("sigterm-lost-where-sigint-ignored", "under nohup (SIGINT ignored) a SIGTERM became an ignored SIGINT: the solve ran on",
      "interrupt.py", "if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:  # nothing would take it",
      "if False:  # nothing would take it",
      "tests/test_cli.py::test_a_sigterm_where_ctrl_c_is_ignored_still_ends_the_process"),
    m("length-range-generic", "curve.length = 1e300 refused as 'at most 1e+50', not with its range 1e-6 … 1e12",
      "problem.py", 'check.number(t, "curve.length", positive=True, bound=None)', 'check.number(t, "curve.length", positive=True)',
      "tests/test_cli.py::test_bad_input_exit_2_with_message"),
    m("tol-range-generic", "solver.tol = 1e300 refused as 'at most 1e+50', not with its range 1e-16 … 0.1",
      "problem.py", 'check.number(t, "solver.tol", d["tol"], positive=True, bound=None)',
      'check.number(t, "solver.tol", d["tol"], positive=True)', "tests/test_cli.py::test_bad_input_exit_2_with_message"),
    m("export-folder-unchecked", "export --to under a file: 'cannot write afile (File exists)', a bare FileExistsError",
      "export.py", "created.append(prepare_directory(path.parent))", "path.parent.mkdir(parents=True, exist_ok=True)",
      "tests/test_export.py::test_export_under_a_file_names_the_folder_and_leaves_no_folder_behind"),
    m("export-folders-left", "a refused export left the folders it had made for its other --to files",
      "export.py", "remove_created(folders)", "folders.clear()",
      "tests/test_export.py::test_export_under_a_file_names_the_folder_and_leaves_no_folder_behind"),
    m("sweep-folder-a-file", "sweep -o FILE: '-o FILE: cannot write there (File exists)', not solve's 'is not a folder'",
      "sweep.py", "        refused = not_a_folder(self.path)\n", "        refused = None\n",
      "tests/test_sweep.py::test_an_output_folder_that_is_a_file_is_refused_as_solve_refuses_it"),
    m("straight-holonomy-unchecked", "a straight rod (gap = L) with a holonomy its end normals cannot have: minutes of Ipopt",
      "problem.py", "    if wrapped(holonomy - straight) > 1e-9:", "    if False:",
      "tests/test_cli.py::test_a_straight_rod_with_another_twist_than_its_normals_is_infeasible"),
    m("solver-mesh-unchecked", "oe.Solver(problem, mesh) built on any array: IndexError, CasADi's assertion, negative intervals",
      "solve.py", 'checked_edges(mesh, "oe.Solver")', "np.asarray(mesh, dtype=float)",
      "tests/test_building_blocks.py::test_a_solver_mesh_that_is_no_set_of_edges_of_0_to_1_is_refused_by_name"),
    m("output-overwrites-problem", "solve pp.json -o its folder replaced the problem file by its solution",
      "cli.py", "    clash = _overwrites_problem(path, out, problem)", "    clash = None",
      "tests/test_cli.py::test_an_output_that_is_the_problem_file_itself_is_refused"),
    m("sigterm-kills-explore", "SIGTERM killed explore at once (exit -15), its curves found so far lost",
      "cli.py", "            with terminable():\n                return _terminated_code(explore(args))",
      "            return explore(args)",
      "tests/test_cli.py::test_a_sigterm_ends_explore_and_continue_as_their_ctrl_c_in_143"),
    m("sigterm-tries-130", "solve --tries ended by SIGTERM after writing its finished tries exited 130, not 143",
      "cli.py", "            return _terminated_code(_solve(args))", "            return _solve(args)",
      "tests/test_explore.py::test_tries_ctrl_c_from_outside_keeps_the_tries_that_finished"),
    m("continue-hook-unchecked", "continue_branch(progress=3) failed after the first point: 'int' object is not callable",
      "continuation.py", "        if hook is not None and not callable(hook):", "        if False:",
      "tests/test_continuation.py::test_a_hook_that_is_no_function_is_refused_before_anything_is_solved"),
    m("json-problem-unexplained", "a solution JSON given as the problem file: only TOML's 'Invalid statement'",
      "problem.py", 'if text.lstrip().startswith("{") else ""', 'if False else ""',
      "tests/test_cli.py::test_bad_input_exit_2_with_message"),
    m("evaluate-float32-end-refused", "Solution.evaluate refuses float32(L), the float32 end of the curve (2π rounds up "
      "by 1.7e-7): np.linspace(0, L, n, dtype=np.float32) from a renderer raised 'outside the curve's arc lengths'",
      "solution.py", 'float(np.finfo(given.dtype).eps) if given.dtype.kind == "f" else 0.0', "0.0",
      "tests/test_evaluate.py::test_float32_arc_lengths_reach_the_end_of_the_curve"),
    m("radius-limit-rounded-up", "the refused OBJ radius quotes the folding limit 1.23456789 as 'use a radius below "
      "1.235' (rounded to nearest), and 1.2349, below the quoted value, is refused again", "export.py",
      "{_rounded_down(limit):.4g}", "{limit:.4g}",
      "tests/test_export.py::test_the_largest_admissible_radius_quoted_is_admissible"),
    m("unframed-normal-not-chained", "a 3-D model without a frame takes (κ₁, κ₂) in each interval's own restarted "
      "normal, not the parallel frame chained across the mesh points (the JSON curvature jumps at every mesh point)",
      "curves/spatial.py", "np.concatenate([[0.0], np.cumsum(turns)])", "np.zeros(len(turns) + 1)",
      "tests/test_spatial.py::test_curvature_function_of_a_model_without_a_frame_does_not_depend_on_the_sample_count"),
    m("evaluate-normal-restarted", "Solution.evaluate's 3-D normal is each interval's own restarted normal, not the "
      "parallel frame of (κ₁, κ₂): it jumps at every mesh point of a model without a frame", "solution.py",
      'out["normal"] = (values[6:9].T if arrays["constants"] is None else', 'out["normal"] = (values[6:9].T if True else',
      "tests/test_evaluate.py::test_3d_evaluate_gives_the_parallel_frame_of_the_curvature_function"),
    m("evaluate-ignores-start-normal", "Solution.evaluate's 3-D normal starts at T(0)×e_i, not at the open curve's "
      "start normal, so it is not the frame of the file's (κ₁, κ₂)", "solution.py",
      'trajectory, s / self.length, values, tangent, starts, args, self.closed, start.get("normal")))',
      'trajectory, s / self.length, values, tangent, starts, args, self.closed, None))',
      "tests/test_spatial.py::test_free_twist_with_end_normals_is_measured_from_the_start_normal"),
    m("vtp-null-energy-nan", "the VTP of a solution whose energy is null writes energy 'nan', which VTK's ASCII reader "
      "cannot read", "export.py",
      '(("energy", sol.energy), ("length", sol.length), ("holonomy", sol.holonomy)) if value is not None]',
      '(("energy", math.nan if sol.energy is None else sol.energy), ("length", sol.length), '
      '("holonomy", sol.holonomy)) if value is not None]',
      "tests/test_export.py::test_vtp_of_a_solution_without_energy_holds_only_numbers_vtk_reads"),
    m("evaluate-unchunked", "Solution.evaluate runs the dense output over all points at once: 400,000 points of a 3-D "
      "curve peak at ~6× the fields returned (1 GB of RSS for 10⁶)", "solution.py",
      "EVALUATE_CHUNK = 65536", "EVALUATE_CHUNK = 1 << 40",
      "tests/test_evaluate.py::test_many_arc_lengths_are_evaluated_in_bounded_memory"),
]



class Sources:
    """The original bytes and modification times of the package's files, restored on demand."""

    def __init__(self) -> None:
        self.original = {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in PACKAGE.rglob("*.py")}

    def mutated(self, mutant: Mutant) -> dict[Path, str]:
        """The mutated texts of the files ``mutant`` edits, each compiled (a SyntaxError names the mutant's file)."""
        texts: dict[Path, str] = {}
        for name, old, new in mutant.edits:
            path = PACKAGE / name
            text = texts.get(path, self.original[path][0].decode("utf-8"))
            count = text.count(old)
            if count != 1:
                raise ValueError(f"{mutant.id}: the text to replace occurs {count} times in {name}: {old!r:.80}")
            texts[path] = text.replace(old, new)
        for path, text in texts.items():
            compile(text, str(path), "exec")
        return texts

    def apply(self, mutant: Mutant) -> None:
        for path, text in self.mutated(mutant).items():
            path.write_text(text, encoding="utf-8")

    def restore(self) -> None:
        for path, (data, mtime) in self.original.items():
            if not path.exists() or path.read_bytes() != data:
                path.write_bytes(data)
            os.utime(path, ns=(mtime, mtime))


def run_suite(mutant: Mutant, timeout: float) -> tuple[str, float]:
    """Run the suite on the mutated tree; returns (what caught it, or "SURVIVED", seconds)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONDONTWRITEBYTECODE": "1"}
    t0 = time.perf_counter()
    # pytest does not keep the order of overlapping arguments: the likely catchers run alone first
    for targets in ([list(mutant.first)] if mutant.first else []) + [["tests"]]:
        # the list's own check fails on every mutated tree (the mutant's text is gone): it catches nothing
        cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
               "--deselect", "tests/test_mutant_list.py::test_every_mutant_text_occurs_exactly_once_and_its_first_tests_exist",
               "--deselect", "tests/test_mutant_list.py::test_every_mutated_source_compiles", *targets]
        try:
            run = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True,
                                 timeout=max(1.0, timeout - (time.perf_counter() - t0)))
        except subprocess.TimeoutExpired:
            return f"timeout after {timeout:g} s", time.perf_counter() - t0
        if run.returncode != 0:
            found = re.search(r"^(?:FAILED|ERROR) (\S+)", run.stdout, re.MULTILINE)
            return (found.group(1) if found else f"pytest exit {run.returncode}"), time.perf_counter() - t0
    return "SURVIVED", time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--list", action="store_true", help="list the mutants and exit")
    parser.add_argument("--only", nargs="+", metavar="ID", help="run only these mutants")
    parser.add_argument("--timeout", type=float, default=1800.0, help="seconds per suite run (default 1800)")
    args = parser.parse_args(argv)
    mutants = [x for x in MUTANTS if not args.only or x.id in args.only]
    unknown = sorted(set(args.only or ()) - {x.id for x in MUTANTS})
    if unknown:
        parser.error(f"--only: no mutant named {', '.join(unknown)} (ids are separated by spaces; --list shows them)")
    if args.list:
        for x in mutants:
            print(f"{x.id:28s} {x.what}")
        return 0
    sources = Sources()

    def stop(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stop)
    rows = []
    try:
        for x in mutants:
            try:
                sources.apply(x)
                caught_by, seconds = run_suite(x, args.timeout)
            finally:
                sources.restore()
            rows.append((x, caught_by, seconds))
            print(f"{x.id:28s} {seconds:7.1f} s  {caught_by}", file=sys.stderr, flush=True)
    except KeyboardInterrupt:
        sources.restore()
        print("interrupted: sources restored", file=sys.stderr)
        return 130
    finally:
        sources.restore()
        signal.signal(signal.SIGTERM, previous)
    width = max(len(x.id) for x, _, _ in rows)
    print(f"{'mutant':{width}s}  {'seconds':>7s}  caught by")
    for x, caught_by, seconds in rows:
        print(f"{x.id:{width}s}  {seconds:7.1f}  {caught_by}   ({x.what})")
    caught = sum(1 for _, c, _ in rows if c != "SURVIVED")
    print(f"caught {caught} of {len(rows)}")
    return 0 if caught == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
