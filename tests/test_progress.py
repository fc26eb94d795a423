"""Progress on stderr and the time limit, through the command line and the API."""

import json
import re
import time

import pytest

import ocp_elastica as oe
from conftest import PROBLEMS, constant_moment_exact, problem
from ocp_elastica import progress
from ocp_elastica.cli import main
from ocp_elastica.solve import TIME_LIMIT, Solver

STAMP = re.compile(r"^ocp-elastica: \[\s*([0-9.]+) s\] (.*)$")


def _lines(err: str) -> list[tuple[float, str]]:
    out = []
    for line in err.splitlines():
        m = STAMP.match(line)
        assert m, f"unexpected stderr line {line!r}"
        out.append((float(m.group(1)), m.group(2)))
    return out


def test_progress_names_meshes_iterations_and_estimates(tmp_path, capsys, monkeypatch):
    # every line shown (a tiny interval), on a solve that refines from a coarse first mesh
    monkeypatch.setattr(progress, "INTERVAL", 0.002)
    code = main(["solve", str(PROBLEMS / "paper_3d_right_minimize.toml"), "-o", str(tmp_path), "--no-plot",
                 "--intervals", "16", "--tol", "1e-6"])
    captured = capsys.readouterr()
    assert code == 0, captured.out
    lines = _lines(captured.err)
    texts = [t for _, t in lines]
    data = json.loads((tmp_path / "paper_3d_right_minimize.json").read_text())
    tried = [h["intervals"] for h in data["mesh"]["history"] if h["status"] != "not attempted"]
    assert len(tried) >= 2, tried  # a multi-mesh solve
    assert texts[0].startswith("paper-3d-right-minimize: solving on 16 intervals")
    assert any(t.startswith("estimating the error on 16 intervals") for t in texts)  # from that mesh alone
    estimates = [t for t in texts if "estimated error position" in t]
    assert len(estimates) == len(tried)
    last = data["mesh"]["history"][-1]["estimate"]
    assert f"{last['position']:.1e}" in estimates[-1] and f"{last['energy']:.1e}" in estimates[-1]
    counts = [int(m.group(1)) for t in texts for m in [re.search(r"Ipopt iteration (\d+)", t)] if m]
    assert counts, texts  # Ipopt is watched while it runs (the first 3-D solve takes well over 2 ms)
    assert all(0 <= c <= data["problem"]["solver"]["max_iter"] for c in counts)
    assert [t for _, t in lines] == texts and all(b >= a for (a, _), (b, _) in zip(lines, lines[1:]))


