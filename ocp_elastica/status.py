"""The status of a result: what it is, why, and the one message that says so.

A :class:`Status` is one of the JSON strings "solved", "not_certified", "not_converged" (the output contract);
a :class:`Reason` names why, with its message template. :func:`decide` is the single place where a solve's
status is decided from the Ipopt outcome and the certificate; :func:`conclude` is where a refinement's
result is decided from that and the error estimate.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .certificate import Certificate
    from .problem import Problem

# the error estimates that tol bounds (status "solved" needs each ≤ tol); FIXED ones are gated too wherever the
# problem fixes them: not where its solutions form a family (refinement.in_family), along which the constants
# (and Λ, which holds a) change while every field of the curve stays
GATED = ("position", "tangent", "curvature", "energy")
FIXED = ("Lambda", "a", "b", "c")
CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")  # Ipopt return statuses that are a solution
TIME_LIMIT = "Stopped_At_Time_Limit"  # our status for an Ipopt run stopped by solver.time_limit (not Ipopt's)


class Status(str, enum.Enum):
    """The status of a result, its value the string written to the JSON ``status`` field."""

    SOLVED = "solved"
    NOT_CERTIFIED = "not_certified"
    NOT_CONVERGED = "not_converged"

    def __str__(self) -> str:
        return self.value


class Reason(enum.Enum):
    """Why a result has its status: (status, message template). The templates' fields are those of
    :func:`decide` and :func:`conclude`."""

    CERTIFIED = (Status.SOLVED, "converged ({ipopt}) and certified: re-integration deviation {deviation:.2e}·L, "
                                "end-condition gap {closure:.2e} (tolerance {tol:g})")
    CERTIFICATE_FAILED = (Status.NOT_CERTIFIED,
                          "Ipopt converged but the certificate failed: re-integration deviation {deviation:.3g}·L, "
                          "end-condition gap {closure:.3g} ({worst}){drift}{fields} (tolerance {tol:g}). {advice}.")
    IPOPT_FAILED = (Status.NOT_CONVERGED, "Ipopt stopped with {ipopt} after {iterations} iterations: the result is "
                                          "not a solution. {advice}")
    TIME_LIMIT = (Status.NOT_CONVERGED,
                  "stopped at the time limit (solver.time_limit = {time_limit:g} s) after {iterations} Ipopt "
                  "iterations on {intervals} intervals: the result is not a solution. Raise solver.time_limit "
                  "(--time-limit), or ask for less: a coarser first mesh (solver.accuracy = \"draft\"), a looser "
                  "solver.tol, a closer initial guess.")
    REFINEMENT_FAILED = (Status.NOT_CONVERGED, "{failure}. The last solve: {message}")

    @property
    def status(self) -> Status:
        return self.value[0]

    def message(self, **fields) -> str:
        """The message of this reason with ``fields`` filled in."""
        return self.value[1].format(**fields)


@dataclass(frozen=True)
class Verdict:
    """A decided status with its reason and message."""

    status: Status
    reason: Reason | None
    message: str


@dataclass(frozen=True)
class IpoptOutcome:
    """What one Ipopt run returned: its ``return_status`` (or :data:`TIME_LIMIT`), whether casadi reported
    success, the iteration count, the mesh's number of intervals and the time limit (s) when it struck."""

    return_status: str
    success: bool
    iterations: int | None
    intervals: int
    time_limit: float | None = None

    @property
    def converged(self) -> bool:
        return self.success or self.return_status in CONVERGED


def ipopt_converged(stats: dict) -> bool:
    """Whether an Ipopt ``stats()`` dictionary reports a solution (success or an acceptable level)."""
    return bool(stats.get("success")) or stats.get("return_status", "unknown") in CONVERGED


def ipopt_tolerance(tol: float) -> float:
    """Ipopt's tolerance for a requested accuracy ``solver.tol``: three orders tighter, within [1e-14, 1e-12]."""
    return max(1e-14, min(1e-12, 1e-3 * tol))


