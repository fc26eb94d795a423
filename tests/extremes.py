"""Cases at the extremes (issue: numerical stability), shared by tests/test_extremes.py (assertions) and the
benchmark that prints the table in the README. Each case builds a problem and knows the exact answer where
there is one; a case is right when it is certified-solved with the exact answer, or when it ends in a clear
non-success status whose message says what to change."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import ocp_elastica as oe
from conftest import constant_moment_exact, problem


@dataclass
class Case:
    name: str
    build: Callable[[], oe.Problem]
    energy: float | None = None       # exact B, when known
    expect: str = "solved"            # "solved", "fails" (a clear non-success is the right answer) or "any"
                                      # (a far guess may reach another elastic curve: certified, or a failure)
    advice: str = ""                  # a word the message must contain when it fails
    slow: bool = False
    extra: dict = field(default_factory=dict)


def contrast(r: float, **solver) -> Callable[[], oe.Problem]:
    """Constant-moment family on 3 periods with max ϱ / min ϱ = r (A = (r − 1)/(r + 1), offset 1)."""
    amplitude = (r - 1) / (r + 1)
    return lambda: problem("paper_planar_3fold_k1", stiffness__amplitude=amplitude, stiffness__offset=1.0,
                           **{f"solver__{k}": v for k, v in solver.items()})


def contrast_energy(r: float, n: int = 3, k: int = 1) -> float:
    return constant_moment_exact(n, k, (r - 1) / (r + 1), 1.0)[1]


def scaled(lam: float, sigma: float) -> Callable[[], oe.Problem]:
    """The paper's 3-fold k = 1 curve scaled: ϱ → σϱ(s/λ), L → λL; then B → σB/λ."""
    return lambda: problem("paper_planar_3fold_k1", curve__length=lam * 6 * math.pi, stiffness__amplitude=sigma,
                           stiffness__offset=1.5 * sigma, stiffness__wavenumber=1 / lam)


def long_curve(n: int, k: int, intervals: int) -> Callable[[], oe.Problem]:
    return lambda: problem("paper_planar_3fold_k1", curve__length=2 * math.pi * n, curve__turning_number=k,
                           initial__turns=k, solver__intervals=intervals)


def holonomy(h: float, **initial) -> Callable[[], oe.Problem]:
    return lambda: problem("holonomy_circle_constant", curve__holonomy=h,
                           **{f"initial__{k}": v for k, v in initial.items()})


def straight(gap: float) -> Callable[[], oe.Problem]:
    return lambda: problem("clamped_gaussian_bump", ends__end={"position": [gap, 0.0], "tangent": [1.0, 0.0]},
                           stiffness__bumps=[])


