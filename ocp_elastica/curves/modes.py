"""The two solve modes behind one small strategy: :data:`MINIMIZE` (the bending energy is the NLP's objective,
the curvature its control) and :data:`STATIONARY` (the Euler–Lagrange constants are the NLP's unknowns, the
curvature follows from them, no objective). :func:`~ocp_elastica.curves.geometry_for` picks one with the
geometry; nothing else reads ``solver.mode``.

A mode says what the NLP's unknowns are, where the constants of a solved trajectory come from (decision
variables or the multipliers), which controls the energy model has at a solved curve, the Ipopt iteration
limit by default and the advice after a failure. The per-dimension formulas it chooses between are the
geometry's (``constants_from_globals``, ``constants_from_multipliers``, ``control_moment``, ``el_controls``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

STATIONARY_MAX_ITER = 100  # stationary mode converges in a few iterations from a good guess, or not at all


class Minimize:
    """The energy-minimisation mode: controls (the curvature) are unknowns, the constants come from the
    multipliers of the continuity constraints, the free ends' natural conditions are the optimality's own."""

    name = "minimize"
    minimize = True  # the NLP's objective is the bending energy
    carries_constants = False  # the Euler–Lagrange constants are not NLP unknowns
    advice = ""

    @staticmethod
    def unknowns(controls: int, constants: int) -> tuple[int, int]:
        """(nu, ng) of a model with that many curvature controls and Euler–Lagrange constants: the controls."""
        return controls, 0

    @staticmethod
    def default_max_iter(preset: int) -> int:
        """Ipopt's iteration limit when the file sets none: the accuracy preset's."""
        return preset

    @staticmethod
    def constants(geometry: Any, solver: Any, raw: Any) -> tuple:
        """The scaled Euler–Lagrange constants of a solved trajectory: from its multipliers."""
        return geometry.constants_from_multipliers(solver, raw)

    @staticmethod
    def moment(geometry: Any, solver: Any, raw: Any, predicted: np.ndarray) -> np.ndarray:
        """The moment the NLP solved for at the collocation points (compared with the Euler–Lagrange
        ``predicted`` one by the residual): the controls'."""
        return geometry.control_moment(solver, raw)

    @staticmethod
    def energy_controls(geometry: Any, solver: Any, raw: Any) -> np.ndarray:
        """The controls of the energy model at a solved trajectory: the trajectory's own."""
        return raw.U


class Stationary:
    """The stationary mode: the Euler–Lagrange constants are unknowns (globals), the curvature follows from
    them, the free ends' natural conditions are rows of the model, the NLP has no objective."""

    name = "stationary"
    minimize = False
    carries_constants = True
    advice = ", or solver.mode = \"minimize\" to get a starting curve (then shape = \"file\")"

    @staticmethod
    def unknowns(controls: int, constants: int) -> tuple[int, int]:
        """(nu, ng): the constants."""
        return 0, constants

    @staticmethod
    def default_max_iter(preset: int) -> int:
        return STATIONARY_MAX_ITER

    @staticmethod
    def constants(geometry: Any, solver: Any, raw: Any) -> tuple:
        """The scaled constants: the NLP's globals."""
        return geometry.constants_from_globals(solver, raw)

    @staticmethod
    def moment(geometry: Any, solver: Any, raw: Any, predicted: np.ndarray) -> np.ndarray:
        """The curvature is the Euler–Lagrange one by construction: ``predicted`` itself."""
        return predicted

    @staticmethod
    def energy_controls(geometry: Any, solver: Any, raw: Any) -> np.ndarray:
        """The energy model's controls from the Euler–Lagrange equation with the solved constants."""
        return geometry.el_controls(solver, raw)


MINIMIZE, STATIONARY = Minimize(), Stationary()
MODES = {m.name: m for m in (MINIMIZE, STATIONARY)}  # by the problem file's solver.mode
Mode = Minimize | Stationary  # the type of a mode
