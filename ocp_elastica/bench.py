"""``ocp-elastica bench``: accuracy against wall time on problems with known solutions, for our direct
collocation (schemes × degrees × meshes, one fixed-mesh :class:`~ocp_elastica.solve.Solver` solve each) and
the peer methods, RK4 single shooting with Ipopt (:mod:`ocp_elastica.baseline`, over step counts) and, where
scipy is installed, scipy's ``solve_bvp`` (:mod:`ocp_elastica.baseline_bvp`, over its tolerances).

Errors are true errors against a reference: the relative energy error |B − B_ref|/|B_ref| and the position
error max |γ(s) − γ_ref(s)|/L over the method's samples (collocation: the solution's uniform samples, which
lie between the nodes; RK4: its own grid points). The reference curve γ_ref is the cvodes integration of the
Euler–Lagrange ODE (:func:`ocp_elastica.integrate.integrate`) with the reference constants. Times are the
build (model, NLP, Ipopt set-up) and the Ipopt run of each method, the fastest of up to 3 repetitions for
runs faster than REPEAT_BUDGET; the collocation's sampling and certificate are not counted. Outputs:
``DIR/bench.csv`` (one row per run), ``DIR/bench.md`` (tables, printed too), ``DIR/bench.png`` (error against
time).
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import math
import os
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from . import cache
from .baseline import shoot
from .baseline_bvp import solve_bvp_baseline
from .curves import geometry_for
from .integrate import integrate
from .outputs import OutputError, prepare_directory, remove_created
from .problem import Problem, load_problem
from .solve import Solver
from .stiffness import make_profile

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"  # the repository's, for an editable install
FIGURE_EIGHT_BL = 56.21980487066069  # B·L of the figure-eight elastica, constant ϱ = 1 (NOTES.md)
TARGETS = (1e-4, 1e-6, 1e-8, 1e-10)
REPEAT_BUDGET = 0.5  # s: fast runs are repeated (up to 3 times) and timed by their fastest repetition
ROUND_OFF = 1e-13  # errors below this (or below 10× the reference's uncertainty) are left out of the orders
COLUMNS = ("case", "method", "scheme", "degree", "size", "status", "iterations", "energy", "energy_error",
           "position_error", "build_seconds", "solve_seconds", "total_seconds")


@dataclass(frozen=True)
class Config:
    """What to run: problem stems (``problems/<stem>.toml``), collocation ``schemes`` × ``degrees`` ×
    ``meshes`` (intervals), RK4 ``steps``, solve_bvp tolerances ``bvp_tols``, and the fine collocation reference (legendre ``reference`` =
    (intervals, degree); the same mesh with radau estimates its uncertainty)."""

    cases: tuple[str, ...]
    schemes: tuple[str, ...] = ("legendre", "radau")
    degrees: tuple[int, ...] = (2, 3, 4, 5, 6)
    meshes: tuple[int, ...] = (8, 16, 32, 64, 128, 256)
    steps: tuple[int, ...] = (50, 100, 200, 400, 800, 1600, 3200)
    reference: tuple[int, int] = (256, 8)
    bvp_tols: tuple[float, ...] = (1e-4, 1e-6, 1e-8, 1e-10)


def configuration(quick: bool) -> Config:
    """The full suite (≈10 min on 2 cores) or the quick one (< 2 min)."""
    cases = ("paper_planar_3fold_k1", "figure_eight", "pinned_pinned", "paper_3d_right_stationary")
    if quick:
        return Config(cases, degrees=(3, 5), meshes=(8, 16, 32, 64), steps=(50, 100, 200, 400, 800, 1600),
                      reference=(128, 8), bvp_tols=(1e-4, 1e-6, 1e-8))
    return Config(cases[:1] + ("paper_planar_5fold_k3",) + cases[1:])


# ----------------------------------------------------------------------------- references
@dataclass(frozen=True)
class Reference:
    """Reference energy, curve ``curve(s) -> positions`` (None: not compared), how they were obtained, and
    their relative uncertainties (0 for closed forms); ``mu`` the conserved μ of a closed space curve (it picks
    the family member for solve_bvp)."""

    energy: float
    curve: Callable[[np.ndarray], np.ndarray] | None
    note: str
    energy_uncertainty: float = 0.0
    position_uncertainty: float = 0.0
    mu: float | None = None

    def floor(self, metric: str) -> float:
        """Errors below this are not resolved by the reference (or by double precision)."""
        return max(ROUND_OFF, 10 * (self.energy_uncertainty if metric == "energy" else self.position_uncertainty))


def _curve(problem: Problem, constants: np.ndarray, x0: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """γ(s) by cvodes from the start state ``x0`` ((θ, x, y) or (γ, T, U)) with the Euler–Lagrange constants."""
    profile = make_profile(problem.stiffness, problem.closed)
    g = geometry_for(problem)
    return lambda s: integrate(g.el_rhs, g.el_states, profile, constants, x0, s)[:, g.position]


def constant_moment_reference(problem: Problem) -> Reference:
    """Closed form of the constant-moment curve (a = 0, ϱκ ≡ c) on whole periods of ϱ = A sin(s + ξ) + c₀:
    ∫ϱ⁻¹ ds = L/√(c₀² − A²), c = 2πk/∫ϱ⁻¹, B = 2π²k²/∫ϱ⁻¹ (NOTES.md); the curve integrates κ = c/ϱ by cvodes,
    whose closure gap |γ(L) − γ(0)|/L (exactly 0) is the position uncertainty."""
    st, L, k = problem.stiffness, problem.length, problem.curve["turning_number"]
    periods = L / (2 * math.pi)
    assert st["profile"] == "sinusoid" and st["wavenumber"] == 1 and abs(periods - round(periods)) < 1e-12
    inverse = L / math.sqrt(st["offset"] ** 2 - st["amplitude"] ** 2)
    c = 2 * math.pi * k / inverse
    curve = _curve(problem, np.array([0.0, 0.0, c]), np.zeros(3))
    gap = float(np.linalg.norm(curve(np.array([0.0, L]))[-1])) / L  # the exact curve closes: cvodes' own error
    return Reference(2 * math.pi ** 2 * k ** 2 / inverse, curve,
                     f"closed form: B = 2π²k²/∫ϱ⁻¹; curve: cvodes on κ = c/ϱ, c = {c:.17g}, a = 0", 0.0, gap)


def figure_eight_reference(problem: Problem) -> Reference:
    """B·L = 32K(E − (1 − m)K), 2E = K (NOTES.md); positions not compared (the start point is a free gauge)."""
    assert problem.stiffness["profile"] == "constant" and problem.curve["turning_number"] == 0
    return Reference(FIGURE_EIGHT_BL * problem.stiffness["value"] / problem.length, None,
                     f"closed form B·L/ϱ = {FIGURE_EIGHT_BL} (elliptic integrals); positions not compared: "
                     "the start point slides freely along the curve")


def fine_reference(problem: Problem, config: Config) -> Reference:
    """A fine legendre collocation solve and the same mesh with radau: energy, constants and start state of the
    legendre solve give the cvodes reference curve. Both at Ipopt's tightest tolerance (solver.tol = 1e-11:
    Ipopt tol 1e-14; at the default the energy of a fine mesh carries ~1e-12 of Ipopt's stopping error), or at
    the problem's own if Ipopt stops short of that. Uncertainties: the difference of the two solves; for
    positions also their re-integration deviation (how consistent the constants are with the curve)."""
    N, d = config.reference
    sols, tols = [], []
    for scheme in ("legendre", "radau"):
        for tol in (1e-11, problem.solver["tol"]):
            sol = Solver(problem.replace(solver__intervals=N, solver__degree=d, solver__scheme=scheme,
                                         solver__tol=tol)).solve()
            if sol.status != "not_converged":
                break
        else:
            raise RuntimeError(f"reference solve of {problem.name} failed: {sol.message}")
        sols.append(sol)
        tols.append(tol)
    curves = [_curve(problem, *_start(problem, sol)) for sol in sols]
    s = np.asarray(sols[0].s)
    gap = float(np.max(np.linalg.norm(curves[1](s) - curves[0](s), axis=1)) / problem.length)
    return Reference(sols[0].energy, curves[0], f"collocation legendre {N}×{d}, solver.tol = {tols[0]:g} "
                     f"(check: radau {N}×{d}, solver.tol = {tols[1]:g})",
                     abs(sols[1].energy - sols[0].energy) / abs(sols[0].energy),
                     max(gap, *(sol.residuals["reintegration"] for sol in sols)), sols[0].multipliers.get("mu"))


def _start(problem: Problem, sol) -> tuple[np.ndarray, np.ndarray]:
    """(Euler–Lagrange constants, start state) of a collocation solution, for :func:`_curve`."""
    return geometry_for(problem).start(sol)


def reference(problem: Problem, config: Config) -> Reference:
    """The problem's closed form when its geometry knows one (:meth:`Geometry.known_solution`), else a fine
    collocation solve."""
    known = geometry_for(problem).known_solution(problem)
    if known == "constant_moment":
        return constant_moment_reference(problem)
    if known == "figure_eight":
        return figure_eight_reference(problem)
    return fine_reference(problem, config)


# ----------------------------------------------------------------------------- runs
def _errors(ref: Reference, L: float, energy: float | None, s: np.ndarray, position: np.ndarray) -> tuple[float, float]:
    e = abs(energy - ref.energy) / abs(ref.energy) if energy is not None and math.isfinite(energy) else math.nan
    position = np.asarray(position, dtype=float)  # a solution's non-finite samples are None: NaN here
    if ref.curve is None or not np.all(np.isfinite(position)):
        return e, math.nan
    return e, float(np.max(np.linalg.norm(position - ref.curve(s), axis=1)) / L)


def _row(case: str, method: str, scheme: str, degree: int | str, size: int, status: str, iterations: int,
         energy: float | None, errors: tuple[float, float], build: float, solve: float) -> dict:
    return dict(zip(COLUMNS, (case, method, scheme, degree, size, status, iterations, energy, *errors, build, solve,
                              build + solve)))


def collocation_run(case: str, problem: Problem, ref: Reference, scheme: str, degree: int, N: int) -> dict:
    """One fixed-mesh solve; status as the Solver reports it (not_certified: Ipopt converged but the curve is
    less accurate than solver.tol)."""
    cache.clear_memory()  # every build is timed cold (a repetition must not reuse the previous one's solver)
    sol = Solver(problem.replace(solver__intervals=N, solver__degree=degree, solver__scheme=scheme)).solve()
    errors = _errors(ref, problem.length, sol.energy, np.asarray(sol.s), np.asarray(sol.position))
    return _row(case, "collocation", scheme, degree, N, sol.status, sol.solver["iterations"], sol.energy, errors,
                sol.solver["build_seconds"], sol.solver["solve_seconds"])


def shooting_run(case: str, problem: Problem, ref: Reference, steps: int) -> dict:
    r = shoot(problem, steps)
    return _row(case, "rk4-shooting", "rk4", "", steps, r.status, r.iterations, r.energy,
                _errors(ref, problem.length, r.energy, r.s, r.position), r.build_seconds, r.solve_seconds)


def bvp_run(case: str, problem: Problem, ref: Reference, tol: float) -> dict:
    r = solve_bvp_baseline(problem, tol, mu=ref.mu)
    return _row(case, "solve_bvp", "lobatto", "", len(r.s), r.status, r.iterations, r.energy,
                _errors(ref, problem.length, r.energy, r.s, r.position), r.build_seconds, r.solve_seconds)


def bvp_available(problem: Problem) -> bool:
    """scipy is installed and the problem has a square solve_bvp form (not the least-squares figure-eight)."""
    try:
        import scipy.integrate  # noqa: F401
    except ImportError:
        return False
    return geometry_for(problem).known_solution(problem) != "figure_eight"


def best_of(run: Callable[[], dict], repeats: int = 3) -> dict:
    """The repetition of ``run`` with the least total time; repeats only while the repetitions so far took
    less than REPEAT_BUDGET seconds, so the timing noise of the fast runs is damped at little cost."""
    rows = [run()]
    while len(rows) < repeats and sum(r["total_seconds"] for r in rows) < REPEAT_BUDGET:
        rows.append(run())
    return min(rows, key=lambda r: r["total_seconds"])


def converged(row: dict) -> bool:
    return row["status"] in ("solved", "not_certified")


def label(row: dict) -> str:
    if row["method"] in PEERS:
        return PEERS[row["method"]]
    return f"{row['scheme']} d={row['degree']}"


PEERS = {"rk4-shooting": "RK4 shooting", "solve_bvp": "scipy solve_bvp"}


# ----------------------------------------------------------------------------- analysis
def orders(rows: list[dict], metric: str, floor: float) -> list[float]:
    """Observed orders −Δlog(error)/Δlog(size) between successive sizes of one series (converged runs with
    errors ≥ ``floor`` only)."""
    pts = sorted((r["size"], r[f"{metric}_error"]) for r in rows if converged(r))
    return [math.log(e0 / e1) / math.log(n1 / n0) for (n0, e0), (n1, e1) in zip(pts, pts[1:])
            if e0 >= floor and e1 >= floor and math.isfinite(e0) and math.isfinite(e1)]


def theory(row: dict, metric: str) -> int:
    if row["method"] in PEERS:
        return 4
    d = int(row["degree"])
    if metric == "position":
        return d + 1
    return 2 * d if row["scheme"] == "legendre" else 2 * d - 1


def fastest(rows: list[dict], metric: str, target: float) -> dict | None:
    ok = [r for r in rows if converged(r) and r[f"{metric}_error"] <= target]
    return min(ok, key=lambda r: r["total_seconds"]) if ok else None


def _series(rows: list[dict]) -> dict[tuple[str, str], list[dict]]:
    out: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        out.setdefault((r["case"], label(r)), []).append(r)
    return out


def _fmt(x: float | None, spec: str = ".2e") -> str:
    return "—" if x is None or not math.isfinite(x) else format(x, spec)


def machine() -> str:
    import casadi

    return (f"{platform.platform()}, {os.cpu_count()} CPUs ({platform.processor() or platform.machine()}), "
            f"Python {platform.python_version()}, CasADi {casadi.__version__}, NumPy {np.__version__}")


def _equal_accuracy(case: str, case_rows: list[dict], ref: Reference) -> list[str]:
    """The rows of the equal-accuracy table of one case: for each error metric and target above the
    reference's floor, the fastest collocation run reaching it and the fastest of each peer, with the ratios."""
    out = []
    for metric in ("energy", "position"):
        if metric == "position" and ref.curve is None:
            continue
        for target in TARGETS:
            if target < ref.floor(metric):
                continue
            ours = fastest([r for r in case_rows if r["method"] == "collocation"], metric, target)
            what = f"{label(ours)}, N={ours['size']}" if ours else "not reached"
            cells = [f"{case} | {metric} | {target:.0e} | {what} | {_fmt(ours and ours['total_seconds'], '.3f')}"]
            for method, unit in (("rk4-shooting", "steps"), ("solve_bvp", "nodes")):
                peer = fastest([r for r in case_rows if r["method"] == method], metric, target)
                ratio = _fmt(ours["total_seconds"] / peer["total_seconds"], ".3g") if ours and peer else "—"
                ran = any(r["method"] == method for r in case_rows)
                peer_what = f"{peer['size']} {unit}" if peer else ("not reached" if ran else "not run")
                cells.append(f"{peer_what} | {_fmt(peer and peer['total_seconds'], '.3f')} | {ratio}")
            out.append("| " + " | ".join(cells) + " |")
    return out


