"""Figures: what is drawn and where, read back from the matplotlib objects (and one PNG from disk)."""

import numpy as np
import pytest

import ocp_elastica as oe
from conftest import problem
from ocp_elastica.plotting import figure, plot_solution


@pytest.fixture(scope="module")
def sols():
    names = {"figure_eight": {}, "paper_planar_3fold_k1": {}, "clamped_gaussian_bump": {},
             "holonomy_circle_constant": {}, "paper_3d_right_stationary": {}}
    return {name: oe.solve(problem(name, **changes)) for name, changes in names.items()}


def _axes(fig) -> dict:
    return {ax.get_label(): ax for ax in fig.axes}


def _overlap(a, b) -> bool:
    return not (a.x1 <= b.x0 or b.x1 <= a.x0 or a.y1 <= b.y0 or b.y1 <= a.y0)


def _labelled(ax, label):
    return [line for line in ax.get_lines() if line.get_label() == label]


def test_planar_curve_panel(sols):
    sol = sols["figure_eight"]
    fig = figure(sol)
    fig.canvas.draw()
    ax = _axes(fig)
    curve = ax["curve"]
    assert curve.get_xlabel() == "x [length]" and curve.get_ylabel() == "y [length]"
    assert curve.get_aspect() == 1.0
    start = _labelled(curve, "start γ(0)")[0]
    assert np.allclose(np.ravel(start.get_xydata()), sol.position[0])
    assert len(curve.texts) == 1 and curve.texts[0].arrow_patch is not None  # the direction T(0)
    # legend outside the curve, no colour bar for a constant ϱ
    assert fig.legends and not curve.get_legend()
    renderer = fig.canvas.get_renderer()
    assert not _overlap(fig.legends[0].get_window_extent(renderer), curve.get_window_extent(renderer))
    assert "colour bar" not in ax
    # the figure-eight has two inflection points: the line and the points are drawn
    assert _labelled(curve, "inflection line ⟨Ja, x⟩ = c")
    points = _labelled(curve, "inflection points (κ = 0)")[0].get_xydata()
    assert len(points) == 2
    assert np.allclose(points, sol.connections["inflection_points"]["position"])


@pytest.mark.parametrize("name", ["figure_eight", "clamped_gaussian_bump", "paper_planar_3fold_k1"])
def test_curve_fills_its_panel(sols, name):
    # the (infinite) inflection line must not widen the limits: they enclose the curve with a margin only
    sol = sols[name]
    fig = figure(sol)
    fig.canvas.draw()
    curve = _axes(fig)["curve"]
    pos = np.asarray(sol.position)
    extent = np.max(np.ptp(pos, axis=0))
    (x0, x1), (y0, y1) = curve.get_xlim(), curve.get_ylim()
    assert x0 <= pos[:, 0].min() and x1 >= pos[:, 0].max() and y0 <= pos[:, 1].min() and y1 >= pos[:, 1].max()
    assert max(x1 - x0, y1 - y0) < 1.6 * extent


def test_no_inflection_line_on_convex_loops_and_colour_only_when_rho_varies(sols):
    sol = sols["paper_planar_3fold_k1"]
    fig = figure(sol)
    ax = _axes(fig)
    assert not _labelled(ax["curve"], "inflection line ⟨Ja, x⟩ = c")
    assert not _labelled(ax["curve"], "inflection points (κ = 0)")
    assert "colour bar" in ax  # ϱ varies


def test_lambda_panel_without_offset_noise(sols):
    sol = sols["figure_eight"]  # constant ϱ: Λ is constant (pendulum theorem) up to rounding
    lam = np.asarray(sol.multipliers["Lambda"])
    assert 0 < np.ptp(lam) < 1e-5 * np.max(np.abs(lam))  # there is noise to hide
    fig = figure(sol)
    fig.canvas.draw()
    panel = _axes(fig)["Lambda"]
    shown = panel.get_lines()[0].get_ydata()
    assert np.ptp(shown) == 0 and abs(shown[0] - np.mean(lam)) < 1e-4 * abs(np.mean(lam))
    assert panel.yaxis.get_major_formatter().get_offset() == ""
    assert any("constant" in t.get_text() for t in panel.texts)
    # a varying Λ is drawn as it is
    varying = sols["clamped_gaussian_bump"]
    shown = _axes(figure(varying))["Lambda"].get_lines()[0].get_ydata()
    assert np.array_equal(shown, varying.multipliers["Lambda"])


