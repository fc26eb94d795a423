"""Command line: ``ocp-elastica solve PROBLEM.toml [-o DIR]``.

Exit codes: 0 solved and certified; 1 ran but did not converge or failed its certificate, or the outputs
could not be written (nothing written); 2 invalid input, including an unusable output folder (nothing
written); 130 interrupted (nothing written); 143 terminated by SIGTERM (handled as an interruption).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .outputs import folder, say_line as _say
from . import __version__
from .interrupt import checkpoint, interruptible, terminable, terminated

EXIT_SOLVED, EXIT_FAILED, EXIT_INPUT, EXIT_INTERRUPTED, EXIT_TERMINATED = 0, 1, 2, 130, 143

SOLVE_HELP = """\
Solve the elastic-curve problem in PROBLEM (a TOML file, see problems/ and the README) and write
DIR/<stem>.json (the solution with its certificate) and DIR/<stem>.png (the figure), where <stem> is the
problem file's name without .toml. Command-line options override the file's [solver] and [output] values.
The mesh is refined until the estimated error of the curve (position / L) and of the energy (relative) is
below solver.tol; the JSON reports both estimates and every mesh tried.

Outputs are all or none: nothing stays behind when writing any of them (or the summary) fails.

exit codes: 0 solved and certified, 1 not converged or certificate failed (the JSON says why) or the outputs
            could not be written (nothing written), 2 invalid input or an unusable -o DIR (nothing written,
            found before the solve), 130 interrupted (nothing written), 143 terminated by SIGTERM (as 130)
