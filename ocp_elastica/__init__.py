"""ocp-elastica: elastic curves with variable bending stiffness by direct collocation (CasADi + Ipopt)."""

from .problem import Problem, ProblemError, load_problem, problem_from_dict
from .solution import Solution
from .refinement import solve
from .solve import Solver
from .sweep import SweepError, SweepInterrupted, SweepResult, Vary, plan_sweep, run_sweep

__all__ = ["Problem", "ProblemError", "Solution", "Solver", "load_problem", "problem_from_dict", "solve",
           "SweepError", "SweepInterrupted", "SweepResult", "Vary", "plan_sweep", "run_sweep"]
__version__ = "0.1.0"