B31 = constant_moment_exact(3, 1)[1]
CASES = [
    Case("contrast 10, default mesh", contrast(10), contrast_energy(10)),
    Case("contrast 1e2, default mesh, no refinement", contrast(1e2, refine=False), contrast_energy(1e2), "fails",
         "intervals"),
    Case("contrast 1e2, refined from the default mesh", contrast(1e2), contrast_energy(1e2)),
    Case("contrast 1e2, 256 × 6", contrast(1e2, intervals=256, degree=6, refine=False), contrast_energy(1e2)),
    Case("contrast 1e3, default mesh, no refinement", contrast(1e3, refine=False), contrast_energy(1e3), "fails",
         "intervals"),
    Case("contrast 1e3, refined from the default mesh", contrast(1e3), contrast_energy(1e3), slow=True),
    Case("contrast 1e3, 512 × 6", contrast(1e3, intervals=512, degree=6, refine=False), contrast_energy(1e3)),
    Case("contrast 1e4, default mesh, no refinement", contrast(1e4, refine=False), contrast_energy(1e4), "fails",
         "intervals"),
    Case("contrast 1e4, refined from the default mesh", contrast(1e4), contrast_energy(1e4), slow=True),
    Case("contrast 1e4, 1024 × 6", contrast(1e4, intervals=1024, degree=6, refine=False), contrast_energy(1e4),
         slow=True),
    Case("L × 1e-3, ϱ × 1e-6", scaled(1e-3, 1e-6), B31 * 1e-6 / 1e-3),
    Case("L × 1e-3, ϱ × 1e6", scaled(1e-3, 1e6), B31 * 1e6 / 1e-3),
    Case("L × 1e3, ϱ × 1e-6", scaled(1e3, 1e-6), B31 * 1e-6 / 1e3),
    Case("L × 1e3, ϱ × 1e6", scaled(1e3, 1e6), B31 * 1e6 / 1e3),
    Case("L = 1e-6 (the smallest length allowed)", scaled(1e-6 / (6 * math.pi), 1.0), B31 * 6 * math.pi / 1e-6),
    Case("L = 1e12 (the largest length allowed)", scaled(1e12 / (6 * math.pi), 1.0), B31 * 6 * math.pi / 1e12),
    Case("ϱ × 1e-45", scaled(1.0, 1e-45), B31 * 1e-45),
    Case("ϱ × 1e45", scaled(1.0, 1e45), B31 * 1e45),
    Case("50 stiffness periods, k = 1, 800 intervals", long_curve(50, 1, 800), constant_moment_exact(50, 1)[1]),
    Case("50 stiffness periods, k = 12, 800 intervals", long_curve(50, 12, 800), constant_moment_exact(50, 12)[1]),
    Case("12-fold circle", lambda: problem("circle_3fold", curve__turning_number=12, initial__turns=12,
                                           solver__intervals=256), 2 * math.pi ** 2 * 144 * 2.0 / 5.0),
    Case("holonomy exactly 0 (the circle)", holonomy(0.0), math.pi),
    Case("holonomy π − 1e-6, trefoil guess", holonomy(math.pi - 1e-6, shape="torus_knot")),
    Case("holonomy 2π − 1e-9 (wraps to 0⁻)", holonomy(2 * math.pi - 1e-9)),
    Case("holonomy 4π + 0.5 (wraps to 0.5)", holonomy(4 * math.pi + 0.5)),
    Case("end gap 0.999 L (nearly straight)", straight(0.999)),
    Case("end gap exactly L (the straight segment)", straight(1.0), 0.0),
    Case("2 intervals, no refinement", lambda: problem("paper_planar_3fold_k1", solver__intervals=2,
                                                       solver__refine=False), B31, "fails", "intervals"),
    Case("2 intervals, refined", lambda: problem("paper_planar_3fold_k1", solver__intervals=2), B31),
    Case("4096 intervals, degree 3", lambda: problem("paper_planar_3fold_k1", solver__intervals=4096,
                                                     solver__degree=3, solver__refine=False), B31, slow=True),
    Case("degree 1 (midpoint rule): tol 1e-8 needs > 1024 intervals",
         lambda: problem("paper_planar_3fold_k1", solver__degree=1), B31, "fails", "max_intervals"),
    Case("degree 9", lambda: problem("paper_planar_3fold_k1", solver__degree=9, solver__intervals=32), B31),
    Case("tol 1e-3", lambda: problem("paper_planar_3fold_k1", solver__tol=1e-3), B31),
    Case("tol 1e-13 (below double precision)", lambda: problem("paper_planar_3fold_k1", solver__tol=1e-13), B31,
         "fails", "double precision"),
    Case("guess of the wrong turning number (3 turns for k = 1)",
         lambda: problem("paper_planar_3fold_k1", initial__turns=3), expect="any", advice="intervals"),
    Case("guess far away: figure-eight for k = 2", lambda: problem("paper_planar_3fold_k2", initial__shape="figure_eight"),
         expect="any", advice="intervals"),
    Case("shooting guess that spirals off (a = [50, 50], c = 30)",
         lambda: problem("paper_planar_3fold_k1_shooting", initial__shape="shooting", initial__a=[50.0, 50.0],
                         initial__c=30.0), B31, "fails", "guess"),
]
