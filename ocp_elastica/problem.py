"""Problem description: reading a TOML problem file, validating it field by field, filling defaults.

Every error is a :class:`ProblemError` that names the file, the line (where it can be found), the field
and what was expected; nothing here raises anything else for bad input. The schema is documented in the
README ("Problem files"); :data:`DEFAULTS` holds every default in one place.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import math
import re
import tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import expr
from .plain import plain
from .readonly import ReadOnlyDict, ReadOnlyList, pair, thaw  # noqa: F401  (thaw re-exported)
from .curves.modes import MODES, STATIONARY_MAX_ITER  # noqa: F401  (re-exported)
from .solution import read_guess_file

TWO_PI = 2.0 * math.pi

# accuracy presets: the first mesh (intervals × degree) and the tolerance on the estimated error of the answer
PRESETS: dict[str, dict[str, Any]] = {
    "draft": {"intervals": 16, "degree": 4, "tol": 1e-4},
    "standard": {"intervals": 64, "degree": 5, "tol": 1e-8},
    "fine": {"intervals": 128, "degree": 6, "tol": 1e-10},
}
DEFAULTS: dict[str, dict[str, Any]] = {
    "solver": {"accuracy": "standard", "mode": "minimize", **PRESETS["standard"], "scheme": "legendre",
               "refine": True, "max_intervals": 1024, "max_iter": 500, "time_limit": None,
               "stability": False},
    "output": {"samples": 401, "plot": True, "formats": (), "style": "standard"},
}
PROFILES = ("constant", "sinusoid", "gaussian", "table")
SHAPES = ("circle", "figure_eight", "line", "arc", "shooting", "file", "torus_knot", "helix")
MAX_TOL = 1e-1  # the loosest solver.tol accepted: a relative error of 10 % (README, Problem files)
CERTIFIABLE_TOL = 1e-11  # relative accuracy that double precision and the certificate's cvodes (1e-13) can verify
STIFFNESS_GRID = 4001  # points of the positivity check of ϱ on [0, L]
# Ranges the nondimensionalisation (s by L, ϱ by its mean) carries in double precision: the scaled constants
# a·L²/ϱ and c·L/ϱ, the energy B·L/ϱ and their squares stay far from overflow and underflow.
HUGE = 1e50  # largest magnitude of a stiffness or a stiffness parameter; smallest positive one: 1/HUGE
LENGTHS = (1e-6, 1e12)  # curve.length: below, the certificate's cvodes (absolute tolerance 1e-13) cannot resolve
                        # the curve; both ends are solved and certified in tests/extremes.py
FAR = 1e6  # largest |position| / L (ends, shooting start, Gaussian centres, table knots) and |angle| in radians
MAX_COUNT = 10**6  # largest turning number, number of turns, Ipopt iterations
MAX_SAMPLES = 100_001  # output.samples: the JSON and the figure grow with it, the certificate does not
# the keys each table of a problem file may hold ("": the top level; ends.start, ends.end: the inline end tables)
TABLE_FIELDS: dict[str, tuple[str, ...]] = {
    "": ("name", "description", "curve", "stiffness", "ends", "initial", "solver", "output", "sweep"),
    "curve": ("dimension", "closed", "length", "turning_number", "holonomy"),
    "stiffness": ("profile", "value", "amplitude", "offset", "phase", "wavenumber", "bumps", "s", "values"),
    "ends": ("start", "end"),
    "ends.start": ("position", "tangent", "normal"),
    "ends.end": ("position", "tangent", "normal", "turning"),
    "initial": ("shape", "turns", "tilt", "perturbation", "a", "b", "c", "position", "tangent", "path", "p", "q",
                "pitch", "tries", "seed"),
    "solver": tuple(DEFAULTS["solver"]),
    "output": tuple(DEFAULTS["output"]),
}


def _cut(text: str, limit: int = 60) -> str:
    """Quoted user input cut to a readable length for a message."""
    return text if len(text) <= limit else f"{text[:limit]}… ({len(text)} characters)"


class ProblemError(ValueError):
    """Invalid problem input: ``file``, ``line`` (or None), ``field`` (dotted path) and the message."""

    def __init__(self, file: str, field: str, message: str, line: int | None = None):
        field, message = _cut(field, 200), _cut(message, 2000)
        self.file, self.field, self.message, self.line = file, field, message, line
        where = f"{file}:{line}" if line else file
        super().__init__(f"{where}: {field}: {message}" if field else f"{where}: {message}")


READ_ONLY = ("a problem's tables are read-only (the problem was validated as a whole): make a changed, "
             "re-validated copy with problem.replace(curve__length=..., ends__end__position=[...], ...)")


class Fields(ReadOnlyDict):
    """A table of the problem: a read-only dict whose entries are also attributes (``problem.curve.length``,
    ``problem.ends.start.position``); nested tables are Fields too, lists are :class:`Values`. Any write
    raises ``TypeError`` naming :meth:`Problem.replace`; ``dict(table)`` is a plain copy."""

    __slots__ = ()
    read_only = READ_ONLY

    def __getattr__(self, name: str) -> Any:
        try:
            return self[name]
        except KeyError:
            raise AttributeError(f"no field {name!r} (fields: {', '.join(self) or 'none'})") from None

    def __dir__(self) -> list[str]:
        return sorted(set(super().__dir__()) | set(self))


class Values(ReadOnlyList):
    """A list of a problem's table (a vector, a table's knots or values, the Gaussian bumps): read-only like
    :class:`Fields`; equal to the plain list of its items, ``list(values)`` is a plain copy."""

    __slots__ = ()
    read_only = READ_ONLY


pair(Fields, Values)


@dataclass(frozen=True)
class Problem:
    """A validated problem, read-only throughout (change it with :meth:`replace`). Arrays are lists of floats
    (:class:`Values`, equal to plain lists); every optional field has its default filled in.

    ``curve``: dimension (2 or 3), closed, length L (> 0), turning_number (closed planar), holonomy
    (radians in [0, 2π), or None); ``stiffness``: the profile table; ``ends``: for open curves
    ``{"start": {...}, "end": {...}}`` with optional position, unit tangent and unit normal, and at the end
    ``turning`` (planar: (θ(L) − θ(0))/2π in turns, the branch of the end angle, or None: from the guess);
    ``initial``: the guess; ``solver`` and ``output``: options. ``source`` is the file it came from. The
    tables are :class:`Fields`: ``problem.curve["length"]`` and ``problem.curve.length`` are the same.
    """

    name: str
    description: str
    curve: dict
    stiffness: dict
    ends: dict
    initial: dict
    solver: dict
    output: dict
    source: str = "<dict>"
    sweep: dict | None = None  # the [sweep] table (vary, combine), validated by ocp_elastica.sweep
    given: frozenset | None = dataclasses.field(default=None, repr=False, compare=False)
    """The dotted paths of the fields the file (or dict) set, e.g. ``"solver.intervals"`` (a list is one field):
    :meth:`replace` keeps those and lets validation fill in every other default anew, so that a default that
    depends on another field (the turning number of a closed planar curve, a mode's iteration limit, the guess
    of a turning number) follows a change of it. None: every field counts as set."""

    @property
    def dimension(self) -> int:
        return self.curve["dimension"]

    @property
    def closed(self) -> bool:
        return self.curve["closed"]

    @property
    def length(self) -> float:
        return self.curve["length"]

    def to_dict(self) -> dict:
        """The validated problem as a plain dict (the ``problem`` field of the solution JSON), in the file's
        structure: absent optional fields (None) are left out, so it validates back to the same problem."""
        return _prune({"name": self.name, "description": self.description, "curve": self.curve,
                       "stiffness": self.stiffness, "ends": self.ends, "initial": self.initial,
                       "solver": self.solver, "output": self.output, "sweep": self.sweep})

    def replace(self, **changes: Any) -> "Problem":
        """A re-validated copy with ``changes`` applied: keys are dotted field paths with ``__`` for the dot,
        e.g. ``replace(curve__length=10.0, solver__intervals=128)``. Changes within the stiffness and end tables
        only (a re-solve's) re-validate those tables and the stiffness's positivity, which nothing else depends
        on (without a sweep table, which reads them all); the same problem and errors as a whole validation.
        numpy values are read as the Python values they stand for (:func:`~ocp_elastica.plain.plain`)."""
        changes = {key: plain(value) for key, value in changes.items()}
        sections = {key.split("__", 1)[0] for key in changes}
        if changes and self.sweep is None and sections <= LOCAL_SECTIONS:
            return self._replace_local(sections, changes)
        data = _set_only(self.to_dict(), self.given)
        new_path = changes.get("initial__path")
        if isinstance(new_path, (str, Path)) and not Path(new_path).is_absolute():
            changes = {**changes, "initial__path": str(Path(self.source).parent / new_path)}  # as in the file
        _drop_options_of_a_new_kind(data, changes)
        new_intervals = changes.get("solver__intervals")
        if isinstance(new_intervals, int) and "solver__max_intervals" not in changes and "max_intervals" in data.get("solver", {}):
            data["solver"]["max_intervals"] = max(data["solver"]["max_intervals"], new_intervals)  # the cap follows
        if "curve__turning_number" in changes and "initial" in data:
            _drop_turning_defaults(data["initial"], self.curve["turning_number"], changes)
        preset = changes.get("solver__accuracy")
        if isinstance(preset, str):  # a new preset brings its own mesh and tolerance (a list: validation's error)
            for key in PRESETS.get(preset, ()):
                if f"solver__{key}" not in changes:
                    data.get("solver", {}).pop(key, None)
        _apply(data, changes, self.source)
        with self._naming_what_was_set(changes):
            return validate(data, self.source, text=None, base_dir=Path("."))  # initial.path is resolved already

    @contextmanager
    def _naming_what_was_set(self, changes: dict[str, Any]) -> Iterator[None]:
        """Within it, a :class:`ProblemError` of a field that this problem set and ``changes`` did not change says
        how to remove it (``replace(field=None)``): the change made it wrong, not the value."""
        try:
            yield
        except ProblemError as exc:
            key = exc.field.replace(".", "__")
            if exc.field not in (self.given or ()) or key in changes:
                raise
            raise ProblemError(exc.file, exc.field, f"{exc.message} (the problem sets {exc.field}; "
                               f"replace({key}=None) removes it)", exc.line) from None

    def _replace_local(self, sections: set[str], changes: dict[str, Any]) -> "Problem":
        """:meth:`replace` of ``changes`` within the tables ``sections`` (of :data:`LOCAL_SECTIONS`): those tables
        of :meth:`to_dict` changed and validated as :func:`validate` does, in its order, the others kept."""
        data = _set_only(_prune({part: getattr(self, part) for part in sections}), self.given)
        _drop_options_of_a_new_kind(data, changes)
        _apply(data, changes, self.source)
        check = _Checker(self.source, None)
        new = {}
        with self._naming_what_was_set(changes):
            if "stiffness" in sections:
                new["stiffness"] = Fields(_stiffness(check, data, self.curve))
            if "ends" in sections:
                new["ends"] = Fields(_ends(check, data, self.curve))
            kept = frozenset(path for path in self.given or () if path.split(".", 1)[0] not in sections)
            problem = dataclasses.replace(self, **new, given=None if self.given is None else kept | _paths(data))
            if "stiffness" in sections:
                _check_stiffness_positive(check, problem)
        return problem


def _paths(data: dict, prefix: str = "") -> frozenset:
    """The dotted paths of the fields in the nested dict ``data`` (tables are walked into; any other value,
    a list among them, is one field)."""
    out: set[str] = set()
    for key, value in data.items():
        path = f"{prefix}{key}"
        out |= _paths(value, f"{path}.") if isinstance(value, dict) and key != "sweep" else {path}
    return frozenset(out)


def _set_only(data: dict, given: frozenset | None, prefix: str = "") -> dict:
    """``data`` (of :meth:`Problem.to_dict`) with only the fields whose paths are in ``given`` (and the tables on
    the way to them): what validation filled in is left for it to fill in again.
    ``given`` None: all of ``data``."""
    if given is None:
        return data
    out = {}
    for key, value in data.items():
        path = f"{prefix}{key}"
        if path in given:
            out[key] = value
        elif isinstance(value, dict) and any(g.startswith(f"{path}.") for g in given):
            out[key] = _set_only(value, given, f"{path}.")
    return out


def _drop_options_of_a_new_kind(data: dict, changes: dict[str, Any]) -> None:
    """A change of the guess's shape or of the stiffness's profile starts that table afresh: the old shape's
    options and the old profile's parameters do not carry over (they are not the new one's)."""
    for table, kind in (("initial", "shape"), ("stiffness", "profile")):
        if f"{table}__{kind}" in changes and table in data:
            data[table] = {}


def _drop_turning_defaults(initial: dict, turning_number: int | None, changes: dict[str, Any]) -> None:
    """Remove from the ``initial`` table (the fields the problem set, :func:`_set_only`) what equals the default
    for the old ``turning_number`` and is not set in ``changes``, so that validation fills in the new turning
    number's: the shape (figure-eight for 0, else circle) and the circle's turns (the turning number, 1 for 0).
    Fields left to their defaults are not in the table and follow anyway; this is for a file that spells the
    default out (``circle_3fold``: turns = 3 with turning_number = 3)."""
    old_turns = turning_number or 1
    default_shape = "figure_eight" if turning_number == 0 else "circle"
    if initial.get("turns", old_turns) == old_turns and "initial__turns" not in changes:
        if initial.get("shape") == default_shape and "initial__shape" not in changes:
            initial.pop("shape", None)
        if initial.get("shape", "circle") == "circle":
            initial.pop("turns", None)


def _apply(data: dict, changes: dict[str, Any], source: str) -> None:
    """Set each of ``changes`` (dotted field paths with ``__`` for the dot) in the nested dict ``data``; a path
    through a field that is not a table (``curve__length__x``) is a :class:`ProblemError` of ``source``."""
    for key, value in changes.items():
        *path, last = key.split("__")
        target = data
        if value is None:  # the field removed: as if the file had not set it
            for part in path:
                target = target.get(part) if isinstance(target, dict) else None
            if isinstance(target, dict):
                target.pop(last, None)
            continue
        for i, part in enumerate(path):
            target = target.setdefault(part, {})
            if not isinstance(target, dict):
                raise ProblemError(source, ".".join(path[:i + 1]), f"is {_kind(target)}, not a table: no field "
                                   f"{'.'.join(path[i + 1:] + [last])} to set in it ({key})")
        target[last] = value


LOCAL_SECTIONS = frozenset({"stiffness", "ends"})
"""The tables that :meth:`Problem.replace` re-validates alone when only they change: no other table's validation
reads them (the stiffness's positivity on [0, L] reads the curve's length, which is not among them)."""


def _prune(obj: Any) -> Any:
    if isinstance(obj, dict):
        pruned = {k: _prune(v) for k, v in obj.items() if v is not None}
        return {k: v for k, v in pruned.items() if v != {} or k not in ("ends", "start", "end")}
    if isinstance(obj, list):
        return [_prune(v) for v in obj]
    return obj


def load_problem(path: str | Path) -> Problem:
    """Read and validate a TOML problem file; raises :class:`ProblemError` on any bad input."""
    path = Path(path)
    name = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig")  # a byte order mark is not TOML
    except OSError as exc:
        raise ProblemError(name, "", f"cannot read the file ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise ProblemError(name, "", "the file is not UTF-8 text") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        match = re.search(r"line (\d+)", str(exc))
        hint = ("; the file is JSON (a solution?): a problem file is TOML, see problems/ (a solution can be its "
                "guess: [initial] shape = \"file\", path = ...)" if text.lstrip().startswith("{") else "")
        raise ProblemError(name, "", f"TOML syntax error: {exc}{hint}", int(match.group(1)) if match else None) from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise ProblemError(name, "", "TOML nested too deeply (arrays or inline tables inside each other, hundreds of "
                           "levels): not a problem file") from None
    return validate(data, name, text=text, base_dir=path.parent, stem=path.stem)


def require_problem(value: Any, caller: str) -> None:
    """Raise ``TypeError`` naming ``caller`` (e.g. "oe.solve") unless ``value`` is a :class:`Problem`: a path or a
    dict is read by :func:`load_problem` or :func:`problem_from_dict` first (they gave an AttributeError deep
    inside, "'str' object has no attribute 'initial'")."""
    if not isinstance(value, Problem):
        kind = "a path" if isinstance(value, (str, Path)) else f"a {type(value).__name__}"
        raise TypeError(f"{caller} expects a Problem, got {kind}: read a problem file with "
                        "oe.load_problem(path), a dict with oe.problem_from_dict(data)")


def problem_from_dict(data: dict, source: str = "<dict>") -> Problem:
    """Validate a problem given as a dict with the file's structure (e.g. the ``problem`` field of a solution);
    numpy values in it are read as the Python values they stand for (:func:`~ocp_elastica.plain.plain`)."""
    return validate(plain(copy.deepcopy(data)), source, text=None, base_dir=Path("."))


def field_error(problem: Problem, field: str, message: str) -> ProblemError:
    """A :class:`ProblemError` found after validation (e.g. while building the guess): the ``field`` of
    ``problem`` with its line in the source file when that file can still be read."""
    try:
        text = Path(problem.source).read_text(encoding="utf-8")
    except (OSError, ValueError):
        text = None
    return _Checker(problem.source, text).fail(field, message)


# --------------------------------------------------------------------------------------------------
class _Checker:
    """Field access with errors that carry file, line and dotted field name."""

    def __init__(self, file: str, text: str | None):
        self.file = file
        self.lines = text.splitlines() if text else []

    def line_of(self, field: str) -> int | None:
        parts = field.split(".")
        table, key = parts[:-1], parts[-1]
        current: list[str] = []
        for number, raw in enumerate(self.lines, start=1):
            line = raw.split("#", 1)[0].strip()
            header = re.fullmatch(r"\[\[?\s*([^\]]+?)\s*\]?\]", line)
            if header:
                current = [p.strip().strip('"') for p in header.group(1).split(".")]
                if current == parts:  # the field is this table: its header's line
                    return number
                continue
            if re.match(rf'"?{re.escape(key)}"?\s*=', line):
                for depth in range(len(table), -1, -1):
                    if current == table[:depth] or (depth == 0 and not current):
                        return number
        if table:
            return self.line_of(".".join(table))
        return None

    def fail(self, field: str, message: str) -> ProblemError:
        return ProblemError(self.file, field, message, self.line_of(field) if field else None)

    def table(self, data: dict, field: str, required: bool = False, explained: dict[str, str] | None = None) -> dict:
        """The table ``field`` of ``data`` (``""``: ``data`` itself), whose keys must be its
        :data:`TABLE_FIELDS`; an unknown key is named with ``explained[key]`` where that says why such a key
        cannot be given, else with the table it belongs in or a did-you-mean."""
        allowed = TABLE_FIELDS[field]
        value = data.get(field.split(".")[-1]) if field else data
        if value is None and field:  # the whole problem (field "") must be a table, not None
            if required:
                raise self.fail(field, "missing required table")
            return {}
        if not isinstance(value, dict):
            raise self.fail(field, f"expected a table, got {_kind(value)}")
        for key in value:
            if not isinstance(key, str):  # a dict's key (TOML's are strings): difflib slicing it was a TypeError
                raise self.fail(field, f"expected a table whose keys are field names (strings), got the key "
                                f"{_cut(repr(key))} ({_kind(key)})")
            if key not in allowed:
                homes = [_table_name(t) for t, keys in TABLE_FIELDS.items() if key in keys and t]
                close = difflib.get_close_matches(key[:100], allowed, n=1, cutoff=0.6)
                if explained and key in explained:
                    hint = f"; allowed: {', '.join(allowed)}: {explained[key]}"
                elif homes:
                    hint = f"; {key} is a field of {', '.join(homes)}, not of {_table_name(field)}"
                else:
                    hint = f"; did you mean '{close[0]}'?" if close else f"; allowed: {', '.join(allowed)}"
                name = _cut(key) if key else '""'
                raise self.fail(f"{field}.{name}" if field else name, f"unknown key{hint}")
        return value

    def _absent(self, field: str, default: Any, missing: str) -> Any:
        """The ``default`` of a field left out of its table; a failure saying ``missing`` when it is required
        (``default`` is ``...``)."""
        if default is ...:
            raise self.fail(field, missing)
        return default

    def number(self, table: dict, field: str, default: Any = ..., positive: bool = False,
               finite: bool = True, bound: float | None = HUGE) -> Any:
        """A number (or arithmetic string) with |value| ≤ ``bound``; ``positive``: also ≥ 1/HUGE. ``bound`` None:
        the caller checks the field's own range (narrower than these), so that its message is the one given."""
        key = field.split(".")[-1]
        if key not in table:
            return self._absent(field, default, "missing required number")
        raw = table[key]
        if isinstance(raw, bool) or not isinstance(raw, (int, float, str)):
            raise self.fail(field, f"expected a number or an arithmetic string like \"6*pi\", got {_kind(raw)}")
        if isinstance(raw, str):
            try:
                value = expr.evaluate(raw)
            except ValueError as exc:
                raise self.fail(field, f"expected a number or an arithmetic string like \"6*pi\": {exc}") from None
        else:
            try:
                value = float(raw)
            except OverflowError:
                raise self.fail(field, "expected a number within the double-precision range") from None
        if finite and not math.isfinite(value):
            raise self.fail(field, f"expected a finite number, got {value}")
        if positive and not value > 0:
            raise self.fail(field, f"expected a positive number, got {value:g}")
        if positive and value < 1 / HUGE and bound is not None:
            raise self.fail(field, f"expected a positive number of at least {1 / HUGE:g} (the field's documented "
                            f"range), got {value:g}")
        if finite and bound is not None and abs(value) > bound:
            raise self.fail(field, f"expected a number of magnitude at most {bound:g} (the field's documented "
                            f"range), got {value:g}")
        return value

    def integer(self, table: dict, field: str, default: Any = ..., low: int | None = None,
                high: int | None = None) -> Any:
        key = field.split(".")[-1]
        if key not in table:
            return self._absent(field, default, "missing required integer")
        value = table[key]
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(field, f"expected an integer, got {_kind(value)}")
        if (low is not None and value < low) or (high is not None and value > high):
            rng = f"from {low}" if high is None else f"from {low} to {high}"
            raise self.fail(field, f"expected an integer {rng}, got {_cut(str(value), 30)}")
        return value

    def boolean(self, table: dict, field: str, default: Any = ...) -> Any:
        return self._of_type(table, field, default, bool, "true/false", "true or false")

    def choice(self, table: dict, field: str, options: tuple[str, ...], default: Any = ...) -> Any:
        key = field.split(".")[-1]
        if key not in table:
            return self._absent(field, default, f"missing; expected one of {', '.join(options)}")
        value = table[key]
        if not isinstance(value, str) or value not in options:
            close = difflib.get_close_matches(str(value)[:100], options, n=1, cutoff=0.6)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise self.fail(field, f"expected one of {', '.join(options)}, got {_cut(repr(value))}{hint}")
        return value

    def string(self, table: dict, field: str, default: Any = ...) -> Any:
        return self._of_type(table, field, default, str, "string", "a string")

    def _of_type(self, table: dict, field: str, default: Any, kind: type, name: str, expected: str) -> Any:
        """The field's value when it is of ``kind``; its default when absent (see :meth:`_absent`)."""
        key = field.split(".")[-1]
        if key not in table:
            return self._absent(field, default, f"missing required {name}")
        if not isinstance(table[key], kind):
            raise self.fail(field, f"expected {expected}, got {_kind(table[key])}")
        return table[key]

    def vector(self, table: dict, field: str, size: int | None, default: Any = ...,
               unit: bool = False, bound: float = HUGE) -> Any:
        key = field.split(".")[-1]
        what = f"a list of {size} numbers" if size else "a list of numbers"
        if key not in table:
            return self._absent(field, default, f"missing required {what[2:]}")
        raw = table[key]
        if not isinstance(raw, list):
            raise self.fail(field, f"expected {what}, got {_kind(raw)}")
        if size is not None and len(raw) != size:
            raise self.fail(field, f"expected {what} (the curve's dimension), got {len(raw)}")
        values = [_element(self, item, field, i, math.inf if unit else bound) for i, item in enumerate(raw)]
        if unit:
            big = max(abs(v) for v in values) if values else 0.0
            if big == 0.0:
                raise self.fail(field, "expected a non-zero direction, got a vector of zero length")
            values = [v / big for v in values]  # rescaled first, so the norm cannot overflow
            norm = math.sqrt(sum(v * v for v in values))
            values = [v / norm for v in values]
        return values


