"""The benchmark's second peer, scipy's solve_bvp on the same Euler–Lagrange boundary-value problem
(ocp_elastica.baseline_bvp), against closed forms and against our collocation."""

import numpy as np
import pytest

from conftest import constant_moment_exact, problem
import ocp_elastica as oe
from ocp_elastica import bench
from ocp_elastica.baseline_bvp import solve_bvp_baseline


PINNED_HALF_GAP_LB = 5.700591761515525  # L·B of the first pinned–pinned mode at gap 0.5·L (NOTES.md)


def test_solve_bvp_pinned_pinned_elastica_energy_and_force():
    # solve_bvp's tol bounds the relative collocation residual; its 4th-order Lobatto IIIA energy error at
    # tol 1e-8 is ~1e-12 here (measured 5e-13): 1e-9 leaves a wide margin and still fails for a wrong term
    pr = problem("pinned_pinned")
    r = solve_bvp_baseline(pr, 1e-8)
    assert r.status == "solved"
    assert abs(r.energy * pr.length - PINNED_HALF_GAP_LB) / PINNED_HALF_GAP_LB < 1e-9
    assert np.allclose(r.position[0], [0.0, 0.0], atol=1e-12) and np.allclose(r.position[-1], [0.5, 0.0], atol=1e-9)


def test_solve_bvp_constant_moment_curve():
    pr = problem("paper_planar_3fold_k1")
    c_exact, B_exact = constant_moment_exact(3, 1)
    r = solve_bvp_baseline(pr, 1e-8)
    assert r.status == "solved"
    assert abs(r.energy - B_exact) / B_exact < 1e-10
    assert r.constants["c"] == pytest.approx(c_exact, rel=1e-9)
    assert np.linalg.norm(r.constants["a"]) < 1e-9


def test_solve_bvp_fixed_mu_reaches_the_collocation_space_curve():
    # the closed space curve posed without a frame: μ fixed to the collocation solution's picks the same curve
    pr = problem("paper_3d_right_stationary")
    ours = oe.solve(pr)  # refined to tol: every field certified
    assert ours.status == "solved"
    r = solve_bvp_baseline(pr, 1e-6, mu=ours.multipliers["mu"])
    assert r.status == "solved"
    assert abs(r.energy - ours.energy) / ours.energy < 1e-8
    assert np.allclose(r.constants["b"], ours.multipliers["b"], rtol=0, atol=1e-6 * np.linalg.norm(ours.multipliers["b"]))
    assert np.linalg.norm(r.position[-1] - r.position[0]) / pr.length < 1e-9


def test_bench_table_has_the_solve_bvp_columns(tmp_path):
    cfg = bench.Config(("pinned_pinned",), schemes=("legendre",), degrees=(4,), meshes=(8, 16), steps=(100,),
                       reference=(32, 6), bvp_tols=(1e-6,))
    assert bench.run(True, tmp_path, cfg) == 0
    text = (tmp_path / "bench.md").read_text(encoding="utf-8")
    assert "ours / solve_bvp" in text and "scipy solve_bvp" in text
    rows = [line for line in text.splitlines() if line.startswith("| pinned_pinned | energy | 1e-06")]
    assert rows and "nodes" in rows[0]


def test_solve_bvp_on_a_table_stiffness_matches_the_collocation():
    # a table's ϱ(s) is an MX B-spline node: the solve_bvp set-up must take it too
    pr = problem("closed_table_stiffness")
    ours = oe.solve(pr)  # refined to tol: every field certified
    r = solve_bvp_baseline(pr, 1e-8)
    assert ours.status == "solved" and r.status == "solved"
    assert abs(r.energy - ours.energy) / ours.energy < 1e-8
