"""More than one answer: [initial] tries, deflation and the explore command (issue 11 §2)."""

import dataclasses
import json
import math
import os
import signal
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

import ocp_elastica as oe
from conftest import PROBLEMS
from ocp_elastica.tries import SHAPE_TOL, same_curve, starts

R3 = math.sqrt(3) / 2

# the strip: clamped–clamped with a stiff Gaussian bump, ends 0.6·L apart, tangents ±60° (up, then down)
STRIP = """\
description = "clamped-clamped strip with a Gaussian bump, tangents +-60 degrees"
[curve]
dimension = 2
closed = false
length = 1.0
[stiffness]
profile = "gaussian"
offset = 1.0
bumps = [{ amplitude = 4.0, center = 0.5, width = 0.08 }]
[ends]
start = { position = [0.0, 0.0], tangent = [0.5, 0.8660254037844386] }
end = { position = [0.6, 0.0], tangent = [0.5, -0.8660254037844386] }
[initial]
shape = "arc"
"""


def cli(*args, env=None):
    """The command as a user runs it (a fresh interpreter, Ctrl-C with its default meaning)."""
    return subprocess.run([sys.executable, "-m", "ocp_elastica", *args], capture_output=True, text=True, timeout=600,
                          env={**os.environ, **(env or {})},
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def crests(sol) -> int:
    """Turning points of the height y(s): 1 for an arch, 3 for a W."""
    y = np.asarray(sol.position)[:, 1]
    return int(np.count_nonzero(np.diff(np.sign(np.diff(y)))))


def euler_mode_energy(n: int, gap: float, length: float = 1.0, rho: float = 1.0) -> float:
    """L·B of the n-th pinned–pinned Euler elastica with end gap ``gap``·L (rigid loading): m from
    2E(m)/K(m) − 1 = gap, L·B = 8n²ϱK(E − (1 − m)K) (NOTES.md), with scipy's elliptic integrals."""
    m = brentq(lambda m: 2 * ellipe(m) / ellipk(m) - 1 - gap, 1e-12, 1 - 1e-12)
    K, E = ellipk(m), ellipe(m)
    return 8 * n * n * rho * K * (E - (1 - m) * K)


# ------------------------------------------------------------------ tries
def test_the_strip_with_tries_answers_the_arch_and_reports_the_w(tmp_path):
    # one guess of the list (a mode-2 perturbation of the arc) reaches a W; minimize must answer the arch, the
    # lowest-energy stable curve, and the summary must name the other
    path = tmp_path / "strip.toml"
    path.write_text(STRIP)
    run = cli("solve", str(path), "-o", str(tmp_path / "out"), "--tries", "8", "--no-plot")
    assert run.returncode == 0, run.stderr
    sol = oe.Solution.load(tmp_path / "out" / "strip.json")
    single = oe.solve(oe.load_problem(path).replace(initial__shape="line"))  # the arch, one solve from the line
    assert sol.status == "solved" and crests(sol) == 1
    assert sol.energy == pytest.approx(single.energy, rel=1e-9)
    assert len(sol.alternatives) == 2 and sol.tries["run"] == 8 and sol.tries["certified"] == 8
    arch, w = sol.alternatives
    assert arch["answer"] and not w["answer"] and arch["energy"] == sol.energy
    assert w["energy"] > 5 * arch["energy"] and w["status"] == "solved"
    assert arch["index"] == 0 and arch["stable"] is True and sol.stability["index"] == 0
    assert {e["alternative"] for e in sol.tries["list"]} == {0, 1}
    assert oe.problem_from_dict(sol.problem).initial == {"shape": "arc", "tries": 8}  # the file's, with --tries
    line = next(x for x in run.stdout.splitlines() if x.strip().startswith("tries"))
    assert "found 2 distinct curves" in line and f"{arch['energy']:.6g} (stable, the answer)" in line
    assert f"{w['energy']:.6g} (" in line and "found 2 distinct curves" in run.stdout.splitlines()[0]


def test_stationary_tries_answer_the_default_guess_and_list_the_others():
    problem = oe.load_problem(PROBLEMS / "pinned_pinned.toml").replace(solver__mode="stationary", initial__tries=3)
    sol = oe.solve(problem)
    first = sol.tries["list"][0]
    assert first["status"] == "solved" and sol.energy == first["energy"]
    assert "this is the one from the default guess" in sol.message
    energies = [e["energy"] * sol.length for e in sol.alternatives]
    assert energies == pytest.approx([euler_mode_energy(1, 0.5), euler_mode_energy(2, 0.5)], rel=1e-8)
    assert [e["index"] for e in sol.alternatives] == [0, 1]


def test_figure_eight_tries_give_one_curve_modulo_the_sliding_start():
    # constant ϱ, closed: the perturbed tries land on the figure-eight with other start points (its slide is a
    # zero mode); quotiented by the shift, exactly one distinct curve, with the closed-form energy
    problem = oe.load_problem(PROBLEMS / "figure_eight.toml").replace(initial__tries=4)
    sol = oe.solve(problem)
    assert sol.status == "solved" and sol.tries["certified"] == 4
    assert len(sol.alternatives) == 1 and sol.alternatives[0]["found_by"] == [t.label for t in starts(problem, 4)]
    assert sol.energy * sol.length == pytest.approx(56.21980487066069, rel=1e-8)


def test_circle_3fold_tries_give_one_curve():
    problem = oe.load_problem(PROBLEMS / "circle_3fold.toml").replace(initial__tries=3)
    sol = oe.solve(problem)
    assert len(sol.alternatives) == 1 and sol.alternatives[0]["index"] == 0
    assert sol.energy == pytest.approx(2 * math.pi ** 2 * 9 * 2.0 / 5.0, rel=1e-9)


def test_same_curve_tells_the_modes_apart_and_quotients_the_slide():
    fig8 = oe.load_problem(PROBLEMS / "figure_eight.toml")
    from ocp_elastica.tries import attempt

    plan = starts(fig8, 4)
    a, b = (attempt(fig8, plan[k]).solution for k in (0, 3))
    # the two start points differ (a slide), so a pointwise comparison of κ(s) (even up to its sign) would call
    # them different: by 10× the shape tolerance at least
    ka, kb = np.asarray(a.curvature), np.asarray(b.curvature)
    gap = min(np.max(np.abs(ka - kb)), np.max(np.abs(ka + kb))) / np.max(np.abs(ka))
    assert gap > 10 * SHAPE_TOL
    assert same_curve(a, b)
    # a mirror image (θ, x, y) → (−θ, x, −y) is the same shape, also where ϱ is not symmetric (no reversal)
    rod = oe.solve(oe.load_problem(PROBLEMS / "sinusoid_open_pinned_clamped.toml"))
    c = rod.collocation
    flip = np.array([-1.0, 1.0, -1.0])
    mirror = dataclasses.replace(rod, collocation={**c, "nodes": (np.asarray(c["nodes"]) * flip[:, None]).tolist(),
                                                   "end": (np.asarray(c["end"]) * flip).tolist(),
                                                   # ϱκ = −⟨Ja, γ⟩ + c mirrored: (a₁, a₂, c) → (a₁, −a₂, −c)
                                                   "constants": (np.asarray(c["constants"]) * [1.0, -1.0, -1.0]).tolist()})
    assert mirror.evaluate([0.3])["position"][0, 1] == pytest.approx(-rod.evaluate([0.3])["position"][0, 1])
    assert same_curve(rod, mirror)
    pinned = oe.load_problem(PROBLEMS / "pinned_pinned.toml")
    one = oe.solve(pinned)
    two = oe.solve(pinned.replace(curve__length=1.0 + 1e-3))  # another problem: another energy
    assert same_curve(one, one) and not same_curve(one, two)


def test_starts_are_deterministic_from_the_seed():
    problem = oe.load_problem(PROBLEMS / "pinned_pinned.toml")
    a, b = starts(problem, 6), starts(problem, 6)
    c = starts(problem, 6, seed=1)
    assert [s.label for s in a] == ["the guess (arc)", "shape line"] + [f"perturbation {n} (seed 0)" for n in range(1, 5)]
    assert all(np.array_equal(x.coefficients, y.coefficients) for x, y in zip(a[2:], b[2:]))
    assert not np.allclose(a[2].coefficients, c[2].coefficients)


def test_one_try_is_the_plain_solve():
    problem = oe.load_problem(PROBLEMS / "pinned_pinned.toml")
    sol = oe.solve(problem.replace(initial__tries=1))
    assert sol.alternatives is None and sol.tries is None
    assert "tries" not in problem.initial and "seed" not in problem.initial  # absent = today's behaviour


# ------------------------------------------------------------------ deflation and explore
def test_explore_finds_the_first_two_euler_modes_with_their_index(tmp_path):
    out = tmp_path / "out"
    run = cli("explore", str(PROBLEMS / "pinned_pinned.toml"), "--count", "2", "-o", str(out))
    assert run.returncode == 0, run.stderr
    index = json.loads((out / "pinned_pinned_explore.json").read_text())
    assert index["found"] == 2 and not index["interrupted"]
    assert sorted(p.name for p in out.iterdir()) == ["pinned_pinned_1.json", "pinned_pinned_2.json",
                                                     "pinned_pinned_explore.json", "pinned_pinned_explore.png"]
    for n, row in enumerate(index["curves"], 1):
        sol = oe.Solution.load(out / row["file"])
        assert sol.status == "solved" and sol.stability["index"] == n - 1 == row["index"]
        assert sol.energy * sol.length == pytest.approx(euler_mode_energy(n, 0.5), rel=1e-8)
        assert row["energy"] == sol.energy
        # the n-th mode's force a₁ = ϱ(2nK/L)²
        m = brentq(lambda m: 2 * ellipe(m) / ellipk(m) - 1.5, 1e-12, 1 - 1e-12)
        assert abs(sol.multipliers["a"][0]) == pytest.approx((2 * n * ellipk(m)) ** 2, rel=1e-7)
    assert "deflated solve" in run.stderr and "FOUND: 2 of 2 distinct curves" in run.stdout


def test_explore_finds_the_holonomy_loop_from_its_own_circle():
    # a closed space curve with a holonomy (square in its equations: deflated). The first deflated solve, from the
    # file's tilted circle, reaches the loop that minimize certifies; its polish on the undeflated system (Ipopt,
    # with the stationary closure's branch row) ran into its iteration limits when that row was 126 there
    # (unscaled), and explore went on to other starts (B = 8.7889 from the figure-eight) without finding it
    from ocp_elastica.explore import explore

    problem = oe.load_problem(PROBLEMS / "holonomy_circle_constant.toml")
    found = explore(problem, 1)
    assert found.log[0]["start"] == "the guess (circle)" and found.log[0]["status"] == "new"
    (sol,) = found.solutions
    least = oe.solve(problem)  # the minimize transcription: another NLP, the same curve
    assert sol.status == "solved" == least.status and sol.solver["mode"] == "stationary"
    assert sol.energy == pytest.approx(least.energy, rel=1e-8)  # 4.761588136 (README, Shipped problems)
    assert sol.holonomy == pytest.approx(1.0, abs=1e-8) and sol.stability["index"] == 0


def test_deflation_moves_off_a_known_root():
    # the deflated Newton iteration started at a known root must not return it
    from ocp_elastica.explore import Deflated
    from ocp_elastica.tries import start_solver

    problem = oe.load_problem(PROBLEMS / "pinned_pinned.toml").replace(solver__mode="stationary")
    plan = starts(problem, 3)
    base = start_solver(problem, plan[0])
    deflated = Deflated(base, 4)
    states, controls, G = base.geometry.initial_point(base)
    w0 = base.layout.join_w(states[:, :-1], states[:, -1], controls, G)
    root = deflated.solve(w0)  # nothing deflated yet: the plain Newton iteration, mode 1
    assert root is not None and root[-3] == pytest.approx((2 * ellipk(brentq(
        lambda m: 2 * ellipe(m) / ellipk(m) - 1.5, 1e-12, 1 - 1e-12))) ** 2 / 1.0, rel=1e-8)
    deflated.deflate(root)
    again = deflated.solve(root + 1e-6)
    assert again is None or np.sqrt(np.mean((again[deflated.index] - root[deflated.index]) ** 2)) > 1e-2


def test_explore_ctrl_c_keeps_the_curves_found(tmp_path):
    out = tmp_path / "out"
    run = cli("explore", str(PROBLEMS / "pinned_pinned.toml"), "--count", "3", "-o", str(out), "--no-plot",
              env={"OCP_ELASTICA_INTERRUPT_AT": "deflation"})
    assert run.returncode == 130, run.stderr
    index = json.loads((out / "pinned_pinned_explore.json").read_text())
    assert index["interrupted"] and index["found"] == 1
    assert oe.Solution.load(out / "pinned_pinned_1.json").status == "solved"
    assert sorted(p.name for p in out.iterdir()) == ["pinned_pinned_1.json", "pinned_pinned_explore.json"]
    assert "interrupted" in run.stderr and "Traceback" not in run.stderr


def test_tries_ctrl_c_writes_the_best_of_the_finished_tries(tmp_path):
    """SIGINT as try 2 starts (the test hook): the one finished try's certified curve is written, its message
    says the tries were interrupted after 1 of 4, exit 130; it is the arch of a plain single solve."""
    path = tmp_path / "strip.toml"
    path.write_text(STRIP)
    out = tmp_path / "out"
    run = cli("solve", str(path), "-o", str(out), "--tries", "4", "--no-plot", env={"OCP_ELASTICA_INTERRUPT_AT": "tries"})
    assert run.returncode == 130, run.stderr
    assert "Traceback" not in run.stderr
    assert sorted(p.name for p in out.iterdir()) == ["strip.json"]  # no temporaries, nothing half-written
    sol = oe.Solution.load(out / "strip.json")
    assert sol.status == "solved" and sol.message.startswith("interrupted (Ctrl-C) after 1 of 4 tries")
    assert sol.tries["interrupted"] and sol.tries["run"] == 1 and sol.tries["count"] == 4
    assert len(sol.alternatives) == 1 and sol.alternatives[0]["found_by"] == ["the guess (arc)"]
    single = oe.solve(oe.load_problem(path))
    assert abs(sol.energy - single.energy) <= 1e-10 * single.energy and crests(sol) == 1


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["ctrl-c", "sigterm"])
def test_tries_ctrl_c_from_outside_keeps_the_tries_that_finished(tmp_path, sig, code):
    """A real SIGINT sent while try 3 runs (after the hook announces its start): the tries that finished are kept
    (at least 1 and 2, the guess and the line, both giving the arch), the arch is the answer, exit 130. A SIGTERM
    is handled as Ctrl-C: the same, exit 143 (it was 130, the SIGTERM unsaid, while a SIGTERM that wrote nothing
    gave 143)."""
    path = tmp_path / "strip.toml"
    path.write_text(STRIP)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "ocp_elastica", "solve", str(path), "-o", str(out), "--tries",
                             "8", "--no-plot", "-q"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "OCP_ELASTICA_ANNOUNCE_AT": "tries"},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    seen = 0
    while seen < 2:
        line = proc.stderr.readline()
        assert line, "the process ended before try 3"
        seen += line.strip() == "entering tries"
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=600)
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr
    sol = oe.Solution.load(out / "strip.json")
    run = sol.tries["run"]
    said = "SIGTERM" if sig == signal.SIGTERM else "Ctrl-C"  # the message names what stopped it
    assert 2 <= run < 8 and sol.message.startswith(f"interrupted ({said}) after {run} of 8 tries")
    assert sol.status == "solved" and crests(sol) == 1
    planned = [st.label for st in starts(oe.load_problem(path), 8)]
    assert [t["label"] for t in sol.tries["list"]] == planned[:run]
    assert all(t["alternative"] is not None for t in sol.tries["list"])  # each finished try was compared
    assert sorted(p.name for p in out.iterdir()) == ["strip.json"]


