"""Figures of a solution. matplotlib is imported only here (object API on the Agg canvas: no pyplot).

Standard style: the curve (start point and direction marked, coloured by ϱ only when ϱ varies; 2-D with the
line through the inflection points, ⟨Ja, x⟩ = c of the Hafner theorem, where the curve has inflection points;
3-D as three orthographic views and one perspective view at equal aspect), the ϱ(s), κ(s), Λ(s) panels and,
in 2-D, the pendulum phase portrait (θ against the moment ϱθ', pendulum theorem). Paper style: the curve
drawn as a band (2-D) or shaded tube (3-D) whose thickness follows ϱ, as in the paper's figures. A solution
that is not "solved" is titled so, in red. Axes are in the units of the problem file.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .connections import sign_changes
from .curves.layouts import layout_for
from .solution import Solution

STYLES = ("standard", "paper")
CURVE_COLOUR = "#1f4e79"
BAND = 0.012  # half-width of the paper style's band at the largest ϱ, as a fraction of the curve's extent
TUBE_SIDES = 18


def plot_solution(sol: Solution, path: str | Path, style: str | None = None) -> Path:
    """Write the figure of ``sol`` to ``path`` (PNG) in ``style`` ("standard" or "paper"; default: the
    problem's ``output.style``); returns the path."""
    from .solution import write_atomic

    return write_atomic(path, png(figure(sol, style)))


def png(fig) -> bytes:
    """The PNG file of a matplotlib Figure (100 dpi), to be written atomically by the caller."""
    import io

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    return buffer.getvalue()


def figure(sol: Solution, style: str | None = None):
    """The matplotlib Figure of ``sol`` (on an Agg canvas) in ``style``; see :func:`plot_solution`."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    style = style or (sol.problem.get("output", {}) or {}).get("style", "standard")
    if style not in STYLES:
        raise ValueError(f"style must be one of {', '.join(STYLES)}, got {style!r}")
    data = _Data(sol)
    fig = Figure(figsize=data.layout.figure_size)
    FigureCanvasAgg(fig)
    outer = fig.add_gridspec(1, 2, width_ratios=[2.0, 1.0], wspace=0.18, left=0.06, right=0.97, top=0.9,
                             bottom=0.15)
    (_planar_view if data.layout.in_plane else _spatial_views)(fig, outer[0], data, style)
    _panels(fig, outer[1], data)
    solved = sol.status == "solved"
    title = (f"{sol.name}: B = {sol.energy:.10g}, L = {sol.length:.6g}" if solved else
             f"{sol.name}: {sol.status.upper().replace('_', ' ')} — not a certified solution")
    fig.suptitle(title, color="black" if solved else "red", fontsize=12)
    return fig


class _Data:
    """The arrays a figure needs, read once from the solution."""

    def __init__(self, sol: Solution):
        self.sol = sol
        self.layout = layout_for(sol.dimension)
        self.s = np.asarray(sol.s, dtype=float)
        self.pos = np.asarray(sol.position, dtype=float)
        self.tan = np.asarray(sol.tangent, dtype=float)
        self.rho = np.asarray(sol.stiffness, dtype=float)
        curv = np.asarray(sol.curvature, dtype=float)
        self.kappa = curv if self.layout.in_plane else self.layout.magnitude(curv)  # signed in the plane
        self.lam = np.asarray(sol.multipliers["Lambda"], dtype=float)
        self.varies = bool(np.ptp(self.rho) > 1e-9 * np.max(np.abs(self.rho)))
        res = sol.residuals or {}
        estimate = sol.error_estimate or {}
        # accuracy of the derived fields (κ, Λ): at least tol, the error estimate and the residuals of the
        # checks built on the curve's derivatives
        self.accuracy = max([float(sol.solver.get("tol", 1e-8))]
                            + [float(v) for v in estimate.values() if v is not None]
                            + [float(res[k]) for k in ("pendulum", "filament_rigidity") if res.get(k) is not None])

    def norm(self):
        from matplotlib.colors import Normalize

        return Normalize(float(self.rho.min()), float(self.rho.max()))


# ----------------------------------------------------------------------------- curve views
def _lines(ax, pts: np.ndarray, data: _Data, width: float = 2.2):
    """The curve through ``pts`` (2-D points of a view), coloured by ϱ when it varies; returns the artist."""
    from matplotlib.collections import LineCollection

    segments = np.stack([pts[:-1], pts[1:]], axis=1)
    if data.varies:
        lc = LineCollection(segments, cmap="viridis", norm=data.norm(), linewidth=width)
        lc.set_array(0.5 * (data.rho[:-1] + data.rho[1:]))
    else:
        lc = LineCollection(segments, colors=CURVE_COLOUR, linewidth=width)
    ax.add_collection(lc)
    return lc


def _band(ax, pts: np.ndarray, tangents: np.ndarray, data: _Data, extent: float):
    """The paper style in a plane: quads between γ ± w·JT with half-width w ∝ ϱ (one quad per sample
    interval, so self-crossings are filled without even-odd holes)."""
    from matplotlib.collections import PolyCollection

    t = tangents / np.maximum(np.linalg.norm(tangents, axis=1, keepdims=True), 1e-300)
    normal = np.column_stack([-t[:, 1], t[:, 0]])
    width = BAND * extent * data.rho / np.max(data.rho)
    left, right = pts + width[:, None] * normal, pts - width[:, None] * normal
    quads = np.stack([left[:-1], left[1:], right[1:], right[:-1]], axis=1)
    ax.add_collection(PolyCollection(quads, facecolors=CURVE_COLOUR, edgecolors=CURVE_COLOUR, linewidths=0.3))


def _start(ax, p0: np.ndarray, t0: np.ndarray, extent: float, label: bool) -> None:
    """Mark γ(0) and the direction T(0)."""
    ax.plot(*p0, "o", color="black", ms=5, zorder=5, label="start γ(0)" if label else None)
    if np.linalg.norm(t0) > 1e-9:
        d = 0.09 * extent * t0 / np.linalg.norm(t0)
        ax.annotate("", xy=p0 + d, xytext=p0, zorder=6,
                    arrowprops={"arrowstyle": "-|>", "color": "black", "lw": 1.4})
        if label:
            ax.plot([], [], marker=r"$\rightarrow$", ls="", color="black", ms=10, label="direction T(0)")


def _frame(ax, pts: np.ndarray, xlabel: str, ylabel: str, pad: float = 0.08) -> float:
    """Equal aspect, limits around ``pts`` with a margin (the shorter side widened to fill the panel),
    labels; returns the extent."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    extent = max(float(np.max(hi - lo)), 1e-12)
    corners = np.array([lo - pad * extent, hi + pad * extent])
    ax.plot(corners[:, 0], corners[:, 1], alpha=0.0)  # the data limits the equal aspect widens
    ax.margins(0.0)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.25)
    ax.ticklabel_format(useOffset=False)
    return extent


