"""ocp-elastica: elastic curves with variable bending stiffness by direct collocation (CasADi + Ipopt)."""

from .export import ExportError, export, export_all, read_npz
from .problem import Problem, ProblemError, load_problem, problem_from_dict
from .solution import Solution
from .refinement import solve
from .solve import Solver

__all__ = ["ExportError", "Problem", "ProblemError", "Solution", "Solver", "export", "export_all", "load_problem",
           "problem_from_dict", "read_npz", "solve"]
__version__ = "0.1.0"
