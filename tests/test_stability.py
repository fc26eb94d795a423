"""The stability index (ocp_elastica/stability.py) against known truth: the closed-form eigenvalues of a planar
circle's second variation, Maddocks' n − 1 for the n-th pinned–pinned Euler elastica under rigid loading,
Langer–Singer for closed space curves of constant stiffness, the paper's 3-D saddle, a clamped rod's first
buckled mode, and the zero mode of the figure-eight's sliding start point."""

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.special import ellipe, ellipk
from scipy.optimize import brentq

import ocp_elastica as oe
from conftest import PROBLEMS, problem
from ocp_elastica.cli import main
from ocp_elastica.stability import MESH_TOL
from ocp_elastica.symmetries import ZERO_TOL, zero_tolerance


def _solve(data):
    data.setdefault("solver", {})["stability"] = True
    return oe.solve(oe.problem_from_dict(data))


def _checked(sol):
    """The stability report, after checking that it exists and is mesh-converged."""
    s = sol.stability
    assert sol.status == "solved" and s is not None and s["index"] is not None
    assert s["mesh_check"]["converged"] and s["mesh_check"]["index"] == s["index"]
    assert s["mesh_check"]["intervals"] == 2 * sol.mesh["intervals"]
    return s


def test_planar_circle_eigenvalues_are_the_closed_form():
    # a = 0 on the circle, so δ²B = ∫ϱ δθ'² ds on the periodic δθ with ∫δθ JT ds = 0 (closure), each direction
    # normalised modulo the rotations (δθ → δθ + ω, which the gauge δθ(0) = 0 fixes): min_ω (1/L)∫(δθ + ω)² ds = 1,
    # i.e. δθ of mean 0. Closed form: δθ = cos, sin(2πns/L) for n ≥ 1, n ≠ k (closure removes n = k), each with
    # δ²B = 4π²n²ϱ/L, twice.
    L, rho, k = 5.0, 2.0, 3
    sol = oe.solve(problem("circle_3fold", solver__stability=True))
    s = _checked(sol)
    assert s["index"] == 0 and s["stable"] is True
    exact = [4 * math.pi ** 2 * n * n * rho / L for n in (1, 1, 2, 2, 4)]
    assert np.allclose(s["eigenvalues"], exact, rtol=1e-9)  # the collocation's eigenvalue error: ≤ 1e-12 here
    assert s["method"] == "inertia"  # verified by the shifted counts, no fallback to the dense reference
    assert np.allclose(s["mesh_check"]["eigenvalues"], exact[:3], rtol=1e-9)
    assert s["zero_modes"] == []  # on a circle the slide is a rotation, which the gauge fixes