def test_phase_portrait_is_theta_against_the_moment(sols):
    sol = sols["clamped_gaussian_bump"]
    ax = _axes(figure(sol))["phase portrait"]
    tan = np.asarray(sol.tangent)
    theta = np.unwrap(np.arctan2(tan[:, 1], tan[:, 0]))
    moment = np.asarray(sol.stiffness) * np.asarray(sol.curvature)
    segments = ax.collections[0].get_segments()  # coloured by ϱ (it varies)
    xy = np.vstack([segments[0][0]] + [seg[1] for seg in segments])
    assert np.allclose(xy[:, 0], theta) and np.allclose(xy[:, 1], moment)
    assert "θ" in ax.get_xlabel() and "ϱθ′" in ax.get_ylabel()


def test_spatial_views(sols):
    sol = sols["holonomy_circle_constant"]
    fig = figure(sol)
    fig.canvas.draw()
    ax = _axes(fig)
    assert {"perspective", "view xy", "view xz", "view yz"} <= set(ax)
    assert ax["perspective"].name == "3d"
    widths = set()
    pos = np.asarray(sol.position)
    for name, (i, j) in (("view xy", (0, 1)), ("view xz", (0, 2)), ("view yz", (1, 2))):
        view = ax[name]
        assert view.get_aspect() == 1.0
        widths.add(round(np.diff(view.get_xlim())[0], 12))
        widths.add(round(np.diff(view.get_ylim())[0], 12))
        drawn = np.vstack([seg[0] for seg in view.collections[0].get_segments()])
        assert np.allclose(drawn, pos[:-1][:, [i, j]])  # the projection of the curve
        assert "[length]" in view.get_xlabel() and "[length]" in view.get_ylabel()
    assert len(widths) == 1  # one scale in every view: the curve's bounding cube
    # the curve is not planar: each projection spans a substantial area
    for i, j in ((0, 1), (0, 2), (1, 2)):
        assert min(np.ptp(pos[:, i]), np.ptp(pos[:, j])) > 0.2 * np.max(np.ptp(pos, axis=0))
    assert "colour bar" not in ax  # constant ϱ
    assert "colour bar" in _axes(figure(sols["paper_3d_right_stationary"]))


def test_paper_style_band_width_follows_rho(sols):
    from matplotlib.collections import PolyCollection

    sol = sols["paper_planar_3fold_k1"]
    ax = _axes(figure(sol, style="paper"))["curve"]
    quads = [c for c in ax.collections if isinstance(c, PolyCollection)][0].get_paths()
    widths = np.array([np.linalg.norm(p.vertices[0] - p.vertices[3]) for p in quads])  # 2w at each sample
    rho = np.asarray(sol.stiffness)[:-1]
    assert np.allclose(widths / widths.max(), rho / rho.max(), rtol=1e-9)
    # the band is one colour, the phase portrait coloured by ϱ: its colour bar is drawn (it was left out)
    assert "colour bar" in _axes(figure(sol, style="paper"))
    assert "colour bar" not in _axes(figure(sols["figure_eight"], style="paper"))  # constant ϱ: one colour
    ax3 = _axes(figure(sols["paper_3d_right_stationary"], style="paper"))["perspective"]
    assert ax3.collections  # the tube surface
    with pytest.raises(ValueError, match="style"):
        figure(sol, style="fancy")


def test_png_written(tmp_path, sols):
    from matplotlib.image import imread

    path = plot_solution(sols["figure_eight"], tmp_path / "f.png")
    img = imread(path)
    assert img.shape[0] > 500 and img.shape[1] > 1000
    assert not list(tmp_path.glob(".*tmp*"))


