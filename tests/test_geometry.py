"""The geometry split (ocp_elastica/curves): the one dimension dispatch, the packed Euler–Lagrange right-hand
sides against the paper's equations written out, and a guess placed in the gauge as a new object (solvers
that share a guess never see it change)."""

import math
from pathlib import Path

import numpy as np
import pytest

import ocp_elastica as oe
from ocp_elastica import equations as eq
from ocp_elastica.curves import geometry_for
from ocp_elastica.curves.frames import perpendicular, perpendicular_pair

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"


def load(name, **changes):
    return oe.load_problem(PROBLEMS / f"{name}.toml").replace(**changes)


def test_geometry_follows_the_dimension():
    assert geometry_for(load("figure_eight")).dimension == 2
    assert geometry_for(load("paper_3d_right_stationary")).dimension == 3


def test_planar_rhs_is_the_hafner_theorem():
    rng = np.random.default_rng(3)
    x, rho, k = rng.normal(size=3), 1.7, rng.normal(size=3)
    kappa = (k[1] * x[1] - k[0] * x[2] + k[2]) / rho  # ϱκ = −⟨Ja, γ⟩ + c, Ja = (−a₂, a₁)
    got = eq.pointwise(geometry_for(load("figure_eight")).el_rhs, x[None], np.array([rho]), k[None])[0]
    assert np.allclose(got, [kappa, math.cos(x[0]), math.sin(x[0])], rtol=0, atol=1e-14)


def test_spatial_rhs_is_condition_4_with_the_frame_transported():
    rng = np.random.default_rng(4)
    gamma, a, b = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    t = rng.normal(size=3)
    t /= np.linalg.norm(t)
    u = perpendicular_pair(t)[0]
    rho = 0.8
    dt = np.cross(np.cross(a, gamma) + b, t) / rho  # ϱT' = (a×γ + b)×T
    omega = np.cross(t, dt)
    got = eq.pointwise(geometry_for(load("paper_3d_right_stationary")).el_rhs, np.concatenate([gamma, t, u])[None],
                       np.array([rho]), np.concatenate([a, b])[None])[0]
    assert np.allclose(got, np.concatenate([t, dt, np.cross(omega, u)]), rtol=0, atol=1e-14)
    assert abs(np.dot(got[6:9], u)) < 1e-14 and np.allclose(got[6:9], -np.dot(u, dt) * t, atol=1e-14)


@pytest.mark.parametrize("t", [np.array([1.0, 0, 0]), np.array([0.6, 0.0, 0.8]), np.array([0.1, -0.7, 0.2])])
def test_perpendicular_pair_is_a_right_handed_basis(t):
    t = t / np.linalg.norm(t)
    n1, n2 = perpendicular_pair(t)
    assert abs(np.dot(perpendicular(t), t)) < 1e-15
    assert np.allclose(np.array([t, n1, n2]) @ np.array([t, n1, n2]).T, np.eye(3), atol=1e-15)
    assert np.linalg.det(np.array([t, n1, n2])) == pytest.approx(1.0)


def test_the_gauge_rotation_leaves_the_original_guess_alone():
    import copy
    import dataclasses

    problem = load("paper_3d_right_stationary")  # closed, stationary: the guess is rotated into a₂ = 0 or b₂ = 0
    solver = oe.Solver(problem)
    fresh = geometry_for(problem).guess(problem, solver.profile)
    c, s = math.cos(0.7), math.sin(0.7)
    R = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])  # turn it out of the gauge about e₁
    tilted = dataclasses.replace(fresh, position=fresh.position @ R.T, tangent=fresh.tangent @ R.T,
                                 omega=fresh.omega @ R.T, normal=fresh.normal @ R.T,
                                 constants=tuple(R @ v for v in fresh.constants))
    before = copy.deepcopy(tilted)
    view = type("View", (), {"problem": problem, "guess": tilted, "profile": solver.profile, "scale": solver.scale})
    rotated, gauge = geometry_for(problem).orient(view())
    assert gauge == solver.model.rotation_gauge == "a2"
    a, b = rotated.constants
    assert abs(a[1]) < 1e-12 * np.linalg.norm(a)
    assert np.allclose(rotated.position[:, 0], tilted.position[:, 0], rtol=0, atol=1e-15)  # a rotation about e₁
    assert np.allclose(rotated.position, fresh.position, rtol=0, atol=1e-9)  # back into the gauge
    for name in ("position", "tangent", "omega", "normal"):
        assert np.array_equal(getattr(tilted, name), getattr(before, name)), name  # the input is untouched
    assert all(np.array_equal(x, y) for x, y in zip(tilted.constants, before.constants))


