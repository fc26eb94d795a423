"""Golden record of every shipped problem file solved at its own settings: status, energy, constants,
turning number or holonomy, meshes tried and Ipopt iterations. It pins behaviour across refactors
(tests/test_golden.py compares against tests/golden.json).

Regenerate only when a change of behaviour is intended, and say why in the commit:
``PYTHONPATH=. python tests/golden.py --write``.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

os.environ.setdefault("OCP_ELASTICA_CACHE", "off")

import ocp_elastica as oe  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = Path(__file__).resolve().parent / "golden.json"


def record(name: str) -> dict:
    """What the golden test pins for ``problems/<name>.toml``."""
    sol = oe.solve(oe.load_problem(ROOT / "problems" / f"{name}.toml"))
    m = sol.multipliers
    return {"status": sol.status, "energy": sol.energy,
            "constants": {k: m[k] for k in ("a", "b", "c", "mu") if m.get(k) is not None},
            "turning_number": sol.turning_number, "holonomy": sol.holonomy,
            "meshes": [h["intervals"] for h in sol.mesh["history"] if h["status"] != "not attempted"],
            "iterations": [h["iterations"] for h in sol.mesh["history"] if h["status"] != "not attempted"]}


def names() -> list[str]:
    return sorted(p.stem for p in (ROOT / "problems").glob("*.toml"))


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: PYTHONPATH=. python tests/golden.py --write")
    GOLDEN.write_text(json.dumps({n: record(n) for n in names()}, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {GOLDEN}")