def test_a_closed_curves_eigenvalues_do_not_depend_on_where_its_start_point_is(tmp_path):
    """The figure-eight (constant ϱ: its start point slides) solved again from its own curve with the start
    point moved by L/7 and L/3 along it: the same curve, γ(0) and T(0) elsewhere, and the same eigenvalues. The
    gauged mass (δγ(0) = 0, δT(0) = 0 without the quotient) gave 24.4, 6.8 and 6.3 as the smallest."""
    base = problem("figure_eight", solver__stability=True)
    first = oe.solve(base)
    n = len(first.s) - 1
    for shift in (n // 7, n // 3):
        moved = {"dimension": 2, "s": list(first.s)}
        for key in ("position", "tangent", "curvature"):
            values = np.roll(np.asarray(getattr(first, key))[:-1], -shift, axis=0)
            values = np.concatenate([values, values[:1]])
            moved[key] = (values - values[0] if key == "position" else values).tolist()
        path = tmp_path / f"moved_{shift}.json"
        path.write_text(json.dumps(moved))
        again = oe.solve(base.replace(initial={"shape": "file", "path": str(path)}))
        assert again.status == "solved" and abs(again.energy - first.energy) <= 1e-12 * first.energy
        # the same curve started near first's sample ``shift`` (the slide lets the solve move it a little): its
        # curvature there, not at first's start
        assert abs(again.curvature[0] - first.curvature[shift]) < 1e-2 < 0.1 < abs(again.curvature[0] - first.curvature[0])
        assert again.stability["index"] == first.stability["index"] == 0
        assert np.allclose(again.stability["eigenvalues"], first.stability["eigenvalues"], rtol=1e-8)
        assert len(again.stability["zero_modes"]) == 1  # the slide


def test_a_sliding_space_loops_eigenvalues_are_the_same_wherever_its_solves_put_the_start():
    """``holonomy_circle_constant`` (constant ϱ: the start point slides) on 64 and 128 intervals: the same curve,
    its start point elsewhere (|T'(0)| 0.91 and 0.54), and — modulo the rotations the gauge fixes — the same
    eigenvalues (the gauged normalisation gave 4.95, 7.87, 21.5 and 5.76, 6.92, 18.4)."""
    coarse, fine = (oe.solve(problem("holonomy_circle_constant", solver__stability=True, solver__intervals=n))
                    for n in (64, 128))
    assert abs(coarse.energy - fine.energy) <= 1e-12 * fine.energy
    assert abs(np.linalg.norm(coarse.curvature[0]) - np.linalg.norm(fine.curvature[0])) > 0.1  # started elsewhere
    assert coarse.stability["index"] == fine.stability["index"] == 0
    assert np.allclose(coarse.stability["eigenvalues"], fine.stability["eigenvalues"], rtol=1e-8)


def _pinned_mode(n, gap=0.5):
    m = brentq(lambda m: 2 * ellipe(m) / ellipk(m) - 1 - gap, 1e-9, 1 - 1e-12)
    K, E = ellipk(m), ellipe(m)
    alpha = 2 * math.asin(math.sqrt(m))
    data = {"curve": {"dimension": 2, "closed": False, "length": 1.0},
            "stiffness": {"profile": "constant", "value": 1.0},
            "ends": {"start": {"position": [0, 0]}, "end": {"position": [gap, 0]}},
            "initial": {"shape": "shooting", "a": [(2 * n * K) ** 2, 0.0], "c": 0.0, "position": [0, 0],
                        "tangent": [math.cos(alpha), math.sin(alpha)]},
            "solver": {"mode": "stationary"}}
    return _solve(data), 8 * n * n * K * (E - (1 - m) * K)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_pinned_pinned_nth_mode_has_index_n_minus_1(n):
    sol, energy = _pinned_mode(n)
    assert sol.energy == pytest.approx(energy, rel=1e-10)  # it is the n-th mode
    s = _checked(sol)
    assert s["index"] == n - 1
    assert s["stable"] is (n == 1)
    assert s["eigenvalues"][n - 1] > 1.0 and (n == 1 or s["eigenvalues"][n - 2] < -1.0)


@pytest.mark.parametrize("turns", [1, 2])
def test_closed_space_circles_langer_singer(turns):
    # free holonomy, constant ϱ: only the once-covered circle is stable; an exactly planar guess keeps minimize
    # on the doubly covered circle, a saddle, and the message says so (the status stays the certificate's)
    sol = _solve({"curve": {"dimension": 3, "closed": True, "length": 2 * math.pi},
                  "stiffness": {"profile": "constant", "value": 1.0}, "initial": {"shape": "circle", "turns": turns}})
    assert sol.energy == pytest.approx(2 * math.pi ** 2 * turns ** 2 / (2 * math.pi), rel=1e-10)
    s = _checked(sol)
    if turns == 1:
        assert s["index"] == 0 and s["stable"] is True and "WARNING" not in sol.message
    else:
        assert s["index"] >= 1 and s["stable"] is False
        assert sol.status == "solved" and "WARNING: index" in sol.message and "saddle" in sol.message


def test_paper_3d_right_is_a_saddle():
    sol = oe.solve(problem("paper_3d_right_stationary", solver__stability=True))
    s = _checked(sol)
    assert s["index"] >= 1 and s["stable"] is False
    assert s["eigenvalues"][0] < -1.0
    assert "WARNING" not in sol.message  # stationary mode was asked for a stationary curve, not a minimum


def test_nearly_straight_clamped_rod_first_mode_is_stable():
    sol = _solve({"curve": {"dimension": 2, "closed": False, "length": 1.0},
                  "stiffness": {"profile": "constant", "value": 1.0},
                  "ends": {"start": {"position": [0, 0], "tangent": [1, 0]},
                           "end": {"position": [0.95, 0], "tangent": [1, 0]}}})
    s = _checked(sol)
    assert s["index"] == 0 and s["stable"] is True and s["eigenvalues"][0] > 0.1


def test_figure_eight_slide_is_a_zero_mode_not_an_instability():
    sol = oe.solve(problem("figure_eight", solver__stability=True))
    s = _checked(sol)
    assert len(s["zero_modes"]) == 1 and "slide" in s["zero_modes"][0]["generator"]
    assert abs(s["zero_modes"][0]["eigenvalue"]) < 1e-8
    assert s["index"] == 0 and s["eigenvalues"][0] > 1.0


def test_aligned_clamped_ends_rotation_is_a_zero_mode():
    # ends clamped along e₁ with end normals: turning the rod about e₁ (and its frame back) costs nothing
    sol = oe.solve(problem("rod3d_twisted_ends", solver__stability=True))
    s = _checked(sol)
    assert len(s["zero_modes"]) == 1 and "rotation e1" in s["zero_modes"][0]["generator"]
    assert s["index"] == 0 and s["degenerate"] == 0 and s["stable"] is True and s["eigenvalues"][0] > 1.0


@pytest.mark.parametrize("name, generator", [("figure_eight", "slide"), ("holonomy_circle_constant", "slide"),
                                             ("rod3d_twisted_ends", "rotation e1"), ("holonomy_torus_knot", "slide")])
def test_zero_modes_at_the_draft_preset(name, generator):
    """At draft accuracy (16 × 4, tol 1e-4) a symmetry's second variation is 4e-5 … 8e-5·ϱ_ref/L on these files
    (the mesh breaks the slide; the mesh check's interpolated point is stationary only to the discretisation):
    the zero-mode tolerance follows tol (10·tol), so they are zero modes as at the file's accuracy, not an
    unstable direction (the figure-eight was index 1, UNSTABLE, with the saddle WARNING) nor an undecided one
    (the other two: NOT mesh-converged, index 1 on the halved mesh). The torus knot's slide generator, read off
    the polynomials of 32 × 4, has a Rayleigh quotient of 2e-3 though its discrete zero mode's eigenvalue is
    6.5e-10: one step of inverse iteration on the candidates finds it (it was undecided, degenerate)."""
    sol = oe.solve(problem(name, solver__stability=True, solver__accuracy="draft"))
    s = _checked(sol)
    assert len(s["zero_modes"]) == 1 and generator in s["zero_modes"][0]["generator"]
    assert s["index"] == 0 and s["stable"] is True and s["mesh_check"]["converged"], s
    assert "WARNING" not in sol.message
    # at the file's accuracy the threshold is the fixed 1e-6 (10·tol is below it)
    assert zero_tolerance(SimpleNamespace(problem=problem(name))) == ZERO_TOL
    assert zero_tolerance(SimpleNamespace(problem=problem(name, solver__accuracy="draft"))) == pytest.approx(1e-3)


def test_a_straight_space_rod_has_its_two_bending_planes(tmp_path):
    """A straight 3-D cantilever (start clamped along e₁, end free, ϱ = 1, L = 1): the rotation about its own
    line moves nothing, and that zero generator made the symmetry search's SVD fail ('not computed: SVD did not
    converge', after a RuntimeWarning). δ²B = ∫|δT'|² on δT(0) = 0: ((k − ½)π)², each twice (two planes)."""
    path = tmp_path / "cantilever.toml"
    path.write_text('[curve]\ndimension = 3\nclosed = false\nlength = 1.0\n[stiffness]\nprofile = "constant"\n'
                    'value = 1.0\n[ends]\nstart = { position = [0.0, 0.0, 0.0], tangent = [1.0, 0.0, 0.0] }\n')
    sol = oe.solve(oe.load_problem(path).replace(solver__stability=True))
    s = _checked(sol)
    exact = [(math.pi / 2) ** 2] * 2 + [(3 * math.pi / 2) ** 2] * 2 + [(5 * math.pi / 2) ** 2]
    assert s["index"] == 0 and s["stable"] is True and not s["zero_modes"]
    assert np.allclose(s["eigenvalues"], exact, rtol=1e-8)


def test_off_by_default_and_the_cli_flag(tmp_path):
    assert oe.solve(problem("pinned_pinned")).stability is None
    assert main(["solve", str(PROBLEMS / "pinned_pinned.toml"), "-o", str(tmp_path), "--no-plot", "--stability"]) == 0
    data = json.loads((tmp_path / "pinned_pinned.json").read_text())
    assert data["stability"]["index"] == 0 and data["problem"]["solver"]["stability"] is True


def test_no_stability_index_for_a_result_that_did_not_converge():
    # README Stability/JSON: `stability` is null when the solve did not converge, and `not_converged` includes the
    # refinement stopping short of tol (max_intervals). Here Ipopt converges on every mesh (degree 2 on 8 intervals),
    # so only the refined result's final status says it failed: its index (of a curve 1e-3 off) was reported.
    sol = oe.solve(problem("pinned_pinned", solver__intervals=8, solver__max_intervals=8, solver__degree=2,
                           solver__stability=True))
    assert sol.status == "not_converged" and "max_intervals" in sol.message
    assert sol.stability is None and sol.to_dict()["stability"] is None


def test_stability_field_must_be_a_boolean(tmp_path, capsys):
    text = (PROBLEMS / "pinned_pinned.toml").read_text() + '\n[solver]\nstability = "yes"\n'
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["solve", str(path), "-o", str(tmp_path / "out")]) == 2
    assert "solver.stability" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_re_solve_reuses_the_energy_nlp_and_agrees_with_a_fresh_build():
    # the energy NLP of the analysis is built once per Solver; after a re-solve with new parameter values its
    # eigenvalues must be the fresh build's (same arithmetic up to rounding: 1e-9 relative)
    from ocp_elastica.stability import report

    p = oe.load_problem(PROBLEMS / "paper_planar_3fold_k1.toml").replace(solver__stability=True)
    solver = oe.Solver(p)
    solver.solve()
    report(solver, None)
    built = solver._energy_nlp
    solver.solve(stiffness__amplitude=0.8)
    again = report(solver, None)
    assert solver._energy_nlp is built
    fresh = oe.Solver(p.replace(stiffness__amplitude=0.8))
    fresh.solve()
    want = np.array(report(fresh, None)["eigenvalues"])
    assert again["index"] == 0 and np.allclose(again["eigenvalues"], want, rtol=1e-9, atol=0)