def test_progress_at_most_once_a_second_and_silenced_by_quiet(tmp_path, capsys):
    args = ["solve", str(PROBLEMS / "paper_3d_right_minimize.toml"), "-o", str(tmp_path), "--no-plot",
            "--intervals", "16", "--tol", "1e-6"]
    assert main(args) == 0
    lines = _lines(capsys.readouterr().err)
    assert lines
    stamps = [t for t, _ in lines]
    # stamps are rounded to 0.1 s
    assert all(b - a >= progress.INTERVAL - 0.1 for a, b in zip(stamps, stamps[1:])), stamps
    assert main(args + ["-q"]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and captured.out.startswith("SOLVED")


def test_tiny_time_limit_ends_not_converged(tmp_path, capsys):
    code = main(["solve", str(PROBLEMS / "paper_planar_3fold_k1.toml"), "-o", str(tmp_path), "--no-plot",
                 "--time-limit", "1e-4", "-q"])
    out = capsys.readouterr().out
    assert code == 1
    assert out.startswith("NOT_CONVERGED") and "time limit" in out and "--time-limit" in out
    data = json.loads((tmp_path / "paper_planar_3fold_k1.json").read_text())
    assert data["status"] == "not_converged"
    assert data["solver"]["ipopt_status"] == TIME_LIMIT
    assert data["problem"]["solver"]["time_limit"] == 1e-4


def test_time_limit_from_the_file_is_validated(tmp_problem, tmp_path, capsys):
    text = (PROBLEMS / "paper_planar_3fold_k1.toml").read_text()
    for bad, expect in (("-1", "positive"), ('"soon"', "number"), ("true", "number")):
        path = tmp_problem(text + f"\n[solver]\ntime_limit = {bad}\n" if "[solver]" not in text else
                           text.replace("[solver]", f"[solver]\ntime_limit = {bad}"), "limit.toml")
        assert main(["solve", str(path), "-o", str(tmp_path / "o"), "--no-plot"]) == 2
        err = capsys.readouterr().err
        assert "solver.time_limit" in err and expect in err and "Traceback" not in err
        assert not (tmp_path / "o").exists()


def test_ipopt_stopped_mid_run_by_the_deadline():
    solver = Solver(problem("paper_3d_right_minimize", solver__intervals=64))  # built without a limit
    with progress.monitor(time_limit=1.0):
        sol = solver.solve()
    assert sol.status == "not_converged" and sol.solver["ipopt_status"] == TIME_LIMIT
    assert 0 < sol.solver["iterations"] < 100  # unlimited, this solve takes 115 iterations (about 5 s here)
    assert "time limit" in sol.message


def test_time_limit_returns_the_best_result_so_far(monkeypatch):
    # the deadline passes right after the first (converged) solve: the refinement stops there and returns it
    real = Solver.solve
    calls = []

    def solve_then_expire(self, **changes):
        sol = real(self, **changes)
        calls.append(sol)
        progress.current().deadline = time.perf_counter() - 1.0
        return sol

    monkeypatch.setattr(Solver, "solve", solve_then_expire)
    sol = oe.solve(problem("paper_planar_3fold_k1", solver__intervals=16, solver__time_limit=100.0))
    assert len(calls) == 1 and calls[0].status != "not_converged"  # Ipopt converged (too coarse to certify)
    assert sol.status == "not_converged" and "time limit" in sol.message and "no error estimate" in sol.message
    _, exact = constant_moment_exact(3, 1)
    assert sol.energy == calls[0].energy and abs(sol.energy - exact) < 1e-6 * exact


def test_a_sigint_swallowed_inside_the_block_is_raised_at_the_next_checkpoint():
    # CasADi's SWIG conversions call back into Python and discard what they raise: the handler's
    # KeyboardInterrupt can be lost there; the recorded signal must still stop the work at the next checkpoint
    import os
    import signal

    from ocp_elastica.interrupt import checkpoint, interruptible

    reached = []
    before = signal.signal(signal.SIGINT, signal.default_int_handler)  # background shells ignore SIGINT
    try:
        with pytest.raises(KeyboardInterrupt):
            with interruptible():
                try:
                    os.kill(os.getpid(), signal.SIGINT)
                    time.sleep(0.05)
                except KeyboardInterrupt:
                    pass  # what a conversion layer does with it
                reached.append("after the swallowed interrupt")
                checkpoint("continuation")
                reached.append("past the checkpoint")
    finally:
        signal.signal(signal.SIGINT, before)
    assert reached == ["after the swallowed interrupt"]
    checkpoint("continuation")  # the block has ended: no interrupt is pending any more


def _sleep_through_the_deadline():
    """Sleep past a 1e-9 s deadline, discarding the timer's exception as CasADi's argument conversion does."""
    try:
        time.sleep(0.05)
    except Exception:
        pass  # what the conversion layer does with it


class _NoStats:
    """A watched run without Ipopt statistics."""

    def stats(self):
        return {}


def test_a_deadline_swallowed_inside_casadis_conversions_still_ends_as_a_time_out():
    # the timer's exception may land in a SWIG argument conversion, which discards it and fails with another
    # error: after the deadline that error is the time-out, not an internal error
    with progress.monitor(1e-9):
        with progress.watching(_NoStats()) as timed_out:
            _sleep_through_the_deadline()
            raise TypeError("Wrong number or type of arguments")
    assert timed_out()


def test_a_lost_time_out_strikes_again_until_ipopt_stops():
    # the deadline already past when a watched run starts (the coarse descent used it up): the timer's first
    # exception lands in CasADi's argument conversion, which discards it; the run that follows must still be
    # stopped. It used to run to its end unwatched: `solve paper_3d_right_minimize --time-limit 0.2` took 6 s,
    # 138 Ipopt iterations after the descent's time-out.
    steps = []
    with progress.monitor(1e-9):
        with progress.watching(_NoStats()) as timed_out:
            _sleep_through_the_deadline()
            for _ in range(300):  # "Ipopt's iterations": 3 s unless stopped
                steps.append(1)
                time.sleep(0.01)
    assert timed_out() and len(steps) < 300