def _planar_view(fig, cell, data: _Data, style: str) -> None:
    sol, pos = data.sol, data.pos
    grid = cell.subgridspec(1, 2, width_ratios=[1.6, 1.0], wspace=0.3)
    ax = fig.add_subplot(grid[0], label="curve")
    extent = _frame(ax, pos, "x [length]", "y [length]")
    if style == "paper":
        _band(ax, pos, data.tan, data, extent)
        ax.plot([], [], color=CURVE_COLOUR, lw=6, label="band width ∝ ϱ")
        mappable = None
    else:
        mappable = _lines(ax, pos, data) if data.varies else None
        if mappable is None:
            _lines(ax, pos, data)
            ax.plot([], [], color=CURVE_COLOUR, lw=2.2, label=f"ϱ ≡ {data.rho[0]:.6g} (constant)")
    _start(ax, pos[0], data.tan[0], extent, label=True)
    points = _inflections(sol, data)
    if len(points):
        a = np.asarray(sol.multipliers["a"], dtype=float)
        c = float(sol.multipliers.get("c") or 0.0)
        if np.linalg.norm(a) > 0:
            from . import equations as eq

            # through the foot of the first inflection point on the line (two points inside the curve's box:
            # axline counts them in the data limits): Ja/|a| is the line's unit normal
            normal = np.asarray(eq.rotate90(a), dtype=float).ravel() / np.linalg.norm(a)
            foot = points[0] - float(eq.inflection_line_offset(points[0], a, c)) * normal
            ax.axline(tuple(foot), tuple(foot + 1e-3 * extent * a / np.linalg.norm(a)), ls="--", color="#c0392b",
                      lw=1, label="inflection line ⟨Ja, x⟩ = c")
        ax.plot(points[:, 0], points[:, 1], "x", color="#c0392b", ms=7, mew=1.6, label="inflection points (κ = 0)")
    side = fig.add_subplot(grid[1], label="phase portrait")
    portrait = _phase_portrait(side, data)
    fig.legend(*ax.get_legend_handles_labels(), loc="lower left", bbox_to_anchor=(0.04, 0.0), ncol=3,
               fontsize=8, frameon=False)
    # the paper style's band is not coloured, but the phase portrait is (where ϱ varies): its colour bar
    _colourbar(fig, mappable if mappable is not None else portrait)