def _element(check: _Checker, item: Any, field: str, index: int, bound: float = HUGE) -> float:
    if isinstance(item, bool) or not isinstance(item, (int, float, str)):
        raise check.fail(field, f"element {index}: expected a number, got {_kind(item)}")
    try:
        value = expr.evaluate(item) if isinstance(item, str) else float(item)
    except ValueError as exc:
        raise check.fail(field, f"element {index}: {exc}") from None
    except OverflowError:
        raise check.fail(field, f"element {index}: expected a number within the double-precision range") from None
    if not math.isfinite(value):
        raise check.fail(field, f"element {index}: expected a finite number, got {value}")
    if abs(value) > bound:
        raise check.fail(field, f"element {index}: expected a number of magnitude at most {bound:g} (the field's "
                         f"documented range), got {value:g}")
    return value


def _table_name(table: str) -> str:
    """A table of :data:`TABLE_FIELDS` as a message names it: ``[output]``, ``ends.start`` (an inline table), or
    the top level."""
    return "the top level" if not table else table if "." in table else f"[{table}]"


def _kind(value: Any) -> str:
    return {bool: "a boolean", str: "a string", int: "an integer", float: "a number", list: "a list",
            dict: "a table"}.get(type(value), type(value).__name__)


# --------------------------------------------------------------------------------------------------
def validate(data: dict, file: str, text: str | None, base_dir: Path, stem: str | None = None) -> Problem:
    """Validate the parsed problem ``data``; ``file``/``text`` are used for error messages."""
    check = _Checker(file, text)
    check.table(data, "")
    name = check.string(data, "name", stem or Path(file).stem)
    description = check.string(data, "description", "")
    curve = _curve(check, data)
    stiffness = _stiffness(check, data, curve)
    ends = _ends(check, data, curve)
    initial = _initial(check, data, curve, base_dir)
    solver = _solver(check, data)
    output = _output(check, data, curve)
    problem = Problem(name, description, *(Fields(t) for t in (curve, stiffness, ends, initial, solver, output)),
                      file)
    _check_stiffness_positive(check, problem)
    if "sweep" in data:
        from .sweep import SweepError, check_table

        try:
            problem = dataclasses.replace(problem, sweep=check_table(data["sweep"], problem.to_dict()))
        except SweepError as exc:
            raise check.fail(f"sweep.{exc.argument}" if exc.argument else "sweep", exc.message) from None
    return dataclasses.replace(problem, given=_paths(data) | {"name"})  # the name: the file's stem if not set


