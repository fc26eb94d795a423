"""The mesh and the dense trajectory (ocp_elastica/mesh.py, trajectory.py) against polynomials they must
reproduce exactly: a degree-d polynomial is its own collocation interpolant on every interval."""

import numpy as np
import pytest

from ocp_elastica.collocation import scheme
from ocp_elastica.mesh import Mesh, halved, refined, uniform_mesh
from ocp_elastica.trajectory import Trajectory

EDGES = np.array([0.0, 0.1, 0.35, 0.4, 0.8, 1.0])


def poly(sigma, d):
    """Two state components: σ^d and 1 − 2σ + σ², and their σ-derivatives."""
    return (np.vstack([sigma ** d, 1 - 2 * sigma + sigma ** 2]),
            np.vstack([d * sigma ** (d - 1), -2 + 2 * sigma]))


def trajectory(name, d):
    mesh = Mesh(EDGES, scheme(name, d))
    X = poly(mesh.nodes, d)[0]
    U = np.vstack([np.cos(mesh.collocation_points)])
    return Trajectory(mesh, X, poly(np.array([1.0]), d)[0][:, 0], U, np.zeros(0), np.zeros((2, mesh.N)))


@pytest.mark.parametrize("name", ["legendre", "radau"])
@pytest.mark.parametrize("d", [2, 3, 5])
def test_states_and_slopes_of_a_degree_d_polynomial_are_exact(name, d):
    traj = trajectory(name, d)
    sigma = np.random.default_rng(1).uniform(0, 1, 200)
    values, slopes = traj.states(sigma)
    exact, dexact = poly(sigma, d)
    assert np.allclose(values, exact, rtol=0, atol=1e-13) and np.allclose(slopes, dexact, rtol=0, atol=1e-11)
    assert np.allclose(traj.mesh_states(), poly(EDGES[1:], d)[0], rtol=0, atol=1e-14)
    assert np.allclose(traj.collocation_states(), poly(traj.mesh.collocation_points, d)[0], rtol=0, atol=1e-14)


def test_controls_interpolate_through_the_collocation_points():
    traj = trajectory("legendre", 3)
    pts = traj.mesh.collocation_points
    assert np.allclose(traj.controls(pts), np.cos(pts)[None, :], rtol=0, atol=1e-14)
    mid = 0.5 * (pts[:-1] + pts[1:])
    assert np.allclose(traj.controls(mid), np.cos(mid)[None, :], rtol=0, atol=1e-3)  # degree-2 interpolant of cos


def test_defects_vanish_for_the_ode_the_polynomial_solves_and_scale_with_h_otherwise():
    d = 3
    traj = trajectory("legendre", d)

    def rhs(x, rho):  # x' of the polynomial as a function of x: σ = x₀^(1/d) = 1 − √x₁
        return np.column_stack([d * np.cbrt(x[:, 0]) ** (d - 1), -2 + 2 * (1 - np.sqrt(x[:, 1]))]) * rho[:, None]

    assert np.max(traj.interval_defects(rhs, lambda s: np.ones_like(s))) < 1e-12
    off = traj.interval_defects(lambda x, rho: rhs(x, np.ones_like(rho)) + 0.5, lambda s: np.ones_like(s))
    assert np.allclose(off, 0.5 * np.diff(EDGES), rtol=1e-12)  # a defect of 0.5 everywhere: h_k · 0.5


def test_mesh_nodes_locate_and_certificate_grid():
    mesh = Mesh(EDGES, scheme("radau", 2))
    assert mesh.N == 5 and len(mesh.nodes) == 15 and len(mesh.collocation_points) == 10
    k, t = mesh.locate(np.array([0.0, 0.1, 0.37, 1.0]))
    assert list(k) == [0, 1, 2, 4] and np.allclose(t, [0.0, 0.0, 0.4, 1.0])
    grid = mesh.certificate_grid()
    assert len(grid) == 5 * 3 + 1 and np.all(np.isin(EDGES, grid)) and np.all(np.diff(grid) > 0)


def test_halved_and_refined_meshes():
    assert np.allclose(halved(uniform_mesh(2)), [0, 0.25, 0.5, 0.75, 1])
    new = refined(uniform_mesh(4), np.array([1e-3, 1e-9, 1e-9, 1e-6]), 1e-3, 1e-6, 4)
    assert np.all(np.isin(uniform_mesh(4), new))
    counts = np.histogram(new[:-1], bins=uniform_mesh(4))[0]
    assert counts[1] == counts[2] == 1 and counts[0] > counts[3] >= 1


@pytest.mark.parametrize("name", ["legendre", "radau"])
@pytest.mark.parametrize("d", [2, 3, 5])
def test_second_derivatives_of_a_degree_d_polynomial_are_exact(name, d):
    # the one-pass basis (collocation.lagrange_bases) gives every derivative at once; the second against the exact
    # d(d − 1)σ^(d−2) and 2: the basis's rounding (1e-15) is amplified by 1/h² ≤ 400 on the 0.05-wide interval
    traj = trajectory(name, d)
    sigma = np.random.default_rng(2).uniform(0, 1, 200)
    values, slopes, curvatures = traj.states(sigma, derivatives=2)
    exact = np.vstack([d * (d - 1) * sigma ** (d - 2), np.full_like(sigma, 2.0)])
    assert np.allclose(curvatures, exact, rtol=0, atol=1e-9)
    assert np.array_equal(values, traj.states(sigma, derivatives=0)[0])