def test_tries_ctrl_c_before_any_certified_try_writes_nothing(tmp_path):
    path = tmp_path / "strip.toml"
    path.write_text(STRIP)
    out = tmp_path / "out"
    run = cli("solve", str(path), "-o", str(out), "--tries", "4", env={"OCP_ELASTICA_INTERRUPT_AT": "ipopt"})
    assert run.returncode == 130 and "no output written" in run.stderr and "Traceback" not in run.stderr
    assert not out.exists()


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("value, expected", [("0", "initial.tries"), ("65", "initial.tries"), ("-3", "initial.tries")])
def test_bad_tries_on_the_command_line(tmp_path, value, expected):
    out = tmp_path / "new"
    run = cli("solve", str(PROBLEMS / "pinned_pinned.toml"), "-o", str(out), "--tries", value)
    assert run.returncode == 2 and expected in run.stderr and "Traceback" not in run.stderr
    assert not out.exists()


@pytest.mark.parametrize("args, expected", [(["solve", "--tries", "two"], "--tries"),
                                            (["solve", "--tries", "1.5"], "--tries"),
                                            (["explore", "--count", "0"], "--count"),
                                            (["explore", "--count", "-1"], "--count"),
                                            (["explore", "--count", "65"], "--count"),
                                            (["explore", "--count", "x"], "--count")])
