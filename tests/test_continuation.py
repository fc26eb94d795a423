"""Continuation of families (ocp_elastica.continuation and `ocp-elastica continue`) against closed forms: the
pinned–pinned elastica along its end gap, the constant-moment family of the paper's 3-fold example along the
stiffness amplitude, a fold of a clamped strip with an off-centre stiffness bump against its stability index;
the command's outputs, Ctrl-C and bad input."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

import ocp_elastica as oe
from conftest import bump_strip, bump_strip_file
from ocp_elastica.cli import main
from ocp_elastica.continuation import ContinuationError, check, continue_branch, parameter
from ocp_elastica.problem import load_problem

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"
PINNED = PROBLEMS / "pinned_pinned.toml"
THREEFOLD = PROBLEMS / "paper_planar_3fold_k1.toml"


def pinned_energy(gap: float, length: float = 1.0, rho: float = 1.0) -> float:
    """B of the first pinned–pinned mode (NOTES.md): 2E(m)/K(m) − 1 = g/L, L·B = 8ϱK(E − (1 − m)K)."""
    m = brentq(lambda m: 2 * ellipe(m) / ellipk(m) - 1 - gap / length, 1e-14, 1 - 1e-14, xtol=1e-15)
    K, E = ellipk(m), ellipe(m)
    return 8 * rho * K * (E - (1 - m) * K) / length


def test_pinned_pinned_branch_matches_the_elliptic_closed_form_at_every_point():
    problem = load_problem(PINNED).replace(ends__end__position=[0.95, 0.0])
    branch = continue_branch(problem, "ends.end.position[0]", 0.05, steps=8, stability=False)
    tol = problem.solver["tol"]
    assert branch.reached and branch.ok, branch.reason
    gaps = np.array([p.parameter for p in branch.points])
    assert gaps[0] == 0.95 and gaps[-1] == pytest.approx(0.05, abs=1e-14) and len(gaps) >= 9
    assert np.all(np.diff(gaps) < 0)  # no fold on the first mode: the gap decreases monotonically
    for p in branch.points:
        exact = pinned_energy(p.parameter)
        # the energy converges as h^(2d): the accepted points carry the start's mesh, certified to tol
        assert abs(p.energy - exact) <= tol * exact, (p.parameter, p.energy, exact)
        assert p.status == "solved" and p.solution.certificate["passed"]
    assert not branch.events


def test_steep_steps_are_corrected_at_fixed_parameter_by_newton_and_stay_on_the_branch(monkeypatch):
    """Where |dλ/ds| ≥ NATURAL (the pinned–pinned branch: 0.42–0.51) a step is corrected by the Solver's Newton
    at λ_pred, not by the bordered corrector (which stays for folds): no bordered corrector runs, and every
    point is the closed form's."""
    from ocp_elastica import continuation, corrector

    calls = []
    bordered = corrector._Bordered.correct
    monkeypatch.setattr(corrector._Bordered, "correct", lambda self, *a: calls.append(a[1]) or bordered(self, *a))
    problem = load_problem(PINNED).replace(ends__end__position=[0.95, 0.0])
    branch = continue_branch(problem, "ends.end.position[0]", 0.5, steps=5, stability=False)
    tol = problem.solver["tol"]
    assert branch.reached and branch.ok, branch.reason
    assert calls == [] and len(branch.points) >= 6
    assert all(abs(p.slope) >= continuation.NATURAL for p in branch.points)
    assert all(p.newton >= 1 for p in branch.points[1:])  # each step's Newton iterations from the predictor
    for p in branch.points:
        exact = pinned_energy(p.parameter)
        assert abs(p.energy - exact) <= tol * exact, (p.parameter, p.energy, exact)


def test_three_fold_constant_moment_family_from_the_circle_matches_c_and_B_at_every_point():
    problem = load_problem(THREEFOLD).replace(stiffness__amplitude=0.0)
    branch = continue_branch(problem, "stiffness.amplitude", 1.0, steps=5, stability=False)
    tol = problem.solver["tol"]
    assert branch.reached and branch.ok, branch.reason
    assert len(branch.points) >= 6
    for p in branch.points:
        A = p.parameter
        inverse = 6 * math.pi / math.sqrt(1.5 ** 2 - A ** 2)  # ∫₀ᴸ ϱ⁻¹ ds over three periods of A sin(s + ξ) + 1.5
        c = 2 * math.pi / inverse
        B = 0.5 * c ** 2 * inverse
        assert abs(p.solution.multipliers["c"] - c) <= tol * c, A
        assert abs(p.energy - B) <= tol * B, A
        assert np.max(np.abs(p.solution.multipliers["a"])) <= tol  # the constant-moment curve: a = 0
    amplitudes = [p.parameter for p in branch.points]
    assert amplitudes[0] == 0.0 and amplitudes[-1] == pytest.approx(1.0, abs=1e-14)




