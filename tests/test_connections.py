"""The paper's connections with dynamics as computed checks: vortex filament flow (3-D), the pendulum
theorem and Hafner's inflection line (2-D). Each against truth that does not come from the solver (closed
forms, curves built and integrated here) and against perturbed curves, where the check must fail."""

import math

import numpy as np
import pytest

import ocp_elastica as oe
from conftest import problem
from ocp_elastica import connections


def _rk4(f, y0, s):
    """Classical RK4 on the grid s (fine enough here for errors far below the tolerances)."""
    ys = [np.asarray(y0, dtype=float)]
    for s0, s1 in zip(s[:-1], s[1:]):
        h, y = s1 - s0, ys[-1]
        k1 = f(s0, y)
        k2 = f(s0 + h / 2, y + h / 2 * k1)
        k3 = f(s0 + h / 2, y + h / 2 * k2)
        k4 = f(s1, y + h * k3)
        ys.append(y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    return np.array(ys)


def _arrays(sol: oe.Solution):
    s, pos, tan = (np.asarray(v) for v in (sol.s, sol.position, sol.tangent))
    return s, pos, tan


# ----------------------------------------------------------------------------- vortex filament flow
def _curve_by_parameter(gamma, dgamma, ddgamma, t):
    """Arc length, position, T and T' = dT/ds of a curve given by a parameter t (any speed)."""
    x, v, acc = gamma(t), dgamma(t), ddgamma(t)
    speed = np.linalg.norm(v, axis=1)
    tangent = v / speed[:, None]
    dtangent = (acc - np.sum(acc * tangent, axis=1)[:, None] * tangent) / speed[:, None] ** 2
    s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))])
    return s, x, tangent, dtangent


def test_filament_helix_is_a_screw_motion_and_a_torus_knot_is_not():
    # a helix with constant ϱ is elastic (its T×T' is the binormal, a screw motion of the helix about its
    # axis); a (2, 3) torus knot is a closed curve that is not
    t = np.linspace(0.0, 4 * math.pi, 4001)
    r, p = 1.0, 0.4
    helix = _curve_by_parameter(lambda t: np.column_stack([r * np.cos(t), r * np.sin(t), p * t]),
                                lambda t: np.column_stack([-r * np.sin(t), r * np.cos(t), p + 0 * t]),
                                lambda t: np.column_stack([-r * np.cos(t), -r * np.sin(t), 0 * t]), t)
    s = helix[0]
    ones = np.ones_like(s)
    fit = connections.filament_motion(*helix, 2.0 * ones, 0 * ones, s[-1])
    assert fit["residual"] < 1e-10
    assert abs(abs(fit["axis"]["direction"][2]) - 1) < 1e-10  # the helix's axis
    assert np.linalg.norm(np.asarray(fit["axis"]["point"])[:2]) < 1e-10
    R, q = 2.0, 0.7
    t = np.linspace(0.0, 2 * math.pi, 4001)

    g = lambda t: np.column_stack([(R + q * np.cos(3 * t)) * np.cos(2 * t), (R + q * np.cos(3 * t)) * np.sin(2 * t),
                                   q * np.sin(3 * t)])
    h = 1e-5
    dg = lambda t: (g(t + h) - g(t - h)) / (2 * h)
    ddg = lambda t: (g(t + h) - 2 * g(t) + g(t - h)) / h ** 2
    curve = _curve_by_parameter(g, dg, ddg, t)
    ones = np.ones_like(curve[0])
    assert connections.filament_motion(*curve, ones, 0 * ones, curve[0][-1])["residual"] > 0.1


@pytest.fixture(scope="module")
def spatial_solutions():
    return {name: oe.solve(problem(name)) for name in ("rod3d_clamped_clamped", "paper_3d_right_stationary")}


