"""Solving to a requested accuracy (issue 4): refinement reaches tol, the error estimates are honest, presets.

Truth: the constant-moment curves of NOTES.md (closed-form energy; the exact curve is scipy's DOP853
integration of κ = c/ϱ with the exact c and ϱ evaluated independently of the package, rtol 1e-12, see
tests/independent.py), the figure-eight
(B·L closed form). Honesty, as the issue states it: true/2 ≤ estimate ≤ 100·true, checked wherever the true
error is above the floor that Ipopt's tolerance and double precision leave (1e-12 relative).
"""

import math
from pathlib import Path

import numpy as np
import pytest

import dataclasses

import independent
import ocp_elastica as oe
from ocp_elastica import refinement
from ocp_elastica.stiffness import make_profile
from conftest import constant_moment_exact, problem

FLOOR = 1e-12
# the reference curve's tolerance: at independent.RTOL = 1e-12 its own error (1.1e-12·L at the end of the
# 3-fold curve) is above the floor and above the error of a solve at tol 1e-8
EXACT_RTOL = 3e-14
FIGURE_EIGHT_BL = 56.21980487066069


def exact_curve(p: oe.Problem, c: float, s: np.ndarray) -> np.ndarray:
    """The constant-moment curve (a = 0, ϱκ = c) from γ(0) = 0, θ(0) = 0 at the arc lengths s: DOP853 at
    rtol EXACT_RTOL."""
    rho = independent.stiffness(p.stiffness, p.closed)
    return independent.planar_curve(rho, np.zeros(2), c, 0.0, np.zeros(2), s, EXACT_RTOL)[:, 1:3]


def honest(estimate: float, true: float) -> bool:
    return true < FLOOR or true / 2 <= estimate <= 100 * true


@pytest.mark.parametrize("name,n,k", [("paper_planar_3fold_k1", 3, 1), ("paper_planar_5fold_k3", 5, 3)])
@pytest.mark.parametrize("tol", [1e-6, 1e-8, 1e-10])
def test_refinement_reaches_tol_with_honest_estimates(name, n, k, tol):
    # start far too coarse (8 intervals) so that the loop has to refine
    sol = oe.solve(problem(name, solver__tol=tol, solver__intervals=8))
    c, B = constant_moment_exact(n, k)
    assert sol.status == "solved", sol.message
    true_position = np.max(np.linalg.norm(np.asarray(sol.position) - exact_curve(sol_problem(sol), c,
                                                                                 np.asarray(sol.s)), axis=1))
    true_position /= sol.length
    true_energy = abs(sol.energy - B) / B
    est = sol.error_estimate
    assert true_position <= tol and true_energy <= tol
    assert est["position"] <= tol and est["energy"] <= tol
    assert honest(est["position"], true_position), (est, true_position)
    assert honest(est["energy"], true_energy), (est, true_energy)
    # every mesh tried: its energy estimate against its true energy error
    history = sol.mesh["history"]
    assert len(history) >= 2 and history[0]["intervals"] == 8 and history[-1]["intervals"] == sol.mesh["intervals"]
    for level in history:
        assert honest(level["estimate"]["energy"], abs(level["energy"] - B) / B), level


def sol_problem(sol: oe.Solution) -> oe.Problem:
    return oe.problem_from_dict(sol.problem)


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_figure_eight_energy_estimate_is_honest(tol):
    # constant stiffness: the start point slides along the curve, the energy does not
    sol = oe.solve(problem("figure_eight", solver__tol=tol, solver__intervals=8, solver__degree=3))
    assert sol.status == "solved", sol.message
    B = FIGURE_EIGHT_BL / sol.length
    for level in sol.mesh["history"]:
        assert honest(level["estimate"]["energy"], abs(level["energy"] - B) / B), level
    assert abs(sol.energy - B) / B <= tol


def _failing_on(monkeypatch, failing: set[int]) -> None:
    """Make every solve on a mesh of one of the ``failing`` interval counts report that Ipopt did not converge
    (whether Ipopt fails on a given coarse mesh is an accident of rounding; the loop's answer to it is not)."""
    class Failing(refinement.Solver):
        def solve(self, **changes):
            sol = super().solve(**changes)
            return dataclasses.replace(sol, status="not_converged") if self.layout.N in failing else sol
    monkeypatch.setattr(refinement, "Solver", Failing)