def test_fold_in_the_end_height_agrees_with_the_index_change():
    branch = continue_branch(bump_strip(0.5), "ends.end.position[1]", 0.79, steps=4, max_points=8)
    folds = [e for e in branch.events if e.kind == "fold"]
    assert len(folds) == 1, [e.to_dict() for e in branch.events]
    fold = folds[0]
    assert (fold.index_before, fold.index_after) == (0, 1)
    before, after = branch.points[fold.between[0]], branch.points[fold.between[1]]
    assert before.index == 0 and after.index == 1 and before.slope > 0 > after.slope
    # the located point is the turning point of λ along the branch and the second variation's zero there
    lams = np.array([p.parameter for p in branch.points])
    assert fold.parameter == pytest.approx(lams.max(), abs=1e-12)
    assert abs(fold.point.slope) <= 1e-6
    first = branch.points[0].solution.stability["eigenvalues"][0]
    assert abs(fold.point.solution.stability["eigenvalues"][0]) <= 1e-6 * first
    assert fold.point.status == "solved" and fold.point.kind == "fold"
    # past the fold the curve is a saddle, and the mesh check at the last point (halved mesh, started from it)
    # says the same (the points between the start, the events and the last one are analysed on their own mesh)
    beyond = [p for p in branch.points[fold.between[1]:]]
    assert beyond and all(p.index == 1 and p.solution.stability["stable"] is False for p in beyond)
    last = branch.points[-1].solution.stability["mesh_check"]
    assert last["converged"] and last["index"] == 1
    assert not branch.reached and "after 8 points" in branch.reason


def test_the_folds_mesh_check_compares_its_zero_eigenvalue_with_the_halved_meshs():
    # standard preset: at the located fold both meshes have the zero eigenvalue (2.06e-8, not a symmetry:
    # `degenerate`, so `stable` stays null) and the same others (144.5266, 222.8008); the check compared the
    # solution mesh's zero with the halved mesh's first nonzero one: difference 1.0, "NOT mesh-converged"
    branch = continue_branch(bump_strip(0.5).replace(solver__accuracy="standard"), "ends.end.position[1]", 0.79,
                             steps=4, max_points=7)
    (fold,) = branch.events
    st = fold.point.solution.stability
    check = st["mesh_check"]
    assert fold.kind == "fold" and st["degenerate"] == 1 and st["zero_modes"] == [] and st["stable"] is None
    assert check["intervals"] == 2 * st["intervals"] and check["index"] == st["index"] == 0
    assert abs(check["eigenvalues"][0]) <= 1e-6 and abs(st["eigenvalues"][0]) <= 1e-6
    assert np.allclose(check["eigenvalues"][1:3], st["eigenvalues"][1:3], rtol=1e-8)
    assert check["zero_modes"] == 1 and check["converged"] and check["difference"] <= 1e-8


