"""The command line as a user runs it: exit codes, outputs named after the problem file, messages."""

import json
import subprocess
import sys

import numpy as np
import pytest

import independent
import ocp_elastica as oe
from conftest import PROBLEMS, constant_moment_exact
from ocp_elastica.cli import main

VALID = """
[curve]
dimension = 2
closed = true
length = "6*pi"
turning_number = 1
[stiffness]
profile = "sinusoid"
amplitude = 1.0
offset = 1.5
phase = 4.1314
"""

CONTRACT = ["status", "name", "dimension", "closed", "length", "s", "position", "tangent", "curvature", "stiffness",
            "energy", "turning_number", "holonomy", "multipliers", "residuals", "solver", "problem"]


def test_solve_shipped_problem_end_to_end(tmp_path):
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, "-m", "ocp_elastica", "solve", str(PROBLEMS / "paper_planar_3fold_k1.toml"),
                          "-o", str(out)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "SOLVED" in run.stdout and "build" in run.stdout and "Ipopt" in run.stdout
    data = json.loads((out / "paper_planar_3fold_k1.json").read_text())
    assert (out / "paper_planar_3fold_k1.png").stat().st_size > 10000
    for key in CONTRACT:
        assert key in data, key
    assert data["status"] == "solved" and data["holonomy"] is None
    assert set(data["multipliers"]) >= {"a", "c", "Lambda"}
    assert set(data["residuals"]) >= {"euler_lagrange", "reintegration", "closure"}
    assert set(data["solver"]) >= {"mode", "scheme", "intervals", "degree", "tol", "iterations", "ipopt_status",
                                   "build_seconds", "solve_seconds"}
    assert data["s"][0] == 0.0 and data["s"][-1] == pytest.approx(data["length"])
    assert len(data["s"]) == len(data["position"]) == len(data["multipliers"]["Lambda"]) == 401
    assert data["problem"]["solver"]["degree"] == 5  # defaults filled in
    # the values, not only the keys: this constant-moment curve's closed-form energy and moment (NOTES.md), and
    # the JSON re-integrated independently (tests/independent.py)
    c, B = constant_moment_exact(3, 1)
    assert data["energy"] == pytest.approx(B, rel=1e-8) and data["multipliers"]["c"] == pytest.approx(c, rel=1e-8)
    assert np.linalg.norm(data["multipliers"]["a"]) < 1e-8 and data["turning_number"] == 1
    independent.assert_agrees(oe.Solution.load(out / "paper_planar_3fold_k1.json"))


def test_help_explains_options():
    run = subprocess.run([sys.executable, "-m", "ocp_elastica", "solve", "--help"], capture_output=True, text=True)
    assert run.returncode == 0
    for word in ("--output-dir", "--mode", "--intervals", "--tol", "exit codes"):
        assert word in run.stdout


def test_failed_solve_exits_1_and_says_so(tmp_problem, tmp_path, capsys):
    # a tolerance the mesh cannot reach without refinement: Ipopt converges, the certificate fails
    path = tmp_problem(VALID + "[solver]\nintervals = 4\ndegree = 2\ntol = 1e-10\n", "coarse.toml")
    code = main(["solve", str(path), "-o", str(tmp_path / "o"), "--no-plot", "--no-refine"])
    assert code == 1
    data = json.loads((tmp_path / "o" / "coarse.json").read_text())
    assert data["status"] == "not_certified" and "intervals" in data["message"]
    assert data["error_estimate"]["position"] > 1e-10  # estimated on the one mesh, far above tol
    assert "NOT_CERTIFIED" in capsys.readouterr().out


def test_tol_out_of_reach_within_max_intervals_exits_1_with_the_estimate(tmp_problem, tmp_path, capsys):
    path = tmp_problem(VALID + "[solver]\nintervals = 4\ndegree = 2\ntol = 1e-10\n", "capped.toml")
    code = main(["solve", str(path), "-o", str(tmp_path / "o"), "--no-plot", "--max-intervals", "16"])
    assert code == 1
    data = json.loads((tmp_path / "o" / "capped.json").read_text())
    assert data["status"] == "not_converged" and "max_intervals" in data["message"]
    assert data["error_estimate"]["position"] > 1e-10
    assert [h["intervals"] for h in data["mesh"]["history"]][0] == 4
    assert "NOT_CONVERGED" in capsys.readouterr().out


def test_accuracy_preset_from_the_command_line(tmp_path, capsys):
    code = main(["solve", str(PROBLEMS / "paper_planar_3fold_k1.toml"), "-o", str(tmp_path), "--no-plot",
                 "--accuracy", "draft"])
    assert code == 0
    data = json.loads((tmp_path / "paper_planar_3fold_k1.json").read_text())
    assert data["problem"]["solver"]["accuracy"] == "draft" and data["solver"]["tol"] == 1e-4
    assert data["error_estimate"]["position"] <= 1e-4 and data["error_estimate"]["energy"] <= 1e-4
    assert "error estimate" in capsys.readouterr().out
    # the true errors, against the closed form and the exact curve (κ = c/ϱ integrated independently)
    c, B = constant_moment_exact(3, 1)
    assert abs(data["energy"] - B) / B <= 1e-4
    rho = independent.stiffness(data["problem"]["stiffness"], True)
    exact = independent.planar_curve(rho, np.zeros(2), c, 0.0, np.zeros(2), np.asarray(data["s"]))[:, 1:3]
    assert np.max(np.linalg.norm(np.asarray(data["position"]) - exact, axis=1)) / data["length"] <= 1e-4


def test_not_converged_is_reported(tmp_problem, tmp_path):
    path = tmp_problem(VALID + "[solver]\nmax_iter = 1\nmode = \"stationary\"\n[initial]\nshape = \"circle\"\nturns = 2\n",
                       "stuck.toml")
    code = main(["solve", str(path), "-o", str(tmp_path / "o")])
    assert code == 1
    data = json.loads((tmp_path / "o" / "stuck.json").read_text())
    assert data["status"] == "not_converged"
    assert data["solver"]["ipopt_status"] == "Maximum_Iterations_Exceeded"


