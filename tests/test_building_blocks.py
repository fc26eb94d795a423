"""Unit checks of the pieces against independent truth: spline, expressions, collocation, guesses, JSON."""

import math

import numpy as np
import pytest

import ocp_elastica as oe
from conftest import problem
from ocp_elastica import expr
from ocp_elastica.collocation import scheme
from ocp_elastica.stiffness import make_profile


def test_not_a_knot_spline_reproduces_cubics():
    s = [0.0, 0.3, 1.0, 1.7, 2.5, 3.0]
    f = lambda x: x ** 3 - 2 * x + 1
    prof = make_profile({"profile": "table", "s": s, "values": [f(x) for x in s]}, closed=False)
    x = np.linspace(0, 3, 101)
    rho, drho = prof.evaluate(x)
    assert np.max(np.abs(rho - f(x))) < 1e-12
    assert np.max(np.abs(drho - (3 * x ** 2 - 2))) < 1e-11


def test_periodic_spline_is_c2_periodic_and_fourth_order():
    errors = []
    for n in (16, 32):
        s = np.linspace(0, 2 * np.pi, n + 1)
        v = 2 + np.sin(s)
        v[-1] = v[0]
        prof = make_profile({"profile": "table", "s": list(s), "values": list(v)}, closed=True)
        x = np.linspace(0, 2 * np.pi, 1001)
        errors.append(np.max(np.abs(prof.evaluate(x)[0] - 2 - np.sin(x))))
        _, d = prof.evaluate(np.array([0.0, 2 * np.pi]))
        assert d[0] == pytest.approx(d[1], abs=1e-12)
    assert math.log2(errors[0] / errors[1]) == pytest.approx(4, abs=0.3)


def test_expressions():
    assert expr.evaluate("6*pi") == pytest.approx(6 * math.pi)
    assert expr.evaluate("-(2**3)/4 + 1") == -1.0
    for bad in ("__import__('os')", "pi()", "x", "1/0", "2 +"):
        with pytest.raises(ValueError):
            expr.evaluate(bad)


@pytest.mark.parametrize("name", ["legendre", "radau"])
@pytest.mark.parametrize("d", [1, 3, 6, 9])
def test_collocation_matrices_are_exact_on_polynomials(name, d):
    # to rounding, also at high degree (CasADi's collocation_coeff is off by 1e-10 at d = 9, which showed up
    # as a 2e-9 energy error)
    sch = scheme(name, d)
    p = np.polynomial.Polynomial(np.linspace(1, -1, d + 1))  # degree d
    values = p(sch.tau)
    assert np.max(np.abs(values @ sch.C - p.deriv()(sch.tau[1:]))) < 1e-11 * d * d
    assert abs(values @ sch.D - p(1.0)) < 1e-14 * d
    assert abs(sch.B.sum() - 1.0) < 1e-15 * d
    q = np.polynomial.Polynomial(np.linspace(1, 2, 2 * d - 1))  # degree 2d − 2: exact for both quadratures
    assert abs(sch.B @ q(sch.tau[1:]) - (q.integ()(1.0) - q.integ()(0.0))) < 1e-14 * d


def test_figure_eight_guess_closes():
    from ocp_elastica.guesses import planar_guess

    p = problem("figure_eight")
    g = planar_guess(p, make_profile(p.stiffness, True))
    assert np.linalg.norm(g.position[-1]) < 1e-6


def test_solution_roundtrip_and_resume(tmp_path):
    sol = oe.solve(problem("pinned_pinned"))
    path = sol.save(tmp_path / "pp.json")
    back = oe.Solution.load(path)
    assert back.to_dict() == sol.to_dict()
    # a saved solution is a valid initial guess; the problem in it validates back to the same problem
    again = oe.solve(oe.problem_from_dict(back.problem).replace(initial__shape="file", initial__path=str(path)))
    assert again.status == "solved" and again.solver["iterations"] <= 2
    assert again.energy == pytest.approx(sol.energy, rel=1e-10)


def test_a_solution_repr_is_a_short_summary_not_every_sample():
    # the dataclass repr printed every sample, constant and record: 86 kB for 401 samples (about 20 MB with
    # output.samples = 100 001), so a notebook cell ending in `sol`, or a repr of a branch of 20 points, flooded
    sol = oe.solve(problem("pinned_pinned", output__samples=4001))
    text = repr(sol)
    assert text == str(sol) and len(text) < 200 + len(sol.message)
    assert text.startswith("Solution(status='solved', name='pinned_pinned', dimension=2, closed=False, length=1.0, ")
    assert f"energy={sol.energy!r}, samples=4001, message={sol.message!r})" in text
    from ocp_elastica.branch import BranchPoint

    assert len(repr(BranchPoint(1.0, sol, "start", 1.0, 0.0, 0.0))) < 300 + len(sol.message)


