"""The cost of the single-mesh error estimate against the rest of ``oe.solve``, each problem in a fresh process.

Run as a script: ``python tests/estimate_cost.py NAME`` solves ``problems/NAME.toml`` once (solver cache off,
no plot) with whatever ``ocp_elastica`` is on PYTHONPATH and prints one JSON line: the whole call's seconds,
the estimate's (``solver.estimate_seconds``, summed over the refinement's levels), the status and the mesh.
:func:`measure` runs it in fresh processes for one or two source trees, alternating them, and returns the
medians; ``tests/test_estimate_cost.py`` prints the README's table (section Accuracy, paragraph Cost).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve()
ROOT = HERE.parent.parent


def run_once(tree: Path, name: str) -> dict:
    """One ``oe.solve`` of the shipped problem ``name`` in a fresh Python process importing ``ocp_elastica``
    from the source tree ``tree``."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OCP_ELASTICA_CACHE": "off", "PYTHONDONTWRITEBYTECODE": "1"}
    out = subprocess.run([sys.executable, str(HERE), name], env=env, cwd=str(tree), capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def measure(names: list[str], trees: list[Path], repeats: int = 3) -> dict[tuple[str, Path], dict]:
    """Per (problem, tree): the median whole-call and estimate seconds and the median share
    estimate / (whole call − estimate) over ``repeats`` fresh processes, the trees alternating."""
    runs: dict[tuple[str, Path], list[dict]] = {}
    for name in names:
        for _ in range(repeats):
            for tree in trees:
                runs.setdefault((name, tree), []).append(run_once(tree, name))
    out = {}
    for key, rs in runs.items():
        def median(values):
            return sorted(values)[len(values) // 2]
        out[key] = {"total": median([r["total"] for r in rs]), "estimate": median([r["estimate"] for r in rs]),
                    "share": median([r["estimate"] / (r["total"] - r["estimate"]) for r in rs]),
                    "status": rs[0]["status"], "intervals": rs[0]["intervals"], "solves": rs[0]["solves"]}
    return out


def _main(name: str) -> None:
    import ocp_elastica as oe

    problem = oe.load_problem(Path("problems") / f"{name}.toml")
    t0 = time.perf_counter()
    sol = oe.solve(problem)
    wall = time.perf_counter() - t0
    print(json.dumps({"name": name, "total": sol.solver["total_seconds"], "wall": wall,
                      "estimate": sol.solver["estimate_seconds"], "status": sol.status,
                      "intervals": sol.mesh["intervals"], "solves": sol.solver["solves"]}))


if __name__ == "__main__":
    _main(sys.argv[1])
