"""The solution object and its JSON file (the output contract: later versions add fields, never rename).

A :class:`Solution` is immutable, its records and samples too (:class:`Record`, :class:`Samples`); its
``status`` is "solved" (Ipopt converged and the certificate passed), "not_certified" (converged, certificate
failed) or "not_converged"; ``message`` says why and what to change.
"""

from __future__ import annotations

import decimal
import json
import math
import numbers
import os
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # numpy itself is imported where it is used: reading a JSON needs none
    from numpy.typing import ArrayLike

from .curves.layouts import layout_for
from .outputs import Staged
from .readonly import ReadOnlyDict, ReadOnlyList, freeze, pair, thaw
from .status import Status

STATUSES = tuple(s.value for s in Status)  # the JSON strings of ocp_elastica.status.Status
EVALUATE_SLACK = 1e-9  # Solution.evaluate accepts s in [−slack·L, (1 + slack)·L]: rounding of s = σL, not more
EVALUATE_CHUNK = 65536  # Solution.evaluate's points per dense-output call: bounds its working set (≈ 40 MB)


def _check_arc_lengths(s, length: float, rounding: float = EVALUATE_SLACK) -> None:
    """Raise ``ValueError`` unless every arc length in ``s`` (an array, length units) is finite and within
    [0, ``length``] up to max(:data:`EVALUATE_SLACK`, ``rounding``)·``length``, naming the first offending value
    (``rounding``: the relative spacing of the caller's number type, so that float32(L) is the curve's end)."""
    import numpy as np

    slack = max(EVALUATE_SLACK, rounding) * length
    bad = ~np.isfinite(s) | (s < -slack) | (s > length + slack)
    if np.any(bad):
        value = float(s[np.argmax(bad)])
        raise ValueError(f"Solution.evaluate: s = {value!r} is outside the curve's arc lengths [0, L] = "
                         f"[0, {length!r}]")


def _collocation_arrays(c: dict, dimension: int) -> dict[str, Any] | None:
    """The arrays ``edges``, ``nodes``, ``end`` and ``constants`` (None in files of versions without them) of the
    collocation record ``c`` of a solution of ``dimension``; None when they are not finite (a null in them, as a
    failed solve writes). Raises ``ValueError`` naming the first malformed entry (a hand-edited or truncated file: a
    missing or mistyped entry, edges not increasing from 0 to 1, node or end states or constants of the wrong
    shape), which :meth:`Solution.evaluate` would otherwise meet as an IndexError, a CasADi assertion or, for
    reversed edges, as positions far off the curve."""
    import numpy as np

    def bad(key: str, expected: str) -> ValueError:
        return ValueError(f"Solution.evaluate: the collocation record is malformed: collocation.{key}: expected "
                          f"{expected}")

    def floats(key: str) -> np.ndarray:
        try:
            return np.asarray(c.get(key), dtype=float)  # null entries become NaN: not finite
        except (TypeError, ValueError):  # a string, a table, a ragged list: no array of the shape wanted
            return np.zeros(())

    scheme, degree = c.get("scheme"), c.get("degree")
    if scheme not in ("legendre", "radau"):
        raise bad("scheme", f"legendre or radau, got {scheme!r}")
    if isinstance(degree, bool) or not isinstance(degree, int) or not 1 <= degree <= 9:
        raise bad("degree", f"an integer from 1 to 9, got {degree!r}")
    edges = floats("edges")
    if (edges.ndim != 1 or edges.size < 2 or not np.all(np.isfinite(edges)) or np.any(np.diff(edges) <= 0)
            or abs(edges[0]) > 1e-12 or abs(edges[-1] - 1.0) > 1e-12):
        raise bad("edges", "increasing mesh edges from 0 to 1 (σ = s/L)")
    columns, rows = (edges.size - 1) * (degree + 1), (3,) if dimension == 2 else (6, 9)
    nodes = floats("nodes")
    if nodes.ndim != 2 or nodes.shape[0] not in rows or nodes.shape[1] != columns:
        raise bad("nodes", f"{' or '.join(map(str, rows))} rows of {columns} numbers (one per state; "
                  f"{edges.size - 1} intervals × (degree + 1) nodes)")
    end = floats("end")
    if end.shape != (nodes.shape[0],):
        raise bad("end", f"{nodes.shape[0]} numbers (the end state)")
    arrays = {"edges": edges, "nodes": nodes, "end": end, "constants": None}
    if c.get("constants") is not None:
        constants, count = floats("constants"), 3 if dimension == 2 else 6
        if constants.shape != (count,):
            raise bad("constants", f"{count} numbers (the scaled constants)")
        scale = c.get("stiffness_scale")
        if (isinstance(scale, bool) or not isinstance(scale, numbers.Real) or not math.isfinite(scale)
                or scale <= 0):
            raise bad("stiffness_scale", f"a positive number, got {scale!r}")
        arrays["constants"] = constants
    finite = all(np.all(np.isfinite(v)) for v in arrays.values() if v is not None)
    return arrays if finite else None