def test_a_fold_without_the_index_says_so_in_the_summary(tmp_path, capsys):
    # --no-stability: the fold is located all the same; its summary and progress said "(index None → None)"
    path = bump_strip_file(tmp_path / "bump.toml")
    code = main(["continue", str(path), "--parameter", "ends.end.position[1]", "--to", "0.79", "--steps", "4",
                 "--max-points", "8", "--no-stability", "--no-plot", "-o", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert code == 1  # stopped after 8 points, short of the target
    event = json.loads((tmp_path / "out" / "bump_branch.json").read_text())["events"][0]
    assert event["kind"] == "fold" and event["index_before"] is None and abs(event["parameter"] - 0.612429) < 1e-6
    assert f"fold at {event['parameter']:.6g} ± {event['parameter_error']:.2g} (index not computed)" in captured.out
    assert "(index not computed)" in captured.err and "None" not in captured.out + captured.err


def test_a_closed_branch_stops_where_it_came_back():
    problem = load_problem(PROBLEMS / "clamped_gaussian_bump.toml").replace(
        stiffness={"profile": "constant", "value": 1.0}, ends__end={"position": [0.6, 0.0], "tangent": [1.0, 0.0]},
        solver__accuracy="draft")
    branch = continue_branch(problem, "ends.end.position[1]", 0.79, steps=5, stability=False, max_points=300)
    # the symmetric strip's branch in the end height turns at ±0.602 and closes on itself; 0.79 is not on it
    assert not branch.reached and "closed loop" in branch.reason and not branch.ok
    folds = sorted(e.parameter for e in branch.events)
    # mirror images (rotation by π about the chord's midpoint), on a refined mesh that is not symmetric: equal to tol
    assert len(folds) == 2 and folds[0] == pytest.approx(-folds[1], abs=problem.solver["tol"])


# ----------------------------------------------------------------------------------------- the command
def run(*args, env=None, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ocp_elastica", "continue", *map(str, args)], cwd=ROOT, text=True,
                          capture_output=True, env={**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}, **kw)


def test_a_branch_stopped_by_max_points_names_the_options_to_raise():
    # the advice names the command's options (it said "max_points", the Python argument, beside --max-step)
    branch = continue_branch(load_problem(PINNED), "ends.end.position[0]", 0.05, steps=20, stability=False,
                             max_points=2)
    assert not branch.reached and len(branch.points) == 2
    assert "raise --max-points, or --max-step for longer steps" in branch.reason, branch.reason


def test_a_start_whose_minimize_solve_fails_names_that_failure(tmp_path):
    """A minimize file whose own solve does not converge (the twisted rod with holonomy 100, 30 Ipopt iterations):
    the branch's reason is that solve's message, not the stationary polish's advice to use minimize mode (the
    file's own); the summary says '1 point', without the '.;' of a message ending in a full stop."""
    text = (PROBLEMS / "rod3d_twisted_ends.toml").read_text().replace("holonomy = 1.2", "holonomy = 100")
    path = tmp_path / "twisted.toml"
    path.write_text(text + '\n[solver]\nmax_iter = 30\nmax_intervals = 64\n')
    r = run(path, "--parameter", "curve.length", "--to", "1.1", "--steps", "2", "-o", tmp_path / "out", "-q")
    assert r.returncode == 1, r.stdout + r.stderr
    assert "FAILED: 1 point (1 not certified), the start (curve.length = 1) is not certified: its minimize solve: " \
        "Ipopt stopped" in r.stdout, r.stdout
    assert 'solver.mode = "minimize"' not in r.stdout and ".;" not in r.stdout


def test_command_writes_the_branch_its_table_points_and_figures(tmp_path):
    out = tmp_path / "out"
    # the draft mesh keeps the stability analysis of every point cheap
    draft = tmp_path / "pinned_pinned.toml"
    draft.write_text(PINNED.read_text() + '\n[solver]\naccuracy = "draft"\n')
    r = run(draft, "--parameter", "ends.end.position[0]", "--to", "0.3", "--steps", "3", "-o", out)
    assert r.returncode == 0, r.stderr
    assert "point 0: ends.end.position[0] = 0.5" in r.stderr and "REACHED" not in r.stderr
    assert r.stdout.startswith("ocp-elastica continue: REACHED") and r.stdout.count("\n") == 1  # the summary
    data = json.loads((out / "pinned_pinned_branch.json").read_text())
    assert data["reached"] and data["ok"] and data["parameter"] == "ends.end.position[0]"
    rows = list(csv.DictReader((out / "pinned_pinned_branch.csv").open()))
    assert list(rows[0])[:4] == ["parameter", "energy", "index", "status"] and {"a1", "a2", "c"} <= set(rows[0])
    assert len(rows) == len(data["points"]) >= 4
    for row in rows:
        assert row["status"] == "solved" and row["index"] == "0"  # the first mode is stable under rigid loading
        assert float(row["energy"]) == pytest.approx(pinned_energy(float(row["parameter"])), rel=1e-4)  # draft tol
    last = len(rows) - 1
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(["pinned_pinned_branch.json", "pinned_pinned_branch.csv", "pinned_pinned_branch.png",
                            "pinned_pinned_strip.png", "pinned_pinned_point0.json", f"pinned_pinned_point{last}.json"])
    assert [p["solution"] for p in data["points"]] == (["pinned_pinned_point0.json"] + [None] * (last - 1)
                                                       + [f"pinned_pinned_point{last}.json"])
    end = json.loads((out / f"pinned_pinned_point{last}.json").read_text())
    assert end["problem"]["ends"]["end"]["position"][0] == pytest.approx(0.3, abs=1e-14)
    assert end["stability"]["index"] == 0


def test_ctrl_c_writes_the_branch_so_far(tmp_path):
    out = tmp_path / "out"
    args = [sys.executable, "-m", "ocp_elastica", "continue", str(PINNED), "--parameter", "ends.end.position[0]",
            "--to", "0.05", "--steps", "200", "--max-step", "0.005", "--no-stability", "-o", str(out)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(args, cwd=ROOT, env=env, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    lines = []
    for line in proc.stderr:
        lines.append(line)
        if "point 3:" in line:
            proc.send_signal(signal.SIGINT)
            break
    summary, rest = proc.communicate(timeout=120)
    assert proc.returncode == 130, "".join(lines) + rest
    assert "INTERRUPTED" in summary and "Traceback" not in rest
    data = json.loads((out / "pinned_pinned_branch.json").read_text())
    assert data["interrupted"] and not data["reached"] and 4 <= len(data["points"]) < 200
    rows = list(csv.DictReader((out / "pinned_pinned_branch.csv").open()))
    assert len(rows) == len(data["points"])
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporaries left


def test_interrupt_hook_before_the_first_step(tmp_path):
    out = tmp_path / "out"
    r = run(PINNED, "--parameter", "ends.end.position[0]", "--to", "0.3", "--no-stability", "--no-plot", "-o", out,
            env={"OCP_ELASTICA_INTERRUPT_AT": "continuation"},
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert r.returncode == 130 and "Traceback" not in r.stderr
    data = json.loads((out / "pinned_pinned_branch.json").read_text())
    assert data["interrupted"] and [p["kind"] for p in data["points"]] == ["start"]


@pytest.mark.parametrize("problem, args, argument", [
    (PINNED, ["--parameter", "ends.end.speed[0]", "--to", "0.3"], "--parameter ends.end.speed[0]: no such field"),
    (PINNED, ["--parameter", "stiffness.profile", "--to", "0.3"], "not a numeric field"),
    (PINNED, ["--parameter", "solver.tol", "--to", "1e-6"], "not a parameter of the NLP"),
    (THREEFOLD, ["--parameter", "curve.turning_number", "--to", "2"], "an integer field"),
    (PROBLEMS / "clamped_gaussian_bump.toml", ["--parameter", "ends.end.tangent[1]", "--to", "0.1"],
     "--parameter ends.end.tangent[1]: changes the NLP's structure"),
    # a small move of the first component of [1, 0] is normalised away: refused all the same
    (PROBLEMS / "clamped_gaussian_bump.toml", ["--parameter", "ends.end.tangent[0]", "--to", "0.5"],
     "--parameter ends.end.tangent[0]: changes the NLP's structure"),
    (PROBLEMS / "rod3d_twisted_ends.toml", ["--parameter", "ends.end.normal[1]", "--to", "0.5"],
     "--parameter ends.end.normal[1]: changes the NLP's structure"),
    (PINNED, ["--parameter", "ends.end.position[0]", "--to", "0.5"], "--to: equal to the start value"),
    (PINNED, ["--parameter", "ends.end.position[0]", "--to", "1.5"], "--to: ends.end.position[0] = 1.5 is not a valid"),
    (PINNED, ["--parameter", "ends.end.position[0]", "--to", "abc"], "--to: expected a number"),
    (PINNED, ["--parameter", "ends.end.position[0]", "--to", "0.3", "--steps", "0"], "--steps: expected a whole"),
    (PINNED, ["--parameter", "ends.end.position[0]", "--to", "0.3", "--steps", "-3"], "--steps: expected a whole"),
    (PINNED, ["--parameter", "ends.end.position[0]", "--to", "0.3", "--steps", "2.5"], "--steps: expected a whole"),
    (PINNED, ["--parameter", "ends.end.position[0]", "--to", "0.3", "--max-step", "0"], "--max-step: expected a"),
    (PINNED, ["--parameter", "ends.end.position[0]", "--to", "0.3", "--max-step", "-1"], "--max-step: expected a"),
    # a branch is the start and at least one more point (README: from 2, not "positive")
    (PINNED, ["--parameter", "ends.end.position[0]", "--to", "0.3", "--max-points", "1"],
     "--max-points: expected a whole number from 2 to"),
    (PINNED, ["--parameter", "ends.end.position[0]", "--to", "0.3", "--max-points", "0"],
     "--max-points: expected a whole number from 2 to"),
])
def test_bad_input_exits_2_naming_the_argument_and_writes_nothing(tmp_path, capsys, problem, args, argument):
    out = tmp_path / "never"
    code = main(["continue", str(problem), *args, "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert argument in err and err.count("\n") == 1 and "Traceback" not in err
    assert not out.exists()


def test_a_branch_stopped_short_of_the_target_does_not_name_the_target_as_where_it_stopped():
    # towards the straight segment (gap = L) the step shrinks to nothing at 0.9999999992: the reason said
    # "stopped at ends.end.position[0] = 1", the target itself, as if reached
    branch = continue_branch(load_problem(PINNED), "ends.end.position[0]", 1.0, stability=False)
    last = branch.points[-1].parameter
    assert not branch.reached and 0.999 < last < 1.0
    assert branch.reason.startswith(f"stopped at ends.end.position[0] = {last:.12g}: the step fell below")
    assert f"{last:.12g}" != "1"


def test_a_branch_stopped_by_points_that_do_not_certify_on_the_start_mesh_says_so():
    # draft preset at degree 3: the circle (amplitude 0) certifies on 16 intervals, the branch is solved on them,
    # and towards the paper's ϱ the certificate's tangent deviation passes tol = 1e-4 near amplitude 0.77; the
    # reason blamed "corrector failures or sharp turns of the branch", which the user cannot act on
    problem = load_problem(THREEFOLD).replace(stiffness__amplitude=0.0, solver__accuracy="draft", solver__degree=3)
    branch = continue_branch(problem, "stiffness.amplitude", 1.0, steps=7, stability=False)
    last = branch.points[-1].parameter
    assert not branch.reached and 0.5 < last < 1.0
    assert "the points beyond do not certify on the start's mesh of 16 intervals" in branch.reason
    assert "the certificate failed" in branch.reason and "corrector failures" not in branch.reason
    # independently: just beyond, that mesh does not certify the curve, and a refined solve does
    beyond = problem.replace(stiffness__amplitude=last + 0.01)
    assert oe.solve(beyond.replace(solver__intervals=16, solver__refine=False)).status != "solved"
    assert oe.solve(beyond).status == "solved"


def test_check_refuses_what_the_api_cannot_continue():
    problem = load_problem(PINNED)
    with pytest.raises(ContinuationError, match="--steps"):
        check(problem, "ends.end.position[0]", 0.3, steps=True)
    # True is no number (as for --steps): it was read as 1.0, a target and a step; a non-string name was an
    # AttributeError
    with pytest.raises(ContinuationError, match="--to: expected a number, got True"):
        check(problem, "ends.end.position[0]", True)
    with pytest.raises(ContinuationError, match="--max-step: expected a positive finite step, got True"):
        check(problem, "ends.end.position[0]", 0.3, max_step=True)
    with pytest.raises(ContinuationError, match="--parameter: expected a dotted field name"):
        check(problem, 3, 0.3)
    par, target = check(problem, "ends.end.position[0]", "0.25")
    assert par.start == 0.5 and target == 0.25
    assert par.changes(0.4) == {"ends__end__position": [0.4, 0.0]}


@pytest.mark.parametrize("hook", ["progress", "on_point"])
def test_a_hook_that_is_no_function_is_refused_before_anything_is_solved(hook, monkeypatch):
    # progress=3 was "'int' object is not callable", raised once the first point had been solved and certified
    import ocp_elastica.continuation as continuation

    monkeypatch.setattr(continuation._Runner, "run", lambda self: pytest.fail("the branch was started"))
    with pytest.raises(TypeError) as err:
        oe.continue_branch(load_problem(PINNED), "curve.length", 1.1, **{hook: 3})
    takes = "a line (str)" if hook == "progress" else "the branch"
    assert str(err.value) == f"continue_branch: {hook} must be a function of {takes} or None, got int 3"


def test_an_end_value_of_a_periodic_closed_table_is_refused_an_interior_one_continued():
    """Moving values[0] (or the last) of closed_table_stiffness's periodic table makes it non-periodic, which
    switches its spline to not-a-knot: ϱ jumps by 0.053 for a move of 1e-3, and the branch used to stop at its
    start ('the step fell below 6.53e-06', exit 1). Refused up front; an interior value is continued, and a closed
    not-a-knot table's first value too."""
    problem = load_problem(PROBLEMS / "closed_table_stiffness.toml")
    for name in ("stiffness.values[0]", "stiffness.values[6]"):
        with pytest.raises(ContinuationError, match="periodic to not-a-knot") as info:
            check(problem, name, 1.2)
        assert info.value.argument == f"--parameter {name}"
    assert check(problem, "stiffness.values[3]", 0.4)[0].start == 0.3
    open_ends = problem.replace(stiffness={**problem.stiffness, "values": [1.0, 0.6, 0.35, 0.3, 0.45, 0.8, 1.3]})
    assert check(open_ends, "stiffness.values[0]", 1.2)[0].start == 1.0


def test_a_parameter_with_no_valid_problem_near_it_says_why():
    """curve.length of a closed table: every other length leaves the knots short of [0, L]. The refusal said only
    'no valid problem near its value 6.28319'; it now names the rule that the moved problem breaks."""
    with pytest.raises(ContinuationError) as info:
        check(load_problem(PROBLEMS / "closed_table_stiffness.toml"), "curve.length", 7.0)
    assert info.value.argument == "--parameter curve.length"
    assert info.value.message.startswith("no valid problem near its value 6.28319 (curve.length = 6.2759: "
                                         "stiffness.s: a closed curve needs a table spanning exactly [0, L]"), \
        info.value.message


@pytest.mark.parametrize("path, expected", [
    (PINNED, {"curve.length", "ends.end.position[0]"}),
    (PROBLEMS / "sinusoid_open_pinned_clamped.toml", {"curve.length", "ends.end.position[0]"}),
    (PROBLEMS / "rod3d_twisted_ends.toml", {"curve.length", "ends.end.position[0]"}),
    (PROBLEMS / "closed_table_stiffness.toml", {"stiffness.values[1]"})])
def test_an_unknown_parameter_lists_only_the_real_fields(path, expected):
    # curve.dimension is a number too, but an integer one that parameter() refuses: not offered; nor what the
    # shipped files offered and parameter() then refused: the clamped start's tangent components of the sinusoid
    # file (baked into the NLP), the twisted rod's off-axis end components, the closed table's knots, its end values
    # and its curve.length (the knots end at L)
    with pytest.raises(ContinuationError) as info:
        check(load_problem(path), "ends.end.speed[0]", 0.3)
    listed = info.value.message.split("real fields: ")[1].split(", ")
    assert "curve.dimension" not in listed and expected <= set(listed)
    for name in listed:  # each one it offers is accepted as a parameter
        assert parameter(load_problem(path), name).name == name


def test_the_diagrams_legend_covers_no_point_of_the_branch():
    # the legend sat inside the axes ("best") and could hide points (the last one of a rising branch): a branch
    # whose points fill the whole axes leaves "best" no free corner; every point must stay visible
    from types import SimpleNamespace

    from ocp_elastica.branch_plot import diagram

    grid = [(x, y) for x in np.linspace(0, 1, 12) for y in np.linspace(0, 1, 12)]
    stability = [None, {"index": 0, "stable": True}, {"index": 1, "stable": False}]
    points = [SimpleNamespace(parameter=x, energy=y, status="solved", s=k,
                              solution=SimpleNamespace(stability=stability[k % 3])) for k, (x, y) in enumerate(grid)]
    branch = SimpleNamespace(points=points, events=[], name="curve.length", problem={"name": "grid"}, reached=True,
                             reason=None, ok=True)
    fig = diagram(branch)
    fig.canvas.draw()
    ax = fig.axes[0]
    legends = fig.legends + ([ax.get_legend()] if ax.get_legend() else [])
    assert legends and len(legends[0].get_texts()) == 4  # three stability classes and the start
    boxes = [lg.get_window_extent() for lg in legends]
    xy = ax.transData.transform(grid)
    assert not any(b.contains(x, y) for b in boxes for x, y in xy)
    assert all(ax.get_window_extent().contains(x, y) for x, y in xy)  # every point is drawn inside the axes