def _colourbar(fig, mappable) -> None:
    """A horizontal colour bar of ϱ below the curve views (only drawn when ϱ varies)."""
    if mappable is None:
        return
    cax = fig.add_axes((0.72, 0.03, 0.22, 0.018), label="colour bar")
    fig.colorbar(mappable, cax=cax, orientation="horizontal")
    cax.set_title("stiffness ϱ [stiffness]", fontsize=8)
    cax.tick_params(labelsize=8)


def _inflections(sol: Solution, data: _Data) -> np.ndarray:
    """The inflection points: those of the solution's connections (located on its polynomials), else the
    sign changes of the sampled κ (files written before that field existed)."""
    found = (sol.connections or {}).get("inflection_points")
    if found is not None:
        return np.asarray(found["position"], dtype=float).reshape(-1, 2)
    i, j = sign_changes(data.kappa)
    return 0.5 * (data.pos[i] + data.pos[j])


def _phase_portrait(ax, data: _Data):
    """θ against the moment ϱθ' (pendulum theorem: the damped / variable-length pendulum); returns the line
    coloured by ϱ where it varies (for the colour bar), else None."""
    theta = np.unwrap(np.arctan2(data.tan[:, 1], data.tan[:, 0]))
    moment = data.rho * data.kappa
    coloured = None
    if data.varies:
        coloured = _lines(ax, np.column_stack([theta, moment]), data, width=1.6)
    else:
        ax.plot(theta, moment, color=CURVE_COLOUR, lw=1.6)
    ax.plot(theta[0], moment[0], "o", color="black", ms=4)
    ax.set_xlim(theta.min() - 0.05 * max(np.ptp(theta), 1.0), theta.max() + 0.05 * max(np.ptp(theta), 1.0))
    pad = 0.08 * max(np.ptp(moment), 0.05 * max(np.max(np.abs(moment)), 1e-12))
    ax.set_ylim(moment.min() - pad, moment.max() + pad)
    a = np.asarray(data.sol.multipliers["a"], dtype=float)
    if np.linalg.norm(a) * data.sol.length ** 2 <= 1e-6 * float(np.mean(data.rho)):
        ax.text(0.03, 0.95, "a = 0 (no gravity):\nthe moment ϱθ′ = c is constant", transform=ax.transAxes,
                fontsize=8, va="top")
    ax.set_xlabel("tangent angle θ [rad]")
    ax.set_ylabel("moment ϱθ′ [stiffness/length]")
    ax.set_title("pendulum phase portrait", fontsize=10)
    ax.grid(alpha=0.25)
    ax.ticklabel_format(useOffset=False)
    return coloured


