"""Parameter sweeps: one problem solved over a grid (or a zip) of values of some of its numeric fields.

Data flow: base problem + ``Vary`` specs → :func:`plan_sweep` (every point validated, ordered, nothing
written) → workers (this process, a spawn process pool, or a Dask cluster) solve the points → the
coordinator writes each point's solution JSON atomically as it arrives → ``sweep.csv``, ``sweep.npz`` and
``sweep.png`` are written from the rows of all finished points.

Every point is solved by :func:`ocp_elastica.refinement.solve`, with the same status, certificate and error
estimate as a single solve; only its starts differ: a worker keeps the solvers it built (keyed by the NLP
structure and the mesh) and re-solves them with the next point's parameter values, warm-started from the
previous point, and a point of a new structure starts from the last solution of the same variable layout.
Points are ordered so that neighbours follow each other (a snake through the grid) and handed out in
contiguous chunks.
"""

from __future__ import annotations

import argparse
import copy
import csv
import dataclasses
import difflib
import io
import itertools
import json
import math
import numbers
import os
import re
import socket
import sys
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from . import expr
from .outputs import folder, not_a_folder
from .plain import plain
from .progress import INTERVAL
from .problem import Problem, ProblemError, problem_from_dict
from .solution import Solution, write_atomic, write_json

LARGE_SWEEP = 100_000
"""Sweeps with more points than this need ``yes=True`` (``--yes``)."""
CHUNKS_PER_WORKER = 4  # contiguous chunks per worker and structure group: balance against warm-start runs
MAX_CHUNK = 64  # points of one local chunk
DASK_CHUNK = 8  # points of one Dask task: its results arrive (and are written) when the task finishes
KEEP_SOLVERS = 4  # built solvers a worker keeps (least recently used dropped first)
CONNECT_TIMEOUT = 3.0  # seconds to reach a Dask scheduler
PROGRESS_INTERVAL = INTERVAL  # seconds between progress lines: the solver's (progress.INTERVAL)
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "VECLIB_MAXIMUM_THREADS",
                    "NUMEXPR_NUM_THREADS")
STATUSES = ("solved", "not_certified", "not_converged", "invalid", "error", "missing")
"""Point statuses in the table: those of a solve, "invalid" (the combination of values is not a valid
problem), "error" (the solve raised or its worker died) and "missing" (not computed yet)."""
CONSTANTS = ("a1", "a2", "a3", "b1", "b2", "b3", "c", "mu")


class SweepError(ValueError):
    """Invalid sweep input: ``argument`` (e.g. ``--vary stiffness.amplitude=1:0:5``) and the message."""

    def __init__(self, argument: str, message: str):
        self.argument, self.message = argument, message
        super().__init__(f"{argument}: {message}" if argument else message)


# ----------------------------------------------------------------------------------------- specification
@dataclass(frozen=True)
class Vary:
    """One varied field: ``name`` dotted as in the problem file (``stiffness.amplitude``, ``curve.length``;
    list elements by index: ``ends.end.position[0]``, ``stiffness.bumps[1].width``), ``count`` equally spaced
    values from ``start`` to ``stop`` (both included; ``count = 1`` needs ``start = stop``)."""

    name: str
    start: float
    stop: float
    count: int

    def __post_init__(self) -> None:
        for key in ("start", "stop", "count"):  # numpy numbers as Python ones (checked by checked())
            object.__setattr__(self, key, plain(getattr(self, key)))

    @classmethod
    def parse(cls, text: str) -> "Vary":
        """``NAME=START:STOP:COUNT``; START and STOP may be arithmetic (``2*pi``). Raises :class:`SweepError`."""
        arg = f"--vary {text}"
        match = re.fullmatch(r"\s*([^=\s]+)\s*=\s*([^:]+):([^:]+):([^:]+)", text)
        if not match:
            raise SweepError(arg, "expected NAME=START:STOP:COUNT, e.g. stiffness.amplitude=0.2:1.2:11")
        name, start, stop, count = match.groups()
        try:
            lo, hi = expr.evaluate(start), expr.evaluate(stop)
        except ValueError as exc:
            raise SweepError(arg, f"START and STOP must be numbers or arithmetic like 2*pi ({exc})") from None
        if not re.fullmatch(r"\s*[+-]?\d+\s*", count):
            raise SweepError(arg, f"COUNT must be a positive integer, got {count.strip()!r}")
        return cls(name, lo, hi, int(count)).checked(arg)

    def checked(self, arg: str | None = None) -> "Vary":
        """This spec if its range is usable, else :class:`SweepError`."""
        for what, x, kind in (("START", self.start, numbers.Real), ("STOP", self.stop, numbers.Real),
                              ("COUNT", self.count, numbers.Integral)):
            if isinstance(x, bool) or not isinstance(x, kind):
                raise SweepError(arg or f"--vary {self.name}",
                                 f"{what} must be {'an integer' if what == 'COUNT' else 'a number'}, got {x!r}")
        arg = arg or f"--vary {self}"
        if not (math.isfinite(self.start) and math.isfinite(self.stop)):
            raise SweepError(arg, "START and STOP must be finite")
        if self.count <= 0:
            raise SweepError(arg, f"COUNT must be at least 1, got {self.count}")
        if self.start > self.stop:
            raise SweepError(arg, f"reversed range: START = {self.start:g} > STOP = {self.stop:g}")
        if self.start == self.stop and self.count > 1:
            raise SweepError(arg, f"empty range: START = STOP = {self.start:g} gives one value, not {self.count}")
        if self.start < self.stop and self.count == 1:
            raise SweepError(arg, "COUNT = 1 gives one value: write START = STOP, or use COUNT ≥ 2")
        return self

    def values(self) -> np.ndarray:
        """The ``count`` values of the field, evenly spaced from ``start`` to ``stop`` (both included)."""
        return np.linspace(self.start, self.stop, self.count)

    def __str__(self) -> str:
        return f"{self.name}={self.start:.17g}:{self.stop:.17g}:{self.count}"


