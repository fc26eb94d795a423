"""Command line: ``ocp-elastica solve PROBLEM.toml [-o DIR]``.

Exit codes: 0 solved and certified; 1 ran but did not converge or failed its certificate;
2 invalid input (nothing written); 130 interrupted (nothing written).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import sweep

EXIT_SOLVED, EXIT_FAILED, EXIT_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130

SOLVE_HELP = """\
Solve the elastic-curve problem in PROBLEM (a TOML file, see problems/ and the README) and write
DIR/<stem>.json (the solution with its certificate) and DIR/<stem>.png (the figure), where <stem> is the
problem file's name without .toml. Command-line options override the file's [solver] and [output] values.
The mesh is refined until the estimated error of the curve (position / L) and of the energy (relative) is
below solver.tol; the JSON reports both estimates and every mesh tried.

exit codes: 0 solved and certified, 1 not converged or certificate failed (the JSON says why),
            2 invalid input (nothing written), 130 interrupted (nothing written)
"""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ocp-elastica", description="Elastic curves with variable bending "
                                     "stiffness: direct collocation (CasADi) + Ipopt, with an independent certificate.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("solve", help="solve a problem file", description=SOLVE_HELP,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("problem", metavar="PROBLEM", help="problem definition file (TOML)")
    p.add_argument("-o", "--output-dir", default=".", metavar="DIR",
                   help="directory for <stem>.json and <stem>.png (created if missing; default: current directory)")
    p.add_argument("--mode", choices=("minimize", "stationary"),
                   help="minimize: least bending energy; stationary: solve the Euler-Lagrange equations "
                        "(finds unstable curves too, needs a good guess)")
    p.add_argument("--intervals", type=int, metavar="N", help="number of collocation intervals")
    p.add_argument("--degree", type=int, metavar="D", help="collocation points per interval")
    p.add_argument("--scheme", choices=("legendre", "radau"), help="collocation points")
    p.add_argument("--accuracy", choices=("draft", "standard", "fine"),
                   help="preset of the first mesh and tol: draft 16×4, 1e-4; standard 64×5, 1e-8 (default); "
                        "fine 128×6, 1e-10 (explicit --intervals/--degree/--tol override it)")
    p.add_argument("--tol", type=float, metavar="TOL",
                   help="error wanted in the answer: estimated position error / L and relative energy error; the "
                        "mesh is refined until both estimates are below it (also the certificate's tolerance)")
    p.add_argument("--max-intervals", type=int, metavar="N",
                   help="cap of the refined mesh (default 1024); above it the solve ends not_converged")
    p.add_argument("--no-refine", action="store_true",
                   help="solve once on the given mesh: no refinement and no error estimate (certificate only)")
    p.add_argument("--samples", type=int, metavar="M", help="points of the uniform s-grid in the JSON")
    p.add_argument("--no-plot", action="store_true", help="do not write the PNG (matplotlib is not imported)")
    p.add_argument("-q", "--quiet", action="store_true", help="print only the status line")
    b = sub.add_parser("bench", help="measure accuracy against wall time (ours and an RK4 shooting baseline)",
                       description=BENCH_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    b.add_argument("--quick", action="store_true", help="fewer degrees, meshes and step counts (< 2 min)")
    b.add_argument("-o", "--output-dir", default=".", metavar="DIR",
                   help="directory for bench.csv, bench.md and bench.png (created if missing; default: .)")
    b.add_argument("--problems", metavar="DIR",
                   help="directory with the shipped problem files (default: ./problems, or the repository's)")
    sweep.add_parser(sub)
    return parser


BENCH_HELP = """\
Run the known-solution suite (constant-moment curves, figure-eight, pinned-pinned elastica, the paper's 3-D
"right" example) with our collocation over schemes, degrees and meshes and with the baseline (RK4 single
shooting + Ipopt on the end conditions) over step counts; write DIR/bench.csv, DIR/bench.md (true errors,
times, observed orders, time ratios at equal accuracy) and DIR/bench.png (error against wall time).
--quick takes about a minute on 2 cores, the full run about 4 minutes.
"""


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``ocp-elastica`` command; returns the exit code."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "sweep":
            return sweep.command(args)
        if args.command == "bench":
            from .bench import command

            try:
                return command(args)
            except KeyboardInterrupt:
                raise
            except Exception as exc:  # never a traceback
                print(f"ocp-elastica bench: internal error ({type(exc).__name__}: {exc}); please report it",
                      file=sys.stderr)
                return EXIT_FAILED
        return _solve(args)
    except KeyboardInterrupt:
        print("ocp-elastica: interrupted; no output written", file=sys.stderr)
        return EXIT_INTERRUPTED


def _solve(args: argparse.Namespace) -> int:
    from .problem import ProblemError, load_problem

    path = Path(args.problem)
    try:
        problem = load_problem(path)
        changes = {f"solver__{k}": getattr(args, k)
                   for k in ("accuracy", "mode", "intervals", "degree", "scheme", "tol", "max_intervals")
                   if getattr(args, k) is not None}
        if args.no_refine:
            changes["solver__refine"] = False
        if args.samples is not None:
            changes["output__samples"] = args.samples
        if args.no_plot:
            changes["output__plot"] = False
        if changes:
            problem = problem.replace(**changes)
    except ProblemError as exc:
        print(f"ocp-elastica: invalid input: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except Exception as exc:  # a validation gap must still not end in a traceback
        print(f"ocp-elastica: invalid input: {path}: could not be validated ({type(exc).__name__}: {exc})",
              file=sys.stderr)
        return EXIT_INPUT

    from .refinement import solve

    try:
        solution = solve(problem)
    except ProblemError as exc:
        print(f"ocp-elastica: invalid input: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        raise
    except Exception as exc:
        print(f"ocp-elastica: internal error while solving {path} ({type(exc).__name__}: {exc}); nothing written. "
              "Please report it with the problem file.", file=sys.stderr)
        return EXIT_FAILED
    out = Path(args.output_dir)
    json_path = solution.save(out / f"{path.stem}.json")
    written = [json_path]
    if problem.output["plot"]:
        from .plotting import plot_solution

        written.append(plot_solution(solution, out / f"{path.stem}.png"))
    _summary(solution, written, args.quiet)
    return EXIT_SOLVED if solution.status == "solved" else EXIT_FAILED


def _summary(sol, written: list[Path], quiet: bool) -> None:
    status = sol.status.upper()
    print(f"{status}: {sol.name} — {sol.message}")
    if quiet:
        return
    m, r, so = sol.multipliers, sol.residuals, sol.solver
    tried = " → ".join(str(h["intervals"]) for h in (sol.mesh or {}).get("history", [])
                       if h["status"] != "not attempted")
    consts = f"a = [{', '.join(f'{v:.10g}' for v in m['a'])}]"
    if m.get("c") is not None:
        consts += f", c = {m['c']:.12g}"
    if m.get("b") is not None:
        consts += f", b = [{', '.join(f'{v:.10g}' for v in m['b'])}], mu = {m['mu']:.10g}"
    lines = [
        f"  energy B         {sol.energy:.14g}" if sol.energy is not None else "  energy B         n/a",
        f"  length L         {sol.length:.14g}",
        f"  constants        {consts}",
    ]
    if sol.turning_number is not None:
        lines.append(f"  turning number   {sol.turning_number}")
    if sol.holonomy is not None:
        lines.append(f"  holonomy         {sol.holonomy:.12g} rad")
    lines += [
        "  residuals        " + ", ".join(f"{k} {v:.2e}" if v is not None else f"{k} n/a" for k, v in r.items()),
        f"  mesh             {so['intervals']} intervals × degree {so['degree']} ({so['scheme']}), mode {so['mode']}"
        + (f"; meshes tried: {tried}" if tried else ""),
        "  error estimate   " + (f"position {sol.error_estimate['position']:.2e}·L, energy "
                                 f"{sol.error_estimate['energy']:.2e} (relative), tol {so['tol']:g}"
                                 if sol.error_estimate else "none (solver.refine = false)"),
        f"  Ipopt            {so['ipopt_status']}, {so['iterations']} iterations",
        f"  wall time        build {so['build_seconds']:.3f} s, Ipopt {so['solve_seconds']:.3f} s"
        + (f" over {so['solves']} solves, total {so['total_seconds']:.3f} s" if "solves" in so else ""),
        "  wrote            " + ", ".join(str(p) for p in written),
    ]
    print("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