@pytest.mark.parametrize("name", ["rod3d_clamped_clamped", "paper_3d_right_stationary"])
def test_filament_rigidity_of_elastic_solutions(spatial_solutions, name):
    sol = spatial_solutions[name]
    assert sol.status == "solved", sol.message
    # T' read off the state polynomials is accurate to h^d (NOTES.md): ~1e-8 … 1e-5 on these meshes
    assert sol.residuals["filament_rigidity"] < 1e-4
    fil = sol.connections["filament"]
    a, b = np.asarray(sol.multipliers["a"]), np.asarray(sol.multipliers["b"])
    # the motion is x ↦ −a×x − b (condition 3); a and b come from the solve, the fit only from the geometry
    scale = np.linalg.norm(a) * sol.length + np.linalg.norm(b)
    assert np.linalg.norm(np.asarray(fil["rotation"]) + a) * sol.length < 1e-5 * scale
    assert np.linalg.norm(np.asarray(fil["translation"]) + b) < 1e-5 * scale
    assert abs(abs(np.dot(fil["axis"]["direction"], a)) / np.linalg.norm(a) - 1) < 1e-8


def test_filament_rigidity_reads_the_polynomials_and_converges_as_h_to_the_degree():
    # T' from condition 4 with the solve's own a, b would make the fit exact by construction (≈1e-14 on any
    # mesh, the check vacuous); read off the degree-3 state polynomials it converges as h^3 (measured 8.0×
    # per halving, 1.1e-3 on 8 intervals)
    coarse = problem("rod3d_free_tangent", solver__intervals=8, solver__degree=3, solver__refine=False)
    first, second = (oe.solve(coarse.replace(solver__intervals=n)).residuals["filament_rigidity"] for n in (8, 16))
    assert first > 1e-5
    assert 5 < first / second < 12


@pytest.mark.parametrize("name", ["rod3d_clamped_clamped", "paper_3d_right_stationary"])
def test_filament_rigidity_fails_for_a_perturbed_stiffness_or_curve(spatial_solutions, name):
    sol = spatial_solutions[name]
    s, pos, tan = _arrays(sol)
    L = sol.length
    rho = np.asarray(sol.stiffness)
    fil = sol.connections["filament"]
    # recover T' on the samples from the solution's own identity ϱT×T' = a×γ + b − μT ⊥ T: T' = (…)×T/ϱ
    a, b, mu = np.asarray(sol.multipliers["a"]), np.asarray(sol.multipliers["b"]), sol.multipliers["mu"]
    m = np.cross(a, pos) + b - mu * tan
    dtan = np.cross(m, tan) / rho[:, None]
    drho = np.gradient(rho, s)
    assert connections.filament_motion(s, pos, tan, dtan, rho, drho, L)["residual"] < 1e-6
    wrong = rho * (1 + 0.3 * np.sin(2 * math.pi * s / L))  # the same curve, another stiffness
    assert connections.filament_motion(s, pos, tan, dtan, wrong, np.gradient(wrong, s), L)["residual"] > 1e-2
    bent = dtan + 0.2 * np.sin(4 * math.pi * s / L)[:, None] * np.cross(tan, dtan)  # another curvature
    assert connections.filament_motion(s, pos, tan, bent, rho, drho, L)["residual"] > 1e-2
    assert fil["c2"] == connections.C2


def test_filament_fit_ignores_the_tangential_velocity(spatial_solutions, monkeypatch):
    sol = spatial_solutions["paper_3d_right_stationary"]
    s, pos, tan = _arrays(sol)
    rho = np.asarray(sol.stiffness)
    drho = np.gradient(rho, s)
    dtan = np.gradient(tan, s, axis=0)
    results = []
    for c2 in (0.0, 1.0, 25.0):
        monkeypatch.setattr(connections, "C2", c2)
        results.append(connections.filament_motion(s, pos, tan, dtan, rho, drho, sol.length))
    assert results[0]["residual"] == pytest.approx(results[2]["residual"], rel=1e-9)
    assert np.allclose(results[0]["rotation"], results[2]["rotation"], rtol=1e-9, atol=1e-12)


