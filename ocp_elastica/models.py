"""Optimal-control models of elastic curves, in scaled variables (σ = s/L ∈ [0, 1], γ̂ = γ/L, ϱ̂ = ϱ/ϱ_ref).

A model holds only what its problem needs: a planar problem uses the tangent angle and the position;
an open curve has no periodicity; a stationary model carries the constants of the Euler–Lagrange
equations as decision variables. The equations themselves come from :mod:`ocp_elastica.equations`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

import casadi as ca
import numpy as np

from . import equations as eq
from .curves.frames import perpendicular_pair
from .problem import Problem
from .scaling import Scaling  # noqa: F401  (re-exported)

if TYPE_CHECKING:
    from .curves.modes import Mode


@dataclass(kw_only=True)
class Model:
    """A collocation model: ``dynamics(x, u, ϱ̂, G)`` and ``cost(x, u, ϱ̂, G)`` on one point,
    ``boundary(x(0), x(1), G, pb)`` (= 0) and the values ``boundary_params`` of ``pb``.

    ``nx`` states, ``nu`` controls (one per collocation point), ``ng`` global constants.
    ``boundary_names`` label the boundary rows (for messages and multiplier recovery); ``path(x, u, ϱ̂, G)``
    gives ``n_path`` equality constraints at every collocation point; ``branch(x(0), x(1), G, pb)`` gives
    ``n_branch`` inequalities (≥ 0) that pick the branch of end conditions imposed through fewer equations
    than components (T(1) = +t rather than −t, the holonomy h rather than h + π); they are inactive at the
    solution. ``symmetry_integral(x)``, when given, is integrated over [0, 1] and constrained to zero (a
    condition fixing a continuous symmetry that the boundary conditions leave free). ``rotation_gauge``
    ("a2", "b2" or None) says which component of the stationary globals is fixed to zero instead (see
    :func:`spatial_constants`); "axis": an open space curve with aligned clamped ends whose rotation about their
    axis a boundary row fixes (see :func:`_open_spatial_rows`).
    """

    nx: int
    nu: int
    ng: int
    dynamics: Callable
    cost: Callable
    boundary: Callable
    boundary_params: np.ndarray
    boundary_names: list[str] = field(default_factory=list)
    path: Callable | None = None
    n_path: int = 0
    branch: Callable | None = None
    n_branch: int = 0
    symmetry_integral: Callable | None = None
    rotation_gauge: str | None = None
    fingerprint: tuple | None = None
    """What determines the model's CasADi graphs (point equations, end and branch rows) completely, where its
    builder can say so cheaply (the planar models: the mode and the names of the end rows, each name one fixed
    row); the transcription shares the built Functions of models with equal fingerprints. None: it compares the
    serialised graphs instead."""

    @property
    def n_boundary_params(self) -> int:
        return len(self.boundary_params)

    @property
    def ends_turning(self) -> float | None:
        """The turning (θ(L) − θ(0))/2π, in turns, that the end conditions of an open planar curve impose (both
        tangents prescribed), else None."""
        names = self.boundary_names
        if "start.theta" not in names or "end.theta" not in names:
            return None
        values = self.boundary_params
        return float(values[names.index("end.theta")] - values[names.index("start.theta")]) / (2 * math.pi)


class _Rows:
    """Boundary conditions row(x(0), x(1), G) = value, collected with their names."""

    def __init__(self) -> None:
        self.names: list[str] = []
        self._values: list[float] = []
        self._rows: list[Callable] = []
        self._parametric: list[bool] = []

    def add(self, name: str, value: float, row: Callable, parametric: bool = False) -> int:
        """Add the row ``row(x0, xe, G) = value`` or, ``parametric``, ``row(x0, xe, G, value) = 0`` (a value that
        enters the row nonlinearly); returns its index in the boundary values."""
        self.names.append(name); self._values.append(value); self._rows.append(row)
        self._parametric.append(parametric)
        return len(self.names) - 1

    def add_vector(self, name: str, vec, row: Callable) -> None:
        for i in range(len(vec)):
            self.add(f"{name}[{i}]", float(vec[i]), lambda x0, xe, G, i=i: row(x0, xe, G)[i])

    @property
    def values(self) -> np.ndarray:
        return np.array(self._values, dtype=float)

    def boundary(self, x0, xe, G, pb):
        """The residuals row(x(0), x(1), G) − pb (parametric rows: row(x(0), x(1), G, pb)), pb the NLP parameters
        holding the values."""
        return ca.vertcat(*[row(x0, xe, G, pb[i]) if parametric else row(x0, xe, G) - pb[i]
                            for i, (row, parametric) in enumerate(zip(self._rows, self._parametric))])


def _angle(v) -> float:
    return math.atan2(v[1], v[0])


def _mode(problem: Problem, mode: "Mode | None") -> "Mode":
    """The given solve mode, else the problem's (as its geometry has it)."""
    if mode is not None:
        return mode
    from .curves import geometry_for
    return geometry_for(problem).mode