def test_problem_defaults_are_filled():
    p = problem("paper_planar_3fold_k1")
    assert p.name == "paper-planar-3fold-k1"
    assert p.solver == {"accuracy": "standard", "mode": "minimize", "intervals": 64, "degree": 5,
                        "scheme": "legendre", "tol": 1e-8, "refine": True, "max_intervals": 1024, "max_iter": 500,
                        "time_limit": None, "stability": False}
    assert p.length == pytest.approx(6 * math.pi)
    assert p.initial == {"shape": "circle", "turns": 1}


@pytest.mark.parametrize("change, field", [({"curve__length__x": 1}, "curve.length"),
                                           ({"ends__start__position__x": 1}, "ends.start.position"),
                                           ({"stiffness__value__a": 2.0}, "stiffness.value")])
def test_replace_through_a_field_that_is_no_table_names_it(change, field):
    # the whole validation and the stiffness / ends shortcut both: a ProblemError naming the field, not a TypeError
    # ("'float' object does not support item assignment", "list indices must be integers")
    with pytest.raises(oe.ProblemError) as got:
        problem("pinned_pinned").replace(**change)
    assert got.value.field == field and "not a table" in got.value.message and next(iter(change)) in str(got.value)


@pytest.mark.parametrize("mutate", [
    lambda p: p.stiffness.__setitem__("value", -1.0),      # a negative stiffness, solved to B = −5.7, "solved"
    lambda p: setattr(p.curve, "length", 0.3),              # shadowed p.curve.length, silently ignored by solve
    lambda p: p.ends.end.update(position=[5.0, 0.0]),
    lambda p: p.solver.pop("tol"),
    lambda p: p.ends.end.position.__setitem__(0, 5.0),      # a vector inside a table
    lambda p: p.ends.end.position.append(0.0),
    lambda p: delattr(p.curve, "closed"),
])
def test_a_problem_is_read_only_its_tables_and_vectors_too(mutate):
    # a Problem is validated as a whole; writing into one of its tables would bypass that (item assignment) or be
    # ignored by the solver (attribute assignment): both raise, naming Problem.replace, and the problem is unchanged
    p = problem("pinned_pinned")
    before = p.to_dict()
    with pytest.raises(TypeError, match=r"read-only.*replace"):
        mutate(p)
    assert p.to_dict() == before and p.curve.length == 1.0 and p.stiffness.value == 1.0
    assert oe.solve(p).energy == pytest.approx(5.700591761515525, rel=1e-10)  # NOTES.md, pinned–pinned g = L/2


@pytest.mark.parametrize("data, kind", [(None, "NoneType"), ([1], "a list"), ("curve", "a string")])
def test_problem_from_what_is_no_dict_names_what_it_got(data, kind):
    # None was a TypeError "argument of type 'NoneType' is not iterable"
    with pytest.raises(oe.ProblemError) as got:
        oe.problem_from_dict(data)
    assert str(got.value) == f"<dict>: expected a table, got {kind}"


@pytest.mark.parametrize("data, field, key", [
    ({1: 2}, "", "1"), ({"curve": {("length",): 2.0}}, "curve", "('length',)"),
    ({**problem("pinned_pinned").to_dict(), "ends": {"end": {0: [0.5, 0.0]}}}, "ends.end", "0")])
def test_a_dict_key_that_is_no_string_is_named(data, field, key):
    # a non-string key (possible in a dict, never in TOML) was a TypeError from difflib, "'int' object is not
    # subscriptable"; now the table holding it and the key are named
    with pytest.raises(oe.ProblemError) as got:
        oe.problem_from_dict(data)
    assert got.value.field == field
    assert f"keys are field names (strings), got the key {key} (" in got.value.message, got.value.message


@pytest.mark.parametrize("value, got", [(["draft"], "['draft']"), ({"draft": 1}, "{'draft': 1}"), ("ultra", "'ultra'")])
def test_replace_with_an_accuracy_that_is_no_name_says_what_was_expected(value, got):
    # a list or a table as the preset was a TypeError, "unhashable type: 'list'", from looking it up among the
    # presets before validation; now it is the field's error, as a file's would be
    with pytest.raises(oe.ProblemError) as err:
        problem("pinned_pinned").replace(solver__accuracy=value)
    assert err.value.field == "solver.accuracy"
    assert err.value.message.startswith(f"expected one of draft, standard, fine, got {got}")  # a did-you-mean may follow


@pytest.mark.parametrize("mesh, says", [
    (-1, "got -1."), ([], "got []"), ("abc", "got str 'abc'"), ([[0, 1]], "got [[0. 1.]]"),
    ([0, float("nan"), 1], "got [ 0. nan  1.]"), ([0.2, 0.6, 1.0], "got edges from 0.2 to 1"),
    ([0, 0.5, 2.0], "got edges from 0 to 2"), ([0, 0.5, 0.4, 1], "got edges from 0 to 1, not increasing at index 2")])