def _spatial_views(fig, cell, data: _Data, style: str) -> None:
    pos = data.pos
    grid = cell.subgridspec(2, 2, wspace=0.25, hspace=0.28)
    persp = fig.add_subplot(grid[0, 0], projection="3d", label="perspective")
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    centre, half = 0.5 * (lo + hi), max(0.5 * float(np.max(hi - lo)), 1e-12)
    extent = 2 * half
    if style == "paper":
        _tube(persp, data, extent)
    elif data.varies:
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        seg = np.stack([pos[:-1], pos[1:]], axis=1)
        lc = Line3DCollection(seg, cmap="viridis", norm=data.norm(), linewidth=2.2)
        lc.set_array(0.5 * (data.rho[:-1] + data.rho[1:]))
        persp.add_collection(lc)
    else:
        persp.plot(*pos.T, color=CURVE_COLOUR, lw=2.2)
    persp.scatter(*pos[0], color="black", s=20, depthshade=False)
    d = 0.12 * extent * data.tan[0]
    persp.quiver(*pos[0], *d, color="black", lw=1.4, arrow_length_ratio=0.35)
    for setter, k in ((persp.set_xlim, 0), (persp.set_ylim, 1), (persp.set_zlim, 2)):
        setter(centre[k] - half, centre[k] + half)
    persp.set_box_aspect((1, 1, 1))
    persp.set_proj_type("persp", focal_length=0.5)
    persp.set_xlabel("x")
    persp.set_ylabel("y")
    persp.set_zlabel("z")
    persp.set_title("perspective [length]", fontsize=10)
    mappable = None
    for k, (i, j, name) in enumerate(((0, 1, "top view (x, y)"), (0, 2, "front view (x, z)"),
                                      (1, 2, "side view (y, z)"))):
        axes = "xyz"
        ax = fig.add_subplot(grid[(k + 1) // 2, (k + 1) % 2], label=f"view {axes[i]}{axes[j]}")
        pts = pos[:, [i, j]]
        _cube_frame(ax, centre[[i, j]], half, f"{axes[i]} [length]", f"{axes[j]} [length]")
        if style == "paper":
            _band(ax, pts, data.tan[:, [i, j]], data, extent)
        else:
            art = _lines(ax, pts, data)
            mappable = art if data.varies else None
        _start(ax, pts[0], data.tan[0, [i, j]], extent, label=False)
        ax.set_title(name, fontsize=10)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], marker="o", ls="", color="black", label="start γ(0)"),
               Line2D([], [], marker=r"$\rightarrow$", ls="", color="black", ms=10, label="direction T(0)")]
    if not data.varies:
        handles.append(Line2D([], [], color=CURVE_COLOUR, lw=2.2, label=f"ϱ ≡ {data.rho[0]:.6g} (constant)"))
    if style == "paper":
        handles.append(Line2D([], [], color=CURVE_COLOUR, lw=6, label="thickness ∝ ϱ"))
    fig.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.04, 0.0), ncol=len(handles), fontsize=8,
               frameon=False)
    _colourbar(fig, mappable)


def _cube_frame(ax, centre, half, xlabel, ylabel) -> None:
    """An orthographic view with the same scale in every view (the curve's bounding cube)."""
    ax.set_xlim(centre[0] - 1.08 * half, centre[0] + 1.08 * half)
    ax.set_ylim(centre[1] - 1.08 * half, centre[1] + 1.08 * half)
    ax.set_aspect("equal")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.25)
    ax.ticklabel_format(useOffset=False)


def _tube(ax, data: _Data, extent: float) -> None:
    """The paper style in 3-D: a shaded tube of radius ∝ ϱ around the curve (parallel frame)."""
    from .curves.frames import parallel_frame, perpendicular

    pos, tan = data.pos, data.tan / np.linalg.norm(data.tan, axis=1, keepdims=True)
    u = parallel_frame(pos, tan, perpendicular(tan[0]))
    v = np.cross(tan, u)
    radius = BAND * extent * data.rho / np.max(data.rho)
    phi = np.linspace(0.0, 2 * math.pi, TUBE_SIDES + 1)
    ring = np.cos(phi)[None, :, None] * u[:, None, :] + np.sin(phi)[None, :, None] * v[:, None, :]
    surface = pos[:, None, :] + radius[:, None, None] * ring
    ax.plot_surface(surface[..., 0], surface[..., 1], surface[..., 2], color="#6f8fbf", shade=True,
                    linewidth=0, antialiased=False, rcount=len(pos), ccount=TUBE_SIDES + 1)