@pytest.mark.parametrize("failing", [{8}, {8, 16}])
def test_a_first_mesh_too_coarse_to_converge_is_halved(monkeypatch, failing):
    # Ipopt fails on the first mesh (8 intervals) or on the first two: the loop starts again from the guess on
    # the halved mesh (at most twice) and refines to tol
    _failing_on(monkeypatch, failing)
    sol = oe.solve(problem("paper_planar_3fold_k1", solver__tol=1e-10, solver__intervals=8))
    assert sol.status == "solved", sol.message
    history = sol.mesh["history"]
    assert [h["intervals"] for h in history[:len(failing) + 1]] == [8, 16, 32][:len(failing) + 1]
    assert [h["status"] for h in history[:len(failing)]] == ["not_converged"] * len(failing)
    assert all(h["status"] != "not_converged" for h in history[len(failing):])
    B = constant_moment_exact(3, 1)[1]
    assert abs(sol.energy - B) / B <= 1e-10


def test_a_first_mesh_that_never_converges_is_halved_twice_then_reported(monkeypatch):
    _failing_on(monkeypatch, {8, 16, 32})
    sol = oe.solve(problem("paper_planar_3fold_k1", solver__tol=1e-10, solver__intervals=8))
    assert sol.status == "not_converged" and sol.error_estimate is None
    assert [(h["intervals"], h["status"]) for h in sol.mesh["history"]] == [(i, "not_converged") for i in (8, 16, 32)]


def test_unreachable_tol_within_the_cap_is_not_converged_with_its_estimate():
    sol = oe.solve(problem("paper_planar_3fold_k1", solver__tol=1e-10, solver__intervals=4, solver__degree=2,
                           solver__max_intervals=16))
    assert sol.status == "not_converged"
    assert "max_intervals = 16" in sol.message
    assert sol.error_estimate is not None and max(sol.error_estimate.values()) > 1e-10
    assert sol.mesh["intervals"] <= 16 and sol.mesh["history"][-1]["status"] == "not attempted"


def test_refined_mesh_is_graded_where_the_stiffness_is_small():
    # stiffness contrast 100 on the constant-moment family: the curvature c/ϱ peaks where ϱ is small, so the
    # refinement splits the intervals there; the answer meets tol against the closed form
    A = 99 / 101
    sol = oe.solve(problem("paper_planar_3fold_k1", stiffness__amplitude=A, stiffness__offset=1.0,
                           solver__tol=1e-8))
    assert sol.status == "solved", sol.message
    assert not sol.mesh["uniform"] and len(sol.mesh["history"]) >= 2
    h = np.diff(sol.mesh["edges"])
    assert h.max() / h.min() >= 4
    # the smallest intervals sit where ϱ(s) = 1 + A sin(s + ξ) is small (its minimum is 1 − A ≈ 0.02)
    mid = 0.5 * (np.asarray(sol.mesh["edges"][:-1]) + np.asarray(sol.mesh["edges"][1:]))
    rho_mid = make_profile(sol_problem(sol).stiffness, True).evaluate(mid)[0]
    assert rho_mid[np.argmin(h)] < 0.2 and rho_mid[np.argmax(h)] > 1.0
    c, B = constant_moment_exact(3, 1, A, 1.0)
    assert abs(sol.energy - B) / B <= 1e-8
    true_position = np.max(np.linalg.norm(np.asarray(sol.position) - exact_curve(sol_problem(sol), c,
                                                                                 np.asarray(sol.s)), axis=1))
    assert true_position / sol.length <= 1e-8
    assert honest(sol.error_estimate["position"], true_position / sol.length)


