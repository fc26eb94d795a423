"""The figures of a continued branch: the bifurcation diagram (parameter against energy, coloured by
stability, folds and bifurcations marked) and a strip of the curves along the branch. matplotlib is
imported only here."""

from __future__ import annotations

from typing import Any

import numpy as np

STRIP = 8  # curves in the strip, at most
COLOURS = {True: "tab:green", False: "tab:red", None: "tab:gray"}
LABELS = {True: "index 0 (stable)", False: "index > 0 (unstable)",
          None: "index 0 but undecided (a zero eigenvalue, or the mesh check disagrees), or not computed"}


def _stable(point: Any) -> bool | None:
    """False for index > 0 (on the solution's mesh), True for index 0 with ``stable`` true, else None."""
    st = point.solution.stability
    if not st or st.get("index") is None:
        return None
    return False if st["index"] > 0 else (True if st.get("stable") else None)


def diagram(branch: Any):
    """The bifurcation diagram of ``branch`` (:class:`ocp_elastica.continuation.Branch`) as a matplotlib
    Figure: the branch's line in arclength order, points coloured by stability, not certified points as red
    crosses, folds (triangles) and bifurcations (squares) marked, the start circled."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    pts = branch.points
    lam = np.array([p.parameter for p in pts])
    energy = np.array([np.nan if p.energy is None else p.energy for p in pts])
    fig = Figure(figsize=(8, 5.5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.plot(lam, energy, "-", color="0.6", lw=1, zorder=1)
    for flag in (True, False, None):
        sel = np.array([_stable(p) is flag and p.status == "solved" for p in pts], dtype=bool)
        if sel.any():
            ax.plot(lam[sel], energy[sel], "o", ms=4, color=COLOURS[flag], label=LABELS[flag], zorder=2)
    bad = np.array([p.status != "solved" for p in pts], dtype=bool)
    if bad.any():
        ax.plot(lam[bad], energy[bad], "x", ms=8, color="red", label="not certified", zorder=3)
    for kind, marker in (("fold", "^"), ("bifurcation", "s")):
        ev = [e for e in branch.events if e.kind == kind and e.point is not None and e.point.energy is not None]
        if ev:
            ax.plot([e.parameter for e in ev], [e.point.energy for e in ev], marker, ms=10, mfc="none", mec="k",
                    mew=1.5, label=kind + "s" if len(ev) > 1 else kind, zorder=4)
    if pts:
        ax.plot(lam[:1], energy[:1], "o", ms=12, mfc="none", mec="tab:blue", mew=1.5, label="start", zorder=4)
    ax.set_xlabel(branch.name)
    ax.set_ylabel("energy B")
    ax.grid(alpha=0.3)
    # below the axes, never over a point ("best" inside them covered the last point of a rising branch)
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=8, frameon=False)
        rows = (len(handles) + 1) // 2
        fig.subplots_adjust(bottom=0.12 + 0.045 * rows)
    import textwrap

    status = "target reached" if branch.reached else branch.reason or "stopped"
    ax.set_title(textwrap.fill(f"{branch.problem.get('name', '')}: {len(pts)} points, {status}", 90), fontsize=9,
                 color="black" if branch.ok else "red")
    return fig


def strip_points(branch: Any) -> list[int]:
    """Up to :data:`STRIP` points equally spaced in arclength (the start and the last included)."""
    n = len(branch.points)
    if n <= STRIP:
        return list(range(n))
    s = np.array([p.s for p in branch.points])
    targets = np.linspace(s[0], s[-1], STRIP)
    return sorted({int(np.argmin(np.abs(s - t))) for t in targets})


def strip(branch: Any):
    """The curves at :func:`strip_points` side by side (the plane of a 3-D curve: its x–y projection), each
    titled with its parameter, energy and index, drawn in its stability colour."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    chosen = strip_points(branch)
    fig = Figure(figsize=(2.2 * max(len(chosen), 1), 3.0))
    FigureCanvasAgg(fig)
    for i, k in enumerate(chosen):
        p = branch.points[k]
        ax = fig.add_subplot(1, len(chosen), i + 1)
        xy = np.asarray(p.solution.position, dtype=float)
        if xy.ndim == 2 and len(xy):
            ax.plot(xy[:, 0], xy[:, 1], "-", color=COLOURS[_stable(p)] if p.status == "solved" else "red", lw=1.5)
            ax.plot(xy[:1, 0], xy[:1, 1], "o", ms=3, color="k")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xticks([])
        ax.set_yticks([])
        index = "?" if p.index is None else p.index
        energy = "—" if p.energy is None else f"{p.energy:.4g}"
        ax.set_title(f"{branch.name.split('.')[-1]} = {p.parameter:.4g}\nB = {energy}, index {index}", fontsize=7)
    fig.suptitle(f"{branch.problem.get('name', '')}: curves along the branch", fontsize=9)
    fig.subplots_adjust(top=0.72, bottom=0.03, left=0.02, right=0.98)
    return fig
