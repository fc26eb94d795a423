"""How a minimize solve gets into the basin of its minimiser: a descent on a coarse mesh first.

From a guess far from any minimiser (the paper's 3-D "right" curve is a saddle of the energy) Ipopt spends
most of its iterations escaping the saddle and sliding down the energy, with small steps and inertia
corrections; the landscape it crosses is the same on a coarse mesh, where an iteration costs a fraction. So a
cold minimize solve of a geometry that asks for it (``geometry.descent``) first solves the problem on
:data:`COARSE` (intervals, degree) from the guess, with :data:`OPTIONS` over the geometry's Ipopt options, and
the solve on the problem's own mesh starts from that solution (interpolated) instead of from the guess; it
only polishes. The descent is skipped where it does not pay: a mesh with fewer than :data:`MIN_RATIO` times
the coarse mesh's collocation points, and closed curves of constant stiffness (their start point slides
along the curve, the coarse NLP is degenerate and Ipopt does not converge on it). When the coarse solve does
not converge, the solve starts from the guess as without a descent. :data:`ENABLED` switches it off (for
before/after measurements).

The minimiser reached is the one the descent's basin holds, which need not be the one a direct solve on the
fine mesh reaches when several minimisers compete (:data:`COARSE` and :data:`OPTIONS` are chosen by
measurement: README, section Speed); the stability index (``solver.stability``) certifies it is a
minimum.
"""

from __future__ import annotations

import dataclasses

from . import progress
from .curves import geometry_for
from .problem import Problem
from .solution import Solution
from .solve import Solver
from .status import Status

ENABLED = True
COARSE = (16, 4)  # intervals, degree of the descent's mesh
OPTIONS = {"max_soc": 0}  # no second-order corrections: with them the landing varies more with the coarse mesh
MIN_RATIO = 2  # the problem's mesh needs this many times the coarse mesh's collocation points


def applies(problem: Problem, geometry) -> bool:
    """Whether a cold solve of ``problem`` on its own mesh descends on the coarse mesh first."""
    opts = problem.solver
    intervals, degree = COARSE
    return (ENABLED and geometry.descent and geometry.mode.minimize
            and opts["intervals"] * opts["degree"] >= MIN_RATIO * intervals * degree
            and not (problem.closed and problem.stiffness["profile"] == "constant"))


def basin(problem: Problem) -> "tuple[Solver, Solution] | None":
    """The coarse descent of ``problem`` (a solved coarse :class:`Solver` and its Solution, converged or not),
    or None where it does not apply (:func:`applies`)."""
    if not applies(problem, geometry_for(problem)):
        return None
    intervals, degree = COARSE
    mon = progress.current()
    if mon is not None:
        mon.say(f"descending on {intervals} intervals × degree {degree} first (the start of the problem's mesh)")
    coarse = Solver(problem.replace(solver__intervals=intervals, solver__degree=degree, solver__refine=False,
                                    solver__stability=False), ipopt_options=OPTIONS)
    return coarse, coarse.solve()


def start(descent: "tuple[Solver, Solution] | None") -> Solver | None:
    """The Solver the fine solve starts from: the descent's when it converged, else None (the guess)."""
    if descent is None or descent[1].status == Status.NOT_CONVERGED:
        return None
    return descent[0]


def credited(sol: Solution, descent: "tuple[Solver, Solution] | None") -> Solution:
    """``sol`` (the fine solve) with the descent's cost in its timings and a ``solver.descent`` record:
    intervals, degree, Ipopt ``iterations``, ``ipopt_status``, ``converged`` (whether the fine solve started from
    it), ``energy`` and ``seconds`` (build + solve). Without a descent, ``sol`` unchanged."""
    if descent is None:
        return sol
    csol = descent[1]
    s = csol.solver
    record = {"intervals": s["intervals"], "degree": s["degree"], "iterations": s["iterations"],
              "ipopt_status": s["ipopt_status"], "converged": start(descent) is not None, "energy": csol.energy,
              "seconds": s["build_seconds"] + s["solve_seconds"]}
    timing = {**sol.solver, "build_seconds": sol.solver["build_seconds"] + s["build_seconds"],
              "solve_seconds": sol.solver["solve_seconds"] + s["solve_seconds"], "descent": record}
    return dataclasses.replace(sol, solver=timing)

