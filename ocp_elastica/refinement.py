"""Solving to a requested accuracy: a posteriori error estimates and mesh refinement.

``solver.tol`` is the error of the answer. The error of a solution on a mesh M, field by field, is estimated
from M alone (:func:`ocp_elastica.estimate.estimate`: a linearised multiple-shooting correction of its
mesh-point states and constants); where that correction is not trusted, by comparison with the solution on M
with every interval halved (warm-started from it, :func:`difference`): for an energy of order p (2d Legendre,
2d − 1 Radau) the difference is the error of the coarser solution times 1 ± 2⁻ᵖ. The estimates belong to the
returned solution and are reported with it. While a gated one (:func:`ocp_elastica.status.gated_keys`)
exceeds tol, the intervals whose local defect (:meth:`Solver.interval_errors`) is largest are split, each into
as many pieces as an h^(d+1) local error needs to come below its share, until the estimate is ≤ tol or the
mesh would exceed ``solver.max_intervals`` (then the status is "not_converged" and the reached estimate is
reported). If Ipopt does not converge on the first mesh, it is halved and solved again from the guess, at
most twice.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Callable

import numpy as np

from . import descent, progress, referred
from .interrupt import checkpoint
from .mesh import MAX_SPLIT, SAFETY, halved, refined  # noqa: F401  (re-exported)
from .models import in_family  # noqa: F401  (re-exported)
from .problem import CERTIFIABLE_TOL, MAX_TOL, Problem, require_problem
from .certificate import Certificate
from .solution import Solution
from .solve import Solver, first_intervals
from .estimate import estimate as single_mesh, weak_direction
from .status import TIME_LIMIT, Status, conclude, gated, gated_keys, worst_estimate

STALLS = 2  # refinements in a row that do not halve the worst gated estimate: it sits at its rounding floor
RETRIES = 2  # halvings of a first mesh on which Ipopt does not converge (it may be too coarse for the curve)


def difference(coarse: Solution, fine: Solution, energy_scale: float, coarse_certificate: Certificate | None = None,
               fine_certificate: Certificate | None = None) -> dict[str, float]:
    """The error estimate of ``coarse`` (``fine``: the solve on the halved mesh), one number per field:

    - ``position`` (/L), ``tangent`` (absolute), ``curvature`` (relative to max |κ|), ``Lambda`` (relative to
      max ½ϱκ² + |a|): the coarse certificate's deviation of that field (the reported, reconstructed field
      against the exact elastica through the same start point with the same constants) plus the largest
      difference on the coarse certificate's grid between the two meshes' re-integrated curves (the effect
      of the errors of the constants and of the free start data);
    - the constants ``a`` (relative to ϱ_ref/L²), ``c`` or ``b`` (relative to ϱ_ref/L, referred to each curve's
      start point: :func:`ocp_elastica.referred.at_point`): |k − k_fine|;
    - ``energy``: |B − B_fine| / max(|B_fine|, ``energy_scale``).

    Without the certificates (``None``) only ``position`` (the deviation) and ``energy``. Where solutions come in
    families (:func:`in_family`) the two meshes may pick different members: there the fields are estimated by
    the deviations alone and the constants are not estimated."""
    de = abs(coarse.energy - fine.energy) / max(abs(fine.energy), energy_scale)
    if coarse_certificate is None or fine_certificate is None or coarse_certificate.reintegrated is None \
            or fine_certificate.reintegrated is None:
        return {"position": float(coarse.residuals["reintegration"]), "energy": float(de)}
    if in_family(coarse.problem):
        return {**coarse_certificate.fields(), "energy": float(de)}
    rc, rf = coarse_certificate.reintegrated, fine_certificate.reintegrated
    index = np.clip(np.searchsorted(rf["sigma"], rc["sigma"] - 1e-13), 0, len(rf["sigma"]) - 1)
    L = coarse.length
    kc = rc["curvature"].reshape(len(rc["sigma"]), -1)
    kf = rf["curvature"].reshape(len(rf["sigma"]), -1)[index]
    a = np.asarray(coarse.multipliers["a"], dtype=float)
    scales = {"position": L, "tangent": 1.0, "curvature": max(np.max(np.linalg.norm(kc, axis=1)), 1e-300 / L),
              "Lambda": max(np.max(0.5 * rc["rho"] * np.sum(kc ** 2, axis=1)) + float(np.linalg.norm(a)), 1e-300)}
    between = {"position": rc["position"] - rf["position"][index], "tangent": rc["tangent"] - rf["tangent"][index],
               "curvature": kc - kf, "Lambda": (rc["Lambda"] - rf["Lambda"][index])[:, None]}
    deviations = coarse_certificate.fields()
    estimate = {k: float(deviations.get(k, 0.0) + np.max(np.linalg.norm(v.reshape(len(index), -1), axis=1)) /
                         scales[k]) for k, v in between.items()}
    rho_ref, units = energy_scale * L, {"a": L * L, "b": L, "c": L}
    for key in ("a", "b", "c"):
        if key in coarse.multipliers:
            both = [np.asarray(sol.multipliers[key], dtype=float) for sol in (coarse, fine)]
            if key != "a":  # referred to the start point: where the file puts the origin does not enter
                both = [referred.at_point(sol.multipliers["a"], value, sol.position[0])
                        for sol, value in zip((coarse, fine), both)]
            estimate[key] = float(np.linalg.norm(np.atleast_1d(both[0] - both[1])) * units[key] / rho_ref)
    estimate["energy"] = float(de)
    return estimate


def _level(solver: Solver, sol: Solution, estimate: dict | None) -> dict:
    return {"intervals": int(solver.layout.N), "status": sol.status, "energy": sol.energy,
            "estimate": estimate, "iterations": sol.solver["iterations"],
            "build_seconds": sol.solver["build_seconds"], "solve_seconds": sol.solver["solve_seconds"]}


Step = Callable[[Problem, "np.ndarray | None", "Solver | None"], "tuple[Solver, Solution]"]


def fresh_step(problem: Problem, mesh: np.ndarray | None, start: Solver | None) -> tuple[Solver, Solution]:
    """One solve on ``mesh`` with a new build (warm-started from ``start``'s solution when given; a cold solve
    on the problem's own mesh first descends on a coarse one where that pays, :mod:`ocp_elastica.descent`)."""
    coarse = descent.basin(problem) if mesh is None and start is None else None
    solver = Solver(problem, mesh, start=start if start is not None else descent.start(coarse))
    return solver, descent.credited(solver.solve(), coarse)


def solve(problem: Problem, step: Step = fresh_step, retries: int = RETRIES) -> Solution:
    """Solve ``problem`` to its ``solver.tol`` (or once on its mesh, estimated there, when ``solver.refine`` is false) and return
    the solution with ``error_estimate`` {position, energy} and ``mesh`` {intervals, edges, history}. With
    ``solver.time_limit`` the work stops at that many seconds: the best converged solution so far (else the
    stopped one) is returned as "not_converged". Progress goes to the active :func:`progress.monitor`.
    ``step(problem, mesh, start)`` runs each solve (default :func:`fresh_step`; a sweep passes one that
    re-solves solvers it built before). With ``[initial] tries`` > 1 (and the default ``step``) the problem is
    solved from that many guesses and the answer carries the others (:func:`ocp_elastica.tries.solve_tries`).
    ``retries``: how many times a first mesh on which Ipopt does not converge is halved and solved again from
    the guess (the tries pass 0 for their alternative guesses)."""
    require_problem(problem, "oe.solve")
    if step is fresh_step and problem.initial.get("tries", 1) > 1:
        from .tries import solve_tries

        return solve_tries(problem)
    with progress.monitor(problem.solver["time_limit"]) as mon:
        return _refine(problem, mon, step, retries)


def _refine(problem: Problem, mon: progress.Monitor, step: Step, retries: int = RETRIES) -> Solution:
    opts = problem.solver
    t0 = time.perf_counter()
    mon.say(f"{problem.name}: solving on {first_intervals(problem)} intervals × degree {opts['degree']}")
    solver, sol = step(problem, None, None)
    if opts["tol"] < CERTIFIABLE_TOL:  # below it the certificate says why; no mesh helps
        return _finish(sol, solver, None, [_level(solver, sol, None)], [sol], t0, None)
    energy_scale = solver.scale.stiffness / problem.length  # ϱ_ref/L (the solver's scaling: reference_stiffness)
    if not opts["refine"]:
        return _unrefined(problem, mon, step, solver, sol, t0, energy_scale)
    tol, cap = opts["tol"], opts["max_intervals"]
    order = opts["degree"] + 1
    keys = gated_keys(in_family(problem.to_dict()))
    history: list[dict] = []
    spent: list[Solution] = [sol]
    solver, sol = _retry_halved(problem, mon, step, solver, sol, history, spent, retries)
    best: tuple[Solution, Solver, dict | None] | None = None  # the last converged solve and its estimate
    stalls, last = 0, math.inf
    while True:
        if sol.status == Status.NOT_CONVERGED:
            history.append(_level(solver, sol, None))
            if best is not None and sol.solver["ipopt_status"] == TIME_LIMIT:
                return _finish(best[0], best[1], best[2], history, spent, t0, _time_limit(best[2], mon))
            return _finish(sol, solver, None, history, spent, t0, None)
        checkpoint("refinement")
        best = (sol, solver, None)
        if mon.expired():
            history.append(_level(solver, sol, None))
            return _finish(sol, solver, None, history, spent, t0, _time_limit(None, mon))
        t_estimate = time.perf_counter()
        check, estimate, failure = _estimate(problem, mon, step, solver, sol, spent, energy_scale)
        seconds = {"estimate_seconds": time.perf_counter() - t_estimate}
        if failure is not None:
            history.append({**_level(solver, sol, None), **seconds})
            return _finish(sol, solver, None, history, spent, t0, failure)
        history.append({**_level(solver, sol, estimate), **seconds})
        best = (sol, solver, estimate)
        worst = worst_estimate(estimate, keys)
        mon.say(f"{solver.layout.N} intervals: estimated error position {estimate['position']:.1e}·L, energy "
                f"{estimate['energy']:.1e}, worst gated field {worst:.1e} (tol {tol:g})")
        if worst <= tol and sol.status == Status.SOLVED:
            return _finish(sol, solver, estimate, history, spent, t0, None, check)
        if not math.isfinite(worst):  # no mesh can be sized from it
            return _finish(sol, solver, estimate, history, spent, t0,
                           f"the error estimate is not finite ({worst}): no refinement can be sized from it")
        stalls, last = (stalls + 1 if worst > 0.5 * last else 0), worst
        if stalls >= STALLS:
            return _finish(sol, solver, estimate, history, spent, t0,
                           _stalled(estimate, keys, tol, history) + _near_family(solver))
        mesh = refined(solver.mesh, solver.interval_errors(), max(worst, tol), tol, order)
        if len(mesh) - 1 > cap:
            history.append({"intervals": len(mesh) - 1, "status": "not attempted", "estimate": None})
            return _finish(sol, solver, estimate, history, spent, t0,
                           f"the error estimate {worst:.2g} is above tol = {tol:g} and the next mesh needs "
                           f"{len(mesh) - 1} intervals > solver.max_intervals = {cap}: raise max_intervals or "
                           f"the degree, or loosen tol" + _near_family(solver))
        if mon.expired():
            return _finish(sol, solver, estimate, history, spent, t0, _time_limit(estimate, mon))
        if check is not None and len(mesh) == len(check.mesh) and np.allclose(mesh, check.mesh, rtol=0, atol=1e-15):
            solver, sol = check, spent[-1]
        else:
            mon.say(f"refining: solving on {len(mesh) - 1} intervals")
            solver, sol = step(problem, mesh, solver)
            spent.append(sol)


def _unrefined(problem: Problem, mon: progress.Monitor, step: Step, solver: Solver, sol: Solution, t0: float,
               energy_scale: float) -> Solution:
    """``solver.refine = false``: the solve on the file's mesh, estimated there like a refinement level (the
    certificate's closure does not bound the constants) and, where a gated estimate of a certified solve is above
    tol, not converged: tol is the error of the answer whether or not the mesh may be refined to reach it."""
    spent = [sol]
    if sol.status == Status.NOT_CONVERGED:
        return _finish(sol, solver, None, [_level(solver, sol, None)], spent, t0, None)
    t_estimate = time.perf_counter()
    check, estimate, failure = _estimate(problem, mon, step, solver, sol, spent, energy_scale)
    history = [{**_level(solver, sol, estimate), "estimate_seconds": time.perf_counter() - t_estimate}]
    tol, keys = problem.solver["tol"], gated_keys(in_family(problem.to_dict()))
    if sol.status == Status.SOLVED and failure is None and estimate is not None \
            and not worst_estimate(estimate, keys) <= tol:  # (a failed certificate keeps its not_certified)
        field = max(gated(estimate, keys), key=lambda k: estimate[k])
        failure = (f"the error estimate of {field} ({estimate[field]:.2g}) is above tol = {tol:g} on these "
                   f"{solver.layout.N} intervals, which solver.refine = false keeps: set refine = true (or drop "
                   f"--no-refine), or raise solver.intervals or the degree, or loosen tol")
    return _finish(sol, solver, estimate, history, spent, t0, failure, check)


def _estimate(problem: Problem, mon: progress.Monitor, step: Step, solver: Solver, sol: Solution,
              spent: list[Solution], energy_scale: float) -> tuple[Solver | None, dict | None, str | None]:
    """(the halved-mesh check solver or None, the error estimate of ``sol``, the failure or None): from the
    solve's own mesh (:func:`ocp_elastica.estimate.estimate`), else — where its linearised correction is not
    trusted — from the difference to the solve on the mesh with every interval halved (warm-started; appended
    to ``spent``)."""
    checkpoint("estimate")
    mon.say(f"estimating the error on {solver.layout.N} intervals (linearised multiple-shooting correction)")
    estimate = single_mesh(solver, sol)
    if estimate is not None:
        return None, estimate, None
    mon.say(f"estimating the error: solving on {2 * solver.layout.N} intervals (every interval halved)")
    check, check_sol = step(problem, halved(solver.mesh), solver)
    spent.append(check_sol)
    if check_sol.status == Status.NOT_CONVERGED:
        failure = (_time_limit(None, mon) if check_sol.solver["ipopt_status"] == TIME_LIMIT else
                   f"the check solve on {check.layout.N} intervals did not converge "
                   f"({check_sol.solver['ipopt_status']}), so there is no error estimate")
        return check, None, failure
    return check, difference(sol, check_sol, energy_scale, solver.certificate, check.certificate), None


def _retry_halved(problem: Problem, mon: progress.Monitor, step: Step, solver: Solver, sol: Solution,
                  history: list[dict], spent: list[Solution], retries: int) -> tuple[Solver, Solution]:
    """A first mesh on which Ipopt fails is too coarse for the curve: start again from the guess on the halved
    mesh, at most ``retries`` times, within ``solver.max_intervals`` and the time limit; returns the last solve
    (``history`` and ``spent`` record the attempts)."""
    while (sol.status == Status.NOT_CONVERGED and retries and 2 * solver.layout.N <= problem.solver["max_intervals"]
           and not mon.expired()):
        history.append(_level(solver, sol, None))
        mon.say(f"Ipopt did not converge; solving again from the guess on {2 * solver.layout.N} intervals")
        (solver, sol), retries = step(problem, halved(solver.mesh), None), retries - 1
        spent.append(sol)
    return solver, sol


def _stalled(estimate: dict, keys: tuple[str, ...], tol: float, history: list[dict]) -> str:
    """The failure message of a refinement whose worst gated estimate stopped decreasing: the discretisation
    error of an order-(d + 1) mesh falls by far more than 2 per refinement, so what is left is rounding — unless
    the estimate is so large that the tol it would need exceeds :data:`MAX_TOL` (a relative error of order 1: the
    curve is not resolved on any mesh, e.g. a stiffness close to zero somewhere), which no tol certifies."""
    field = max(gated(estimate, keys), key=lambda k: estimate[k])
    levels = ", ".join(f"{h['estimate'][field]:.1e} on {h['intervals']}" for h in history[-STALLS - 1:]
                       if field in (h.get("estimate") or {}))
    stopped = f"the error estimate of {field} stopped decreasing under refinement ({levels} intervals)"
    if 2 * estimate[field] > MAX_TOL:
        return (f"{stopped}: at that size not rounding error but a curve that no mesh resolves (a stiffness close to "
                f"zero somewhere, a kink, a solve that fails on every mesh), so no tol (at most {MAX_TOL:g}) can "
                "certify it; check the problem (its stiffness contrast, its end conditions) or start from another "
                "guess ([initial] shape, or a previous solution file)")
    return (f"{stopped}: it is at that field's rounding floor, so tol = {tol:g} cannot be certified on any mesh; "
            f"loosen tol to {2 * estimate[field]:.1g} or more")


def _near_family(solver: Solver) -> str:
    """The failure messages' note on a near-family (:func:`ocp_elastica.estimate.weak_direction`): why the
    estimate may not come down with the mesh; "" where the solve's linearised system has no such direction."""
    weak = weak_direction(solver)
    if weak is None:
        return ""
    return (f". The solutions nearly form a family here (e.g. a closed curve of nearly constant stiffness, whose "
            f"start point nearly slides along it): the linearised system's weakest direction has singular value "
            f"{weak:.1e} of the largest, so the solve fixes the member, and with it the constants, only to about "
            f"its residual over {weak:.1e}; the estimate carries that error")


def _time_limit(estimate: dict | None, mon: progress.Monitor) -> str:
    """The failure message of a refinement stopped by the time limit."""
    reached = (f"the estimate reached is position {estimate['position']:.2g}·L, energy {estimate['energy']:.2g}"
               if estimate is not None else "there is no error estimate yet")
    return (f"stopped at the time limit (solver.time_limit = {mon.time_limit:g} s) before the requested accuracy "
            f"was reached; {reached}. Raise solver.time_limit (--time-limit), loosen solver.tol, or start from "
            f"this result ([initial] shape = \"file\")")


def _finish(sol: Solution, solver: Solver, estimate: dict | None, history: list[dict], spent: list[Solution],
            t0: float, failure: str | None, check: Solver | None = None) -> Solution:
    """The returned solution: status and message with the estimate, the mesh and the summed timings, and with
    ``solver.stability`` the stability index (``check``: the solved halved mesh, for its mesh check), none for a
    result that did not converge (also when only the refinement stopped short of tol)."""
    stability, keys = None, gated_keys(in_family(sol.problem))
    scale = {"energy": sol.energy, "floor": solver.scale.stiffness / sol.length}
    verdict = conclude(sol.status, sol.message, estimate, failure, sol.solver["tol"], keys, **scale)
    if sol.problem["solver"]["stability"] and verdict.status != Status.NOT_CONVERGED:
        from .stability import report, saddle_warning

        checkpoint("stability")
        stability = report(solver, check)
        verdict = conclude(sol.status, sol.message + saddle_warning(solver.geometry.mode.minimize, stability),
                           estimate, failure, sol.solver["tol"], keys, **scale)
    mesh_info = {"intervals": int(solver.layout.N), "uniform": bool(np.allclose(np.diff(solver.mesh),
                                                                              1.0 / solver.layout.N)),
                 "edges": (solver.mesh * sol.length).tolist(), "history": history}
    timing = {**sol.solver,
              "build_seconds": math.fsum(s.solver["build_seconds"] for s in spent),
              "solve_seconds": math.fsum(s.solver["solve_seconds"] for s in spent),
              "estimate_seconds": math.fsum(level.get("estimate_seconds", 0.0) for level in history),
              "total_seconds": time.perf_counter() - t0, "solves": len(spent)}
    return dataclasses.replace(sol, status=verdict.status.value, message=verdict.message, error_estimate=estimate,
                               mesh=mesh_info, solver=timing, stability=stability)

