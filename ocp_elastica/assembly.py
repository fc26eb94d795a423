"""The :class:`~ocp_elastica.solution.Solution` of one solve, assembled from a solver's fields: its status
(:func:`~ocp_elastica.status.decide`), every non-finite number written as JSON null (never a plausible
number), the solver and collocation records."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from . import newton
from .reactions import end_reactions
from .solution import Samples, Solution
from .status import IpoptOutcome, certificate_passed, decide
from .trajectory import Trajectory

if TYPE_CHECKING:
    from .solve import Solver


def assemble(solver: "Solver", f: dict, raw: Trajectory, ipopt: IpoptOutcome, seconds: dict[str, float],
             reused: bool) -> Solution:
    """The Solution of one solve of ``solver``: its status from :func:`~ocp_elastica.status.decide`, the fields
    ``f`` of :meth:`Geometry.fields` (physical units, with the energy) with every non-finite number written as
    null (JSON), the collocation record of :meth:`Solution.evaluate` from ``raw``; ``seconds`` = {build, solve,
    certify} (wall-clock s), ``reused``: the build was a previous solve's."""
    pr = solver.problem
    tol = pr.solver["tol"]
    cert = f["certificate"]
    numbers = ([f[k] for k in ("position", "tangent", "curvature", "stiffness", "energy")]
               + [np.ravel(v) for v in f["multipliers"].values()])
    finite = all(np.all(np.isfinite(np.asarray(v, dtype=float))) for v in numbers)
    verdict = decide(ipopt, cert, finite, pr)
    cert_ok = certificate_passed(cert, finite, tol)
    turning = None
    if f["turning_number"] is not None and math.isfinite(f["turning_number"]):
        turning = int(round(f["turning_number"]))
    multipliers = {k: (_clean(v) if np.ndim(v) else _num(v)) for k, v in f["multipliers"].items()}
    residuals = {**{k: None if v is None else _num(v) for k, v in f["residuals"].items()},
                 "reintegration": _num(cert.deviation), "closure": _num(cert.closure)}
    cert_out = _finite({**cert.to_json(), "tolerance": tol, "passed": bool(cert_ok), "certify_seconds": seconds["certify"]})
    position = _clean(f["position"])
    return Solution(
        status=verdict.status.value, message=verdict.message, name=pr.name, dimension=pr.dimension, closed=pr.closed,
        length=pr.length, s=_clean(f["s"]), position=position, tangent=_clean(f["tangent"]),
        curvature=_clean(f["curvature"]), stiffness=_clean(f["stiffness"]), energy=_num(f["energy"]),
        turning_number=turning, holonomy=None if f["holonomy"] is None else _num(f["holonomy"]),
        ends_turning=solver.model.ends_turning,
        multipliers=multipliers, residuals=residuals, certificate=cert_out,
        reactions=end_reactions(pr.dimension, pr.closed, multipliers, position[0], position[-1]),
        connections=_finite(f["connections"]), conventions=solver.geometry.conventions,
        collocation={"scheme": pr.solver["scheme"], "degree": pr.solver["degree"], "edges": solver.mesh.tolist(),
                     "nodes": _clean(raw.X), "end": _clean(raw.xe),
                     "constants": _clean(solver.scaled_constants), "stiffness_scale": solver.scale.stiffness},
        solver={"mode": solver.geometry.mode.name, "scheme": pr.solver["scheme"], "intervals": solver.layout.N,
                "degree": pr.solver["degree"], "tol": tol, "iterations": ipopt.iterations,
                "ipopt_status": ipopt.return_status, "build_seconds": seconds["build"],
                "solve_seconds": seconds["solve"], "reused_build": reused,
                "solver_cache": solver.cache_info["source"], **newton.report(solver.polish)},
        problem=pr.to_dict())


def _clean(values) -> list:
    """The array as nested lists, a non-finite number as None (JSON null: never a plausible number). A finite
    vector or matrix comes as the read-only :class:`~ocp_elastica.solution.Samples` (rows too) that the Solution
    keeps: its freeze takes them as they are instead of checking every number's type again (0.2 ms of a
    planar re-solve's assembly, 0.5 ms of a 3-D one)."""
    values = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(values)):
        return _finite(values.tolist())
    if values.ndim == 1:
        return Samples(values.tolist())
    if values.ndim == 2:
        return Samples(map(Samples, values.tolist()))
    return values.tolist()


def _num(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _finite(obj):
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite(v) for v in obj]
    if isinstance(obj, float):
        return _num(obj)
    return obj
