"""The end reactions of an open rod, read off its constants (README, Conventions, "Reading the mechanics"): the
force and the moment that each support exerts on the rod. 2-D: the force is a at s = 0 and −a at s = L, the
moment (about +e₃) −ϱκ(0) and ϱκ(L) with ϱκ(s) = c − ⟨Ja, γ(s)⟩; 3-D: the force −a at s = 0 and a at s = L, the
moment −m(0) and m(L) with m(s) = a×γ(s) + b (bending ϱT×T' plus twist μT)."""

from __future__ import annotations

import math
from typing import Sequence


def end_reactions(dimension: int, closed: bool, multipliers: dict, start: Sequence[float | None],
                  end: Sequence[float | None]) -> dict | None:
    """``{"start": {"force", "moment"}, "end": {"force", "moment"}}`` on the rod at s = 0 and s = L (2-D moment:
    a number about +e₃; 3-D: a vector), from the constants ``multipliers`` (a, c or a, b) and the end positions
    ``start`` = γ(0), ``end`` = γ(L). None for a closed curve (no supports) or where a constant or an end
    position is not finite (null). Negated as 0 − v, so that a zero reaction reads 0, not −0."""
    names = ("a", "c") if dimension == 2 else ("a", "b")
    values = [multipliers.get(name) for name in names]
    flat = [v for value in (*values, start, end) for v in (value if isinstance(value, Sequence) else [value])]
    if closed or any(v is None or not math.isfinite(v) for v in flat):
        return None
    a = [float(v) + 0.0 for v in values[0]]  # + 0.0: −0.0 reads 0
    if dimension == 2:
        c = float(values[1])

        def moment(x: Sequence[float]) -> float:  # ϱκ = c − ⟨Ja, γ⟩, Ja = (−a₂, a₁)
            return c + a[1] * x[0] - a[0] * x[1]

        return {"start": {"force": a, "moment": 0.0 - moment(start)},
                "end": {"force": [0.0 - v for v in a], "moment": moment(end)}}
    b = [float(v) + 0.0 for v in values[1]]

    def moment3(x: Sequence[float]) -> list[float]:  # m = a×γ + b
        return [a[1] * x[2] - a[2] * x[1] + b[0], a[2] * x[0] - a[0] * x[2] + b[1], a[0] * x[1] - a[1] * x[0] + b[2]]

    return {"start": {"force": [0.0 - v for v in a], "moment": [0.0 - v for v in moment3(start)]},
            "end": {"force": a, "moment": moment3(end)}}
