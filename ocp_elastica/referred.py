"""The constants referred to a point of the curve: the part of c (2-D) or b (3-D) that does not depend on where
the problem file puts its origin.

Moving a solution by x ↦ x + p changes 2-D c to c + ⟨Ja, p⟩ and 3-D b to b − a×p (README Conventions), so an
error δa of a alone moves c or b by |δa|·|p|: a curve drawn 100 lengths from the origin would have an error of c
a hundred times its error near the origin. Referred to a point γ₀ of the curve, c₀ = c − ⟨Ja, γ₀⟩ (= ϱκ at γ₀)
and b₀ = b + a×γ₀ (the b of the curve moved so that γ₀ is the origin) are the same wherever the curve is.
"""

from __future__ import annotations

import numpy as np


def at_point(a: np.ndarray, other: np.ndarray | float, point: np.ndarray) -> np.ndarray:
    """c − ⟨Ja, point⟩ (2-D: ``a`` of length 2, ``other`` = c) or b + a×point (3-D: ``other`` = b), as an array."""
    a, point = np.asarray(a, dtype=float), np.asarray(point, dtype=float)
    if a.size == 2:
        return np.atleast_1d(np.asarray(other, dtype=float) - (a[0] * point[1] - a[1] * point[0]))
    return np.asarray(other, dtype=float) + np.cross(a, point)
