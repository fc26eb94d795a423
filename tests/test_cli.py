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
    assert data["error_estimate"] is None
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
    ("table_not_periodic", VALID.split("[stiffness]")[0]
     + '[stiffness]\nprofile = "table"\ns = [0.0, 5.0, 10.0, "6*pi"]\nvalues = [1.0, 2.0, 1.5, 1.2]\n', "periodic"),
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


def test_error_names_the_line(tmp_problem, capsys):
    path = tmp_problem(VALID.replace("offset = 1.5", "offset = \"x\""))
    assert main(["solve", str(path)]) == 2
    err = capsys.readouterr().err
    line = next(i for i, l in enumerate(VALID.splitlines(), 1) if l.startswith("offset"))
    assert f"p.toml:{line}: stiffness.offset" in err


def test_missing_problem_file(tmp_path, capsys):
    assert main(["solve", str(tmp_path / "absent.toml")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_ctrl_c_stops_cleanly_without_output(tmp_path):
    # SIGINT during the build or during Ipopt (CasADi turns it into an Ipopt stop): exit 130, a message, no files
    import signal
    import time

    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "ocp_elastica", "solve", str(PROBLEMS / "holonomy_torus_knot.toml"),
                             "-o", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(2.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130
    assert "interrupted; no output written" in err and "Traceback" not in err
    assert not out.exists()


def test_wild_shooting_guess_fails_clearly(tmp_problem, tmp_path, capsys):
    path = tmp_problem(VALID + '[initial]\nshape = "shooting"\na = [1e150, 1e150]\nc = 1e150\n', "wild.toml")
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
    assert "initial" in err and "shooting guess could not be integrated" in err and "CV_TOO_MUCH_WORK" in err
    assert not (tmp_path / "o").exists()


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
    ("shooting_b_in_2d", VALID + '[initial]\nshape = "shooting"\na = [0.0, 0.0]\nb = [0.0, 0.0, 1.0]\nc = 1.0\n',
     "initial.b"),
]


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