def _tokens(name: str) -> list[str | int]:
    """``ends.end.position[0]`` → ["ends", "end", "position", 0]; ValueError if malformed."""
    out: list[str | int] = []
    for part in name.split("."):
        match = re.fullmatch(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)", part)
        if not match:
            raise ValueError(part)
        out.append(match.group(1))
        out.extend(int(i) for i in re.findall(r"\[(\d+)\]", match.group(2)))
    return out


def _lookup(data: Any, tokens: list[str | int]) -> Any:
    for t in tokens:
        if isinstance(t, int):
            if not isinstance(data, list) or t >= len(data):
                raise KeyError(t)
        elif not isinstance(data, dict) or t not in data:
            raise KeyError(t)
        data = data[t]
    return data


def numeric_fields(data: dict, prefix: str = "") -> list[str]:
    """The dotted names of every numeric field of a problem dict (``Problem.to_dict()``)."""
    out: list[str] = []
    items = data.items() if isinstance(data, dict) else enumerate(data)
    for key, value in items:
        name = f"{prefix}[{key}]" if isinstance(key, int) else (f"{prefix}.{key}" if prefix else key)
        if isinstance(value, (dict, list)):
            out.extend(numeric_fields(value, name))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out.append(name)
    return out


def _check_name(vary: Vary, data: dict) -> bool:
    """Whether the field is an integer; :class:`SweepError` if it does not exist or is not numeric."""
    arg = f"--vary {vary.name}"
    try:
        value = _lookup(data, _tokens(vary.name))
    except (ValueError, KeyError):
        names = numeric_fields(data)
        close = [n for n in names if n.endswith(vary.name.split(".")[-1])][:3] or \
            difflib.get_close_matches(vary.name, names, n=1, cutoff=0.8)
        hint = f"did you mean {', '.join(close)}?" if close else f"numeric fields: {', '.join(names)}"
        raise SweepError(arg, f"no such field in this problem; {hint}") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SweepError(arg, f"not a numeric field (it holds {type(value).__name__} {value!r})")
    if isinstance(value, int):
        values = vary.values()
        if np.any(np.abs(values - np.round(values)) > 1e-9):
            raise SweepError(f"--vary {vary}", f"{vary.name} is an integer field: START, STOP and COUNT must give "
                             f"whole numbers, got {', '.join(f'{v:g}' for v in values[:4])}…")
        return True
    return False


def check_table(table: Any, data: dict) -> dict:
    """Validate a problem file's ``[sweep]`` table (``vary = ["NAME=START:STOP:COUNT", ...]``, ``combine =
    "grid" | "zip"``) against the problem dict ``data``; returns it normalised. Raises :class:`SweepError`
    whose ``argument`` is the key (``vary`` or ``combine``)."""
    if not isinstance(table, dict):
        raise SweepError("", "expected a table with vary = [...] and combine")
    for key in table:
        if key not in ("vary", "combine"):
            close = difflib.get_close_matches(str(key)[:100], ("vary", "combine"), n=1, cutoff=0.6)
            raise SweepError(key, f"unknown key; did you mean '{close[0]}'?" if close else
                             "unknown key; allowed: vary, combine")
    raw = table.get("vary")
    if not isinstance(raw, list) or not raw or not all(isinstance(v, str) for v in raw):
        raise SweepError("vary", 'expected a non-empty list of "NAME=START:STOP:COUNT" strings')
    combine = table.get("combine", "grid")
    if combine not in ("grid", "zip"):
        raise SweepError("combine", f"expected grid or zip, got {combine!r}")
    try:
        varies = [Vary.parse(v) for v in raw]
        _check_varies(varies, combine, data)
    except SweepError as exc:
        raise SweepError("vary", f"{exc.argument.removeprefix('--vary ')}: {exc.message}") from None
    return {"vary": list(raw), "combine": combine}


def _check_varies(varies: Sequence[Vary], combine: str, data: dict) -> list[bool]:
    names = [v.name for v in varies]
    for name in names:
        if names.count(name) > 1:
            raise SweepError(f"--vary {name}", "given more than once")
    if combine == "zip" and len({v.count for v in varies}) > 1:
        raise SweepError("--zip", "every --vary needs the same COUNT, got "
                         + ", ".join(f"{v.name}: {v.count}" for v in varies))
    return [_check_name(v, data) for v in varies]


# ----------------------------------------------------------------------------------------- plan
@dataclass
class Point:
    """One point: its index (row of the table, in the order of the grid, last --vary fastest), the values
    of the varied fields, the changes for ``Problem.replace`` and its variable layout (see :func:`_layout`).
    The point's problem is validated by the worker that solves it (an invalid one is recorded as such)."""

    index: int
    values: dict[str, float]
    changes: dict[str, Any]
    group: tuple = ()


@dataclass
class SweepPlan:
    """A validated sweep: base problem (without its [sweep] table), varied fields, ``combine``, grid shape
    (None for a zip), points in index order and the solving order (indices)."""

    problem: Problem
    varies: tuple[Vary, ...]
    combine: str
    shape: tuple[int, ...] | None
    points: list[Point]
    order: list[int]

    def manifest(self) -> dict:
        """What identifies the sweep in its output directory (a rerun must match it)."""
        return {"problem": self.problem.to_dict(), "vary": [str(v) for v in self.varies], "combine": self.combine,
                "points": len(self.points)}


