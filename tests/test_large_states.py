"""Curves whose scaled states are large: many turns (θ̂ = 2πk) and curves far from the origin (γ̂ = p/L). Double
precision holds such a state only to ε·|x̂|, and the collocation slopes amplify that by ‖C‖ ≈ 41 (degree 5): the
NLP's residual cannot fall below about 5.7e-12 on a 300-turn circle, above Ipopt's 1e-12. Checked against the
closed forms (a k-turn circle of constant ϱ: θ = θ₀ + 2πks/L, B = 2π²k²ϱ/L) and the unmoved solution."""

import math

import numpy as np

import ocp_elastica as oe
from ocp_elastica import estimate, guesses
from ocp_elastica.collocation import scheme
from ocp_elastica.status import ipopt_tolerance, nlp_tolerance
from conftest import problem
from test_mirror_cases import _moved


def _circle(k: int, **changes) -> oe.Problem:
    return problem("circle_3fold", curve__turning_number=k, initial__turns=k, **changes)


def _exact_errors(sol: oe.Solution, k: int) -> dict[str, float]:
    """True errors (README Accuracy's measures) of a k-turn circle's position, tangent and curvature against the
    circle through the reported γ(0) and T(0)."""
    L, s = sol.length, np.asarray(sol.s)
    T, P = np.asarray(sol.tangent), np.asarray(sol.position)
    w = 2 * math.pi * k / L
    th0 = math.atan2(T[0, 1], T[0, 0])
    th = th0 + w * s
    exact_t = np.column_stack([np.cos(th), np.sin(th)])
    exact_p = P[0] + np.column_stack([np.sin(th) - math.sin(th0), math.cos(th0) - np.cos(th)]) / w
    return {"position": float(np.abs(P - exact_p).max() / L), "tangent": float(np.abs(T - exact_t).max()),
            "curvature": float(np.abs(np.asarray(sol.curvature) - w).max() / w)}


def test_a_300_turn_circle_is_solved_on_its_first_mesh():
    """Before: the 2001 guess samples (6.7 a turn) made the guess a circle 7 % too small, 64 intervals aliased it,
    Ipopt stopped at its 500 iterations on 64, 128, 256 and 512 intervals (216 s), not_converged. Now the guess
    has 64 samples a turn, the default first mesh 3 intervals a turn (900), Ipopt's tolerance the defects'
    rounding floor: one iteration, solved, every field within tol of the exact circle, the estimates honest."""
    k = 300
    sol = oe.solve(_circle(k))
    assert sol.status == "solved", sol.message
    assert sol.mesh["intervals"] == 900 and sol.solver["iterations"] <= 3
    L, rho = sol.length, 2.0
    exact_energy = 2 * math.pi ** 2 * k * k * rho / L
    assert abs(sol.energy - exact_energy) <= 1e-12 * exact_energy  # measured 5e-15
    assert sol.turning_number == k
    true = _exact_errors(sol, k)
    for field, error in true.items():
        assert error <= 1e-8, (field, error)  # measured: position 2e-12, tangent 4e-11
        if error > 1e-12:  # honest where the true error is above the floor
            assert sol.error_estimate[field] >= error / 2, (field, sol.error_estimate[field], error)


def test_the_guess_of_many_turns_is_sampled_finely_enough_to_be_that_circle():
    p = _circle(300)
    assert guesses.samples(p) == 64 * 300 + 1 and guesses.samples(problem("circle_3fold")) == guesses.FINE
    solver = oe.Solver(p)
    g = solver.guess
    radius = p.length / (2 * math.pi * 300)
    centre = g.position.mean(axis=0)
    assert np.abs(np.linalg.norm(g.position - centre, axis=1) / radius - 1).max() < 1e-3  # 2001 samples: 7 % off
    assert abs(np.sum(np.abs(np.diff(g.theta))) / (2 * math.pi) - 300) < 1e-9
    assert solver.layout.N == 900  # 18 nodes a turn at degree 5, the default first mesh
    # a first mesh the file sets is kept, and a shipped file's default stays the preset's
    assert oe.Solver(_circle(300, solver__intervals=64)).layout.N == 64
    assert oe.Solver(problem("paper_planar_5fold_k11")).layout.N == 192
    assert oe.Solver(problem("paper_planar_3fold_k7")).layout.N == 128
    # a shooting guess that winds off (77 turns) keeps the preset's mesh, on which it fails fast (on 231, 462 and
    # 924 intervals it took 17.5 s to fail instead of 3)
    wild = problem("paper_planar_3fold_k1_shooting", initial__a=[50.0, 50.0], initial__c=30.0)
    assert oe.Solver(wild).layout.N == 64


