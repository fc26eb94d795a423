"""Table stiffness: the spline against scipy's CubicSpline, its three evaluations (numpy, MX B-spline, the
certificate's integrator) against each other, and the cost of large tables."""

import math
import time

import casadi as ca
import numpy as np
import pytest

import ocp_elastica as oe
from ocp_elastica.integrate import integrate
from ocp_elastica.problem import ProblemError, problem_from_dict
from ocp_elastica.stiffness import make_profile, spline_coefficients

scipy_interpolate = pytest.importorskip("scipy.interpolate")


def _data(n: int, periodic: bool, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Uneven knots and rough values: natural, periodic and not-a-knot splines differ by O(1) on them."""
    rng = np.random.default_rng(seed)
    x = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 1.5, n - 1))])
    y = rng.uniform(0.5, 2.0, n)
    if periodic:
        y[-1] = y[0]
    return x, y


@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("n", [4, 5, 9, 60])
def test_coefficients_are_scipys_cubic_spline(periodic, n):
    x, y = _data(n, periodic)
    bc = "periodic" if periodic else "not-a-knot"
    ref = scipy_interpolate.CubicSpline(x, y, bc_type=bc)
    natural = scipy_interpolate.CubicSpline(x, y, bc_type="natural")
    ours = spline_coefficients(x, y, periodic)
    # scipy stores the highest power first: c[3 − m, i] is our c_m on interval i
    expected = ref.c[::-1].T
    scale = np.abs(expected).max()
    assert np.abs(natural.c[::-1].T - expected).max() > 1e-3 * scale  # the end conditions matter on this data
    assert np.abs(ours - expected).max() <= 1e-12 * scale


@pytest.mark.parametrize("periodic", [False, True])
def test_numeric_and_symbolic_evaluation_agree_with_scipy(periodic):
    x, y = _data(40, periodic)
    ref = scipy_interpolate.CubicSpline(x, y, bc_type="periodic" if periodic else "not-a-knot")
    profile = make_profile({"profile": "table", "s": x.tolist(), "values": y.tolist()}, periodic)
    s = np.concatenate([np.linspace(x[0], x[-1], 2001), x])
    rho, drho = profile.evaluate(s)
    assert np.abs(rho - ref(s)).max() <= 1e-12 * np.abs(y).max()
    assert np.abs(drho - ref(s, 1)).max() <= 1e-11 * np.abs(ref(s, 1)).max()
    # the symbolic form (a B-spline node, used by the certificate and the RK4 baseline), with its derivative
    sym = profile.symbol.sym("s")
    expr = profile.expression(sym, profile.params)
    f = ca.Function("f", [sym], [expr, ca.jacobian(expr, sym)])
    rho_sym, drho_sym = (np.asarray(v).ravel() for v in f(s.reshape(1, -1)))
    assert np.abs(rho_sym - ref(s)).max() <= 1e-12 * np.abs(y).max()
    assert np.abs(drho_sym - ref(s, 1)).max() <= 1e-11 * np.abs(ref(s, 1)).max()
    # just beyond the ends (where an integrator may step) both continue the end pieces polynomially
    h = 0.1 * (x[1] - x[0])
    out = np.array([x[0] - h, x[-1] + h])
    assert np.allclose(np.asarray(f(out.reshape(1, -1))[0]).ravel(), profile.evaluate(out)[0], rtol=1e-12)


def test_integrator_sees_the_spline():
    # x' = ϱ(s) integrated by the certificate's cvodes gives the spline's integral (scipy's antiderivative)
    x, y = _data(30, False)
    ref = scipy_interpolate.CubicSpline(x, y)
    profile = make_profile({"profile": "table", "s": x.tolist(), "values": y.tolist()}, False)
    grid = np.linspace(0.0, x[-1], 7)
    out = integrate(lambda state, rho, k: rho, 1, profile, np.zeros(1), np.zeros(1), grid)
    expected = np.array([ref.integrate(0.0, g) for g in grid])
    assert np.abs(out[:, 0] - expected).max() <= 1e-10 * expected[-1]


def test_critical_points_find_the_minimum_between_knots():
    x, y = _data(50, True, seed=7)
    profile = make_profile({"profile": "table", "s": x.tolist(), "values": y.tolist()}, True)
    fine = np.linspace(0.0, x[-1], 200001)
    true_min = profile.evaluate(fine)[0].min()
    points = profile.critical_points(x[-1])
    assert len(points) >= 2
    assert profile.evaluate(points)[0].min() <= true_min + 1e-12
    assert np.abs(profile.evaluate(points)[1]).max() <= 1e-9 * np.abs(profile.evaluate(fine)[1]).max()


def _ring(n: int) -> dict:
    L = 2 * math.pi
    s = np.linspace(0.0, L, n)
    v = 1 + 0.5 * np.sin(s) ** 2 + 0.2 * np.cos(3 * s)
    v[-1] = v[0]
    return {"curve": {"dimension": 2, "closed": True, "length": L, "turning_number": 1},
            "stiffness": {"profile": "table", "s": s.tolist(), "values": v.tolist()},
            "initial": {"shape": "circle"}, "output": {"plot": False}}


def test_hundred_thousand_knots_validate():
    # a dense 4n × 4n system would need 1.16 TiB here; the banded solve needs a few MB
    p = problem_from_dict(_ring(100_000))
    profile = make_profile(p.stiffness, True)
    assert np.isclose(profile.evaluate(np.array([1.0]))[0][0], 1 + 0.5 * math.sin(1.0) ** 2 + 0.2 * math.cos(3.0),
                      atol=1e-12)


@pytest.mark.parametrize("change, field, words", [
    (lambda d: d["stiffness"]["s"].__setitem__(2, d["stiffness"]["s"][1]), "stiffness.s", "repeated"),
    (lambda d: d["stiffness"]["s"].reverse(), "stiffness.s", "increasing"),
    (lambda d: d["stiffness"].update(s=d["stiffness"]["s"][:2], values=d["stiffness"]["values"][:2]),
     "stiffness.s", "expected at least"),
    (lambda d: d["stiffness"].pop("values"), "stiffness.values", "missing required list of numbers"),  # not "of None"
    (lambda d: d["stiffness"].pop("s"), "stiffness.s", "missing required list of numbers"),
])
def test_bad_tables_are_input_errors(change, field, words):
    data = _ring(9)
    change(data)
    with pytest.raises(ProblemError) as err:
        problem_from_dict(data)
    assert err.value.field == field and words in err.value.message


def test_closed_table_with_different_end_values_is_the_not_a_knot_spline():
    # the README's rule: a closed curve's ϱ need not be periodic; then the spline is scipy's not-a-knot one and
    # ϱ jumps at the closure point
    from scipy.interpolate import CubicSpline

    data = _ring(9)
    data["stiffness"]["values"][-1] = 7.0
    p = problem_from_dict(data)
    s = np.linspace(0.0, p.length, 301)
    ref = CubicSpline(data["stiffness"]["s"], data["stiffness"]["values"], bc_type="not-a-knot")
    assert np.allclose(make_profile(p.stiffness, True).evaluate(s)[0], ref(s), rtol=0, atol=1e-12)


def test_table_solution_does_not_depend_on_the_knot_count():
    # the same smooth stiffness tabulated at 50 and 800 knots: the spline error is O(h⁴), so the energies agree
    # to the spline's accuracy at 50 knots (≈ 1e-6 relative for this profile), both certified
    a, b = (oe.solve(problem_from_dict(_ring(n))) for n in (50, 800))
    assert a.status == b.status == "solved"
    assert abs(a.energy - b.energy) <= 1e-5 * b.energy


@pytest.mark.benchmark
def test_table_cost_against_knots():
    """Prints validation, build and whole-solve time at 50 … 3,200 knots (and validation up to 100,000)."""
    rows = []
    for n in (50, 800, 3200):
        t0 = time.perf_counter()
        p = problem_from_dict(_ring(n))
        validate = time.perf_counter() - t0
        t0 = time.perf_counter()
        sol = oe.solve(p)
        rows.append((n, validate, sol.solver["build_seconds"], sol.solver["solve_seconds"],
                     time.perf_counter() - t0, sol.status))
    for n in (10_000, 100_000):
        t0 = time.perf_counter()
        problem_from_dict(_ring(n))
        rows.append((n, time.perf_counter() - t0, None, None, None, "validated"))
    print("\n| knots | validate s | build s | Ipopt s | whole solve s | status |\n|---|---|---|---|---|---|")
    for n, v, b, i, t, status in rows:
        fmt = (lambda x: "—" if x is None else f"{x:.3f}")
        print(f"| {n} | {v:.3f} | {fmt(b)} | {fmt(i)} | {fmt(t)} | {status} |")


def test_rk4_baseline_runs_on_a_table():
    # the baseline's RK4 step sees the table as the MX B-spline node: its energy converges to the collocation
    # one at order 4 (measured 5.5e-9, 3.2e-10, 8.2e-12 relative at 200, 400, 800 steps)
    from conftest import problem
    from ocp_elastica.baseline import shoot

    pr = problem("closed_table_stiffness")
    ref = oe.solve(pr)
    rk4 = shoot(pr, 800)
    assert ref.status == rk4.status == "solved"
    assert rk4.energy == pytest.approx(ref.energy, rel=1e-9)