def _curve(check: _Checker, data: dict) -> dict:
    t = check.table(data, "curve", required=True)
    dim = check.integer(t, "curve.dimension", 2, 2, 3)
    closed = check.boolean(t, "curve.closed")
    length = check.number(t, "curve.length", positive=True, bound=None)
    if not LENGTHS[0] <= length <= LENGTHS[1]:
        raise check.fail("curve.length", f"expected a length from {LENGTHS[0]:g} to {LENGTHS[1]:g} (the range the "
                         f"solver and its certificate are tested on; change the unit of length), got {length:g}")
    out = {"dimension": dim, "closed": closed, "length": length, "turning_number": None, "holonomy": None}
    if "turning_number" in t:
        if dim != 2 or not closed:
            raise check.fail("curve.turning_number", "a turning number is defined only for closed planar curves "
                             "(dimension = 2, closed = true)")
        out["turning_number"] = check.integer(t, "curve.turning_number", ..., -MAX_COUNT, MAX_COUNT)
    elif dim == 2 and closed:
        out["turning_number"] = 1
    if "holonomy" in t:
        if dim != 3:
            raise check.fail("curve.holonomy", "a holonomy is defined only for space curves (dimension = 3)")
        out["holonomy"] = holonomy_in_range(check.number(t, "curve.holonomy", bound=FAR))
    return out


