"""What makes a re-solve (``Solver.solve(**changes)``) cheaper than a cold solve, each against an independent
computation: the KKT re-solve's Anderson-accelerated chord steps from the extrapolated last solutions (the same
minimiser as plain chord steps and the exact elastica, in fewer steps), the re-solve's quadratic predictor, the
certificate's integrator reused for a scaled grid (the states of a freshly built one), and ``Problem.replace``
re-validating only the stiffness and end tables (the problem and the errors of a whole validation)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import ocp_elastica as oe
from ocp_elastica import equations as eq, integrate as integration, kkt, problem as problem_module
from ocp_elastica.problem import ProblemError
from ocp_elastica.solve import Solver
from ocp_elastica.stiffness import Profile, make_profile

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"


def _problem(name: str) -> oe.Problem:
    return oe.load_problem(PROBLEMS / f"{name}.toml")


def _sweep(monkeypatch, memory: int, predict: bool) -> list:
    """pinned–pinned re-solves at end positions 0.51 … 0.55 (a sweep's steps along a line), with Anderson memory
    ``memory`` and the prediction (secant, then quadratic) on or off: the solutions."""
    monkeypatch.setattr(kkt, "ANDERSON_MEMORY", memory)
    solver = Solver(_problem("pinned_pinned"))
    solver.solve()
    if not predict:
        monkeypatch.setattr(solver, "_prediction", lambda p: None)
    return [solver.solve(ends__end__position=[0.5 + 0.01 * i, 0.0]) for i in range(1, 6)]


def test_accelerated_predicted_kkt_re_solves_take_fewer_chord_steps_to_the_same_minimiser(monkeypatch):
    # both iterations stop at max |F| ≤ 1e-1 × Ipopt's tolerance (1e-13 here) or where a step stops contracting
    # (rounding); the energy is first order in the residual (ΔB ≈ λ·Δg, |λ| up to 48), so they agree to a few
    # 1e-13: measured against the exact elastica (NOTES.md) plain ≤ 2.1e-14, accelerated and predicted ≤ 2.7e-14
    # relative (2.1e-13 with the secant only), asserted 1e-12 (as tests/test_kkt.py's exact re-solves). Chord
    # steps after the first re-solve (which factorises): plain 6–8 each, accelerated from the prediction 4 each
    # (measured); asserted: every re-solve at most the plain one's less 2
    from test_kkt import _elastica_energy

    memory = kkt.ANDERSON_MEMORY
    plain = _sweep(monkeypatch, 0, False)
    fast = _sweep(monkeypatch, memory, True)
    for i, (a, b) in enumerate(zip(plain, fast)):
        assert a.solver["method"] == b.solver["method"] == "kkt-newton" and a.status == b.status == "solved"
        exact = _elastica_energy(0.51 + 0.01 * i)
        assert abs(a.energy - exact) <= 1e-12 * exact and abs(b.energy - exact) <= 1e-12 * exact
    for a, b in zip(plain[1:], fast[1:]):
        assert b.solver["newton_chord_steps"] == b.solver["newton_iterations"]
        assert b.solver["newton_iterations"] <= a.solver["newton_iterations"] - 2


def test_the_prediction_of_w_and_lambda_is_of_higher_order_in_the_step():
    # KKT residual max |F| at the last minimiser (w₃, λ₃) is first order in the step of the end position (0.01),
    # the quadratic prediction through the last three third order: measured 1.0e-2 against 8.6e-8; asserted
    # ≥ 100× smaller. A prediction of w alone (λ₃ kept) stays first order in the multipliers: 4.2e-4 (asserted
    # ≥ 10× above)
    solver = Solver(_problem("pinned_pinned"))
    solver.solve()
    for gap in (0.51, 0.52):
        solver.solve(ends__end__position=[gap, 0.0])
    solver._reparametrise(solver.problem.replace(ends__end__position=[0.53, 0.0]))
    p = np.concatenate([solver.rho_points, solver.model.boundary_params])
    newton = solver._kkt
    w, lam = solver._prediction(p)

    def worst(w_, lam_):
        return float(np.max(np.abs(newton.residual(w_, lam_[:newton.n_eq], p)[0])))

    last = worst(solver._warm, solver._warm_lam)
    assert worst(w, lam) <= 1e-2 * last
    assert worst(w, solver._warm_lam) >= 10 * worst(w, lam)


def test_a_scaled_grid_reuses_the_integrator_and_gives_a_fresh_integrators_states():
    # the planar Euler–Lagrange ODE with a sinusoidal ϱ on s ∈ [0, 10] and on 1.03 times that grid: the second
    # call builds no integrator (the first one's, time-scaled by c = 1.03) and its states equal those of an
    # integrator built for the scaled grid itself, both at rtol = atol = 1e-14, to their integration error (another
    # step sequence): measured 4.6e-13 (|x| up to 6.6 on s ∈ [0, 10.3]), asserted 5e-12
    profile = make_profile({"profile": "sinusoid", "amplitude": 0.5, "offset": 1.5, "phase": 0.2,
                            "wavenumber": 2.0}, False)
    constants, x0 = np.array([0.3, -0.2, 0.4]), np.array([0.1, 0.0, 0.0])
    grid = np.linspace(0.0, 10.0, 13)
    integration.integrate(eq.planar_el_rhs_packed, 3, profile, constants, x0, grid)
    built = list(integration._shared)
    with integration.rescaling():  # as in a Solver's re-solve
        got = integration.integrate(eq.planar_el_rhs_packed, 3, profile, constants, x0, 1.03 * grid)
    assert integration._shared[0][2] is built[0][2] and len(integration._shared) == len(built)
    fresh = integration._integrator(eq.planar_el_rhs_packed, 3, 3, profile, tuple(1.03 * grid), integration.RTOL,
                                    integration.ATOL)
    want = np.asarray(fresh(x0=x0, p=constants)["xf"]).T
    assert np.max(np.abs(got[1:] - want)) <= 5e-12
    # the same grid again (c = 1) gives the first call's states bit for bit; a grid 20 % longer builds its own
    assert np.array_equal(integration.integrate(eq.planar_el_rhs_packed, 3, profile, constants, x0, grid),
                          integration.integrate(eq.planar_el_rhs_packed, 3, profile, constants, x0, grid))
    with integration.rescaling():
        integration.integrate(eq.planar_el_rhs_packed, 3, profile, constants, x0, 1.2 * grid)
    assert integration._shared[0][2] is not built[0][2]


def test_outside_a_re_solve_a_scaled_grid_builds_its_own_integrator():
    # a cold solve's certificate must not depend on what the process integrated before: outside rescaling() the
    # 1.03 times longer grid is not integrated by the first grid's integrator, and its states are bit for bit
    # those of an integrator built for it in a process that integrated nothing before (a fresh one)
    profile = make_profile({"profile": "sinusoid", "amplitude": 0.5, "offset": 1.5, "phase": 0.3,
                            "wavenumber": 2.0}, False)
    constants, x0 = np.array([0.3, -0.2, 0.4]), np.array([0.1, 0.0, 0.0])
    grid = np.linspace(0.0, 9.0, 11)  # a grid of its own: no other test's integrator
    integration.integrate(eq.planar_el_rhs_packed, 3, profile, constants, x0, grid)
    first = integration._shared[0][2]
    got = integration.integrate(eq.planar_el_rhs_packed, 3, profile, constants, x0, 1.03 * grid)
    assert integration._shared[0][2] is not first
    fresh = integration._integrator(eq.planar_el_rhs_packed, 3, 3, Profile("sinusoid", (0.0,) * 4),
                                    tuple(1.03 * grid), integration.RTOL, integration.ATOL, 4, scaled=True)
    want = np.asarray(fresh(x0=x0, p=np.concatenate([constants, profile.params, [1.0]]))["xf"]).T
    assert np.array_equal(got[1:], want)
    with integration.rescaling(False):  # an explicit "no" inside a re-solve's scope acts as outside
        with integration.rescaling():
            pass
        integration.integrate(eq.planar_el_rhs_packed, 3, profile, constants, x0, 1.05 * grid)
    assert len({id(F) for key, base, F in integration._shared[:3]}) == 3


def _whole(problem: oe.Problem, monkeypatch, **changes):
    """``problem`` with ``changes`` by a whole validation: :meth:`Problem.replace` with no table re-validated on its
    own (as it does for changes outside the stiffness and end tables)."""
    with monkeypatch.context() as patch:
        patch.setattr(problem_module, "LOCAL_SECTIONS", frozenset())
        return problem.replace(**changes)


CHANGES = [{"ends__end__position": [0.53, 0.0]}, {"ends__end__position": [5.0, 0.0]}, {"ends__end__position": [0.5]},
           {"ends__end__position": None}, {"ends__end__tangent": [0.0, 2.0]}, {"ends__end": {"position": [0.1, 0.0]}},
           {"ends__start__normal": [0.0, 0.0, 1.0]}, {"ends__end__turning": 0.5}, {"stiffness__amplitude": 1.03},
           {"stiffness__amplitude": 5.0}, {"stiffness__amplitude": "x"}, {"stiffness__foo": 1},
           {"stiffness__offset": -3.0}, {"stiffness__wavenumber": 1e30},
           {"stiffness": {"profile": "constant", "value": 2.0}},
           {"stiffness__amplitude": 1.02, "ends__end__position": [0.4, 0.1]}]


@pytest.mark.parametrize("name", ["pinned_pinned", "paper_planar_3fold_k1", "paper_3d_right_stationary",
                                  "clamped_gaussian_bump"])
def test_replace_of_stiffness_and_ends_equals_a_whole_validation(name, monkeypatch):
    problem = _problem(name)
    outcomes = set()
    for changes in CHANGES:
        try:
            want = _whole(problem, monkeypatch, **changes)
        except ProblemError as exc:
            with pytest.raises(ProblemError) as got:
                problem.replace(**changes)
            assert (str(got.value), got.value.field, got.value.line) == (str(exc), exc.field, exc.line)
            outcomes.add("error")
            continue
        assert problem.replace(**changes) == want
        outcomes.add("valid")
    assert outcomes == {"error", "valid"}


def test_three_solves_on_a_line_predict_the_next_to_third_order():
    # the 3-D "right" curve at L(1 + kδ), k = 0, 1, 2 (δ = 5e-4): the quadratic through the three predicts the
    # solution at k = 3 with an error O(δ³), the secant of the last two O(δ²): max |g| at the start measured
    # 9.7e-6 against 2.1e-4 (the last solution's 6.4e-3); asserted ≥ 5× below the secant's. With the oldest solve
    # off the line (another holonomy) the prediction is the secant again
    problem = _problem("paper_3d_right_stationary")
    L, delta = problem.length, 5e-4
    solver = Solver(problem)
    solver.solve()
    for k in (1, 2):
        solver.solve(curve__length=L * (1 + k * delta))
    (w1, _, _), (w2, _, _), (w3, _, _) = solver._converged
    solver._reparametrise(solver.problem.replace(curve__length=L * (1 + 3 * delta)))
    p = np.concatenate([solver.rho_points, solver.model.boundary_params])
    weights = solver._weights(p)
    assert weights.shape == (3,) and abs(weights.sum() - 1.0) <= 1e-12
    quadratic = solver._prediction(p)[0]
    secant = w3 + (w3 - w2)
    residual = solver.newton.residual
    assert residual(quadratic, p) <= 0.2 * residual(secant, p) <= 0.2 * residual(w3, p)
    assert np.array_equal(solver._predicted(p), quadratic)
    solver._converged[0] = (w1, solver._converged[0][1] + 1.0, solver._converged[0][2])  # the oldest off the line
    assert solver._weights(p).shape == (2,)


def test_a_re_solve_at_a_new_length_reuses_the_certificates_integrator_and_a_cold_solve_does_not():
    problem = _problem("paper_planar_3fold_k1")
    solver = Solver(problem)
    solver.solve()
    kept = {id(F) for _, _, F in integration._shared}
    again = solver.solve(curve__length=problem.length * 1.01)
    assert again.status == "solved" and {id(F) for _, _, F in integration._shared} == kept
    cold = oe.solve(problem.replace(curve__length=problem.length * 1.02, solver__refine=False))
    assert cold.status == "solved" and {id(F) for _, _, F in integration._shared} != kept


def test_a_factorisation_kept_across_re_solves_solves_its_chord_steps_by_explicit_inverses(monkeypatch):
    # pinned–pinned 0.51 … 0.55: the first re-solve factorises and keeps it, the later ones carry it (explicit
    # inverses, kkt.densify) — against the same sweep with block solves only (DENSE_LIMIT 0). The chord solves
    # differ by rounding (2–3e-16 relative, tests/test_kkt.py), so the iterations end at the same minimiser:
    # energies measured equal to ≤ 6e-15 relative, asserted 1e-13 (both ≤ 1e-12 from the exact elastica, as above)
    from test_kkt import _elastica_energy

    dense = _sweep(monkeypatch, kkt.ANDERSON_MEMORY, True)
    solver = Solver(_problem("pinned_pinned"))
    solver.solve()
    for i in range(1, 4):
        solver.solve(ends__end__position=[0.5 + 0.01 * i, 0.0])
    assert solver._kkt._kept.dense
    monkeypatch.setattr(kkt, "DENSE_LIMIT", 0)
    blocks = _sweep(monkeypatch, kkt.ANDERSON_MEMORY, True)
    for i, (a, b) in enumerate(zip(dense, blocks)):
        assert a.solver["method"] == b.solver["method"] == "kkt-newton" and a.status == b.status == "solved"
        assert abs(a.energy - b.energy) <= 1e-13 * abs(b.energy)
        assert abs(a.energy - _elastica_energy(0.51 + 0.01 * i)) <= 1e-12 * a.energy


def _counted_sweep(monkeypatch, polish: float) -> list:
    """The pinned–pinned sweep of :func:`_sweep` (accelerated, predicted) stopping its chord steps at max |F| ≤
    ``polish`` × Ipopt's tolerance: (solution, residual evaluations of the KKT system) of each re-solve after the
    first."""
    monkeypatch.setattr(kkt, "POLISH", polish)
    solver = Solver(_problem("pinned_pinned"))
    solver.solve()
    solver.solve(ends__end__position=[0.51, 0.0])
    newton, count = solver._kkt, [0]
    residual = newton._residual

    def counted(*args):
        count[0] += 1
        return residual(*args)

    monkeypatch.setattr(newton, "_residual", counted)
    out = []
    for i in range(2, 6):
        count[0] = 0
        out.append((solver.solve(ends__end__position=[0.5 + 0.01 * i, 0.0]), count[0]))
    return out


def test_the_chord_steps_stop_at_the_residuals_rounding_floor_without_a_failed_step(monkeypatch):
    # at Ipopt's tolerance 1e-12 the KKT residual's floor is 1.1–1.8e-14 here: stopping at ≤ 1e-2 × tol (1e-14)
    # every re-solve tried one more chord step, which failed to contract and was thrown away; at ≤ 1e-1 × tol
    # (kkt.POLISH) it stops at that same point: the same solutions bit for bit, one residual evaluation fewer
    # (each re-solve: the prediction and one per chord step; the last solution's only when the prediction fails)
    polish = kkt.POLISH
    before, after = _counted_sweep(monkeypatch, 1e-2), _counted_sweep(monkeypatch, polish)
    for (a, n_a), (b, n_b) in zip(before, after):
        assert b.solver["method"] == "kkt-newton" and b.status == "solved"
        assert a.energy == b.energy and a.collocation["nodes"] == b.collocation["nodes"]
        assert a.solver["newton_chord_steps"] == b.solver["newton_chord_steps"]
        assert n_b == b.solver["newton_chord_steps"] + 1 == n_a - 1



@pytest.mark.parametrize("spoil", ["first chord step fails", "not finite"])
def test_a_prediction_whose_first_chord_step_fails_gives_way_to_the_last_solution(monkeypatch, spoil):
    # the re-solve 0.52 → 0.53 starts from the prediction (w, λ) with the kept factorisation; here either its first
    # chord step is made to fail, or one entry of the prediction is NaN: the chord steps start again from the last
    # solution (whose residual is evaluated only then, max |F| 1e-2) and converge from there, no full step, to the
    # exact elastica (1e-12 as above)
    from test_kkt import _elastica_energy

    solver = Solver(_problem("pinned_pinned"))
    solver.solve()
    for gap in (0.51, 0.52):
        solver.solve(ends__end__position=[gap, 0.0])
    newton, starts = solver._kkt, []
    if spoil == "not finite":
        predict = solver._prediction

        def spoilt(p):
            w, lam = predict(p)
            w = w.copy()
            w[0] = np.nan
            return w, lam

        monkeypatch.setattr(solver, "_prediction", spoilt)
    else:
        chord = newton._chord

        def failing_first(accel, z, *args, **kwargs):
            starts.append(z)
            return None if len(starts) == 1 else chord(accel, z, *args, **kwargs)

        monkeypatch.setattr(newton, "_chord", failing_first)
    last = solver._warm
    sol = solver.solve(ends__end__position=[0.53, 0.0])
    assert sol.solver["method"] == "kkt-newton" and sol.status == "solved"
    assert sol.solver["newton_iterations"] == sol.solver["newton_chord_steps"] > 0
    assert abs(sol.energy - _elastica_energy(0.53)) <= 1e-12 * sol.energy
    if starts:  # the second chord step starts from the last solution, not from the prediction
        assert not np.array_equal(starts[0], starts[1])
        assert np.array_equal(starts[1][:newton.n_w], last)


@pytest.mark.parametrize("spoil", ["first chord step fails", "not finite"])
def test_a_stationary_prediction_whose_first_chord_step_fails_gives_way_to_the_last_solution(monkeypatch, spoil):
    # 3-D "right" at L·(1 + 0.0005 i): from the third re-solve on the Newton solver keeps a factorisation and the
    # re-solve starts from the quadratic prediction without evaluating the last solution's residual (newton.residual
    # not called); spoilt — its first chord step made to fail, or a NaN in it — the chord steps start again from
    # the last solution and converge from there, no full step, to the same curve as the unspoilt re-solve (energies
    # measured 7e-14 relative apart, asserted 1e-12: both solve to Ipopt's tolerance)
    problem = _problem("paper_3d_right_stationary")
    L = problem.length
    solvers = [Solver(problem), Solver(problem)]
    for solver in solvers:
        solver.solve()
        for i in (1, 2):
            solver.solve(curve__length=L * (1 + 0.0005 * i))
    clean, spoilt = solvers
    assert clean.newton.has_kept
    calls = []
    residual = clean.newton.residual
    monkeypatch.setattr(clean.newton, "residual", lambda *args: calls.append(1) or residual(*args))
    want = clean.solve(curve__length=L * 1.0015)
    assert not calls and want.solver["method"] == "newton"
    newton = spoilt.newton
    if spoil == "not finite":
        weights = spoilt._weights

        def spoilt_weights(p):
            out = weights(p)
            return None if out is None else out * np.nan

        monkeypatch.setattr(spoilt, "_weights", spoilt_weights)
    else:
        chord, count = newton._chord_step, []

        def failing_first(g, frozen):
            count.append(1)
            step = chord(g, frozen)
            return 1e3 * step if len(count) == 1 else step

        monkeypatch.setattr(newton, "_chord_step", failing_first)
    got = spoilt.solve(curve__length=L * 1.0015)
    assert got.status == "solved" and got.solver["method"] == "newton"
    assert got.solver["newton_iterations"] == got.solver["newton_chord_steps"] > 0
    assert abs(got.energy - want.energy) <= 1e-12 * abs(want.energy)
