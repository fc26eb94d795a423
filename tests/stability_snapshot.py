"""The stability analysis of every shipped problem, written down and compared: the check that a change meant to
make the analysis faster (README "Stability", paragraph "Cost") leaves its results alone.

Run from the repository root:
    PYTHONPATH=$PWD python tests/stability_snapshot.py dump OUT.json      (each problem solved by oe.solve, a
        Solver on its final mesh solved again, then stability.report: every field but ``seconds``)
    python tests/stability_snapshot.py compare BEFORE.json AFTER.json [--rtol 1e-10]

``compare`` prints the largest relative difference of the eigenvalues (reported and the mesh check's) and every
field that differs: integers, flags, strings and list lengths exactly; numbers to ``--rtol`` relative, except the
numbers that are rounding themselves (``stationarity``, the mesh check's ``difference``, a zero mode's or any
eigenvalue below 1e-5 in size), which may move by 1e-6 relative or 1e-9 absolute. Exit code 1 when any differs.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ROUNDING = ("stationarity", "difference")  # fields that are rounding errors themselves


def dump(path: str) -> int:
    """Write every shipped problem's ``stability.report`` (without ``seconds``) to ``path`` as JSON."""
    import numpy as np

    import ocp_elastica as oe
    from ocp_elastica import stability

    out = {}
    for problem in sorted((ROOT / "problems").glob("*.toml")):
        p = oe.load_problem(problem).replace(solver__stability=False)
        sol = oe.solve(p)
        solver = oe.Solver(p, np.asarray(sol.mesh["edges"]) / sol.length)
        solver.solve()
        report = stability.report(solver)
        report.pop("seconds", None)
        out[problem.stem] = json.loads(json.dumps(report, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o)))
    Path(path).write_text(json.dumps(out, indent=1))
    print(f"{len(out)} problems written to {path}")
    return 0


def differences(before: dict, after: dict, rtol: float = 1e-10) -> tuple[list[tuple], float]:
    """(every difference as (where, before, after), the largest relative difference of the eigenvalues above the
    rounding floor) between two dumps."""
    found, worst = [], 0.0

    def walk(a, b, where: str) -> None:
        nonlocal worst
        if isinstance(a, dict) and isinstance(b, dict):
            if set(a) != set(b):
                found.append((where, sorted(a), sorted(b)))
                return
            for key in a:
                walk(a[key], b[key], f"{where}.{key}")
        elif isinstance(a, list) and isinstance(b, list):
            if len(a) != len(b):
                found.append((where + " (length)", len(a), len(b)))
                return
            for i, (x, y) in enumerate(zip(a, b)):
                walk(x, y, f"{where}[{i}]")
        elif isinstance(a, float) and isinstance(b, float):
            rounding = any(f".{name}" in where for name in ROUNDING) or ("eigenvalue" in where and abs(a) < 1e-5)
            scale = max(abs(a), abs(b))
            if rounding:
                if abs(a - b) > max(1e-6 * scale, 1e-9):
                    found.append((where, a, b))
                return
            relative = abs(a - b) / scale if scale else 0.0
            if "eigenvalue" in where:
                worst = max(worst, relative)
            if relative > rtol:
                found.append((where, a, b))
        elif a != b or type(a) is not type(b):
            found.append((where, a, b))

    walk(before, after, "")
    return found, worst


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("dump").add_argument("out")
    cmp = sub.add_parser("compare")
    cmp.add_argument("before")
    cmp.add_argument("after")
    cmp.add_argument("--rtol", type=float, default=1e-10)
    args = parser.parse_args(argv)
    if args.command == "dump":
        return dump(args.out)
    before, after = (json.loads(Path(p).read_text()) for p in (args.before, args.after))
    found, worst = differences(before, after, args.rtol)
    print(f"{len(before)} problems; eigenvalues agree to {worst:.1e} relative")
    for where, a, b in found:
        print(f"DIFFERS {where}: {a!r} -> {b!r}")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
