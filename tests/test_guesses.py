"""The open-curve `arc` guess: it leaves along the prescribed start tangent, arrives along the prescribed end
tangent and meets the chord; the end-angle branch (total turning) it imposes, and `ends.end.turning`."""

import json
import math

import numpy as np
import pytest

import ocp_elastica as oe
from conftest import PROBLEMS, problem
from ocp_elastica.cli import main
from ocp_elastica.guesses import planar_guess, spatial_guess
from ocp_elastica.stiffness import make_profile

R3 = math.sqrt(3) / 2


def _open(dimension: int) -> list[str]:
    return sorted(p.stem for p in PROBLEMS.glob("*.toml")
                  if not (q := oe.load_problem(p)).closed and q.dimension == dimension and q.initial["shape"] == "arc")


# the shipped open planar problems and clamped variants whose tangents are not along the chord
VARIANTS = {
    "strip ±60°": ("clamped_gaussian_bump", {"ends__start": {"position": [0.0, 0.0], "tangent": [0.5, R3]},
                                             "ends__end": {"position": [0.6, 0.0], "tangent": [0.5, -R3]}}),
    "strip up, down": ("clamped_gaussian_bump", {"ends__start": {"position": [0.0, 0.0], "tangent": [0.0, 1.0]},
                                                 "ends__end": {"position": [0.6, 0.0], "tangent": [0.0, -1.0]}}),
    "strip 120°, −120°": ("clamped_gaussian_bump", {
        "ends__start": {"position": [0.0, 0.0], "tangent": [-0.5, R3]},
        "ends__end": {"position": [0.6, 0.0], "tangent": [-0.5, -R3]}}),
    "strip 120°, −60°": ("clamped_gaussian_bump", {
        "ends__start": {"position": [0.0, 0.0], "tangent": [-0.5, R3]},
        "ends__end": {"position": [0.6, 0.0], "tangent": [0.5, -R3]}}),
    "strip 120°, 120°": ("clamped_gaussian_bump", {
        "ends__start": {"position": [0.0, 0.0], "tangent": [-0.5, R3]},
        "ends__end": {"position": [0.6, 0.0], "tangent": [-0.5, R3]}}),
    "sinusoid clamped up, down": ("sinusoid_open_pinned_clamped",
                                  {"ends__end": {"position": [1.2, 0.0], "tangent": [0.0, -1.0]}}),
    "free end, two tangents": ("sinusoid_open_pinned_clamped",
                               {"ends__end": {"tangent": [1.0, 0.0]}}),
}


def _cases():
    return [(name, problem(name)) for name in _open(2)] + [(k, problem(b, **c)) for k, (b, c) in VARIANTS.items()]


@pytest.mark.parametrize("name, prob", _cases(), ids=[c[0] for c in _cases()])
def test_planar_arc_guess_honours_tangents_and_ends(name, prob):
    g = planar_guess(prob, make_profile(prob.stiffness, False))
    start, end = prob.ends["start"], prob.ends["end"]
    L = prob.length
    for index, e in ((0, start), (-1, end)):
        if e["tangent"] is not None:
            direction = np.array([math.cos(g.theta[index]), math.sin(g.theta[index])])
            assert np.abs(direction - e["tangent"]).max() < 1e-12, (name, index)
        if e["position"] is not None:
            # chord by Newton on the same trapezoidal rule; the tangent-free circular arc to its rule's error
            tol = 1e-12 if start["tangent"] or end["tangent"] else 1e-6
            assert np.abs(g.position[index] - e["position"]).max() < tol * L, (name, index)
    # the stored curvature is the derivative of the angle
    assert np.abs(np.trapezoid(g.curvature, g.s) - (g.theta[-1] - g.theta[0])) < 1e-6


@pytest.mark.parametrize("name", _open(3) + ["strip as a space curve"])
def test_spatial_arc_guess_honours_tangents_and_ends(name):
    # 3-D has no turning classes, but the arc must leave and arrive along the prescribed tangents too
    if name == "strip as a space curve":
        flat = problem("clamped_gaussian_bump").to_dict()
        flat["curve"]["dimension"] = 3
        flat["ends"] = {w: {k: v + [0.0] for k, v in e.items()} for w, e in flat["ends"].items()}
        prob = oe.problem_from_dict(flat)
    else:
        prob = problem(name)
    g = spatial_guess(prob, make_profile(prob.stiffness, False))
    for index, e in ((0, prob.ends["start"]), (-1, prob.ends["end"])):
        if e["tangent"] is not None:
            assert np.abs(g.tangent[index] - e["tangent"]).max() < 1e-12, (name, index)
    assert np.abs(g.position[-1] - prob.ends["end"]["position"]).max() < 1e-12 * prob.length
    assert np.abs(np.linalg.norm(g.tangent, axis=1) - 1).max() < 1e-12