def test_bad_counts_exit_2_naming_the_argument(tmp_path, args, expected):
    out = tmp_path / "new"
    run = cli(args[0], str(PROBLEMS / "pinned_pinned.toml"), "-o", str(out), *args[1:])
    assert run.returncode == 2 and expected in run.stderr and "Traceback" not in run.stderr
    assert not out.exists()


@pytest.mark.parametrize("line, expected", [("tries = 0", "expected an integer from 1 to 64"),
                                            ("tries = 1000", "expected an integer from 1 to 64"),
                                            ("tries = 2.5", "expected an integer"),
                                            ("tries = \"many\"", "expected an integer"),
                                            ("seed = -1", "initial.seed")])
def test_bad_tries_in_the_file(tmp_path, line, expected):
    path = tmp_path / "strip.toml"
    path.write_text(STRIP + line + "\n")
    with pytest.raises(oe.ProblemError, match=expected) as info:
        oe.load_problem(path)
    assert "initial." in str(info.value) and str(path) in str(info.value)


def test_tries_and_seed_in_the_file_validate_back(tmp_path):
    path = tmp_path / "strip.toml"
    path.write_text(STRIP + "tries = 3\nseed = 7\n")
    problem = oe.load_problem(path)
    assert problem.initial["tries"] == 3 and problem.initial["seed"] == 7
    assert oe.problem_from_dict(problem.to_dict()).initial == problem.initial


