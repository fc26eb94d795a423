"""The solution object and its JSON file (the output contract: later versions add fields, never rename).

A :class:`Solution` is immutable; its ``status`` is "solved" (Ipopt converged and the certificate
passed), "not_certified" (converged, certificate failed) or "not_converged"; ``message`` says why and
what to change.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

STATUSES = ("solved", "not_certified", "not_converged")


@dataclass(frozen=True)
class Solution:
    """A computed curve with its evidence. Units: those of the problem file (arc length s, positions,
    curvature 1/length, stiffness ϱ, energy B = ½∫ϱ|T'|² ds in stiffness/length).

    ``multipliers``: in 2-D ``{"a": [a1, a2], "c": c, "Lambda": [...]}`` with ϱκ = −⟨Ja, γ⟩ + c and
    Λ = ½ϱκ² − ⟨a, T⟩ (Hafner theorem). ``residuals``: ``euler_lagrange`` (max |ϱκ + ⟨Ja, γ⟩ − c| at the
    collocation points, relative to max |ϱκ|), ``reintegration`` (largest distance between the
    collocation curve and the cvodes re-integration at the samples, relative to L), ``closure``
    (closure or end-condition gap of the re-integrated curve, relative to L). ``certificate`` holds
    the raw figures and thresholds; ``solver`` the discretisation, iterations and timings (seconds).
    ``error_estimate``: ``{"position": max |γ − γ_exact| / L over the samples, "energy": |B − B_exact| /
    max(|B|, ϱ_ref/L)}`` estimated by comparison with the solve on the mesh with every interval halved (None
    without refinement); ``mesh``: ``{"intervals", "uniform", "edges" (in s), "history"}``, one history entry
    per mesh tried (intervals, status, energy, estimate, iterations, timings).
    """

    status: str
    message: str
    name: str
    dimension: int
    closed: bool
    length: float
    s: list
    position: list
    tangent: list
    curvature: list
    stiffness: list
    energy: float
    turning_number: int | None
    holonomy: float | None
    multipliers: dict
    residuals: dict
    certificate: dict
    solver: dict
    problem: dict
    error_estimate: dict | None = None
    mesh: dict | None = None
    conventions: str = ("arc length s; T = γ'; planar: T' = κ JT (J = +90° rotation), ϱκ = −⟨Ja, γ⟩ + c, "
                        "Λ = ½ϱκ² − ⟨a, T⟩; B = ½∫ϱ|T'|² ds")
    extra: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "solved"

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        extra = data.pop("extra")
        data.update(extra)
        return data

    def save(self, path: str | Path) -> Path:
        """Write the JSON atomically (a temporary file renamed into place); returns the path."""
        return write_json(path, self.to_dict())

    @classmethod
    def load(cls, path: str | Path) -> "Solution":
        """Read a solution JSON written by :meth:`save`."""
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
        names = {f for f in cls.__dataclass_fields__ if f != "extra"}
        known = {k: v for k, v in data.items() if k in names}
        return cls(**known, extra={k: v for k, v in data.items() if k not in names})


def write_json(path: str | Path, data: Any) -> Path:
    """Write ``data`` as JSON (no NaN) atomically: a temporary file in the same directory, renamed into place;
    the directory is created if missing. Returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(data, fh, indent=1, allow_nan=False)
            fh.write("\n")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