def test_filament_fit_of_a_diverged_curve_is_nan_not_an_exception(spatial_solutions):
    # Ipopt ending at a NaN iterate hands the fields NaN samples: lstsq would raise "SVD did not converge"
    sol = spatial_solutions["paper_3d_right_stationary"]
    s, pos, tan = _arrays(sol)
    rho = np.asarray(sol.stiffness)
    pos = pos.copy()
    pos[3, 1] = np.nan
    fit = connections.filament_motion(s, pos, tan, np.gradient(tan, s, axis=0), rho, np.gradient(rho, s), sol.length)
    assert math.isnan(fit["residual"]) and all(math.isnan(x) for x in fit["rotation"] + fit["translation"])
    assert fit["axis"] == {"direction": None, "point": None, "pitch": None}


def test_constant_stiffness_axis_is_the_monodromy_axis():
    # constant ϱ, prescribed holonomy: the motion is a screw about the axis of a (the monodromy axis)
    sol = oe.solve(problem("holonomy_circle_constant"))
    assert sol.status == "solved"
    assert sol.residuals["filament_rigidity"] < 1e-4
    a = np.asarray(sol.multipliers["a"])
    axis = sol.connections["filament"]["axis"]
    assert abs(abs(np.dot(axis["direction"], a)) / np.linalg.norm(a) - 1) < 1e-8
    assert sol.residuals.get("pendulum") is None and sol.residuals.get("inflection_line") is None


# ----------------------------------------------------------------------------- pendulum theorem
def test_pendulum_residual_converges_at_the_order_of_second_derivatives():
    # θ'' of degree-d collocation polynomials converges as h^(d−1): halving h divides the residual by ~2^(d−1)
    d = 5
    res = [oe.Solver(problem("figure_eight", solver__intervals=n, solver__degree=d)).solve().residuals["pendulum"]
           for n in (32, 64)]
    assert res[1] < 1e-4
    assert res[0] / res[1] > 2 ** (d - 1) / 2


def test_pendulum_equation_reintegrated_reproduces_the_tangent_angle():
    # integrate the damped / variable-length pendulum θ'' = −(q/ϱ) sin(θ − φ) − (ϱ'/ϱ)θ' from the solution's
    # start with the reported q, φ (and the profile's own ϱ, ϱ'): it must give the solution's tangent angle
    pr = problem("clamped_gaussian_bump")
    sol = oe.solve(pr)
    assert sol.status == "solved" and np.linalg.norm(sol.multipliers["a"]) > 0.1
    from ocp_elastica.stiffness import make_profile

    profile = make_profile(pr.stiffness, pr.closed)
    pend = sol.connections["pendulum"]
    q, phi = pend["q"], pend["phi"]
    s, _, tan = _arrays(sol)
    theta = np.unwrap(np.arctan2(tan[:, 1], tan[:, 0]))
    kappa0 = sol.curvature[0]

    def f(si, y):
        rho, drho = (float(np.asarray(v).ravel()[0]) for v in profile.evaluate(np.array([si])))
        return np.array([y[1], -(q / rho) * math.sin(y[0] - phi) - drho / rho * y[1]])

    fine = np.linspace(0.0, sol.length, 20 * (len(s) - 1) + 1)
    y = _rk4(f, [theta[0], kappa0], fine)[::20]
    assert np.max(np.abs(y[:, 0] - theta)) < 1e-5
    assert sol.residuals["pendulum"] < 1e-4


def test_pendulum_residual_fails_for_a_wrong_stiffness():
    sol = oe.solve(problem("clamped_gaussian_bump", output__samples=4001))  # dense: κ' by finite differences
    s, _, tan = _arrays(sol)
    theta = np.unwrap(np.arctan2(tan[:, 1], tan[:, 0]))
    kappa = np.asarray(sol.curvature)
    dkappa = np.gradient(kappa, s)
    rho = np.asarray(sol.stiffness)
    a = np.asarray(sol.multipliers["a"])
    right = connections.pendulum_residual(rho, np.gradient(rho, s), theta, kappa, dkappa, a, sol.length)
    wrong = rho * (1 + 0.3 * np.sin(2 * math.pi * s / sol.length))
    bad = connections.pendulum_residual(wrong, np.gradient(wrong, s), theta, kappa, dkappa, a, sol.length)
    assert right < 1e-3 and bad > 3e-2