def _turning(sol) -> float:
    t = np.asarray(sol.tangent)
    theta = np.unwrap(np.arctan2(t[:, 1], t[:, 0]))
    return (theta[-1] - theta[0]) / (2 * math.pi)


@pytest.mark.parametrize("name", ["strip ±60°", "strip 120°, −120°", "strip 120°, −60°", "strip 120°, 120°",
                                  "sinusoid clamped up, down"])
def test_default_guess_reaches_the_least_energy_turning_class(name):
    # independent truth: the other turning classes, imposed through ends.end.turning, all have higher energy,
    # and the straight-line guess (no bulge to get wrong) reaches the same curve
    base, changes = VARIANTS[name]
    sol = oe.solve(problem(base, **changes))
    assert sol.status == "solved"
    assert sol.ends_turning == pytest.approx(_turning(sol), abs=1e-9)
    line = oe.solve(problem(base, initial__shape="line", **changes))
    assert line.status == "solved" and sol.energy == pytest.approx(line.energy, rel=1e-9)
    for other in (sol.ends_turning - 1, sol.ends_turning + 1):
        end = {**changes.get("ends__end", problem(base).ends["end"]), "turning": other}
        forced = oe.solve(problem(base, **{**changes, "ends__end": end}))
        assert forced.status == "solved"
        assert forced.ends_turning == pytest.approx(other, abs=1e-12)
        assert _turning(forced) == pytest.approx(other, abs=1e-9)
        assert forced.energy > 1.5 * sol.energy


def test_strip_at_60_degrees_is_the_arch():
    # the ±60° clamped strip (issue 15): the old guess left the wrong way and certified a W of 5.5× the energy;
    # the arch stays above the chord with a single crest
    base, changes = VARIANTS["strip ±60°"]
    sol = oe.solve(problem(base, **changes))
    y = np.asarray(sol.position)[:, 1]
    assert sol.status == "solved" and sol.ends_turning == pytest.approx(-1 / 3, abs=1e-12)
    assert np.all(y[1:-1] > 0)  # an arch above the chord, leaving upwards at 60°
    assert np.count_nonzero(np.diff(np.sign(np.diff(y)))) == 1  # one crest: not a W


def test_turning_in_json_and_summary(tmp_path, capsys):
    text = (PROBLEMS / "clamped_gaussian_bump.toml").read_text().replace(
        "end = { position = [0.6, 0.0], tangent = [1.0, 0.0] }",
        "end = { position = [0.6, 0.0], tangent = [1.0, 0.0], turning = -1 }")
    path = tmp_path / "strip.toml"
    path.write_text(text)
    assert main(["solve", str(path), "-o", str(tmp_path / "o"), "--no-plot"]) == 0
    out = capsys.readouterr().out
    assert "end turning      -1 turns imposed" in out and "ends.end.turning" in out
    data = json.loads((tmp_path / "o" / "strip.json").read_text())
    assert data["ends_turning"] == pytest.approx(-1.0, abs=1e-12)
    assert data["problem"]["ends"]["end"]["turning"] == -1
    assert oe.problem_from_dict(data["problem"]).ends["end"]["turning"] == -1  # validates back
    t = np.asarray(data["tangent"])
    theta = np.unwrap(np.arctan2(t[:, 1], t[:, 0]))
    assert (theta[-1] - theta[0]) / (2 * math.pi) == pytest.approx(-1.0, abs=1e-9)
    # the default: the branch from the guess, said so
    assert main(["solve", str(PROBLEMS / "clamped_gaussian_bump.toml"), "-o", str(tmp_path / "d"), "--no-plot"]) == 0
    assert "end turning      0 turns imposed" in capsys.readouterr().out
    assert json.loads((tmp_path / "d" / "clamped_gaussian_bump.json").read_text())["ends_turning"] == 0.0
    # no branch without two tangents
    assert main(["solve", str(PROBLEMS / "pinned_pinned.toml"), "-o", str(tmp_path / "p"), "--no-plot"]) == 0
    assert "end turning" not in capsys.readouterr().out
    assert json.loads((tmp_path / "p" / "pinned_pinned.json").read_text())["ends_turning"] is None


