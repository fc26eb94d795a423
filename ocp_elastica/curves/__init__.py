"""One geometry per dimension behind the small :class:`Geometry` protocol, with the solve mode
(:mod:`~ocp_elastica.curves.modes`) it is used in; :func:`geometry_for` is the only place that looks at the
problem's dimension and mode.

A geometry knows everything that differs between plane and space curves: the initial guess and how to place
it, the optimal-control model, the initial point of the NLP, the Euler–Lagrange right-hand side with its
constants packed in one vector, the fields of a solved trajectory (curve samples, constants from the
multipliers, residuals, certificate) and the single-shooting set-up of the baseline.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

if TYPE_CHECKING:
    from .shooting import ShootingSetup
    from ..models import Model
    from ..scaling import Scaling
    from ..problem import Problem
    from ..stiffness import Profile
    from ..trajectory import Trajectory
    from .modes import Mode


class Geometry(Protocol):
    """What differs between planar (R²) and spatial (R³) elastic curves. ``solver`` arguments are a
    :class:`~ocp_elastica.solve.Solver` being built or solved; the geometry reads its ``problem``, ``profile``,
    ``scale``, ``model``, ``guess``, ``grid``, ``layout`` and ``rho_points``."""

    dimension: int
    mode: "Mode"  # the solve mode (curves/modes.py): what the NLP's unknowns are
    el_states: int  # states of the Euler–Lagrange ODE el_rhs: (θ, x, y) or (γ, T, U)
    position: slice  # where the position sits in those states
    ipopt_options: dict  # the Ipopt options this geometry's NLPs converge with
    descent: bool  # a cold minimize solve descends on a coarse mesh first (ocp_elastica/descent.py)
    conventions: str  # the sign conventions, as written to the solution's ``conventions``

    def el_rhs(self, x, rho, k):
        """The Euler–Lagrange right-hand side with the constants packed as k = (a, c) or (a, b)."""

    def curve(self, values: np.ndarray, slopes: np.ndarray, length: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position, tangent, curvature: signed κ in 2-D, the vector T' in 3-D), physical units, from the model's
        scaled states and their σ-derivatives (nx × n)."""

    def arc_multiplier(self, rho: np.ndarray, curvature: np.ndarray, a: np.ndarray, tangent: np.ndarray) -> np.ndarray:
        """The arc-length multiplier Λ (n) from ϱ (n), the curvature as :meth:`curve` gives it, the constant a and
        the tangent (n × dimension), physical units."""

    def el_starts(self, trajectory: "Trajectory") -> np.ndarray:
        """The states of :meth:`el_rhs` at the intervals' left edges (el_states × N), scaled: the starts of the
        superconvergent reconstruction."""

    def guess(self, problem: "Problem", profile: "Profile") -> Any:
        """The initial guess of ``[initial]`` (raises RuntimeError when a shooting guess cannot be integrated)."""

    def orient(self, solver) -> tuple[Any, str | None]:
        """The guess placed in the model's gauge (a new object) and the rotation gauge of the model's globals."""

    def model(self, problem: "Problem", scale: "Scaling", guess: Any, ends: tuple | None,
              rotation: str | None) -> "Model":
        """The optimal-control model; ``ends`` = (x(0), x(1)) of a previous solution, else the guess, picks the
        branch of the end conditions."""

    def initial_point(self, solver) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(states at the nodes and the end (nx × (N(d+1) + 1)), controls (nu × Nd), globals) from the guess."""

    def fields(self, solver, trajectory: "Trajectory") -> dict:
        """Samples, constants, residuals, certificate and connections of a solved trajectory (physical units),
        with ``scaled_constants`` (the packed k of :meth:`el_rhs`, scaled) for the error indicators."""

    def constants(self, solver, trajectory: "Trajectory") -> tuple:
        """The scaled Euler–Lagrange constants of a solved trajectory, (â, ĉ) or (â, b̂): the mode's choice of
        the two below."""

    def constants_from_globals(self, solver, trajectory: "Trajectory") -> tuple:
        """The constants as the stationary model's decision variables (its globals)."""

    def constants_from_multipliers(self, solver, trajectory: "Trajectory") -> tuple:
        """The constants from the multipliers of the minimize model's continuity constraints (the costates)."""

    def control_moment(self, solver, trajectory: "Trajectory") -> np.ndarray:
        """ϱ̂ times the minimize model's curvature controls at the collocation points (the Euler–Lagrange
        residual compares it with the moment the constants predict)."""

    def el_controls(self, solver, trajectory: "Trajectory") -> np.ndarray:
        """The minimize model's controls from the Euler–Lagrange equation with the trajectory's constants."""

    closed_shapes: tuple[str, ...]  # the shipped initial shapes of a closed curve of this dimension
    perturbation_columns: int  # the low-mode sums that perturb a guess's tangent (θ; or T towards U, T × U)

    def perturbed(self, guess: Any, coefficients: np.ndarray, closed: bool) -> Any:
        """``guess`` with its tangent turned by low modes (``coefficients`` (m, perturbation_columns), radians)."""

    tangent_states: tuple[int, ...]  # the model states whose variation is the tangent's: θ, or T

    def energy_controls(self, solver, trajectory: "Trajectory", model: "Model") -> np.ndarray:
        """The controls of the energy (minimize) ``model`` at the collocation points of a solved trajectory
        (a stationary solve's from its Euler–Lagrange equation): the point of the stability analysis."""

    def rigid_motions(self, problem: "Problem", states: np.ndarray, controls: np.ndarray) -> list[tuple]:
        """The infinitesimal rigid motions as (name, δstates, δcontrols) at the given node states and controls:
        the symmetries the stability analysis reports as zero modes."""

    def start(self, sol) -> tuple[np.ndarray, np.ndarray]:
        """(packed constants, start state) of a solution for :meth:`el_rhs`: the bench's reference curves."""

    def known_solution(self, problem: "Problem") -> str | None:
        """The name of the closed form ``problem`` has ("constant_moment", "figure_eight"), else None."""

    def shooting_setup(self, problem: "Problem", profile: "Profile", scale: "Scaling") -> "ShootingSetup":
        """The scaled single-shooting problem of the baselines."""

    def bvp_setup(self, setup: "ShootingSetup", scale: "Scaling", mu: float | None) -> tuple:
        """(states, boundary rows (y(0), y(1), p) ↦ g, branch y(1) ↦ (> 0)) of the solve_bvp baseline on the
        shooting ``setup``; ``mu``: the conserved μ that replaces the holonomy in 3-D (physical units)."""


def geometry_for(problem: "Problem | int") -> Geometry:
    """The geometry of ``problem``'s dimension, in its ``solver.mode`` (or of the dimension 2 or 3 given, in
    minimize mode: enough for :meth:`Geometry.curve`): the one dimension and mode dispatch of the package."""
    from .modes import MINIMIZE
    if isinstance(problem, int):
        dimension, mode = problem, MINIMIZE
    else:
        dimension, mode = problem.dimension, mode_for(problem)
    if dimension == 2:
        from .planar import Planar
        return Planar(mode)
    from .spatial import Spatial
    return Spatial(mode)


def mode_for(problem: "Problem") -> "Mode":
    """The solve mode of ``problem`` (:data:`~ocp_elastica.curves.modes.MINIMIZE` or ``STATIONARY``), from its
    ``solver.mode``: the one place that reads it (:func:`geometry_for` uses it)."""
    from .modes import MODES
    return MODES[problem.solver["mode"]]