def plan_sweep(problem: Problem, vary: Sequence[Vary | str] | None = None, combine: str | None = None,
               yes: bool = False) -> SweepPlan:
    """Validate the sweep (nothing is solved or written). ``vary`` defaults to the problem's ``[sweep]``
    table, ``combine`` ("grid": every combination; "zip": the i-th values together) to "grid" (to the table's
    when ``vary`` is the table's: given specs replace the whole table). Raises :class:`SweepError` for bad input. A point whose values make an invalid problem (found by
    its worker) is recorded as "invalid"; it does not stop the sweep."""
    table = problem.sweep or {}
    if isinstance(vary, (str, Vary)):
        raise SweepError("--vary", f"expected a list of specs, got the single {type(vary).__name__} {str(vary)!r}: "
                         "write [spec]")
    if vary is None or len(vary) == 0:
        if not table:
            raise SweepError("--vary", "nothing to vary: give --vary NAME=START:STOP:COUNT or a [sweep] table")
        vary = table["vary"]
        combine = combine or table.get("combine", "grid")  # the table's combine goes with the table's specs only
    combine = combine or "grid"
    if combine not in ("grid", "zip"):
        raise SweepError("combine", f"expected grid or zip, got {combine!r}")
    varies = tuple(v if isinstance(v, Vary) else Vary.parse(v) for v in vary)
    for v in varies:
        v.checked()
    base = dataclasses.replace(problem, sweep=None)
    data = base.to_dict()
    integer = _check_varies(varies, combine, data)
    counts = [v.count for v in varies]
    total = math.prod(counts) if combine == "grid" else counts[0]
    if total > LARGE_SWEEP and not yes:
        raise SweepError("--yes", f"the sweep has {total:,} points (more than {LARGE_SWEEP:,}): pass --yes to run it")
    columns = [[int(round(x)) if is_int else float(x) for x in v.values()] for v, is_int in zip(varies, integer)]
    combos = itertools.product(*columns) if combine == "grid" else zip(*columns)
    points = [_point(i, data, varies, combo) for i, combo in enumerate(combos)]
    shape = tuple(counts) if combine == "grid" else None
    return SweepPlan(base, varies, combine, shape, points, _solving_order(points, shape))


def _point(index: int, data: dict, varies: Sequence[Vary], combo: Sequence[float]) -> Point:
    new = copy.deepcopy(data)
    roots: dict[str, list[str | int]] = {}
    for v, value in zip(varies, combo):
        tokens = _tokens(v.name)
        parent = _lookup(new, tokens[:-1])
        parent[tokens[-1]] = value
        head = list(itertools.takewhile(lambda t: isinstance(t, str), tokens))
        roots["__".join(head)] = head
    changes = {key: _lookup(new, head) for key, head in roots.items()}
    values = {v.name: value for v, value in zip(varies, combo)}
    return Point(index, values, changes, group=_layout(new))


def _layout(data: dict) -> tuple:
    """What fixes the NLP's variable layout (so that one point's solution can start another's solve), from a
    problem dict (``Problem.to_dict()``): the structure less the parameters baked into it (holonomy value,
    profile, mesh)."""
    c = data.get("curve", {})
    ends = tuple((w, tuple(sorted(k for k, v in e.items() if v is not None)))
                 for w, e in sorted(data.get("ends", {}).items()))
    return (c.get("dimension"), c.get("closed"), c.get("holonomy") is None, data.get("solver", {}).get("mode"), ends)


def _solving_order(points: list[Point], shape: tuple[int, ...] | None) -> list[int]:
    """Indices grouped by variable layout, each group in snake order through the grid (each step changes
    one value by one grid step) or in the zip's order."""
    if shape is None:
        snake = [p.index for p in points]
    else:
        snake = [int(np.ravel_multi_index(idx, shape)) for idx in _snake(shape)]
    groups: OrderedDict[tuple, list[int]] = OrderedDict()
    for i in snake:
        groups.setdefault(points[i].group, []).append(i)
    return [i for group in groups.values() for i in group]


def _snake(shape: tuple[int, ...]) -> Iterable[tuple[int, ...]]:
    if len(shape) == 1:
        yield from ((i,) for i in range(shape[0]))
        return
    for i in range(shape[0]):
        inner = list(_snake(shape[1:]))
        yield from ((i, *rest) for rest in (inner if i % 2 == 0 else inner[::-1]))


# ----------------------------------------------------------------------------------------- worker side
class PointSolver:
    """Solves points of one sweep in one worker, keeping built solvers for re-solves.

    Solvers are kept per (NLP structure, mesh), at most :data:`KEEP_SOLVERS`; a kept one is re-solved with
    the point's changes (warm-started from its previous point); a point of a new structure starts from the
    last converged solver of the same variable layout on the same first mesh."""

    def __init__(self, worker: str):
        self.worker, self.count = worker, 0
        self.base_key: str | None = None
        self.base: Problem | None = None
        self.solvers: OrderedDict[tuple, Any] = OrderedDict()
        self.last: OrderedDict[tuple, Any] = OrderedDict()

    def run(self, base: dict, source: str, item: dict) -> tuple[dict, Solution | None]:
        """Solve one point (``item``: ``index``, ``values``, ``changes``); returns its table row and the
        solution (None when none could be computed). Never raises except for KeyboardInterrupt."""
        t0 = time.perf_counter()
        try:
            key = json.dumps(base, sort_keys=True)
            if key != self.base_key:
                self.base, self.base_key = problem_from_dict(base, source), key
                self.solvers.clear()
                self.last.clear()
            problem = self.base.replace(**item["changes"])
        except ProblemError as exc:
            return failure_row(item, "invalid", str(exc), self.worker), None
        from .interrupt import interruptible

        # Ctrl-C may land in a CasADi callback (the certificate's cvodes), which turns it into a failed
        # integration: interruptible() raises KeyboardInterrupt after a SIGINT, whatever the block returned
        with interruptible():
            try:
                sol = self._solve(problem, item["changes"])
            except KeyboardInterrupt:
                raise
            except ProblemError as exc:
                return failure_row(item, "invalid", str(exc), self.worker), None
            except Exception as exc:
                return failure_row(item, "error", f"{type(exc).__name__}: {exc}", self.worker), None
        self.count += 1
        row = {**solution_row(item, sol, self.worker, time.perf_counter() - t0), "worker_points": self.count}
        return row, dataclasses.replace(sol, extra={**sol.extra, "sweep": row})

    def _solve(self, problem: Problem, changes: dict) -> Solution:
        from .refinement import solve
        from .solve import Solver, _structure

        # from the point's own guesses, as oe.solve, no warm start: a varied guess (initial.*) or the tries'
        guessed = any(key.split("__")[0] == "initial" for key in changes)
        if guessed or problem.initial.get("tries", 1) > 1:
            return solve(problem)
        structure, layout = _structure(problem), _layout(problem.to_dict())

        def step(p: Problem, mesh: np.ndarray | None, start: Any) -> tuple[Any, Solution]:
            # only uniform meshes are kept (the first mesh and its halvings): graded ones are the point's own
            intervals = p.solver["intervals"] if mesh is None else len(mesh) - 1
            uniform = mesh is None or np.allclose(np.diff(mesh), 1.0 / intervals, rtol=0, atol=1e-14)
            key = (structure, intervals)
            solver = self.solvers.get(key) if uniform else None
            if solver is not None:
                self.solvers.move_to_end(key)
                sol = solver.solve(**changes)
            else:
                if start is None and uniform:
                    start = self.last.get((layout, intervals))
                solver = Solver(p, mesh, start=start)
                sol = solver.solve()
                if uniform:
                    _keep(self.solvers, key, solver)
            if uniform and sol.status != "not_converged":
                _keep(self.last, (layout, intervals), solver)
            return solver, sol

        return solve(problem, step)


