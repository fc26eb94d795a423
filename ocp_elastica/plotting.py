"""Figures of a solution: the curve coloured by stiffness and the ϱ(s), κ(s), Λ(s) panels; in 2-D the line
through the inflection points (Hafner theorem: ⟨Ja, x⟩ = c) where a ≠ 0. A solution that is not
"solved" is titled so, in red. matplotlib is imported only here."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .solution import Solution


def plot_solution(sol: Solution, path: str | Path) -> Path:
    """Write the figure of ``sol`` to ``path`` (PNG); returns the path."""
    # the object API with the Agg canvas: no pyplot, no backend selection, no global figure registry
    # (saves about 0.2 s of imports per CLI run)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    s = np.asarray(sol.s)
    pos = np.asarray(sol.position)
    rho = np.asarray(sol.stiffness)
    curv = np.asarray(sol.curvature)
    lam = np.asarray(sol.multipliers["Lambda"])
    fig = Figure(figsize=(11, 6.2))
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(3, 2, width_ratios=[1.35, 1], hspace=0.45)
    norm = Normalize(rho.min(), rho.max() if rho.max() > rho.min() else rho.min() + 1)
    if sol.dimension == 3:
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        ax = fig.add_subplot(grid[:, 0], projection="3d")
        segments = np.stack([pos[:-1], pos[1:]], axis=1)
        ax.add_collection(Line3DCollection(segments, cmap="viridis", norm=norm, array=rho[:-1], linewidth=2.5))
        lo, hi = pos.min(axis=0), pos.max(axis=0)
        centre, half = (lo + hi) / 2, max(np.max(hi - lo) / 2, 1e-12)
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        mappable = ax.collections[0]
    else:
        ax = fig.add_subplot(grid[:, 0])
        segments = np.stack([pos[:-1], pos[1:]], axis=1)
        mappable = LineCollection(segments, cmap="viridis", norm=norm, linewidth=2.5)
        mappable.set_array(rho[:-1])
        ax.add_collection(mappable)
        ax.plot(*pos[0], "ko", ms=4, label="s = 0")
        ax.set_aspect("equal")
        pad = 0.08 * max(np.ptp(pos[:, 0]), np.ptp(pos[:, 1]), 1e-12)
        ax.set_xlim(pos[:, 0].min() - pad, pos[:, 0].max() + pad)
        ax.set_ylim(pos[:, 1].min() - pad, pos[:, 1].max() + pad)
        a = np.asarray(sol.multipliers["a"], dtype=float)
        c = sol.multipliers.get("c") or 0.0
        scale = float(np.mean(rho)) / sol.length ** 2
        if np.linalg.norm(a) > 1e-6 * scale:
            ja = np.array([-a[1], a[0]])
            base = c * ja / np.dot(a, a)
            direction = a / np.linalg.norm(a)
            span = 2 * np.max(np.linalg.norm(pos - base, axis=1))
            line = base + np.outer(np.linspace(-span, span, 2), direction)
            xl, yl = ax.get_xlim(), ax.get_ylim()
            ax.plot(line[:, 0], line[:, 1], "r--", lw=1, label="inflection line ⟨Ja, x⟩ = c")
            ax.set_xlim(xl); ax.set_ylim(yl)
        ax.legend(loc="best", fontsize=8)
    fig.colorbar(mappable, ax=ax, shrink=0.6, label="stiffness ϱ")
    panels = [(rho, "ϱ(s)"), (curv if curv.ndim == 1 else np.linalg.norm(curv, axis=1), "κ(s)" if curv.ndim == 1 else "|κ|(s)"),
              (lam, "Λ(s)")]
    for row, (values, label) in enumerate(panels):
        pax = fig.add_subplot(grid[row, 1])
        pax.plot(s, values, lw=1.3)
        pax.set_ylabel(label)
        pax.grid(alpha=0.3)
        if row == 2:
            pax.set_xlabel("arc length s")
    solved = sol.status == "solved"
    title = f"{sol.name}: B = {sol.energy:.10g}, L = {sol.length:.6g}" if solved else \
        f"{sol.name}: {sol.status.upper().replace('_', ' ')} — not a certified solution"
    fig.suptitle(title, color="black" if solved else "red", fontsize=12)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    try:
        fig.savefig(tmp, dpi=110)
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