def test_no_refine_solves_once_and_estimates_on_that_mesh():
    # 24 × 5 at tol 1e-6: errors well above the floor, below tol; the answer stays on those 24 intervals
    sol = oe.solve(problem("paper_planar_3fold_k1", solver__refine=False, solver__intervals=24, solver__tol=1e-6))
    assert sol.status == "solved" and sol.solver["solves"] == 1 and len(sol.mesh["history"]) == 1
    assert sol.mesh["intervals"] == 24 and sol.mesh["history"][0]["estimate"] == sol.error_estimate
    c, B = constant_moment_exact(3, 1)
    true_position = np.max(np.linalg.norm(np.asarray(sol.position) - exact_curve(sol_problem(sol), c,
                                                                                 np.asarray(sol.s)), axis=1))
    assert 1e-9 < true_position / sol.length <= 1e-6 and abs(sol.energy - B) / B > FLOOR
    assert honest(sol.error_estimate["position"], true_position / sol.length)
    assert honest(sol.error_estimate["energy"], abs(sol.energy - B) / B)


@pytest.mark.parametrize("name, field, true", [
    # the honesty scan's reproducers: solved on the certificate alone (before the estimate on the one mesh),
    # with a off by 1.2e-8 and 9e-8 (against tol-1e-11 references) at tol 1e-8
    ("2d_cc_narrow_bump_0_02L_contrast_10__unrefined_48x5", "a", 1.2e-8),
    ("2d_closed_narrow_bump_0_02L_turning_1__unrefined_48x5", "a", 9e-8)])
def test_no_refine_on_a_mesh_too_coarse_for_tol_is_not_converged(name, field, true):
    sol = oe.solve(oe.load_problem(Path(__file__).parent / "honesty" / f"{name}.toml"))
    assert sol.status == "not_converged" and sol.solver["solves"] == 1
    assert f"error estimate of {field} " in sol.message and "solver.refine = false keeps" in sol.message
    assert true / 2 <= sol.error_estimate[field] <= 2 * true


def test_presets_and_overrides():
    draft = problem("paper_planar_3fold_k1", solver__accuracy="draft")
    assert (draft.solver["intervals"], draft.solver["degree"], draft.solver["tol"]) == (16, 4, 1e-4)
    fine = draft.replace(solver__accuracy="fine", solver__degree=7)
    assert (fine.solver["intervals"], fine.solver["degree"], fine.solver["tol"]) == (128, 7, 1e-10)
    assert draft.replace(solver__intervals=2000).solver["max_intervals"] == 2000  # the cap follows the mesh
    sol = oe.solve(draft)
    c, B = constant_moment_exact(3, 1)
    assert sol.status == "solved" and abs(sol.energy - B) / B <= 1e-4
    assert sol.error_estimate["position"] <= 1e-4


def test_preset_in_a_file_and_a_bad_preset(tmp_problem):
    text = (problem("paper_planar_3fold_k1").source and open(problem("paper_planar_3fold_k1").source).read())
    text = text.replace("[solver]", "[solver]\naccuracy = \"draft\"") if "[solver]" in text else \
        text + "\n[solver]\naccuracy = \"draft\"\n"
    assert oe.load_problem(tmp_problem(text)).solver["intervals"] == 16
    with pytest.raises(oe.ProblemError, match="solver.accuracy"):
        oe.load_problem(tmp_problem(text.replace('"draft"', '"ultra"')))


@pytest.mark.parametrize("m", [1, 3])
@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_circle_estimates_are_honest(m, tol):
    # ϱ ≡ r: the m-fold circle, B = 2π²m²r/L; through γ(0) = 0 with T(0) = e₁ it is
    # γ(s) = (sin κs, 1 − cos κs)/κ, κ = 2πm/L, so the position error is known too
    sol = oe.solve(problem("circle_3fold", curve__turning_number=m, initial__turns=m, solver__tol=tol,
                           solver__intervals=4, solver__degree=3))
    assert sol.status == "solved", sol.message
    L, r = sol.length, sol.problem["stiffness"]["value"]
    kappa, B = 2 * math.pi * m / L, 2 * math.pi ** 2 * m ** 2 * r / L
    s = np.asarray(sol.s)
    exact = np.column_stack([np.sin(kappa * s), 1 - np.cos(kappa * s)]) / kappa
    true_position = np.max(np.linalg.norm(np.asarray(sol.position) - exact, axis=1)) / L
    assert true_position <= tol and abs(sol.energy - B) / B <= tol
    assert honest(sol.error_estimate["position"], true_position), (sol.error_estimate, true_position)
    for level in sol.mesh["history"]:
        assert honest(level["estimate"]["energy"], abs(level["energy"] - B) / B), level