def _keep(cache: OrderedDict, key: tuple, value: Any) -> None:
    cache[key] = value
    cache.move_to_end(key)
    while len(cache) > KEEP_SOLVERS:
        cache.popitem(last=False)


def solution_row(item: dict, sol: Solution, worker: str, seconds: float) -> dict:
    """The table row of a solved point (see the README for the columns)."""
    m = sol.multipliers
    a = list(m.get("a") or []) + [None] * 3
    b = list(m.get("b") or []) + [None] * 3
    est = sol.error_estimate or {}
    return {**item["values"], "status": sol.status, "energy": sol.energy,
            "a1": a[0], "a2": a[1], "a3": a[2] if len(a) > 2 else None,
            "b1": b[0], "b2": b[1], "b3": b[2], "c": m.get("c"), "mu": m.get("mu"),
            "turning_number": sol.turning_number, "holonomy": sol.holonomy,
            "stability_index": (sol.stability or {}).get("index"),
            "iterations": sol.solver.get("iterations"), "intervals": sol.solver.get("intervals"),
            "error_position": est.get("position"), "error_energy": est.get("energy"),
            "build_seconds": sol.solver.get("build_seconds"), "solve_seconds": sol.solver.get("solve_seconds"),
            "seconds": seconds, "rss_mb": resident_mb(), "worker": worker, "point": item["index"],
            "message": sol.message}


def resident_mb() -> float | None:
    """This process's resident memory in MB (Linux /proc; None elsewhere)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6
    except (OSError, ValueError, IndexError):
        return None


def failure_row(item: dict, status: str, message: str, worker: str) -> dict:
    """The table row of a point without a solution ("invalid" or "error")."""
    empty = dict.fromkeys(("energy", *CONSTANTS, "turning_number", "holonomy", "stability_index", "iterations",
                           "intervals",
                           "error_position", "error_energy", "build_seconds", "solve_seconds", "seconds", "rss_mb",
                           "worker_points"))
    return {**item["values"], "status": status, **empty, "worker": worker, "point": item["index"],
            "message": message}


def _item(point: Point) -> dict:
    return {"index": point.index, "values": point.values, "changes": point.changes}


def _limit_threads() -> None:
    for name in THREAD_VARIABLES:
        os.environ[name] = "1"


def _process_main(wid: int, base: dict, source: str, directory: str, tasks: Any, results: Any) -> None:
    """A local worker process: solve chunks from ``tasks`` until None, writing each point's file into the sweep
    ``directory`` and reporting its row to ``results``."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the coordinator handles Ctrl-C and ends the workers
    _limit_threads()
    solver = PointSolver(f"{socket.gethostname()}:{os.getpid()}")
    coordinator = os.getppid()
    while True:
        results.put(("idle", wid))
        chunk = _next_chunk(tasks, coordinator)
        if chunk is None:
            break
        cid, items = chunk
        results.put(("chunk", wid, cid))
        for item in items:
            if os.getppid() != coordinator:
                break
            results.put(("start", wid, item["index"]))
            row, sol = solver.run(base, source, item)
            SweepDirectory(directory).write_point(row, sol)
            results.put(("done", wid, row))
    if os.getppid() != coordinator:
        results.cancel_join_thread()  # nobody reads the results: do not wait at exit to flush them


def _next_chunk(tasks: Any, coordinator: int) -> Any:
    """The next chunk (None: stop), or None once the coordinator process is gone (killed, e.g. by SIGTERM or
    SIGKILL, without ending its workers): a worker never outlives it."""
    import queue

    while os.getppid() == coordinator:
        try:
            return tasks.get(timeout=1.0)
        except queue.Empty:
            continue
    return None


_DASK_STATE: dict[int, PointSolver] = {}
_DASK_LOCK = threading.Lock()  # one task at a time in a worker process (see _dask_chunk)


def _dask_chunk(base: dict, source: str, items: list[dict]) -> list[tuple[dict, Solution | None]]:
    """A Dask task: solve ``items`` in order (plain dicts in, rows and solutions out). The tasks of one worker
    process run one at a time, whatever its thread count: concurrent solves are safe (solvers and integrators
    are kept per thread) but, on a worker's cores, no faster (README, Sweeps)."""
    with _DASK_LOCK:
        _limit_threads()
        solver = _DASK_STATE.get(threading.get_ident())
        if solver is None:
            solver = _DASK_STATE[threading.get_ident()] = PointSolver(f"{socket.gethostname()}:{os.getpid()}")
        return [solver.run(base, source, item) for item in items]