BAD = [
    ("syntax", "[curve\nclosed = true", "TOML syntax error"),
    ("unknown_key", VALID.replace("amplitude", "amplitud"), "did you mean 'amplitude'"),
    ("wrong_type", VALID.replace("closed = true", "closed = 1"), "curve.closed"),
    ("missing_length", VALID.replace('length = "6*pi"', ""), "curve.length"),
    ("bad_expression", VALID.replace('"6*pi"', '"6*pie"'), "curve.length"),
    ("negative_stiffness", VALID.replace("offset = 1.5", "offset = 0.5"), "positive"),
    ("nan_stiffness", VALID.replace("amplitude = 1.0", "amplitude = nan"), "stiffness.amplitude"),
    ("turning_open", VALID.replace("closed = true", "closed = false")
     + "[ends]\nstart = { position = [0.0, 0.0] }\nend = { position = [1.0, 0.0] }\n", "curve.turning_number"),
    ("table_closed_not_spanning", VALID.split("[stiffness]")[0]
     + '[stiffness]\nprofile = "table"\ns = [0.0, 5.0, 10.0, 18.0]\nvalues = [1.0, 2.0, 1.5, 1.0]\n', "exactly [0, L]"),
    ("table_closed_jump_too_few_points", VALID.split("[stiffness]")[0]
     + '[stiffness]\nprofile = "table"\ns = [0.0, 10.0, "6*pi"]\nvalues = [1.0, 2.0, 1.5]\n', "at least 4 points"),
    ("table_unsorted", VALID.split("[stiffness]")[0]
     + '[stiffness]\nprofile = "table"\ns = [0.0, 10.0, 5.0, "6*pi"]\nvalues = [1.0, 2.0, 1.5, 1.0]\n', "increasing"),
    ("ends_on_closed", VALID + "[ends]\nstart = { position = [0.0, 0.0] }\n", "closed curve has no end"),
    ("ends_too_far", VALID.replace("closed = true", "closed = false").replace("turning_number = 1", "")
     + "[ends]\nstart = { position = [0.0, 0.0] }\nend = { position = [30.0, 0.0] }\n", "further than"),
    ("zero_tangent", VALID.replace("closed = true", "closed = false").replace("turning_number = 1", "")
     + "[ends]\nstart = { position = [0.0, 0.0], tangent = [0.0, 0.0] }\nend = { position = [1.0, 0.0] }\n",
     "zero length"),
    ("vector_size", VALID.replace("closed = true", "closed = false").replace("turning_number = 1", "")
     + "[ends]\nstart = { position = [0.0, 0.0, 0.0] }\nend = { position = [1.0, 0.0] }\n", "ends.start.position"),
    ("bad_choice", VALID + '[solver]\nscheme = "lobatto"\n', "solver.scheme"),
    ("bad_integer", VALID + "[solver]\nintervals = 0\n", "solver.intervals"),
    ("degree_too_high", VALID + "[solver]\ndegree = 10\n", "solver.degree"),
    ("holonomy_planar", VALID.replace("turning_number = 1", "turning_number = 1\nholonomy = 1.0"), "curve.holonomy"),
    ("missing_file", VALID + '[initial]\nshape = "file"\npath = "nope.json"\n', "initial.path"),
    # an engineer's first try at a tip load: say why no end takes one and where the reactions are (it was only
    # "unknown key; allowed: position, tangent, normal, turning")
    ("end_force", VALID.replace("closed = true", "closed = false").replace("turning_number = 1", "")
     + "[ends]\nstart = { position = [0.0, 0.0], tangent = [1.0, 0.0] }\nend = { force = [0.0, -1.0] }\n",
     "ends.end.force: unknown key; allowed: position, tangent, normal, turning: loading is rigid, an end prescribes "
     "its position and tangent (3-D: normal) and the force and moment there are the reactions a, c (3-D a, b, mu)"),
    ("start_moment", VALID.replace("closed = true", "closed = false").replace("turning_number = 1", "")
     + "[ends]\nstart = { position = [0.0, 0.0], moment = 1.0 }\nend = { position = [1.0, 0.0] }\n",
     "ends.start.moment: unknown key; allowed: position, tangent, normal: loading is rigid"),
    # a key in the wrong table names the table it belongs in (it gave "did you mean 'amplitude'?" for samples)
    ("key_in_wrong_table", VALID.replace("phase = 4.1314", "phase = 4.1314\nsamples = 1001"),
     "key_in_wrong_table.toml:12: stiffness.samples: unknown key; samples is a field of [output], not of [stiffness]"),
    ("key_at_top_level", "length = 6.0\n" + VALID, "key_at_top_level.toml:1: length: unknown key; length is a field of [curve], not of "
     "the top level"),
    ("key_of_the_other_end", VALID.replace("closed = true", "closed = false").replace("turning_number = 1", "")
     + "[ends]\nstart = { position = [0.0, 0.0], tangent = [1.0, 0.0], turning = 0 }\n",
     "ends.start.turning: unknown key; turning is a field of ends.end, not of ends.start"),
    # a length or tol far outside its range: the field's range, not the generic 1e-50 … 1e50 of any number ("at
    # most 1e+50" for length = 1e300, where 1e13 already is refused)
    ("length_huge", VALID.replace('"6*pi"', "1e300"), "curve.length: expected a length from 1e-06 to 1e+12"),
    ("length_tiny", VALID.replace('"6*pi"', "1e-300"), "curve.length: expected a length from 1e-06 to 1e+12"),
    ("tol_huge", VALID + "[solver]\ntol = 1e300\n", "solver.tol: expected a tolerance between 1e-16 and 0.1, got 1e+300"),
    ("tol_tiny", VALID + "[solver]\ntol = 1e-300\n", "solver.tol: expected a tolerance between 1e-16 and 0.1, got 1e-300"),
    # a solution JSON given as the problem: TOML's "Invalid statement" only; now it says what the file is
    ("json_given", '{\n "status": "solved",\n "energy": 5.7\n}\n', 'json_given.toml:1: TOML syntax error: Invalid '
     'statement (at line 1, column 1); the file is JSON (a solution?): a problem file is TOML, see problems/ (a '
     'solution can be its guess: [initial] shape = "file", path = ...)'),
    # tomllib's RecursionError: was "could not be validated (RecursionError: maximum recursion depth exceeded)"
    ("deep_nesting", VALID + "[output]\nformats = " + "[" * 5000 + "]" * 5000 + "\n",
     "deep_nesting.toml: TOML nested too deeply (arrays or inline tables inside each other"),
]