def nlp_tolerance(tol: float, slope_norm: float, magnitude: float) -> float:
    """The tolerance Newton and Ipopt solve the NLP to: :func:`ipopt_tolerance` of ``tol``, or, where that lies
    below what the collocation defects can reach in double precision, their rounding floor. A variable of size
    |x̂| (``magnitude``: the largest scaled state of the start point, e.g. θ̂ = 2πk of a k-turn circle, or γ̂ of
    a curve far from the origin) is held to within ½ulp ≤ ε|x̂|/2, which moves a collocation slope Σ_r C_rj x̂_r
    by about ‖C_j‖₂·ε|x̂|/2 (the roundings independent); ``slope_norm`` = max_j ‖C_j‖₂. The floor is twice that,
    ‖C‖·ε·|x̂|, rounded up to a power of 2 (nearby magnitudes share one Ipopt solver): the defects of a
    300-turn circle on degree 5 stop at 5.7e-12 (‖C‖ε|x̂| = 1.7e-11), above Ipopt's 1e-12. It lies below
    1e-12 up to |x̂| ≈ 110 on degree 5 (17 turns) and 60 on degree 8, where the tolerance is
    :func:`ipopt_tolerance`'s. The answer's accuracy is judged by the certificate and the error estimate either
    way."""
    floor = slope_norm * 2.0 ** -52 * magnitude
    base = ipopt_tolerance(tol)
    return base if floor <= base else 2.0 ** math.ceil(math.log2(floor))


def certificate_passed(certificate: Certificate, finite: bool, tol: float) -> bool:
    """The certificate's verdict: finite numbers, and every field's re-integration deviation (position, tangent,
    curvature, Λ), the end-condition gap and (3-D) the μ drift ≤ ``tol``."""
    return finite and certificate.worst() <= tol


def decide(ipopt: IpoptOutcome, certificate: Certificate, finite: bool, problem: Problem) -> Verdict:
    """The status of one solve: not converged when Ipopt stopped (time limit, failure) or returned non-finite
    numbers, not certified when a figure of the :class:`~ocp_elastica.certificate.Certificate` (the fields'
    deviations, the closure, the μ drift; dimensionless) exceeds ``solver.tol``, else solved."""
    from .problem import CERTIFIABLE_TOL  # problem.py imports solution.py, which imports this module

    tol = problem.solver["tol"]
    if ipopt.return_status == TIME_LIMIT:
        reason = Reason.TIME_LIMIT
        return Verdict(reason.status, reason, reason.message(time_limit=ipopt.time_limit, iterations=ipopt.iterations,
                                                             intervals=ipopt.intervals))
    if not ipopt.converged or not finite:
        reason = Reason.IPOPT_FAILED
        return Verdict(reason.status, reason, reason.message(ipopt=ipopt.return_status, iterations=ipopt.iterations,
                                                             advice=failure_advice(problem, ipopt)))
    if not certificate_passed(certificate, finite, tol):
        reason = Reason.CERTIFICATE_FAILED
        gaps = certificate.gaps
        advice = []
        if certificate.worst() > 10 * CERTIFIABLE_TOL:
            advice.append("Increase solver.intervals or solver.degree, or loosen solver.tol")
        if tol < CERTIFIABLE_TOL:
            advice.append(f"solver.tol = {tol:g} is below the ≈{CERTIFIABLE_TOL:g} that double precision and "
                          f"the certificate can verify: use tol ≥ {CERTIFIABLE_TOL:g}")
        drift = "" if certificate.mu_drift is None else f", μ drift {certificate.mu_drift:.3g}"
        above = {k: v for k, v in certificate.fields().items() if k != "position" and not v <= tol}
        fields = "".join(f", {k} deviation {v:.3g}" for k, v in above.items())
        return Verdict(reason.status, reason, reason.message(
            deviation=certificate.deviation, closure=certificate.closure, worst=max(gaps, key=gaps.get) if gaps else "-",
            drift=drift, fields=fields, tol=tol, advice=". ".join(advice)))
    reason = Reason.CERTIFIED
    return Verdict(reason.status, reason, reason.message(ipopt=ipopt.return_status, deviation=certificate.deviation,
                                                         closure=certificate.closure, tol=tol))


