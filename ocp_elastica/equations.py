"""The paper's equations, written once on CasADi symbols (they work on SX, MX and DM alike).

Conventions (../shared/NOTES.md): arc length s, T = γ', J the +90° rotation of the plane, planar signed
curvature κ with T' = κ JT. Every collocation model, the shooting guess and the certificate's
re-integration call these functions; nothing else writes these equations.

The equations are invariant under the scaling used internally (s = Lσ, γ = Lγ̂, ϱ = ϱ_ref ϱ̂): in the
scaled variables they hold with κ̂ = Lκ, â = a L²/ϱ_ref, b̂ = b L/ϱ_ref, ĉ = c L/ϱ_ref, μ̂ = μ L/ϱ_ref,
Λ̂ = Λ L²/ϱ_ref and energy B̂ = B L/ϱ_ref.
"""

from __future__ import annotations

import casadi as ca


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


def planar_lambda(rho, kappa, a, tangent):
    """Arc-length multiplier Λ = ½ϱκ² − ⟨a, T⟩ (Hafner theorem, eq. bending_energy_HafnerAnalogy)."""
    return 0.5 * rho * kappa ** 2 - ca.dot(a, tangent)


def energy_density(rho, curvature_squared):
    """Integrand of the bending energy B = ½∫ϱ|T'|² ds (Definition: bending energy with bending stiffness)."""
    return 0.5 * rho * curvature_squared