def planar_model(problem: Problem, scale: Scaling, end_angle_guess: float | None = None,
                 mode: "Mode | None" = None) -> Model:
    """Planar model: states (θ, x̂, ŷ). ``minimize``: control κ̂, cost ½ϱ̂κ̂². ``stationary``: no control,
    κ̂ from the Euler–Lagrange equation with globals (â₁, â₂, ĉ).

    Closed curves: gauge γ(0) = 0, θ(0) = 0, closure γ(1) = 0, θ(1) = 2π·turning number.
    Open curves: prescribed positions/tangents as given; the end tangent's angle is taken on the branch that
    ``ends.end.turning`` sets, else on the one nearest ``end_angle_guess`` (the initial guess's end angle).
    Stationary mode adds the natural conditions of the free ends (ϱκ = 0 at a free tangent, a = 0 where a
    position is free). ``mode``: a :mod:`~ocp_elastica.curves.modes` strategy (default: the problem's)."""
    mode = _mode(problem, mode)
    stationary = mode.carries_constants
    L = scale.length

    def dynamics(x, u, rho, G):
        if stationary:
            return eq.planar_el_rhs(x, rho, G[0:2], G[2])
        return eq.planar_kinematics(x[0], u[0])

    def cost(x, u, rho, G):
        kappa = eq.planar_moment(x[1:3], G[0:2], G[2]) / rho if stationary else u[0]
        return eq.energy_density(rho, kappa ** 2)

    rows = _Rows()
    add = rows.add

    if problem.closed:
        k = problem.curve["turning_number"]
        add("start.theta", 0.0, lambda x0, xe, G: x0[0])
        add("start.x", 0.0, lambda x0, xe, G: x0[1])
        add("start.y", 0.0, lambda x0, xe, G: x0[2])
        add("closure.theta", 2 * math.pi * k, lambda x0, xe, G: xe[0] - x0[0])
        add("closure.x", 0.0, lambda x0, xe, G: xe[1] - x0[1])
        add("closure.y", 0.0, lambda x0, xe, G: xe[2] - x0[2])
    else:
        _open_planar_rows(problem, L, end_angle_guess, rows, stationary)

    nu, ng = mode.unknowns(controls=1, constants=3)
    # every planar row of a given name has one form, its value a parameter: the graphs follow from the names
    return Model(nx=3, nu=nu, ng=ng, dynamics=dynamics, cost=cost,
                 boundary=rows.boundary, boundary_params=rows.values, boundary_names=rows.names,
                 fingerprint=("planar", stationary, tuple(rows.names)))


def _open_planar_rows(problem: Problem, L: float, end_angle_guess: float | None, rows: _Rows,
                      stationary: bool) -> None:
    """The end rows of an open plane curve: the prescribed positions and tangent angles (the end's on its
    branch), and in stationary mode the natural conditions of free ends (ϱκ = 0, a = 0)."""
    add = rows.add
    start, end = problem.ends["start"], problem.ends["end"]
    for which, sel in (("start", lambda x0, xe: x0), ("end", lambda x0, xe: xe)):
        e = problem.ends[which]
        if e["position"] is not None:
            add(f"{which}.x", e["position"][0] / L, lambda x0, xe, G, sel=sel: sel(x0, xe)[1])
            add(f"{which}.y", e["position"][1] / L, lambda x0, xe, G, sel=sel: sel(x0, xe)[2])
    if start["tangent"] is not None:
        add("start.theta", _angle(start["tangent"]), lambda x0, xe, G: x0[0])
    if end["tangent"] is not None:
        target = _angle(end["tangent"])
        if end.get("turning") is not None:  # the file's branch: θ(L) = θ(0) + 2π·turning (validated)
            end_angle_guess = _angle(start["tangent"]) + 2 * math.pi * end["turning"]
        if end_angle_guess is not None:
            target += 2 * math.pi * round((end_angle_guess - target) / (2 * math.pi))
        add("end.theta", target, lambda x0, xe, G: xe[0])
    if stationary:
        for which, sel in (("start", lambda x0, xe: x0), ("end", lambda x0, xe: xe)):
            if problem.ends[which]["tangent"] is None:
                add(f"{which}.moment", 0.0, lambda x0, xe, G, sel=sel: eq.planar_moment(sel(x0, xe)[1:3], G[0:2], G[2]))
        if start["position"] is None or end["position"] is None:
            add("force.a1", 0.0, lambda x0, xe, G: G[0])
            add("force.a2", 0.0, lambda x0, xe, G: G[1])