def test_style_through_the_cli_and_the_file(tmp_path, tmp_problem, capsys):
    import json

    from matplotlib.image import imread

    from conftest import PROBLEMS
    from ocp_elastica.cli import main

    src = PROBLEMS / "pinned_pinned.toml"
    assert main(["solve", str(src), "-o", str(tmp_path), "--style", "paper", "-q"]) == 0
    data = json.loads((tmp_path / "pinned_pinned.json").read_text())
    assert data["problem"]["output"]["style"] == "paper"
    assert imread(tmp_path / "pinned_pinned.png").shape[1] > 1000
    bad = tmp_problem(src.read_text() + '\n[output]\nstyle = "fancy"\n', "bad.toml")
    assert main(["solve", str(bad), "-o", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert "output.style" in err and "standard, paper" in err and not (tmp_path / "bad").exists()


def test_unsolved_title_is_red(sols):
    import dataclasses

    sol = dataclasses.replace(sols["figure_eight"], status="not_converged")
    fig = figure(sol)
    assert "NOT CONVERGED" in fig._suptitle.get_text() and fig._suptitle.get_color() == "red"


def test_saved_solution_round_trips_and_old_files_still_plot(sols, tmp_path):
    import dataclasses

    sol = sols["figure_eight"]
    again = oe.Solution.load(sol.save(tmp_path / "f.json"))
    assert again.connections == sol.connections and again.residuals == sol.residuals
    old = dataclasses.replace(again, connections=None)  # a file written before the field existed
    points = _labelled(_axes(figure(old))["curve"], "inflection points (κ = 0)")[0].get_xydata()
    spacing = sol.length / (len(sol.s) - 1)
    assert np.max(np.abs(points - np.asarray(sol.connections["inflection_points"]["position"]))) < spacing


@pytest.mark.parametrize("name", ["figure_eight", "clamped_gaussian_bump"])
def test_the_inflection_line_passes_through_the_inflection_points(sols, name):
    # Hafner: the inflection points lie on ⟨Ja, x⟩ = c; the drawn line must be that line (to the solve's accuracy)
    sol = sols[name]
    curve = _axes(figure(sol))["curve"]
    line = _labelled(curve, "inflection line ⟨Ja, x⟩ = c")[0]
    p1, p2 = np.asarray(line._xy1, dtype=float), np.asarray(line._xy2, dtype=float)
    direction = (p2 - p1) / np.linalg.norm(p2 - p1)
    points = np.asarray(sol.connections["inflection_points"]["position"])
    off = points - p1
    distance = np.abs(off[:, 0] * direction[1] - off[:, 1] * direction[0])
    assert len(points) >= 1 and np.max(distance) < 1e-6 * sol.length


@pytest.mark.parametrize("value", [1e50, 1e-50])
def test_constant_notes_at_extreme_stiffness_are_readable(value):
    """ϱ ≡ 1e±50 (the allowed range): the notes give the significant digits, not 51 digits of which the last
    35 are the double's binary expansion (1e50 printed "100000000000000007629769841091887003294964970946560")
    nor 50 leading zeros."""
    sol = oe.solve(problem("pinned_pinned", stiffness__value=value))
    panels = _axes(figure(sol))
    rho_text = panels["rho"].texts[0].get_text()
    lam_text = panels["Lambda"].texts[0].get_text()
    exponent = f"e{int(np.log10(value)):+03d}"
    assert rho_text.startswith("constant: 1.0") and rho_text.endswith(exponent) and len(rho_text) < 30
    assert lam_text.startswith("constant: -9.5867") and len(lam_text) < 45  # Λ ≈ −0.95867·ϱ/L²
    assert "0000000000" not in rho_text + lam_text


def test_straight_segment_notes_say_zero():
    """End gap exactly L (the straight segment, B = 0): κ ≡ 0 and Λ ≡ 0 are noted "constant: 0", not with
    the 308 decimals of a quantum scaled by max |κ| = 0."""
    sol = oe.solve(problem("pinned_pinned", ends__end__position=[1.0, 0.0]))
    assert sol.status == "solved" and sol.energy == 0.0
    panels = _axes(figure(sol))
    assert [t.get_text() for t in panels["kappa"].texts] == ["constant: 0"]
    assert [t.get_text() for t in panels["Lambda"].texts] == ["constant: 0"]
