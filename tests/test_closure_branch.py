"""The branch row of a closed space curve's tangent closure in stationary mode (models.closure_tangent_branch).

The stationary rows close the tangent by one row, ⟨T(L), e₁×b⟩ = 0; with μ = ⟨a×γ + b, T⟩ conserved and
γ(L) = 0 they leave two unit end tangents, e₁ and its reflection R = 2⟨e₁, b̂⟩b̂ − e₁ about b̂ (a kink of
|e₁ − R| = 2 sin φ at the closure, φ = angle(b, e₁)). The branch row must be positive at e₁ and negative at R.
"""
import json
import os

import casadi as ca
import numpy as np
import pytest

import ocp_elastica as oe
from ocp_elastica import descent
from ocp_elastica.models import closure_tangent_branch, spatial_constants
from ocp_elastica.trajectory import Trajectory

E1 = np.array([1.0, 0.0, 0.0])
WRONG_BRANCH = "converged to the wrong branch of the end conditions"


def reflection(b: np.ndarray) -> np.ndarray:
    """R = 2⟨e₁, b̂⟩b̂ − e₁, the second unit tangent on the cone ⟨b, T⟩ = ⟨b, e₁⟩ and the plane of e₁ and b."""
    bh = b / np.linalg.norm(b)
    return 2 * bh[0] * bh - E1


def row(t: np.ndarray, b: np.ndarray) -> float:
    return float(closure_tangent_branch(ca.DM(t), ca.DM(b)))


@pytest.mark.parametrize("b", [[0.97713535, 0.02637301, -0.0411579],   # the kinked curve's b (φ = 2.86°)
                               [1.0, 1.0, 0.0], [0.3, -2.0, 0.5], [-1.5, 0.2, 0.4], [0.0, 0.0, 19.0]])
def test_row_separates_e1_from_its_reflection(b):
    b = np.array(b)
    R = reflection(b)
    # R is a second solution of the end rows: unit, in the plane of e₁ and b, on the cone of μ
    assert np.linalg.norm(R) == pytest.approx(1.0, abs=1e-15)
    assert abs(R @ np.cross(E1, b)) < 1e-14 * np.linalg.norm(b)
    assert R @ b == pytest.approx(E1 @ b, abs=1e-14 * np.linalg.norm(b))
    phi = np.arccos(abs(b[0]) / np.linalg.norm(b))
    assert R[0] == pytest.approx(np.cos(2 * phi), abs=1e-14)  # the old row ⟨T(L), e₁⟩: positive at R when φ < 45°
    gap = np.linalg.norm(np.cross(E1, b)) ** 2 / (1 + b @ b)  # |b|² sin²φ, scaled by 1 + |b|²
    assert row(E1, b) == pytest.approx(gap, rel=1e-13)
    assert row(R, b) == pytest.approx(-gap, rel=1e-12)
    assert row(-E1, b) < 0  # the minimize branch's other root, −e₁, stays excluded


@pytest.mark.parametrize("b", [[0.0, 0.0, 1e3], [50.0, 20.0, -30.0], [-7.0, 0.1, 0.0]])
def test_row_is_of_order_one_for_large_moments(b):
    # like the other rows (O(1) in the scaled units): |b|²⟨T(L), e₁⟩ − ⟨b, e₁⟩² alone grew as |b|², 126 at the
    # root explore deflates on holonomy_circle_constant, where Ipopt's polish then ran into its iteration limits
    b = np.array(b)
    sin2 = np.linalg.norm(np.cross(E1, b)) ** 2 / (b @ b)
    for t, sign in ((E1, 1), (reflection(b), -1), (-E1, None)):
        assert -2.0 <= row(t, b) <= 1.0
        if sign is not None:
            assert row(t, b) == pytest.approx(sign * sin2 * (b @ b) / (1 + b @ b), rel=1e-12)