def spatial_constants(G, gauge: str | None):
    """(â, b̂) from the stationary model's globals. Closed curves fix the rotation about e₁ by a zero
    component: ``gauge = "a2"`` carries (â₁, â₃, b̂) with a₂ = 0 (the paper's tables), ``"b2"`` carries
    (â, b̂₁, b̂₃) with b₂ = 0 (needed when a is parallel to e₁, e.g. a = 0); open curves (None, "axis") carry
    all six."""
    if gauge == "a2":
        return ca.vertcat(G[0], 0, G[1]), G[2:5]
    if gauge == "b2":
        return G[0:3], ca.vertcat(G[3], 0, G[4])
    return G[0:3], G[3:6]


def aligned_axis(ends: dict, same_direction: bool = True) -> np.ndarray | None:
    """The unit axis of an open curve's clamped ends when both end positions and both end tangents are
    prescribed and lie on one line through the start (the tangents parallel to the chord, to rounding; the
    normals may be anything) and, ``same_direction``, the two tangents point the same way; else None. The curve
    turned about that axis then meets the same end conditions. ``ends`` may lack an end without any condition
    (as :meth:`Problem.to_dict` leaves it out)."""
    start, end = ends.get("start") or {}, ends.get("end") or {}
    if any(e.get(key) is None for e in (start, end) for key in ("position", "tangent")):
        return None
    chord = np.asarray(end["position"], dtype=float) - np.asarray(start["position"], dtype=float)
    if np.linalg.norm(chord) == 0.0:
        return None
    axis = chord / np.linalg.norm(chord)
    tangents = [np.asarray(e["tangent"], dtype=float) for e in (start, end)]
    aligned = all(np.linalg.norm(t - np.dot(t, axis) * axis) <= 1e-12 for t in tangents)
    return axis if aligned and (not same_direction or np.dot(*tangents) > 0) else None


def in_family(problem: dict) -> bool:
    """Whether the solutions of the (validated, as a dict) problem form a continuous family that the solve does
    not fix: a closed curve of constant stiffness (its start point slides along the curve, and the constants
    turn with it in the gauge γ(0) = 0, T(0) = e₁), or an open space curve whose clamped ends lie on one axis with
    both tangents along it (the curve turns about that axis; in the plane there is no such turn)."""
    if problem["curve"]["closed"]:
        return problem["stiffness"]["profile"] == "constant"
    return problem["curve"]["dimension"] == 3 and aligned_axis(problem["ends"], same_direction=False) is not None


AXIS_GAUGE_FLOOR = 1e-6
"""The smallest component of the scaled force â off the axis that the axis gauge ⟨â, n⟩ = 0 can use."""


def axis_gauge_normal(axis: np.ndarray, a_hat: np.ndarray) -> np.ndarray | None:
    """The unit normal n = d × â / |d × â| of the stationary axis gauge ⟨â, n⟩ = 0 (d the ends' axis, â the
    guess's scaled force: the gauge keeps â in the plane of d and the guess's â), or None when â is (nearly)
    along the axis (|d × â| ≤ :data:`AXIS_GAUGE_FLOOR`), where this gauge does not apply."""
    n = np.cross(axis, a_hat)
    size = float(np.linalg.norm(n))
    return n / size if size > AXIS_GAUGE_FLOOR else None


