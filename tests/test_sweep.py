"""Parameter sweeps: specs and plans, answers against the closed form and fresh solves, resumption, failures,
a killed worker, Ctrl-C, the pool, a real Dask LocalCluster, the CLI and the [sweep] table."""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

import ocp_elastica as oe
from ocp_elastica.sweep import STATUSES, SweepError, Vary, plan_sweep

from conftest import PROBLEMS, ROOT

PLANAR = PROBLEMS / "paper_planar_3fold_k1.toml"


def exact_energy(amplitude: float, offset: float = 1.5, length: float = 6 * math.pi) -> float:
    """Constant-moment curve on whole periods (NOTES.md): B = 2π²k²/∫ϱ⁻¹ ds, ∫ϱ⁻¹ = L/√(c₀² − A²), k = 1."""
    return 2 * math.pi ** 2 * math.sqrt(offset ** 2 - amplitude ** 2) / length


def cli(*args: str, cwd: Path = ROOT, timeout: float = 240) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OCP_ELASTICA_CACHE": "off"}
    return subprocess.run([sys.executable, "-m", "ocp_elastica", "sweep", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


def point_files(out: Path) -> list[Path]:
    return sorted((out / "points").glob("p*.json"))


# ------------------------------------------------------------------------------------------ specs and plans
def test_vary_parses_ranges_and_arithmetic():
    v = Vary.parse("curve.length=4*pi:8*pi:5")
    assert v.name == "curve.length" and v.count == 5
    np.testing.assert_allclose(v.values(), np.linspace(4 * math.pi, 8 * math.pi, 5), rtol=0, atol=0)
    assert Vary.parse("stiffness.amplitude=0.5:0.5:1").values().tolist() == [0.5]


@pytest.mark.parametrize("text, fragment", [
    ("stiffness.amplitude=1:0:3", "reversed range"),
    ("stiffness.amplitude=1:1:3", "empty range"),
    ("stiffness.amplitude=0:1:0", "at least 1"),
    ("stiffness.amplitude=0:1:-1", "at least 1"),
    ("stiffness.amplitude=0:1:2.5", "positive integer"),
    ("stiffness.amplitude=0:1:1", "COUNT = 1"),
    ("stiffness.amplitude=0:x:3", "START and STOP"),
    ("stiffness.amplitude=0:inf:3", "START and STOP"),
    ("stiffness.amplitude", "NAME=START:STOP:COUNT"),
])
def test_bad_ranges_name_the_argument(text, fragment):
    with pytest.raises(SweepError) as err:
        Vary.parse(text)
    assert err.value.argument == f"--vary {text}" and fragment in err.value.message


@pytest.mark.parametrize("vary, argument, fragment", [
    (["nope=0:1:2"], "--vary nope", "no such field"),
    (["amplitude=0:1:2"], "--vary amplitude", "stiffness.amplitude"),
    (["curve.lenght=0:1:2"], "--vary curve.lenght", "did you mean curve.length?"),  # a typo: the closest match
    (["curve.closed=0:1:2"], "--vary curve.closed", "not a numeric field"),
    (["name=0:1:2"], "--vary name", "not a numeric field"),
    (["curve.turning_number=1:2:3"], "--vary curve.turning_number=1:2:3", "integer field"),
    (["curve.length=1:2:2", "curve.length=1:3:2"], "--vary curve.length", "more than once"),
])
def test_bad_names(vary, argument, fragment):
    with pytest.raises(SweepError) as err:
        plan_sweep(oe.load_problem(PLANAR), vary)
    assert err.value.argument == argument and fragment in err.value.message


@pytest.mark.parametrize("vary, fragment", [
    (Vary("curve.length", "a", 25, 3), "START must be a number, got 'a'"),  # was: Unknown format code 'g'
    (Vary("curve.length", 15, None, 3), "STOP must be a number, got None"),
    (Vary("curve.length", 15, 25, 2.5), "COUNT must be an integer, got 2.5"),
    (Vary("curve.length", 15, 25, "3"), "COUNT must be an integer, got '3'"),
    (Vary("curve.length", True, 25, 3), "START must be a number, got True"),
])
def test_a_vary_of_the_api_with_wrong_types_is_a_sweep_error(vary, fragment):
    with pytest.raises(SweepError) as err:
        plan_sweep(oe.load_problem(PLANAR), [vary])
    assert err.value.argument == "--vary curve.length" and err.value.message == fragment
    assert len(plan_sweep(oe.load_problem(PLANAR), [Vary("curve.length", 15, np.float64(25), np.int64(3))]).points) == 3


@pytest.mark.parametrize("single", ["curve.length=15:25:3", Vary("curve.length", 15, 25, 3)])
def test_a_single_spec_instead_of_a_list_is_a_sweep_error_saying_so(tmp_path, single):
    # a string was parsed character by character: "--vary c: expected NAME=START:STOP:COUNT"
    for call in (lambda: plan_sweep(oe.load_problem(PLANAR), single),
                 lambda: oe.run_sweep(oe.load_problem(PLANAR), single, tmp_path / "out", workers=1)):
        with pytest.raises(SweepError) as err:
            call()
        assert err.value.argument == "--vary" and "expected a list of specs, got the single" in err.value.message
        assert "curve.length=15" in err.value.message and "write [spec]" in err.value.message
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("workers", [0, -1, 2.5, True])
def test_run_sweep_refuses_a_worker_count_that_is_not_positive_before_writing(tmp_path, workers):
    # 0 and -1 ran silently (on all cores, in this process), 2.5 failed with a TypeError after writing sweep.json
    with pytest.raises(SweepError) as err:
        oe.run_sweep(oe.load_problem(PLANAR), ["curve.length=15:25:3"], tmp_path / "out", workers=workers)
    assert err.value.argument == "--workers" and f"got {workers!r}" in err.value.message
    assert not (tmp_path / "out").exists()


def test_large_sweeps_need_yes_and_are_not_materialised():
    p = oe.load_problem(PLANAR)
    t0 = time.perf_counter()
    with pytest.raises(SweepError) as err:
        plan_sweep(p, ["stiffness.amplitude=0:1:10000", "curve.length=15:25:1000"])
    assert err.value.argument == "--yes" and "10,000,000" in err.value.message
    assert time.perf_counter() - t0 < 30  # a bound against building 10⁷ problems, not a timing goal


def test_zip_needs_equal_counts():
    p = oe.load_problem(PLANAR)
    with pytest.raises(SweepError, match="same COUNT"):
        plan_sweep(p, ["stiffness.amplitude=0:1:3", "curve.length=15:25:4"], "zip")
    plan = plan_sweep(p, ["stiffness.amplitude=0:1:3", "curve.length=15:25:3"], "zip")
    assert [pt.values for pt in plan.points] == [{"stiffness.amplitude": 0.0, "curve.length": 15.0},
                                                 {"stiffness.amplitude": 0.5, "curve.length": 20.0},
                                                 {"stiffness.amplitude": 1.0, "curve.length": 25.0}]


def test_grid_order_is_a_snake_through_neighbours():
    p = oe.load_problem(PLANAR)
    plan = plan_sweep(p, ["stiffness.amplitude=0:1:3", "curve.length=15:25:4", "stiffness.offset=2:3:2"])
    assert len(plan.points) == 24 and sorted(plan.order) == list(range(24))
    steps = [np.abs(np.subtract(np.unravel_index(a, plan.shape), np.unravel_index(b, plan.shape))).sum()
             for a, b in zip(plan.order, plan.order[1:])]
    assert steps == [1] * 23  # each step changes one value by one grid step
    assert plan.points[7].values == {"stiffness.amplitude": 0.0, "curve.length": 25.0, "stiffness.offset": 3.0}


def test_command_line_specs_replace_the_whole_sweep_table_combine_included(tmp_problem):
    # was: --vary replaced the table's specs but kept its combine = "zip": two --vary without --zip ran 2 zipped
    # points instead of the documented default grid of 4, and COUNTs 2 and 3 were refused as "--zip: every --vary
    # needs the same COUNT" although --zip was never given
    table = '\n[sweep]\nvary = ["stiffness.amplitude=0.3:0.6:2", "curve.length=18:19:2"]\ncombine = "zip"\n'
    p = oe.load_problem(tmp_problem(PLANAR.read_text() + table))
    own = plan_sweep(p)
    assert own.combine == "zip" and own.shape is None and len(own.points) == 2
    given = plan_sweep(p, ["stiffness.amplitude=0.3:0.6:2", "curve.length=18:19:3"])
    assert given.combine == "grid" and given.shape == (2, 3) and len(given.points) == 6
    assert plan_sweep(p, ["stiffness.amplitude=0.3:0.6:2", "curve.length=18:19:2"], "zip").shape is None


def test_vector_elements_and_integer_fields():
    p = oe.load_problem(PROBLEMS / "pinned_pinned.toml")
    plan = plan_sweep(p, ["ends.end.position[0]=0.3:0.5:3", "solver.intervals=16:32:2"])
    point = plan.points[3]
    assert point.values == {"ends.end.position[0]": 0.4, "solver.intervals": 32}
    q = p.replace(**point.changes)
    assert q.ends["end"]["position"][0] == 0.4 and q.solver["intervals"] == 32
    assert q.ends["end"]["position"][1] == p.ends["end"]["position"][1]


def test_points_are_grouped_by_variable_layout():
    """End positions and holonomy values are NLP parameters (re-solved warm); neither changes the variable
    layout: one group each, in snake order, so each point starts from its neighbour."""
    p = oe.load_problem(PROBLEMS / "pinned_pinned.toml")
    plan = plan_sweep(p, ["ends.end.position[0]=0.3:0.5:3"])
    assert len({pt.group for pt in plan.points}) == 1 and plan.order == [0, 1, 2]
    q = oe.load_problem(PROBLEMS / "holonomy_circle_constant.toml")
    plan = plan_sweep(q, ["curve.holonomy=0.5:1.5:3", "curve.length=6:7:2"])
    assert len({pt.group for pt in plan.points}) == 1 and plan.order == [0, 1, 3, 2, 4, 5]


# ------------------------------------------------------------------------------------------ answers
def test_sweep_matches_the_closed_form_and_fresh_solves(tmp_path):
    """Energy along the amplitude of ϱ = A sin(s + ξ) + 1.5 on L = 6π: B(A) = π√(2.25 − A²)/3 (constant-moment
    curves), at the re-solved points to the solver's tol; and two points equal fresh single solves to 1e-10."""
    p = oe.load_problem(PLANAR)
    vary = ["stiffness.amplitude=0.3:1.8:6"]
    result = oe.run_sweep(p, vary, tmp_path, workers=1)
    t = result.table()
    assert list(t["status"]) == ["solved"] * 4 + ["invalid"] * 2 and result.failed == 2 and not result.ok
    assert set(t["status"]) <= set(STATUSES)
    amplitudes = t["stiffness.amplitude"][:4]
    exact = np.array([exact_energy(a) for a in amplitudes])
    np.testing.assert_allclose(t["energy"][:4], exact, rtol=1e-9)  # tol 1e-8, estimates ≈ 1e-13
    np.testing.assert_allclose(t["c"][:4], exact / math.pi, rtol=1e-8)  # c = 2πk/∫ϱ⁻¹ = B/(πk), k = 1
    plan = plan_sweep(p, vary)
    for i in (1, 3):
        fresh = oe.solve(p.replace(**plan.points[i].changes))
        assert abs(fresh.energy - t["energy"][i]) <= 1e-10 * fresh.energy
    sol = oe.Solution.load(tmp_path / "points" / "p0000002.json")
    assert sol.status == "solved" and sol.certificate["passed"] and sol.error_estimate is not None
    assert sol.extra["sweep"]["energy"] == sol.energy == t["energy"][2]
    assert sol.problem["stiffness"]["amplitude"] == pytest.approx(0.9)
    bad = json.loads((tmp_path / "points" / "p0000005.json").read_text())
    assert bad["status"] == "invalid" and "stiffness" in bad["message"]
    header = (tmp_path / "sweep.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["stiffness.amplitude", "status", "energy", "a1"]
    assert (tmp_path / "sweep.png").stat().st_size > 0


def test_resolves_use_each_points_own_parameters(tmp_path):
    """Two varied fields on a grid, re-solved in snake order on one build: every point's energy is that of
    its own amplitude and length (fresh solves of two corners; all six energies distinct)."""
    p = oe.load_problem(PLANAR)
    vary = ["stiffness.amplitude=0.4:0.8:2", "curve.length=16:20:3"]
    t = oe.run_sweep(p, vary, tmp_path, workers=1, plot=True).table()
    assert set(t["status"]) == {"solved"}
    assert t["solve_seconds"].shape == (6,) and len(set(np.round(t["energy"], 9))) == 6
    plan = plan_sweep(p, vary)
    for i in (0, 5):
        fresh = oe.solve(p.replace(**plan.points[i].changes))
        assert abs(fresh.energy - t["energy"][i]) <= 1e-10 * fresh.energy


def test_a_field_baked_into_the_nlp_gets_a_new_build_at_every_value(tmp_path):
    """End tangents are baked into the NLP (positions and the holonomy are parameters): a sweep of a tangent
    component builds a solver per value, never re-solves the previous one; each curve leaves along its own
    tangent and its energy is a fresh solve's."""
    p = oe.load_problem(PROBLEMS / "clamped_gaussian_bump.toml")
    vary = ["ends.end.tangent[1]=0:0.6:3"]
    t = oe.run_sweep(p, vary, tmp_path, workers=1, plot=False).table()
    assert set(t["status"]) == {"solved"}
    for pt in plan_sweep(p, vary).points:
        sol = oe.Solution.load(tmp_path / "points" / f"p{pt.index:07d}.json")
        want = np.array([1.0, pt.values["ends.end.tangent[1]"]]) / math.hypot(1.0, pt.values["ends.end.tangent[1]"])
        np.testing.assert_allclose(sol.tangent[-1], want, atol=1e-9)
        fresh = oe.solve(p.replace(**pt.changes))
        assert abs(fresh.energy - sol.energy) <= 1e-10 * fresh.energy


def test_the_stability_index_is_a_column_when_the_file_asks_for_it(tmp_path):
    # the constant-moment curves are the energy minimisers of their turning number (NOTES.md): index 0; without
    # solver.stability the column is empty (NaN), never a made-up 0
    p = oe.load_problem(PLANAR)
    on = oe.run_sweep(p.replace(solver__stability=True), ["stiffness.amplitude=0.4:0.8:2"], tmp_path / "on",
                      workers=1, plot=False).table()
    assert list(on["stability_index"]) == [0, 0]
    off = oe.run_sweep(p, ["stiffness.amplitude=0.4:0.8:2"], tmp_path / "off", workers=1, plot=False).table()
    assert np.all(np.isnan(off["stability_index"]))


def test_a_sweep_honours_the_files_tries_as_a_single_solve_does(tmp_path):
    # was: [initial] tries was ignored inside a sweep (one warm re-solve per point): the point files had
    # tries = alternatives = null where oe.solve of the same problem ran the tries and listed the curves
    p = oe.load_problem(PROBLEMS / "pinned_pinned.toml").replace(initial__tries=3)
    vary = ["ends.end.position[0]=0.4:0.5:2"]
    t = oe.run_sweep(p, vary, tmp_path, workers=1, plot=False).table()
    exact = [8 * ellipk(m) * (ellipe(m) - (1 - m) * ellipk(m))  # mode 1 of the pinned–pinned elastica (NOTES.md)
             for m in (brentq(lambda m, g=g: 2 * ellipe(m) / ellipk(m) - 1 - g, 1e-12, 1 - 1e-12) for g in (0.4, 0.5))]
    np.testing.assert_allclose(t["energy"], exact, rtol=1e-9)
    cold = oe.solve(p.replace(**plan_sweep(p, vary).points[0].changes))
    sol = oe.Solution.load(tmp_path / "points" / "p0000000.json")
    assert sol.tries["run"] == cold.tries["run"] == 3 and sol.tries["certified"] == cold.tries["certified"]
    assert [e["energy"] for e in sol.alternatives] == pytest.approx([e["energy"] for e in cold.alternatives],
                                                                    rel=1e-12)


def test_a_varied_initial_guess_is_each_points_own_start(tmp_path):
    # was: the guess is no part of the NLP, so a sweep of a guess field re-solved the previous point's curve at
    # every point. Pinned–pinned (gap 0.5 L), stationary, from the shooting guess of the n-th Euler mode,
    # a = ((2nK)², 0): varying a₁ from mode 1's to mode 2's must give both modes, L·B = 8n²K(E − (1 − m)K)
    m = brentq(lambda m: 2 * ellipe(m) / ellipk(m) - 1 - 0.5, 1e-9, 1 - 1e-12)
    K, E = ellipk(m), ellipe(m)
    alpha = 2 * math.asin(math.sqrt(m))
    p = oe.load_problem(PROBLEMS / "pinned_pinned.toml").replace(
        solver__mode="stationary", initial={"shape": "shooting", "a": [(2 * K) ** 2, 0.0], "c": 0.0,
                                            "position": [0.0, 0.0], "tangent": [math.cos(alpha), math.sin(alpha)]})
    vary = [f"initial.a[0]={float((2 * K) ** 2)!r}:{float((4 * K) ** 2)!r}:2"]
    t = oe.run_sweep(p, vary, tmp_path, workers=1, plot=False).table()
    assert set(t["status"]) == {"solved"}
    exact = [8 * n * n * K * (E - (1 - m) * K) for n in (1, 2)]
    np.testing.assert_allclose(t["energy"], exact, rtol=1e-10)  # the second point is mode 2, not mode 1 again


# ------------------------------------------------------------------------------------------ resumption, failures
def test_rerun_skips_finished_points_and_retry_recomputes_failed(tmp_path):
    """solver.max_iter = 1 cannot converge: that point is recorded as not_converged and the sweep goes on."""
    p = oe.load_problem(PLANAR)
    vary = ["solver.max_iter=1:41:2"]
    first = oe.run_sweep(p, vary, tmp_path, workers=1)
    t = first.table()
    assert list(t["status"]) == ["not_converged", "solved"] and first.computed == 2
    assert "Ipopt stopped" in t["message"][0]
    again = oe.run_sweep(p, vary, tmp_path, workers=1)
    assert again.computed == 0 and list(again.table()["status"]) == ["not_converged", "solved"]
    retry = oe.run_sweep(p, vary, tmp_path, workers=1, retry_failed=True)
    assert retry.computed == 1
    (tmp_path / "points" / "p0000001.json").unlink()
    missing = oe.run_sweep(p, vary, tmp_path, workers=1)
    assert missing.computed == 1 and missing.table()["status"][1] == "solved"


def test_another_sweep_in_the_same_directory_is_refused(tmp_path):
    p = oe.load_problem(PLANAR)
    oe.run_sweep(p, ["stiffness.amplitude=0.3:0.6:2"], tmp_path, workers=1, plot=False)
    before = {f: f.stat().st_mtime_ns for f in tmp_path.rglob("*")}
    with pytest.raises(SweepError) as err:
        oe.run_sweep(p, ["stiffness.amplitude=0.3:0.7:2"], tmp_path, workers=1)
    assert err.value.argument == "-o" and "another sweep" in err.value.message
    assert {f: f.stat().st_mtime_ns for f in tmp_path.rglob("*")} == before


@pytest.mark.parametrize("taken, kind", [("sweep.csv", "folder"), ("sweep.png", "folder"), ("points", "file")])
def test_a_folder_or_file_in_the_way_of_the_outputs_is_refused_before_any_point(tmp_path, taken, kind):
    # was: every point computed and written, then "invalid input: -o DIR: cannot write there (Is a directory)"
    (tmp_path / taken).mkdir() if kind == "folder" else (tmp_path / taken).write_text("x")
    with pytest.raises(SweepError) as err:
        oe.run_sweep(oe.load_problem(PLANAR), ["stiffness.amplitude=0.3:0.6:2"], tmp_path, workers=1)
    assert err.value.argument == "-o" and str(tmp_path / taken) in err.value.message
    assert [f.name for f in tmp_path.iterdir()] == [taken]


@pytest.mark.parametrize("below", ["", "sub"])
def test_an_output_folder_that_is_a_file_is_refused_as_solve_refuses_it(tmp_path, capsys, below):
    # -o FILE (or FILE/sub) was "-o FILE: cannot write there (File exists)" / "(Not a directory)"; solve, explore
    # and continue say "output folder FILE is not a folder": the sweep now says the same, before any point
    (tmp_path / "afile").write_text("x")
    out = tmp_path / "afile" / below if below else tmp_path / "afile"
    from ocp_elastica.cli import main

    assert main(["sweep", str(PLANAR), "--vary", "stiffness.amplitude=0.3:0.6:2", "-o", str(out)]) == 2
    inside = f" is inside {tmp_path / 'afile'}, which is" if below else " is"
    assert capsys.readouterr().err == f"ocp-elastica sweep: invalid input: -o: output folder {out}{inside} not a folder\n"
    assert [f.name for f in tmp_path.iterdir()] == ["afile"]


def test_pool_matches_one_process_and_survives_a_killed_worker(tmp_path, monkeypatch):
    """Two spawned workers with one chunk each (5 and 4 points); one is killed (SIGKILL) once the first point
    is written, so its chunk has points left: the point it was solving is recorded as "error", the rest of its
    chunk goes to a replacement, every other point is solved with the same energy as in one process; a rerun
    with --retry-failed completes the sweep."""
    monkeypatch.setattr("ocp_elastica.sweep.CHUNKS_PER_WORKER", 1)
    p = oe.load_problem(PLANAR)
    vary = ["stiffness.amplitude=0.2:1.0:9"]
    here = oe.run_sweep(p, vary, tmp_path / "one", workers=1, plot=False).table()
    out = tmp_path / "pool"
    killed: list[int] = []

    def kill_one():
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not point_files(out):
            time.sleep(0.02)
        children = multiprocessing.active_children()
        if children:
            os.kill(children[0].pid, signal.SIGKILL)
            killed.append(children[0].pid)

    killer = threading.Thread(target=kill_one)
    killer.start()
    result = oe.run_sweep(p, vary, out, workers=2, plot=False)
    killer.join()
    assert killed
    t = result.table()
    errors = np.flatnonzero(t["status"] == "error")
    assert len(errors) <= 1 and np.all(t["status"][t["status"] != "error"] == "solved")
    if len(errors):  # the worker may have been between points
        assert "worker process died" in t["message"][errors[0]]
    ok = t["status"] == "solved"
    np.testing.assert_allclose(t["energy"][ok], here["energy"][ok], rtol=1e-10)
    assert len(point_files(out)) == 9
    final = oe.run_sweep(p, vary, out, workers=2, plot=False, retry_failed=True)
    assert final.ok and final.computed == len(errors)


def _children(pid: int) -> list[int]:
    """The pids of a process's children (Linux /proc)."""
    found = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        found += [int(c) for c in (task / "children").read_text().split()]
    return found


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads the process tree from Linux /proc")
def test_workers_end_when_their_coordinator_is_killed(tmp_path):
    # was: a sweep command killed by SIGTERM (timeout(1), a batch system) or SIGKILL left its spawned workers
    # running: they solved the rest of their chunks, wrote those points, then waited for tasks for ever, holding
    # the command's stdout and stderr open
    out = tmp_path / "out"
    args = [sys.executable, "-m", "ocp_elastica", "sweep", str(PLANAR), "--vary", "stiffness.amplitude=0.2:1.2:40",
            "-o", str(out), "--workers", "2", "--no-plot", "-q"]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OCP_ELASTICA_CACHE": "off"}
    proc = subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not point_files(out):
        time.sleep(0.02)
    workers = _children(proc.pid)
    assert point_files(out) and workers
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=60)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and any(Path(f"/proc/{w}").exists() for w in workers):
        time.sleep(0.1)
    alive = [w for w in workers if Path(f"/proc/{w}").exists()]
    for w in alive:
        os.kill(w, signal.SIGKILL)
    assert not alive
    assert 1 <= len(point_files(out)) < 40  # they stopped after their points in flight


def test_workers_that_die_at_start_up_end_the_sweep_with_the_reason(tmp_path):
    # a script without the main guard: each spawned worker imports it again and dies starting its own pool; the
    # coordinator replaced them for ever (the sweep hung, printing tracebacks). Now it gives up after two deaths.
    script = tmp_path / "noguard.py"
    script.write_text("import ocp_elastica as oe\n"
                      f"p = oe.load_problem({str(PROBLEMS / 'pinned_pinned.toml')!r})\n"
                      f"oe.run_sweep(p, ['ends.end.position[0]=0.4:0.6:3'], {str(tmp_path / 'out')!r}, workers=2)\n")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=60)
    assert run.returncode == 1
    last = run.stderr.strip().splitlines()[-1]
    assert last.startswith("ocp_elastica.sweep.SweepError: workers: the worker processes ended before taking a "
                           "point (2 of them, exit code 1;")
    assert 'if __name__ == "__main__":' in last and "workers=1" in last
    assert not list((tmp_path / "out").glob("points/*.json"))


def test_dask_local_cluster_runs_the_sweep(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    p = oe.load_problem(PLANAR)
    vary = ["stiffness.amplitude=0.3:0.9:3", "curve.length=6*pi:6*pi:1"]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        result = oe.run_sweep(p, vary, tmp_path, scheduler=cluster.scheduler_address, plot=False)
    t = result.table()
    assert result.ok and result.computed == 3
    np.testing.assert_allclose(t["energy"], [exact_energy(a) for a in (0.3, 0.6, 0.9)], rtol=1e-9)
    assert oe.Solution.load(tmp_path / "points" / "p0000001.json").certificate["passed"]


def test_a_dask_worker_with_several_threads_solves_its_tasks_one_at_a_time(tmp_path):
    # a worker started with the default thread count runs tasks in concurrent threads of one process; the tasks
    # of a process take turns (solves there once crashed the process: Ipopt and cvodes Functions shared)
    distributed = pytest.importorskip("dask.distributed")
    p = oe.load_problem(PLANAR)
    vary = ["stiffness.amplitude=0.2:0.9:12"]
    with distributed.LocalCluster(n_workers=1, threads_per_worker=4, processes=True,
                                  dashboard_address=":0") as cluster:
        result = oe.run_sweep(p, vary, tmp_path, scheduler=cluster.scheduler_address, plot=False)
    t = result.table()
    assert result.ok and result.computed == 12
    np.testing.assert_allclose(t["energy"], [exact_energy(a) for a in np.linspace(0.2, 0.9, 12)], rtol=1e-9)


def _drawn(monkeypatch, tmp_path, vary: list[str], combine: str = "grid") -> tuple:
    """The figure plot_sweep draws for made-up rows (energy = 1 + index, point 1 failed) and those energies."""
    from ocp_elastica import plotting
    from ocp_elastica.sweep_plot import plot_sweep

    figures = []
    monkeypatch.setattr(plotting, "png", lambda fig: figures.append(fig) or b"")
    plan = plan_sweep(oe.load_problem(PLANAR), vary, combine)
    table = [{**pt.values, "point": pt.index, "status": "error" if pt.index == 1 else "solved",
              "energy": None if pt.index == 1 else 1.0 + pt.index} for pt in plan.points]
    plot_sweep(plan, table, tmp_path / "sweep.png")
    energy = np.array([np.nan if r["energy"] is None else r["energy"] for r in table])
    return figures[0].axes[0], energy


def test_the_figure_draws_every_solved_energy_over_the_fields_that_move(monkeypatch, tmp_path):
    # was: a grid of two fields, one of them of a single value (START = STOP), drew a heat map one cell high,
    # which matplotlib leaves empty: a blank figure titled "5/6 points solved"
    ax, energy = _drawn(monkeypatch, tmp_path, ["stiffness.amplitude=0.5:0.5:1", "curve.length=15:25:6"])
    assert ax.get_xlabel() == "curve.length (stiffness.amplitude = 0.5)"
    line = ax.get_lines()[0]
    np.testing.assert_array_equal(line.get_xdata(), np.linspace(15, 25, 6))
    np.testing.assert_array_equal(line.get_ydata(), energy)
    # three fields, the middle one fixed: the heat map of the other two, rows the first
    ax, energy = _drawn(monkeypatch, tmp_path, ["stiffness.amplitude=0.3:0.6:2", "stiffness.offset=1.5:1.5:1",
                                               "curve.length=15:25:3"])
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("curve.length", "stiffness.amplitude")
    cells = ax.collections[0].get_array()
    np.testing.assert_array_equal(np.ma.filled(cells, np.nan).reshape(2, 3), energy.reshape(2, 3))
    np.testing.assert_array_equal(ax.get_lines()[0].get_xydata(), [[20.0, 0.3]])  # the failed point's cross


# ------------------------------------------------------------------------------------------ command line
def test_cli_sweep_progress_outputs_and_exit_codes(tmp_path):
    out = tmp_path / "out"
    r = cli(str(PLANAR), "--vary", "stiffness.amplitude=0.3:1.5:3", "-o", str(out), "--workers", "1")
    assert r.returncode == 1, r.stderr  # amplitude 1.5 is invalid
    assert "points/s" in r.stderr and "3/3 points" in r.stderr and "Traceback" not in r.stderr
    assert r.stdout.startswith("FAILED: 2/3 points solved, 1 failed")
    for written in (out / "sweep.json", f"{out / 'points'}/ (3 point files)", out / "sweep.csv", out / "sweep.png"):
        assert str(written) in r.stdout  # the final line names everything the sweep wrote
    assert {f.name for f in out.iterdir()} == {"points", "sweep.csv", "sweep.npz", "sweep.json", "sweep.png"}
    assert len(point_files(out)) == 3
    quiet = cli(str(PLANAR), "--vary", "stiffness.amplitude=0.3:1.5:3", "-o", str(out), "-q")
    assert quiet.returncode == 1 and quiet.stderr == "" and "(0 computed now)" in quiet.stdout


@pytest.mark.parametrize("args, fragment", [
    (["--vary", "nope=0:1:2"], "--vary nope: no such field"),
    (["--vary", "stiffness.amplitude=1:0:2"], "reversed range"),
    (["--vary", "stiffness.amplitude=0:1:0"], "COUNT must be at least 1"),
    (["--vary", "stiffness.amplitude=0:1:10000", "--vary", "curve.length=15:25:1000"], "--yes"),
    (["--vary", "stiffness.amplitude=0:1:2", "--workers", "0"], "--workers"),
    (["--vary", "stiffness.amplitude=0:1:2", "--scheduler", "tcp://127.0.0.1:9"], "--scheduler: cannot reach"),
    (["--vary", "stiffness.amplitude=0:1:2", "--scheduler", "foo"], "--scheduler: expected an address tcp://HOST:PORT"),
    ([], "nothing to vary"),
])
def test_cli_bad_input_exits_2_and_writes_nothing(tmp_path, args, fragment):
    out = tmp_path / "out"
    r = cli(str(PLANAR), *args, "-o", str(out))
    assert r.returncode == 2 and fragment in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not out.exists()


def test_sweep_table_in_the_problem_file(tmp_path, tmp_problem):
    text = PLANAR.read_text() + '\n[sweep]\nvary = ["stiffness.amplitude=0.3:0.6:2"]\ncombine = "grid"\n'
    path = tmp_problem(text)
    assert oe.load_problem(path).sweep == {"vary": ["stiffness.amplitude=0.3:0.6:2"], "combine": "grid"}
    r = cli(str(path), "-o", str(tmp_path / "out"), "-q")
    assert r.returncode == 0, r.stderr
    energy = np.load(tmp_path / "out" / "sweep.npz")["energy"]
    np.testing.assert_allclose(energy, [exact_energy(0.3), exact_energy(0.6)], rtol=1e-9)
    bad = tmp_problem(PLANAR.read_text() + '\n[sweep]\nvary = ["stiffness.amplitud=0.3:0.6:2"]\n', "bad.toml")
    r = cli(str(bad), "-o", str(tmp_path / "bad"))
    line = len(PLANAR.read_text().splitlines()) + 3
    assert r.returncode == 2 and f"bad.toml:{line}: sweep.vary: stiffness.amplitud: no such field" in r.stderr
    assert not (tmp_path / "bad").exists()
    with pytest.raises(oe.ProblemError, match="sweep.combine"):
        oe.load_problem(tmp_problem(text.replace('"grid"', '"mesh"'), "c.toml"))
    # a typo of a key gets the closest one, as everywhere else in the file
    with pytest.raises(oe.ProblemError, match=r"sweep\.combin: unknown key; did you mean 'combine'\?"):
        oe.load_problem(tmp_problem(text.replace("combine =", "combin ="), "d.toml"))


def test_ctrl_c_keeps_finished_points_and_a_rerun_completes(tmp_path):
    out = tmp_path / "out"
    args = [sys.executable, "-m", "ocp_elastica", "sweep", str(PLANAR), "--vary", "stiffness.amplitude=0.2:1.2:40",
            "-o", str(out), "--workers", "1", "--no-plot"]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OCP_ELASTICA_CACHE": "off"}
    # a shell's background job inherits SIGINT ignored: the sweep must get the terminal's default
    proc = subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(point_files(out)) < 2:
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    done = len(point_files(out))
    assert 2 <= done < 40
    t = np.load(out / "sweep.npz")
    assert (t["status"] == "solved").sum() == done and (t["status"] == "missing").sum() == 40 - done
    r = cli(str(PLANAR), "--vary", "stiffness.amplitude=0.2:1.2:40", "-o", str(out), "--workers", "1",
            "--no-plot", "-q")
    assert r.returncode == 0 and f"({40 - done} computed now)" in r.stdout
