"""Mirror cases of the documented conventions, checked against closed forms (NOTES.md) and the mirrored solution."""

import numpy as np

import ocp_elastica as oe
from conftest import constant_moment_exact, problem


def test_replace_turning_number_moves_the_default_circle_guess():
    """The circle guess's default turns are the turning number (README, [initial]); a replace of the turning
    number must move them as loading the edited file does, else replace(curve__turning_number=-1) starts from
    a counter-clockwise circle and stops at another stationary curve (B = 5.36 instead of 1.17 here)."""
    base = problem("paper_planar_3fold_k1")
    clockwise = base.replace(curve__turning_number=-1)
    assert clockwise.initial["turns"] == -1
    c, energy = constant_moment_exact(3, 1)
    sol = oe.solve(clockwise)
    assert sol.status == "solved" and sol.turning_number == -1
    assert abs(sol.energy - energy) < 1e-9 * energy          # the mirror image: same energy, c → −c
    assert abs(sol.multipliers["c"] + c) < 1e-9 and np.linalg.norm(sol.multipliers["a"]) < 1e-9
    assert np.all(np.asarray(sol.curvature) < 0)             # clockwise: κ < 0 throughout (ϱκ = c < 0)
    assert base.replace(initial__turns=2).replace(curve__turning_number=-1).initial["turns"] == 2  # given: kept
    zero = base.replace(curve__turning_number=0)              # as a file with turning_number = 0: figure-eight
    assert zero.initial["shape"] == "figure_eight" and "turns" not in zero.initial
    back = zero.replace(curve__turning_number=1)
    assert back.initial["shape"] == "circle" and back.initial["turns"] == 1
