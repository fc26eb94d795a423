"""ocp-elastica: elastic curves with variable bending stiffness by direct collocation (CasADi + Ipopt).

The public names are imported on first use, so that the command line handles Ctrl-C from its first line
(and ``--version`` / ``--help`` do not load CasADi)."""

import sys
import types
from importlib import import_module

__all__ = ["Branch", "ContinuationError", "ExportError", "Problem", "ProblemError", "Solution", "Solver", "SweepError", "SweepInterrupted",
           "SweepResult", "Vary", "export", "export_all", "load_problem", "plan_sweep", "problem_from_dict",
           "read_npz", "run_sweep", "solve", "continue_branch"]
__version__ = "0.1.0"
_HOME = {"ExportError": "export", "export": "export", "export_all": "export", "read_npz": "export",
         "Problem": "problem", "ProblemError": "problem", "load_problem": "problem", "problem_from_dict": "problem",
         "Solution": "solution", "solve": "refinement", "Solver": "solve",
         "SweepError": "sweep", "SweepInterrupted": "sweep", "SweepResult": "sweep", "Vary": "sweep",
         "plan_sweep": "sweep", "run_sweep": "sweep",
         "Branch": "branch", "ContinuationError": "parameter", "continue_branch": "continuation"}


def __getattr__(name: str):
    if name in _HOME:
        value = getattr(import_module(f".{_HOME[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


class _Package(types.ModuleType):
    def __setattr__(self, name, value):
        if name in _HOME and isinstance(value, types.ModuleType):
            return  # importing the submodule ocp_elastica.solve must not hide the function ocp_elastica.solve
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