def holonomy_in_range(h: float) -> float:
    """A holonomy angle (radians) reduced to [0, 2π), as the problem stores it."""
    h = h % TWO_PI
    return 0.0 if h >= TWO_PI else h  # x % 2π rounds to 2π for tiny negative x


def _stiffness(check: _Checker, data: dict, curve: dict) -> dict:
    t = check.table(data, "stiffness", required=True)
    kind = check.choice(t, "stiffness.profile", PROFILES)
    per_kind = {"constant": ("value",), "sinusoid": ("amplitude", "offset", "phase", "wavenumber"),
                "gaussian": ("offset", "bumps"), "table": ("s", "values")}
    for key in t:
        if key != "profile" and key not in per_kind[kind]:
            raise check.fail(f"stiffness.{key}", f"not a parameter of profile '{kind}' "
                             f"(expected: {', '.join(per_kind[kind])})")
    out: dict[str, Any] = {"profile": kind}
    if kind == "constant":
        out["value"] = check.number(t, "stiffness.value", positive=True)
    elif kind == "sinusoid":
        out["amplitude"] = check.number(t, "stiffness.amplitude")
        out["offset"] = check.number(t, "stiffness.offset")
        out["phase"] = check.number(t, "stiffness.phase", 0.0, bound=FAR)
        out["wavenumber"] = check.number(t, "stiffness.wavenumber", 1.0, bound=FAR / curve["length"])
    elif kind == "gaussian":
        out["offset"] = check.number(t, "stiffness.offset")
        bumps = t.get("bumps", [])
        if not isinstance(bumps, list):
            raise check.fail("stiffness.bumps", f"expected a list of {{amplitude, center, width}} tables, got {_kind(bumps)}")
        out["bumps"] = []
        for i, bump in enumerate(bumps):
            field = f"stiffness.bumps[{i}]"
            if not isinstance(bump, dict):
                raise check.fail("stiffness.bumps", f"element {i}: expected a table {{amplitude, center, width}}, got {_kind(bump)}")
            for key in bump:
                if key not in ("amplitude", "center", "width"):
                    raise check.fail("stiffness.bumps", f"element {i}: unknown key '{key}' (expected amplitude, center, width)")
            try:
                out["bumps"].append({"amplitude": check.number(bump, "stiffness.bumps.amplitude"),
                                     "center": check.number(bump, "stiffness.bumps.center",
                                                            bound=FAR * curve["length"]),
                                     "width": check.number(bump, "stiffness.bumps.width", positive=True)})
            except ProblemError as exc:
                raise check.fail("stiffness.bumps", f"element {i}: {exc.message} ({field}.{exc.field.split('.')[-1]})") from None
    else:
        s = check.vector(t, "stiffness.s", None, bound=FAR * curve["length"])
        values = check.vector(t, "stiffness.values", None)
        _check_table(check, s, values, curve)
        out["s"], out["values"] = s, values
    return out