READ_ONLY = ("a Solution is read-only, its records and samples too (the record of one solve): make a changed copy "
             "with dataclasses.replace(sol, field=...), or change the plain copy data = sol.to_dict() and read it "
             "back with oe.Solution.from_dict(data)")


class Record(ReadOnlyDict):
    """A record of a :class:`Solution` (``multipliers``, ``solver``, ``mesh``, ``collocation``, …): a read-only
    dict, its dicts and lists too (a write raises ``TypeError`` saying how to get a changed copy); ``dict(record)``
    is a plain copy."""

    __slots__ = ()
    read_only = READ_ONLY


class Samples(ReadOnlyList):
    """A list of a :class:`Solution` (``s``, ``position``, the rows of ``collocation.nodes``, …): read-only like
    :class:`Record`; equal to the plain list of its items, ``list(samples)`` is a plain copy."""

    __slots__ = ()
    read_only = READ_ONLY


pair(Record, Samples)


def write_atomic(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` (text as UTF-8) to ``path`` atomically: a temporary file in the same folder, renamed into
    place, with the mode a plain open would give (0666 less the umask). Parent folders are created."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with Staged() as staged:
        staged.write_bytes(path, data.encode("utf-8") if isinstance(data, str) else data)
        staged.commit()
    return path


@dataclass(frozen=True)
class Solution:
    """A computed curve with its evidence. Units: those of the problem file (arc length s, positions,
    curvature 1/length, stiffness ϱ, energy B = ½∫ϱ|T'|² ds in stiffness/length). Read-only throughout: the
    dicts and lists in it are :class:`Record` and :class:`Samples` (a write raises ``TypeError``); a changed copy
    is ``dataclasses.replace(sol, field=...)`` or ``Solution.from_dict`` of the plain copy :meth:`to_dict`.

    ``multipliers``: in 2-D ``{"a": [a1, a2], "c": c, "Lambda": [...]}`` with ϱκ = −⟨Ja, γ⟩ + c and
    Λ = ½ϱκ² − ⟨a, T⟩ (Hafner theorem). ``residuals``: ``euler_lagrange`` (max |ϱκ + ⟨Ja, γ⟩ − c| at the
    collocation points, relative to max |ϱκ|), ``reintegration`` (largest distance between the
    collocation curve and the cvodes re-integration on the certificate's grid of d + 2 points per mesh interval,
    relative to L), ``closure``
    (closure or end-condition gap of the re-integrated curve, relative to L). ``certificate`` holds
    the raw figures and thresholds; ``solver`` the discretisation, iterations and timings (seconds).
    ``error_estimate``: ``{"position": max |γ − γ_exact| / L at both sides of every mesh point, "tangent",
    "curvature", "Lambda", the constants', "energy": |B − B_exact| / max(|B|, ϱ_ref/L)}`` (README, "Accuracy"),
    estimated on the solve's own mesh by a Newton–Kantorovich step of the multiple-shooting system
    (:mod:`ocp_elastica.estimate`; where that step does not remove the residual, by comparison with the solve on
    the mesh with every interval halved); also with ``solver.refine = false``, None from a one-mesh
    :meth:`Solver.solve <ocp_elastica.solve.Solver.solve>` and when no converged solve was estimated; ``mesh``: ``{"intervals", "uniform", "edges" (in s), "history"}``, one history entry
    per mesh tried (intervals, status, energy, estimate, iterations, timings). ``ends_turning``: the turning
    (θ(L) − θ(0))/2π in turns imposed between the two prescribed tangents of an open planar curve (the
    branch of the end angle), else None. ``connections``: the paper's
    connections with dynamics (README, "The paper's connections"): in 3-D ``{"filament": {rotation,
    translation, axis, …}}``, in 2-D ``{"pendulum": {q, phi, …}, "inflection_points": {s, position, …}}``.
    ``conventions``: the sign conventions of the solution's dimension. ``collocation``: the solve's own
    polynomials ``{"scheme", "degree", "edges" (σ = s/L), "nodes" (scaled node states), "end"}``, read by
    :meth:`evaluate` (None in files of earlier versions).
    ``reactions``: an open curve's end reactions, ``{"start": {"force", "moment"}, "end": {...}}``, the force and
    moment (2-D: about +e₃) that each support exerts on the rod (:func:`ocp_elastica.reactions.end_reactions`;
    None for closed curves, non-finite constants and files of earlier versions).
    ``stability`` (with ``solver.stability``, else None): ``{"index", "eigenvalues" (the smallest second
    variations δ²B, energy units, directions with (1/L)∫|δT|² ds = 1), "zero_modes", "stable", "mesh_check",
    …}`` (README, "Stability").
    """

    status: str
    message: str
    name: str
    dimension: int
    closed: bool
    length: float
    s: list
    position: list
    tangent: list
    curvature: list
    stiffness: list
    energy: float
    turning_number: int | None
    holonomy: float | None
    multipliers: dict
    residuals: dict
    certificate: dict
    solver: dict
    problem: dict
    error_estimate: dict | None = None
    mesh: dict | None = None
    ends_turning: float | None = None
    connections: dict | None = None
    stability: dict | None = None
    conventions: str | None = None  # None: those of the dimension (a file written without the field)
    collocation: dict | None = None
    alternatives: list | None = None  # with [initial] tries > 1: every distinct certified curve (ocp_elastica.tries)
    tries: dict | None = None  # with [initial] tries > 1: count, seed, each try's label, status, energy
    reactions: dict | None = None  # open curves: the supports' force and moment on the rod (ocp_elastica.reactions)
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:  # read-only throughout: evaluate, export and save read these
            value = getattr(self, name)
            frozen = freeze(value, Record.kinds)
            if frozen is not value:
                object.__setattr__(self, name, frozen)
        if self.conventions is None:
            try:
                conventions = layout_for(self.dimension).conventions
            except (TypeError, ValueError):  # a bad dimension: the checks of the loader say so
                conventions = ""
            object.__setattr__(self, "conventions", conventions)

    @property
    def ok(self) -> bool:
        return self.status == "solved"

    def __repr__(self) -> str:
        """A one-line summary (status, name, dimension, closed, length, energy, the number of samples, message),
        not every sample and record: those are the fields (``sol.position``, …) and :meth:`to_dict`."""
        samples = len(self.s) if isinstance(self.s, list) else None
        return (f"Solution(status={self.status!r}, name={self.name!r}, dimension={self.dimension!r}, "
                f"closed={self.closed!r}, length={self.length!r}, energy={self.energy!r}, samples={samples!r}, "
                f"message={self.message!r})")

    def evaluate(self, s: float | ArrayLike) -> dict[str, Any]:
        """The curve at the arc lengths ``s`` (any values in [0, L], scalar or array), from the solve's own data
        (``collocation``: scheme, degree, mesh ``edges`` in σ = s/L, scaled node states, end state, scaled
        ``constants`` and ``stiffness_scale``), not interpolated between the samples: the Euler–Lagrange ODE
        re-integrated with the solve's constants from the state at the left edge of the interval holding s,
        through the certificate grid, and its dense output between (:meth:`~ocp_elastica.trajectory.Trajectory.dense`;
        the samples of the file are made the same way), so every value
        has the accuracy of the mesh points. Files of versions without ``constants`` are read off the
        collocation polynomials instead. Returns ``{"s" (n), "position" (n × dim), "tangent" (n × dim),
        "curvature"}`` with the curvature the signed κ (n) in 2-D and the curvature vector T' (n × 3) in 3-D, n the
        number of values in ``s`` (an array of any shape is read flat, in C order; empty: n = 0); in 3-D also
        ``"normal"`` (n × 3), the parallel normal U of the samples' curvature function (κ₁, κ₂) = (−⟨T', U⟩,
        −⟨T', T×U⟩): (T, U, T×U) is a right-handed orthonormal frame without twist (U' = −⟨U, T'⟩T), to sweep a
        tube along the curve (on a closed curve U(L) is U(0) turned about T by the holonomy; a file of a version
        without ``constants`` has it only when its model carries U). A
        solution loaded from its JSON evaluates identically. Raises ``ValueError`` without a collocation
        record (files of earlier versions) or with a null in it (a failed solve), and for an ``s`` that is not
        finite or lies outside [0, L] by more than :data:`EVALUATE_SLACK`·L, or by more than the spacing of a
        float32 or float16 ``s`` (float32(L) may exceed L: it is the end) (the polynomials extrapolated there
        are no part of the curve)."""
        import numpy as np

        from .collocation import scheme
        from .trajectory import Trajectory
        from .mesh import Mesh

        c = self.collocation
        arrays = _collocation_arrays(c, self.dimension) if c else None
        if arrays is None:
            raise ValueError("this solution has no finite collocation record to evaluate (an earlier version's "
                             "file, or a solve that returned non-finite numbers)")
        mesh = Mesh(arrays["edges"], scheme(c["scheme"], c["degree"]))
        empty = np.zeros((0, 0))
        trajectory = Trajectory(mesh, arrays["nodes"], arrays["end"], empty, empty, empty)
        given = np.asarray(s)
        real = given.dtype.kind in "iuf" or (given.dtype.kind == "O" and all(
            isinstance(v, (numbers.Real, decimal.Decimal)) and not isinstance(v, bool) for v in given.ravel()))
        if not real:  # None or a string read as NaN or a float() error, complex as a TypeError
            raise ValueError(f"Solution.evaluate: s must be real numbers, arc lengths in [0, L] = [0, {self.length!r}]; "
                             f"got {str(s)[:60]!r} (a {type(s).__name__})")
        s = given.astype(float).ravel()
        _check_arc_lengths(s, self.length, float(np.finfo(given.dtype).eps) if given.dtype.kind == "f" else 0.0)
        if s.size == 0:  # no points: the fields' shapes with no rows (the dense output maps over at least one)
            return {key: value[:0] for key, value in self.evaluate(0.0).items()}
        out: dict[str, Any] = {}
        for i in range(0, s.size, EVALUATE_CHUNK):  # in chunks: the dense output's working set is ~0.6 kB a point
            part = self._evaluate_chunk(s[i:i + EVALUATE_CHUNK], trajectory, arrays)
            for key, value in part.items():
                if key not in out:
                    out[key] = np.empty((s.size, *value.shape[1:]))
                out[key][i:i + len(value)] = value
        return out

    def _evaluate_chunk(self, s, trajectory, arrays: dict[str, Any]) -> dict[str, Any]:
        """:meth:`evaluate` at the checked arc lengths ``s`` (a float array) on the solve's ``trajectory``."""
        import numpy as np

        from .curves import geometry_for

        geometry = geometry_for(self.dimension)
        if arrays["constants"] is None:
            values, slopes = trajectory.states(s / self.length)
        else:
            from .stiffness import make_profile

            # the validated stiffness table alone: re-validating the whole problem reads an initial.path guess
            # file, which need not exist where the solution is read
            c = self.collocation
            profile, scale = make_profile(self.problem["stiffness"], self.closed), float(c["stiffness_scale"])
            args = (geometry.el_rhs, arrays["constants"], profile, self.length, scale)
            starts = geometry.el_starts(trajectory)
            values, slopes = trajectory.dense(s / self.length, *args, starts)
        position, tangent, curvature = geometry.curve(values, slopes, self.length)
        out = {"s": s, "position": position, "tangent": tangent, "curvature": curvature}
        if self.dimension == 3 and (arrays["constants"] is not None or trajectory.nx == 9):
            start = (self.problem.get("ends") or {}).get("start") or {}
            out["normal"] = (values[6:9].T if arrays["constants"] is None else geometry.parallel_normal(
                trajectory, s / self.length, values, tangent, starts, args, self.closed, start.get("normal")))
        return out

    def to_dict(self) -> dict[str, Any]:
        """The solution as plain, writable dicts and lists (the JSON file's object; :meth:`from_dict` reads it
        back), the fields of ``extra`` at the top level."""
        data = {f.name: thaw(getattr(self, f.name)) for f in fields(self)}
        extra = data.pop("extra")
        data.update(extra)
        return data

    def to_json(self) -> str:
        """The JSON text of the solution file (strict JSON: no NaN or infinity)."""
        return json.dumps(self.to_dict(), indent=1, allow_nan=False) + "\n"

    def save(self, path: str | Path) -> Path:
        """Write the JSON atomically (a temporary file renamed into place, created with the umask's mode);
        creates missing parent folders; returns the path."""
        return write_atomic(path, self.to_json())

    def save_guess(self, path: str | Path) -> Path:
        """Write, as :meth:`save` does, only what :func:`read_guess_file` reads (the dimension, the samples
        :data:`GUESS_SAMPLES` and the multipliers): an initial guess file at a fraction of the whole file's cost."""
        return write_json(path, {key: getattr(self, key) for key in ("dimension", *GUESS_SAMPLES, "multipliers")})

    @classmethod
    def load(cls, path: str | Path) -> "Solution":
        """Read a solution JSON written by :meth:`save`."""
        with open(path, encoding="utf-8") as fh:
            return cls.from_dict(json.load(fh))

    @classmethod
    def required_fields(cls) -> list[str]:
        """The fields a solution's dict must hold (those without a default), in their order."""
        return [name for name, f in cls.__dataclass_fields__.items()
                if f.default is MISSING and f.default_factory is MISSING]

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Solution":
        """The inverse of :meth:`to_dict`: fields not of this version go to ``extra``. Raises ``ValueError``
        naming the missing fields when ``data`` is not a solution's dict (e.g. another JSON file)."""
        if not isinstance(data, dict):
            raise ValueError(f"not a solution written by ocp-elastica (a JSON {type(data).__name__}, expected an "
                             "object)")
        missing = [name for name in cls.required_fields() if name not in data]
        if missing:
            raise ValueError(f"not a solution written by ocp-elastica (missing fields: {', '.join(missing)})")
        names = {f for f in cls.__dataclass_fields__ if f != "extra"}
        known = {k: v for k, v in data.items() if k in names}
        return cls(**known, extra={k: v for k, v in data.items() if k not in names})


MAX_GUESS_BYTES = 512 * 2 ** 20  # a solution file of 10⁶ samples is about 200 MB


GUESS_SAMPLES = ("s", "position", "tangent", "curvature")  # the samples a guess file must hold


def read_guess_file(path: str | Path, dimension: int) -> dict[str, Any]:
    """The curve of a solution file for use as an initial guess of a problem of ``dimension`` (a 2-D solution
    may start a 3-D problem, not the other way round).

    Returns ``{"dimension", "s" (n,), "position" (n × m), "tangent" (n × m), "curvature" (n,) in 2-D or
    (n × 2) in 3-D, "multipliers" (dict, possibly empty)}`` as numpy arrays, m the file's dimension.
    Raises ``ValueError`` with a one-line reason: not a regular file (directory, FIFO, device), not UTF-8 JSON,
    not a solution file (top level not an object, a missing or malformed field, arrays of different
    lengths, fewer than 2 samples), non-finite numbers, arc lengths not starting at 0 or not strictly
    increasing, a ``dimension`` field that disagrees with the arrays, a 3-D solution for a 2-D problem."""
    data = _read_json_object(Path(path))
    for key in GUESS_SAMPLES:
        if key not in data:
            raise ValueError(f"not a solution file: missing '{key}'")

    s = _array(data, "s", None)
    position = _array(data, "position", (2, 3))
    m = position.shape[1]
    tangent = _array(data, "tangent", (m,))
    curvature = _array(data, "curvature", layout_for(m).curvature_shape or None)
    n = len(s)
    if n < 2:
        raise ValueError("not a solution file: 's' needs at least 2 samples")
    for key, values in (("position", position), ("tangent", tangent), ("curvature", curvature)):
        if len(values) != n:
            raise ValueError(f"not a solution file: '{key}' has {len(values)} samples, 's' has {n}")
    if "dimension" in data and (isinstance(data["dimension"], bool) or data["dimension"] != m):
        raise ValueError(f"'dimension' is {repr(data['dimension'])[:60]} but 'position' has {m} coordinates")
    if m > dimension:
        raise ValueError(f"a {m}-D solution for a {dimension}-D problem (a 2-D solution may start a 3-D one, not "
                         "the other way round)")
    _check_curve(s, position, tangent)
    multipliers = _guess_multipliers(data, m)
    return {"dimension": m, "s": s, "position": position, "tangent": tangent, "curvature": curvature,
            "multipliers": {k: multipliers[k] for k in ("a", "b", "c") if multipliers.get(k) is not None}}


def _check_curve(s, position, tangent) -> None:
    """``ValueError`` for arc lengths not strictly increasing from 0, a length outside [1e-50, 1e50], positions
    far from the origin or a zero tangent (see :func:`read_guess_file`)."""
    import numpy as np

    length = s[-1] - s[0]
    if np.any(np.diff(s) <= 0):
        i = int(np.argmax(np.diff(s) <= 0))
        raise ValueError(f"'s' must be strictly increasing: s[{i}] = {s[i]:g}, s[{i + 1}] = {s[i + 1]:g}")
    if abs(s[0]) > 1e-12 * length:
        raise ValueError(f"'s' must start at 0, got {s[0]:g}")
    if not 1e-50 <= length <= 1e50:
        raise ValueError(f"the curve's length s[-1] = {length:g} is outside [1e-50, 1e50]")
    if np.max(np.abs(position)) > 1e6 * length:
        raise ValueError("'position' is further than 10⁶·L from the origin")
    if np.min(np.linalg.norm(tangent, axis=1)) == 0.0:
        raise ValueError("'tangent' has a zero vector")


def _guess_multipliers(data: dict, m: int) -> dict:
    """The file's ``multipliers`` (an object: a of m numbers, b of 3, c a number, each finite when present);
    ``ValueError`` otherwise."""
    multipliers = data.get("multipliers") or {}
    if not isinstance(multipliers, dict):
        raise ValueError(f"'multipliers' must be an object, got {_json_kind(multipliers)}")
    for key, size in (("a", m), ("b", 3), ("c", None)):
        value = multipliers.get(key)
        if value is None:
            continue
        ok = (isinstance(value, list) and len(value) == size and all(_finite_number(v) for v in value)) \
            if size else _finite_number(value)
        if not ok:
            what = f"a list of {size} finite numbers" if size else "a finite number"
            raise ValueError(f"'multipliers.{key}' must be {what}")
    return multipliers


def _array(data: dict, key: str, columns: tuple[int, ...] | None):
    """``data[key]`` as a float array: numbers (``columns`` None) or rows of one of ``columns`` numbers, all
    finite; ``ValueError`` with a one-line reason otherwise (see :func:`read_guess_file`)."""
    import numpy as np

    raw = data[key]
    if not isinstance(raw, list) or not raw:
        got = "an empty list" if raw == [] else _json_kind(raw)
        raise ValueError(f"not a solution file: '{key}' must be a non-empty list, got {got}")
    try:
        values = np.array(raw, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"not a solution file: '{key}' must hold numbers only") from None
    if values.ndim != (1 if columns is None else 2) or (columns is not None and values.shape[1] not in columns):
        shape = "numbers" if columns is None else f"rows of {' or '.join(map(str, columns))} numbers"
        raise ValueError(f"not a solution file: '{key}' must be a list of {shape}")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"'{key}' holds a NaN or infinite value")
    return values


def _read_json_object(path: Path) -> dict[str, Any]:
    """The JSON object in the regular file ``path`` (at most MAX_GUESS_BYTES, UTF-8); ``ValueError`` with a
    one-line reason otherwise (see :func:`read_guess_file`)."""
    import stat

    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise ValueError("does not exist") from None
    except OSError as exc:
        raise ValueError(f"cannot be read ({exc.strerror})") from None
    if not stat.S_ISREG(info.st_mode):
        kind = "a folder" if stat.S_ISDIR(info.st_mode) else "a FIFO" if stat.S_ISFIFO(info.st_mode) else \
            "a device" if stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode) else "a special file"
        raise ValueError(f"not a regular file (it is {kind})")
    if info.st_size > MAX_GUESS_BYTES:
        raise ValueError(f"not a solution file: larger than {MAX_GUESS_BYTES // 2 ** 20} MiB")
    try:
        data = json.loads(path.read_bytes().decode("utf-8"))
    except OSError as exc:
        raise ValueError(f"cannot be read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise ValueError("not a solution file: not UTF-8 text") from None
    except (json.JSONDecodeError, RecursionError) as exc:
        where = f" (line {exc.lineno})" if isinstance(exc, json.JSONDecodeError) else ""
        raise ValueError(f"not a solution file: not JSON{where}") from None
    if not isinstance(data, dict):
        raise ValueError(f"not a solution file: expected a JSON object at the top level, got {_json_kind(data)}")
    return data


def _finite_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _json_kind(value: Any) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean", int: "a number",
            float: "a number", type(None): "null"}.get(type(value), type(value).__name__)


def write_json(path: str | Path, data: Any) -> Path:
    """Write ``data`` as JSON (no NaN) atomically with the umask's mode (:func:`write_atomic`); the folder is
    created if missing. Returns the path."""
    return write_atomic(path, json.dumps(data, indent=1, allow_nan=False) + "\n")