BAD_TURNING = [
    ("not whole turns", "tangent = [1.0, 0.0], turning = 0.25", "0 + k"),
    ("no end tangent", "turning = 1", "needs ends.start.tangent and ends.end.tangent"),
    ("huge", "tangent = [1.0, 0.0], turning = 1e9", "at most"),
    ("not a number", "tangent = [1.0, 0.0], turning = \"one\"", "expected a number"),
]


@pytest.mark.parametrize("name, end, words", BAD_TURNING, ids=[b[0] for b in BAD_TURNING])
def test_bad_turning_is_an_input_error(name, end, words, tmp_path, capsys):
    text = (PROBLEMS / "clamped_gaussian_bump.toml").read_text().replace(
        "end = { position = [0.6, 0.0], tangent = [1.0, 0.0] }", f"end = {{ position = [0.6, 0.0], {end} }}")
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["solve", str(path), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "ends.end.turning" in err and words in err and "Traceback" not in err, err
    assert not (tmp_path / "o").exists()


def test_turning_on_a_space_curve_is_an_input_error(tmp_path, capsys):
    text = (PROBLEMS / "rod3d_clamped_clamped.toml").read_text().replace(
        "tangent = [0.0, 0.0, 1.0] }", "tangent = [0.0, 0.0, 1.0], turning = 0 }")
    path = tmp_path / "bad3d.toml"
    path.write_text(text)
    assert main(["solve", str(path), "-o", str(tmp_path / "o")]) == 2
    assert "only for planar curves" in capsys.readouterr().err


def test_resolve_with_another_turning_matches_a_fresh_build():
    base, changes = VARIANTS["strip ±60°"]
    solver = oe.Solver(problem(base, **changes))
    first = solver.solve()
    end = {**changes["ends__end"], "turning": 2 / 3}
    again = solver.solve(ends__end=end)
    fresh = oe.Solver(problem(base, **{**changes, "ends__end": end})).solve()
    assert first.ends_turning == pytest.approx(-1 / 3, abs=1e-12)
    assert again.solver["reused_build"] and again.ends_turning == pytest.approx(2 / 3, abs=1e-12)
    assert again.status == fresh.status == "solved"
    assert _turning(again) == pytest.approx(2 / 3, abs=1e-9)
    assert again.energy == pytest.approx(fresh.energy, rel=1e-9)


def test_torus_knot_guess_takes_its_perturbation():
    # `perturbation` of the torus_knot guess was validated and then ignored; it tilts the tangent toward e₃ by
    # ψ(s) = perturbation·sin(2π(p + q)s/L), so the knot's unit tangent turns by exactly |ψ| (the tilt is ⊥ T)
    knot = problem("holonomy_torus_knot")
    assert knot.initial["shape"] == "torus_knot"
    flat = spatial_guess(knot.replace(initial__perturbation=0.0), make_profile(knot.stiffness, False))
    tilted = spatial_guess(knot.replace(initial__perturbation=0.3), make_profile(knot.stiffness, False))
    assert np.abs(np.linalg.norm(tilted.tangent, axis=1) - 1).max() < 1e-12
    sigma = np.linspace(0.0, 1.0, len(flat.tangent))
    psi = 0.3 * np.abs(np.sin(2 * np.pi * (knot.initial["p"] + knot.initial["q"]) * sigma))
    turned = np.arccos(np.clip(np.sum(flat.tangent * tilted.tangent, axis=1), -1, 1))
    assert np.abs(turned - psi).max() < 1e-9 and psi.max() > 0.29


@pytest.mark.parametrize("name, shape, offered", [
    ("paper_planar_3fold_k1", "line", "circle, figure_eight, shooting or file"),
    ("holonomy_circle_constant", "arc", "circle, figure_eight, torus_knot, shooting or file"),
    ("pinned_pinned", "circle", "arc, line, shooting or file"),
    ("rod3d_free_tangent", "figure_eight", "arc, line, helix, shooting or file"),
])
def test_a_shape_of_the_other_closedness_offers_the_shapes_of_this_dimension(name, shape, offered, tmp_problem):
    # a planar file was offered torus_knot (then refused as a space curve), a space curve not offered helix
    text = (PROBLEMS / f"{name}.toml").read_text().split("[initial]")[0] + f'[initial]\nshape = "{shape}"\n'
    with pytest.raises(oe.ProblemError, match="initial.shape") as info:
        oe.load_problem(tmp_problem(text))
    assert str(info.value).endswith(f"use {offered}"), str(info.value)


@pytest.mark.parametrize("pitch, advance", [(None, 0.5), (0.0, 0.5), (0.1, 0.2), (-0.1, -0.2), (5.0, 1.0)])
def test_helix_guess_advances_along_the_chord_by_turns_times_pitch(pitch, advance):
    """The helix's end point is the start plus turns·pitch along the chord (absent or 0: the chord itself;
    negative: against it; more than L: capped at L, a straight line), on its cylinder about the chord."""
    flat = problem("rod3d_clamped_clamped").to_dict()
    flat["ends"] = {"start": {"position": [0.0, 0.0, 0.0]}, "end": {"position": [0.5, 0.0, 0.0]}}
    flat["stiffness"] = {"profile": "constant", "value": 1.0}
    flat["initial"] = {"shape": "helix", "turns": 2} | ({} if pitch is None else {"pitch": pitch})
    prob = oe.problem_from_dict(flat)
    g = spatial_guess(prob, make_profile(prob.stiffness, False))
    assert np.abs(g.position[-1] - [advance, 0.0, 0.0]).max() < 1e-9
    assert np.abs(g.tangent[:, 0] - advance / prob.length).max() < 1e-12  # constant climb along the chord


@pytest.mark.parametrize("pitch", [None, 0.2, -0.1])
def test_a_helix_of_negative_turns_is_the_mirror_image_of_the_positive_one(pitch):
    """turns = −n: the left-handed helix, the right-handed one of n turns reflected in the plane of the chord and
    the start tangent (the component along chord × that tangent negated), with the same advance along the chord."""
    flat = problem("rod3d_twisted_ends").to_dict()
    del flat["curve"]["holonomy"]
    flat["ends"] = {"start": {"position": [0.0, 0.0, 0.0], "tangent": [0.6, 0.8, 0.0]},
                    "end": {"position": [0.5, 0.0, 0.0]}}
    guesses = []
    for turns in (2, -2):
        flat["initial"] = {"shape": "helix", "turns": turns} | ({} if pitch is None else {"pitch": pitch})
        prob = oe.problem_from_dict(flat)
        guesses.append(spatial_guess(prob, make_profile(prob.stiffness, False)))
    right, left = guesses
    mirror = np.diag([1.0, 1.0, -1.0])  # chord e₁, start tangent's side e₂: the plane z = 0
    assert np.abs(left.position - right.position @ mirror).max() < 1e-12
    assert np.abs(left.tangent - right.tangent @ mirror).max() < 1e-12
    assert np.ptp(right.position[:, 2]) > 1e-2 * prob.length  # a real helix, not a plane curve


def test_the_mirrored_twisted_rod_is_reached_from_the_left_handed_helix():
    # the mirror image of rod3d_twisted_ends (holonomy 2π − 1.2) was not_converged from the right-handed helix
    right = oe.solve(problem("rod3d_twisted_ends"))
    left = oe.solve(problem("rod3d_twisted_ends", curve__holonomy=2 * math.pi - 1.2, initial__turns=-1))
    assert right.status == left.status == "solved"
    assert left.energy == pytest.approx(right.energy, rel=1e-10)
    assert left.holonomy == pytest.approx(2 * math.pi - 1.2, abs=1e-9)


def test_circle_guess_turns_default_to_the_turning_number_and_to_one_for_zero():
    for k, turns in ((-2, -2), (3, 3), (0, 1)):
        prob = problem("figure_eight", curve__turning_number=k, initial__shape="circle")
        assert prob.initial["turns"] == turns
        g = planar_guess(prob, make_profile(prob.stiffness, True))
        assert (g.theta[-1] - g.theta[0]) / (2 * math.pi) == pytest.approx(turns, abs=1e-12)
        assert np.abs(g.position[-1] - g.position[0]).max() < 1e-9 * prob.length


@pytest.mark.parametrize("dimension", [2, 3])
def test_arc_guess_between_coincident_pinned_ends_is_the_full_circle_through_them(dimension):
    """End gap 0 without tangents: the circular arc over the chord is the full circle, through both end
    positions as the README says (it was the circle less 1e-3 rad: 1.6e-4·L short of the end)."""
    flat = problem("pinned_pinned").to_dict()
    zero = [0.0] * dimension
    flat["curve"]["dimension"] = dimension
    flat["ends"] = {"start": {"position": zero}, "end": {"position": zero}}
    prob = oe.problem_from_dict(flat)
    g = (planar_guess if dimension == 2 else spatial_guess)(prob, make_profile(prob.stiffness, False))
    assert np.abs(g.position[-1] - g.position[0]).max() < 1e-12 * prob.length
    centre = g.position[:-1].mean(axis=0)  # the last sample repeats the first
    assert np.linalg.norm(g.position - centre, axis=1) == pytest.approx(prob.length / (2 * math.pi), rel=1e-5)