def _check_table(check: _Checker, s: list[float], values: list[float], curve: dict) -> None:
    closed, length = curve["closed"], curve["length"]
    if len(s) != len(values):
        raise check.fail("stiffness.values", f"expected as many values as stiffness.s has points ({len(s)}), got {len(values)}")
    from .stiffness import periodic_table

    periodic = closed and periodic_table(values)
    minimum = 3 if periodic else 4
    if len(s) < minimum:
        raise check.fail("stiffness.s", f"expected at least {minimum} points for a "
                         f"{'periodic' if periodic else 'not-a-knot'} cubic spline, got {len(s)}")
    steps = np.diff(s)
    if np.any(steps <= 1e-9 * length) and not np.any(steps <= 0):
        i = int(np.argmax(steps <= 1e-9 * length))
        raise check.fail("stiffness.s", f"points s[{i}] and s[{i + 1}] are closer than 1e-9·L: the spline would be "
                         "ill-conditioned")
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise check.fail("stiffness.s", f"expected strictly increasing arc lengths; s[{i}] = {s[i]:g} is followed by "
                         f"s[{i + 1}] = {s[i + 1]:g} (unsorted or repeated)")
    if closed:
        if abs(s[0]) > 1e-12 * length or abs(s[-1] - length) > 1e-12 * length:
            raise check.fail("stiffness.s", f"a closed curve needs a table spanning exactly [0, L] = "
                             f"[0, {length:g}], got [{s[0]:g}, {s[-1]:g}]")
    elif s[0] > 0 or s[-1] < length * (1 - 1e-12):
        raise check.fail("stiffness.s", f"the table must span [0, L] = [0, {length:g}], got [{s[0]:g}, {s[-1]:g}]")


