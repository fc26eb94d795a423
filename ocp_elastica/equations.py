"""The paper's equations, written once on CasADi symbols (they work on SX, MX and DM alike).

Conventions (../shared/NOTES.md): arc length s, T = γ', J the +90° rotation of the plane, planar signed
curvature κ with T' = κ JT. Every collocation model, the shooting guess and the certificate's
re-integration call these functions; nothing else writes these equations.

The equations are invariant under the scaling used internally (s = Lσ, γ = Lγ̂, ϱ = ϱ_ref ϱ̂): in the
scaled variables they hold with κ̂ = Lκ, â = a L²/ϱ_ref, b̂ = b L/ϱ_ref, ĉ = c L/ϱ_ref, μ̂ = μ L/ϱ_ref,
Λ̂ = Λ L²/ϱ_ref and energy B̂ = B L/ϱ_ref.
"""

from __future__ import annotations

import threading
from functools import lru_cache

import casadi as ca
import numpy as np


def rotate90(v):
    """J v: rotation of a planar vector by +90°."""
    return ca.vertcat(-v[1], v[0])


# ----------------------------------------------------------------------------- planar (R²)
def planar_kinematics(theta, kappa):
    """Arc-length parametrised planar curve: θ' = κ, γ' = T = (cos θ, sin θ)."""
    return ca.vertcat(kappa, ca.cos(theta), ca.sin(theta))


def planar_moment(gamma, a, c):
    """Bending moment ϱκ of a planar elastic curve: ϱκ = −⟨Ja, γ⟩ + c (Hafner theorem, eq. inflection_points_equ)."""
    return -ca.dot(rotate90(a), gamma) + c


def planar_el_rhs(state, rho, a, c):
    """Euler–Lagrange ODE of planar elastica in the state (θ, x, y): κ = (−⟨Ja, γ⟩ + c)/ϱ (Hafner theorem)."""
    kappa = planar_moment(state[1:3], a, c) / rho
    return planar_kinematics(state[0], kappa)


def planar_el_rhs_packed(state, rho, k):
    """:func:`planar_el_rhs` with the constants packed as k = (a₁, a₂, c)."""
    return planar_el_rhs(state, rho, k[0:2], k[2])


def planar_lambda(rho, kappa, a, tangent):
    """Arc-length multiplier Λ = ½ϱκ² − ⟨a, T⟩ (Hafner theorem, eq. bending_energy_HafnerAnalogy)."""
    return 0.5 * rho * kappa ** 2 - ca.dot(a, tangent)


def energy_density(rho, curvature_squared):
    """Integrand of the bending energy B = ½∫ϱ|T'|² ds (Definition: bending energy with bending stiffness)."""
    return 0.5 * rho * curvature_squared


# ----------------------------------------------------------------------------- spatial (R³)
def spatial_moment(gamma, a, b):
    """The moment vector m = a×γ + b of condition 4 of the equivalence theorem (ϱγ'' = m×γ')."""
    return ca.cross(a, gamma) + b


def spatial_mu(gamma, tangent, a, b):
    """μ = ⟨a×γ + b, T⟩, constant along a holonomy-constrained elastic curve (proof of Equiv3 ⇔ Equiv4)."""
    return ca.dot(spatial_moment(gamma, a, b), tangent)


def spatial_omega(gamma, tangent, a, b, rho):
    """Darboux vector ω = T×T' of an elastic curve: ϱ T×T' = a×γ + b − μT (condition 3, Equiv3), so that
    T' = ω×T = (a×γ + b)×T/ϱ is condition 4, ϱγ'' = (a×γ + b)×γ'."""
    m = spatial_moment(gamma, a, b)
    return (m - ca.dot(m, tangent) * tangent) / rho


def spatial_kinematics(tangent, omega, normal=None):
    """Arc-length parametrised space curve with a twist-free (parallel) frame: γ' = T, T' = ω×T and, when a
    normal U is carried, U' = ω×U (= −⟨U, T'⟩T for ω ⊥ T: parallel transport, Definition of holonomy)."""
    parts = [tangent, ca.cross(omega, tangent)]
    if normal is not None:
        parts.append(ca.cross(omega, normal))
    return ca.vertcat(*parts)


