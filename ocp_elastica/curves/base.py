"""What the planar and spatial geometries share: the solve mode they are used in, and the mode's choice of the
constants and of the energy model's controls of a solved trajectory."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ..trajectory import Trajectory
    from .modes import Mode


class GeometryBase:
    """The part of :class:`~ocp_elastica.curves.Geometry` that only depends on the mode."""

    def __init__(self, mode: "Mode") -> None:
        self.mode = mode

    def constants(self, solver: Any, raw: "Trajectory") -> tuple:
        """The scaled Euler–Lagrange constants of a solved trajectory, packed as the geometry's (â, ĉ) or
        (â, b̂): the mode's (the NLP's globals, or from the multipliers)."""
        return self.mode.constants(self, solver, raw)

    def energy_controls(self, solver: Any, raw: "Trajectory", model: Any) -> np.ndarray:
        """The energy (minimize) ``model``'s controls at the collocation points of a solved trajectory: the
        mode's (the trajectory's own, or the geometry's ``el_controls`` from its Euler–Lagrange equation)."""
        return self.mode.energy_controls(self, solver, raw)
