"""The certificate's cvodes runs at an rtol tied to the requested tol (integrate.certificate_tolerance): its own
error — every figure it reports (field deviations, closure, each gap, μ drift) against the same certificate
integrated at rtol = atol = 1e-14 from the same inputs — must stay ≤ 1e-2·tol, on every shipped problem and for
every tol from 1e-4 to 1e-11."""

import math

import numpy as np
import pytest

import ocp_elastica as oe
from ocp_elastica import certificate as certificate_module, integrate
from ocp_elastica.curves import planar, spatial

from conftest import PROBLEMS, problem

TOLS = [10.0 ** -k for k in range(4, 12)]
SHIPPED = sorted(p.stem for p in PROBLEMS.glob("*.toml"))


def figures(cert) -> dict[str, float]:
    """Every figure of a certificate the verdict or a reader compares with tol."""
    out = {**cert.fields(), "closure": cert.closure, **{f"gaps.{k}": v for k, v in cert.gaps.items()}}
    if cert.mu_drift is not None:
        out["mu_drift"] = cert.mu_drift
    return out


def recorded_calls(monkeypatch, name: str) -> list[tuple]:
    """(certificate function, args) of every certificate of a solve of the shipped problem ``name``."""
    calls = []
    for module, fname, n in ((planar, "planar_certificate", 10), (spatial, "spatial_certificate", 12)):
        original = getattr(certificate_module, fname)

        def record(*args, _f=original, _n=n, **known):
            if len(args) == _n:  # a solve's certificate (rtol last), not one from the origin
                calls.append((_f, args[:-1], known))
            return _f(*args, **known)
        monkeypatch.setattr(module, fname, record)
    sol = oe.solve(problem(name))
    assert sol.status == "solved", sol.message
    return calls


def test_tolerance_is_tied_to_tol_and_clamped():
    assert integrate.certificate_tolerance(1e-2) == integrate.certificate_tolerance(1e-3) == 1e-9
    assert math.isclose(integrate.certificate_tolerance(1e-5), 3e-11)
    assert integrate.certificate_tolerance(1e-9) == integrate.certificate_tolerance(1e-11) == 1e-14
    assert integrate.certificate_tolerance(None) == integrate.RTOL == 1e-14
    assert integrate.integrator_text(1e-14) == integrate.INTEGRATOR == "cvodes (Adams), rtol = atol = 1e-14"


def test_json_says_which_rtol():
    sol = oe.solve(problem("paper_planar_3fold_k1", solver__tol=1e-6, solver__intervals=24, solver__refine=False))
    assert math.isclose(sol.certificate["rtol"], 3e-12)
    assert sol.certificate["integrator"] == "cvodes (Adams), rtol = atol = 3e-12"


@pytest.mark.parametrize("name", SHIPPED)
def test_certificate_own_error_below_a_hundredth_of_tol(monkeypatch, name):
    calls = recorded_calls(monkeypatch, name)
    f, args, known = calls[-1]  # the answer's certificate (with the ϱ and ϱ_ref its caller passed)
    exact = figures(f(*args, rtol=integrate.RTOL, **known))
    worst = {}
    for tol in TOLS:
        got = figures(f(*args, rtol=integrate.certificate_tolerance(tol), **known))
        assert got.keys() == exact.keys()
        error = max(abs(got[k] - exact[k]) for k in exact)
        worst[tol] = error / tol
        assert error <= 1e-2 * tol, (name, tol, {k: got[k] - exact[k] for k in exact})
    print(name, {f"{t:g}": f"{v:.1e}" for t, v in worst.items()})
    assert all(np.isfinite(list(exact.values())))