def spatial_model(problem: Problem, scale: Scaling, end_tangents: dict[str, np.ndarray],
                  gauge: str | None = None, mode: "Mode | None" = None,
                  axis_normal: np.ndarray | None = None) -> Model:
    """Spatial model, states (γ̂, T) and, when a holonomy is prescribed, a parallel normal U (9 states).

    ``minimize``: without a frame, control ω (the Darboux vector, T' = ω×T) with the path constraint
    ⟨ω, T⟩ = 0 (no twist); with the frame, controls κ = (κ₁, κ₂) in the parallel frame (U, T×U), T' = −κ₁U − κ₂T×U,
    U' = ω×U; cost ½ϱ̂|ω|² = ½ϱ̂|T'|². ``stationary``: ω from condition 3 with globals (â, b̂); closed
    curves fix the rotation about e₁ by ``gauge`` (a₂ = 0 or b₂ = 0, see :func:`spatial_constants`).

    Only independent end conditions are imposed: |T| = 1 is conserved by the dynamics, so a prescribed end
    tangent gives two conditions (components orthogonal to it); in stationary mode on closed curves, where
    μ = ⟨a×γ + b, T⟩ is conserved, one, ⟨T(1), e₁×b⟩ = 0. A prescribed holonomy h is the single scalar
    ⟨U(1), −sin h·W + cos h·T×W⟩ = 0 (W the end normal: e₂ for closed curves). ``end_tangents`` are the
    initial guess's end tangents: the natural condition m×T = 0 at a free tangent is imposed on the two
    directions orthogonal to the guess's tangent there. ``mode``: a :mod:`~ocp_elastica.curves.modes`
    strategy (default: the problem's). ``axis_normal``, with ``gauge = "axis"`` (stationary, open, clamped ends
    on one axis, :func:`aligned_axis`): the normal n of the gauge row that fixes the rotation about the axis
    (:func:`axis_gauge_normal`, :func:`_open_spatial_rows`)."""
    mode = _mode(problem, mode)
    stationary = mode.carries_constants
    holonomy = problem.curve["holonomy"]
    framed = holonomy is not None
    L, closed = scale.length, problem.closed

    def constants(G):
        return spatial_constants(G, gauge if closed else None)

    omega_of = _darboux(stationary, framed, constants)

    def dynamics(x, u, rho, G):
        return eq.spatial_kinematics(x[3:6], omega_of(x, u, rho, G), x[6:9] if framed else None)

    def cost(x, u, rho, G):
        w = omega_of(x, u, rho, G)
        return eq.energy_density(rho, ca.dot(w, w))

    def path(x, u, rho, G):
        return ca.dot(u[0:3], x[3:6])

    rows, branches = _Rows(), []
    holonomy_row = _holonomy_row(rows, branches, holonomy)
    if closed:
        _closed_spatial_rows(rows, branches, constants, framed, stationary, holonomy_row)
    else:
        axis = None if gauge != "axis" or not stationary else _checked_axis(problem, axis_normal)
        _open_spatial_rows(problem, L, end_tangents, rows, branches, constants, framed, stationary, holonomy_row,
                           axis)

    def branch(x0, xe, G, pb):
        return ca.vertcat(*[row(x0, xe, G, pb) for row in branches])

    # closed curves in minimize mode: the rotation about e₁ still maps solutions to solutions (a zero
    # curvature direction that slows Ipopt down); fix it by putting the centroid in the e₁e₂ plane.
    # Stationary mode fixes it by a₂ = 0 or b₂ = 0 instead (see spatial_constants).
    centroid = (lambda x: x[2]) if closed and not stationary else None
    nu, ng = mode.unknowns(controls=2 if framed else 3, constants=5 if closed else 6)
    free_twist = not stationary and not framed
    return Model(nx=9 if framed else 6, nu=nu, ng=ng, dynamics=dynamics, cost=cost, boundary=rows.boundary,
                 boundary_params=rows.values, boundary_names=rows.names, path=path if free_twist else None,
                 n_path=1 if free_twist else 0, branch=branch, n_branch=len(branches), symmetry_integral=centroid,
                 rotation_gauge=gauge if stationary and (closed or gauge == "axis") else None)


def _darboux(stationary: bool, framed: bool, constants: Callable) -> Callable:
    """ω(x, u, ϱ̂, G), the Darboux vector (T' = ω×T) of a space-curve model: condition 3 with the constants of
    the globals (stationary), the parallel-frame curvature controls (with the frame), else the control ω."""
    def omega_of(x, u, rho, G):
        if stationary:
            a, b = constants(G)
            return eq.spatial_omega(x[0:3], x[3:6], a, b, rho)
        if framed:
            return eq.parallel_frame_omega(x[3:6], x[6:9], u[0:2])
        return u[0:3]

    return omega_of