@pytest.mark.parametrize("name", ["paper_planar_3fold_k1", "holonomy_circle_constant"])
def test_a_solutions_start_and_constants_re_integrate_to_its_curve(name):
    from ocp_elastica.integrate import integrate
    from ocp_elastica.stiffness import make_profile

    problem = load(name)
    sol = oe.solve(problem)
    g = geometry_for(problem)
    constants, x0 = g.start(sol)
    curve = integrate(g.el_rhs, g.el_states, make_profile(problem.stiffness, problem.closed), constants, x0,
                      np.asarray(sol.s))[:, g.position]
    assert np.max(np.linalg.norm(curve - np.asarray(sol.position), axis=1)) < 1e-6 * sol.length


def test_the_closed_forms_the_geometry_names_are_those_of_the_shipped_solutions():
    """Geometry.known_solution (the bench's reference) names a closed form exactly for the shipped problems that
    have one, and that closed form's energy (NOTES.md, written out here) is the golden solve's to its tolerance:
    constant-moment curves B = 2π²k²/∫ϱ⁻¹ on whole periods of ϱ = A sin(s + ξ) + c₀, the figure-eight
    B·L/ϱ = 56.21980487066069."""
    import json

    golden = json.loads((Path(__file__).resolve().parent / "golden.json").read_text())
    named = {}
    for path in sorted(PROBLEMS.glob("*.toml")):
        problem = oe.load_problem(path)
        named[path.stem] = known = geometry_for(problem).known_solution(problem)
        st, L = problem.stiffness, problem.length
        if known == "constant_moment":
            inverse = L / math.sqrt(st["offset"] ** 2 - st["amplitude"] ** 2)
            expected = 2 * math.pi ** 2 * problem.curve["turning_number"] ** 2 / inverse
        elif known == "figure_eight":
            expected = 56.21980487066069 * st["value"] / L
        else:
            continue
        assert golden[path.stem]["energy"] == pytest.approx(expected, rel=10 * problem.solver["tol"]), path.stem
    assert {n for n, k in named.items() if k == "constant_moment"} == {n for n in named if n.startswith("paper_planar")}
    assert [n for n, k in named.items() if k == "figure_eight"] == ["figure_eight"]
    assert geometry_for(load("closed_table_stiffness")).known_solution(load("closed_table_stiffness",
                                                                             curve__turning_number=0)) is None


@pytest.mark.parametrize("name", ["figure_eight", "paper_3d_right_stationary"])
def test_the_mode_is_chosen_with_the_geometry(name):
    """geometry_for picks the mode of solver.mode: the model's unknowns (curvature controls, or the
    Euler–Lagrange constants as globals: 3 in the plane, 6 less the rotation gauge on a closed space curve) and
    Ipopt's default iteration limit (the package's, or the stationary mode's own)."""
    from ocp_elastica.curves.modes import STATIONARY_MAX_ITER
    from ocp_elastica.problem import DEFAULTS

    counts = {2: {"minimize": (1, 0), "stationary": (0, 3)}, 3: {"minimize": (2, 0), "stationary": (0, 5)}}
    max_iter = {"minimize": DEFAULTS["solver"]["max_iter"], "stationary": STATIONARY_MAX_ITER}
    assert "max_iter" not in (PROBLEMS / f"{name}.toml").read_text()
    for mode in ("minimize", "stationary"):
        problem = load(name, solver__mode=mode)
        assert geometry_for(problem).mode.name == mode
        assert problem.solver["max_iter"] == max_iter[mode]
        model = oe.Solver(problem).model
        assert (model.nu, model.ng) == counts[problem.dimension][mode]
