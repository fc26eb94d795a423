"""The parameter value of a located fold and its error estimate (the branch JSON's ``parameter_error``) against
independent truth.

- The clamped strip with an off-centre stiffness bump folds in its end height near 0.6124: the fold is found again
  here by shooting with scipy (the planar Euler–Lagrange ODE of NOTES.md, θ' = κ, ϱκ = −⟨Ja, γ⟩ + c, with its
  variational equations for ∂(x, y, θ)(L)/∂(a, c)): Newton on {the end conditions, det ∂(x, y, θ)(L)/∂(a, c) = 0}.
- The symmetric strip of constant ϱ turns at ±0.6021: the two folds are mirror images (rotation by π about the
  chord's midpoint maps the branch at y onto the one at −y), so their values must be opposite to the location's
  precision (the meshes are not symmetric: to the discretisation error too, which the estimate bounds). Shooting
  is not a usable truth there (its fold value moves by 1e-9 between integration tolerances 1e-12 and 1e-13: the
  fold is close to a bifurcation and the shooting Jacobian nearly singular twice over); the truth is the same fold
  on a mesh of 32 intervals instead of 16 — mesh refinement (it agrees with 64 intervals and with the standard
  preset's degree-5 mesh to 1e-13 and 5e-12).

The estimate must be honest (at least half the true error) and not useless (at most 100 times it) wherever the
true error is above the truth's own precision ``FLOOR``, and the error itself within the problem's tol times the
parameter's scale (the larger of |start| and the span of the continuation).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from conftest import bump_strip, bump_strip_file
from ocp_elastica.continuation import continue_branch
from ocp_elastica.problem import load_problem

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"
FLOOR = 1e-12  # the shooting fold's precision (DOP853 at rtol 1e-13; it agrees with the halved mesh's to 3e-14)




def symmetric_strip(**solver):
    return load_problem(PROBLEMS / "clamped_gaussian_bump.toml").replace(
        stiffness={"profile": "constant", "value": 1.0}, ends__end={"position": [0.6, 0.0], "tangent": [1.0, 0.0]},
        **{f"solver__{k}": v for k, v in {"accuracy": "draft", **solver}.items()})


def shoot(q: np.ndarray, rho) -> tuple[np.ndarray, np.ndarray]:
    """(x, y, θ)(1) from γ(0) = 0, θ(0) = 0 with q = (a₁, a₂, c), and its Jacobian in q."""
    a1, a2, c = q

    def f(s, z):
        x, y, th = z[:3]
        S = z[3:].reshape(3, 3)
        r = rho(s)
        dk = (np.array([a2, -a1, 0.0]) @ S + np.array([-y, x, 1.0])) / r
        return np.concatenate([[math.cos(th), math.sin(th), (a2 * x - a1 * y + c) / r],
                               np.vstack([-math.sin(th) * S[2], math.cos(th) * S[2], dk]).ravel()])

    z = solve_ivp(f, (0.0, 1.0), np.zeros(12), method="DOP853", rtol=1e-13, atol=1e-14).y[:, -1]
    return z[:3], z[3:].reshape(3, 3)


def shooting_fold(q0, y0: float, rho, gap: float = 0.6) -> float:
    """The end height y* of the fold: Newton (central-difference Jacobian) on the end conditions
    (x, y, θ)(1) = (gap, y, 0) and det ∂(x, y, θ)(1)/∂q = 0 in (q, y)."""
    def F(u):
        end, J = shoot(u[:3], rho)
        return np.array([end[0] - gap, end[1] - u[3], end[2], np.linalg.det(J) / 1e-3])

    u = np.array([*q0, y0], float)
    for _ in range(20):
        D = np.empty((4, 4))
        for j in range(4):
            e = np.zeros(4)
            e[j] = 1e-6 * max(1.0, abs(u[j]))
            D[:, j] = (F(u + e) - F(u - e)) / (2 * e[j])
        step = np.linalg.solve(D, -F(u))
        u += step
        if abs(step[3]) < 1e-14:
            break
    assert np.max(np.abs(F(u))) < 1e-12
    return float(u[3])


def assert_honest(value: float, error: float, truth: float, bound: float, floor: float = FLOOR) -> None:
    true = abs(value - truth)
    assert true <= bound, (value, truth, bound)
    assert error is not None and error <= bound, error
    if true > floor:
        assert true / 2 <= error <= 100 * true, (value, truth, true, error)
    else:
        assert error <= 100 * floor, (true, error)


def test_the_bump_strips_fold_and_its_error_against_shooting():
    problem = bump_strip(0.5)
    branch = continue_branch(problem, "ends.end.position[1]", 0.79, steps=4, max_points=8)
    (fold,) = [e for e in branch.events if e.kind == "fold"]
    m = fold.point.solution.multipliers
    truth = shooting_fold([*m["a"], m["c"]], fold.parameter,
                          lambda s: 1.0 + math.exp(-(s - 0.3) ** 2 / (2 * 0.1 ** 2)))
    assert_honest(fold.parameter, fold.error, truth, problem.solver["tol"] * 0.5)
    # the point is the fold's: its λ within the estimate of the value, in the JSON with the estimate
    assert abs(fold.point.parameter - fold.parameter) <= fold.error
    assert fold.to_dict()["parameter_error"] == fold.error and fold.to_dict()["parameter"] == fold.parameter


def test_the_symmetric_strips_folds_are_mirror_images_and_agree_with_the_refined_mesh():
    problem = symmetric_strip()
    branch = continue_branch(problem, "ends.end.position[1]", 0.79, steps=5, stability=False, max_points=300)
    low, high = sorted(branch.events, key=lambda e: e.parameter)
    assert [low.kind, high.kind] == ["fold", "fold"]
    # mirror images: opposite to within both estimates (before: 1.3e-7 apart, the secant's stall)
    assert abs(low.parameter + high.parameter) <= low.error + high.error
    assert abs(low.parameter + high.parameter) <= 1e-10
    # the draft mesh has 16 intervals: 32 make its discretisation error 2^8 times smaller
    fine = continue_branch(symmetric_strip(intervals=32), "ends.end.position[1]", 0.79, steps=5, stability=False,
                           max_points=300)
    reference = max(fine.events, key=lambda e: e.parameter)
    assert reference.error is not None and reference.error <= 1e-11  # far below the draft's error (2.7e-11)
    bound = problem.solver["tol"] * 0.79
    assert_honest(high.parameter, high.error, reference.parameter, bound, floor=2 * reference.error)
    assert_honest(low.parameter, low.error, -reference.parameter, bound, floor=2 * reference.error)


def test_the_command_reports_the_fold_with_its_error(tmp_path):
    """``ocp-elastica continue``: the summary names the fold with its estimate, the branch JSON's event carries it."""
    import json
    import os
    import subprocess
    import sys

    path = bump_strip_file(tmp_path / "bump.toml")
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "ocp_elastica", "continue", str(path), "--parameter",
                        "ends.end.position[1]", "--to", "0.79", "--steps", "4", "--max-points", "8", "-o", str(out),
                        "-q", "--no-plot"], cwd=ROOT, text=True, capture_output=True,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 1, r.stdout + r.stderr  # stopped after 8 points, short of the target
    (event,) = json.loads((out / "bump_branch.json").read_text())["events"]
    assert event["kind"] == "fold" and 0 < event["parameter_error"] <= 1e-4 * 0.5
    assert abs(event["parameter"] - 0.6124285166924) <= 1e-9  # the shooting fold of the first test
    assert f"fold at {event['parameter']:.6g} ± {event['parameter_error']:.2g} (index 0 → 1)" in r.stdout, r.stdout


def test_the_symmetric_strips_folds_on_the_standard_preset_are_located_and_estimated():
    """On the standard preset (degree 5, tol 1e-8) the tangent at the second fold's secant point is the crossing
    branch's (the fold is close to a pitchfork): the fit along it found no extreme and the fold was reported at the
    point's λ, 1e-7 off, without an estimate. Fitted along the step end's tangent, both folds have their value and
    estimate: mirror images to within both estimates, and against the draft preset's 32-interval mesh (degree 4)."""
    branch = continue_branch(symmetric_strip(accuracy="standard"), "ends.end.position[1]", 0.79, steps=5,
                             stability=False, max_points=300)
    low, high = sorted(branch.events, key=lambda e: e.parameter)
    assert low.error is not None and high.error is not None
    assert abs(low.parameter + high.parameter) <= low.error + high.error <= 1e-9
    reference = 0.6020976231033  # the 32-interval draft mesh's fold (± 1.8e-12), the test above
    assert abs(high.parameter - reference) <= high.error + 2e-12
    assert abs(low.parameter + reference) <= low.error + 2e-12
