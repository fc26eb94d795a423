"""A continued branch and its files: the points (parameter, certified solution, kind, slope dλ/ds, arclength), the
folds and bifurcations located on it, its JSON and CSV table, and the all-or-none writing of its files (the
bifurcation diagram's data).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .curves.modes import STATIONARY
from .solution import Solution

CONSTANTS = ("a1", "a2", "a3", "b1", "b2", "b3", "c", "mu")


@dataclass
class BranchPoint:
    """One point of the branch: ``parameter`` λ, its certified ``solution`` (with ``stability`` attached when
    computed), ``kind`` ("start", "point", "fold", "bifurcation", "end"), the branch tangent's parameter
    component ``slope`` = dλ/ds, the arclength ``s`` from the start and the ``step`` that reached it."""

    parameter: float
    solution: Solution
    kind: str
    slope: float
    s: float
    step: float
    newton: int = 0

    @property
    def energy(self) -> float | None:
        return self.solution.energy

    @property
    def index(self) -> int | None:
        st = self.solution.stability
        return None if not st else st.get("index")

    @property
    def status(self) -> str:
        return self.solution.status

    def row(self, name: str) -> dict[str, Any]:
        """The CSV row: parameter, energy, index, status, then kind, s, step and the constants."""
        st = self.solution.stability or {}
        return {"parameter": self.parameter, "energy": self.energy, "index": self.index, "status": self.status,
                "kind": self.kind, "stable": st.get("stable"), "s": self.s, "step": self.step, "slope": self.slope,
                **constants(self.solution), "name": name}


@dataclass
class Event:
    """A fold (λ̇ changes sign) or a bifurcation (the stability index changes without a fold) located between
    the accepted points ``between``: the located parameter value, index before and after, the point, and
    ``error``, the estimate of the parameter value's error (the location's own bound plus the event's shift on the
    halved mesh; None when not estimated)."""

    kind: str
    parameter: float
    between: tuple[int, int]
    index_before: int | None
    index_after: int | None
    point: BranchPoint | None
    error: float | None = None

    def indices(self) -> str:
        """The summary's "(index 0 → 1)", or "(index not computed)" without the stability index."""
        if self.index_before is None and self.index_after is None:
            return "(index not computed)"
        return f"(index {self.index_before} → {self.index_after})"

    def located(self, digits: int) -> str:
        """"0.612429 ± 1.1e-10 (index 0 → 1)": the parameter value to ``digits`` digits, its error estimate when
        there is one, and :meth:`indices` (the progress line's and the summary's text of the event)."""
        bound = "" if self.error is None else f" ± {self.error:.2g}"
        return f"{self.parameter:.{digits}g}{bound} {self.indices()}"

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "parameter": self.parameter, "parameter_error": self.error,
                "between": list(self.between),
                "index_before": self.index_before, "index_after": self.index_after,
                "energy": None if self.point is None else self.point.energy,
                "status": None if self.point is None else self.point.status}


@dataclass
class Branch:
    """A continued branch: the parameter's ``name``, ``start`` and ``target`` values, the points in order of
    arclength (events included, with their kind), the events, whether the target was ``reached``, whether
    it was ``interrupted``, the ``reason`` it stopped, wall ``seconds`` and the count of Ipopt re-solves."""

    name: str
    start: float
    target: float
    points: list[BranchPoint] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    reached: bool = False
    interrupted: bool = False
    reason: str = ""
    seconds: float = 0.0
    solves: int = 0
    problem: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """The target was reached and every point is certified."""
        return self.reached and all(p.status == "solved" for p in self.points)

    def rows(self) -> list[dict[str, Any]]:
        """One dict per accepted point, the branch CSV's columns (parameter, energy, index, status, …, the
        constants)."""
        return [p.row(self.name) for p in self.points]

    def to_dict(self) -> dict[str, Any]:
        """The branch JSON (without the curves: those are in the point files)."""
        rate = len(self.points) / self.seconds if self.seconds > 0 else None
        return {"parameter": self.name, "start": self.start, "target": self.target, "reached": self.reached,
                "ok": self.ok, "interrupted": self.interrupted, "reason": self.reason, "seconds": self.seconds,
                "points_per_second": rate, "ipopt_solves": self.solves, "mode": STATIONARY.name,
                "points": [{k: v for k, v in r.items() if k != "name"} for r in self.rows()],
                "events": [e.to_dict() for e in self.events], "problem": self.problem}


def constants(sol: Solution) -> dict[str, float | None]:
    """The solution's constants as CSV columns a1, a2, (a3), b1.. (3-D), c (2-D), mu (3-D)."""
    m = sol.multipliers or {}
    out: dict[str, float | None] = {}
    for key in ("a", "b"):
        if m.get(key) is not None:
            out.update({f"{key}{i + 1}": v for i, v in enumerate(m[key])})
    for key in ("c", "mu"):
        if m.get(key) is not None:
            out[key] = m[key]
    return out


def branch_csv(branch: Branch) -> str:
    """The branch table: one row per point, columns parameter, energy, index, status, kind, stable, s, step,
    slope, then the constants."""
    rows = branch.rows()
    columns = ["parameter", "energy", "index", "status", "kind", "stable", "s", "step", "slope"]
    columns += [k for k in CONSTANTS if any(k in r for r in rows)]
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=columns, extrasaction="ignore")
    writer.writeheader()
    for r in rows:
        writer.writerow({k: ("" if r.get(k) is None else r[k]) for k in columns})
    return text.getvalue()


def chosen_points(branch: Branch) -> list[int]:
    """The points whose solutions are written: the start, each fold and bifurcation, the last point."""
    keep = [k for k, p in enumerate(branch.points) if p.kind in ("start", "fold", "bifurcation", "end")]
    if branch.points and len(branch.points) - 1 not in keep:
        keep.append(len(branch.points) - 1)
    return keep


def write_branch(branch: Branch, directory: Path, stem: str, plot: bool = True) -> list[Path]:
    """Stage and commit (all or none) ``<stem>_branch.json``, ``<stem>_branch.csv``, ``<stem>_point<k>.json``
    at the :func:`chosen_points` (named by each point's ``solution`` in the branch JSON, null for the others) and,
    with ``plot``, ``<stem>_branch.png`` and ``<stem>_strip.png``."""
    import json

    from .outputs import Staged

    chosen = chosen_points(branch)
    data = branch.to_dict()
    for k, point in enumerate(data["points"]):  # which file holds each point's solution (older runs' stay)
        point["solution"] = f"{stem}_point{k}.json" if k in chosen else None
    with Staged() as staged:
        staged.write_text(directory / f"{stem}_branch.json", json.dumps(data, indent=1) + "\n")
        staged.write_text(directory / f"{stem}_branch.csv", branch_csv(branch))
        for k in chosen:
            staged.write_text(directory / f"{stem}_point{k}.json", branch.points[k].solution.to_json())
        if plot and branch.points:
            from .branch_plot import diagram, strip
            from .plotting import png

            staged.write_bytes(directory / f"{stem}_branch.png", png(diagram(branch)))
            staged.write_bytes(directory / f"{stem}_strip.png", png(strip(branch)))
        return staged.commit()