def test_a_solver_mesh_that_is_no_set_of_edges_of_0_to_1_is_refused_by_name(mesh, says):
    # a scalar was numpy's IndexError, [] CasADi's "Dimensions must be non-negative, got -16-by-1", and unsorted
    # edges (a negative interval) were built and ran Ipopt to its 500 iterations (B = -4.1e6, not_converged)
    with pytest.raises(ValueError) as err:
        oe.Solver(problem("pinned_pinned"), mesh)
    assert str(err.value) == ("oe.Solver: mesh: expected interval edges in σ = s/L, at least 2 numbers strictly "
                              f"increasing from 0 to 1, {says}")


def test_a_read_only_problem_still_copies_pickles_and_reads_as_plain_data():
    import copy
    import json
    import pickle

    p = problem("pinned_pinned")
    for again in (pickle.loads(pickle.dumps(p)), copy.deepcopy(p), copy.copy(p)):
        assert again == p and again.to_dict() == p.to_dict()
    assert p.ends.start.position == [0.0, 0.0] and isinstance(p.ends.start.position, list)
    assert json.loads(json.dumps(p.to_dict())) == p.to_dict()
    changed = p.replace(stiffness__value=2.0, ends__end__position=[0.4, 0.0])
    assert changed.stiffness.value == 2.0 and changed.ends.end.position == [0.4, 0.0] and p.stiffness.value == 1.0
    plain = dict(p.curve)
    plain["length"] = 2.0  # a copy is the user's to change
    assert p.curve.length == 1.0


@pytest.mark.parametrize("spec", [
    {"profile": "sinusoid", "amplitude": 1.0, "offset": 1.0, "phase": 0.3, "wavenumber": 7.0},
    {"profile": "sinusoid", "amplitude": -0.8, "offset": 1.0, "phase": 2.0, "wavenumber": -3.0},
    {"profile": "table", "s": [0.0, 0.7, 1.1, 2.0, 3.0], "values": [1.0, 0.2, 0.9, 0.1, 1.0]},
])
def test_critical_points_find_the_minimum(spec):
    L = 3.0
    prof = make_profile(spec, closed=False)
    pts = prof.critical_points(L)
    fine = np.linspace(0, L, 200001)
    true_min = prof.evaluate(fine)[0].min()
    found = min(prof.evaluate(np.append(pts, [0.0, L]))[0])
    assert found == pytest.approx(true_min, abs=1e-9)


@pytest.mark.parametrize("name,change", [
    ("pinned_pinned", {"ends__end": {"position": [0.6, 0.0]}}),
    ("paper_planar_3fold_k1", {"curve__length": 19.5}),
    ("clamped_gaussian_bump", {"stiffness__bumps": [{"amplitude": 5.0, "center": 0.45, "width": 0.08}]}),
    ("rod3d_clamped_clamped", {"ends__end": {"position": [0.3, 0.35, 0.25], "tangent": [0.0, 0.0, 1.0]}}),
])
def test_resolve_with_new_parameters_matches_a_fresh_build(name, change):
    solver = oe.Solver(problem(name))
    first = solver.solve()
    again = solver.solve(**change)
    fresh = oe.Solver(problem(name).replace(**change)).solve()  # the same mesh, built anew
    assert first.status == again.status == fresh.status == "solved"
    assert again.solver["reused_build"] and not fresh.solver["reused_build"]
    assert again.energy == pytest.approx(fresh.energy, rel=1e-10)
    assert np.max(np.abs(np.subtract(again.position, fresh.position))) < 1e-10 * fresh.length
    assert again.problem == fresh.problem


def test_resolve_changes_persist_until_changed_again():
    # the README: a re-solve's changes stay in the Solver's problem; each answer against the pinned–pinned
    # elastica's closed form L·B = 8K(E − (1 − m)K), 2E/K − 1 = gap/L (ϱ ≡ 1, NOTES.md)
    from scipy.optimize import brentq
    from scipy.special import ellipe, ellipk

    def exact(gap, length):
        m = brentq(lambda m: 2 * ellipe(m) / ellipk(m) - 1 - gap / length, 1e-12, 1 - 1e-12)
        return 8 * ellipk(m) * (ellipe(m) - (1 - m) * ellipk(m)) / length

    solver = oe.Solver(problem("pinned_pinned"))
    steps = [({"ends__end__position": [0.3, 0.0]}, 0.3, 1.0), ({}, 0.3, 1.0), ({"curve__length": 1.1}, 0.3, 1.1),
             ({"ends__end__position": [0.4, 0.0]}, 0.4, 1.1), ({}, 0.4, 1.1)]
    for change, gap, length in steps:
        sol = solver.solve(**change)
        assert sol.status == "solved"
        assert solver.problem.ends.end.position[0] == sol.problem["ends"]["end"]["position"][0] == gap
        assert solver.problem.curve.length == sol.length == length
        assert sol.energy == pytest.approx(exact(gap, length), rel=1e-9)


