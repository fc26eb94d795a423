"""The cheaper fields of a solve (issue 10) give the same bits as the computation they replace: the chain's
order-8 step without the energy quadratures (ocp_elastica/reconstruction.py, _state_step_function) against the
full step Function of the estimate, for every kind of stiffness input (an analytic profile's parameters, a
table's ϱ̂ at the substeps) and both right-hand sides."""

import numpy as np
import pytest

from ocp_elastica import equations as eq
from ocp_elastica.reconstruction import DENSE_STEPS, _steps, advanced
from ocp_elastica.stiffness import Profile, make_profile

PROFILES = {
    "constant": Profile("constant", (1.3,)),
    "sinusoid": Profile("sinusoid", (0.3, 1.0, 0.2, 2.0)),
    "table": make_profile({"profile": "table", "s": [0.0, 0.5, 1.2, 2.0], "values": [1.0, 1.4, 0.8, 1.1]}, False),
}
RHS = {"planar": (eq.planar_el_rhs_packed, 3, 3), "spatial": (eq.spatial_el_rhs_packed, 9, 6)}


@pytest.mark.parametrize("kind", sorted(PROFILES))
@pytest.mark.parametrize("dimension", sorted(RHS))
def test_state_step_is_the_full_step_to_the_bit(kind, dimension):
    rhs, nx, nk = RHS[dimension]
    rng = np.random.default_rng(7)
    n = 23
    x = rng.normal(size=(nx, n))
    left = np.sort(rng.uniform(0.0, 0.9, n))
    H = rng.uniform(0.01, 0.1, n)
    constants = rng.normal(size=nk)
    length, scale = 2.0, 1.1
    values, slopes = advanced(x, left, H, rhs, constants, PROFILES[kind], length, scale)
    full, full_slopes, _, _ = _steps(x, left, H, rhs, constants, PROFILES[kind], length, scale, 1, DENSE_STEPS)
    # the same floating-point operations on the states: equal bits, not merely close
    assert np.array_equal(values, full) and np.array_equal(slopes, full_slopes)
    assert np.max(np.abs(values - x)) > 1e-3  # a real step, not the identity