def parallel_frame_omega(tangent, normal, kappa):
    """Darboux vector of a twist-free frame (U, V = T×U) with curvature function κ = (κ₁, κ₂), T' = −Nκ
    (paper, section "The curvature of elastic curves"): ω = T×T' = −κ₁ T×U + κ₂ U."""
    return -kappa[0] * ca.cross(tangent, normal) + kappa[1] * normal


def spatial_el_rhs(state, rho, a, b):
    """Euler–Lagrange ODE in the state (γ, T) or (γ, T, U): condition 4 with the frame transported along."""
    omega = spatial_omega(state[0:3], state[3:6], a, b, rho)
    return spatial_kinematics(state[3:6], omega, state[6:9] if state.numel() > 6 else None)


def spatial_el_rhs_packed(state, rho, k):
    """:func:`spatial_el_rhs` with the constants packed as k = (a, b) (six numbers)."""
    return spatial_el_rhs(state, rho, k[0:3], k[3:6])


def spatial_lambda(rho, curvature_squared, a, tangent):
    """Arc-length multiplier Λ = ½ϱ|T'|² + ⟨a, T⟩ of Equiv1 (NOTES.md sign convention for the spatial a)."""
    return 0.5 * rho * curvature_squared + ca.dot(a, tangent)


def equiv1_residual(rho, drho, tangent, dtangent, ddtangent, lam, mu, a):
    """ϱT'' + (3/2)ϱ|T'|²T + ϱ'T' − ΛT − μ T×T' + a: zero on an elastic curve (condition 1 of the equivalence
    theorem, Equiv1, with the arc-length multiplier Λ of :func:`spatial_lambda`)."""
    return (rho * ddtangent + 1.5 * rho * ca.dot(dtangent, dtangent) * tangent + drho * dtangent
            - lam * tangent - mu * ca.cross(tangent, dtangent) + a)


def necessary_condition(rho, gamma, tangent, dtangent, a, b, mu):
    """ϱ⟨γ'×γ'', a×γ + b − μT⟩, positive on holonomy-constrained elastic curves wherever κ ≠ 0
    (corollary after the equivalence theorem; the paper prints γ×a, but with condition 3 as stated,
    ϱγ'×γ'' = a×γ + b − μT, the quantity is ϱ²|γ'×γ''|²/ϱ ≥ 0 with a×γ)."""
    return rho * ca.dot(ca.cross(tangent, dtangent), spatial_moment(gamma, a, b) - mu * tangent)


# ----------------------------------------------------------------------------- connections with dynamics
def pendulum_residual(rho, drho, theta, dtheta, ddtheta, a):
    """ϱθ'' + ϱ'θ' − ⟨a, JT⟩ with T = (cos θ, sin θ): zero on a planar elastic curve (pendulum theorem,
    eq. PendulumEqDefiningEq, whose component along JT this is; with a = q(cos φ, sin φ) it is the damped,
    variable-length pendulum θ'' = −(q/ϱ) sin(θ − φ) − (ϱ'/ϱ)θ', eq. DampedPendulumEquation). The theorem's a
    is the planar a of the Hafner theorem: differentiating ϱκ = −⟨Ja, γ⟩ + c gives (ϱθ')' = ⟨a, JT⟩."""
    tangent = ca.vertcat(ca.cos(theta), ca.sin(theta))
    return rho * ddtheta + drho * dtheta - ca.dot(a, rotate90(tangent))


def filament_velocity(rho, drho, tangent, dtangent, c2):
    """Velocity of a thin vortex filament of thickness a₁^ϱ: −ϱ T×T' − c₂ϱ'T (asymptotic filament evolution,
    eq. AsymptoticFilamentEvolution, section Vortex Filament Flow). Its part normal to T is −ϱ T×T', which by
    condition 3 (Equiv3) is −(a×γ + b) + μT on an elastic curve: the velocity field of the infinitesimal
    Euclidean motion x ↦ −a×x − b, modulo T (the corollary of that section)."""
    return -rho * ca.cross(tangent, dtangent) - c2 * drho * tangent