def test_resolve_refuses_structural_changes():
    solver = oe.Solver(problem("pinned_pinned"))
    with pytest.raises(ValueError, match="structure"):
        solver.solve(solver__intervals=32)
    with pytest.raises(ValueError, match="structure"):
        solver.solve(ends__end={"position": [0.5, 0.0], "tangent": [1.0, 0.0]})


@pytest.mark.parametrize("wrong", ["problems/pinned_pinned.toml", {"curve": {"dimension": 2}}, None])
def test_the_entry_points_refuse_what_is_not_a_problem_by_name(wrong):
    # a path given to oe.solve raised AttributeError: 'str' object has no attribute 'initial'
    from ocp_elastica.explore import explore

    calls = {"oe.solve": oe.solve, "oe.Solver": oe.Solver,
             "continue_branch": lambda p: oe.continue_branch(p, "curve.length", 2.0), "explore": lambda p: explore(p, 2)}
    for name, call in calls.items():
        with pytest.raises(TypeError, match=rf"^{name} expects a Problem, got .*oe\.load_problem\(path\)"):
            call(wrong)


@pytest.mark.parametrize("name,mode", [("pinned_pinned", "minimize"), ("paper_planar_3fold_k1", "stationary"),
                                       ("holonomy_torus_knot", "minimize"), ("paper_3d_right_stationary", "stationary"),
                                       ("rod3d_free_tangent", "minimize")])
def test_assembled_derivatives_equal_casadis(name, mode):
    # the transcription's Jacobian of g and Hessian of the Lagrangian (assembled from one interval's blocks)
    # against CasADi's own derivatives of the whole NLP graph, at a random point with random multipliers
    import casadi as ca

    from ocp_elastica.transcription import transcribe

    solver = oe.Solver(problem(name, solver__mode=mode, solver__intervals=6, solver__degree=3))
    nlp, _, _, derivatives = transcribe(solver.model, solver.scheme, solver.mesh, minimize=mode == "minimize")
    F = ca.Function("nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]], ["x", "p"], ["f", "g"])
    jac = F.factory("j", ["x", "p"], ["jac:g:x"])
    hess = F.factory("h", ["x", "p", "lam:f", "lam:g"], ["hess:gamma:x:x"], {"gamma": ["f", "g"]})
    rng = np.random.default_rng(1)
    x = rng.normal(size=nlp["x"].numel())
    p = np.concatenate([solver.rho_points, solver.model.boundary_params])
    lam_g = rng.normal(size=nlp["g"].numel())
    ours_j = np.asarray(ca.densify(derivatives["jac_g"](x, p)[1]))
    assert np.allclose(ours_j, np.asarray(ca.densify(jac(x, p))), rtol=1e-12, atol=1e-12)
    ours_h = np.asarray(ca.densify(derivatives["hess_lag"](x, p, 0.7, lam_g)))
    theirs_h = np.triu(np.asarray(ca.densify(hess(x, p, 0.7, lam_g))))
    assert np.allclose(ours_h, theirs_h, rtol=1e-12, atol=1e-12)


def test_a_shared_batch_gives_every_thread_its_own_answer():
    # the batches are cached per Function and point count, so threads solving in one process (Dask workers)
    # share them; without the lock their buffers were overwritten mid-call (wrong values, or a crash)
    import threading

    import casadi as ca

    from ocp_elastica.equations import batch

    x = ca.SX.sym("x", 3)
    shared = batch(ca.Function("f", [x], [ca.sin(x) * 2 + x ** 2]), 400)
    wrong = []

    def work(seed):
        rng = np.random.default_rng(seed)
        for _ in range(150):
            a = rng.standard_normal((400, 3))
            if not np.allclose(shared(a)[0], np.sin(a) * 2 + a ** 2, rtol=1e-14, atol=1e-14):
                wrong.append(seed)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not wrong


@pytest.mark.parametrize("text, says", [('{"status": "solved", "energy": 1.0}', "missing fields: message, name"),
                                        ("[1, 2]", "a JSON list, expected an object")])
def test_loading_a_json_that_is_no_solution_says_so(tmp_path, text, says):
    path = tmp_path / "other.json"
    path.write_text(text)
    with pytest.raises(ValueError, match="not a solution written by ocp-elastica") as info:
        oe.Solution.load(path)
    assert says in str(info.value)