_LOADS = ("force", "load", "moment", "torque")  # end keys of a dead load, which no end can carry
_RIGID_LOADING = ("loading is rigid, an end prescribes its position and tangent (3-D: normal) and the force and moment "
                  "there are the reactions a, c (3-D a, b, mu) of the solution (README, Conventions, Reading the mechanics)")


def _ends(check: _Checker, data: dict, curve: dict) -> dict:
    dim, closed, length = curve["dimension"], curve["closed"], curve["length"]
    if "ends" in data and closed:
        raise check.fail("ends", "a closed curve has no end conditions: remove [ends] or set curve.closed = false")
    t = check.table(data, "ends")
    out: dict[str, dict] = {}
    for which in ("start", "end"):
        e = check.table(t, f"ends.{which}", explained=dict.fromkeys(_LOADS, _RIGID_LOADING))
        out[which] = {"position": check.vector(e, f"ends.{which}.position", dim, None, bound=FAR * length),
                      "tangent": check.vector(e, f"ends.{which}.tangent", dim, None, unit=True),
                      "normal": check.vector(e, f"ends.{which}.normal", dim, None, unit=True)}
        if which == "end":
            out[which]["turning"] = check.number(e, "ends.end.turning", None)
        if out[which]["normal"] is not None:
            if dim != 3:
                raise check.fail(f"ends.{which}.normal", "end normals exist only for space curves (dimension = 3)")
            if out[which]["tangent"] is None:
                raise check.fail(f"ends.{which}.normal", "a normal needs the tangent at the same end")
            if abs(np.dot(out[which]["normal"], out[which]["tangent"])) > 1e-9:
                raise check.fail(f"ends.{which}.normal", "expected a vector orthogonal to the tangent at that end "
                                 "(its length does not matter: it is normalised, like the tangent)")
    if closed:
        return {}
    start, end = out["start"], out["end"]
    if start["position"] is None and end["position"] is None:
        raise check.fail("ends", "an open curve needs at least one end position (with both ends free the "
                         "minimiser is a straight line anywhere)")
    if (start["position"] is None or end["position"] is None) and start["tangent"] is None and end["tangent"] is None:
        raise check.fail("ends", "an open curve with a free end position needs a prescribed tangent at one end "
                         "(otherwise it can rotate freely)")
    if start["position"] is not None and end["position"] is not None:
        gap = float(np.linalg.norm(np.subtract(end["position"], start["position"])))
        if gap > length * (1 + 1e-12):
            raise check.fail("ends.end.position", f"infeasible: the end points are {gap:g} apart, further than the "
                             f"curve's length L = {length:g}")
        if gap > length * (1 - 1e-12):
            chord = np.subtract(end["position"], start["position"]) / gap
            for which in ("start", "end"):
                tan = out[which]["tangent"]
                if tan is not None and np.dot(tan, chord) < 1 - 1e-9:
                    raise check.fail(f"ends.{which}.tangent", "infeasible: the end points are exactly L apart, so the "
                                     "curve is the straight segment and its tangent must point from start to end")
            _check_straight_holonomy(check, curve["holonomy"], start["normal"], end["normal"], chord)
    if end["turning"] is not None:
        _check_turning(check, start["tangent"], end["tangent"], end["turning"], dim)
    if curve["holonomy"] is not None and (start["normal"] is None or end["normal"] is None):
        raise check.fail("curve.holonomy", "an open curve's holonomy needs a unit normal at both ends "
                         "(ends.start.normal and ends.end.normal)")
    return out


def _check_straight_holonomy(check: _Checker, holonomy: float | None, w_start: list | None, w_end: list | None,
                             chord: np.ndarray) -> None:
    """A straight segment (end points exactly L apart) carries the start normal along unturned, so its holonomy
    is the angle of the end normals about the chord: a prescribed other one is infeasible (Ipopt ground through
    its meshes for minutes on it)."""
    if holonomy is None or w_start is None or w_end is None:
        return
    from .certificate import holonomy_angle, wrapped

    straight = holonomy_angle(np.asarray(w_start), np.asarray(w_end), chord)
    if wrapped(holonomy - straight) > 1e-9:
        raise check.fail("curve.holonomy", f"infeasible: the end points are exactly L apart, so the curve is the "
                         f"straight segment, which carries ends.start.normal along unturned: its holonomy is "
                         f"{straight:.9g} rad (the angle of the end normals about it), got {holonomy:.9g}")


MAX_TURNING = 1e4  # turns of an open planar curve's end angle (ends.end.turning)