def _holonomy_row(rows: _Rows, branches: list, holonomy: float) -> Callable:
    """The function adding the holonomy row ⟨U(1), −sin h·W + cos h·T×W⟩ = 0 (Definition of holonomy) and its
    branch ⟨U(1), cos h·W + sin h·T×W⟩ > 0 for the end tangent T and end normal W it is given; h is the NLP
    parameter of the row (boundary value "holonomy"), so a re-solve may change it."""
    def holonomy_row(t_end: np.ndarray, w_end: np.ndarray) -> None:
        w, tw = ca.DM(w_end), ca.DM(np.cross(t_end, w_end))
        i = rows.add("holonomy", holonomy, lambda x0, xe, G, h: ca.dot(xe[6:9], -ca.sin(h) * w + ca.cos(h) * tw),
                     parametric=True)
        branches.append(lambda x0, xe, G, pb: ca.dot(xe[6:9], ca.cos(pb[i]) * w + ca.sin(pb[i]) * tw))

    return holonomy_row


def closure_tangent_branch(t_end, b):
    """The branch row |b|²⟨T(L), e₁⟩ − ⟨b, e₁⟩² ≥ 0 of a closed space curve in stationary mode, on its end
    tangent ``t_end`` and moment constant ``b``.

    The row ⟨T(L), e₁×b⟩ = 0 and the conserved μ = ⟨a×γ + b, T⟩ (with γ(L) = 0: ⟨b, T(L)⟩ = ⟨b, e₁⟩) leave two
    unit end tangents: e₁ and its reflection R = 2⟨e₁, b̂⟩b̂ − e₁ about b̂, with ⟨R, e₁⟩ = cos 2φ (φ the angle
    of b and e₁), a kink at the closure. The row is |b|²(⟨T(L), e₁⟩ − cos²φ), the midpoint of the two values of
    ⟨T(L), e₁⟩: +|e₁×b|² at e₁, −|e₁×b|² at R (the sign ⟨T(L), e₁⟩ alone is blind to R whenever φ < 45°).
    Divided by 1 + |b|² (b scaled, bL/ϱ_ref), so that it stays O(1) like the other rows, between −2 and 1:
    unscaled it was 126 at the root that ``explore`` deflates on ``holonomy_circle_constant``, and the Ipopt
    polish from there ran into its iteration limits (not_converged) instead of converging. A rational function
    with a positive denominator, so finite for every b and of the same sign; it vanishes only with e₁×b, where
    R = e₁ and the closure row is void."""
    return (ca.dot(b, b) * t_end[0] - b[0] ** 2) / (1 + ca.dot(b, b))


def _closed_spatial_rows(rows: _Rows, branches: list, constants: Callable, framed: bool, stationary: bool,
                         holonomy_row: Callable) -> None:
    """The end rows of a closed space curve: the gauge γ(0) = 0, T(0) = e₁ (U(0) = e₂), closure, the tangent's
    independent closure rows and their branch (T(L) = e₁, not −e₁ or, in stationary mode, the reflection of e₁
    about b: :func:`closure_tangent_branch`), μ = 0 for a free holonomy, the holonomy."""
    add, add_vector = rows.add, rows.add_vector
    e1, e2 = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    add_vector("start.position", np.zeros(3), lambda x0, xe, G: x0[0:3])
    add_vector("start.tangent", e1, lambda x0, xe, G: x0[3:6])
    if framed:
        add_vector("start.normal", e2, lambda x0, xe, G: x0[6:9])
    add_vector("closure.position", np.zeros(3), lambda x0, xe, G: xe[0:3] - x0[0:3])
    if stationary:
        branches.append(lambda x0, xe, G, pb: closure_tangent_branch(xe[3:6], constants(G)[1]))
        add("closure.tangent", 0.0, lambda x0, xe, G: ca.dot(xe[3:6], ca.cross(ca.DM(e1), constants(G)[1])))
        if not framed:
            # free holonomy: its multiplier vanishes (natural condition μ = 0)
            add("twist.mu", 0.0, lambda x0, xe, G: eq.spatial_mu(x0[0:3], x0[3:6], *constants(G)))
    else:
        branches.append(lambda x0, xe, G, pb: xe[3])
        add("closure.tangent[1]", 0.0, lambda x0, xe, G: xe[4])
        add("closure.tangent[2]", 0.0, lambda x0, xe, G: xe[5])
    if framed:
        holonomy_row(e1, e2)