"""


class _Parser(argparse.ArgumentParser):
    """argparse's parser whose usage errors are one line (the error and where the options are listed), not the
    usage block above it."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (options: {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="ocp-elastica", description="Elastic curves with variable bending "
                                     "stiffness: direct collocation (CasADi) + Ipopt, with an independent certificate.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("solve", help="solve a problem file", description=SOLVE_HELP,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("problem", metavar="PROBLEM", help="problem definition file (TOML)")
    p.add_argument("-o", "--output-dir", type=folder, default=".", metavar="DIR",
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
                   help="solve once on the given mesh, estimating its error there: no refinement (an estimate above "
                        "tol makes it not_converged)")
    p.add_argument("--samples", type=int, metavar="M", help="points of the uniform s-grid in the JSON (2 … 100001; the certificate uses its own grid)")
    p.add_argument("--no-plot", action="store_true", help="do not write the PNG (matplotlib is not imported)")
    p.add_argument("--formats", metavar="LIST",
                   help="also export DIR/<stem>.<format> for each of the comma-separated formats csv, npz, obj, svg, "
                        "vtp (output.formats; see `ocp-elastica export --help`)")
    p.add_argument("--time-limit", type=float, metavar="SECONDS",
                   help="stop after this much wall time: status not_converged with the best result so far")
    p.add_argument("--style", choices=("standard", "paper"),
                   help="figure style: standard panels, or paper (the curve as a band whose width follows ϱ)")
    p.add_argument("--stability", action="store_true",
                   help="also compute the stability index (solver.stability; README, Stability)")
    p.add_argument("--tries", type=int, metavar="N", help="solve from N distinct guesses and report every distinct "
                   "certified curve ([initial] tries; README, More than one answer)")
    p.add_argument("-q", "--quiet", action="store_true", help="print only the status line (no progress on stderr)")
    b = sub.add_parser("bench", help="measure accuracy against wall time (ours, RK4 shooting and solve_bvp)",
                       description=BENCH_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    b.add_argument("--quick", action="store_true", help="fewer degrees, meshes and step counts (0.5-1.5 min on 2 cores)")
    b.add_argument("-o", "--output-dir", type=folder, default=".", metavar="DIR",
                   help="directory for bench.csv, bench.md and bench.png (created if missing; default: .)")
    b.add_argument("--problems", metavar="DIR",
                   help="directory with the shipped problem files (default: ./problems, or the repository's)")
    from .export import add_parser as add_export_parser
    from .sweep import add_parser as add_sweep_parser
    from .continuation import add_parser as add_continue_parser

    add_export_parser(sub)
    add_sweep_parser(sub)
    from .explore import add_parser as add_explore_parser

    add_explore_parser(sub)
    add_continue_parser(sub)
    return parser


BENCH_HELP = """\
Run the known-solution suite (constant-moment curves, figure-eight, pinned-pinned elastica, the paper's 3-D
"right" example) with our collocation over schemes, degrees and meshes and with the baseline (RK4 single
shooting + Ipopt on the end conditions) over step counts and with scipy's solve_bvp (if scipy is installed:
pip install 'ocp-elastica[bench]') over its tolerances; write DIR/bench.csv, DIR/bench.md (true errors,
times, observed orders, time ratios at equal accuracy) and DIR/bench.png (error against wall time).
--quick takes 0.5-1.5 minutes on 2 cores (more when other jobs share them), the full run about 4 minutes.
"""


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``ocp-elastica`` command; returns the exit code."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "sweep":  # keeps the points finished before a Ctrl-C, and says so itself
            from .sweep import command

            return command(args)
        if args.command == "explore":  # keeps the curves found before a Ctrl-C, and says so itself
            from .explore import command as explore

            with terminable():
                return _terminated_code(explore(args))
        if args.command == "continue":  # keeps the branch computed before a Ctrl-C, and says so itself
            from .continuation import command as continue_command

            with terminable():
                return _terminated_code(continue_command(args))
        with terminable(), interruptible():
            if args.command == "bench":
                return _bench(args)
            if args.command == "export":
                from .export import command

                return command(args)
            return _terminated_code(_solve(args))  # --tries: the finished tries written, then 130 (or 143)
    except KeyboardInterrupt:
        if terminated():
            _say("ocp-elastica: terminated (SIGTERM); no output written")
            return EXIT_TERMINATED
        _say("ocp-elastica: interrupted; no output written")
        return EXIT_INTERRUPTED


def _terminated_code(code: int) -> int:
    """A command's exit ``code``, 143 instead of its 130 when the interruption was a SIGTERM (:func:`terminable`)."""
    return EXIT_TERMINATED if code == EXIT_INTERRUPTED and terminated() else code


def _bench(args: argparse.Namespace) -> int:
    from .bench import command

    try:
        return command(args)
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # never a traceback
        _say(f"ocp-elastica bench: internal error ({type(exc).__name__}: {exc}); please report it")
        return EXIT_FAILED


def _solve(args: argparse.Namespace) -> int:
    from .outputs import OutputError, prepare_directory, remove_created
    from .problem import ProblemError, load_problem

    path = Path(args.problem)
    try:
        problem = load_problem(path)
        changes = {f"solver__{k}": getattr(args, k)
                   for k in ("accuracy", "mode", "intervals", "degree", "scheme", "tol", "max_intervals", "time_limit")
                   if getattr(args, k) is not None}
        if args.no_refine:
            changes["solver__refine"] = False
        if args.stability:
            changes["solver__stability"] = True
        if args.samples is not None:
            changes["output__samples"] = args.samples
        if args.no_plot:
            changes["output__plot"] = False
        if args.formats is not None:
            changes["output__formats"] = [f.strip() for f in args.formats.split(",") if f.strip()]
        if args.style is not None:
            changes["output__style"] = args.style
        if args.tries is not None:
            changes["initial__tries"] = args.tries
        if changes:
            problem = _with_options(problem, changes)
    except ProblemError as exc:
        _say(f"ocp-elastica: invalid input: {exc}")
        return EXIT_INPUT
    except Exception as exc:  # a validation gap must still not end in a traceback
        _say(f"ocp-elastica: invalid input: {path}: could not be validated ({type(exc).__name__}: {exc})")
        return EXIT_INPUT
    checkpoint("validated")
    out = Path(args.output_dir)
    clash = _overwrites_problem(path, out, problem)
    if clash is not None:
        _say(f"ocp-elastica: invalid input (-o): the output {clash} is the problem file itself, which it would "
             f"overwrite: name the problem file {path.stem}.toml or choose another -o; nothing written")
        return EXIT_INPUT
    try:
        created = prepare_directory(out)
    except OutputError as exc:
        _say(f"ocp-elastica: invalid input (-o): {exc}; nothing written")
        return EXIT_INPUT
    written: list[Path] = []
    try:
        code = _solve_and_write(problem, path, out, args.quiet, written)
    finally:
        if not written:
            remove_created(created)
    return code



# the solve options and the problem file's fields they set
OPTION_FIELDS = {"solver.accuracy": "--accuracy", "solver.mode": "--mode", "solver.intervals": "--intervals",
                 "solver.degree": "--degree", "solver.scheme": "--scheme", "solver.tol": "--tol",
                 "solver.max_intervals": "--max-intervals", "solver.time_limit": "--time-limit",
                 "solver.refine": "--no-refine", "solver.stability": "--stability", "output.samples": "--samples",
                 "output.plot": "--no-plot", "output.formats": "--formats", "output.style": "--style",
                 "initial.tries": "--tries"}


def _with_options(problem, changes: dict):
    """``problem`` with the command line's ``changes``; a value the validation refuses raises a
    :class:`~ocp_elastica.problem.ProblemError` naming the option (``--tol``) and the field it sets, not the
    problem file, which is valid."""
    from .problem import ProblemError

    try:
        return problem.replace(**changes)
    except ProblemError as exc:
        option = OPTION_FIELDS.get(exc.field)
        if option is None or exc.field.replace(".", "__") not in changes:
            raise
        raise ProblemError(option, "", f"{exc.message} (it sets {exc.field})") from None


def _solve_and_write(problem, path: Path, out: Path, quiet: bool, written: list[Path]) -> int:
    """Solve, stage every output, print the summary, then rename the outputs into place (all or none);
    ``written`` receives the final paths once they are in place."""
    from .outputs import Staged
    from .problem import ProblemError
    from .progress import monitor
    from .refinement import solve

    interrupted = False
    try:
        with monitor(stream=None if quiet else sys.stderr):
            solution = solve(problem)
    except ProblemError as exc:
        _say(f"ocp-elastica: invalid input: {exc}")
        return EXIT_INPUT
    except KeyboardInterrupt as exc:  # tries.TriesInterrupted carries the best of the finished tries: write it
        solution, interrupted = getattr(exc, "solution", None), True
        if solution is None:
            raise
        from .interrupt import acknowledge

        acknowledge()
    except Exception as exc:
        _say(f"ocp-elastica: internal error while solving {path} ({type(exc).__name__}: {exc}); nothing written. "
             "Please report it with the problem file.")
        return EXIT_FAILED
    plot = problem.output["plot"] and _drawable(solution)
    finals = [out / f"{path.stem}.json"] + ([out / f"{path.stem}.png"] if plot else [])
    with Staged() as staged:
        try:
            staged.write_text(finals[0], solution.to_json())
            if plot:
                from .plotting import figure, png

                staged.write_bytes(finals[1], png(figure(solution)))
            finals += _stage_exports(solution, problem.output["formats"], out / path.stem, staged)
        except OSError as exc:
            return _write_failed(out, exc)
        checkpoint("outputs")
        try:
            _summary(solution, finals, quiet)
            sys.stdout.flush()
        except BrokenPipeError:  # stdout closed early (e.g. | head -1): not an error of the run
            _silence_stdout()
        except OSError as exc:
            _say(f"ocp-elastica: cannot write the summary to stdout ({exc.strerror or exc}); nothing written")
            return EXIT_FAILED
        checkpoint("summary")
        try:
            written.extend(staged.commit())
        except OSError as exc:
            return _write_failed(out, exc)
    if interrupted:
        return EXIT_INTERRUPTED
    return EXIT_SOLVED if solution.status == "solved" else EXIT_FAILED


def _drawable(solution) -> bool:
    """Whether the figure can be drawn; a solution whose samples are not all finite (a diverged Ipopt run: it is
    then not "solved") gets a warning instead, as for the exports."""
    from .export import ExportError, check_solution

    try:
        check_solution(solution)
    except ExportError as exc:
        _say(f"ocp-elastica: {solution.status}; no figure written: {exc}")
        return False
    return True


def _overwrites_problem(path: Path, out: Path, problem) -> Path | None:
    """The problem file ``path`` when one of the outputs in ``out`` (``<stem>.json``, the PNG, the exports of
    ``output.formats``) is that very file (a problem named ``x.json`` solved into its own folder), else None."""
    names = ["json"] + (["png"] if problem.output["plot"] else []) + list(problem.output["formats"])
    try:
        here = path.resolve()
        return next((out / f"{path.stem}.{name}" for name in names if (out / f"{path.stem}.{name}").resolve() == here),
                    None)
    except OSError:  # a loop of symbolic links: prepare_directory names it
        return None


def _stage_exports(solution, formats: list[str], stem: Path, staged) -> list[Path]:
    """Stage the ``[output] formats`` exports beside the JSON (same transaction); returns their paths. A
    solution whose samples cannot be exported (it is then not "solved") gets a warning instead."""
    if not formats:
        return []
    from .export import ExportError, stage_all

    try:
        return stage_all(solution, [stem.with_name(f"{stem.name}.{f}") for f in formats], staged)
    except ExportError as exc:
        _say(f"ocp-elastica: {solution.status}; no exports written: {exc}")
        return []


def _write_failed(out: Path, exc: OSError) -> int:
    from .outputs import os_reason

    _say(f"ocp-elastica: cannot write the outputs to {out} ({os_reason(exc)}); nothing written")
    return EXIT_FAILED


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush does not fail again."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass


def _summary(sol, written: list[Path], quiet: bool) -> None:
    status = sol.status.upper()
    print(f"{status}: {sol.name} — {sol.message}")
    if quiet:
        return
    m, r, so = sol.multipliers, sol.residuals, sol.solver
    from .stability import summary as stability_line
    from .tries import summary as tries_line

    tried = " → ".join(str(h["intervals"]) for h in (sol.mesh or {}).get("history", [])
                       if h["status"] != "not attempted")
    consts = f"a = [{', '.join(_constant(v) for v in m['a'])}]"
    if "c" in m:
        consts += f", c = {_constant(m['c'], '.12g')}"
    if "b" in m:
        consts += f", b = [{', '.join(_constant(v) for v in m['b'])}], mu = {_constant(m['mu'])}"
    lines = [
        f"  energy B         {sol.energy:.14g}" if sol.energy is not None else "  energy B         n/a",
        f"  length L         {sol.length:.14g}",
        f"  constants        {consts}",
    ]
    if sol.reactions:
        lines.append("  end reactions    on the rod: " + "; ".join(
            f"at s = {where}: force {_vector(r['force'])}, moment {_moment(r['moment'])}"
            for where, r in (("0", sol.reactions["start"]), ("L", sol.reactions["end"]))))
    if sol.turning_number is not None:
        lines.append(f"  turning number   {sol.turning_number}")
    if sol.ends_turning is not None:
        source = "ends.end.turning" if sol.problem["ends"]["end"].get("turning") is not None else "from the guess"
        lines.append(f"  end turning      {sol.ends_turning:.12g} turns imposed (θ(L) − θ(0))/2π, {source}")
    if sol.holonomy is not None:
        lines.append(f"  holonomy         {sol.holonomy:.12g} rad")
    lines += [
        "  residuals        " + ", ".join(_figure(k, r) for k in GATED if k in r) + f" (gated: ≤ tol {so['tol']:g})",
        "  not gated        " + ", ".join(_figure(k, r) for k in r if k not in GATED),
        f"  mesh             {so['intervals']} intervals × degree {so['degree']} ({so['scheme']}), mode {so['mode']}"
        + (f"; meshes tried: {tried}" if tried else ""),
        "  error estimate   " + (f"position {sol.error_estimate['position']:.2e}·L, "
                                 f"{_energy_estimate(sol)}, {_worst_gated(sol)}, tol {so['tol']:g}"
                                 if sol.error_estimate else f"none ({_no_estimate(sol)})"),
        f"  Ipopt            {so['ipopt_status']}, {so['iterations']} iterations"
        + (f", after a descent of {so['descent']['iterations']} on {so['descent']['intervals']} intervals × degree "
           f"{so['descent']['degree']}" if so.get("descent") else ""),
        f"  stability        {stability_line(sol.stability)}",
        *([f"  tries            {tries_line(sol)}"] if sol.tries else []),
        f"  wall time        build {so['build_seconds']:.3f} s, Ipopt {so['solve_seconds']:.3f} s"
        + (f" over {so['solves']} solve{'' if so['solves'] == 1 else 's'}, total {so['total_seconds']:.3f} s" if "solves" in so else ""),
        "  wrote            " + ", ".join(str(p) for p in written),
    ]
    print("\n".join(lines))


GATED = ("reintegration", "closure", "mu_drift")  # the residuals that decide "solved" (with Ipopt's status)


def _constant(value: float | None, spec: str = ".10g") -> str:
    """A constant of the summary: n/a where it is not finite (null in the JSON); + 0.0 prints an exactly zero
    constant (an unloaded rod's) as 0, not -0."""
    return f"{value + 0.0:{spec}}" if value is not None else "n/a"


def _vector(values) -> str:
    return f"[{', '.join(_constant(v) for v in values)}]"


def _moment(value) -> str:
    """A reaction moment: 2-D a number (about +e₃), 3-D a vector."""
    return _vector(value) if isinstance(value, (list, tuple)) else _constant(value)


def _figure(key: str, residuals: dict) -> str:
    value = residuals[key]
    return f"{key} {value:.2e}" if value is not None else f"{key} n/a"


def _energy_estimate(sol) -> str:
    """The energy estimate, relative to max(|B|, ϱ_ref/L), with the error relative to B where B is below ϱ_ref/L."""
    from .status import energy_estimate_text

    rho_ref = (sol.collocation or {}).get("stiffness_scale")
    return energy_estimate_text(sol.error_estimate["energy"], sol.energy,
                                None if rho_ref is None else rho_ref / sol.length)


def _worst_gated(sol) -> str:
    """The largest of the estimates that tol bounds, named (README, Accuracy: which fields are gated)."""
    from .refinement import in_family
    from .status import gated, gated_keys

    bounded = gated(sol.error_estimate, gated_keys(in_family(sol.problem)))
    field = max(bounded, key=lambda k: bounded[k])
    return f"worst gated field {field} {bounded[field]:.2e}"


def _no_estimate(sol) -> str:
    """Why a solution has no error estimate."""
    from .problem import CERTIFIABLE_TOL

    solver = sol.problem["solver"]
    if solver["tol"] < CERTIFIABLE_TOL:
        return f"tol below the certifiable {CERTIFIABLE_TOL:g}"
    tried = (sol.mesh or {}).get("history") or []
    if tried and all(level["status"] == "not_converged" for level in tried):
        return f"no solve converged ({len(tried)} tried); see the message"
    if not solver["refine"]:
        return "solver.refine = false: its check solve on the halved mesh did not converge; see the message"
    return "the refinement stopped before a converged check solve; see the message"


if __name__ == "__main__":
    sys.exit(main())