def inflection_line_offset(point, a, c):
    """Signed distance (⟨Ja, x⟩ − c)/|a| of a point x from the line ⟨Ja, x⟩ = c, on which the inflection
    points (κ = 0) of a planar elastic curve lie (Hafner theorem, eq. inflection_points_equ)."""
    return (ca.dot(rotate90(a), point) - c) / ca.norm_2(a)


# ----------------------------------------------------------------------------- evaluation at many points
def pointwise(equation, *args) -> np.ndarray:
    """Evaluate ``equation`` at n points at once: every argument is an array whose first axis runs over the
    points (shape (n,) or (n, k); repeat a constant with ``np.broadcast_to``). Returns shape (n, m), m the
    size of the output. One CasADi Function of a single point (built once per equation and argument sizes),
    mapped over the points (far cheaper than n separate calls on DM)."""
    cols = [np.asarray(a, dtype=float) for a in args]
    n = cols[0].shape[0]
    cols = [c.reshape(n, -1) for c in cols]
    if n == 0:
        return np.zeros((0, _point_function(equation, tuple(c.shape[1] for c in cols)).numel_out(0)))
    return batch(_point_function(equation, tuple(c.shape[1] for c in cols)), n)(*cols)[0]


@lru_cache(maxsize=None)
def _point_function(equation, widths: tuple[int, ...]) -> ca.Function:
    """``equation`` on one point as an SX Function of arguments of the given sizes."""
    syms = [ca.SX.sym(f"x{i}", w) for i, w in enumerate(widths)]
    return ca.Function(equation.__name__, syms, [ca.vec(equation(*syms))])


class Buffered:
    """A CasADi Function of dense inputs evaluated into preallocated NumPy arrays through CasADi's buffer
    interface (no DM on the way in or out, which costs more than the evaluation for a Jacobian's non-zeros).
    Returns copies of the outputs (their non-zeros in CasADi's order). The buffers are shared by every caller,
    so a lock serialises the calls: a sweep may solve in several threads of one process (Dask workers)."""

    def __init__(self, function: ca.Function):
        self._buffer, self._trigger = function.buffer()
        self._args = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self._res = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        for i, a in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self._res):
            self._buffer.set_res(i, memoryview(r))
        self._lock = threading.Lock()

    def __call__(self, *args) -> list[np.ndarray]:
        with self._lock:
            for buffer, a in zip(self._args, args):
                buffer[:] = np.ravel(a)
            self._trigger()
            return [r.copy() for r in self._res]


class Batch:
    """A Function of one point (column inputs and outputs) mapped over n points and evaluated as
    :class:`Buffered`. Inputs listed in ``shared`` are the same for every point (one column); the others are
    (n, width) arrays, one row a point. Returns each output as an (n, height) array."""

    def __init__(self, function: ca.Function, n: int, shared: tuple[int, ...] = ()):
        if not all(function.sparsity_out(i).is_dense() for i in range(function.n_out())):
            ins = function.sx_in() if function.is_a("SXFunction") else function.mx_in()
            function = ca.Function(function.name(), ins, [ca.densify(o) for o in function.call(ins)])
        self._call = Buffered(function.map(function.name(), "serial", n, list(shared), []))
        self._heights = [function.numel_out(i) for i in range(function.n_out())]
        self.n = n

    def __call__(self, *args) -> list[np.ndarray]:
        return [r.reshape(self.n, h) for r, h in zip(self._call(*args), self._heights)]


@lru_cache(maxsize=512)
def batch(function: ca.Function, n: int, shared: tuple[int, ...] = ()) -> Batch:
    """The :class:`Batch` of ``function`` over ``n`` points (built once per function, n and ``shared``)."""
    return Batch(function, n, shared)