def energy_estimate_text(relative: float, energy: float | None, floor: float | None) -> str:
    """The energy estimate as the message and the summary print it. ``relative`` is |δB| / max(|B|, floor), the
    floor ϱ_ref/L (README, Accuracy): "(relative)" when |B| ≥ floor; below it (a nearly straight rod, B ≪ ϱ_ref/L)
    it is not relative to B, so the error relative to B itself is given beside it."""
    if energy is None or floor is None or not abs(energy) < floor:
        return f"energy {relative:.2e} (relative)"
    of_energy = f"{relative * floor / abs(energy):.1e} of B" if energy else "B = 0"
    return f"energy {relative:.2e} of ϱ_ref/L ({of_energy})"


def conclude(status: str, message: str, estimate: dict | None, failure: str | None, tol: float,
             keys: tuple[str, ...] = GATED, energy: float | None = None, floor: float | None = None) -> Verdict:
    """The status of a refined result from its last solve's ``status`` and ``message``: not converged when the
    refinement stopped short (``failure`` says why) or a gated estimate (``keys``: by default :data:`GATED`,
    position, tangent, curvature, energy; see :func:`gated_keys`) is above ``tol``, else the solve's, with the
    error estimate added to the message (``energy`` B and ``floor`` ϱ_ref/L: :func:`energy_estimate_text`)."""
    if failure is not None and status != Status.NOT_CONVERGED:
        reason = Reason.REFINEMENT_FAILED
        return Verdict(reason.status, reason, reason.message(failure=failure, message=message))
    if failure is None and estimate is not None and status == Status.SOLVED and not worst_estimate(estimate, keys) <= tol:
        worst = max(gated(estimate, keys), key=estimate.get)
        reason = Reason.REFINEMENT_FAILED
        return Verdict(reason.status, reason, reason.message(
            failure=f"the error estimate of the {worst} ({estimate[worst]:.2g}) is above tol = {tol:g}",
            message=message))
    if estimate is not None and worst_estimate(estimate, keys) <= tol:
        message += (f"; estimated error: position {estimate['position']:.2e}·L, "
                    f"{energy_estimate_text(estimate['energy'], energy, floor)}, "
                    f"worst gated field {worst_estimate(estimate, keys):.2e}, ≤ tol")
    return Verdict(Status(status), None, message)


def gated_keys(family: bool) -> tuple[str, ...]:
    """The estimates that tol bounds: :data:`GATED`, and :data:`FIXED` (Λ, the constants) unless the problem's
    solutions form a ``family``."""
    return GATED if family else GATED + FIXED


def gated(estimate: dict, keys: tuple[str, ...] = GATED) -> dict:
    """The entries of an error estimate that tol bounds (``keys``)."""
    return {k: v for k, v in estimate.items() if k in keys}


def worst_estimate(estimate: dict, keys: tuple[str, ...] = GATED) -> float:
    """The largest of the gated error estimates (what must be ≤ tol)."""
    return max(gated(estimate, keys).values())


MAX_ITERATIONS = "Maximum_Iterations_Exceeded"  # Ipopt's status when it used up solver.max_iter


def failure_advice(problem: Problem, ipopt: IpoptOutcome | None = None) -> str:
    """What to try after Ipopt did not converge, fitted to the run: a higher ``solver.max_iter`` first when
    Ipopt used it up (``ipopt``, the outcome, says so); another guess, more intervals; a ``minimize`` run to get
    a starting curve only for a stationary run; the trefoil guess for a closed space curve with a holonomy near
    π started from another shape."""
    advice = "Try another initial guess ([initial] shape, or a previous solution file)"
    if ipopt is not None and ipopt.return_status == MAX_ITERATIONS:
        advice = (f"Raise solver.max_iter (it is {problem.solver['max_iter']}, all used), or try another initial "
                  "guess ([initial] shape, or a previous solution file)")
    h = problem.curve["holonomy"]
    if problem.closed and h is not None and abs(h - math.pi) < 0.5 and problem.initial["shape"] != "torus_knot":
        advice += ("; for a holonomy near π, [initial] shape = \"torus_knot\" (a trefoil) reaches it where a tilted "
                   "circle does not")
    advice += ", or more intervals"
    from .curves import geometry_for
    return advice + geometry_for(problem).mode.advice + "."