@pytest.mark.parametrize("n,k", [(3, 2), (3, 4), (5, 1), (5, 6), (5, 11)])
def test_other_paper_examples_refine_honestly(n, k):
    sol = oe.solve(problem(f"paper_planar_{n}fold_k{k}", solver__intervals=16))
    c, B = constant_moment_exact(n, k)
    assert sol.status == "solved", sol.message
    true_position = np.max(np.linalg.norm(np.asarray(sol.position) - exact_curve(sol_problem(sol), c,
                                                                                 np.asarray(sol.s)), axis=1))
    true_position /= sol.length
    assert true_position <= 1e-8 and abs(sol.energy - B) / B <= 1e-8
    assert honest(sol.error_estimate["position"], true_position), (sol.error_estimate, true_position)
    for level in sol.mesh["history"]:
        assert honest(level["estimate"]["energy"], abs(level["energy"] - B) / B), level


# ------------------------------------------------------------------ the estimate without a second solve (issue 10)
def test_a_mesh_that_meets_tol_is_solved_once():
    # the estimate comes from the solve's own mesh (estimate.py): no check solve on the halved mesh
    for name in ("paper_planar_3fold_k1", "pinned_pinned"):
        sol = oe.solve(problem(name))
        assert sol.status == "solved", sol.message
        assert sol.solver["solves"] == len(sol.mesh["history"]) == 1, sol.mesh["history"]
        assert 0.0 < sol.solver["estimate_seconds"] < sol.solver["total_seconds"]


@pytest.mark.parametrize("tol", [1e-6, 1e-9])
def test_the_halved_mesh_fallback_is_honest(monkeypatch, tol):
    # where the linearised correction is not trusted the halved-mesh solve estimates the error, as before
    monkeypatch.setattr(refinement, "single_mesh", lambda solver, sol: None)
    sol = oe.solve(problem("paper_planar_3fold_k1", solver__tol=tol, solver__intervals=8))
    c, B = constant_moment_exact(3, 1)
    assert sol.status == "solved", sol.message
    assert sol.solver["solves"] > len([h for h in sol.mesh["history"] if h["status"] != "not attempted"])
    true_position = np.max(np.linalg.norm(np.asarray(sol.position) - exact_curve(sol_problem(sol), c,
                                                                                 np.asarray(sol.s)), axis=1))
    true_position /= sol.length
    assert true_position <= tol and honest(sol.error_estimate["position"], true_position), sol.error_estimate
    for level in sol.mesh["history"]:
        assert honest(level["estimate"]["energy"], abs(level["energy"] - B) / B), level
    from test_field_accuracy import true_errors
    for field, value in true_errors(sol, 3, 1, 1.5).items():  # every field: the deviations plus the between-mesh share
        assert honest(sol.error_estimate[field], value), (field, sol.error_estimate[field], value)


@pytest.mark.parametrize("name,intervals", [("paper_3d_right_stationary", 20), ("rod3d_free_tangent", 4),
                                            ("pinned_pinned", 3)])