@pytest.mark.parametrize("name, minimize", [("pinned_pinned", True), ("rod3d_free_tangent", True),
                                            ("closed3d_gaussian_bumps", True), ("paper_3d_right_stationary", False)])
def test_point_derivatives_equal_casadi_ad_of_the_transcribed_nlp(name, minimize):
    # the KKT data of the analysis come from the one-interval Functions evaluated over a mesh, placed by index maps
    # (transcription.PointDerivatives, no NLP built): against CasADi's own AD of the whole transcribed MX NLP on an
    # uneven 5-interval mesh at a random point, multipliers and parameters (path rows, branch rows, symmetry
    # integral; the stationary model's globals and their link rows). Same arithmetic on the same expressions:
    # equal to rounding, 1e-10 relative to the largest entry
    import casadi as ca

    from ocp_elastica.transcription import PointDerivatives, transcribe

    solver = oe.Solver(problem(name))
    model, scheme = solver.model, solver.scheme
    mesh = np.array([0.0, 0.1, 0.35, 0.5, 0.8, 1.0])
    nlp, layout, _, _ = transcribe(model, scheme, mesh, minimize=minimize)
    rng = np.random.default_rng(7)
    w = rng.standard_normal(layout.n_w())
    p = np.concatenate([1.0 + rng.random(layout.n_points), model.boundary_params])
    lam = rng.standard_normal(nlp["g"].numel())
    x, pp = nlp["x"], nlp["p"]
    truth = ca.Function("truth", [x, pp], [ca.jacobian(nlp["g"], x), ca.gradient(nlp["f"], x),
                                           ca.hessian(nlp["f"] + ca.dot(ca.DM(lam), nlp["g"]), x)[0]])
    jac, grad, hess = (np.asarray(ca.densify(v)) for v in truth(w, p))
    point = PointDerivatives(model, scheme, minimize)
    rows, cols, values, n_g, gradient, lay = point.jacobian(mesh, w, p)
    assert n_g == jac.shape[0] and lay.n_w() == jac.shape[1]
    got = np.zeros(jac.shape)
    got[rows, cols] = values  # distinct entries
    assert len(set(zip(rows.tolist(), cols.tolist()))) == len(rows)
    assert np.allclose(got, jac, rtol=0, atol=1e-10 * np.abs(jac).max())
    assert np.allclose(gradient, grad.ravel(), rtol=0, atol=1e-10 * max(np.abs(grad).max(), 1.0))
    hr, hc, hv = point.hessian(mesh, w, p, lam)
    upper = np.zeros(hess.shape)
    np.add.at(upper, (hr, hc), hv)
    assert np.all(hr <= hc)
    full = upper + np.triu(upper, 1).T
    assert np.allclose(full, hess, rtol=0, atol=1e-10 * np.abs(hess).max())


def test_refined_candidates_that_turn_to_one_mode_give_one_zero_mode():
    # two symmetry candidates whose refinement steps are the same direction (the torus knot's two slide
    # combinations turn to its one slide mode, there to 1e-16 of the Gram matrix; here exactly, the step the
    # projection onto the mode): their mass matrix is singular, so only an M-orthonormal basis of what they span
    # may enter the eigenproblem — one zero mode, found, finite
    from ocp_elastica.symmetries import _zero_modes

    H, M = np.diag([0.0, 1.0, 2.0, 3.0]), np.eye(4)
    combos = np.array([[1.0, 1.0], [1.0, -1.0], [0.0, 0.0], [0.0, 0.0]]) / math.sqrt(2)  # orthonormal candidates
    candidates = (np.eye(4), np.eye(4), combos, ["slide", "rotation e3", "translation e1", "translation e2"])
    onto_mode = np.diag([1.0, 0.0, 0.0, 0.0])
    units = SimpleNamespace(stiffness=1.0, length=1.0)  # ϱ_ref/L = 1: the eigenvalues as they are
    modes, zero = _zero_modes(units, lambda g: g, lambda X: (X.T @ H @ X, X.T @ M @ X), 4, candidates,
                              refine=lambda X: onto_mode @ X, tolerance=1e-6)
    assert len(zero) == 1 and modes.shape == (4, 1) and np.all(np.isfinite(modes))
    assert abs(zero[0]["eigenvalue"]) <= 1e-6 and zero[0]["generator"].startswith("+1·slide")


@pytest.mark.parametrize("name", ["pinned_pinned", "figure_eight", "rod3d_twisted_ends", "paper_planar_3fold_k2",
                                  "holonomy_torus_knot"])
def test_inertia_count_equals_the_dense_reduced_hessian(name):
    # the sparse path (inertia of the block-tridiagonal KKT matrix, shift-and-invert eigenvalues) against the dense
    # reduction Zᵀ H Z / Zᵀ M Z (every eigenvalue): same index, zero modes, dimension; eigenvalues to 1e-8 relative
    # (both are exact linear algebra on the same matrices: rounding, and the Krylov iteration stopped at 1e-10).
    # pinned–pinned: no symmetry candidate; figure-eight, twisted rod: a zero mode (likely one: searched first);
    # the 3-fold k = 2 curve: a candidate (slide with rotation), unlikely a zero mode, whose ±ε counts agree: no
    # search; the torus knot: two candidates whose inverse-iteration steps both turn to its one slide mode (the
    # dense reduction's Cholesky of their mass matrix failed until the steps were orthonormalised)
    from ocp_elastica import stability

    solver = oe.Solver(problem(name))
    solver.solve()
    kkt = solver.kkt()
    sparse, dense = stability._sparse_analysis(kkt), stability.dense_analysis(kkt)
    assert sparse["method"] == "inertia"
    for key in ("index", "degenerate", "dimension"):
        assert sparse[key] == dense[key]
    assert len(sparse["zero_modes"]) == len(dense["zero_modes"])
    assert np.allclose(sparse["eigenvalues"], dense["eigenvalues"], rtol=1e-8, atol=0)


@pytest.mark.parametrize("name", ["figure_eight", "rod3d_twisted_ends"])
def test_mesh_check_at_the_interpolated_point_keeps_the_zero_mode(name):
    """Degree 4 with tol 1e-8 (draft mesh, refined to 32 intervals): the solution mesh finds its zero mode to
    1e-8, but the solution interpolated onto the halved mesh is stationary there only to the discretisation, and
    the symmetry's second variation is -3e-6 (twisted rod) … 3e-4 (figure-eight) there: counted as a negative
    eigenvalue, both were 'undecided, NOT mesh-converged: index 1 on 64 intervals'. Within the check's tolerance
    of 0 it is the same zero mode."""
    sol = oe.solve(problem(name, solver__stability=True, solver__accuracy="draft", solver__tol=1e-8))
    s = sol.stability
    check = s["mesh_check"]
    assert check["point"] == "interpolated" and check["index"] == 0 and check["zero_modes"] == 1, check
    assert s["index"] == 0 and s["stable"] is True and check["converged"] and len(s["zero_modes"]) == 1


def test_an_eigenvalue_next_to_the_shift_does_not_hide_the_others():
    """The torus knot on 32 × 4 (draft) has an eigenvalue of 6.5e-10 (its slide, which the mesh keeps but the
    generator misses), 1e-6 from the shift: the shift-and-invert solves are all along it, the block collapsed to
    two directions and that was taken for convergence — smallest δ²B reported as 6.5e-10, 18.5 (the next two,
    3.24 and 3.71, missed; no gap after the wanted five, so the verifying count had nothing to check). Now
    fewer Ritz values than wanted is not convergence: the shift goes below them, as the dense reduction finds.
    (Without the symmetry search, which now finds that eigenvalue's direction a zero mode: the dense reduction's
    eigenvalues are those of the rest.)"""
    from ocp_elastica import stability

    solver = oe.Solver(problem("holonomy_torus_knot", solver__accuracy="draft", solver__intervals=32))
    solver.solve()
    kkt = solver.kkt()
    sparse, dense = stability._sparse_analysis(kkt, symmetries=False), stability.dense_analysis(kkt)
    assert sparse["method"] == "inertia" and len(sparse["eigenvalues"]) == stability.REPORTED
    assert sparse["index"] == dense["index"] == 0 and sparse["degenerate"] == len(dense["zero_modes"]) == 1
    assert abs(sparse["eigenvalues"][0]) <= stability.ZERO_TOL
    assert np.allclose(sparse["eigenvalues"][1:], dense["eigenvalues"][:stability.REPORTED - 1], rtol=1e-8, atol=0)


def test_zero_modes_found_whichever_step_comes_first(monkeypatch):
    # the unprojected Rayleigh quotients of the symmetry candidates only order the exact steps: the figure-eight's
    # slide is likely a zero mode (searched first), the 3-fold k = 2 curve's slide with rotation is not (counts at
    # ±ε first); forced to take the counts first, the figure-eight's differ, the search runs and finds the same
    # zero mode, index, degeneracy and eigenvalues (the same linear algebra: to rounding, 1e-10)
    from ocp_elastica import banded, stability, symmetries

    def kkt_of(name):
        solver = oe.Solver(problem(name))
        solver.solve()
        return solver.kkt()

    other = kkt_of("paper_planar_3fold_k2")
    assert symmetries._unlikely_zero(banded._Banded(other), symmetries._symmetry_candidates(other))
    kkt = kkt_of("figure_eight")
    assert not symmetries._unlikely_zero(banded._Banded(kkt), symmetries._symmetry_candidates(kkt))
    first = stability._sparse_analysis(kkt)
    monkeypatch.setattr(stability, "_unlikely_zero", lambda *args: True)
    counted = stability._sparse_analysis(kkt)
    assert len(first["zero_modes"]) == len(counted["zero_modes"]) == 1
    for key in ("index", "degenerate", "dimension"):
        assert first[key] == counted[key]
    assert np.allclose(first["eigenvalues"], counted["eigenvalues"], rtol=1e-10, atol=0)


def test_a_missed_negative_eigenvalue_is_refused(monkeypatch):
    # with index ≥ the eigenvalues wanted (the 3-D saddle: 5 ≥ 3) the count at −ε verifies them only when as many
    # Ritz values lie below −ε: a Krylov run that misses the lowest eigenvalue (planted: its smallest Ritz value
    # dropped) must be refused (SingularPivot, on which `analyse` falls back to the dense reduction)
    from ocp_elastica import eigen, inertia, stability

    solver = oe.Solver(problem("paper_3d_right_stationary"))
    solver.solve()
    kkt = solver.kkt()
    good = stability._sparse_analysis(kkt, want=3)
    assert good["index"] == 5 and good["degenerate"] == 0 and len(good["eigenvalues"]) == 3
    krylov = eigen._krylov

    def missing(*args, **kwargs):
        vals, converged, vectors = krylov(*args, **kwargs)
        return vals[1:], converged, vectors

    monkeypatch.setattr(stability, "_krylov", missing)
    with pytest.raises(inertia.SingularPivot):
        stability._sparse_analysis(kkt, want=3)


def test_inertia_count_of_saddles_equals_the_dense_count():
    # index > 0: the 2nd and 3rd pinned–pinned modes (index 1, 2), counted both ways on their own meshes
    from ocp_elastica import stability

    for n in (2, 3):
        sol, _ = _pinned_mode(n)
        solver = oe.Solver(oe.problem_from_dict(sol.problem), np.asarray(sol.collocation["edges"]))
        solver.solve()
        kkt = solver.kkt()
        sparse, dense = stability._sparse_analysis(kkt), stability.dense_analysis(kkt)
        assert sparse["index"] == dense["index"] == n - 1
        assert np.allclose(sparse["eigenvalues"], dense["eigenvalues"], rtol=1e-8, atol=0)


@pytest.mark.parametrize("name", ["pinned_pinned", "figure_eight", "paper_3d_right_stationary"])
def test_multipliers_are_the_dense_least_squares_solution(name):
    # λ of the analysis (normal equations J Jᵀ condensed interval by interval onto the continuity rows, then block
    # elimination) against NumPy's dense least squares min |∇f + Jᵀλ| (SVD; ∇f by CasADi's AD of the transcribed
    # energy NLP) at the same point, on an uneven 6-interval mesh: open planar, closed planar (boundary rows on the
    # whole curve: the border), the stationary 3-D saddle (degree 8, fitted multipliers). The same solution of the
    # same linear problem: equal to rounding amplified by the conditioning of J (1e-8 relative to the largest
    # multiplier); the same residual |∇f + Jᵀλ|/|∇f| (rounding, 1e-12, where the system is consistent; the
    # discretisation's consistency, ≈ 5e-3, for the stationary saddle on this coarse mesh)
    import casadi as ca

    from ocp_elastica.transcription import transcribe

    solver = oe.Solver(problem(name), np.array([0.0, 0.1, 0.3, 0.45, 0.7, 0.85, 1.0]))
    solver.solve()
    kkt = solver.kkt()
    if solver.geometry.mode.minimize:
        nlp, model = solver._own_nlp[0], solver.model
    else:
        model = solver._energy_nlp["point"].model
        nlp = transcribe(model, solver.scheme, kkt.mesh, minimize=True)[0]
    grad_f = ca.Function("grad_f", [nlp["x"], nlp["p"]], [ca.gradient(nlp["f"], nlp["x"])])
    grad = np.asarray(grad_f(kkt.w, np.concatenate([solver.rho_points, model.boundary_params]))).ravel()
    jac = kkt.jacobian
    dense = np.zeros(jac.shape)
    dense[jac.rows, jac.cols] = jac.values
    truth = np.linalg.lstsq(dense.T, -grad, rcond=None)[0]
    assert np.max(np.abs(kkt.lam - truth)) <= 1e-8 * np.max(np.abs(truth))
    residual = np.linalg.norm(grad + dense.T @ truth) / np.linalg.norm(grad)
    assert kkt.stationarity == pytest.approx(residual, rel=1e-6, abs=1e-12)


@pytest.mark.parametrize("name", ["pinned_pinned", "figure_eight", "paper_3d_right_minimize"])
def test_kkt_point_from_the_jacobians_triplets_equals_the_sparse_jacobians(name):
    # kkt_point reads the constraint Jacobian from the transcription's unsorted triplets instead of the sorted
    # sparse jac_g Ipopt uses: the positions are distinct (the analysis assigns them) and the entries the same to
    # the bit (the same SX expressions), so J, λ and the Hessian agree (λ to rounding: sums in another order)
    from ocp_elastica.second_variation import energy_gradient, kkt_point

    solver = oe.Solver(problem(name, solver__intervals=6))
    solver.solve()
    nlp, layout, derivatives = solver._own_nlp
    tr = derivatives.triplets
    assert len(np.unique(tr.rows * layout.n_w() + tr.cols)) == len(tr.rows)
    raw = solver.warm_trajectory
    w = layout.join_w(raw.X, raw.xe, solver.geometry.energy_controls(solver, raw, solver.model), np.zeros(0))
    p = np.concatenate([solver.rho_points, solver.model.boundary_params])
    args = (layout, w, p, solver.model, solver.scheme, solver.mesh, solver.scale, solver.problem, solver.geometry)
    gradient = energy_gradient(nlp)
    fast = kkt_point(gradient, args[0], derivatives, *args[1:])
    sparse = kkt_point(gradient, args[0], {"jac_g": derivatives["jac_g"], "hess_lag": derivatives["hess_lag"]},
                       *args[1:])
    for a in (fast, sparse):
        assert a.jacobian.shape == (sparse.jacobian.shape[0], layout.n_w())
    triplets = [sorted(zip(k.jacobian.rows.tolist(), k.jacobian.cols.tolist(), k.jacobian.values.tolist()))
                for k in (fast, sparse)]
    assert triplets[0] == triplets[1]
    assert np.max(np.abs(fast.lam - sparse.lam)) <= 1e-10 * np.max(np.abs(sparse.lam))
    assert fast.stationarity == pytest.approx(sparse.stationarity, rel=1e-6, abs=1e-13)


@pytest.mark.parametrize("name", ["pinned_pinned", "figure_eight", "paper_3d_right_stationary"])
def test_the_jacobians_interval_blocks_rebuild_it(name):
    # the split of the equality Jacobian by interval (the rows' and columns' intervals looked up in tables built
    # once per size, the interval blocks filled through flat indices) put back where the transcription numbers its
    # rows and columns (defects, continuity, path rows; node states, x(1), controls) is the dense Jacobian; and the
    # column lookup equals the formula it tabulates, also past the controls (where it is computed)
    from ocp_elastica.second_variation import _blocks, _column_formula, _jacobian_blocks, _local_columns

    solver = oe.Solver(problem(name, solver__intervals=5))
    solver.solve()
    kkt = solver.kkt()
    J = kkt.jacobian
    dense = np.zeros(J.shape)
    np.add.at(dense, (J.rows, J.cols), J.values)
    local, nextb, rest = _jacobian_blocks(kkt, J)
    nx, nu, N, d, npath, r_cont, r_path, r_bound, c_xe, c_u, n_dp, n_loc = _blocks(kkt)
    rebuilt = np.zeros(J.shape)
    for k in range(N):
        rows = np.concatenate([k * nx * d + np.arange(nx * d), r_path + k * npath * d + np.arange(npath * d),
                               r_cont + k * nx + np.arange(nx)])
        cols = np.concatenate([k * (d + 1) * nx + np.arange((d + 1) * nx), c_u + k * nu * d + np.arange(nu * d)])
        following = (k + 1) * (d + 1) * nx + np.arange(nx) if k < N - 1 else c_xe + np.arange(nx)
        rebuilt[np.ix_(rows, cols)] += local[k]
        rebuilt[np.ix_(rows[-nx:], following)] += nextb[k]
    np.add.at(rebuilt, (r_bound + rest.rows, rest.cols), rest.values)
    assert np.array_equal(rebuilt, dense)
    columns = np.arange(kkt.layout.n_w() + 7)
    for got, truth in zip(_local_columns(kkt, columns[:-7]), _column_formula(_blocks(kkt), columns[:-7])):
        assert np.array_equal(got, truth)
    for got, truth in zip(_local_columns(kkt, columns), _column_formula(_blocks(kkt), columns)):
        assert np.array_equal(got, truth)


@pytest.mark.parametrize("name", ["pinned_pinned", "paper_3d_right_stationary"])
def test_the_interval_mass_matrix_is_the_tangents_mean_square(name):
    # the per-interval mass matrix, kept on the tangent's node states only (planar θ; the three components of T in
    # 3-D), against ∫|δT|² dσ of the interpolated tangent variation by a 20-point Gauss rule (exact for these
    # polynomials) for random local columns; the full-size view is zero off the tangent's columns
    from ocp_elastica.banded import _intervals
    from ocp_elastica.collocation import lagrange_basis

    solver = oe.Solver(problem(name, solver__intervals=5))
    solver.solve()
    kkt = solver.kkt()
    iv = _intervals(kkt)
    nx, d, N = kkt.layout.nx, kkt.layout.d, kkt.layout.N
    n_loc = iv.hessian.shape[1]
    y = np.random.default_rng(7).standard_normal((N, n_loc))
    x, wq = np.polynomial.legendre.leggauss(20)
    basis = lagrange_basis(kkt.tau, 0.5 * (x + 1.0))  # [d + 1, 20]
    h = np.diff(kkt.mesh)
    truth = sum(h[k] * np.sum(0.5 * wq * (y[k, np.arange(d + 1) * nx + i] @ basis) ** 2)
                for k in range(N) for i in kkt.geometry.tangent_states)
    yt = y[:, iv.tangent]
    assert np.einsum("ki,kij,kj->", yt, iv.tangent_mass, yt) == pytest.approx(truth, rel=1e-13)
    full = iv.mass
    assert np.einsum("ki,kij,kj->", y, full, y) == pytest.approx(truth, rel=1e-13)
    off = np.setdiff1d(np.arange(n_loc), iv.tangent)
    assert not np.any(full[:, off, :]) and not np.any(full[:, :, off])


def test_fixed_collocation_matrices_are_the_lagrange_basis_once():
    # the analysis' constant matrices (the basis' derivative at a scheme's nodes, the reference mass matrix), kept
    # per scheme: the same numbers as computed afresh, read-only, one object per scheme; the mass matrix against
    # a 20-point Gauss rule of the products of the basis (degree 2d: exact)
    from ocp_elastica.banded import _reference_mass
    from ocp_elastica.collocation import fixed_basis, lagrange_basis

    tau = tuple(oe.Solver(problem("pinned_pinned", solver__intervals=4)).scheme.tau)
    for derivative in (0, 1):
        got = fixed_basis(tau, tau, derivative)
        assert np.array_equal(got, lagrange_basis(np.array(tau), np.array(tau), derivative))
        assert not got.flags.writeable and fixed_basis(tau, tau, derivative) is got
    x, w = np.polynomial.legendre.leggauss(20)
    basis = lagrange_basis(np.array(tau), 0.5 * (x + 1.0))
    truth = (basis * (0.5 * w)) @ basis.T
    mass = _reference_mass(tau)
    assert np.max(np.abs(mass - truth)) <= 1e-14 * np.max(np.abs(truth))
    assert not mass.flags.writeable and _reference_mass(tau) is mass


def _assembled(D: np.ndarray, E: np.ndarray, F: np.ndarray, G: np.ndarray) -> np.ndarray:
    """The dense symmetric matrix of the bordered block-tridiagonal blocks D, E, F, G (inertia.factorise's)."""
    m, g, nb = D.shape[0], D.shape[1], G.shape[0]
    K = np.zeros((m * g + nb,) * 2)
    for i in range(m):
        K[i * g:(i + 1) * g, i * g:(i + 1) * g] = D[i]
        K[i * g:(i + 1) * g, m * g:] = F[i]
        K[m * g:, i * g:(i + 1) * g] = F[i].T
        if i < m - 1:
            K[i * g:(i + 1) * g, (i + 1) * g:(i + 2) * g] = E[i]
            K[(i + 1) * g:(i + 2) * g, i * g:(i + 1) * g] = E[i].T
    K[m * g:, m * g:] = G
    return K


def test_block_elimination_inertia_and_solve_against_numpy():
    # random symmetric bordered block-tridiagonal matrices (odd and even block counts, batched shifts): the number
    # of negative eigenvalues and the solution against numpy's dense eigvalsh and solve
    from ocp_elastica import inertia

    rng = np.random.default_rng(3)
    for m in (1, 2, 3, 6, 11, 23):  # 6 and more: the last blocks merged into one pivot (inertia.DENSE_TAIL)
        g, nb = 5, 3
        D = rng.standard_normal((m, g, g)); D = D + np.swapaxes(D, 1, 2)
        E = rng.standard_normal((m - 1, g, g))
        F = rng.standard_normal((m, g, nb))
        G = rng.standard_normal((nb, nb)); G = G + G.T
        K = _assembled(D, E, F, G)
        shifts = np.array([-0.7, 0.0, 0.9])
        f = inertia.factorise(D[None] - shifts[:, None, None, None] * np.eye(g), E, F, G)
        Ks = [K - s * np.diag(np.r_[np.ones(m * g), np.zeros(nb)]) for s in shifts]
        assert f.negative.tolist() == [int(np.sum(np.linalg.eigvalsh(k) < 0)) for k in Ks]
        one = inertia.factorise(D, E, F, G)
        b = rng.standard_normal((m * g + nb, 2))
        x, xb = inertia.solve(one, b[:m * g].reshape(m, g, 2), b[m * g:])
        assert np.allclose(np.concatenate([x.reshape(-1, 2), xb]), np.linalg.solve(K, b), rtol=1e-8, atol=1e-10)
        for i in (0, 2):  # one matrix of the batch, unbatched: its own solve
            x, xb = inertia.solve(inertia.part(f, i), b[:m * g].reshape(m, g, 2), b[m * g:])
            assert np.allclose(np.concatenate([x.reshape(-1, 2), xb]), np.linalg.solve(Ks[i], b), rtol=1e-8,
                               atol=1e-10)
        # positive definite (a Gram matrix, as the least squares' normal equations): the Cholesky-checked pivots
        # solve as the eigenvalue-checked ones, none negative; an indefinite one is refused
        A = rng.standard_normal((m * g + nb, m * g + nb + 2))
        P = np.zeros_like(K)
        P[:, :] = np.where(K != 0, 1.0, 0.0) * (A @ A.T)  # its block pattern, definite after adding the diagonal
        P += np.diag(np.abs(P).sum(axis=1))
        blocks = [P[i * g:(i + 1) * g, i * g:(i + 1) * g] for i in range(m)]
        upper = [P[i * g:(i + 1) * g, (i + 1) * g:(i + 2) * g] for i in range(m - 1)]
        border = [P[i * g:(i + 1) * g, m * g:] for i in range(m)]
        args = (np.array(blocks), np.array(upper).reshape(m - 1, g, g), np.array(border), P[m * g:, m * g:])
        pd = inertia.factorise(*args, definite=True)
        assert int(pd.negative) == 0
        x, xb = inertia.solve(pd, b[:m * g].reshape(m, g, 2), b[m * g:])
        assert np.allclose(np.concatenate([x.reshape(-1, 2), xb]), np.linalg.solve(P, b), rtol=1e-8, atol=1e-10)
        with pytest.raises(inertia.SingularPivot):
            inertia.factorise(D, E, F, G, definite=True)


def test_block_elimination_with_private_parts_against_numpy():
    # the KKT matrix's ν_k (coupled only inside their interval and to the border) eliminated before the levels:
    # random bordered block-tridiagonal matrices whose super-diagonal blocks leave the private indices alone, with
    # definite private blocks (the Cholesky path) and indefinite ones (the eigenvalue path), batched shifts: the
    # number of negative eigenvalues and the solution (of every matrix of the batch) against numpy's dense
    # eigvalsh and solve; a private index that the super-diagonal blocks touch is refused
    from ocp_elastica import inertia

    rng = np.random.default_rng(5)
    own = np.array([1, 3, 4])
    for m, definite_private in ((1, True), (4, True), (7, False), (8, False)):
        g, nb = 6, 2
        D = rng.standard_normal((m, g, g)); D = D + np.swapaxes(D, 1, 2)
        if definite_private:
            D[:, own[:, None], own] += 10.0 * np.eye(len(own))
        E = rng.standard_normal((m - 1, g, g))
        E[:, own, :] = 0.0
        E[:, :, own] = 0.0
        F = rng.standard_normal((m, g, nb))
        G = rng.standard_normal((nb, nb)); G = G + G.T
        K = _assembled(D, E, F, G)
        shifts = np.array([-0.3, 0.0, 0.8])
        f = inertia.factorise(D[None] - shifts[:, None, None, None] * np.eye(g), E, F, G, private=own)
        assert f.private is not None
        Ks = [K - s * np.diag(np.r_[np.ones(m * g), np.zeros(nb)]) for s in shifts]
        negative = [int(np.sum(np.linalg.eigvalsh(k) < 0)) for k in Ks]
        assert f.negative.tolist() == negative
        if not definite_private:  # the private blocks' own negative eigenvalues are part of the count
            assert min(int(np.sum(np.linalg.eigvalsh(D[i][np.ix_(own, own)]) < 0)) for i in range(m)) > 0
        b = rng.standard_normal((m * g + nb, 2))
        for i in range(len(shifts)):
            x, xb = inertia.solve(inertia.part(f, i), b[:m * g].reshape(m, g, 2), b[m * g:])
            assert np.allclose(np.concatenate([x.reshape(-1, 2), xb]), np.linalg.solve(Ks[i], b), rtol=1e-8,
                               atol=1e-10)
        one = inertia.factorise(D, E, F, G, private=own)
        assert int(one.negative) == int(np.sum(np.linalg.eigvalsh(K) < 0))
        x, xb = inertia.solve(one, b[:m * g].reshape(m, g, 2), b[m * g:])
        assert np.allclose(np.concatenate([x.reshape(-1, 2), xb]), np.linalg.solve(K, b), rtol=1e-8, atol=1e-10)
        if m > 1:
            touched = E.copy()
            touched[0, own[0], 0] = 1.0
            with pytest.raises(ValueError, match="private"):
                inertia.factorise(D, touched, F, G, private=own)


def test_hessian_product_with_end_state_couplings_against_the_assembled_matrix():
    # hv skips the intervals that the end state x(1) does not couple to (none on the shipped files: x(1) enters
    # only linear rows); with couplings planted on the first and the last interval (as a boundary term of a
    # closed curve would put them) the product must equal that of the Hessian assembled densely from its blocks
    from ocp_elastica import banded

    solver = oe.Solver(problem("pinned_pinned"), np.linspace(0.0, 1.0, 9))
    solver.solve()
    space = banded._Banded(solver.kkt())
    N, n, nx = space.N, space.n, space.nx
    rng = np.random.default_rng(11)
    space.hx = np.zeros((N, n, nx))
    space.hx[[0, N - 1]] = rng.standard_normal((2, n, nx))
    space.hxx = rng.standard_normal((nx, nx)); space.hxx += space.hxx.T
    dense = np.zeros((space.size, space.size))
    for k in range(N):
        dense[k * n:(k + 1) * n, k * n:(k + 1) * n] = space.h[k]
        dense[k * n:(k + 1) * n, N * n:] = space.hx[k]
        dense[N * n:, k * n:(k + 1) * n] = space.hx[k].T
    dense[N * n:, N * n:] = space.hxx
    V = rng.standard_normal((space.size, 3))
    assert np.allclose(space.hv(V), dense @ V, rtol=1e-12, atol=1e-12 * np.max(np.abs(dense @ V)))


def test_mesh_check_flags_a_too_coarse_mesh():
    # the 2nd pinned–pinned mode on 3 intervals: its energy is within 1e-4 of the closed form and its index is right
    # (1), but its third eigenvalue is 2e-3 off: the mesh check (6 intervals, the curve interpolated, no solve) must
    # say so, leave `stable` undecided, and its difference must be the coarse mesh's own eigenvalue error (against
    # the solution on 64 intervals) to within a factor 2 (the halved mesh's error is 2^(2d) times smaller)
    from ocp_elastica.mesh import uniform_mesh
    from ocp_elastica.stability import report, summary

    sol, energy = _pinned_mode(2)
    p = oe.problem_from_dict(sol.problem)
    coarse = oe.Solver(p, uniform_mesh(3))
    assert coarse.solve().energy == pytest.approx(energy, rel=1e-4)
    s = report(coarse)
    check = s["mesh_check"]
    assert s["index"] == check["index"] == 1 and check["intervals"] == 6 and check["point"] == "interpolated"
    assert not check["converged"] and s["stable"] is None and "NOT mesh-converged" in summary(s)
    fine = oe.Solver(p, uniform_mesh(64))
    fine.solve()
    truth = np.array(report(fine)["eigenvalues"][:3])
    error = np.max(np.abs(np.array(s["eigenvalues"][:3]) - truth) / np.abs(truth))
    assert error > MESH_TOL and 0.5 < check["difference"] / error < 2.0


@pytest.mark.parametrize("name", ["figure_eight", "rod3d_twisted_ends", "paper_3d_right_stationary"])
def test_interpolated_mesh_check_equals_the_solved_halved_mesh(name):
    # the mesh check's refined KKT at the curve interpolated onto the halved mesh against the one at the halved
    # mesh's own solution: same index and zero modes, eigenvalues to 1e-6 relative (the interpolated curve is off
    # the halved mesh's solution by its interpolation error, ~tol; the eigenvalues move by as much)
    from ocp_elastica.mesh import halved
    from ocp_elastica.stability import report

    p = problem(name)
    solver = oe.Solver(p)
    solver.solve()
    solved = oe.Solver(p, halved(solver.mesh), start=solver)
    solved.solve()
    a, b = report(solver)["mesh_check"], report(solver, solved)["mesh_check"]
    assert a["point"] == "interpolated" and b["point"] == "solved"
    assert a["converged"] and b["converged"] and a["index"] == b["index"] and a["zero_modes"] == b["zero_modes"]
    assert np.allclose(a["eigenvalues"], b["eigenvalues"], rtol=1e-6, atol=0)


@pytest.mark.parametrize("name", ["pinned_pinned", "circle_3fold"])
def test_prolonged_ritz_vectors_are_the_halved_mesh_eigenvectors(name):
    # the solution mesh's Ritz vectors interpolated onto the halved mesh (the mesh check's Krylov start): after one
    # shift-and-invert step (which also puts them on the halved mesh's constraints) their Rayleigh–Ritz values are
    # the halved mesh's three smallest eigenvalues (its own verified analysis from a pseudo-random start) to 1e-7
    # relative (the eigenvectors differ by the meshes' discretisation error, ~1e-6, and the values by its square);
    # a pseudo-random block after the same step is off by more than 1e-3: the interpolation is what converges
    from ocp_elastica import banded, eigen, stability

    solver = oe.Solver(problem(name))
    solver.solve()
    directions = stability._sparse_analysis(solver.kkt())["directions"]
    fine = stability.solver_kkt(solver, refined=True)
    truth = np.array(stability._sparse_analysis(fine, symmetries=False)["eigenvalues"][:3])
    space = banded._Banded(fine)
    f = space.shifted(-stability.ZERO_TOL, np.zeros((space.size, 0)))

    def one_step(V):
        W = space.solve(f, space.mv(V))
        return eigen._ritz(W.T @ space.hv(W), W.T @ space.mv(W))[:3]

    start = banded._prolonged(space, directions)
    assert start is not None and start.shape == (space.size, 6)
    assert np.allclose(one_step(start), truth, rtol=1e-7, atol=0)
    assert np.max(np.abs(one_step(eigen._pseudo_random(space.size, 6)) / truth - 1)) > 1e-3
    assert banded._prolonged(banded._Banded(solver.kkt()), directions) is None  # not the halved mesh


def test_one_blas_thread_holds_numpys_openblas():
    # numpy's own OpenBLAS (not only CasADi's bundled copy, which the process also loads) runs on one thread inside
    # the analysis, whatever it was set to before, and is restored afterwards
    import ctypes

    from ocp_elastica import inertia

    oe.Solver(problem("pinned_pinned"))  # CasADi's libraries loaded, as in a solve
    with open("/proc/self/maps") as maps:
        paths = sorted({line.split()[-1] for line in maps if "openblas" in line.lower() and "numpy" in line})
    names = [f"{a}openblas_{{}}_num_threads{b}" for a, b in (("scipy_", "64_"), ("scipy_", ""), ("", "64_"), ("", ""))]
    lib = ctypes.CDLL(paths[0]) if paths else None
    name = next((n for n in names if lib is not None and hasattr(lib, n.format("get"))), None)
    if name is None:
        pytest.skip("numpy's OpenBLAS thread control not found")
    get, put = getattr(lib, name.format("get")), getattr(lib, name.format("set"))
    before = get()
    put(2)
    try:
        with inertia.one_blas_thread():
            assert get() == 1
        assert get() == 2
    finally:
        put(before)


@pytest.mark.benchmark
def test_stability_cost_benchmark(capsys):
    """Prints the README's Stability cost table (one run): per shipped problem, oe.solve with the analysis off, one
    solve on its final mesh, and stability.report (mesh check interpolated) in the same run, with the ratios."""
    import time

    from ocp_elastica.stability import report

    rows = []
    for path in sorted(PROBLEMS.glob("*.toml")):
        p = oe.load_problem(path).replace(solver__stability=False)
        t = time.perf_counter()
        sol = oe.solve(p)
        solve = time.perf_counter() - t
        t = time.perf_counter()
        solver = oe.Solver(p, np.asarray(sol.mesh["edges"]) / sol.length)
        solver.solve()
        one = time.perf_counter() - t
        t = time.perf_counter()
        s = report(solver)
        analysis = time.perf_counter() - t
        rows.append(f"| `{path.stem}` | {s['intervals']} ({s['mesh_check']['intervals']}) | {s['index']} | "
                    f"{s['mesh_check']['difference']:.0e} | {solve:.2f} | {one:.2f} | {analysis:.2f} | "
                    f"{analysis / solve:.2f} | {analysis / one:.2f} |")
        assert s["index"] is not None and s["mesh_check"]["converged"]
    with capsys.disabled():
        print("\n| problem | mesh (check) | index | difference | solve s | one-mesh solve s | analysis s | "
              "÷ solve | ÷ one-mesh solve |\n" + "| --- " * 9 + "|\n" + "\n".join(rows), flush=True)