@pytest.mark.parametrize("count", [0, 65, 2.5, "2", True])
def test_explore_of_the_api_refuses_a_count_outside_1_to_64(count):
    # 0 and 65 were searched for (the CLI refuses both); "2" and 2.5 failed inside with a TypeError
    from ocp_elastica.explore import explore

    with pytest.raises(ValueError, match=rf"^explore: count: expected an integer from 1 to 64, got {count!r}$"):
        explore(oe.load_problem(PROBLEMS / "pinned_pinned.toml"), count)


def test_a_try_without_a_certified_curve_lists_no_energy():
    # the straight line cannot reach pinned ends half a length apart within 15 iterations: that try stops
    # not_converged, and its iterate's energy (0 for the line) must not be listed beside the curves' energies
    problem = oe.load_problem(PROBLEMS / "pinned_pinned.toml").replace(initial__tries=2, solver__max_iter=15)
    sol = oe.solve(problem)
    arc, line = sol.tries["list"]
    assert line["label"] == "shape line" and line["status"] != "solved"
    assert line["energy"] is None and line["alternative"] is None
    assert arc["status"] == "solved" and arc["energy"] == sol.energy > 0
    assert sol.tries["certified"] == 1


def test_only_the_own_guess_is_retried_on_halved_meshes():
    # a first mesh where Ipopt does not converge is halved and solved again from the guess (twice) for the
    # problem's own guess; another try's guess that fails there is a poor start: with the retries, the line
    # of pinned_pinned ran 500 iterations on 64, 128 and 256 intervals (15 s of `--tries 3`), now on 64 only
    from ocp_elastica.refinement import RETRIES
    from ocp_elastica.tries import Start, attempt

    problem = oe.load_problem(PROBLEMS / "pinned_pinned.toml").replace(solver__max_iter=2)
    own = attempt(problem, Start("the guess (arc)"))
    line = attempt(problem, Start("shape line", shape="line"))
    assert own.solution.status == line.solution.status == "not_converged"
    assert [h["intervals"] for h in own.solution.mesh["history"]] == [64 * 2 ** k for k in range(RETRIES + 1)]
    assert [h["intervals"] for h in line.solution.mesh["history"]] == [64]


def test_a_curve_started_one_stiffness_period_later_is_the_same_curve():
    """The paper's 3-fold file: ϱ = sin(s + ξ) + 1.5 on L = 6π repeats after L/3, so a solution started 2π further
    along is the same curve (a symmetry of the problem). 16 tries reported four distinct curves, B = 1.1708 and
    three times B = 5.356909, the same curve started at its three stiffness periods (their κ equal to 4e-12 after
    the shift L/3 or 2L/3). Now two, the second found by ≥ 3 tries; the shifts are the periods of ϱ only."""
    from conftest import problem

    sol = oe.solve(problem("paper_planar_3fold_k1", initial__tries=16))
    energies = [e["energy"] for e in sol.alternatives]
    assert len(energies) == 2 and energies[0] == pytest.approx(1.1708024551734544, rel=1e-9)
    assert len(sol.alternatives[1]["found_by"]) >= 3
    from ocp_elastica.tries import period_shifts
    assert period_shifts(sol) == [0.0, 1 / 3, 2 / 3]
    loop = oe.solve(problem("closed_table_stiffness"))  # one period of ϱ on [0, L]: no shift but none
    assert period_shifts(loop) == [0.0]
