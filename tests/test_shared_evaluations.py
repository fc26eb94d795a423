"""Per-solve costs cut in issue 10, each against what it replaces: the certificate given ϱ at its
grid and ϱ_ref by the fields (instead of evaluating them again), the positivity check of ϱ decided by a constant's
or sinusoid's parameters (instead of 4001 points), 3-D μ at the first sample by the mapped point Function
(instead of DM arithmetic)."""

import dataclasses
import math

import numpy as np
import pytest

import ocp_elastica as oe
from conftest import problem
from ocp_elastica import certificate, equations as eq, problem as problem_module
from ocp_elastica.curves import planar, spatial
from ocp_elastica.stiffness import reference_stiffness


def _figures(cert) -> dict:
    return {**cert.fields(), "closure": cert.closure, "deviation": cert.deviation, **cert.gaps}


@pytest.mark.parametrize("name, module, fname", [
    ("paper_planar_3fold_k1", planar, "planar_certificate"),  # closed
    ("pinned_pinned", planar, "planar_certificate"),  # free tangents: ϱ_ref scales the moment gaps
    ("paper_3d_right_stationary", spatial, "spatial_certificate")])
def test_the_certificate_with_the_fields_stiffness_is_the_one_computing_its_own(name, module, fname, monkeypatch):
    # the fields hand the certificate ϱ at its grid and the solver's ϱ_ref; computed by the certificate itself
    # from the same profile and grid they are the same numbers, so every figure is the same to the bit
    calls = []
    original = getattr(certificate, fname)

    def record(*args, **known):
        calls.append((args, known))
        return original(*args, **known)

    monkeypatch.setattr(module, fname, record)
    oe.solve(problem(name))
    args, known = calls[-1]
    assert set(known) - {"ends_turning"} == {"rho", "rho_ref"}  # the imposed turning: open planar curves
    pr, profile, s = args[0], args[1], args[4]
    assert np.array_equal(known["rho"], profile.evaluate(s)[0])
    assert known["rho_ref"] == reference_stiffness(profile, pr.length)
    turning = {key: value for key, value in known.items() if key == "ends_turning"}
    given, own = original(*args, **known), original(*args, **turning)
    assert _figures(given) == _figures(own)
    assert all(math.isfinite(v) for v in _figures(own).values())


def _sinusoid(offset: float, amplitude: float, wavenumber: float = 1.0, phase: float = 0.0):
    base = problem("paper_planar_3fold_k1")
    return dataclasses.replace(base, stiffness=type(base.stiffness)(
        {"profile": "sinusoid", "offset": offset, "amplitude": amplitude, "phase": phase, "wavenumber": wavenumber}))


def _grid_passes(pr) -> bool:
    try:
        problem_module._check_stiffness_on_grid(problem_module._Checker(pr.source, None), pr)
    except oe.ProblemError:
        return False
    return True


@pytest.mark.parametrize("offset, amplitude", [
    (1.5, 1.0), (1.5, -1.0), (1.0, 0.0), (1e-50, 0.0), (2e-50, 1e-50), (1e50, 0.0), (5e49, 5e49), (3.0, 2.9999999),
    (1.0, 1.0), (0.5, 1.0), (0.0, 0.0), (1e-50, 1e-51), (1e50, 1e49), (-1.0, 0.5)])
def test_a_sinusoid_bounded_by_its_parameters_passes_the_grid_check(offset, amplitude):
    # the shortcut is sufficient, never more permissive than the 4001-point check (the truth it replaces); where
    # it does not decide, the grid check runs as before (its errors: tests/test_cli.py)
    pr = _sinusoid(offset, amplitude, wavenumber=3.7, phase=0.3)
    bounded = problem_module._bounded_by_parameters(pr.stiffness)
    assert bounded == (offset - abs(amplitude) >= 1e-50 and offset + abs(amplitude) <= 1e50)
    if bounded:
        assert _grid_passes(pr)
    if offset - abs(amplitude) < 0:
        assert not bounded and not _grid_passes(pr)


def test_a_constant_is_bounded_and_a_table_is_not():
    base = problem("pinned_pinned")
    assert base.stiffness["profile"] == "constant" and problem_module._bounded_by_parameters(base.stiffness)
    assert _grid_passes(base)
    table = problem("pinned_pinned", stiffness={"profile": "table", "s": list(np.linspace(0.0, base.length, 4)),
                                                "values": [1.0, 2.0, 1.5, 1.0]})
    assert not problem_module._bounded_by_parameters(table.stiffness)


def test_a_replaced_sinusoid_raises_the_grid_checks_error():
    # a re-solve's Problem.replace of the amplitude past the offset: the same error a whole validation gives
    base = problem("paper_planar_3fold_k1")
    with pytest.raises(oe.ProblemError) as local:
        base.replace(stiffness__amplitude=2.0)
    with pytest.raises(oe.ProblemError) as whole:
        base.replace(stiffness__amplitude=2.0, solver__tol=base.solver["tol"])
    assert str(local.value) == str(whole.value) and "must be positive and finite" in str(local.value)


def test_the_3d_mu_is_the_dm_arithmetics():
    # μ = ⟨a×γ(0) + b, T(0)⟩ by the mapped SX point Function: the same operations as on DM, so the same bits
    sol = oe.solve(problem("paper_3d_right_stationary"))
    m = sol.multipliers
    dm = float(eq.spatial_mu(np.asarray(sol.position[0]), np.asarray(sol.tangent[0]), np.asarray(m["a"]),
                             np.asarray(m["b"])))
    assert m["mu"] == dm and abs(dm) > 1e-3
    rng = np.random.default_rng(3)
    for _ in range(200):
        g, t, a, b = (rng.standard_normal(3) * 10.0 ** rng.uniform(-3, 3) for _ in range(4))
        assert float(eq.pointwise(eq.spatial_mu, g[None], t[None], a[None], b[None])[0, 0]) == float(
            eq.spatial_mu(g, t, a, b))
