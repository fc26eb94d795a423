"""The cheaper fields of a solve (issue 10) give the same bits as the computation they replace: the chain of
order-8 steps through the certificate grid and on to the right edges in one mapped evaluation
(ocp_elastica/reconstruction.py, chained: the step Function without its energy quadratures, every step of every
interval in one call) against the former road, one full step Function (the estimate's, energy and correction
included) per step called from Python, for every kind of stiffness input (an analytic profile's parameters, a
table's ϱ̂ at the substeps) and both right-hand sides; and the trajectory's cached chain against a fresh one."""

import numpy as np
import pytest

from ocp_elastica import equations as eq
from ocp_elastica.collocation import scheme
from ocp_elastica.mesh import Mesh
from ocp_elastica.reconstruction import DENSE_STEPS, _rhs_function, _steps, chained
from ocp_elastica.stiffness import Profile, make_profile
from ocp_elastica.trajectory import Trajectory

PROFILES = {
    "constant": Profile("constant", (1.3,)),
    "sinusoid": Profile("sinusoid", (0.3, 1.0, 0.2, 2.0)),
    "table": make_profile({"profile": "table", "s": [0.0, 0.5, 1.2, 2.0], "values": [1.0, 1.4, 0.8, 1.1]}, False),
}
RHS = {"planar": (eq.planar_el_rhs_packed, 3, 3), "spatial": (eq.spatial_el_rhs_packed, 9, 6)}
EDGES = np.array([0.0, 0.07, 0.2, 0.26, 0.5, 0.61, 0.8, 1.0])


def one_step_at_a_time(edges, starts, fractions, rhs, constants, profile, length, scale):
    """The chain as it was computed before: the start slope, then every step by the full step Function (energy
    quadratures and correction included) from Python, the right edge last."""
    left, h = edges[:-1], np.diff(edges)
    rho = profile.evaluate(length * left)[0] / scale
    slope = eq.batch(_rhs_function(rhs, starts.shape[0], len(constants), False), len(left), (2,))(
        starts.T, rho, constants)[0].T
    values, slopes = [starts], [slope]
    through = np.append(fractions, 1.0)
    for j in range(1, len(through)):
        x, dx, _, _ = _steps(values[-1], left + through[j - 1] * h, (through[j] - through[j - 1]) * h, rhs,
                             constants, profile, length, scale, 1, DENSE_STEPS)
        values.append(x)
        slopes.append(dx)
    return np.stack(values, axis=2), np.stack(slopes, axis=2)


@pytest.mark.parametrize("kind", sorted(PROFILES))
@pytest.mark.parametrize("dimension", sorted(RHS))
def test_chain_in_one_call_is_the_step_by_step_chain_to_the_bit(kind, dimension):
    rhs, nx, nk = RHS[dimension]
    rng = np.random.default_rng(7)
    starts = rng.normal(size=(nx, len(EDGES) - 1))
    constants = rng.normal(size=nk)
    fractions = np.linspace(0.0, 1.0, 6)[:-1]  # the certificate grid of degree 4
    args = (EDGES, starts, fractions, rhs, constants, PROFILES[kind], 2.0, 1.1)
    values, slopes = chained(*args)
    old_values, old_slopes = one_step_at_a_time(*args)
    assert values.shape == (nx, len(EDGES) - 1, len(fractions) + 1)
    # the same floating-point operations on the states: equal bits, not merely close
    assert np.array_equal(values, old_values) and np.array_equal(slopes, old_slopes)
    assert np.min(np.max(np.abs(np.diff(values, axis=2)), axis=0)) > 1e-3  # every step a real one, not the identity


def test_cached_chain_is_the_fresh_chain_of_its_own_arguments():
    # the trajectory's chain (kept for the certificate, the dense output and the estimate's left limits) is
    # recomputed whenever one of its arguments changes: each answer equals a fresh trajectory's
    rhs, profile = eq.planar_el_rhs_packed, PROFILES["sinusoid"]
    mesh = Mesh(EDGES, scheme("legendre", 3))
    starts = np.random.default_rng(5).uniform(-1, 1, (3, mesh.N))
    X = np.repeat(starts, 4, axis=1)

    def fresh():
        return Trajectory(mesh, X, np.zeros(3), np.zeros((0, 0)), np.zeros(0), np.zeros((3, mesh.N)))

    kept, k = fresh(), np.array([0.2, -0.1, 1.5])
    for constants, length, scale in ((k, 1.0, 1.0), (k, 1.2, 1.0), (k, 1.2, 0.9), (k + 0.1, 1.2, 0.9), (k, 1.0, 1.0)):
        for ask in ("certificate_states", "interval_ends"):
            got = getattr(kept, ask)(rhs, constants, profile, length, scale)
            want = getattr(fresh(), ask)(rhs, constants, profile, length, scale)
            for g, w in zip(got if isinstance(got, tuple) else (got,), want if isinstance(want, tuple) else (want,)):
                assert np.array_equal(g, w), (ask, length, scale)
