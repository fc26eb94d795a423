"""The certificate checks the turning that an open planar curve's two prescribed tangents impose (the branch of
θ(L) − θ(0), which the summary's "end turning" line reports): the end tangents alone cannot tell the curve from one
with a loop more. Truth: the turning of the reported tangent samples (their angle unwrapped) and the branch the
file prescribes."""

import math

import numpy as np
import pytest

import ocp_elastica as oe
from ocp_elastica.certificate import planar_certificate
from ocp_elastica.stiffness import make_profile
from conftest import problem


def sample_turning(sol: oe.Solution) -> float:
    """(θ(L) − θ(0))/2π of the reported tangent samples, the angle unwrapped along them."""
    t = np.asarray(sol.tangent)
    theta = np.unwrap(np.arctan2(t[:, 1], t[:, 0]))
    return float(theta[-1] - theta[0]) / (2 * math.pi)


@pytest.mark.parametrize("turning", [0, 1])
def test_the_imposed_end_turning_is_certified(turning):
    sol = oe.solve(problem("clamped_gaussian_bump", ends__end__turning=turning))
    assert sol.status == "solved" and sol.ends_turning == turning
    assert abs(sample_turning(sol) - turning) < 1e-9          # a loop more for turning 1
    assert sol.certificate["gaps"]["end.turning"] <= 1e-9     # the re-integrated curve turns as imposed


def test_a_curve_off_the_imposed_branch_fails_its_certificate():
    """The same curve, certified against a branch a turn away: the gap is that turn; the tangents still agree."""
    p = problem("clamped_gaussian_bump")
    sol = oe.solve(p)
    s = np.asarray(sol.s)
    t = np.asarray(sol.tangent)
    a, c = np.asarray(sol.multipliers["a"]), float(sol.multipliers["c"])
    cert = planar_certificate(p, make_profile(p.stiffness, p.closed), a, c, s, np.arctan2(t[:, 1], t[:, 0]),
                              np.asarray(sol.position), ends_turning=1.0)
    assert abs(cert.gaps["end.turning"] - 1.0) < 1e-9 and cert.gaps["end.tangent"] < 1e-9
    assert cert.closure > 0.99  # far above any tol
