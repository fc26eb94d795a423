"""The two solve modes behind one small strategy record: :data:`MINIMIZE` (the bending energy is the NLP's
objective, the curvature its control) and :data:`STATIONARY` (the Euler–Lagrange constants are the NLP's
unknowns, the curvature follows from them, no objective). :func:`~ocp_elastica.curves.geometry_for` picks one
with the geometry; nothing else reads ``solver.mode``.

A mode says what the NLP's unknowns are, where the constants of a solved trajectory come from (decision
variables or the multipliers), which controls the energy model has at a solved curve, the Ipopt iteration
limit by default and the advice after a failure. The per-dimension formulas it chooses between are the
geometry's (``constants_from_globals``, ``constants_from_multipliers``, ``control_moment``, ``el_controls``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

STATIONARY_MAX_ITER = 100  # stationary mode converges in a few iterations from a good guess, or not at all


@dataclass(frozen=True)
class Mode:
    """A solve mode. ``minimize``: the NLP's objective is the bending energy (else none: a feasibility
    problem); ``carries_constants``: the Euler–Lagrange constants are NLP unknowns (the model's globals) and the
    curvature follows from them, so the free ends' natural conditions are rows of the model (else they are
    the optimality's own); ``max_iter``: Ipopt's iteration limit when the file sets none (None: the package
    default); ``advice``: appended to the advice after a failure.

    The strategy functions take the geometry ``g``, the :class:`~ocp_elastica.solve.Solver` and a solved
    :class:`~ocp_elastica.trajectory.Trajectory`: ``constants`` gives the scaled Euler–Lagrange constants,
    ``moment(g, solver, raw, predicted)`` the moment the NLP solved for at the collocation points (compared
    with the Euler–Lagrange ``predicted`` one by the residual), ``energy_controls`` the controls of the energy
    (minimize) model at the solved curve (the point of the stability analysis)."""

    name: str
    minimize: bool
    carries_constants: bool
    max_iter: int | None
    advice: str
    constants: Callable
    moment: Callable
    energy_controls: Callable

    def unknowns(self, controls: int, constants: int) -> tuple[int, int]:
        """(nu, ng) of a model with that many curvature controls and Euler–Lagrange constants."""
        return (0, constants) if self.carries_constants else (controls, 0)

    def default_max_iter(self, default: int) -> int:
        """Ipopt's iteration limit when the file sets none, given the package default."""
        return default if self.max_iter is None else self.max_iter


MINIMIZE = Mode("minimize", minimize=True, carries_constants=False, max_iter=None, advice="",
                constants=lambda g, solver, raw: g.constants_from_multipliers(solver, raw),
                moment=lambda g, solver, raw, predicted: g.control_moment(solver, raw),
                energy_controls=lambda g, solver, raw: raw.U)
STATIONARY = Mode("stationary", minimize=False, carries_constants=True, max_iter=STATIONARY_MAX_ITER,
                  advice=", or solver.mode = \"minimize\" to get a starting curve (then shape = \"file\")",
                  constants=lambda g, solver, raw: g.constants_from_globals(solver, raw),
                  moment=lambda g, solver, raw, predicted: predicted,
                  energy_controls=lambda g, solver, raw: g.el_controls(solver, raw))
MODES = {m.name: m for m in (MINIMIZE, STATIONARY)}  # by the problem file's solver.mode