# ----------------------------------------------------------------------------------------- output
class SweepDirectory:
    """The output directory: ``sweep.json`` (what was swept), ``points/p<index>.json`` (one per finished
    point: its solution with a ``sweep`` row, or a failure record), ``sweep.csv``, ``sweep.npz``, ``sweep.png``."""

    def __init__(self, path: str | Path):
        self.path = Path(path)

    def point_path(self, index: int) -> Path:
        return self.path / "points" / f"p{index:07d}.json"

    def check(self, plan: SweepPlan) -> None:
        """:class:`SweepError` if the directory holds a different sweep, or a folder or file where the sweep's
        files or its ``points`` folder go, or if it cannot be a folder (it, or a parent, is a file)."""
        refused = not_a_folder(self.path)
        if refused:
            raise SweepError("-o", refused)
        for name in ("sweep.json", "sweep.csv", "sweep.npz", "sweep.png"):
            if (self.path / name).is_dir():
                raise SweepError("-o", f"{self.path / name} is a folder, where the sweep writes a file: remove it "
                                 "or choose another directory")
        if (self.path / "points").exists() and not (self.path / "points").is_dir():
            raise SweepError("-o", f"{self.path / 'points'} is not a folder, where the sweep writes its points: "
                             "remove it or choose another directory")
        manifest = self.path / "sweep.json"
        if not manifest.exists():
            return
        try:
            old = json.loads(manifest.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            raise SweepError("-o", f"{manifest} is not readable: remove it or choose another directory") from None
        if old != json.loads(json.dumps(plan.manifest())):
            raise SweepError("-o", f"{self.path} holds another sweep (its sweep.json differs in the problem, the "
                             "--vary specs or the combination): choose another directory or remove it")

    def start(self, plan: SweepPlan) -> None:
        write_json(self.path / "sweep.json", plan.manifest())

    def finished(self, plan: SweepPlan) -> dict[int, dict]:
        """Rows of the points already written (unreadable files count as missing)."""
        rows: dict[int, dict] = {}
        folder = self.path / "points"
        if not folder.is_dir():
            return rows
        for path in folder.glob("p*.json"):
            try:
                index = int(path.stem[1:])
            except ValueError:
                continue
            row = self.read_row(index)
            if row is not None and 0 <= index < len(plan.points):
                rows[index] = row
        return rows

    def read_row(self, index: int) -> dict | None:
        """The table row in a point's file, or None if it has none (missing, partial or foreign)."""
        try:
            row = json.loads(self.point_path(index).read_text(encoding="utf-8"))["sweep"]
        except (OSError, ValueError, KeyError, TypeError):
            return None
        return row if isinstance(row, dict) and row.get("point") == index else None

    def write_point(self, row: dict, sol: Solution | None) -> None:
        path = self.point_path(row["point"])
        if sol is not None:
            sol.save(path)
        else:
            write_json(path, {"status": row["status"], "message": row["message"], "sweep": row})

    def write_table(self, plan: SweepPlan, rows: dict[int, dict], plot: bool = True) -> list[Path]:
        """``sweep.csv`` and ``sweep.npz`` (one row per point, missing points with status "missing") and the
        figure; returns the paths written."""
        names = [v.name for v in plan.varies]
        template = failure_row({"values": {}, "index": 0}, "", "", "")
        columns = names + [k for k in template if k not in names]
        table = []
        for p in plan.points:
            row = rows.get(p.index) or failure_row(_item(p), "missing", "not computed yet", "")
            table.append({**row, **p.values, "point": p.index})
        written = [self._csv(columns, table), self._npz(plan, columns, table)]
        if plot:
            from .sweep_plot import plot_sweep

            written.append(plot_sweep(plan, table, self.path / "sweep.png"))
        return written

    def _csv(self, columns: list[str], table: list[dict]) -> Path:
        text = io.StringIO(newline="")
        writer = csv.DictWriter(text, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        for row in table:
            writer.writerow({k: ("" if row.get(k) is None else row[k]) for k in columns})
        return write_atomic(self.path / "sweep.csv", text.getvalue())

    def _npz(self, plan: SweepPlan, columns: list[str], table: list[dict]) -> Path:
        arrays: dict[str, np.ndarray] = {}
        for k in columns:
            values = [row.get(k) for row in table]
            if k in ("status", "worker", "message"):
                arrays[k] = np.array(["" if v is None else str(v) for v in values])
            else:
                arrays[k] = np.array([np.nan if v is None else float(v) for v in values])
        arrays["grid_shape"] = np.array(plan.shape or (len(plan.points),))
        data = io.BytesIO()
        np.savez(data, **arrays)
        return write_atomic(self.path / "sweep.npz", data.getvalue())


class Progress:
    """Progress on stderr, at most once per :data:`PROGRESS_INTERVAL`: done / total, failures, points/s, ETA."""

    def __init__(self, total: int, already: int, failed: int, quiet: bool, stream: Any = None):
        self.total, self.done, self.failed, self.quiet = total, already, failed, quiet
        self.stream = stream or sys.stderr
        self.new, self.t0, self.shown, self.last = 0, time.perf_counter(), 0.0, -1

    def point(self, status: str) -> None:
        self.done += 1
        self.new += 1
        self.failed += status != "solved"
        if time.perf_counter() - self.shown >= PROGRESS_INTERVAL:
            self.show()

    def line(self) -> str:
        elapsed = time.perf_counter() - self.t0
        rate = self.new / elapsed if elapsed > 0 else 0.0
        left = self.total - self.done
        eta = f", ETA {_duration(left / rate)}" if rate > 0 and left else ""
        return f"sweep: {self.done}/{self.total} points, {self.failed} failed, {rate:.2f} points/s{eta}"

    def show(self, final: bool = False) -> None:
        self.shown = time.perf_counter()
        line = self.line()
        if self.quiet:
            return
        tty = getattr(self.stream, "isatty", lambda: False)()
        if final and self.done == self.last:  # already shown: only end the line of a terminal
            if tty:
                print(file=self.stream, flush=True)
            return
        self.last = self.done
        end = "\n" if final or not tty else ""
        print(("\r" if tty else "") + line + end, file=self.stream, end="", flush=True)


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 3600} h {seconds // 60 % 60:02d} min" if seconds >= 3600 else \
        f"{seconds // 60} min {seconds % 60:02d} s" if seconds >= 60 else f"{seconds} s"


# ----------------------------------------------------------------------------------------- running
@dataclass
class SweepResult:
    """What a sweep did: counts over all points (including those of earlier runs), the files written and
    whether it was interrupted."""

    directory: Path
    total: int
    solved: int
    failed: int
    missing: int
    computed: int
    interrupted: bool
    files: list[Path] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.solved == self.total

    def table(self) -> dict[str, np.ndarray]:
        """The columns of ``sweep.npz``."""
        with np.load(self.directory / "sweep.npz") as data:
            return {k: data[k] for k in data.files}


def connect(address: str) -> Any:
    """A ``dask.distributed.Client`` of the scheduler at ``address`` (``tcp://HOST:PORT``), within
    :data:`CONNECT_TIMEOUT` seconds; :class:`SweepError` if dask is missing or the scheduler does not answer."""
    try:
        from dask.distributed import Client
        from distributed.comm import get_address_host_port
    except ImportError:
        raise SweepError("--scheduler", "needs Dask: pip install 'ocp-elastica[dask]'") from None
    try:  # before the Client: one that fails to parse it leaves a traceback behind when it is collected
        get_address_host_port(address)
    except ValueError as exc:
        raise SweepError("--scheduler", f"expected an address tcp://HOST:PORT, got {address!r} ({exc})") from None
    try:
        return Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise SweepError("--scheduler", f"cannot reach the Dask scheduler at {address} within {CONNECT_TIMEOUT:g} s "
                         f"({type(exc).__name__}: {exc})") from None


def run_sweep(problem: Problem, vary: Sequence[Vary | str] | None, output_dir: str | Path, *,
              combine: str | None = None, workers: int | None = None, scheduler: Any = None,
              retry_failed: bool = False, yes: bool = False, quiet: bool = True, plot: bool = True) -> SweepResult:
    """Solve ``problem`` at every point of the sweep and write ``output_dir`` (see :class:`SweepDirectory`).

    ``vary``: ``Vary`` specs or ``"NAME=START:STOP:COUNT"`` strings (None: the problem's [sweep] table);
    ``combine``: "grid" (every combination) or "zip". ``workers``: local processes (default: the cores; 1 =
    this process; they are spawned, so the calling script's call must be under ``if __name__ == "__main__":``);
    ``scheduler``: a Dask scheduler address or ``dask.distributed.Client`` instead. Points already in
    ``output_dir`` are skipped, failed ones recomputed only with ``retry_failed``. Raises :class:`SweepError` for
    bad input (nothing written) and when the local workers all die before taking a point. Ctrl-C ends the workers, writes the table of the
    finished points and re-raises KeyboardInterrupt."""
    plan = plan_sweep(problem, vary, combine, yes)
    check_workers(workers)
    client = connect(scheduler) if isinstance(scheduler, str) else scheduler
    try:
        return execute(plan, output_dir, workers=workers, client=client, retry_failed=retry_failed, quiet=quiet,
                       plot=plot)
    finally:
        if isinstance(scheduler, str):
            client.close()


def execute(plan: SweepPlan, output_dir: str | Path, *, workers: int | None = None, client: Any = None,
            retry_failed: bool = False, quiet: bool = True, plot: bool = True) -> SweepResult:
    """Run a planned sweep (see :func:`run_sweep`); ``client``: a ``dask.distributed.Client`` or None."""
    out = SweepDirectory(output_dir)
    out.check(plan)
    rows = out.finished(plan)
    out.start(plan)
    todo = [i for i in plan.order if i not in rows or (retry_failed and rows[i]["status"] != "solved")]
    for i in todo:
        rows.pop(i, None)
    progress = Progress(len(plan.points), len(rows), sum(r["status"] != "solved" for r in rows.values()), quiet)
    computed = 0

    def record(row: dict, sol: Solution | None, written: bool = False) -> None:
        nonlocal computed
        if not written:
            out.write_point(row, sol)
        rows[row["point"]] = row
        computed += 1
        progress.point(row["status"])

    interrupted = False
    try:
        if todo:
            if client is not None:
                _run_dask(plan, todo, client, record)
            else:
                n = min(workers or len(os.sched_getaffinity(0)), len(todo))
                if n <= 1:
                    _run_here(plan, todo, record)
                else:
                    _run_pool(plan, todo, n, record, out)
    except KeyboardInterrupt:
        interrupted = True
    progress.show(final=True)
    files = out.write_table(plan, rows, plot=plot)
    solved = sum(r["status"] == "solved" for r in rows.values())
    result = SweepResult(out.path, len(plan.points), solved, len(rows) - solved, len(plan.points) - len(rows),
                         computed, interrupted, files)
    if interrupted:
        raise SweepInterrupted(result)
    return result


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep; ``result`` describes what was finished and written."""

    def __init__(self, result: SweepResult):
        super().__init__("sweep interrupted")
        self.result = result


def _chunks(plan: SweepPlan, todo: list[int], workers: int, limit: int) -> list[list[dict]]:
    """Contiguous pieces of the solving order, none spanning two variable layouts."""
    out: list[list[dict]] = []
    for _, group in itertools.groupby(todo, key=lambda i: plan.points[i].group):
        group = list(group)
        size = max(1, min(limit, math.ceil(len(group) / (workers * CHUNKS_PER_WORKER))))
        out.extend([_item(plan.points[i]) for i in group[k:k + size]] for k in range(0, len(group), size))
    return out


def _run_here(plan: SweepPlan, todo: list[int], record: Callable) -> None:
    solver = PointSolver(f"{socket.gethostname()}:{os.getpid()}")
    base = plan.problem.to_dict()
    for i in todo:
        record(*solver.run(base, plan.problem.source, _item(plan.points[i])))


def _run_pool(plan: SweepPlan, todo: list[int], workers: int, record: Callable, out: SweepDirectory) -> None:
    """Spawned worker processes pulling chunks from a queue, writing each point's file and reporting its row;
    a worker that dies gets its point in flight recorded as "error" and the rest of its chunk handed to a
    replacement."""
    import queue

    pool = _Pool(plan, todo, workers, record, out)
    try:
        pool.start_all(workers)
        while len(pool.done) < len(todo):
            try:
                msg = pool.results.get(timeout=0.5)
            except queue.Empty:
                msg = None
            if msg is not None:
                pool.receive(msg)
                continue
            if pool.queued == 0 and all(st["idle"] for st in pool.state.values()):
                pool.record_lost()  # every chunk was taken and every worker waits: the rest died with a worker
                break
            pool.replace_dead()
    finally:
        pool.stop()


class _Pool:
    """The worker processes of :func:`_run_pool` and the coordinator's book-keeping: ``chunks`` by id,
    ``queued`` (put but not yet taken), ``state`` per worker id {"chunk", "current", "idle"}, ``done`` (the
    points recorded)."""

    def __init__(self, plan: SweepPlan, todo: list[int], workers: int, record: Callable, out: SweepDirectory):
        import multiprocessing as mp

        self.plan, self.todo, self.record, self.out = plan, todo, record, out
        self.ctx = mp.get_context("spawn")
        self.tasks, self.results = self.ctx.Queue(), self.ctx.Queue()
        self.chunks = dict(enumerate(_chunks(plan, todo, workers, MAX_CHUNK)))
        for cid, items in self.chunks.items():
            self.tasks.put((cid, items))
        self.queued = len(self.chunks)
        self.base = plan.problem.to_dict()
        self.procs: dict[int, Any] = {}
        self.state: dict[int, dict] = {}
        self.done: set[int] = set()
        self.next_id, self.workers = workers, workers
        self.heard: set[int] = set()  # the workers that sent a message
        self.startup_exits: list[int | None] = []  # exit codes of workers that died before their first message

    def start_all(self, workers: int) -> None:
        """Start the workers with one BLAS/MUMPS thread each (the environment they inherit), then restore this
        process's thread variables."""
        saved = {k: os.environ.get(k) for k in THREAD_VARIABLES}
        _limit_threads()
        try:
            for wid in range(workers):
                self.start(wid)
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v

    def start(self, wid: int) -> None:
        proc = self.ctx.Process(target=_process_main, args=(wid, self.base, self.plan.problem.source,
                                                            str(self.out.path), self.tasks, self.results), daemon=True)
        proc.start()
        self.procs[wid] = proc  # only a started process: stop() joins them
        self.state[wid] = {"chunk": None, "current": None, "idle": False}

    def receive(self, msg: tuple) -> None:
        """One worker message: idle, took a chunk, started a point, or a point's row."""
        kind, wid = msg[0], msg[1]
        self.heard.add(wid)
        if kind == "idle":
            self.state[wid]["idle"] = True
        elif kind == "chunk":
            self.state[wid].update(chunk=msg[2], idle=False)
            self.queued -= 1
        elif kind == "start":
            self.state[wid]["current"] = msg[2]
        else:
            row = msg[2]
            self.state[wid]["current"] = None
            if row["point"] not in self.done:
                self.done.add(row["point"])
                self.record(row, None, written=True)

    def record_lost(self) -> None:
        for i in self.todo:
            if i not in self.done:
                self.done.add(i)
                self.record(failure_row(_item(self.plan.points[i]), "error", "lost: its worker process ended "
                                        "before reporting it", "coordinator"), None)

    def replace_dead(self) -> None:
        """A dead worker's point in flight is recorded (its file, if written just before, else an error row), the
        rest of its chunk queued again, and a new worker started."""
        for wid, proc in list(self.procs.items()):
            if proc.is_alive():
                continue
            self.procs.pop(wid)
            info = self.state.pop(wid)
            if wid not in self.heard:
                self._died_at_startup(proc.exitcode)
            current, cid = info["current"], info["chunk"]
            if current is not None and current not in self.done:
                self.done.add(current)
                row = self.out.read_row(current)
                if row is not None:
                    self.record(row, None, written=True)
                else:
                    self.record(failure_row(_item(self.plan.points[current]), "error", f"the worker process died "
                                            f"(exit code {proc.exitcode}) while solving this point",
                                            f"pid {proc.pid}"), None)
            rest = [it for it in self.chunks.get(cid, []) if it["index"] not in self.done]
            if rest:
                self.chunks[self.next_id] = rest
                self.tasks.put((self.next_id, rest))
                self.queued += 1
                self.next_id += 1
            self.start(self.next_id)
            self.next_id += 1

    def _died_at_startup(self, exitcode: int | None) -> None:
        """Count a worker that died before its first message; once as many died so as there are workers and none
        was ever heard from, raise SweepError: replacing them would go on for ever."""
        self.startup_exits.append(exitcode)
        if self.heard or len(self.startup_exits) < max(2, self.workers):
            return
        codes = ", ".join(sorted({str(c) for c in self.startup_exits}))
        raise SweepError("workers", f"the worker processes ended before taking a point ({len(self.startup_exits)} "
                         f"of them, exit code {codes}; their tracebacks are above): a spawned worker imports the "
                         "script that called oe.run_sweep again, so put that call under `if __name__ == "
                         "\"__main__\":` in a script file (not standard input), or pass workers=1 to solve "
                         "in this process")

    def stop(self) -> None:
        """Ask every worker to end; after a complete run wait up to 2 s in all, then terminate the rest."""
        for _ in self.procs:
            self.tasks.put(None)
        deadline = time.monotonic() + 2.0
        for proc in self.procs.values():
            proc.join(max(0.0, deadline - time.monotonic()) if len(self.done) == len(self.todo) else 0)
            if proc.is_alive():
                proc.terminate()
                proc.join(1.0)


def _run_dask(plan: SweepPlan, todo: list[int], client: Any, record: Callable) -> None:
    """Chunks as Dask tasks (plain dicts in, rows and solutions out), written as each task finishes; a task
    that fails (its worker died, Dask gave up) records its points as "error"."""
    from dask.distributed import as_completed

    base = plan.problem.to_dict()
    n = max(1, len(client.scheduler_info().get("workers", {})))
    futures = {}
    for items in _chunks(plan, todo, n, DASK_CHUNK):
        futures[client.submit(_dask_chunk, base, plan.problem.source, items, pure=False)] = items
    try:
        for future in as_completed(list(futures), loop=client.loop):
            items = futures.pop(future)
            try:
                results = future.result()
            except Exception as exc:
                results = [(failure_row(it, "error", f"the Dask task failed ({type(exc).__name__}: {exc})", "dask"),
                            None) for it in items]
            for row, sol in results:
                record(row, sol)
    finally:
        for future in futures:
            future.cancel()


# ----------------------------------------------------------------------------------------- command line
HELP = """\
Solve PROBLEM at every point of a parameter sweep and write DIR/sweep.csv and DIR/sweep.npz (one row per
point: the varied fields, status, energy, constants, holonomy / turning number, iterations, timings, worker),
DIR/points/p<index>.json (each point's solution, written as it finishes), DIR/sweep.png (energy over the
parameter; a heat map for two) and DIR/sweep.json (what was swept). Rerunning the same command skips the
points already written (--retry-failed: also recomputes the failed ones). NAME is any numeric field of the
problem, dotted as in the file (stiffness.amplitude, curve.length, ends.end.position[0]); without --vary the
file's [sweep] table is used.

exit codes: 0 every point solved, 1 some point failed (see the status column), 2 invalid input (nothing
            written), 130 interrupted (finished points are kept; rerun to continue)
"""


def add_parser(sub: Any) -> None:
    """Register ``ocp-elastica sweep`` on the subparsers ``sub``."""
    p = sub.add_parser("sweep", help="solve a problem over a grid of parameter values", description=HELP,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("problem", metavar="PROBLEM", help="problem definition file (TOML)")
    p.add_argument("--vary", action="append", default=[], metavar="NAME=START:STOP:COUNT",
                   help="a field and COUNT equally spaced values from START to STOP (repeatable)")
    how = p.add_mutually_exclusive_group()
    how.add_argument("--grid", dest="combine", action="store_const", const="grid",
                     help="every combination of the values (default)")
    how.add_argument("--zip", dest="combine", action="store_const", const="zip",
                     help="the i-th values of every --vary together (equal COUNTs)")
    p.add_argument("-o", "--output-dir", type=folder, required=True, metavar="DIR", help="directory of the sweep's files")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: the cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler (tcp://HOST:PORT)")
    p.add_argument("--retry-failed", action="store_true", help="recompute the points that failed before")
    p.add_argument("--yes", action="store_true", help=f"run sweeps of more than {LARGE_SWEEP:,} points")
    p.add_argument("--no-plot", action="store_true", help="do not write sweep.png")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress, only the final line")


def check_workers(workers: Any) -> None:
    """:class:`SweepError` unless ``workers`` is None (the cores) or a positive integer (``--workers``)."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SweepError("--workers", f"expected a positive number of processes, got {workers!r}")


def command(args: argparse.Namespace) -> int:
    """Run ``ocp-elastica sweep`` from parsed options; returns the exit code."""
    from .problem import load_problem

    def invalid(message: str) -> int:
        print(f"ocp-elastica sweep: invalid input: {message}", file=sys.stderr)
        return 2

    try:
        check_workers(args.workers)
    except SweepError as exc:
        return invalid(str(exc))
    if args.scheduler is not None and args.workers is not None:
        return invalid("--workers: not used with --scheduler (the cluster has its own workers)")
    client = None
    try:
        problem = load_problem(args.problem)
        plan = plan_sweep(problem, args.vary, args.combine, args.yes)
        SweepDirectory(args.output_dir).check(plan)
        if args.scheduler is not None:
            client = connect(args.scheduler)
        result = execute(plan, args.output_dir, workers=args.workers, client=client,
                         retry_failed=args.retry_failed, quiet=args.quiet, plot=not args.no_plot)
    except (ProblemError, SweepError) as exc:
        return invalid(str(exc))
    except OSError as exc:
        return invalid(f"-o {args.output_dir}: cannot write there ({exc.strerror or exc})")
    except SweepInterrupted as exc:
        r = exc.result
        print(f"ocp-elastica sweep: interrupted; {r.total - r.missing}/{r.total} points are in {r.directory} "
              "(rerun the same command to continue)", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # never a traceback
        print(f"ocp-elastica sweep: internal error ({type(exc).__name__}: {exc}); the points written so far are "
              "kept. Please report it.", file=sys.stderr)
        return 1
    finally:
        if client is not None:
            client.close()
    status = "SOLVED" if result.ok else "FAILED"
    print(f"{status}: {result.solved}/{result.total} points solved, {result.failed} failed "
          f"({result.computed} computed now); wrote {result.directory / 'sweep.json'}, "
          f"{result.directory / 'points'}/ ({result.solved + result.failed} point files), "
          f"{', '.join(str(p) for p in result.files)}")
    return 0 if result.ok else 1