@pytest.mark.parametrize("name,text,expected", BAD, ids=[b[0] for b in BAD])
def test_bad_input_exit_2_with_message(name, text, expected, tmp_problem, tmp_path, capsys):
    path = tmp_problem(text, f"{name}.toml")
    out = tmp_path / "out"
    code = main(["solve", str(path), "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert expected in err, err
    assert str(path) in err and "Traceback" not in err
    assert not out.exists()


STRAIGHT_ROD = """[curve]
dimension = 3
closed = false
length = 1.0
holonomy = {h}
[stiffness]
profile = "constant"
value = 1.0
[ends]
start = {{ position = [0.0, 0.0, 0.0], tangent = [1.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0] }}
end = {{ position = [1.0, 0.0, 0.0], tangent = [1.0, 0.0, 0.0], normal = {w} }}
"""


@pytest.mark.parametrize("w, h, got, straight", [("[0.0, 1.0, 0.0]", "1.2", "1.2", "0"),
                                                 ("[0.0, 0.0, 1.0]", '"pi/2"', "1.57079633", "4.71238898")])
def test_a_straight_rod_with_another_twist_than_its_normals_is_infeasible(w, h, got, straight, tmp_problem, tmp_path,
                                                                          capsys):
    # end points exactly L apart: the rod is the straight segment, along which the parallel normal stays W_a, so
    # U(L) = W_a = cos h·W_b + sin h·T×W_b fixes h (W_b = W_a: 0; W_b = e3 with T = e1: T×W_b = −e2, h = 3π/2).
    # Another h was accepted and Ipopt ground through 64, 128, 256 intervals for over 5 minutes (killed then)
    path = tmp_problem(STRAIGHT_ROD.format(w=w, h=h))
    assert main(["solve", str(path), "-o", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err == (
        f"ocp-elastica: invalid input: {path}:5: curve.holonomy: infeasible: the end points are exactly L apart, so "
        f"the curve is the straight segment, which carries ends.start.normal along unturned: its holonomy is "
        f"{straight} rad (the angle of the end normals about it), got {got}\n")
    assert not (tmp_path / "out").exists()
    right = "0.0" if straight == "0" else '"3*pi/2"'
    assert oe.load_problem(tmp_problem(STRAIGHT_ROD.format(w=w, h=right))).curve.holonomy == pytest.approx(
        float(straight), abs=1e-8)


@pytest.mark.parametrize("option, value, says", [("--tol", "-1", "expected a positive number, got -1"),
                                                  ("--degree", "99", "expected an integer from 1 to 9"),
                                                  ("--tries", "0", "expected an integer from 1 to 64"),
                                                  ("--formats", "xyz", "unknown format 'xyz'")])
def test_a_bad_option_value_names_the_option_not_the_valid_file(option, value, says, tmp_problem, tmp_path, capsys):
    path = tmp_problem(VALID)
    out = tmp_path / "out"
    assert main(["solve", str(path), option, value, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ocp-elastica: invalid input: {option}: {says}") and err.count("\n") == 1, err
    assert str(path) not in err and not out.exists()


def test_error_names_the_line(tmp_problem, capsys):
    path = tmp_problem(VALID.replace("offset = 1.5", "offset = \"x\""))
    assert main(["solve", str(path)]) == 2
    err = capsys.readouterr().err
    line = next(i for i, l in enumerate(VALID.splitlines(), 1) if l.startswith("offset"))
    assert f"p.toml:{line}: stiffness.offset" in err


@pytest.mark.parametrize("extra, field, header", [
    ('[initial]\nshape = "file"\n', "initial.path", "[initial]"),  # a required key missing: its table's line
    ("[extra]\nx = 1\n", "extra", "[extra]"),                       # an unknown table: its header's line
])
def test_error_without_a_line_of_its_own_names_its_table_header(tmp_problem, capsys, extra, field, header):
    text = VALID.replace("turning_number = 1", "turning_number = 0") + extra
    path = tmp_problem(text)
    assert main(["solve", str(path)]) == 2
    line = next(i for i, l in enumerate(text.splitlines(), 1) if l == header)
    assert f"p.toml:{line}: {field}:" in capsys.readouterr().err


def test_summary_counts_one_solve_in_the_singular(tmp_path, capsys):
    assert main(["solve", str(PROBLEMS / "pinned_pinned.toml"), "-o", str(tmp_path), "--no-plot"]) == 0
    line = next(l for l in capsys.readouterr().out.splitlines() if l.lstrip().startswith("wall time"))
    assert " over 1 solve, total " in line, line


def test_summary_gives_an_open_rods_end_reactions(tmp_path, capsys):
    # the supports' force and moment on the rod (README, Conventions, Reading the mechanics): Euler's pinned load
    # ϱ(2K/L)² = 13.31852815 pushes at s = 0 along +e₁ and at s = L back; a closed ring has no supports
    assert main(["solve", str(PROBLEMS / "pinned_pinned.toml"), "-o", str(tmp_path), "--no-plot"]) == 0
    line = next(l for l in capsys.readouterr().out.splitlines() if l.lstrip().startswith("end reactions"))
    assert line.startswith("  end reactions    on the rod: at s = 0: force [13.31852815, ") and \
        "; at s = L: force [-13.31852815, " in line, line
    assert main(["solve", str(PROBLEMS / "circle_3fold.toml"), "-o", str(tmp_path), "--no-plot"]) == 0
    assert "end reactions" not in capsys.readouterr().out


def test_zero_constants_are_printed_without_a_sign(tmp_problem, tmp_path, capsys):
    # an unloaded cantilever (start clamped, end free): a = 0 exactly, as -0.0 from the multipliers ("a = [-0, -0]")
    text = ('[curve]\ndimension = 2\nclosed = false\nlength = 1.0\n[stiffness]\nprofile = "constant"\n'
            'value = 1.0\n[ends]\nstart = { position = [0.0, 0.0], tangent = [1.0, 0.0] }\n')
    assert main(["solve", str(tmp_problem(text)), "-o", str(tmp_path), "--no-plot"]) == 0
    line = next(l for l in capsys.readouterr().out.splitlines() if l.lstrip().startswith("constants"))
    assert "-0," not in line and "-0]" not in line and "a = [0, 0]" in line, line
    sol = json.loads((tmp_path / "p.json").read_text())
    assert json.dumps(sol["reactions"]).count("-0.0") == 0, sol["reactions"]


def test_a_diverged_solve_writes_its_json_without_a_figure_and_without_a_traceback(tmp_path, capsys,
                                                                                 overflowing_solves):
    # the paper's 3-D saddle on radau 8 × 3 did not converge and overflowed: its samples are null in the JSON;
    # the figure used to end in a matplotlib traceback ("Axis limits cannot be NaN or Inf")
    out = tmp_path / "out"
    assert main(["solve", str(PROBLEMS / "paper_3d_right_stationary.toml"), "--scheme", "radau", "--degree", "3",
                 "--intervals", "8", "--no-refine", "-o", str(out), "-q"]) == 1
    captured = capsys.readouterr()
    assert "no figure written" in one_line(captured.err) and captured.out.startswith("NOT_CONVERGED")
    assert sorted(p.name for p in out.iterdir()) == ["paper_3d_right_stationary.json"]
    written = json.loads((out / "paper_3d_right_stationary.json").read_text())
    assert written["status"] == "not_converged" and written["position"][-1] == [None, None, None]


def test_a_solve_whose_constants_are_not_finite_prints_its_summary_without_a_traceback(tmp_path, capsys,
                                                                                      monkeypatch):
    # a diverged run's non-finite constants are written as null (README, The solution JSON); the summary's
    # constants line formatted them as numbers and ended in a TypeError traceback (unless -q)
    import dataclasses

    real = oe.Solver.solve

    def solve(self, *args, **changes):
        sol = real(self, *args, **changes)
        unknown = {"a": [None] * 3, "b": [None] * 3, "mu": None}
        return dataclasses.replace(sol, status="not_converged", multipliers={**sol.multipliers, **unknown})

    monkeypatch.setattr(oe.Solver, "solve", solve)
    out = tmp_path / "out"
    assert main(["solve", str(PROBLEMS / "paper_3d_right_stationary.toml"), "--no-refine", "--no-plot",
                 "-o", str(out)]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("NOT_CONVERGED")
    constants = next(l for l in lines if l.lstrip().startswith("constants"))
    assert constants.split(None, 1)[1] == "a = [n/a, n/a, n/a], b = [n/a, n/a, n/a], mu = n/a", constants
    written = json.loads((out / "paper_3d_right_stationary.json").read_text())
    assert written["multipliers"]["a"] == [None] * 3 and written["multipliers"]["mu"] is None


def test_a_byte_order_mark_is_not_a_syntax_error(tmp_path):
    # editors on Windows save UTF-8 with a BOM; tomllib alone reports "Invalid statement (at line 1, column 1)"
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + (PROBLEMS / "pinned_pinned.toml").read_bytes())
    assert oe.load_problem(path).ends == oe.load_problem(PROBLEMS / "pinned_pinned.toml").ends


def test_missing_problem_file(tmp_path, capsys):
    assert main(["solve", str(tmp_path / "absent.toml")]) == 2
    assert "cannot read" in capsys.readouterr().err




def test_wild_shooting_guess_fails_clearly(tmp_problem, tmp_path, capsys):
    path = tmp_problem(VALID + '[initial]\nshape = "shooting"\na = [1e90, 1e90]\nc = 1e90\n', "wild.toml")
    assert main(["solve", str(path), "-o", str(tmp_path / "o"), "--no-plot"]) == 1
    data = json.loads((tmp_path / "o" / "wild.json").read_text())
    assert data["status"] == "not_converged" and "initial guess" in data["message"]


def test_unintegrable_shooting_guess_is_an_input_error(tmp_problem, tmp_path, capsys, monkeypatch):
    import ocp_elastica.guesses as guesses

    def fail(*args, **kwargs):
        raise RuntimeError("cvodes failed (CV_TOO_MUCH_WORK)")

    monkeypatch.setattr(guesses, "integrate", fail)
    path = tmp_problem(VALID + '[initial]\nshape = "shooting"\na = [0.0, 0.0]\nc = 0.3\n')
    assert main(["solve", str(path), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "shooting guess could not be integrated" in err and "CV_TOO_MUCH_WORK" in err
    line = VALID.count("\n") + 1  # the [initial] header's line, like every other refusal of a field's line
    assert f"{path}:{line}: initial: " in err, err
    assert not (tmp_path / "o").exists()


def test_a_shooting_guess_that_winds_too_fast_is_refused_at_once(tmp_problem, tmp_path, capsys):
    # c = 1e4 turns the tangent 1e4 rad per unit length (≈ 1.9e5 turns over L = 6π): no mesh can follow it, and
    # cvodes took 5.5 s to integrate it (a = c = 1e6: minutes) before Ipopt failed on it; the guess's cvodes
    # now stops at integrate.GUESS_STEPS steps between two samples
    path = tmp_problem(VALID + '[initial]\nshape = "shooting"\na = [0.0, 0.0]\nc = 1e4\n', "wound.toml")
    assert main(["solve", str(path), "-o", str(tmp_path / "o"), "-q"]) == 2
    err = capsys.readouterr().err
    assert "initial" in err and "CV_TOO_MUCH_WORK: more than 500 steps between two of its 2001 points" in err
    assert not (tmp_path / "o").exists()


def test_a_refused_shooting_guess_prints_one_line_and_no_sundials_message(tmp_problem, tmp_path, capfd):
    # SUNDIALS printed its own "At t = 0.00178959, mxstep steps taken before reaching tout." before the message
    path = tmp_problem(VALID + '[initial]\nshape = "shooting"\na = [0.0, 0.0]\nc = 1e4\n', "wound.toml")
    assert main(["solve", str(path), "-o", str(tmp_path / "o"), "-q"]) == 2
    err = capfd.readouterr().err
    assert err.startswith("ocp-elastica: invalid input: ") and err.count("\n") == 1, err
    assert "mxstep" not in err and "CV_TOO_MUCH_WORK" in err


SPATIAL = """
[curve]
dimension = 3
closed = false
length = 1.0
[stiffness]
profile = "constant"
value = 1.0
[ends]
start = { position = [0.0, 0.0, 0.0], tangent = [1.0, 0.0, 0.0] }
end = { position = [0.5, 0.0, 0.0] }
"""

BAD_3D = [
    ("turning_number_3d", SPATIAL.replace("length = 1.0", "length = 1.0\nturning_number = 1"), "curve.turning_number"),
    ("holonomy_open_without_normals", SPATIAL.replace("length = 1.0", "length = 1.0\nholonomy = 1.0"),
     "normal at both ends"),
    ("two_vector_in_3d", SPATIAL.replace("[0.5, 0.0, 0.0]", "[0.5, 0.0]"), "ends.end.position"),
    ("normal_not_orthogonal", SPATIAL.replace("tangent = [1.0, 0.0, 0.0] }",
                                              "tangent = [1.0, 0.0, 0.0], normal = [1.0, 1.0, 0.0] }"), "orthogonal"),
    ("normal_in_2d", VALID.replace("closed = true", "closed = false").replace("turning_number = 1", "")
     + "[ends]\nstart = { position = [0.0, 0.0], tangent = [1.0, 0.0], normal = [0.0, 1.0] }\n"
       "end = { position = [1.0, 0.0] }\n", "space curves"),
    ("torus_knot_in_2d", VALID + '[initial]\nshape = "torus_knot"\n', "dimension = 3"),
    ("helix_zero_turns", SPATIAL + '[initial]\nshape = "helix"\nturns = 0\n',
     ":14: initial.turns: expected a non-zero number of turns (negative: a left-handed helix)"),
    # not a knot: the (2, 4) "knot" is the (1, 2) one traced twice (the README promises a (p, q) torus knot)
    ("torus_knot_not_coprime", SPATIAL.replace("closed = false", "closed = true").split("[ends]")[0]
     + '[initial]\nshape = "torus_knot"\np = 2\nq = 4\n',
     ":12: initial.q: expected p and q without a common factor (a torus knot), got p = 2, q = 4: that curve runs "
     "2 times around the (1, 2) torus knot"),
    ("shooting_b_in_2d", VALID + '[initial]\nshape = "shooting"\na = [0.0, 0.0]\nb = [0.0, 0.0, 1.0]\nc = 1.0\n',
     "initial.b"),
    ("cap_below_the_first_mesh", VALID + "[solver]\nintervals = 64\nmax_intervals = 8\n",
     ":14: solver.max_intervals: expected an integer from solver.intervals = 64 (the first mesh"),
]


def test_an_end_normal_of_any_length_is_normalised(tmp_problem):
    # the README: tangents and normals are normalised (the refusal of a slanted normal used to say "unit vector")
    text = SPATIAL.replace("tangent = [1.0, 0.0, 0.0] }", "tangent = [2.0, 0.0, 0.0], normal = [0.0, 3.0, 0.0] }", 1)
    start = oe.load_problem(tmp_problem(text, "n.toml")).ends["start"]
    assert np.allclose(start["tangent"], [1, 0, 0], rtol=0, atol=1e-15)
    assert np.allclose(start["normal"], [0, 1, 0], rtol=0, atol=1e-15)


@pytest.mark.parametrize("name,text,expected", BAD_3D, ids=[b[0] for b in BAD_3D])
def test_bad_spatial_input_exit_2(name, text, expected, tmp_problem, tmp_path, capsys):
    path = tmp_problem(text, f"{name}.toml")
    assert main(["solve", str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert expected in err, err
    assert "Traceback" not in err and not (tmp_path / "out").exists()


def test_bench_without_the_problem_files_says_where_to_run_it(tmp_path, capsys):
    assert main(["bench", "--quick", "--problems", str(tmp_path), "-o", str(tmp_path / "b")]) == 2
    assert "--problems DIR" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()
    # a --problems DIR that lacks some of them: the folder and the missing files named
    (tmp_path / "figure_eight.toml").write_text((PROBLEMS / "figure_eight.toml").read_text())
    assert main(["bench", "--quick", "--problems", str(tmp_path), "-o", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert f"{tmp_path} has no paper_planar_3fold_k1.toml, paper_planar_5fold_k3.toml, pinned_pinned.toml" in err, err
    assert "figure_eight" not in err


def test_bench_refuses_an_unusable_output_folder_before_the_run(tmp_path, capsys, monkeypatch):
    """-o an existing file: exit 2 with the reason at once, not an "internal error" after the whole run (36 s
    with --quick, 4 minutes without); a run that fails leaves no folder it created, one that succeeds keeps it."""
    from ocp_elastica import bench

    runs = []
    monkeypatch.setattr(bench, "_run",
                        lambda config, out_dir, directory: runs.append(out_dir) or int(out_dir.name != "ok"))
    (tmp_path / "file").write_text("")
    for target in (tmp_path / "file", tmp_path / "file" / "sub"):
        assert main(["bench", "--quick", "-o", str(target)]) == 2
        err = capsys.readouterr().err
        assert "not a folder" in err and "internal error" not in err, err
    assert runs == []
    assert main(["bench", "--quick", "-o", str(tmp_path / "new" / "failed")]) == 1  # _run's 1: no reference
    assert not (tmp_path / "new").exists()
    assert main(["bench", "--quick", "-o", str(tmp_path / "ok")]) == 0 and (tmp_path / "ok").is_dir()


# ------------------------------------------------------------------------------------- faults (issue 16)
import os
import signal
import stat
from pathlib import Path

from ocp_elastica.interrupt import ENVIRONMENT, PHASES

PINNED = str(PROBLEMS / "pinned_pinned.toml")


def cli(*args, env=None, **kwargs):
    """The command as a user runs it (a fresh interpreter, Ctrl-C with its default meaning)."""
    return subprocess.run([sys.executable, "-m", "ocp_elastica", *args], capture_output=True, text=True, timeout=300,
                          env={**os.environ, **(env or {})},
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL), **kwargs)


def one_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith("ocp-elastica: [")]  # progress
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.fixture
def small_tmpfs(tmp_path):
    """A 120 KB file system (room for the JSON of pinned_pinned, not for its PNG as well)."""
    mount = tmp_path / "small"
    mount.mkdir()
    try:
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=120k", "tmpfs", str(mount)], capture_output=True)
    except OSError:
        pytest.skip("no mount command: cannot make a small file system")
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here (needs root): {done.stderr.decode().strip()}")
    yield mount
    subprocess.run(["umount", str(mount)], check=True)


def test_full_file_system_writes_nothing_and_says_so_in_one_line(small_tmpfs):
    run = cli("solve", PINNED, "-o", str(small_tmpfs / "out"))
    assert run.returncode == 1
    line = one_line(run.stderr)
    assert "No space left on device" in line and "nothing written" in line
    assert list(small_tmpfs.iterdir()) == []  # no JSON, no PNG, no temporaries, not even the folder
    again = cli("solve", PINNED, "-o", str(small_tmpfs / "out"), "--no-plot")  # the JSON alone fits
    assert again.returncode == 0 and [p.name for p in (small_tmpfs / "out").iterdir()] == ["pinned_pinned.json"]


def test_full_stdout_writes_nothing_and_says_so(tmp_path):
    with open("/dev/full", "w") as full:
        run = subprocess.run([sys.executable, "-m", "ocp_elastica", "solve", PINNED, "-o", str(tmp_path / "out")],
                             stdout=full, stderr=subprocess.PIPE, text=True, timeout=300)
    assert run.returncode == 1
    assert "No space left on device" in one_line(run.stderr)
    assert not (tmp_path / "out").exists()


def test_closed_stdout_is_not_an_error(tmp_path):
    # `ocp-elastica solve FILE | head -1` with head already gone: the reader end is closed before anything is written
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "ocp_elastica", "solve", PINNED, "-o", str(out), "--no-plot"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.stdout.close()
    err = proc.stderr.read()
    assert proc.wait(timeout=300) == 0
    assert all(line.startswith("ocp-elastica: [") for line in err.splitlines())  # progress only, no error
    assert (out / "pinned_pinned.json").is_file()


def _unusable(tmp_path, kind):
    if kind == "regular file":
        (tmp_path / "f").write_text("x")
        return tmp_path / "f", "is not a folder"
    if kind == "parent is a file":
        (tmp_path / "f").write_text("x")
        return tmp_path / "f" / "sub" / "dir", "not a folder"
    if kind == "read-only folder":
        if os.geteuid() == 0:
            pytest.skip("root writes into read-only folders")
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
        return ro / "out", "Permission denied"
    path = {"/proc/xyz": "/proc/xyz", "/sys/kernel": "/sys/kernel"}[kind]
    if not os.path.isdir(os.path.dirname(path)):
        pytest.skip(f"no {os.path.dirname(path)} here")
    return path, "cannot be written"


@pytest.mark.parametrize("kind", ["regular file", "parent is a file", "read-only folder", "/proc/xyz", "/sys/kernel"])
def test_unusable_output_folder_is_an_input_error_before_the_solve(tmp_path, kind, capsys, monkeypatch):
    out, expected = _unusable(tmp_path, kind)
    import ocp_elastica.refinement as refinement

    monkeypatch.setattr(refinement, "Solver", None)  # the solve must not start
    assert main(["solve", PINNED, "-o", str(out)]) == 2
    captured = capsys.readouterr()
    line = one_line(captured.err)
    assert expected in line and str(out) in line and "-o" in line
    assert captured.out == ""
    assert sorted(p.name for p in tmp_path.iterdir()) in ([], ["f"], ["ro"])


def _guess_case(tmp_path, name):
    """A solution file broken in one way, and the words the message must contain."""
    good = json.loads((tmp_path / "good.json").read_text())
    n = len(good["s"])
    target = tmp_path / f"{name}.json"
    edits = {
        "wrong length": (lambda d: d.update(position=d["position"][:-3]), "'position' has"),
        "one point": (lambda d: d.update({k: d[k][:1] for k in ("s", "position", "tangent", "curvature")}),
                      "at least 2 samples"),
        "position is a string": (lambda d: d.update(position="abc"), "'position' must be a non-empty list"),
        "empty arrays": (lambda d: d.update(s=[], position=[], tangent=[], curvature=[]), "empty list"),
        "missing tangent": (lambda d: d.pop("tangent"), "missing 'tangent'"),
        "NaN in s": (lambda d: d["s"].__setitem__(n // 2, float("nan")), "NaN"),
        "reversed s": (lambda d: d.update(s=d["s"][::-1]), "strictly increasing"),
        "constant s": (lambda d: d.update(s=[1.0] * n), "strictly increasing"),
        "s not from 0": (lambda d: d.update(s=[v + 1.0 for v in d["s"]]), "start at 0"),
        "dimension disagrees": (lambda d: d.update(dimension=3), "'dimension' is 3"),
        "3-D for 2-D": (lambda d: d.update(position=[p + [0.0] for p in d["position"]],
                                           tangent=[t + [0.0] for t in d["tangent"]],
                                           curvature=[[k, 0.0] for k in d["curvature"]], dimension=3),
                        "3-D solution for a 2-D problem"),
        "bad multipliers": (lambda d: d["multipliers"].update(a="x"), "multipliers.a"),
    }
    if name in edits:
        edit, words = edits[name]
        edit(good)
        target.write_text(json.dumps(good))
        return target, words
    if name == "top level list":
        target.write_text("[1, 2, 3]")
        return target, "top level, got a list"
    if name == "top level null":
        target.write_text("null")
        return target, "got null"
    if name == "not JSON":
        target.write_text("root:x:0:0:root:/root:/bin/bash\n")
        return target, "not JSON"
    if name == "folder":
        return tmp_path, "not a regular file (it is a folder)"
    if name == "device":
        return Path("/dev/zero"), "not a regular file (it is a device)"
    if name == "FIFO":
        os.mkfifo(target)
        return target, "not a regular file (it is a FIFO)"
    raise KeyError(name)


GUESS_CASES = ["wrong length", "one point", "position is a string", "empty arrays", "missing tangent", "NaN in s",
               "reversed s", "constant s", "s not from 0", "dimension disagrees", "3-D for 2-D", "bad multipliers",
               "top level list", "top level null", "not JSON", "folder", "device", "FIFO"]


@pytest.fixture(scope="module")
def good_solution(tmp_path_factory):
    out = tmp_path_factory.mktemp("good")
    assert main(["solve", str(PROBLEMS / "figure_eight.toml"), "-o", str(out), "--no-plot", "-q",
                 "--no-refine"]) in (0, 1)
    return (out / "figure_eight.json").read_text()


@pytest.mark.parametrize("name", GUESS_CASES)
def test_bad_guess_file_is_an_input_error(tmp_path, tmp_problem, capsys, good_solution, name):
    (tmp_path / "good.json").write_text(good_solution)
    target, words = _guess_case(tmp_path, name)
    path = tmp_problem(VALID.replace("turning_number = 1", "turning_number = 0")
                       + f'[initial]\nshape = "file"\npath = "{target}"\n', "guess.toml")
    out = tmp_path / "out"
    assert main(["solve", str(path), "-o", str(out)]) == 2
    line = one_line(capsys.readouterr().err)
    assert "initial.path" in line and words in line and str(path) in line, line
    assert not out.exists()


def test_good_guess_file_still_starts_a_solve(tmp_path, tmp_problem, good_solution):
    (tmp_path / "good.json").write_text(good_solution)
    path = tmp_problem(VALID.replace("turning_number = 1", "turning_number = 0").replace(
        'profile = "sinusoid"\namplitude = 1.0\noffset = 1.5\nphase = 4.1314', 'profile = "constant"\nvalue = 1.0')
        + '[initial]\nshape = "file"\npath = "good.json"\n', "guess.toml")
    assert main(["solve", str(path), "-o", str(tmp_path / "out"), "--no-plot", "-q"]) == 0


def test_guess_file_of_a_problem_in_another_folder_survives_command_line_options(tmp_path, good_solution,
                                                                                   monkeypatch):
    """A relative problem path (``solve sub/p.toml``) whose guess file is relative to it: every command-line
    option re-validates the problem (Problem.replace), which must not join the folder to the already resolved
    path a second time (it used to: 'sub/sub/good.json': does not exist, exit 2)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "good.json").write_text(good_solution)
    (tmp_path / "sub" / "guess.toml").write_text(VALID.replace("turning_number = 1", "turning_number = 0").replace(
        'profile = "sinusoid"\namplitude = 1.0\noffset = 1.5\nphase = 4.1314', 'profile = "constant"\nvalue = 1.0')
        + '[initial]\nshape = "file"\npath = "good.json"\n')
    assert main(["solve", "sub/guess.toml", "-o", "out", "--no-plot", "-q", "--tol", "1e-6"]) == 0
    problem = oe.load_problem("sub/guess.toml")
    assert Path(problem.initial.path) == Path("sub/good.json")
    assert problem.replace(solver__tol=1e-6).initial.path == problem.initial.path
    (tmp_path / "sub" / "other.json").write_text(good_solution)  # a new path is relative to the problem file
    assert Path(problem.replace(initial__path="other.json").initial.path) == Path("sub/other.json")


EXTREME = [
    ("curve.length", 'length = "6*pi"', "length = 1e308", "from 1e-06 to 1e+12"),  # its range, not any number's
    ("curve.length", 'length = "6*pi"', "length = 5e-324", "from 1e-06 to 1e+12"),
    ("curve.length", 'length = "6*pi"', "length = 1e13", "from 1e-06 to 1e+12"),
    ("curve.length", 'length = "6*pi"', "length = 1e-7", "from 1e-06 to 1e+12"),
    ("stiffness.amplitude", "amplitude = 1.0", "amplitude = 1e308", "at most 1e+50"),
    ("stiffness.phase", "phase = 4.1314", "phase = 1e300", "at most 1e+06"),
    ("solver.max_iter", "phase = 4.1314", "phase = 4.1314\n[solver]\nmax_iter = 100000000000000000000",
     "from 1 to 1000000"),
    ("solver.max_iter", "phase = 4.1314", f"phase = 4.1314\n[solver]\nmax_iter = {2**63 - 1}", "from 1 to 1000000"),
    ("curve.turning_number", "turning_number = 1", f"turning_number = {2**63 - 1}", "to 1000000"),
    ("output.samples", "phase = 4.1314", "phase = 4.1314\n[output]\nsamples = 1000000", "from 2 to 100001"),
]


@pytest.mark.parametrize("field,old,new,expected", EXTREME, ids=[f"{e[0]}: {e[2][-24:]}" for e in EXTREME])
def test_numbers_outside_their_range_are_input_errors(tmp_problem, tmp_path, capsys, field, old, new, expected):
    path = tmp_problem(VALID.replace(old, new))
    assert main(["solve", str(path), "-o", str(tmp_path / "out")]) == 2
    line = one_line(capsys.readouterr().err)
    assert field in line and expected in line, line
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("value,expected", [("5e-324", "at least 1e-50"), ("1e308", "at most 1e+50")])
def test_constant_stiffness_outside_its_range(tmp_problem, tmp_path, capsys, value, expected):
    path = tmp_problem(VALID.replace('profile = "sinusoid"\namplitude = 1.0\noffset = 1.5\nphase = 4.1314',
                                     f'profile = "constant"\nvalue = {value}'))
    assert main(["solve", str(path), "-o", str(tmp_path / "out")]) == 2
    line = one_line(capsys.readouterr().err)
    assert "stiffness.value" in line and expected in line


def test_samples_beyond_the_cap_from_the_command_line(tmp_path, capsys):
    assert main(["solve", PINNED, "-o", str(tmp_path / "out"), "--samples", "1000000"]) == 2
    assert "output.samples" in one_line(capsys.readouterr().err)


def test_a_huge_key_is_cut_in_the_message(tmp_problem, tmp_path, capsys):
    path = tmp_problem(VALID.replace("[stiffness]", "x" * 5_000_000 + " = 1\n[stiffness]"))
    assert main(["solve", str(path), "-o", str(tmp_path / "out")]) == 2
    line = one_line(capsys.readouterr().err)
    assert len(line) < 500 and "5000000 characters" in line


def test_certificate_does_not_depend_on_the_output_samples(tmp_path):
    figures = []
    for samples in ("2", "401", "1001"):
        assert main(["solve", str(PROBLEMS / "paper_planar_3fold_k1.toml"), "-o", str(tmp_path / samples),
                     "--no-plot", "-q", "--samples", samples]) == 0
        data = json.loads((tmp_path / samples / "paper_planar_3fold_k1.json").read_text())
        assert len(data["s"]) == int(samples)
        figures.append((data["certificate"]["deviation"], data["certificate"]["closure"], data["error_estimate"]))
    assert figures[0] == figures[1] == figures[2]


@pytest.mark.parametrize("name,changes", [("paper_planar_3fold_k1", {"solver__intervals": 16, "solver__refine": False}),
                                          ("figure_eight", {"solver__intervals": 12, "solver__degree": 3,
                                                            "solver__refine": False})])
def test_certificate_grid_is_dense_enough_for_the_mesh(name, changes):
    # the deviation inside an interval is a smooth function (the collocation error, of degree about d + 1):
    # d + 2 equally spaced points per interval find its maximum to a few per cent. Independent check: the
    # same re-integration compared on a uniform grid of 20001 output samples (measured ratios 0.97-1.00). Meshes
    # coarse enough for a deviation far above the re-integration's floor (~2e-13), where it is noise
    import numpy as np

    import ocp_elastica as oe
    from ocp_elastica.certificate import planar_certificate
    from ocp_elastica.stiffness import make_profile

    problem = oe.load_problem(PROBLEMS / f"{name}.toml").replace(output__samples=20001, **changes)
    sol = oe.solve(problem)
    tangent = np.asarray(sol.tangent)
    dense = planar_certificate(problem, make_profile(problem.stiffness, problem.closed),
                               np.asarray(sol.multipliers["a"]), sol.multipliers["c"], np.asarray(sol.s),
                               np.unwrap(np.arctan2(tangent[:, 1], tangent[:, 0])), np.asarray(sol.position))
    assert 0.9 * dense.deviation <= sol.certificate["deviation"] <= 1.01 * dense.deviation


@pytest.mark.parametrize("umask", [0o022, 0o077])
def test_outputs_get_the_mode_of_the_umask(tmp_path, umask):
    old = os.umask(umask)
    try:
        assert main(["solve", PINNED, "-o", str(tmp_path / "out"), "-q"]) == 0
    finally:
        os.umask(old)
    for name in ("pinned_pinned.json", "pinned_pinned.png"):
        assert stat.S_IMODE((tmp_path / "out" / name).stat().st_mode) == 0o666 & ~umask, name


@pytest.mark.parametrize("phase", PHASES)
def test_ctrl_c_in_every_phase_ends_in_130_with_nothing_written(tmp_path, phase):
    # the process interrupts itself at a known point of each phase (OCP_ELASTICA_INTERRUPT_AT): no sleeps
    out = tmp_path / "out"
    run = cli("solve", PINNED, "-o", str(out), env={ENVIRONMENT: phase})
    assert run.returncode == 130, (phase, run.returncode, run.stderr)
    assert one_line(run.stderr) == "ocp-elastica: interrupted; no output written"
    assert not out.exists()


def test_every_phase_is_reached_without_the_hook(monkeypatch, tmp_path):
    reached = []
    import importlib

    for module in ("ocp_elastica.cli", "ocp_elastica.solve", "ocp_elastica.refinement"):
        monkeypatch.setattr(importlib.import_module(module), "checkpoint", reached.append)
    assert main(["solve", PINNED, "-o", str(tmp_path), "-q"]) == 0
    assert set(reached) == set(PHASES)


def _swallowed_sigint(error=RuntimeError):
    """Ctrl-C as CasADi's C++ code meets it: the Python handler runs (KeyboardInterrupt) inside the call, and
    CasADi turns it into its own failure (cvodes: RuntimeError "rhs failed: KeyboardInterrupt"; Ipopt: a
    stopped solve). Returns a function that delivers a real SIGINT and swallows it like that."""
    def deliver():
        try:
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(1000):
                pass
        except KeyboardInterrupt:
            if error is not None:
                raise error("rhs failed: KeyboardInterrupt") from None
            return
        raise AssertionError("the SIGINT did not arrive")
    return deliver


class _InterruptedIpopt:
    """An Ipopt Function that is interrupted inside its run and returns what it had (as CasADi does)."""

    def __init__(self, solver):
        self.solver = solver

    def __call__(self, **kwargs):
        _swallowed_sigint(None)()
        return self.solver(**kwargs)

    def __getattr__(self, name):
        return getattr(self.solver, name)


@pytest.fixture
def sigint_delivered():
    """Ctrl-C reaches this process as Python's KeyboardInterrupt even when the suite runs as a background job
    (which inherits SIGINT ignored, and the command line keeps an ignored SIGINT ignored, as nohup expects)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.mark.parametrize("where", ["certificate's cvodes", "Ipopt", "build", "shooting guess's cvodes"])
def test_ctrl_c_that_casadi_turns_into_a_failure_still_ends_in_130(tmp_path, capsys, monkeypatch, where,
                                                                   sigint_delivered):
    import importlib

    solve_module = importlib.import_module("ocp_elastica.solve")
    certificate = importlib.import_module("ocp_elastica.certificate")
    guesses = importlib.import_module("ocp_elastica.guesses")
    problem_file = PINNED
    if where == "certificate's cvodes":
        real = certificate.integrate

        def integrate(*args, **kwargs):
            _swallowed_sigint()()
            return real(*args, **kwargs)

        monkeypatch.setattr(certificate, "integrate", integrate)
    elif where == "Ipopt":
        real = solve_module.cached_nlpsol
        monkeypatch.setattr(solve_module, "cached_nlpsol",
                            lambda *a, **k: (lambda built: (_InterruptedIpopt(built[0]), built[1]))(real(*a, **k)))
    elif where == "build":
        def transcribe(*args, **kwargs):
            _swallowed_sigint()()

        monkeypatch.setattr(solve_module, "transcribe", transcribe)
    else:
        problem_file = str(PROBLEMS / "paper_planar_3fold_k1_shooting.toml")

        def integrate(*args, **kwargs):
            _swallowed_sigint()()

        monkeypatch.setattr(guesses, "integrate", integrate)
    out = tmp_path / "out"
    assert main(["solve", problem_file, "-o", str(out), "--no-plot"]) == 130
    assert one_line(capsys.readouterr().err) == "ocp-elastica: interrupted; no output written"
    assert not out.exists()


# ------------------------------------------------------------------------------------- friction (issue 12 §5)
def test_version():
    run = cli("--version")
    assert run.returncode == 0 and run.stdout.strip() == f"ocp-elastica {__import__('ocp_elastica').__version__}"


def test_failure_advice_fits_the_run(tmp_problem, tmp_path):
    import ocp_elastica as oe
    from ocp_elastica.solve import failure_advice

    minimize = oe.load_problem(tmp_problem(VALID + "[solver]\nmax_iter = 1\n", "m.toml"))
    stationary = minimize.replace(solver__mode="stationary")
    assert "minimize" not in failure_advice(minimize) and "torus_knot" not in failure_advice(minimize)
    assert 'solver.mode = "minimize"' in failure_advice(stationary)
    near_pi = oe.load_problem(PROBLEMS / "holonomy_circle_constant.toml").replace(curve__holonomy=3.0)
    assert "torus_knot" in failure_advice(near_pi)
    assert "torus_knot" not in failure_advice(near_pi.replace(curve__holonomy=1.0))
    assert "torus_knot" not in failure_advice(near_pi.replace(initial__shape="torus_knot"))
    sol = oe.solve(minimize)  # a real failed minimize run: its message has no minimize advice
    assert sol.status == "not_converged" and "minimize" not in sol.message and "initial guess" in sol.message


def test_summary_says_why_there_is_no_estimate_and_what_is_gated(tmp_problem, tmp_path, capsys):
    path = tmp_problem(VALID + "[solver]\nmax_iter = 1\n", "m.toml")
    assert main(["solve", str(path), "-o", str(tmp_path / "a"), "--no-plot"]) == 1
    out = capsys.readouterr().out
    assert "error estimate   none (no solve converged (3 tried); see the message)" in out  # two halvings
    assert main(["solve", str(path), "-o", str(tmp_path / "b"), "--no-plot", "--no-refine"]) == 1
    out = capsys.readouterr().out
    assert "error estimate   none (no solve converged (1 tried); see the message)" in out
    assert main(["solve", str(PROBLEMS / "rod3d_free_tangent.toml"), "-o", str(tmp_path / "c"), "--no-plot"]) == 0
    lines = {line.split()[0]: line for line in capsys.readouterr().out.splitlines() if line.startswith("  ")}
    assert "reintegration" in lines["residuals"] and "gated" in lines["residuals"]
    assert "euler_lagrange" not in lines["residuals"] and "equiv1" not in lines["residuals"]
    assert "euler_lagrange" in lines["not"] and "equiv1" in lines["not"]
    # the estimate line names the largest gated estimate of the JSON (Λ and the constants count: not a family)
    data = json.loads((tmp_path / "c" / "rod3d_free_tangent.json").read_text())
    estimate = data["error_estimate"]
    field = max(estimate, key=lambda k: estimate[k])
    assert f"worst gated field {field} {estimate[field]:.2e}" in lines["error"]


def test_resolve_with_a_whole_end_table_says_why_and_how():
    import ocp_elastica as oe

    solver = oe.Solver(oe.load_problem(PROBLEMS / "clamped_gaussian_bump.toml"))
    with pytest.raises(ValueError, match=r"ends\.end\.tangent dropped.*ends__end__position="):
        solver.solve(ends__end={"position": [0.4, 0.0]})
    assert solver.solve(ends__end__position=[0.4, 0.0]).status == "solved"


def test_problem_tables_have_attribute_access():
    import copy
    import pickle

    import ocp_elastica as oe

    p = oe.load_problem(PROBLEMS / "pinned_pinned.toml")
    assert p.curve.length == p.curve["length"] == 1.0
    assert p.ends.end.position == [0.5, 0.0] and p.solver.degree == 5
    with pytest.raises(AttributeError, match="no field 'lenght'"):
        p.curve.lenght
    assert copy.deepcopy(p) == p and pickle.loads(pickle.dumps(p)) == p
    assert json.loads(json.dumps(p.to_dict())) == p.to_dict()


@pytest.mark.parametrize("stiffness", [
    'profile = "table"\ns = [0.0, 5.0, 10.0, 15.0, "6*pi"]\nvalues = [1.0, 2.0, 1.5, 1.2, 1.8]',
    'profile = "sinusoid"\namplitude = 0.5\noffset = 1.5\nwavenumber = 0.9'])
def test_closed_curve_with_a_stiffness_jump_at_the_closure_is_solved(tmp_problem, tmp_path, stiffness):
    # decided once for every profile: ϱ need not be periodic on a closed curve; it then jumps at γ(0) = γ(L)
    import ocp_elastica as oe

    path = tmp_problem(VALID.split("[stiffness]")[0] + "[stiffness]\n" + stiffness + "\n", "jump.toml")
    problem = oe.load_problem(path)
    sol = oe.solve(problem)
    assert sol.status == "solved", sol.message
    assert abs(sol.stiffness[0] - sol.stiffness[-1]) > 0.1  # the jump is there
    assert sol.turning_number == 1


def test_a_failed_rename_leaves_none_of_the_outputs(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "pinned_pinned.png").mkdir(parents=True)  # the PNG cannot replace a folder: the JSON must go too
    (out / "pinned_pinned.png" / "keep").write_text("x")
    assert main(["solve", PINNED, "-o", str(out)]) == 1
    assert "cannot write the outputs" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["pinned_pinned.png"]


def test_quiet_prints_only_the_status_line_of_the_summary(tmp_path, capsys):
    # README: -q silences the progress and cuts the summary to its first line
    assert main(["solve", PINNED, "-o", str(tmp_path / "o"), "--no-plot", "-q"]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith("SOLVED: pinned_pinned") and captured.out.count("\n") == 1
    assert "energy B" not in captured.out and captured.err == ""
    assert main(["solve", PINNED, "-o", str(tmp_path / "o"), "--no-plot"]) == 0
    assert "  energy B " in capsys.readouterr().out


def test_a_failed_rename_names_the_output_file_not_the_folder(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "pinned_pinned.json").mkdir(parents=True)  # -o itself is a fine folder: the JSON's name is taken
    assert main(["solve", PINNED, "-o", str(out), "--no-plot", "-q"]) == 1
    err = capsys.readouterr().err
    assert f"({out / 'pinned_pinned.json'}: Is a directory); nothing written" in err, err
    assert sorted(p.name for p in out.iterdir()) == ["pinned_pinned.json"]


@pytest.mark.parametrize("sig, code, says", [(signal.SIGINT, 130, "interrupted"),
                                             (signal.SIGTERM, 143, "terminated (SIGTERM)")], ids=["ctrl-c", "sigterm"])
def test_a_real_signal_inside_ipopt_ends_cleanly(tmp_path, sig, code, says):
    # the process says when it enters Ipopt (OCP_ELASTICA_ANNOUNCE_AT) and a real signal is sent from outside
    # right then: it arrives inside Ipopt's C++ code (CasADi then warns "KeyboardInterruptException") or in the
    # few Python steps before it; a Ctrl-C must end in 130 (the deterministic hooks above cover each phase alone).
    # A SIGTERM (kill PID, a batch system's time-out) ended the process at once (exit -15), leaving the -o folder
    # it had created; now it is handled as a Ctrl-C is, by the same path: nothing written, one line, exit 143
    from ocp_elastica.interrupt import ANNOUNCE

    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "ocp_elastica", "solve", str(PROBLEMS / "holonomy_torus_knot.toml"),
                             "-o", str(out), "-q"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, ANNOUNCE: "ipopt"},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert proc.stderr.readline() == "entering ipopt\n"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == code, err
    assert err.strip().splitlines()[-1] == f"ocp-elastica: {says}; no output written", err
    assert "Traceback" not in err and not out.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name, options, output", [("pp.json", [], "pp.json"), ("pp.png", [], "pp.png"),
                                                   ("pp.csv", ["--formats", "csv"], "pp.csv")])
def test_an_output_that_is_the_problem_file_itself_is_refused(tmp_path, capsys, name, options, output):
    # a problem file named pp.json (or pp.png, or pp.csv with the csv export) solved into its own folder was
    # replaced by its solution (exit 0): the input destroyed without a word
    problem = tmp_path / name
    problem.write_text(Path(PINNED).read_text())
    before = problem.read_bytes()
    assert main(["solve", str(problem), "-o", str(tmp_path), "-q", *options]) == 2
    assert capsys.readouterr().err == (f"ocp-elastica: invalid input (-o): the output {tmp_path / output} is the "
                                       "problem file itself, which it would overwrite: name the problem file pp.toml "
                                       "or choose another -o; nothing written\n")
    assert problem.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == [name]
    assert main(["solve", str(problem), "-o", str(tmp_path / "elsewhere"), "-q", "--no-plot", *options]) == 0


@pytest.mark.parametrize("command", [["explore", "--count", "3"], ["continue", "--parameter", "curve.holonomy", "--to",
                                                                   "2.5"]])
def test_a_sigterm_ends_explore_and_continue_as_their_ctrl_c_in_143(tmp_path, command):
    # explore and continue were killed at once by SIGTERM (exit -15, the -o folder left empty); now they end as
    # on Ctrl-C, writing what they finished (an index that says interrupted), with exit 143
    from ocp_elastica.interrupt import ANNOUNCE

    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "ocp_elastica", command[0], str(PROBLEMS / "holonomy_torus_knot.toml"),
                             *command[1:], "-o", str(out), "-q", "--no-plot"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, ANNOUNCE: "ipopt"},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert proc.stderr.readline() == "entering ipopt\n"
    proc.send_signal(signal.SIGTERM)
    so, err = proc.communicate(timeout=300)
    assert proc.returncode == 143, err
    assert "INTERRUPTED: 0 " in so and "Traceback" not in err, (so, err)
    index = out / f"holonomy_torus_knot_{'explore' if command[0] == 'explore' else 'branch'}.json"
    data = json.loads(index.read_text())
    assert data["interrupted"] is True
    if command[0] == "continue":  # the branch's reason names the SIGTERM (it said "interrupted (Ctrl-C)")
        assert data["reason"] == "interrupted (SIGTERM)", data["reason"]


def test_a_sigterm_where_ctrl_c_is_ignored_still_ends_the_process(tmp_path):
    # nohup and a non-interactive shell's background jobs ignore SIGINT: a SIGTERM turned into a SIGINT would be
    # lost there and the solve would run on; it keeps its default meaning instead
    from ocp_elastica.interrupt import ANNOUNCE

    proc = subprocess.Popen([sys.executable, "-m", "ocp_elastica", "solve", str(PROBLEMS / "holonomy_torus_knot.toml"),
                             "-o", str(tmp_path / "out"), "-q"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, ANNOUNCE: "ipopt"},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    assert proc.stderr.readline() == "entering ipopt\n"
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=300)
    assert proc.returncode == -signal.SIGTERM


@pytest.mark.parametrize("args, says", [
    (["solve", str(PROBLEMS / "pinned_pinned.toml"), "--tol", "abc"],
     "ocp-elastica solve: error: argument --tol: invalid float value: 'abc' (options: ocp-elastica solve --help)"),
    (["explore", str(PROBLEMS / "pinned_pinned.toml"), "--count", "1.5"],
     "ocp-elastica explore: error: argument --count: invalid int value: '1.5' (options: ocp-elastica explore --help)"),
    (["sovle", "x.toml"], "ocp-elastica: error: argument COMMAND: invalid choice: 'sovle'"),
    ([], "ocp-elastica: error: the following arguments are required: COMMAND (options: ocp-elastica --help)"),
])
def test_a_malformed_command_line_is_one_line_naming_the_argument(args, says):
    # argparse printed its usage block above the error; the error alone, with where the options are, is enough
    r = cli(*args)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and r.stderr.startswith(says), r.stderr


@pytest.mark.parametrize("command", [["solve", "{p}"], ["explore", "{p}", "--count", "2"],
                                     ["continue", "{p}", "--parameter", "curve.length", "--to", "1.1"],
                                     ["sweep", "{p}", "--vary", "curve.length=1:2:2"], ["bench", "--quick"]],
                         ids=lambda c: c[0])
def test_an_empty_output_folder_is_refused(command, tmp_path, monkeypatch, capsys):
    # -o "" (an unset shell variable in -o "$OUT") wrote into the current folder
    monkeypatch.chdir(tmp_path)
    args = [a.format(p=PROBLEMS / "pinned_pinned.toml") for a in command]
    with pytest.raises(SystemExit) as exit_:
        main([*args, "-o", ""])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert f"ocp-elastica {command[0]}: error: argument -o/--output-dir: expected a folder, got an empty name" in err
    assert err.count("\n") == 1 and list(tmp_path.iterdir()) == []
