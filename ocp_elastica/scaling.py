"""The reference scales of the scaled variables: σ = s/L, γ̂ = γ/L, ϱ̂ = ϱ/ϱ_ref, B̂ = B·L/ϱ_ref."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Scaling:
    """Reference scales: lengths by L, stiffness by ϱ_ref (mean of ϱ on [0, L])."""

    length: float
    stiffness: float

    @property
    def energy(self) -> float:
        """B = energy · B̂."""
        return self.stiffness / self.length