def test_the_nlp_tolerance_is_the_requests_unless_rounding_forbids_it():
    d5 = scheme("legendre", 5).slope_norm
    assert 40 < d5 < 42  # max_j ‖C_j‖₂ of degree 5
    for tol in (1e-4, 1e-8, 1e-9):  # the shipped files' largest state: θ̂ = 69.1 (11 turns), at their tol 1e-8
        assert nlp_tolerance(tol, d5, 69.12) == ipopt_tolerance(tol) == 1e-12
    assert nlp_tolerance(1e-10, d5, 6.29) == ipopt_tolerance(1e-10) == 1e-13  # one turn at tol 1e-10: the request's
    assert nlp_tolerance(1e-10, d5, 69.12) == 2.0 ** -40  # 11 turns at tol 1e-10: ‖C‖ε|x̂| = 6.3e-13 > 1e-13
    floor = nlp_tolerance(1e-8, d5, 2 * math.pi * 300)
    assert floor == 2.0 ** -35  # ‖C‖ε|x̂| = 1.7e-11, rounded up to a power of 2
    assert floor > 5.7e-12  # what the 300-turn circle's defects reach (measured)
    assert nlp_tolerance(1e-8, d5, 1e4) > nlp_tolerance(1e-8, d5, 1e3) >= ipopt_tolerance(1e-8)


def test_a_curve_far_from_the_origin_is_solved_as_near_it():
    """Moved by 10⁴·L, `pinned_pinned` stopped after 500 Ipopt iterations on 64, 128 and 256 intervals (42 s),
    not_converged: its defects stopped at ‖C‖·ε·10⁴ ≈ 1e-10 (the slopes from the node values themselves: Σ|C|·ε·|x̂|
    ≈ 2e-10). Now the slopes come from x_j − x_0 and Ipopt's tolerance is that floor: solved on 64 intervals in
    a few iterations, the moved solution's energy and curve those of the unmoved one."""
    base = problem("pinned_pinned")
    shift = np.array([1e4, 0.0])
    ref, far = oe.solve(base), oe.solve(_moved(base, np.eye(2), shift))
    assert far.status == "solved", far.message
    assert far.mesh["intervals"] == 64 and far.solver["iterations"] <= 8  # measured 4
    assert abs(far.energy - ref.energy) <= 1e-9 * ref.energy  # measured 2e-11
    assert np.abs(np.asarray(far.position) - (np.asarray(ref.position) + shift)).max() <= 1e-8


def test_the_estimate_of_large_states_is_trusted_at_their_rounding_floor():
    """The linearised estimate's multiple-shooting residual of a 200-turn circle stops at 3e-12 … 2e-11 (its
    flows round at ε·θ̂, θ̂ = 1257): measured against an absolute 1e-12 it was not trusted on 6, 12 and 24 steps an
    interval, and the halved-mesh solve on 1200 intervals was paid for (6.5 s instead of 1.6)."""
    solver = oe.Solver(_circle(200))
    sol = solver.solve()
    assert sol.status == "solved"
    found = estimate.estimate(solver, sol)
    assert found is not None
    true = _exact_errors(sol, 200)
    assert true["tangent"] / 2 <= found["tangent"] <= 100 * max(true["tangent"], 1e-12)


def test_a_moderate_turning_number_keeps_its_mesh():
    # up to 21 turns the preset's 64 intervals have the 18 nodes a turn: unchanged, solved in one iteration
    k = 20
    sol = oe.solve(_circle(k))
    assert sol.status == "solved" and sol.mesh["intervals"] == 64
    assert abs(sol.energy - 2 * math.pi ** 2 * k * k * 2.0 / sol.length) <= 1e-12 * sol.energy