def test_single_mesh_estimate_against_a_refined_solve(name, intervals):
    # truth by refinement: the solve on a mesh 4× finer (its error is 4^(2d) ≈ 1e7 times smaller) gives the
    # error of the coarse solve's mesh points, constants and energy; the estimate must be honest for each
    # (3-D closed with a rotation gauge, 3-D open with a free tangent, 2-D pinned–pinned). The 3-D curve on 20
    # intervals: position error 1.8e-9 (on 24, 5e-11 since the samples are chained through the certificate grid;
    # 4.5e-8 before, the error of one order-12 step across an interval that turns T by ~2 rad)
    from ocp_elastica import estimate
    base = oe.load_problem(refinement_root() / "problems" / f"{name}.toml").replace(solver__refine=False)
    coarse, fine = (refinement.Solver(base.replace(solver__intervals=n)) for n in (intervals, 4 * intervals))
    sol, ref = coarse.solve(), fine.solve()
    assert sol.status in ("solved", "not_certified") and ref.status == "solved"
    est = estimate.estimate(coarse, sol)
    assert est is not None
    s_ref = np.asarray(ref.s)
    assert np.allclose(np.asarray(sol.s), s_ref)
    true = {"position": np.max(np.linalg.norm(np.asarray(sol.position) - np.asarray(ref.position), axis=1)) / sol.length,
            "tangent": np.max(np.linalg.norm(np.asarray(sol.tangent) - np.asarray(ref.tangent), axis=1)),
            "energy": abs(sol.energy - ref.energy) / max(abs(ref.energy), coarse.scale.stiffness / sol.length)}
    scale = {"a": coarse.scale.stiffness / sol.length ** 2, "b": coarse.scale.stiffness / sol.length,
             "c": coarse.scale.stiffness / sol.length}
    for key in ("a", "b", "c"):
        if key in sol.multipliers:
            true[key] = float(np.linalg.norm(np.atleast_1d(np.asarray(sol.multipliers[key], dtype=float)
                                                           - np.asarray(ref.multipliers[key], dtype=float)))) / scale[key]
    assert true["position"] > 1e3 * FLOOR and true["energy"] > FLOOR, true  # coarse enough to mean something
    for key, value in true.items():
        assert honest(est[key], value), (key, est[key], value)
    # the reported curve is the reconstruction, so its error at the samples is the corrected states' difference
    # from it at both sides of every mesh point: measured 0.99–1.02 of the true error for position and tangent on
    # these three; without the left limits (the reconstruction across each interval) 0.55–0.66
    for key in ("position", "tangent"):
        assert est[key] >= 0.8 * true[key], (key, est[key], true[key])


def refinement_root():
    from pathlib import Path
    return Path(__file__).resolve().parent.parent


def test_constants_and_lambda_are_gated_unless_the_problem_has_a_family():
    from ocp_elastica.status import Status, conclude, gated_keys
    estimate = {"position": 1e-10, "tangent": 1e-10, "curvature": 1e-10, "energy": 1e-12, "Lambda": 1e-10,
                "a": 3e-8, "c": 1e-10}
    fixed = conclude("solved", "m", estimate, None, 1e-8, gated_keys(False))
    family = conclude("solved", "m", estimate, None, 1e-8, gated_keys(True))
    assert fixed.status == Status.NOT_CONVERGED and "error estimate of the a" in fixed.message
    assert family.status == Status.SOLVED
    assert refinement.in_family(problem("circle_3fold").to_dict())
    assert not refinement.in_family(problem("paper_planar_3fold_k1").to_dict())


def test_a_planar_rod_with_clamped_ends_on_one_axis_has_its_constants_gated():
    # the turn about the ends' axis is a family of space curves only: clamped_gaussian_bump (2-D, ends and tangents
    # on e₁) was taken for one, so at tol 1e-5 on 16 × 3 it stopped "solved" with the estimate of a at 2.8e-5
    # (its true error, against the fine preset at tol 1e-11, 2.8e-5 too); now refined until a is within tol
    assert not refinement.in_family(problem("clamped_gaussian_bump").to_dict())
    assert refinement.in_family(problem("rod3d_twisted_ends").to_dict())
    sol = oe.solve(problem("clamped_gaussian_bump", solver__tol=1e-5, solver__intervals=16, solver__degree=3))
    assert sol.status == "solved", sol.message
    assert all(sol.error_estimate[k] <= 1e-5 for k in ("Lambda", "a", "c")), sol.error_estimate


def test_a_non_finite_estimate_stops_the_refinement_loudly(monkeypatch):
    def infinite(solver, sol):
        return {"position": float("inf"), "tangent": 0.0, "curvature": 0.0, "energy": 0.0}
    monkeypatch.setattr(refinement, "single_mesh", infinite)
    sol = oe.solve(problem("paper_planar_3fold_k1", solver__intervals=8))
    assert sol.status == "not_converged" and "not finite" in sol.message
    assert sol.solver["solves"] == 1