# ----------------------------------------------------------------------------- Hafner's inflection line
@pytest.mark.parametrize("name, count", [("figure_eight", 2), ("sinusoid_open_pinned_clamped", 0),
                                         ("clamped_gaussian_bump", 2), ("paper_planar_3fold_k1", 0),
                                         ("pinned_pinned", 0)])  # κ = 0 at a pinned end is no inflection
def test_inflection_points_lie_on_the_line(name, count):
    sol = oe.solve(problem(name))
    assert sol.status == "solved"
    pts = sol.connections["inflection_points"]
    assert len(pts["s"]) == count
    k = np.asarray(sol.curvature)
    for si in pts["s"]:  # a sign change of the sampled κ around each point
        i = int(np.searchsorted(sol.s, si))
        assert k[max(i - 2, 0)] * k[min(i + 1, len(k) - 1)] < 0
    if count:
        # κ from the polynomials is accurate to h^d, so the points are on the line to about that, relative to L
        assert sol.residuals["inflection_line"] < 1e-7
    else:
        assert sol.residuals["inflection_line"] is None


def _planar_curve(kappa, s):
    """θ and γ of the planar curve with curvature κ(s), θ(0) = 0, γ(0) = 0 (RK4 on the fine grid s)."""
    y = _rk4(lambda si, y: np.array([kappa(si), math.cos(y[0]), math.sin(y[0])]), [0.0, 0.0, 0.0], s)
    return y[:, 0], y[:, 1:3]


def test_inflection_line_of_a_built_elastica_and_of_a_non_elastic_curve():
    # an Euler elastica built here from ϱκ = −⟨Ja, γ⟩ + c (ϱ = 1): its inflection points are on the line;
    # a curve with κ = cos s + 0.4 cos 3s is not elastic: the best line (a, c fitted) misses them
    s = np.linspace(0.0, 2 * math.pi, 8001)
    a, c = np.array([3.0, 0.5]), 0.2
    y = _rk4(lambda si, y: np.array([-(-a[1] * y[1] + a[0] * y[2]) + c, math.cos(y[0]), math.sin(y[0])]),
             [0.3, 0.0, 0.0], s)
    pos = y[:, 1:3]
    kap = -(-a[1] * pos[:, 0] + a[0] * pos[:, 1]) + c
    sig = connections.inflection_points(s / s[-1], kap, lambda q: np.interp(q, s / s[-1], kap))
    assert len(sig) >= 2
    pts = np.column_stack([np.interp(sig, s / s[-1], pos[:, 0]), np.interp(sig, s / s[-1], pos[:, 1])])
    assert connections.inflection_line_distance(pts, a, c, s[-1], 1.0) < 1e-6

    kappa = lambda si: math.cos(si) + 0.4 * math.cos(3 * si)
    _, pos = _planar_curve(kappa, s)
    kap = np.cos(s) + 0.4 * np.cos(3 * s)
    # the best constants in least squares: κ ≈ −⟨Ja, γ⟩ + c = a₂x − a₁y + c
    fit = np.linalg.lstsq(np.column_stack([pos[:, 0], -pos[:, 1], np.ones_like(s)]), kap, rcond=None)[0]
    a_fit, c_fit = np.array([fit[1], fit[0]]), fit[2]
    sig = connections.inflection_points(s / s[-1], kap, lambda q: np.cos(q * s[-1]) + 0.4 * np.cos(3 * q * s[-1]))
    assert len(sig) >= 2
    pts = np.column_stack([np.interp(sig, s / s[-1], pos[:, 0]), np.interp(sig, s / s[-1], pos[:, 1])])
    assert connections.inflection_line_distance(pts, a_fit, c_fit, s[-1], 1.0) > 1e-2


def test_sign_changes_find_a_zero_on_a_sample_once_and_none_on_a_straight_stretch():
    k = np.array([1.0, 0.5, 0.0, -0.5, -1.0, -0.2, 1e-13, -1e-13, -0.3, 0.4])
    i, j = connections.sign_changes(k)
    assert list(zip(i, j)) == [(1, 3), (8, 9)]
    assert len(connections.sign_changes(np.zeros(10))[0]) == 0
    assert len(connections.sign_changes(np.array([1.0, 1e-13, -1e-13, 1e-14, 1.0]))[0]) == 0