def _checked_axis(problem: Problem, axis_normal: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """(d, n): the axis of the problem's aligned clamped ends and the axis gauge's normal; ValueError when the
    ends are not aligned (a re-solve that moved an end off the axis: the gauged model no longer applies)."""
    axis = aligned_axis(problem.ends)
    if axis is None or axis_normal is None or abs(float(np.dot(axis, axis_normal))) > 1e-12:
        raise ValueError("the clamped ends no longer lie on one axis, which the stationary model's gauge of the "
                         "rotation about that axis needs: build a new Solver for this problem")
    return axis, np.asarray(axis_normal, dtype=float)


def _open_spatial_rows(problem: Problem, L: float, end_tangents: dict[str, np.ndarray], rows: _Rows,
                       branches: list, constants: Callable, framed: bool, stationary: bool,
                       holonomy_row: Callable, axis: tuple[np.ndarray, np.ndarray] | None = None) -> None:
    """The end rows of an open space curve: the prescribed positions, tangents (two rows at the end), normals
    and holonomy; in stationary mode the natural conditions of free ends (m×T = 0, a = 0, μ = 0).

    ``axis`` = (d, n) (stationary, clamped ends on the axis d, :func:`aligned_axis`): the curve turned about d,
    with the constants turned alike, meets every end row, so the rows fix no rotation and the Jacobian is
    singular. There μ = ⟨â×γ̂ + b̂, T⟩ is conserved and T(0) = T(1) = ±d, so ⟨γ̂(1) − γ̂(0), d × â⟩ = 0 follows
    from the other rows: the end position is imposed along d and along d × n only, and the gauge row ⟨â, n⟩ = 0
    (n ⊥ d, from the guess; â stays in the plane of d and n × d, where d × â ∥ n) takes the place of its
    component along n."""
    add, add_vector = rows.add, rows.add_vector
    start, end = problem.ends["start"], problem.ends["end"]
    sel = {"start": lambda x0, xe: x0, "end": lambda x0, xe: xe}
    if start["position"] is not None:
        add_vector("start.position", np.asarray(start["position"]) / L, lambda x0, xe, G: x0[0:3])
    if start["tangent"] is not None:
        add_vector("start.tangent", start["tangent"], lambda x0, xe, G: x0[3:6])
    else:
        add("start.unit_tangent", 1.0, lambda x0, xe, G: ca.dot(x0[3:6], x0[3:6]))
    if framed:
        add_vector("start.normal", start["normal"], lambda x0, xe, G: x0[6:9])
    if axis is not None:  # the values do not depend on n: ⟨γ(L) − γ(0), d × n⟩ = 0 on the axis
        add("end.position.axial", float(np.dot(end["position"], axis[0])) / L,
            lambda x0, xe, G, v=ca.DM(axis[0]): ca.dot(xe[0:3], v))
        across = np.cross(axis[0], axis[1])
        add("end.position.across", float(np.dot(np.subtract(end["position"], start["position"]), across)) / L,
            lambda x0, xe, G, v=ca.DM(across): ca.dot(xe[0:3] - x0[0:3], v))
    elif end["position"] is not None:
        add_vector("end.position", np.asarray(end["position"]) / L, lambda x0, xe, G: xe[0:3])
    if end["tangent"] is not None:
        for i, n in enumerate(perpendicular_pair(np.asarray(end["tangent"]))):
            add(f"end.tangent[{i}]", 0.0, lambda x0, xe, G, n=n: ca.dot(xe[3:6], ca.DM(n)))
        branches.append(lambda x0, xe, G, pb: ca.dot(xe[3:6], ca.DM(end["tangent"])))
    if framed:
        holonomy_row(np.asarray(end["tangent"]), np.asarray(end["normal"]))
    if stationary:
        for which in ("start", "end"):
            if problem.ends[which]["tangent"] is None:
                # free tangent: ϱT' = m×T = 0, two independent components
                def moment_rows(x0, xe, G, which=which):
                    x = sel[which](x0, xe)
                    a, b = constants(G)
                    return ca.cross(eq.spatial_moment(x[0:3], a, b), x[3:6])
                for i, n in enumerate(perpendicular_pair(np.asarray(end_tangents[which]))):
                    add(f"{which}.moment[{i}]", 0.0, lambda x0, xe, G, n=n, f=moment_rows: ca.dot(f(x0, xe, G), ca.DM(n)))
        if start["position"] is None or end["position"] is None:
            add_vector("force", np.zeros(3), lambda x0, xe, G: G[0:3])
        if not framed:
            # no holonomy constraint: its multiplier vanishes (natural condition μ = 0)
            add("twist.mu", 0.0, lambda x0, xe, G: eq.spatial_mu(x0[0:3], x0[3:6], *constants(G)))
        if axis is not None:
            add("gauge.axis", 0.0, lambda x0, xe, G, n=ca.DM(axis[1]): ca.dot(constants(G)[0], n))