def test_an_estimate_at_its_rounding_floor_stops_the_refinement_with_advice(monkeypatch):
    # a field whose estimate no refinement lowers (here: c held at 3e-10 by a wrapper; the discretisation part
    # of every other field keeps falling) must not drive the mesh to max_intervals: after STALLS refinements in
    # a row that do not halve it the refinement stops, names the field and says which tol can be certified
    real = refinement.single_mesh

    def floored(solver, sol):
        out = real(solver, sol)
        return None if out is None else {**out, "c": max(out["c"], 3e-10)}
    monkeypatch.setattr(refinement, "single_mesh", floored)
    sol = oe.solve(problem("paper_planar_3fold_k1", solver__tol=1e-10, solver__intervals=8,
                           solver__max_intervals=4096))
    assert sol.status == "not_converged"
    assert "error estimate of c stopped decreasing" in sol.message and "loosen tol to 6e-10" in sol.message
    cs = [h["estimate"]["c"] for h in sol.mesh["history"] if h.get("estimate")]
    assert cs[-refinement.STALLS - 1:] == [3e-10] * (refinement.STALLS + 1) and cs[-refinement.STALLS - 2] > 3e-10
    assert sol.mesh["intervals"] < 200 and sol.certificate["passed"]


def test_an_estimate_that_stalls_at_order_one_is_not_called_a_rounding_floor(monkeypatch):
    # clamped_gaussian_bump with stiffness.offset = 0 (ϱ ≈ 1e-8 at the ends): the tangent's estimate stayed at 2.0 on
    # 16, 46, 126 intervals and the message called that "that field's rounding floor" and advised "loosen tol to 4
    # or more", a tol that the problem file refuses (at most 0.1). Here c is held at 0.3 by a wrapper
    real = refinement.single_mesh

    def floored(solver, sol):
        out = real(solver, sol)
        return None if out is None else {**out, "c": max(out["c"], 0.3)}
    monkeypatch.setattr(refinement, "single_mesh", floored)
    sol = oe.solve(problem("paper_planar_3fold_k1", solver__tol=1e-4, solver__intervals=8))
    assert sol.status == "not_converged" and "error estimate of c stopped decreasing" in sol.message
    assert "rounding floor" not in sol.message and "loosen tol" not in sol.message
    assert "no tol (at most 0.1) can certify it" in sol.message


def test_tol_1e_11_from_degree_9_stops_at_the_floor_of_the_force_instead_of_running_to_the_cap():
    # the 3-D polish from 56 × 9: the estimate of a is ≈ 1e-11 of ϱ_ref/L² (the rounding floor of the linearised
    # correction at degree 9), which no mesh lowers; before, the refinement went on to 900 intervals and then
    # refused the 1,800-interval mesh. With the samples chained through the certificate grid (their error no
    # longer that of one step across an interval) 68 intervals meet it (a: estimate 6.3e-12, 1.0e-11 from a
    # 160 × 9 solve, itself at that floor; before: 56 → 80 → 101 → 118, "stopped decreasing" at 1.1e-11)
    sol = oe.solve(problem("paper_3d_right_stationary", solver__tol=1e-11, solver__intervals=56,
                           solver__degree=9))
    assert sol.status == "solved" or (sol.status == "not_converged" and "stopped decreasing" in sol.message), \
        sol.message
    assert sol.mesh["intervals"] <= 200
    ref = oe.solve(problem("paper_3d_right_stationary", solver__tol=1e-9, solver__intervals=160, solver__degree=9,
                           solver__refine=False))
    scale = sol.collocation["stiffness_scale"] / sol.length ** 2  # ϱ_ref/L²
    true_a = np.linalg.norm(np.asarray(sol.multipliers["a"]) - np.asarray(ref.multipliers["a"])) / scale
    assert true_a <= 3e-11 and true_a / 3 <= sol.error_estimate["a"]  # at the floor: within 3× of it
