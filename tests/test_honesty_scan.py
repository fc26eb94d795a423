"""Regressions found by the honesty scan (tests/honesty_scan.py, a benchmark script): each a problem a user could
write whose error estimate misbehaved."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import honesty_scan  # noqa: E402
from ocp_elastica import estimate, refinement  # noqa: E402


def test_an_estimate_whose_correction_overflows_is_not_trusted():
    # an open 3-D rod with twisted ends and contrast 1e3 on 30 wavelengths, on the draft preset's first mesh
    # (16 × 4, far too coarse): the Newton correction of the multiple-shooting system overflows the flows (‖F‖ = inf
    # after the first step) and the next step's least-squares solve raised LinAlgError out of oe.solve; now the
    # estimate says it does not trust the correction (None), and the refinement falls back to the halved-mesh solve
    data, _ = honesty_scan.CASES["3d twisted ends holonomy 1.2 sinusoid k=30 contrast 1e3"]
    with np.errstate(over="ignore", invalid="ignore"):
        solver = refinement.Solver(honesty_scan.build(data, {"accuracy": "draft", "refine": False}))
        sol = solver.solve()
        assert sol.status in ("solved", "not_certified")
        assert estimate.estimate(solver, sol) is None



def test_no_newton_step_from_an_overflowed_correction(monkeypatch):
    # the same case: a corrected curve whose checking flows overflow (‖F‖ = inf) is given up at once, not taken as
    # the start of the next Newton step (which can only overflow again, or raise): every Newton step starts from
    # a point whose flows were finite (the solve's own, or a correction whose check was finite)
    data, _ = honesty_scan.CASES["3d twisted ends holonomy 1.2 sinusoid k=30 contrast 1e3"]
    checked, steps, overflowed = estimate._checked, estimate._newton_step, []
    last = {}

    def check(solver, rows, starts, end, k, pieces):
        out = checked(solver, rows, starts, end, k, pieces)
        last.update(starts=np.array(starts), bad=not np.isfinite(out[0]))
        overflowed.append(last["bad"])
        return out

    def step(solver, rows, x, k, pieces, flow=None):
        assert not (last.get("bad") and np.array_equal(x[:, :-1], last["starts"])), \
            "a Newton step from a correction whose flows overflowed"
        return steps(solver, rows, x, k, pieces, flow)

    with np.errstate(over="ignore", invalid="ignore"):
        solver = refinement.Solver(honesty_scan.build(data, {"accuracy": "draft", "refine": False}))
        sol = solver.solve()
        monkeypatch.setattr(estimate, "_checked", check)
        monkeypatch.setattr(estimate, "_newton_step", step)
        assert estimate.estimate(solver, sol) is None
    assert any(overflowed)  # the case does reach the overflow

@pytest.mark.benchmark
def test_honesty_scan_planar_presets():
    # a quick part of the scan (planar cases, the draft / standard / fine presets; the whole scan is
    # ``python tests/honesty_scan.py --jobs 2``): every reported estimate honest and every solved field within tol,
    # against the closed forms and the references. LEVEL flags (the energy estimate of an intermediate mesh whose
    # error is O(1), 2–3× low there) are printed, not asserted: those levels' answers are not reported
    settings = {k: v for k, v in honesty_scan.SETTINGS.items() if k.split(" ")[0] in ("draft", "standard", "fine")}
    bad = []
    with np.errstate(over="ignore", invalid="ignore"):
        for name in (n for n in honesty_scan.CASES if n.startswith("2d")):
            for row in honesty_scan.scan_case(name, settings):
                print(honesty_scan.fmt(row))
                bad += [(name, row["setting"], f) for f in row["flags"] if not f.startswith("LEVEL")]
    assert not bad, bad