def test_row_degenerate_cases():
    """b ∥ e₁: R = e₁ and the row is 0 there (the closure row ⟨T, e₁×b⟩ is void too); b = 0: 0, finite."""
    b = np.array([2.0, 0.0, 0.0])
    assert np.allclose(reflection(b), E1)
    assert row(E1, b) == 0.0
    assert row(E1, np.zeros(3)) == 0.0
    assert row(np.array([0.6, 0.8, 0.0]), b) == pytest.approx(4.0 * (0.6 - 1.0) / 5.0)


def _iterate_file(problem, k: int, path: str) -> None:
    """The 16 × 4 descent's Ipopt iterate k (max_iter = k) as a solution file: its collocation polynomials
    sampled, the constants from its continuity multipliers (as the descent's polish would start from it)."""
    i, d = descent.COARSE
    coarse = oe.Solver(problem.replace(solver__intervals=i, solver__degree=d, solver__refine=False,
                                       solver__stability=False, solver__max_iter=k), ipopt_options=descent.OPTIONS)
    coarse.solve()
    raw = coarse.trajectory
    a_hat, b_hat = coarse.geometry.constants_from_multipliers(coarse, raw)
    L, rs = problem.length, coarse.scale.stiffness
    s = np.linspace(0, L, 4001)
    X = raw.states(s / L, derivatives=0)[0]
    t = X[3:6].T / np.linalg.norm(X[3:6].T, axis=1, keepdims=True)
    data = {"dimension": 3, "s": s.tolist(), "position": (X[0:3].T * L).tolist(), "tangent": t.tolist(),
            "curvature": np.zeros((len(s), 2)).tolist(),
            "multipliers": {"a": (a_hat * rs / L ** 2).tolist(), "b": (b_hat * rs / L).tolist()}}
    with open(path, "w") as f:
        json.dump(data, f)


def test_stationary_from_descent_iterate_does_not_accept_the_kink(tmp_path):
    """Iterate 68 of the 3-D example's descent, solved in stationary mode on 16 × 4 (the descent's mesh): Newton's
    root of the equality rows has T(L) = R, a kink of 0.1 at the closure (B = 3.1926). The old branch row
    ⟨T(L), e₁⟩ = cos 2φ = 0.995 accepted it (converged, then not_certified); now Newton reports the wrong branch
    and the Ipopt fallback, which sees the branch row as an inequality, reaches a smooth curve, T(L) = e₁."""
    problem = oe.load_problem(os.path.join(os.path.dirname(__file__), "..", "problems",
                                           "paper_3d_right_minimize.toml"))
    path = str(tmp_path / "iterate68.json")
    _iterate_file(problem, 68, path)
    i, d = descent.COARSE
    st = oe.Solver(problem.replace(solver__mode="stationary", initial__shape="file", initial__path=path,
                                   solver__intervals=i, solver__degree=d, solver__refine=False,
                                   solver__stability=False))
    sol = st.solve()

    def end(raw):
        b = np.asarray(spatial_constants(ca.DM(raw.G), st.model.rotation_gauge)[1], dtype=float).ravel()
        return raw.xe[3:6], b

    # Newton's root is the reflected tangent (the diagnosis), and the branch row rejects it
    assert not st.polish.converged and st.polish.reason == WRONG_BRANCH
    assert st.polish.residual < 1e-12
    t_end, b = end(Trajectory.from_nlp(st.grid, st.layout, st.polish.w))
    assert np.linalg.norm(t_end - reflection(b)) < 1e-9  # the cone and plane argument, to the Newton tolerance
    assert np.linalg.norm(t_end - E1) > 0.05
    assert row(t_end, b) < -0.5 * np.linalg.norm(np.cross(E1, b)) ** 2 / (1 + b @ b)
    # the fallback: Ipopt (tolerance 1e-12 on the rows, solver.tol = 1e-8), on the branch of e₁
    assert sol.solver["method"] == "ipopt" and sol.solver["newton_failure"] == WRONG_BRANCH
    assert sol.solver["ipopt_status"] == "Solve_Succeeded"
    t_end, b = end(st.warm_trajectory)
    assert np.linalg.norm(t_end - E1) < 1e-10
    assert row(t_end, b) > 0.5 * np.linalg.norm(np.cross(E1, b)) ** 2 / (1 + b @ b)
