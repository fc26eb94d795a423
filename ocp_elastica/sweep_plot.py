"""The summary figure of a sweep: energy over the swept parameter (one varied field, or a zip: over the first),
a heat map of the energy for a grid of two (a field of one value, START = STOP, is no axis), energy against
the point index otherwise. Failed points are
marked in red. matplotlib is imported only here."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def plot_sweep(plan: Any, table: list[dict], path: str | Path) -> Path:
    """Write the figure of a sweep (``plan``: :class:`ocp_elastica.sweep.SweepPlan`, ``table``: its rows in
    index order) to ``path`` (PNG); returns the path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    names = [v.name for v in plan.varies]
    energy = np.array([np.nan if r.get("energy") is None else float(r["energy"]) for r in table])
    solved = np.array([r.get("status") == "solved" for r in table])
    failed = np.array([r.get("status") not in ("solved", "missing") for r in table])
    energy_ok = np.where(solved, energy, np.nan)
    fig = Figure(figsize=(8, 5.5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    # a grid's fields of one value (START = STOP) are no axes: a heat map one cell high is drawn empty
    moving = [k for k, n in enumerate(plan.shape) if n > 1] if plan.shape is not None else [0]
    if len(moving) == 2:
        j, i = moving
        x, y = plan.varies[i].values(), plan.varies[j].values()
        grid = energy_ok.reshape(len(y), len(x))
        mesh = ax.pcolormesh(x, y, np.ma.masked_invalid(grid), shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label="energy B")
        bad = failed.reshape(grid.shape)
        if bad.any():
            yy, xx = np.nonzero(bad)
            ax.plot(x[xx], y[yy], "rx", ms=6, label="failed")
            ax.legend(loc="best", fontsize=8)
        ax.set_xlabel(names[i])
        ax.set_ylabel(names[j])
    else:
        if len(moving) <= 1:
            k = moving[0] if moving else 0
            x = np.array([float(r[names[k]]) for r in table])
            if plan.shape is None:
                others = f"zip with {', '.join(names[1:])}"
            else:
                others = ", ".join(f"{v.name} = {v.start:g}" for v in plan.varies if v.name != names[k])
            ax.set_xlabel(names[k] + (f" ({others})" if len(names) > 1 else ""))
        else:
            x = np.arange(len(table))
            ax.set_xlabel("point (grid index, last field fastest: " + " × ".join(names) + ")")
        ax.plot(x, energy_ok, "o-", ms=3, lw=1, label="solved")
        if failed.any():
            low = np.nanmin(energy_ok) if np.isfinite(energy_ok).any() else 0.0
            ax.plot(x[failed], np.full(failed.sum(), low), "rx", ms=6, label="failed (placed at the lowest energy)")
        ax.set_ylabel("energy B")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    n_bad = int(failed.sum())
    ax.set_title(f"{plan.problem.name}: {int(solved.sum())}/{len(table)} points solved"
                 + (f", {n_bad} failed" if n_bad else ""), color="red" if n_bad else "black")
    from .plotting import png
    from .solution import write_atomic

    return write_atomic(path, png(fig))
