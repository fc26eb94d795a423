"""The transcriptions remembered per structure (ocp_elastica.transcription): a second Solver of the same structure in
one thread shares the first's NLP, derivatives and Newton set-up, and solves to bit-identical results; another mesh, a
changed baked-in constant, another thread or ``cache.clear_memory`` builds its own."""

import threading

import numpy as np
import pytest

from conftest import problem
from ocp_elastica import cache
from ocp_elastica.solve import Solver


@pytest.fixture(autouse=True)
def cold():
    cache.clear_memory()
    yield
    cache.clear_memory()


def _planar(**changes):
    settings = {"solver__mode": "stationary", "solver__intervals": 20, "solver__degree": 6, "solver__tol": 1e-5}
    return problem("paper_planar_3fold_k1", **{**settings, **changes})


def _w(solution) -> np.ndarray:
    c = solution.collocation
    return np.concatenate([np.ravel(c["nodes"]), np.ravel(c["end"]), np.ravel(c["constants"])])


def test_a_second_solver_of_the_same_structure_shares_the_build_and_solves_alike():
    first = Solver(_planar())
    second = Solver(_planar())
    assert second._own_nlp[0] is first._own_nlp[0]  # the same NLP graph and derivatives, not rebuilt
    assert second.newton is not first.newton and second.newton._g_and_jac is first.newton._g_and_jac
    a, b = first.solve(), second.solve()
    cache.clear_memory()
    rebuilt = Solver(_planar())
    assert rebuilt._own_nlp[0] is not first._own_nlp[0]
    c = rebuilt.solve()
    # the same graphs evaluated on the same start: the same iterates, bit for bit
    assert a.energy == b.energy == c.energy
    np.testing.assert_array_equal(_w(a), _w(b))
    np.testing.assert_array_equal(_w(a), _w(c))
    assert a.solver["method"] == "newton" and a.status == "solved"


def test_the_same_structure_on_another_mesh_is_transcribed_again():
    coarse = Solver(_planar())
    finer = Solver(_planar(solver__intervals=24))
    assert finer._own_nlp[0] is not coarse._own_nlp[0] and finer.layout.N == 24
    warm = finer.solve()
    cache.clear_memory()
    fresh = Solver(_planar(solver__intervals=24)).solve()
    assert len(warm.collocation["edges"]) == 25 and warm.energy == fresh.energy
    np.testing.assert_array_equal(_w(warm), _w(fresh))


def test_a_changed_baked_in_end_tangent_is_another_structure():
    # an open space curve's end tangent is baked into its end rows (the two directions orthogonal to it): a model
    # of another tangent must not get the first one's NLP. Each solution leaves along its own prescribed tangent
    for tangent in ([0.0, 0.0, 1.0], [0.0, 0.6, 0.8]):
        p = problem("rod3d_clamped_clamped", ends__end__tangent=tangent, solver__refine=False)
        sol = Solver(p).solve()
        assert sol.status == "solved", sol.message
        np.testing.assert_allclose(sol.tangent[-1], tangent, atol=1e-8)


def test_a_newton_solver_shares_no_kept_factorisation():
    p = problem("paper_3d_right_stationary")
    first = Solver(p)
    first.solve()
    again = first.solve(curve__length=p.length * 1.002)  # a warm re-solve keeps its full step's factorisation
    assert again.solver["newton_chord_steps"] >= 1 and first.newton._kept is not None
    second = Solver(p)
    assert second._own_nlp[0] is first._own_nlp[0]
    assert second.newton._kept is None
    second.solve()
    # its first re-solve refreshes the factorisation by one full step, as a first Solver's does
    resolved = second.solve(curve__length=p.length * 1.002)
    assert resolved.solver["newton_iterations"] - resolved.solver["newton_chord_steps"] == 1
    assert resolved.energy == pytest.approx(again.energy, rel=1e-12)


def test_another_thread_builds_its_own():
    mine = Solver(_planar())._own_nlp[0]
    out = []
    worker = threading.Thread(target=lambda: out.append(Solver(_planar())._own_nlp[0]))
    worker.start()
    worker.join()
    assert out[0] is not mine
    assert Solver(_planar())._own_nlp[0] is mine


def _planar_variants():
    """Planar problems of every kind of end rows, in both modes: the shipped ones and open ones with ends dropped."""
    from conftest import shipped

    names = shipped(2)
    out = [problem(n, solver__mode=mode) for n in names for mode in ("minimize", "stationary")]
    for mode in ("minimize", "stationary"):
        out.append(problem("pinned_pinned", solver__mode=mode, ends__end={"position": [0.5, 0.0], "tangent": [1.0, 0.0]}))
        out.append(problem("sinusoid_open_pinned_clamped", solver__mode=mode,  # another start angle, the same rows
                           ends__start={"position": [0.0, 0.0], "tangent": [1.0, 0.0]}))
        out.append(problem("sinusoid_open_pinned_clamped", solver__mode=mode, ends__end={"tangent": [1.0, 0.0]}))
    return out


def test_a_planar_fingerprint_names_one_graph():
    # the planar models are keyed by their fingerprint (mode, names of the end rows) instead of their serialised
    # graphs: equal fingerprints must mean equal graphs, over every kind of planar end conditions in both modes
    from ocp_elastica.transcription import _graphs

    graphs: dict[tuple, set] = {}
    for p in _planar_variants():
        model = Solver(p).model
        point, _, end_rows = _graphs(model)
        graphs.setdefault(model.fingerprint, set()).add(point.serialize() + end_rows.serialize())
    assert len(graphs) >= 6 and all(len(g) == 1 for g in graphs.values())