def _check_turning(check: _Checker, t0: list | None, t1: list | None, turning: float, dim: int) -> None:
    """``ends.end.turning`` = (θ(L) − θ(0))/2π picks the branch of a planar curve's end angle: it needs both
    tangents and must agree with them up to whole turns."""
    if dim != 2:
        raise check.fail("ends.end.turning", "a turning (in turns) exists only for planar curves (dimension = 2)")
    if t0 is None or t1 is None:
        raise check.fail("ends.end.turning", "the turning picks the branch of the end angle between two prescribed "
                         "tangents: it needs ends.start.tangent and ends.end.tangent")
    if abs(turning) > MAX_TURNING:
        raise check.fail("ends.end.turning", f"expected at most {MAX_TURNING:g} turns either way, got {turning:g}")
    base = (math.atan2(t1[1], t1[0]) - math.atan2(t0[1], t0[0])) / (2 * math.pi)
    if abs(turning - base - round(turning - base)) > 1e-9:
        near = base + math.floor(turning - base)
        raise check.fail("ends.end.turning", f"expected the tangents' angle difference plus whole turns, "
                         f"{base:.9g} + k (e.g. {near:.9g} or {near + 1:.9g}), got {turning:.9g}")


MAX_TRIES = 64  # [initial] tries: solves from that many distinct guesses (ocp_elastica.tries)


def _initial(check: _Checker, data: dict, curve: dict, base_dir: Path) -> dict:
    """The ``[initial]`` table: its shape (default: the figure-eight or the circle for closed curves, the arc
    for open ones), checked against the curve, and the options of that shape."""
    t = check.table(data, "initial")
    dim, closed = curve["dimension"], curve["closed"]
    if closed:
        default = "figure_eight" if curve["turning_number"] == 0 else "circle"
    else:
        default = "arc"
    shape = check.choice(t, "initial.shape", SHAPES, default)
    per_shape: dict[str, tuple[str, ...]] = {
        "circle": ("turns", "tilt", "perturbation"), "figure_eight": ("perturbation",), "line": (), "arc": (),
        "shooting": ("a", "b", "c", "position", "tangent"), "file": ("path",),
        "torus_knot": ("p", "q", "perturbation"), "helix": ("turns", "pitch"),
    }
    if dim == 2:
        per_shape.update(circle=("turns",), figure_eight=())
    _check_shape(check, t, shape, per_shape[shape], dim, closed)
    return _shape_options(check, t, shape, curve, base_dir)


def _check_shape(check: _Checker, t: dict, shape: str, options: tuple[str, ...], dim: int, closed: bool) -> None:
    """Raise the file's error for an option that ``shape`` has not, or a shape of the wrong dimension or
    closedness."""
    for key in t:
        if key not in ("shape", "tries", "seed") and key not in options:
            raise check.fail(f"initial.{key}", f"not an option of shape '{shape}' "
                             f"(expected: {', '.join(options) or 'none'})")
    if shape in ("torus_knot", "helix") and dim != 3:
        raise check.fail("initial.shape", f"shape '{shape}' is a space curve: it needs curve.dimension = 3")
    if shape in ("circle", "figure_eight", "torus_knot") and not closed:
        others = "arc, line, helix" if dim == 3 else "arc, line"
        raise check.fail("initial.shape", f"shape '{shape}' is closed: for an open curve use {others}, shooting or file")
    if shape in ("line", "arc", "helix") and closed:
        others = "circle, figure_eight, torus_knot" if dim == 3 else "circle, figure_eight"
        raise check.fail("initial.shape", f"shape '{shape}' is open: for a closed curve use {others}, shooting or file")


def _shape_options(check: _Checker, t: dict, shape: str, curve: dict, base_dir: Path) -> dict:
    """The validated options of the initial ``shape`` (with their defaults) from the table ``t``."""
    dim = curve["dimension"]
    out: dict[str, Any] = {"shape": shape}
    for key, high in (("tries", MAX_TRIES), ("seed", 2 ** 63 - 1)):  # absent = 1 try (the guess), seed 0
        if key in t:
            out[key] = check.integer(t, f"initial.{key}", low=1 if key == "tries" else 0, high=high)
    if shape == "circle":
        turns = curve["turning_number"] if curve["turning_number"] else 1
        out["turns"] = check.integer(t, "initial.turns", turns, -MAX_COUNT if dim == 2 else 1, MAX_COUNT)
        if out["turns"] == 0:
            raise check.fail("initial.turns", "expected a non-zero number of turns (negative: clockwise, 2-D only)")
        if dim == 3:
            out["tilt"] = check.number(t, "initial.tilt", 0.0, bound=FAR)
            out["perturbation"] = check.number(t, "initial.perturbation", 0.0, bound=FAR)
    elif shape == "figure_eight" and dim == 3:
        out["perturbation"] = check.number(t, "initial.perturbation", 0.0, bound=FAR)
    elif shape == "torus_knot":
        out["p"] = check.integer(t, "initial.p", 2, 1, 1000)
        out["q"] = check.integer(t, "initial.q", 3, 1, 1000)
        common = math.gcd(out["p"], out["q"])
        if common > 1:  # the curve would run common times around the (p/common, q/common) knot
            raise check.fail("initial.q", f"expected p and q without a common factor (a torus knot), got p = "
                                          f"{out['p']}, q = {out['q']}: that curve runs {common} times around the "
                                          f"({out['p'] // common}, {out['q'] // common}) torus knot")
        out["perturbation"] = check.number(t, "initial.perturbation", 0.0, bound=FAR)
    elif shape == "helix":
        out["turns"] = check.integer(t, "initial.turns", 1, -MAX_COUNT, MAX_COUNT)
        if out["turns"] == 0:
            raise check.fail("initial.turns", "expected a non-zero number of turns (negative: a left-handed helix)")
        out["pitch"] = check.number(t, "initial.pitch", 0.0, bound=FAR * curve["length"])
    elif shape == "shooting":
        out["a"] = check.vector(t, "initial.a", dim, bound=1e100)
        if dim == 2:
            out["c"] = check.number(t, "initial.c", bound=1e100)
            if "b" in t:
                raise check.fail("initial.b", "in 2-D the shooting constants are a = [a1, a2] and c")
        else:
            out["b"] = check.vector(t, "initial.b", 3, bound=1e100)
            if "c" in t:
                raise check.fail("initial.c", "in 3-D the shooting constants are a = [3] and b = [3]")
        origin = [0.0] * dim
        e1 = [1.0] + [0.0] * (dim - 1)
        out["position"] = check.vector(t, "initial.position", dim, origin, bound=FAR * curve["length"])
        out["tangent"] = check.vector(t, "initial.tangent", dim, e1, unit=True)
    elif shape == "file":
        raw = check.string(t, "initial.path")
        path = Path(raw) if Path(raw).is_absolute() else base_dir / raw
        try:
            read_guess_file(path, dim)
        except ValueError as exc:
            raise check.fail("initial.path", f"'{_cut(str(path), 200)}': {exc}") from None
        out["path"] = str(path)
    return out