# ----------------------------------------------------------------------------- panels along s
def _panels(fig, cell, data: _Data) -> None:
    sol = data.sol
    grid = cell.subgridspec(3, 1, hspace=0.45)
    planar = data.layout.in_plane
    rows = [(data.rho, "ϱ(s) [stiffness]"), (data.kappa, data.layout.curvature_label),
            (data.lam, "Λ(s) [stiffness/length²]")]
    for row, (values, label) in enumerate(rows):
        ax = fig.add_subplot(grid[row], label=("rho", "kappa", "Lambda")[row])
        # pendulum theorem: for constant ϱ, Λ is constant; any spread is the discretisation's
        shown, note = _rounded(values, data, row > 0, constant=row == 2 and not data.varies)
        ax.plot(data.s, shown, lw=1.3, color=CURVE_COLOUR)
        if row == 1 and planar and len(_inflections(sol, data)):
            ax.axhline(0.0, color="#c0392b", lw=0.8, ls="--")
        if note:
            ax.text(0.02, 0.9, note, transform=ax.transAxes, fontsize=8, va="top")
        ax.set_ylabel(label, fontsize=9)
        ax.grid(alpha=0.3)
        ax.ticklabel_format(useOffset=False)
        ax.set_xlim(data.s[0], data.s[-1])
        if row == 2:
            ax.set_xlabel("arc length s [length]")


def _rounded(values: np.ndarray, data: _Data, derived: bool, constant: bool = False) -> tuple[np.ndarray, str]:
    """``values`` to plot: a field constant to within the solution's accuracy (its spread below accuracy ×
    scale, scale = max |value|) is drawn as its rounded constant value, with a note, so rounding noise does
    not become a wiggle on a magnified axis. ``derived``: a field read off derivatives (κ, Λ); others (ϱ)
    only when exactly constant. ``constant``: known to be constant; rounded to its spread."""
    scale = max(float(np.max(np.abs(values))), 1e-300)
    spread = float(np.ptp(values))
    quantum = 10.0 ** math.ceil(math.log10(max(data.accuracy * scale, spread if constant else 0.0, 1e-300)))
    if spread == 0.0 or constant or (derived and spread <= 10 * quantum):
        value = round(float(np.mean(values)) / quantum) * quantum
        digits = max(0, -int(math.floor(math.log10(quantum)))) if quantum < 1 else 0
        if value == 0.0:  # κ ≡ 0 of a straight segment: its quantum is ~1e-308
            text = "0"
        elif not 1e-4 <= abs(value) < 1e6:  # fixed point would print dozens of zeros or rounding digits
            figures = max(0, int(math.floor(math.log10(abs(value)))) - int(round(math.log10(quantum))))
            text = f"{value:.{figures}e}"
        else:
            text = f"{value:.{digits}f}"
        note = f"constant: {text}" + (f" (± {quantum:.0e})" if spread else "")
        return np.full_like(values, value), note
    return values, ""


def contact_sheet(solutions: list[Solution], titles: list[str], name: str = ""):
    """A grid of the curves of ``solutions`` (2-D: x, y; 3-D: the (x, y) projection), each on its own equal-aspect
    axes titled with ``titles[k]`` (e.g. B and the stability index), the start point marked; at most four
    columns. Returns the matplotlib Figure (Agg canvas; :func:`png` renders it)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    n = max(len(solutions), 1)
    cols = min(4, n)
    rows = -(-n // cols)
    fig = Figure(figsize=(3.4 * cols, 3.2 * rows + 0.6))
    FigureCanvasAgg(fig)
    for k, (sol, title) in enumerate(zip(solutions, titles)):
        ax = fig.add_subplot(rows, cols, k + 1)
        pts = np.asarray(sol.position, dtype=float)
        ax.plot(pts[:, 0], pts[:, 1], color="C0" if sol.status == "solved" else "red", lw=1.8)
        ax.plot(pts[0, 0], pts[0, 1], "o", color="black", ms=4)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(title, fontsize=9)
        ax.tick_params(labelsize=7)
    if not solutions:
        ax = fig.add_subplot(1, 1, 1)
        ax.text(0.5, 0.5, "no certified curve found", ha="center", va="center", color="red")
        ax.set_axis_off()
    fig.suptitle(f"{name}: {len(solutions)} distinct curve{'s' if len(solutions) != 1 else ''}", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig
