"""What the first solve of a structure no longer rebuilds (issue 10, the planar first call): the estimate's end rows
read from the transcription's kit, the in-memory solver key by identity without a disk cache, the objective's
gradient assembled from the interval's. Each against what it replaces, built independently."""

import casadi as ca
import numpy as np
import pytest

import ocp_elastica as oe
from conftest import problem
from ocp_elastica import cache, estimate, transcription


pytestmark = pytest.mark.usefixtures("fresh_memory")


def _solved(name: str, **changes) -> oe.Solver:
    solver = oe.Solver(problem(name, solver__mode="stationary", **changes))
    solver.solve()
    return solver


@pytest.mark.parametrize("name", ["paper_planar_3fold_k1", "pinned_pinned", "sinusoid_open_pinned_clamped"])
def test_the_estimates_end_rows_from_the_kit_are_the_built_ones(name, monkeypatch):
    # closed (closure and gauge rows), pinned (free tangents: the moment rows, nonlinear in x and k) and
    # pinned–clamped ends: the kit's rows and Jacobian at arbitrary points equal those the estimate builds from
    # the same model; both are CasADi's exact SX derivatives of the same rows, so equal to rounding (1e-15 on
    # entries of size ≤ 10)
    solver = _solved(name)
    raw = solver.trajectory
    geometry = type(solver.geometry)(estimate.STATIONARY)
    model = geometry.model(solver.problem, solver.scale, None, (raw.X[:, 0], raw.xe), None)
    assert transcription.remembered_end_rows(model, solver.scheme, False) is not None  # the kit's rows are used
    from_kit = estimate._end_rows(solver, raw)
    monkeypatch.setattr(estimate, "remembered_end_rows", lambda *args: None)
    built = estimate._end_rows(solver, raw)
    rng = np.random.default_rng(1)
    nx, nk = raw.nx, len(solver.scaled_constants)
    for _ in range(3):
        point = (rng.standard_normal(nx), rng.standard_normal(nx), rng.standard_normal(nk))
        for a, b in zip(from_kit(*point), built(*point)):
            a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
            assert a.size == b.size and np.max(np.abs(a.ravel() - b.ravel()), initial=0.0) <= 1e-15 * max(
                1.0, np.max(np.abs(b)))


def test_cleared_memory_leaves_no_end_rows_behind():
    solver = _solved("paper_planar_3fold_k1")
    raw = solver.trajectory
    model = type(solver.geometry)(estimate.STATIONARY).model(solver.problem, solver.scale, None,
                                                              (raw.X[:, 0], raw.xe), None)
    assert transcription.remembered_end_rows(model, solver.scheme, False) is not None
    cache.clear_memory()  # the first call of a structure builds its rows again (what the benchmark times)
    assert transcription.remembered_end_rows(model, solver.scheme, False) is None
    assert transcription.remembered_end_rows(model, solver.scheme, True) is None


def test_a_memory_key_names_every_object_of_the_nlp():
    x = ca.MX.sym("x", 2)
    g = x[0] + x[1]
    options = {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes"}}
    first, info = cache.cached_nlpsol("t", {"x": x, "f": ca.sumsqr(x - 1), "g": g}, options, None)
    assert info["source"] == "built"
    nlp = {"x": x, "f": ca.sumsqr(x - 2), "g": g}  # another objective on the same variables and constraints
    other, info = cache.cached_nlpsol("t", nlp, options, None)
    assert info["source"] == "built" and other is not first
    again, info = cache.cached_nlpsol("t", nlp, options, None)
    assert info["source"] == "memory" and again is other
    x_opt = np.asarray(again(x0=[0, 0], lbg=-np.inf, ubg=np.inf)["x"]).ravel()
    assert np.max(np.abs(x_opt - 2.0)) <= 1e-8  # the minimiser of its own objective (Ipopt tol 1e-8)
    # the same objects with another option Function of the same name and signature (another exact derivative,
    # the same text in the options' JSON): another solver
    args = [x, ca.MX.sym("p", 0, 1), ca.MX.sym("lf"), ca.MX.sym("lg")]
    hessians = [ca.Function("h", args, [c * ca.MX.eye(2)]) for c in (2.0, 3.0)]
    _, info = cache.cached_nlpsol("t", nlp, {**options, "hess_lag": hessians[0]}, None)
    assert info["source"] == "built"
    _, info = cache.cached_nlpsol("t", nlp, {**options, "hess_lag": hessians[1]}, None)
    assert info["source"] == "built"
    # with a disk cache the key stays the structural one, the same for a graph built anew
    assert cache.memory_key("t", nlp, options)[0] != cache.cache_key("t", nlp, options)


def test_the_objectives_gradient_is_casadis_own():
    solver = oe.Solver(problem("paper_planar_3fold_k1", solver__intervals=12))
    nlp, _, _, derivatives = transcription.transcribe(solver.model, solver.scheme, solver.mesh, minimize=True)
    assert "grad_f" in derivatives
    reference = ca.Function("reference", [nlp["x"], nlp["p"]], [nlp["f"], ca.gradient(nlp["f"], nlp["x"])])
    p = np.concatenate([solver.rho_points, solver.model.boundary_params])
    rng = np.random.default_rng(2)
    for _ in range(3):
        w = rng.standard_normal(nlp["x"].numel())
        (f, grad), (f_ref, grad_ref) = derivatives["grad_f"](w, p), reference(w, p)
        grad, grad_ref = (np.asarray(ca.densify(v)).ravel() for v in (grad, grad_ref))
        # both reverse-mode derivatives of the same interval cost (observed equal to the bit): 1e-14 relative
        assert abs(float(f) - float(f_ref)) <= 1e-14 * abs(float(f_ref))
        assert np.max(np.abs(grad - grad_ref)) <= 1e-14 * np.max(np.abs(grad_ref))
    stationary = oe.Solver(problem("paper_planar_3fold_k1", solver__mode="stationary", solver__intervals=12))
    assert "grad_f" not in transcription.transcribe(stationary.model, stationary.scheme, stationary.mesh,
                                                    minimize=False)[3]
