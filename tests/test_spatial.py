"""Spatial (R³) solves: planar answers embedded in 3-D, scaling, the paper's "right" example, conserved μ,
the Λ identity, prescribed holonomy, both modes agreeing."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import ocp_elastica as oe
import independent
from conftest import constant_moment_exact, problem, shipped, solve_shipped
from ocp_elastica.stiffness import make_profile

RIGHT_A = np.array([-7.4559e-5, -6.3287e-13, 7.5643e-2])
RIGHT_B = np.array([0.0927, 0.0081, 1.4851])


def as_spatial(name: str, **changes) -> oe.Problem:
    data = problem(name).to_dict()
    data["curve"]["dimension"] = 3
    data["curve"].pop("turning_number", None)
    for end in data.get("ends", {}).values():
        for key in ("position", "tangent"):
            if key in end:
                end[key] = end[key] + [0.0]
    if data["initial"]["shape"] == "circle":
        data["initial"] = {"shape": "circle", "turns": data["initial"]["turns"]}
    return oe.problem_from_dict(data).replace(**changes) if changes else oe.problem_from_dict(data)


def test_planar_constant_moment_curve_in_3d(tmp_path):
    # minimize in 3-D from a planar circle stays planar (symmetry) and finds the planar answer; stationary
    # mode, started from that result (the documented way: it needs a good guess), returns it again
    c, B = constant_moment_exact(3, 1)
    first = oe.solve(as_spatial("paper_planar_3fold_k1"))
    path = first.save(tmp_path / "first.json")
    second = oe.solve(as_spatial("paper_planar_3fold_k1", solver__mode="stationary", initial__shape="file",
                                 initial__path=str(path)))
    for sol in (first, second):
        assert sol.status == "solved", sol.message
        assert sol.energy == pytest.approx(B, rel=1e-9)
        assert math.cos(sol.holonomy) == pytest.approx(1.0, abs=1e-12)  # holonomy 0 (mod 2π)
        assert np.max(np.abs(np.asarray(sol.position)[:, 2])) < 1e-9
        # spatial constants of a planar curve: a₃ᴰ = −(a, 0) = 0, b₃ᴰ = (0, 0, c) (NOTES.md)
        assert np.allclose(sol.multipliers["b"], [0, 0, c], atol=1e-8)
        assert np.linalg.norm(sol.multipliers["a"]) < 1e-8
    assert second.solver["iterations"] <= 3


def _axial(sol):
    """x and the distance from the e₁ axis: invariant under the rotation about e₁ that the problem allows."""
    pos = np.asarray(sol.position)
    return np.column_stack([pos[:, 0], np.linalg.norm(pos[:, 1:], axis=1)])


def test_planar_open_rod_in_3d():
    flat = oe.solve(problem("clamped_gaussian_bump"))
    sol = oe.solve(as_spatial("clamped_gaussian_bump"))
    assert sol.status == flat.status == "solved"
    # both ends on the e₁ axis with tangents e₁: the 3-D problem may rotate the planar answer about e₁
    assert sol.energy == pytest.approx(flat.energy, rel=1e-9)
    flat_pos = np.column_stack([np.asarray(flat.position), np.zeros(len(flat.s))])
    assert np.max(np.abs(_axial(sol) - _axial(type("F", (), {"position": flat_pos})))) < 1e-8
    # a₃ᴰ = −(a, 0) (NOTES.md), up to that rotation: same magnitude, a₁ component
    assert np.linalg.norm(sol.multipliers["a"]) == pytest.approx(np.linalg.norm(flat.multipliers["a"]), rel=1e-6)
    assert sol.multipliers["a"][0] == pytest.approx(-flat.multipliers["a"][0], rel=1e-6, abs=1e-9)


def test_scaling_law_constant_stiffness():
    base = problem("holonomy_circle_constant")
    lam = 2.5
    a = oe.solve(base)
    b = oe.solve(base.replace(curve__length=lam * base.length))
    assert a.status == b.status == "solved"
    assert b.energy == pytest.approx(a.energy / lam, rel=1e-9)
    assert b.holonomy == pytest.approx(a.holonomy, abs=1e-9)
    # with constant stiffness the start point may slide along the curve (a family of solutions in the gauge
    # γ(0) = 0, T(0) = e₁): compare what does not depend on it, ∫|κ|⁴ ds, which scales as λ⁻³ (trapezoid
    # rule on the periodic samples: spectrally accurate)
    def k4(x):
        k = np.linalg.norm(np.asarray(x.curvature), axis=1)
        return np.sum(k[:-1] ** 4) * (x.s[1] - x.s[0])
    assert k4(b) == pytest.approx(k4(a) / lam ** 3, rel=1e-8)


def test_paper_right_example_polished_by_stationary_mode():
    p = problem("paper_3d_right_stationary")
    sol = oe.solve(p)
    assert sol.status == "solved", sol.message
    assert sol.solver["iterations"] <= 5
    gaps = sol.certificate["gaps"]
    assert gaps["position"] < 1e-9 and gaps["tangent"] < 1e-9
    assert sol.holonomy == pytest.approx(5.6769, abs=1e-9)
    # printed to 4 decimals (±5e-5), for a length and phase printed to ±5e-5 that move B by ±3.4e-5 each
    assert sol.energy == pytest.approx(18.6657, abs=1.2e-4)
    assert sol.certificate["necessary_condition"]["passed"]
    # the printed constants are rounded and do not close (NOTES.md): they are ours plus a perturbation Δ, and
    # Δ must explain their closure gap to first order, gap(paper) ≈ J·Δ with J = ∂(γ(L), T(L))/∂(a, b) at our
    # curve (independent re-integration, central differences); the remainder is second order in Δ (measured
    # 2.5 % of the gap)
    rho = independent.stiffness(sol.problem["stiffness"], True)
    ours = np.concatenate([sol.multipliers["a"], sol.multipliers["b"]])
    paper = np.concatenate([RIGHT_A, RIGHT_B])
    closure = lambda k: independent.spatial_closure(rho, k[:3], k[3:], sol.length)
    assert np.linalg.norm(closure(ours)) < 1e-8
    gap = closure(paper)
    assert np.linalg.norm(gap[:3]) > 1e-3  # the printed numbers miss by about 3e-3
    h = 1e-6
    J = np.column_stack([(closure(ours + h * e) - closure(ours - h * e)) / (2 * h) for e in np.eye(6)])
    assert np.linalg.norm(J @ (paper - ours) - gap) < 0.1 * np.linalg.norm(gap)
    again = oe.solve(p.replace(solver__intervals=120))
    assert again.energy == pytest.approx(sol.energy, rel=1e-9)  # reproducible, and mesh-converged
    assert np.allclose(np.concatenate([again.multipliers["a"], again.multipliers["b"]]), ours, rtol=0, atol=1e-9)


def test_minimize_leaves_the_paper_saddle_for_a_lower_energy_curve():
    # same length and holonomy as the paper's "right" curve (a saddle, B = 18.666): minimize mode, started on
    # the paper's curve, must find a certified curve of much lower energy with the prescribed holonomy
    sol = oe.solve(problem("paper_3d_right_minimize"))
    assert sol.status == "solved", sol.message
    assert sol.energy < 0.5 * 18.6657
    assert sol.holonomy == pytest.approx(5.6769, abs=1e-9)
    assert sol.residuals["mu_drift"] < 1e-9
    assert sol.certificate["necessary_condition"]["passed"]
    # not below the bound every closed space curve obeys, B ≥ 2π²/∫ϱ⁻¹ ds (Fenchel and Cauchy–Schwarz, NOTES.md),
    # and a stationary curve: its constants re-integrate independently to the reported, closed curve
    rho = independent.stiffness(sol.problem["stiffness"], True)
    s = np.linspace(0.0, sol.length, 20001)
    assert sol.energy > 2 * math.pi ** 2 / np.trapezoid(1 / rho(s), s)
    independent.assert_agrees(sol)
    assert sol.error_estimate["energy"] <= sol.solver["tol"]


def test_mu_constant_and_lambda_identity_on_variable_stiffness_curve():
    sol = oe.solve(problem("rod3d_clamped_clamped", output__samples=2001))
    assert sol.status == "solved"
    assert sol.residuals["mu_drift"] < 1e-9
    # Λ' = −½ϱ'|T'|² (curvature theorem for elastic curves), with Λ from the multipliers
    s = np.asarray(sol.s)
    lam = np.asarray(sol.multipliers["Lambda"])
    _, drho = make_profile(sol.problem["stiffness"], False).evaluate(s)
    k2 = np.sum(np.asarray(sol.curvature) ** 2, axis=1)
    dlam = np.gradient(lam, s, edge_order=2)
    expected = -0.5 * drho * k2
    assert np.max(np.abs(dlam - expected)[5:-5]) < 1e-3 * np.max(np.abs(expected))


@pytest.mark.parametrize("h", [0.05, math.pi - 0.05, math.pi + 0.05, 2 * math.pi - 0.05, -0.05 + 4 * math.pi])
def test_prescribed_holonomy_is_achieved(h):
    # near 0 and 2π from a tilted circle; near π the minimiser is far from any circle: from a trefoil
    guess = {} if math.cos(h) > 0 else {"initial__shape": "torus_knot"}
    sol = oe.solve(problem("holonomy_circle_constant", curve__holonomy=h, **guess))
    assert sol.status == "solved", sol.message
    assert math.cos(sol.holonomy - h) == pytest.approx(1.0, abs=1e-12)
    assert sol.certificate["gaps"]["holonomy"] < 1e-8
    assert sol.residuals["mu_drift"] < 1e-9


def test_free_twist_with_end_normals_is_measured_from_the_start_normal():
    # README Conventions: the parallel frame starts at the start normal W_a when one is given, and an open curve's
    # holonomy transports U₀ = W_a to U(L) = cos h·W_b + sin h·T(L)×W_b. With end normals but no prescribed
    # holonomy (free twist) the frame started at T(0)×e₂ = e₃ instead of W_a = e₂: the holonomy was off by π/2
    # (3.5567 against 1.9859) and κ₁, κ₂ were those of another frame (off by 6.7 and 10.5)
    data = problem("rod3d_twisted_ends").to_dict()
    data["curve"].pop("holonomy")
    data["ends"]["end"]["position"] = [0.6, 0.1, 0.05]  # off the axis: no family of turned curves
    sol = oe.solve(oe.problem_from_dict(data))
    assert sol.status == "solved", sol.message
    w_a, w_b = (np.asarray(data["ends"][e]["normal"], dtype=float) for e in ("start", "end"))
    a, b = np.asarray(sol.multipliers["a"]), np.asarray(sol.multipliers["b"])
    s = np.asarray(sol.s)
    rhs = independent.spatial_rhs(independent.stiffness(sol.problem["stiffness"], False), a, b)
    re = solve_ivp(rhs, (0.0, sol.length), np.concatenate([sol.position[0], sol.tangent[0], w_a, [0.0]]),
                   method="DOP853", t_eval=s, rtol=1e-13, atol=1e-14).y.T
    u_end, t_end = re[-1, 6:9], re[-1, 3:6]
    h = math.atan2(np.dot(u_end, np.cross(t_end, w_b)), np.dot(u_end, w_b)) % (2 * math.pi)
    assert math.cos(sol.holonomy - h) == pytest.approx(1.0, abs=1e-12)
    dt = np.array([rhs(si, x)[3:6] for si, x in zip(s, re)])
    kappa = np.column_stack([-np.sum(dt * re[:, 6:9], axis=1), -np.sum(dt * np.cross(re[:, 3:6], re[:, 6:9]), axis=1)])
    assert np.max(np.abs(np.asarray(sol.curvature) - kappa)) < 1e-8 * np.max(np.abs(kappa))
    assert np.max(np.linalg.norm(sol.evaluate(s)["normal"] - re[:, 6:9], axis=1)) < 1e-9  # evaluate's frame: the same


@pytest.mark.parametrize("name, u0", [("rod3d_clamped_clamped", [0.0, 0.0, 1.0]),  # T(0)×e₂ = e₃ (no start normal)
                                      ("closed3d_gaussian_bumps", [0.0, 1.0, 0.0])])  # closed: U(0) = e₂
def test_curvature_function_of_a_model_without_a_frame_does_not_depend_on_the_sample_count(name, u0):
    # a model without a parallel normal (3-D, no holonomy) took (κ₁, κ₂) in a frame transported along the output
    # samples (fourth order in their spacing): with output.samples = 11, rod3d_clamped_clamped's were off by 9e-5 of
    # max |κ| (5e-3 with 5 samples) at tol 1e-8, while every other field is the same at any sample count; now the
    # reconstruction's frame, chained across the mesh points. Truth: DOP853 on condition 4 with U' = −⟨U, T'⟩T.
    data = problem(name).to_dict()
    data["curve"].pop("holonomy", None)  # closed3d_gaussian_bumps: free twist, no frame in the model
    data["output"] = {**data.get("output", {}), "samples": 11}
    sol = oe.solve(oe.problem_from_dict(data))
    assert sol.status == "solved", sol.message
    a, b = np.asarray(sol.multipliers["a"]), np.asarray(sol.multipliers["b"])
    s = np.asarray(sol.s)
    rhs = independent.spatial_rhs(independent.stiffness(sol.problem["stiffness"], sol.closed), a, b)
    re = solve_ivp(rhs, (0.0, sol.length), np.concatenate([sol.position[0], sol.tangent[0], u0, [0.0]]),
                   method="DOP853", t_eval=s, rtol=1e-13, atol=1e-14).y.T
    dt = np.array([rhs(si, x)[3:6] for si, x in zip(s, re)])
    kappa = np.column_stack([-np.sum(dt * re[:, 6:9], axis=1), -np.sum(dt * np.cross(re[:, 3:6], re[:, 6:9]), axis=1)])
    assert np.max(np.abs(np.asarray(sol.curvature) - kappa)) < 1e-9 * np.max(np.abs(kappa))


def test_modes_agree_in_3d():
    a = oe.solve(problem("rod3d_clamped_clamped"))
    b = oe.solve(problem("rod3d_clamped_clamped", solver__mode="stationary"))
    assert a.status == b.status == "solved"
    assert b.energy == pytest.approx(a.energy, rel=1e-9)
    assert np.allclose(a.multipliers["a"], b.multipliers["a"], rtol=1e-6, atol=1e-8)
    assert np.allclose(a.multipliers["b"], b.multipliers["b"], rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("name", shipped(3))
def test_shipped_spatial_problems_certify(name):
    sol = solve_shipped(name)
    assert sol.residuals["mu_drift"] < 1e-9
    assert sol.residuals["euler_lagrange"] < 1e-5
    if sol.problem["curve"].get("holonomy") is not None:
        assert sol.certificate["gaps"]["holonomy"] < 1e-8
    # not only the project's own certificate: scipy re-integration of condition 4 with ϱ from the file, the
    # parallel frame's κ₁, κ₂, μ and the holonomy (tests/independent.py)
    independent.assert_agrees(sol)