def test_interval_ends_reach_the_exact_circle_and_never_reuse_stale_chained_states():
    # a = 0, constant ϱ̂ = 2: θ' = c/2, the circle θ = θ0 + cσ/2, γ = γ0 + (2/c)(sin θ − sin θ0, cos θ0 − cos θ),
    # exact; d + 1 order-8 steps over h/(d + 1) ≤ 0.05 of an arc turning by c h/2 ≤ 0.3 rad: error far below 1e-12
    from ocp_elastica.equations import planar_el_rhs_packed
    from ocp_elastica.stiffness import Profile

    mesh = Mesh(EDGES, scheme("legendre", 3))
    profile, rng = Profile("constant", (2.0,)), np.random.default_rng(3)

    def circle(sigma, start, c):
        theta = start[0] + c * (sigma - EDGES[:-1]) / 2
        return np.vstack([theta, start[1] + 2 / c * (np.sin(theta) - np.sin(start[0])),
                          start[2] + 2 / c * (np.cos(start[0]) - np.cos(theta))])

    starts = rng.uniform(-1, 1, (3, mesh.N))
    traj = Trajectory(mesh, np.repeat(starts, 4, axis=1), np.zeros(3), np.zeros((0, 0)), np.zeros(0),
                      np.zeros((3, mesh.N)))
    for c, begin in ((3.0, None), (3.0, None), (1.5, None), (1.5, starts[::-1].copy())):
        k = np.array([0.0, 0.0, c])
        at = traj.certificate_states(planar_el_rhs_packed, k, profile, 1.0, 1.0, begin)[1]  # fills the cache
        assert np.array_equal(at[:, :-1:4], starts if begin is None else begin)
        other = np.array([0.0, 0.0, c + 0.5])  # then asked for other constants, and for the cached ones
        for constants in (other, k):
            first = starts if begin is None else begin
            ends = traj.interval_ends(planar_el_rhs_packed, constants, profile, 1.0, 1.0, begin)
            assert np.max(np.abs(ends - circle(EDGES[1:], first, constants[2]))) < 1e-12


@pytest.mark.parametrize("m", [3, 4])
def test_hermite_weights_reproduce_every_polynomial_of_degree_3m_minus_1(m):
    # values, first and second derivatives at the nodes 0 … m − 1 determine a polynomial of degree 3m − 1: the
    # weights give it back exactly (to rounding) anywhere on the stencil, and not one of degree 3m
    from ocp_elastica.reconstruction import _hermite_weights

    r = np.linspace(0.0, m - 1.0, 97)
    w = _hermite_weights(r, m)
    z = np.arange(m, dtype=float)
    for k in range(3 * m + 1):
        data = (z ** k, k * z ** max(k - 1, 0), k * (k - 1) * z ** max(k - 2, 0))
        error = np.max(np.abs(sum(w[i] @ data[i] for i in range(3)) - r ** k)) / max(1.0, (m - 1.0) ** k)
        assert error < 1e-14 if k < 3 * m else error > 1e-6, (k, error)


@pytest.mark.parametrize("intervals,d", [(10, 3), (8, 5), (32, 1)])
def test_dense_output_follows_the_exact_curve_between_the_chain_points(intervals, d):
    # a = 0: ϱ̂θ' = c, θ = θ0 + c∫dσ/ϱ̂ with the varying ϱ̂ = 1.5 + 0.5 sin(2πσ) (its derivative enters the second
    # derivatives of the states); the exact θ by Gauss–Legendre quadrature of 1/ϱ̂ (40 points per piece, exact to
    # rounding), the tangent angle the state checked. Degree-11 Hermite (degree 8 for d = 1: 3 chain points per
    # interval) between chain points h/(d + 1) apart, on meshes that resolve ϱ̂ (1/ϱ̂ is singular 0.28 off the real
    # axis: a stencil wider than that, d = 3 on an interval of 0.4, errs by 1e-8): within 1e-13 of the exact
    # curve, as the order-8 step from the nearest grid point on the left it replaces
    from ocp_elastica.equations import planar_el_rhs_packed
    from ocp_elastica.stiffness import Profile

    edges = uniform_mesh(intervals)
    mesh = Mesh(edges, scheme("legendre", d))
    profile, c = Profile("sinusoid", (0.5, 1.5, 0.0, 2 * np.pi)), 2.0  # ϱ = 0.5 sin(2πs) + 1.5, L = 1
    x, w = np.polynomial.legendre.leggauss(40)

    def theta(sigma):
        left = edges[np.clip(np.searchsorted(edges, sigma, side="right") - 1, 0, mesh.N - 1)]
        half = (sigma - left) / 2
        nodes = left[:, None] + half[:, None] * (x[None, :] + 1)
        return c * half * np.sum(w[None, :] / (0.5 * np.sin(2 * np.pi * nodes) + 1.5), axis=1)

    traj = Trajectory(mesh, np.zeros((3, mesh.N * (d + 1))), np.zeros(3), np.zeros((0, 0)), np.zeros(0),
                      np.zeros((3, mesh.N)))
    sigma = np.random.default_rng(5).uniform(0.0, 1.0, 301)
    values, slopes = traj.dense(sigma, planar_el_rhs_packed, np.array([0.0, 0.0, c]), profile, 1.0, 1.0)
    assert np.max(np.abs(values[0] - theta(sigma))) < 1e-13
    assert np.max(np.abs(slopes[0] - c / (0.5 * np.sin(2 * np.pi * sigma) + 1.5))) < 1e-13
