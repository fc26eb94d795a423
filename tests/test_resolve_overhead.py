"""A re-solve's Python work around its CasADi evaluations (branch resolve13, issue 10), each cut checked against
what it replaces: the same numbers, to the bit, from the path it shortcuts."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import problem
from ocp_elastica import assembly
from ocp_elastica.solution import Samples
from ocp_elastica.solve import Solver


def test_the_assembly_hands_the_solution_read_only_samples_it_keeps_as_they_are(monkeypatch):
    handed = {}
    original = assembly.Solution

    def record(**fields):
        handed.update(fields)
        return original(**fields)

    monkeypatch.setattr(assembly, "Solution", record)
    solver = Solver(problem("pinned_pinned"))
    solver.solve()
    sol = solver.solve(ends__end__position=[0.52, 0.0])
    names = ("s", "position", "tangent", "curvature", "stiffness")
    for name in names:  # already the Solution's read-only lists, rows too: kept as the very objects handed in
        assert type(handed[name]) is Samples and getattr(sol, name) is handed[name]
    assert all(type(row) is Samples for row in handed["position"]) and len(handed["position"][0]) == 2
    nodes = handed["collocation"]["nodes"]
    assert type(nodes) is Samples and all(type(row) is Samples for row in nodes)
    assert sol.collocation["nodes"] is nodes
    # the same numbers as the arrays they come from, and the same JSON as plain lists give
    assert np.array_equal(np.asarray(sol.position), np.asarray(handed["position"], dtype=float))
    plain = json.loads(sol.to_json())
    assert plain["position"] == [list(row) for row in sol.position]
    assert plain["collocation"]["nodes"] == np.asarray(solver.trajectory.X).tolist()
    # a non-finite number is still written as null (a plain list: the Solution's freeze wraps it)
    assert assembly._clean([[1.0, float("nan")]]) == [[1.0, None]]


def test_the_cached_hermite_stencil_holds_the_gather_and_the_spacing_scaled_weights():
    # the dense output's per-sample work (which chain points, the weights with the point spacing in them) is
    # cached with the mesh and the samples, so a re-solve's Hermite step is three gathers and sums; checked against
    # the stencil rebuilt here from its definition: the HERMITE_POINTS chain points of σ's interval nearest to it
    from ocp_elastica import reconstruction as rec

    rng = np.random.default_rng(3)
    edges = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 1.0, 9)), [1.0]])
    sigma = np.concatenate([rng.uniform(0.0, 1.0, 57), edges])
    points, nx = 6, 3
    flat, (w0, w1, w2) = rec._hermite_stencil(edges.tobytes(), points, sigma.tobytes())
    m = rec.HERMITE_POINTS
    k = np.clip(np.searchsorted(edges, sigma, side="right") - 1, 0, len(edges) - 2)
    u = (sigma - edges[k]) / np.diff(edges)[k] * (points - 1)
    j = np.clip(np.floor(u).astype(int) - (m // 2 - 1), 0, points - m)
    assert np.array_equal(flat // points, np.repeat(k[:, None], m, axis=1))
    assert np.array_equal(flat % points, j[:, None] + np.arange(m))
    weights = rec._hermite_weights(u - j, m)
    spacing = (np.diff(edges)[k] / (points - 1))[:, None]
    assert np.array_equal(w0, weights[0]) and np.array_equal(w1, weights[1] * spacing)
    assert np.array_equal(w2, weights[2] * spacing ** 2)
    # the Hermite polynomial of a cubic chain reproduces it (degree 11 ≥ 3) at every σ, from the cached stencil
    grid = edges[:-1, None] + np.diff(edges)[:, None] * np.linspace(0.0, 1.0, points)[None, :]
    c = rng.standard_normal((nx, 4))
    values = np.stack([np.polyval(ci[::-1], grid) for ci in c])
    slopes = np.stack([np.polyval(np.polyder(ci[::-1]), grid) for ci in c])
    curvatures = np.stack([np.polyval(np.polyder(ci[::-1], 2), grid) for ci in c])
    exact = np.stack([np.polyval(ci[::-1], sigma) for ci in c])
    assert np.allclose(rec.hermite(edges, values, slopes, curvatures, sigma), exact, rtol=0, atol=1e-12)
    assert np.array_equal(rec.hermite(edges, values, slopes, curvatures, sigma),
                          rec.hermite(edges, values, slopes, curvatures, sigma, cache=False))


@pytest.mark.parametrize("value", [1.0, 0.7310000001, 3.0e5])
def test_a_constant_stiffness_is_evaluated_on_the_array_as_the_mapped_function_does(value, monkeypatch):
    from ocp_elastica import stiffness
    from ocp_elastica.equations import batch

    profile = stiffness.Profile("constant", (value,))
    s = np.concatenate([np.linspace(0.0, 7.5, 401), [1e-300, 1e300]])
    mapped = [r.ravel() for r in batch(profile.function, s.size, (1,))(s, np.asarray(profile.params))]
    monkeypatch.setattr(stiffness, "batch", lambda *a, **k: pytest.fail("a constant ϱ evaluated through CasADi"))
    rho, drho = profile.evaluate(s)
    assert np.array_equal(rho, mapped[0]) and np.array_equal(drho, mapped[1]) and not np.any(drho)
    grid = np.zeros((2, 3))  # the shape of s, a scalar's too
    assert profile.evaluate(grid)[0].shape == profile.evaluate(grid)[1].shape == (2, 3)
    assert np.shape(profile.evaluate(2.0)[0]) == np.shape(profile.evaluate(2.0)[1]) == ()


def test_the_reported_energy_evaluates_the_energy_quadratures_alone_to_the_same_bits():
    # the energy of every solve (cold and re-solve) by a map of the interval's energy quadrature only, not of the
    # whole interval Function (defects, end state, path rows); the same SX nodes, so the NLP objective — the
    # whole map's cost sum in minimize mode — is the same number to the bit, at the solution and off it
    import casadi as ca

    solver = Solver(problem("pinned_pinned"))
    sol = solver.solve()
    F = solver.energy_function
    calls = [F.instruction_MX(k).which_function().name() for k in range(F.n_instructions())
             if F.instruction_MX(k).is_call()]
    assert calls == [f"map{solver.layout.N}_energy_interval"]
    nlp = solver._own_nlp[0]
    objective = ca.Function("f", [nlp["x"], nlp["p"]], [nlp["f"]])
    p = np.concatenate([solver.rho_points, solver.model.boundary_params])
    rng = np.random.default_rng(5)
    for w in (solver._warm, solver._warm * (1 + 1e-3 * rng.standard_normal(solver._warm.size))):
        assert float(F(w, p)) == float(objective(w, p))
    assert sol.energy == float(F(solver._warm, p)) * solver.scale.energy