def _solver(check: _Checker, data: dict) -> dict:
    t = check.table(data, "solver")
    accuracy = check.choice(t, "solver.accuracy", tuple(PRESETS), DEFAULTS["solver"]["accuracy"])
    d = {**DEFAULTS["solver"], **PRESETS[accuracy]}
    tol = check.number(t, "solver.tol", d["tol"], positive=True, bound=None)
    if tol < 1e-16 or tol > MAX_TOL:
        raise check.fail("solver.tol", f"expected a tolerance between 1e-16 and {MAX_TOL:g}, got {tol:g} (below about "
                         f"{CERTIFIABLE_TOL:g} double precision cannot certify a curve anyway)")
    mode = check.choice(t, "solver.mode", tuple(MODES), d["mode"])
    intervals = check.integer(t, "solver.intervals", d["intervals"], 1, 100000)
    cap = t.get("max_intervals")
    if isinstance(cap, int) and not isinstance(cap, bool) and 1 <= cap < intervals:
        raise check.fail("solver.max_intervals", f"expected an integer from solver.intervals = {intervals} (the first "
                         f"mesh, which the cap cannot be below) to 100000, got {cap}")
    return {"accuracy": accuracy, "mode": mode,
            "intervals": intervals,
            "degree": check.integer(t, "solver.degree", d["degree"], 1, 9),  # CasADi has points up to 9
            "scheme": check.choice(t, "solver.scheme", ("legendre", "radau"), d["scheme"]),
            "tol": tol,
            "refine": check.boolean(t, "solver.refine", d["refine"]),
            "max_intervals": check.integer(t, "solver.max_intervals", max(d["max_intervals"], intervals), intervals,
                                           100000),
            "max_iter": check.integer(t, "solver.max_iter", MODES[mode].default_max_iter(d["max_iter"]), 1,
                                      MAX_COUNT),
            "time_limit": check.number(t, "solver.time_limit", None, positive=True),
            "stability": check.boolean(t, "solver.stability", d["stability"])}


def _output(check: _Checker, data: dict, curve: dict) -> dict:
    d = DEFAULTS["output"]
    t = check.table(data, "output")
    out = {"samples": check.integer(t, "output.samples", d["samples"], 2, MAX_SAMPLES),
           "plot": check.boolean(t, "output.plot", d["plot"]),
           "formats": _formats(check, t, curve),
           "style": check.choice(t, "output.style", ("standard", "paper"), d["style"])}
    if curve["closed"] and "obj" in out["formats"] and out["samples"] < 4:
        raise check.fail("output.samples", f"expected at least 4 for the obj export of a closed curve (its tube "
                         f"welds the last ring to the first), got {out['samples']}")
    return out


def _formats(check: _Checker, table: dict, curve: dict) -> list[str]:
    from .export import FORMATS, PLANAR_ONLY

    raw = table.get("formats", [])
    if not isinstance(raw, list) or not all(isinstance(f, str) for f in raw):
        raise check.fail("output.formats", f"expected a list of format names ({', '.join(FORMATS)}), got "
                         f"{_kind(raw) if not isinstance(raw, list) else 'a list with non-strings'}")
    out: list[str] = []
    for name in raw:
        key = name.lower().lstrip(".")
        if key not in FORMATS:
            hint = (" (the JSON is always written; the PNG is output.plot)" if key in ("json", "png") else
                    "".join(f" (did you mean '{c}'?)" for c in difflib.get_close_matches(key, FORMATS, n=1)))
            raise check.fail("output.formats", f"unknown format {name!r}; expected some of {', '.join(FORMATS)}{hint}")
        if key in PLANAR_ONLY and curve["dimension"] != 2:
            raise check.fail("output.formats", f"{key} holds planar curves only (curve.dimension = 2); a space "
                             "curve can be exported as obj or vtp")
        if key not in out:
            out.append(key)
    return out


def _bounded_by_parameters(stiffness: dict) -> bool:
    """Whether the validated ``stiffness`` passes :func:`_check_stiffness_positive` by its parameters alone: a
    constant in [1/HUGE, HUGE] (what its validation requires), or a sinusoid with offset − |amplitude| ≥ 1/HUGE and
    offset + |amplitude| ≤ HUGE. Every evaluated ϱ lies between those two sums as rounded: |sin| ≤ 1, and the
    rounded product and sum are monotone in their arguments, so no grid point can fail."""
    if stiffness["profile"] == "constant":
        return 1 / HUGE <= stiffness["value"] <= HUGE
    if stiffness["profile"] == "sinusoid":
        offset, amplitude = float(stiffness["offset"]), abs(float(stiffness["amplitude"]))
        return offset - amplitude >= 1 / HUGE and offset + amplitude <= HUGE
    return False


def _check_stiffness_positive(check: _Checker, problem: Problem) -> None:
    """ϱ positive and finite on [0, L] within [1/HUGE, HUGE]: by the parameters when they bound it
    (:func:`_bounded_by_parameters`), else on the grid (:func:`_check_stiffness_on_grid`, its errors)."""
    if not _bounded_by_parameters(problem.stiffness):
        _check_stiffness_on_grid(check, problem)


def _check_stiffness_on_grid(check: _Checker, problem: Problem) -> None:
    """ϱ within [1/HUGE, HUGE] at :data:`STIFFNESS_GRID` points of [0, L], the profile's critical points and a
    table's knots; raises the first failure."""
    from .stiffness import make_profile

    profile = make_profile(problem.stiffness, problem.closed)
    s = np.linspace(0.0, problem.length, STIFFNESS_GRID)
    s = np.union1d(s, profile.critical_points(problem.length))
    if problem.stiffness["profile"] == "table":
        s = np.union1d(s, np.clip(problem.stiffness["s"], 0.0, problem.length))
    with np.errstate(all="ignore"):
        rho, _ = profile.evaluate(s)
    bad = ~np.isfinite(rho) | (rho < 1 / HUGE) | (rho > HUGE)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise check.fail("stiffness.profile", f"the stiffness must be positive and finite on [0, L], within "
                         f"[{1 / HUGE:g}, {HUGE:g}]; ϱ({s[i]:.6g}) = {rho[i]:.6g}")

