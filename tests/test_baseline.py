"""The benchmark's peer method (RK4 single shooting + Ipopt, ocp_elastica.baseline) on known solutions, and a
smoke test of the benchmark driver (ocp_elastica.bench) on a tiny configuration."""

import csv
import math

import numpy as np
import pytest

from conftest import constant_moment_exact, problem
from ocp_elastica import bench
from ocp_elastica.baseline import shoot

FIGURE_EIGHT_BL = 56.21980487066069


def order(e0: float, e1: float, n0: int, n1: int) -> float:
    return math.log(e0 / e1) / math.log(n1 / n0)


def test_rk4_shooting_constant_moment_curve():
    # paper_planar_3fold_k1 is the constant-moment curve (a = 0, ϱκ ≡ c): its energy ½c²∫ϱ⁻¹ and its closure
    # θ(L) = c∫ϱ⁻¹ = 2π are quadratures of a smooth periodic integrand over whole periods, which RK4 (Simpson's
    # rule here) integrates with geometric, not algebraic, convergence: from ~50 steps on the energy is at
    # round-off. The positions at the grid points are integrals over partial periods: there RK4's order 4 shows.
    pr = problem("paper_planar_3fold_k1")
    c_exact, B_exact = constant_moment_exact(3, 1)
    ref = bench.constant_moment_reference(pr)
    errors = {}
    for steps in (100, 200):
        r = shoot(pr, steps)
        assert r.status == "solved" and r.iterations <= 10
        assert r.s.shape == (steps + 1,) and r.position.shape == (steps + 1, 2)
        assert abs(r.energy - B_exact) / B_exact < 1e-12
        assert r.constants["c"] == pytest.approx(c_exact, rel=1e-12)
        assert np.linalg.norm(r.constants["a"]) < 1e-12
        errors[steps] = np.max(np.linalg.norm(r.position - ref.curve(r.s), axis=1)) / pr.length
    assert 3.5 < order(errors[100], errors[200], 100, 200) < 4.5
    # error constant: 4.3e-7 at 100 steps (h = L/100); a factor 2 of margin at 200 steps
    assert errors[200] < 2 * 4.3e-7 / 16


def test_rk4_shooting_figure_eight():
    # constant stiffness, turning number 0: gauge c = 0 (start at an inflection point), 3 rows for 2 unknowns
    # (least squares). Energy errors 9.9e-7 (100 steps) and 6.2e-8 (200): order 4 with C·h⁴, C ≈ 99 (h = 1/steps)
    pr = problem("figure_eight")
    errors = {}
    for steps in (100, 200):
        r = shoot(pr, steps)
        assert r.status == "solved"
        assert r.constants["c"] == 0.0
        errors[steps] = abs(r.energy * pr.length - FIGURE_EIGHT_BL) / FIGURE_EIGHT_BL
    assert 3.5 < order(errors[100], errors[200], 100, 200) < 4.5
    assert errors[200] < 1e-7  # 1.6× the observed 6.2e-8
    assert r.residual < 1e-7  # the least-squares closure gap is O(h⁴) too (3e-8 at 200 steps)


def test_rk4_shooting_pinned_pinned():
    # free start angle (unknown) and natural conditions ϱκ = 0 at both ends; L·B = 5.70059176 (issue 2)
    pr = problem("pinned_pinned")
    r = shoot(pr, 800)  # energy error ≈ 5e-12 relative
    assert r.status == "solved"
    assert round(r.energy * pr.length, 8) == pytest.approx(5.70059176, abs=1e-8)
    assert np.allclose(r.position[0], [0.0, 0.0]) and np.allclose(r.position[-1], [0.5, 0.0], atol=1e-11)
    assert abs(r.constants["c"]) < 1e-10  # ϱκ(0) = c at γ(0) = 0


def test_rk4_shooting_spatial_holonomy():
    # paper_3d_right_stationary: gauge a₂ = 0, square rows γ(L) = 0, ⟨T(L), e₁×b⟩ = 0, holonomy; at 400 steps the
    # energy is within 3.1e-6 of the fine collocation value 18.665744358698 (bench reference, legendre 256×8)
    pr = problem("paper_3d_right_stationary")
    r = shoot(pr, 400)
    assert r.status == "solved" and r.residual < 1e-10
    assert r.constants["a"][1] == 0.0
    assert r.energy == pytest.approx(18.665744358698, rel=1e-5)
    assert np.linalg.norm(r.position[-1]) < 1e-10 * pr.length


def test_bench_writes_its_outputs(tmp_path, capsys):
    config = bench.Config(("paper_planar_3fold_k1", "pinned_pinned"), degrees=(3,), meshes=(8, 16), steps=(50, 100),
                          reference=(16, 6), bvp_tols=(1e-6,))
    assert bench.run(True, tmp_path, config) == 0
    with open(tmp_path / "bench.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == bench.COLUMNS
    assert len(rows) == 2 * (2 * 1 * 2 + 2 + 1)
    assert {r["method"] for r in rows} == {"collocation", "rk4-shooting", "solve_bvp"}
    assert all(float(r["total_seconds"]) > 0 for r in rows)
    text = (tmp_path / "bench.md").read_text(encoding="utf-8")
    for heading in ("## References", "## Equal accuracy", "## Observed convergence orders", "## Runs"):
        assert heading in text
    assert "CasADi" in text and text in capsys.readouterr().out
    assert (tmp_path / "bench.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_diverged_collocation_run_is_a_row_not_a_crash(overflowing_solves):
    # `ocp-elastica bench --quick` used to stop with "internal error (TypeError: ufunc 'isfinite' …)": the
    # paper's 3-D saddle on radau 8 × 3 did not converge and overflowed, and the solution holds its non-finite
    # samples as None (never a plausible number); the run must be a not_converged row without a position error.
    pr = problem("paper_3d_right_stationary")
    ref = bench.Reference(18.665744358698, lambda s: np.zeros((len(s), 3)), "test: only the row's shape matters")
    row = bench.collocation_run("paper_3d_right_stationary", pr, ref, "radau", 3, 8)
    assert row["status"] == "not_converged"
    assert math.isnan(row["position_error"])