def markdown(rows: list[dict], refs: dict[str, Reference], config: Config, wall: float) -> str:
    """The benchmark report (Markdown): the references, the equal-accuracy table, the failed runs, the observed
    convergence orders and every run."""
    out = ["# Benchmark: direct collocation vs RK4 single shooting and scipy's solve_bvp", "",
           f"Machine: {machine()}. Benchmark wall time {wall:.1f} s.", "",
           "Errors: energy |B − B_ref|/|B_ref|; position max |γ − γ_ref|/L over the method's samples (collocation: "
           "the solution's uniform samples, between nodes; RK4: its grid points; solve_bvp: its final mesh nodes). "
           "Time: build + solve (Ipopt, or solve_bvp's Newton iterations on its adaptive mesh) "
           f"(seconds; runs faster than {REPEAT_BUDGET:g} s are repeated up to 3 times and the fastest counts; every "
           "build is cold, the solver cache is off; the collocation's sampling and certificate are not counted). "
           "Status "
           "`not_certified`: Ipopt converged, the curve is less accurate than the certificate tolerance (counted as "
           "converged); `not_converged`: Ipopt failed (never counted).", "",
           "## References", "", "| case | reference | B_ref | uncertainty (energy / position) |", "|---|---|---|---|"]
    for case, ref in refs.items():
        out.append(f"| {case} | {ref.note} | {ref.energy:.16g} | {_fmt(ref.energy_uncertainty)} / "
                   f"{_fmt(ref.position_uncertainty) if ref.curve else '—'} |")
    out += ["", "## Equal accuracy: fastest run reaching the target", "",
            "| case | error | target | collocation (fastest) | time [s] | RK4 shooting (fastest) | time [s] | "
            "ours / RK4 | solve_bvp (fastest) | time [s] | ours / solve_bvp |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for case in refs:
        out += _equal_accuracy(case, [r for r in rows if r["case"] == case], refs[case])
    failed = [r for r in rows if not converged(r)]
    out += ["", f"Runs that did not converge: {len(failed)} of {len(rows)}"
            + (": " + "; ".join(f"{r['case']} {label(r)} N={r['size']} ({r['iterations']} iterations)" for r in failed)
               if failed else "") + "."]
    out += ["", "## Observed convergence orders", "",
            "Slopes −Δlog(error)/Δlog(N) between successive meshes (N intervals, RK4 steps or solve_bvp's final "
            f"nodes), leaving out errors below max({ROUND_OFF:g}, 10 × the reference's uncertainty). Theory: energy "
            "2d (Legendre), 2d − 1 (Radau), 4 (RK4, solve_bvp); positions at the samples d + 1 (collocation), 4 "
            "(RK4, solve_bvp).", "",
            "| case | method | energy: theory | energy: observed | position: theory | position: observed |",
            "|---|---|---|---|---|---|"]
    for (case, name), series in _series(rows).items():
        ref = refs[case]
        obs = {m: ", ".join(f"{o:.2f}" for o in orders(series, m, ref.floor(m))) or "—"
               for m in ("energy", "position")}
        if ref.curve is None:
            obs["position"] = "not compared"
        out.append(f"| {case} | {name} | {theory(series[0], 'energy')} | {obs['energy']} | "
                   f"{theory(series[0], 'position')} | {obs['position']} |")
    out += ["", "## Runs", "", "| case | method | N / steps | status | iter | energy | energy error | position error | "
            "build [s] | solve [s] | total [s] |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['case']} | {label(r)} | {r['size']} | {r['status']} | {r['iterations']} | "
                   f"{_fmt(r['energy'], '.14g')} | {_fmt(r['energy_error'])} | {_fmt(r['position_error'])} | "
                   f"{r['build_seconds']:.3f} | {r['solve_seconds']:.3f} | {r['total_seconds']:.3f} |")
    return "\n".join(out) + "\n"


def plot(rows: list[dict], refs: dict[str, Reference], path: Path) -> Path:
    """Error against total time, log-log: one panel per case and error kind, one line per method/degree."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter, LogLocator

    cases = list(refs)
    fig, axes = plt.subplots(2, len(cases), figsize=(4.2 * len(cases), 7.5), squeeze=False)
    degrees = sorted({r["degree"] for r in rows if r["method"] == "collocation"})
    colours = {d: plt.cm.viridis(i / max(len(degrees) - 1, 1)) for i, d in enumerate(degrees)}
    for j, case in enumerate(cases):
        for i, metric in enumerate(("energy", "position")):
            ax = axes[i, j]
            ax.set_title(f"{case}: {metric}", fontsize=9)
            if metric == "position" and refs[case].curve is None:
                ax.text(0.5, 0.5, "not compared", ha="center", va="center", transform=ax.transAxes)
                ax.set_axis_off()
                continue
            for (c, name), series in _series(rows).items():
                pts = [(r["total_seconds"], max(r[f"{metric}_error"], 1e-16))
                       for r in sorted(series, key=lambda r: r["size"])
                       if c == case and converged(r) and math.isfinite(r[f"{metric}_error"])]
                if not pts:
                    continue
                r0 = series[0]
                if r0["method"] in PEERS:
                    style = dict(color="black" if r0["method"] == "rk4-shooting" else "tab:red", lw=2,
                                 marker="s" if r0["method"] == "rk4-shooting" else "D")
                else:
                    style = dict(color=colours[r0["degree"]], marker="o" if r0["scheme"] == "legendre" else "^",
                                 ls="-" if r0["scheme"] == "legendre" else "--")
                ax.loglog(*zip(*pts), label=name, ms=4, **style)
            ax.xaxis.set_minor_locator(LogLocator(subs=(2, 5)))
            for which in ("major", "minor"):
                ax.tick_params(axis="x", which=which, labelsize=7)
            ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            ax.xaxis.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            ax.set_xlabel("build + solve [s] (points: refinement)")
            ax.set_ylabel(f"{metric} error")
            ax.grid(True, which="both", alpha=0.3)
            if i == 0 and j == 0:
                ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------- entry points
def command(args: argparse.Namespace) -> int:
    """Run the benchmark from the parsed ``ocp-elastica bench`` options (``quick``, ``output_dir``,
    ``problems``)."""
    return run(args.quick, Path(args.output_dir), problems=args.problems)


def problems_directory(given: str | Path | None) -> Path | None:
    """Where the benchmark's problem files are: ``given``, else ``./problems`` when it holds them, else the
    repository's next to the package; None when none of these has them."""
    wanted = configuration(False).cases
    candidates = [Path(given)] if given is not None else [Path("problems"), PROBLEMS]
    for directory in candidates:
        if all((directory / f"{case}.toml").is_file() for case in wanted):
            return directory
    return None


def run(quick: bool, out_dir: Path, config: Config | None = None, problems: str | Path | None = None) -> int:
    """Run the suite (``config`` overrides the quick/full choice) on the problem files in ``problems`` (see
    :func:`problems_directory`), write DIR/bench.{csv,md,png} and print the Markdown; returns the exit code
    (0 done; 1 a reference could not be computed, nothing written; 2 the problem files were not found or the
    output folder is unusable, found before the run)."""
    directory = problems_directory(problems)
    if directory is None:
        missing = [f"{case}.toml" for case in configuration(False).cases
                   if problems is not None and not (Path(problems) / f"{case}.toml").is_file()]
        where = f" ({problems} has no {', '.join(missing)})" if missing else ""
        print(f"ocp-elastica bench: the shipped problem files were not found{where}: run it from the repository "
              "root (it reads problems/*.toml) or pass --problems DIR", file=sys.stderr)
        return 2
    try:
        created = prepare_directory(out_dir)
    except OutputError as exc:
        print(f"ocp-elastica bench: {exc}", file=sys.stderr)
        return 2
    with _no_disk_cache():
        code = _run(config or configuration(quick), Path(out_dir), directory)
    if code:
        remove_created(created)
    return code


@contextlib.contextmanager
def _no_disk_cache():
    """Builds are timed cold: no solver loaded from the disk cache (ocp_elastica.cache) while benchmarking."""
    previous = os.environ.get(cache.ENV_DIRECTORY)
    os.environ[cache.ENV_DIRECTORY] = "off"
    try:
        yield
    finally:
        if previous is None:
            del os.environ[cache.ENV_DIRECTORY]
        else:
            os.environ[cache.ENV_DIRECTORY] = previous


def _run(config: Config, out_dir: Path, directory: Path) -> int:
    t0 = time.perf_counter()
    problems = {case: load_problem(directory / f"{case}.toml") for case in config.cases}
    shoot(problems[config.cases[0]], 10)  # warm-up: loads the Ipopt plugin before anything is timed
    try:
        refs = {case: reference(p, config) for case, p in problems.items()}
    except RuntimeError as exc:
        print(f"ocp-elastica bench: {exc}")
        return 1
    rows = []
    for case, p in problems.items():
        for scheme in config.schemes:
            for degree in config.degrees:
                rows += [best_of(lambda: collocation_run(case, p, refs[case], scheme, degree, N))
                         for N in config.meshes]
        rows += [best_of(lambda: shooting_run(case, p, refs[case], steps)) for steps in config.steps]
        if bvp_available(p):
            rows += [best_of(lambda: bvp_run(case, p, refs[case], tol)) for tol in config.bvp_tols]
    out_dir.mkdir(parents=True, exist_ok=True)
    with open(out_dir / "bench.csv", "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    plot(rows, refs, out_dir / "bench.png")
    text = markdown(rows, refs, config, time.perf_counter() - t0)
    (out_dir / "bench.md").write_text(text, encoding="utf-8")
    print(text)
    return 0
