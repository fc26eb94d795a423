"""Exports of a solution for other programs: CSV and NPZ (the samples), OBJ (a tube mesh of the rod, for
rendering and 3-D printing), SVG (planar curves at true scale: the bending jig and the flat strip to cut) and
VTP (a VTK polyline with point data, for ParaView).

Every file is rendered in memory first and then written atomically, so a failed export writes nothing. Units
are those of the problem file unless ``units`` says what one file length unit is (then SVG and OBJ are written
in millimetres). A solution that is not "solved" says so in every file it is exported to.
"""

from __future__ import annotations

import argparse
import difflib
import io
import json
import math
import numbers
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable
from xml.sax.saxutils import escape

import numpy as np

from .curves.layouts import layout_for
from .curves.frames import parallel_frame  # the one parallel-frame transport (also public here)
from .outputs import OutputError, Staged, prepare_directory, remove_created
from .solution import STATUSES, Solution

FORMATS = {
    "csv": "the samples (s, position, tangent, curvature, ϱ, Λ) as a table with a commented header",
    "npz": "the samples as NumPy arrays and everything else of the solution as JSON (key 'metadata')",
    "obj": "a watertight triangle mesh of the rod: a tube of radius r(s) from ϱ(s)",
    "svg": "planar curves only: the centreline at true scale (bending jig) and the flat strip to cut",
    "vtp": "a VTK XML PolyData polyline with the samples as point data (ParaView)",
}
PLANAR_ONLY = ("svg",)
# r = r₀·(ϱ/ϱ_max)^p: a round wire of one material has bending stiffness EI ∝ r⁴
RADIUS_LAWS = {"quartic-root": 0.25, "linear": 1.0, "constant": 0.0}
UNITS_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4}  # millimetres per file length unit
DEFAULT_SIDES = 24
DEFAULT_RADIUS_FRACTION = 0.01  # default r₀ = L/100, halved as often as needed for the tube not to fold
DEFAULT_STRIP_FRACTION = 0.05  # default strip width at ϱ_max: L/20
STRIP_TICKS = 10  # marks at s = k·L/10 on the jig and on the strip, to align the two


class ExportError(ValueError):
    """An export that cannot be made: unknown format, unreadable solution file, bad option."""


@dataclass(frozen=True)
class Tube:
    """Triangle mesh of a tube around the curve. ``vertices`` (V×3; ring after ring of ``sides`` vertices, then
    the two cap centres of an open curve), ``faces`` (F×3 vertex indices, 0-based, counter-clockwise seen from
    outside), ``normals`` (V×3 unit outward vertex normals: the tube surface's, at the rims of the end caps the
    mean of the tube's and the cap's); ``radius`` r at the samples, ``r0`` the radius at ϱ_max (file units);
    ``twist`` the angle (radians) by which the parallel-transported frame fails to close on a closed curve, which
    is distributed along it (0 for open curves)."""

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    radius: np.ndarray
    r0: float
    twist: float


# ---------------------------------------------------------------------------------------------- reading
def load_solution(path: str | Path) -> Solution:
    """Read a solution JSON and check the sampled fields the exports use; raises :class:`ExportError` with
    one message naming the file and what is wrong."""
    path = Path(path)
    try:
        sol = Solution.load(path)
    except FileNotFoundError:
        raise ExportError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ExportError(f"{path}: is a directory, expected a solution JSON file") from None
    except OSError as exc:
        raise ExportError(f"{path}: cannot read the file ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise ExportError(f"{path}: not a solution JSON file (not UTF-8 text)") from None
    except json.JSONDecodeError as exc:
        raise ExportError(f"{path}:{exc.lineno}: not a solution JSON file (invalid JSON: {exc.msg})") from None
    except (TypeError, AttributeError, ValueError):
        raise ExportError(f"{path}: not a solution JSON file written by ocp-elastica "
                          f"(expected an object with the fields {', '.join(Solution.required_fields())})") from None
    check_solution(sol, str(path))
    return sol


def check_solution(sol: Solution, source: str = "<solution>") -> None:
    """Check that the sampled fields of ``sol`` have consistent shapes and finite values (ϱ > 0); raises
    :class:`ExportError` naming ``source`` and the field."""
    def fail(field: str, message: str) -> ExportError:
        return ExportError(f"{source}: field '{field}': {message}")

    if isinstance(sol.dimension, bool) or not isinstance(sol.dimension, int):
        raise fail("dimension", f"expected 2 or 3, got {sol.dimension!r}")
    try:
        layout = layout_for(sol.dimension)
    except ValueError as exc:
        raise fail("dimension", str(exc)) from None
    d = sol.dimension
    if sol.status not in STATUSES:
        raise fail("status", f"expected one of {', '.join(STATUSES)}, got {sol.status!r}")
    for name in ("name", "message", "conventions"):
        if not isinstance(getattr(sol, name), str):
            raise fail(name, f"expected a string, got {getattr(sol, name)!r}")
    if not isinstance(sol.closed, bool):
        raise fail("closed", f"expected true or false, got {sol.closed!r}")
    if isinstance(sol.length, bool) or not isinstance(sol.length, numbers.Real):
        raise fail("length", f"expected a number, got {sol.length!r}")
    length = float(sol.length)
    if not (math.isfinite(length) and length > 0):
        raise fail("length", f"expected a positive number, got {sol.length!r}")
    for name in ("energy", "holonomy"):
        value = getattr(sol, name)
        if value is not None and (isinstance(value, bool) or not isinstance(value, numbers.Real)):
            raise fail(name, f"expected a number or null, got {value!r}")
    lam = sol.multipliers.get("Lambda") if isinstance(sol.multipliers, dict) else None
    fields = {"s": (sol.s, ()), "position": (sol.position, (d,)), "tangent": (sol.tangent, (d,)),
              "curvature": (sol.curvature, layout.curvature_shape), "stiffness": (sol.stiffness, ()),
              "multipliers.Lambda": (lam, ())}
    n = None
    for name, (value, tail) in fields.items():
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise fail(name, "expected a list of numbers") from None
        n = arr.shape[0] if n is None and arr.ndim else n
        if arr.ndim == 0 or arr.shape != (n, *tail):
            want = f"{n} samples" + (f" of {tail[0]} numbers" if tail else "")
            raise fail(name, f"expected {want}, got an array of shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise fail(name, "expected finite numbers")
    if n < 2:
        raise fail("s", f"expected at least 2 samples, got {n}")
    s = np.asarray(sol.s, dtype=float)
    if np.any(np.diff(s) <= 0) or abs(s[0]) > 1e-9 * length or abs(s[-1] - length) > 1e-9 * length:
        raise fail("s", f"expected increasing arc lengths from 0 to length = {length:g}")
    if np.any(np.asarray(sol.stiffness, dtype=float) <= 0):
        raise fail("stiffness", "expected positive values")
    if np.any(np.linalg.norm(np.asarray(sol.tangent, dtype=float), axis=1) < 0.5):
        raise fail("tangent", "expected unit vectors")
    for name, shape in _constant_shapes(d).items():
        try:
            value = np.asarray(sol.multipliers.get(name), dtype=float)
        except (TypeError, ValueError):
            value = None
        if value is None or value.shape != shape:
            raise fail(f"multipliers.{name}", f"expected {shape[0] if shape else 'a'} number"
                       f"{'s' if shape else ''} (null where not finite)")


def format_of(path: str | Path) -> str:
    """The export format named by the extension of ``path`` (lower case); :class:`ExportError` if none fits."""
    ext = Path(path).suffix.lower().lstrip(".")
    if ext not in FORMATS:
        what = f"unknown export format '.{ext}'" if ext else "no file extension"
        raise ExportError(f"{path}: {what}; expected one of {', '.join('.' + f for f in FORMATS)}")
    return ext


# ---------------------------------------------------------------------------------------------- API
def render(solution: Solution, fmt: str, *, radius: float | None = None, radius_law: str = "quartic-root",
           sides: int = DEFAULT_SIDES, units: str | None = None, strip_width: float | None = None) -> bytes:
    """The file content of ``solution`` in format ``fmt`` (one of :data:`FORMATS`).

    Options: ``radius`` r₀ of the OBJ tube where ϱ = ϱ_max, in file units (default L/100, halved until the
    tube does not fold where the curve bends tightly); ``radius_law`` r = r₀(ϱ/ϱ_max)^p with p = 1/4
    ("quartic-root": round wire of one material), 1 ("linear") or 0 ("constant"); ``sides`` of the tube's
    polygonal cross-section; ``units`` the length unit of the file (mm, cm, m, in): SVG and OBJ are then in
    millimetres at true scale; ``strip_width`` the SVG strip's width where ϱ = ϱ_max (default L/20), the width
    elsewhere ∝ ϱ (a flat strip of one thickness). Raises :class:`ExportError` for an unknown format, a
    planar-only format of a space curve, a bad option, or samples that are inconsistent (:func:`check_solution`).
    """
    if fmt not in FORMATS:
        raise ExportError(f"unknown export format {fmt!r}; expected one of {', '.join(FORMATS)}")
    check_solution(solution, solution.name)
    check_options(radius=radius, radius_law=radius_law, sides=sides, units=units, strip_width=strip_width)
    if fmt in PLANAR_ONLY and not layout_for(solution.dimension).in_plane:
        raise ExportError(f"{fmt.upper()} holds planar curves only, and this solution is a space curve "
                          f"(dimension {solution.dimension}): export it as obj or vtp")
    scale = UNITS_MM[units] if units else 1.0
    if fmt == "csv":
        return _csv(solution)
    if fmt == "npz":
        return _npz(solution)
    if fmt == "vtp":
        return _vtp(solution)
    if fmt == "obj":
        return _obj(solution, tube_mesh(solution, radius, radius_law, sides), radius_law, units, scale)
    return _svg(solution, strip_width, units, scale)


def export(solution: Solution, path: str | Path, **options) -> Path:
    """Write ``solution`` to ``path`` in the format of its extension (csv, npz, obj, svg, vtp), parent folders
    created, atomically; options as for :func:`render`. Returns the path."""
    return export_all(solution, [path], **options)[0]


def export_all(solution: Solution, paths: list[str | Path], **options) -> list[Path]:
    """Write ``solution`` to every path (format from each extension), parent folders created: all are rendered
    before anything is created, so bad options or formats write none, and a failed write leaves none of them
    (nor the folders it created). A folder that cannot be made or written (a parent that is a file, a read-only
    file system) is an :class:`ExportError` naming the path and why. Returns the paths."""
    rendered = _render_all(solution, paths, **options)
    created: list[list[Path]] = []
    try:
        for path in dict.fromkeys(path for path, _ in rendered):
            try:
                created.append(prepare_directory(path.parent))
            except OutputError as exc:
                raise ExportError(f"{path}: {exc}") from None
        with Staged() as staged:
            for path, data in rendered:
                staged.write_bytes(path, data)
            return staged.commit()
    except BaseException:
        for folders in reversed(created):
            remove_created(folders)
        raise


def stage_all(solution: Solution, paths: list[str | Path], staged: Staged, **options) -> list[Path]:
    """Render ``solution`` for every path and stage the files in ``staged`` (renamed into place by its
    ``commit``, with whatever else it holds); the folders must exist. Returns the final paths."""
    rendered = _render_all(solution, paths, **options)
    for path, data in rendered:
        staged.write_bytes(path, data)
    return [path for path, _ in rendered]


OPTIONS = ("radius", "radius_law", "sides", "units", "strip_width")  # the keyword options of :func:`render`


def _render_all(solution: Solution, paths: list[str | Path], **options) -> list[tuple[Path, bytes]]:
    if not isinstance(solution, Solution):
        kind = "a path" if isinstance(solution, (str, Path)) else f"a {type(solution).__name__}"
        raise TypeError(f"oe.export and oe.export_all expect a Solution, got {kind}: read a solution file with "
                        "oe.Solution.load(path), an NPZ export with oe.read_npz(path)")
    if isinstance(paths, (str, Path)):
        raise TypeError(f"oe.export_all expects a list of paths, got the single path {str(paths)!r}: write [path], "
                        "or oe.export(solution, path)")
    for key in options:
        if key not in OPTIONS:
            close = difflib.get_close_matches(key, OPTIONS, n=1)
            raise ExportError(f"unknown export option {key!r}" + (f"; did you mean {close[0]!r}?" if close else "")
                              + f" (expected: {', '.join(OPTIONS)})")
    return [(Path(p), render(solution, format_of(p), **options)) for p in paths]


def read_npz(path: str | Path) -> Solution:
    """The :class:`Solution` stored in an NPZ export (the inverse of the ``npz`` format). Raises
    :class:`ExportError` (a ``ValueError``) naming the file when it is no NPZ export of ocp-elastica: not a NumPy
    archive, a single array, an archive without the ``metadata`` string or one of the sample arrays, metadata that
    is not a solution's JSON (numpy's KeyError or its message about pickled data before); ``OSError`` when it
    cannot be read."""
    def refuse(why: str) -> ExportError:
        return ExportError(f"{path}: not an NPZ export of ocp-elastica ({why})")

    try:
        loaded = np.load(path, allow_pickle=False)
    except (ValueError, EOFError):  # another format: numpy's message is about pickled data
        raise refuse("not a NumPy archive") from None
    if not isinstance(loaded, np.lib.npyio.NpzFile):
        raise refuse("a single NumPy array, not an archive")
    with loaded as data:
        missing = [key for key in ("metadata", *_ARRAYS) if key not in data.files]
        if missing:
            raise refuse(f"missing arrays: {', '.join(missing)}")
        try:
            meta = json.loads(str(data["metadata"]))
            arrays = {key: data[key].tolist() for key in _ARRAYS}
        except (ValueError, RecursionError):  # metadata not JSON, an array of objects
            raise refuse("its metadata is not a solution's JSON") from None
    if not isinstance(meta, dict) or not isinstance(meta.get("multipliers"), dict):
        raise refuse("its metadata is not a solution's JSON")
    meta["multipliers"] = {**meta["multipliers"], "Lambda": arrays.pop("Lambda")}
    try:
        return Solution.from_dict({**meta, **arrays})
    except ValueError as exc:
        raise refuse(str(exc)) from None


# ---------------------------------------------------------------------------------------------- samples
_ARRAYS = ("s", "position", "tangent", "curvature", "stiffness", "Lambda")


def _samples(sol: Solution) -> dict[str, np.ndarray]:
    return {"s": np.asarray(sol.s, dtype=float), "position": np.asarray(sol.position, dtype=float),
            "tangent": np.asarray(sol.tangent, dtype=float), "curvature": np.asarray(sol.curvature, dtype=float),
            "stiffness": np.asarray(sol.stiffness, dtype=float),
            "Lambda": np.asarray(sol.multipliers["Lambda"], dtype=float)}


def _constant_shapes(dimension: int) -> dict[str, tuple[int, ...]]:
    """The constants (the end force and moment: README, Conventions, Reading the mechanics) and their shapes."""
    return {"a": (2,), "c": ()} if dimension == 2 else {"a": (3,), "b": (3,), "mu": ()}


def _constants(sol: Solution) -> dict[str, np.ndarray]:
    """The solution's constants as float arrays, NaN where the JSON has null (not finite)."""
    return {name: np.asarray(sol.multipliers.get(name), dtype=float) for name in _constant_shapes(sol.dimension)}


def _constant_text(value: np.ndarray) -> str:
    """A constant as exact JSON: shortest round-trip numbers, null where not finite."""
    def one(v: float) -> str:
        return repr(float(v)) if math.isfinite(v) else "null"
    return one(value) if value.ndim == 0 else "[" + ", ".join(one(v) for v in value) + "]"


def columns(dimension: int) -> list[str]:
    """Column names of the CSV export: s, position, tangent, curvature (2-D: signed κ; 3-D: κ₁, κ₂ in the
    parallel frame), rho (ϱ), Lambda (Λ)."""
    xyz = "xyz"[:dimension]
    return ["s", *xyz, *(f"t{c}" for c in xyz), *layout_for(dimension).curvature_columns, "rho", "Lambda"]


def _status_line(sol: Solution) -> str:
    if sol.status == "solved":
        return f"status solved: {sol.message}"
    return f"STATUS {sol.status.upper()} (NOT A VALID ELASTIC CURVE): {sol.message}"


def _csv(sol: Solution) -> bytes:
    x = _samples(sol)
    table = np.column_stack([x["s"], x["position"], x["tangent"], x["curvature"], x["stiffness"], x["Lambda"]])
    head = [
        f"ocp-elastica solution samples of {sol.name!r}: dimension {sol.dimension}, "
        f"{'closed' if sol.closed else 'open'}, length L = {sol.length!r}, energy B = {sol.energy!r}",
        _status_line(sol),
        "units: those of the problem file; s = arc length in [0, L]; x, y(, z) = position (length); "
        "tx, ty(, tz) = unit tangent T = dγ/ds",
        layout_for(sol.dimension).curvature_note,
        "rho = bending stiffness ϱ(s) (stiffness units); Lambda = arc-length multiplier Λ (stiffness/length²)",
        "constants (end force and moment, see conventions): "
        + "; ".join(f"{name} = {_constant_text(value)}" for name, value in _constants(sol).items()),
        f"conventions: {sol.conventions}",
    ]
    lines = [f"# {h}" for h in head] + [",".join(columns(sol.dimension))]
    lines += [",".join(repr(float(v)) for v in row) for row in table]
    return ("\n".join(lines) + "\n").encode("utf-8")


def _npz(sol: Solution) -> bytes:
    x = _samples(sol)
    meta = sol.to_dict()
    for key in _ARRAYS:
        meta.pop(key, None)
    meta["multipliers"] = {k: v for k, v in meta["multipliers"].items() if k != "Lambda"}
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **x, metadata=np.array(json.dumps(meta, allow_nan=False)))
    return buffer.getvalue()


def _numbers(values: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


def _vtp(sol: Solution) -> bytes:
    x = _samples(sol)
    n = len(x["s"])
    points = np.zeros((n, 3))
    points[:, :sol.dimension] = x["position"]
    tangent = np.zeros((n, 3))
    tangent[:, :sol.dimension] = x["tangent"]
    curvature = x["curvature"].reshape(n, -1)

    def array(name: str, values: np.ndarray, components: int, kind: str = "Float64") -> str:
        fmt = " ".join(str(int(v)) for v in values) if kind == "Int64" else _numbers(values)
        named = f' Name="{name}"' if name else ""
        return (f'<DataArray type="{kind}"{named} NumberOfComponents="{components}" format="ascii">'
                f"{fmt}</DataArray>")

    # a null energy or holonomy, or a constant that is not finite, is left out: VTK's ASCII reader cannot read
    # "nan", and a number there would be a plausible value
    field = [array(name, np.array([value]), 1) for name, value in
             (("energy", sol.energy), ("length", sol.length), ("holonomy", sol.holonomy)) if value is not None]
    field += [array(name, value.reshape(-1), value.size) for name, value in _constants(sol).items()
              if np.all(np.isfinite(value))]
    comment = escape(f"ocp-elastica solution {sol.name}; {_status_line(sol)}; {sol.conventions}").replace("--", "- -")
    text = "\n".join([
        '<?xml version="1.0"?>',
        f"<!-- {comment} -->",
        '<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">',
        "<PolyData>",
        "<FieldData>", *field, "</FieldData>",
        f'<Piece NumberOfPoints="{n}" NumberOfVerts="0" NumberOfLines="1" NumberOfStrips="0" NumberOfPolys="0">',
        '<PointData Scalars="stiffness" Vectors="tangent">',
        array("s", x["s"], 1), array("tangent", tangent, 3), array("curvature", curvature, curvature.shape[1]),
        array("stiffness", x["stiffness"], 1), array("Lambda", x["Lambda"], 1),
        "</PointData>",
        "<Points>", array("", points, 3), "</Points>",
        "<Lines>", array("connectivity", np.arange(n), 1, "Int64"), array("offsets", np.array([n]), 1, "Int64"),
        "</Lines>",
        "</Piece>", "</PolyData>", "</VTKFile>", ""])
    return text.encode("utf-8")


# ---------------------------------------------------------------------------------------------- tube
def check_options(radius: float | None = None, radius_law: str = "quartic-root", sides: int = DEFAULT_SIDES,
                  units: str | None = None, strip_width: float | None = None) -> None:
    """Check the export options of :func:`render` whatever the format (the tube's folding limit, which depends
    on the curve, is checked by :func:`radius_profile`); raises :class:`ExportError`."""
    _positive(radius, "the radius")
    _positive(strip_width, "the strip width")
    if radius_law not in RADIUS_LAWS:
        raise ExportError(f"unknown radius law {radius_law!r}; expected one of {', '.join(RADIUS_LAWS)}")
    if isinstance(sides, bool) or not isinstance(sides, int) or not 3 <= sides <= 1024:
        raise ExportError(f"sides must be an integer from 3 to 1024, got {sides!r}")
    if units is not None and units not in UNITS_MM:
        raise ExportError(f"unknown units {units!r}; expected one of {', '.join(UNITS_MM)} (the length unit of "
                          "the problem file)")


def _positive(value: float | None, name: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
        raise ExportError(f"{name} must be a positive number (file length units), got {value!r}")
    return float(value)


def _frame3(sol: Solution) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, unit tangents and |T'| at the samples, embedded in R³ (planar curves at z = 0)."""
    x = _samples(sol)
    n = len(x["s"])
    pos, tan = np.zeros((n, 3)), np.zeros((n, 3))
    pos[:, :sol.dimension] = x["position"]
    tan[:, :sol.dimension] = x["tangent"]
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    kappa = layout_for(sol.dimension).magnitude(x["curvature"])
    return pos, tan, kappa


def radius_profile(solution: Solution, radius: float | None = None, radius_law: str = "quartic-root") -> np.ndarray:
    """Tube radius at the samples: r = r₀·(ϱ/ϱ_max)^p (see :func:`render`); raises :class:`ExportError` for an
    unknown law, a radius that is not positive, or one so large that the tube folds (r·|κ| ≥ 1 somewhere)."""
    check_options(radius=radius, radius_law=radius_law)
    radius = _positive(radius, "the radius")
    rho = np.asarray(solution.stiffness, dtype=float)
    shape = (rho / rho.max()) ** RADIUS_LAWS[radius_law]
    kappa = _frame3(solution)[2]
    bend = kappa * shape
    limit = float(1.0 / bend.max()) if bend.max() > 0 else math.inf  # r₀ below which r·|κ| < 1 everywhere
    if radius is None:
        radius = DEFAULT_RADIUS_FRACTION * solution.length
        while radius >= 0.5 * limit:
            radius /= 2
    elif radius >= limit:
        i = int(np.argmax(bend))
        raise ExportError(f"the radius {radius:g} is too large: the tube would fold on itself where the curve "
                          f"bends more tightly than its radius (at s = {solution.s[i]:.6g}, curvature radius "
                          f"1/|κ| = {1 / kappa[i]:.6g} against r = {radius * shape[i]:.6g}); use a radius below "
                          f"{_rounded_down(limit):.4g}")
    return radius * shape


def _rounded_down(x: float, digits: int = 4) -> float:
    """``x`` > 0 rounded down to ``digits`` significant digits (a bound quoted as "below" must not round up)."""
    quantum = 10.0 ** (math.floor(math.log10(x)) - digits + 1)
    return math.floor(x / quantum) * quantum


def tube_mesh(solution: Solution, radius: float | None = None, radius_law: str = "quartic-root",
              sides: int = DEFAULT_SIDES) -> Tube:
    """The tube around the curve as a closed triangle mesh (:class:`Tube`).

    Cross-sections are regular ``sides``-gons of radius r(s) (:func:`radius_profile`) in the plane normal to T,
    oriented by a frame transported parallel along the curve (the double-reflection rotation-minimising
    frame, fourth order). Open curves get flat end caps. On a closed curve the last sample (s = L) is the first:
    the ring there is welded to the first one, and the angle by which the transported frame fails to close (the
    holonomy, for a closed space curve) is taken out by a twist growing linearly in s, so the rings match.
    """
    check_options(sides=sides)
    if solution.closed and len(solution.s) < 4:
        raise ExportError(f"a closed curve's tube needs at least 4 samples, got {len(solution.s)}")
    full_r = r = radius_profile(solution, radius, radius_law)
    pos, tan, _ = _frame3(solution)
    s = np.asarray(solution.s, dtype=float)
    u = parallel_frame(pos, tan)
    v = np.cross(tan, u)
    twist = 0.0
    if solution.closed:
        twist = float(np.arctan2(u[-1] @ v[0], u[-1] @ u[0]))
        cos, sin = np.cos(twist * s / s[-1])[:, None], np.sin(twist * s / s[-1])[:, None]
        u, v = cos * u - sin * v, cos * v + sin * u  # turned back by twist·s/L about T: U(L) → U(0)
        pos, tan, u, v, r, s = pos[:-1], tan[:-1], u[:-1], v[:-1], r[:-1], s[:-1]
    rings = len(pos)
    theta = 2 * np.pi * np.arange(sides) / sides
    radial = np.cos(theta)[None, :, None] * u[:, None, :] + np.sin(theta)[None, :, None] * v[:, None, :]
    vertices = (pos[:, None, :] + r[:, None, None] * radial).reshape(-1, 3)
    # outward surface normal of the tube: e_r − r'/(1 − r⟨e_r, T'⟩)·T
    if solution.closed:
        full_s = np.append(s, solution.s[-1])
        ds_r = _periodic_gradient(np.append(r, r[0]), full_s)
        ds_t = _periodic_gradient(np.vstack([tan, tan[:1]]), full_s)
    else:
        ds_r, ds_t = np.gradient(r, s), np.gradient(tan, s, axis=0)
    bend = np.einsum("ijk,ik->ij", radial, ds_t)
    normals = radial - (ds_r[:, None] / (1 - r[:, None] * bend))[:, :, None] * tan[:, None, :]
    normals = (normals / np.linalg.norm(normals, axis=2, keepdims=True)).reshape(-1, 3)
    segments = rings if solution.closed else rings - 1
    i = np.arange(segments)[:, None]
    j = np.arange(sides)[None, :]
    a = i * sides + j
    b = i * sides + (j + 1) % sides
    c = ((i + 1) % rings) * sides + (j + 1) % sides
    d = ((i + 1) % rings) * sides + j
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    if not solution.closed:
        start, end = len(vertices), len(vertices) + 1
        ring0, ring1 = np.arange(sides), (rings - 1) * sides + np.arange(sides)
        caps = np.concatenate([np.stack([np.full(sides, start), np.roll(ring0, -1), ring0], -1),
                               np.stack([np.full(sides, end), ring1, np.roll(ring1, -1)], -1)])
        vertices = np.vstack([vertices, pos[0], pos[-1]])
        for ring, outward in ((ring0, -tan[0]), (ring1, tan[-1])):
            rim = normals[ring] + outward
            normals[ring] = rim / np.linalg.norm(rim, axis=1, keepdims=True)
        normals = np.vstack([normals, -tan[0], tan[-1]])
        faces = np.concatenate([faces, caps])
    return Tube(vertices, faces, normals, full_r, float(full_r.max()), twist)


def _periodic_gradient(values: np.ndarray, s: np.ndarray) -> np.ndarray:
    """d/ds at the first len(s) − 1 samples of a periodic sampled function whose last sample repeats the first."""
    h = np.diff(s)
    forward = np.diff(values, axis=0)
    slope = forward / h.reshape(-1, *([1] * (values.ndim - 1)))
    before = np.roll(slope, 1, axis=0)
    hb = np.roll(h, 1).reshape(-1, *([1] * (values.ndim - 1)))
    hf = h.reshape(-1, *([1] * (values.ndim - 1)))
    return (slope * hb + before * hf) / (hb + hf)


def _obj(sol: Solution, tube: Tube, law: str, units: str | None, scale: float) -> bytes:
    unit = "millimetres" if units else "the problem file's length units"
    p = RADIUS_LAWS[law]
    lines = [
        f"# ocp-elastica tube mesh of {sol.name!r}: {'closed (welded, no seam)' if sol.closed else 'open (end caps)'}",
        f"# {_status_line(sol)}",
        f"# coordinates in {unit}" + (f" (1 file unit = 1 {units})" if units else ""),
        f"# radius r(s) = r0·(rho/rho_max)^{p:g} ({law}), r0 = {tube.r0 * scale:.10g}, "
        f"from {tube.radius.min() * scale:.6g} to {tube.radius.max() * scale:.6g}",
        f"# {len(tube.vertices)} vertices, {len(tube.faces)} triangles, outward normals, counter-clockwise faces",
        f"o {''.join(ch if ch.isalnum() or ch in '-_.' else '_' for ch in sol.name) or 'curve'}",
    ]
    lines += [f"v {x:.10g} {y:.10g} {z:.10g}" for x, y, z in tube.vertices * scale]
    lines += [f"vn {x:.8g} {y:.8g} {z:.8g}" for x, y, z in tube.normals]
    lines += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in (tube.faces + 1).tolist()]
    return ("\n".join(lines) + "\n").encode("utf-8")


# ---------------------------------------------------------------------------------------------- SVG
def hermite(s: np.ndarray, position: np.ndarray, tangent: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Positions at arc lengths ``at`` of the piecewise cubic Hermite curve through the samples with their
    tangents (the curve the SVG's Bézier path draws)."""
    i = np.clip(np.searchsorted(s, at, side="right") - 1, 0, len(s) - 2)
    h = (s[i + 1] - s[i])[:, None]
    t = ((at - s[i]) / h[:, 0])[:, None]
    h00, h10, h01, h11 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t, -2 * t**3 + 3 * t**2, t**3 - t**2
    return h00 * position[i] + h10 * h * tangent[i] + h01 * position[i + 1] + h11 * h * tangent[i + 1]


def _centreline(closed: bool, s: np.ndarray, pos: np.ndarray, tan: np.ndarray, xy: Callable) -> list[str]:
    """The SVG path of the centreline: one cubic Bézier per sample interval with the Hermite control points
    γ ± (h/3)T (``xy``: file coordinates to SVG user units); a closed curve ends exactly at its start with the
    start's tangent."""
    h = np.diff(s)[:, None]
    p = xy(pos)
    ctl1 = xy(pos[:-1] + h / 3 * tan[:-1])
    ctl2 = xy(pos[1:] - h / 3 * tan[1:])
    ends = p[1:].copy()
    if closed:  # the last sample is the first: end the path exactly there, with the start's tangent
        ends[-1] = p[0]
        ctl2[-1] = xy(pos[0] - h[-1] / 3 * tan[0])[0]
    path = [f"M {_pts(p[0])}", *(f"C {_pts(a, b, c)}" for a, b, c in zip(ctl1, ctl2, ends))]
    if closed:
        path.append("Z")
    return path


def _num(v: float) -> str:
    return f"{v:.9g}"


def _pts(*points: np.ndarray) -> str:
    """Points as SVG coordinate text "x y x y …"."""
    return " ".join(f"{_num(q[0])} {_num(q[1])}" for q in points)


def _label(at: np.ndarray, words: str, text: float, anchor: str = "middle") -> str:
    """An SVG text of height ``text`` (user units) at ``at``: drawn at font size 10 in a frame scaled to the
    drawing (tiny font sizes render badly in some viewers)."""
    return (f'<text transform="translate({_pts(at)}) scale({_num(text / 10)})" text-anchor="{anchor}">'
            f"{escape(words)}</text>")


def _marks(closed: bool, s: np.ndarray, pos: np.ndarray, tan: np.ndarray, length: float) -> tuple:
    """(arc lengths k·L/STRIP_TICKS of the marks, their points on the centreline (Hermite) and unit normals
    there); on a closed curve the last mark is the first, so the jig has one fewer."""
    marks_s = np.linspace(0.0, length, STRIP_TICKS + 1)
    jig_s = marks_s[:-1] if closed else marks_s  # on a closed curve mark 10 is mark 0
    marks_p = hermite(s, pos, tan, jig_s)
    marks_t = np.column_stack([np.interp(jig_s, s, tan[:, k]) for k in range(2)])
    marks_n = np.column_stack([-marks_t[:, 1], marks_t[:, 0]]) / np.linalg.norm(marks_t, axis=1)[:, None]
    return marks_s, marks_p, marks_n


def _svg_caption(sol: Solution, length: float, w0: float, units: str | None) -> tuple[str, list[str]]:
    """(title, caption lines) of the SVG: what the drawing is, its scale, the jig and strip, the status."""
    title = f"{sol.name}: {'closed' if sol.closed else 'open'} planar elastic curve, L = {length:.6g}"
    caption = [title + ("; true scale, 1 file unit = 1 " + units + " (drawing in mm)" if units else
                        "; drawn in file units (1 SVG user unit = 1 file length unit)"),
               f"jig: the centreline from the arrow (s = 0), marks k at s = k·L/{STRIP_TICKS}; "
               f"strip (cut, red): length L, width w = w0·rho/rho_max with w0 = {w0:.6g}, "
               "a flat strip of one thickness" + ("; its ends join" if sol.closed else ""),
               "status solved" if sol.status == "solved" else
               f"STATUS {sol.status.upper()}: NOT A VALID ELASTIC CURVE (see the solution's message)"]
    return title, caption


def _svg(sol: Solution, strip_width: float | None, units: str | None, scale: float) -> bytes:
    """The SVG jig (the centreline with marks every L/STRIP_TICKS) and the strip to cut (width ∝ ϱ) of a
    planar solution; ``scale`` mm per file unit when ``units`` is given (true scale)."""
    x = _samples(sol)
    s, pos, tan, rho = x["s"], x["position"], x["tangent"], x["stiffness"]
    tan = tan / np.linalg.norm(tan, axis=1, keepdims=True)
    length = float(sol.length)
    w0 = _positive(strip_width, "the strip width") or DEFAULT_STRIP_FRACTION * length
    half = 0.5 * w0 * rho / rho.max()
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    size = max(float(np.max(hi - lo)), length / 10, w0)
    margin, text, mark = 0.12 * size, 0.025 * size, 0.03 * size  # the margin holds the mark labels
    stroke = 0.1 / scale if units else size / 1000  # a hairline: 0.1 mm at true scale
    width = max(hi[0] - lo[0], length) + 2 * margin
    strip_y = hi[1] - lo[1] + 3 * margin + w0 / 2  # centre line of the strip, below the jig
    height = strip_y + w0 / 2 + 2 * margin + 4 * text

    def xy(p: np.ndarray) -> np.ndarray:  # file coordinates → SVG user units (y down), 1 user unit = 1 file unit
        p = np.atleast_2d(p)
        return np.column_stack([p[:, 0] - lo[0] + margin, hi[1] - p[:, 1] + margin])

    path = _centreline(sol.closed, s, pos, tan, xy)
    marks_s, marks_p, marks_n = _marks(sol.closed, s, pos, tan, length)
    t0, n0 = tan[0], np.array([-tan[0, 1], tan[0, 0]])
    arrow = xy(np.array([pos[0] + 2 * mark * t0, pos[0] + 0.6 * mark * n0, pos[0] - 0.6 * mark * n0]))
    outline = np.vstack([np.column_stack([margin + s, strip_y - half]),
                         np.column_stack([margin + s, strip_y + half])[::-1]])
    marks_half = np.interp(marks_s, s, half)
    title, caption = _svg_caption(sol, length, w0, units)
    colour = "black" if sol.status == "solved" else "red"
    size_attr = (f'width="{_num(width * scale)}mm" height="{_num(height * scale)}mm"' if units else
                 f'width="{_num(width)}" height="{_num(height)}"')
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" version="1.1" {size_attr} viewBox="0 0 {_num(width)} {_num(height)}">',
        f"<title>{escape(title)}</title>",
        f"<desc>{escape(sol.conventions)}. {escape(_status_line(sol))}</desc>",
        f'<g id="jig" fill="none" stroke="{colour}" stroke-width="{_num(stroke)}">',
        f'<path id="centreline" d="{" ".join(path)}"/>',
        f'<path id="start" fill="{colour}" d="M {_pts(*arrow)} Z"/>',
        '<g id="jig-marks" stroke="blue">',
        *(f'<line x1="{_num(a[0])}" y1="{_num(a[1])}" x2="{_num(b[0])}" y2="{_num(b[1])}"/>'
          for a, b in zip(xy(marks_p - mark * marks_n), xy(marks_p + mark * marks_n))),
        "</g>", "</g>",
        f'<g id="strip" fill="none" stroke-width="{_num(stroke)}">',
        f'<path id="strip-outline" stroke="red" d="M {" L ".join(_pts(q) for q in outline)} Z"/>',
        '<g id="strip-marks" stroke="blue">',
        *(f'<line x1="{_num(margin + m)}" y1="{_num(strip_y - w)}" x2="{_num(margin + m)}" y2="{_num(strip_y + w)}"/>'
          for m, w in zip(marks_s, marks_half)),
        "</g>", "</g>",
        f'<g id="labels" font-family="sans-serif" font-size="10" fill="{colour}">',
        *(_label(q, str(k), text) for k, q in enumerate(xy(marks_p + 2.2 * mark * marks_n + 0.5 * text * np.array([0, -1])))),
        *(_label(np.array([margin + m, strip_y + w0 / 2 + 1.5 * text]), str(k), text) for k, m in enumerate(marks_s)),
        *(_label(np.array([margin, strip_y + w0 / 2 + margin + (k + 2) * 1.3 * text]), line, text, "start")
          for k, line in enumerate(caption)),
        "</g>",
        "</svg>", ""]
    return "\n".join(out).encode("utf-8")


# ---------------------------------------------------------------------------------------------- CLI
EXPORT_HELP = """\
Export a solution JSON (written by `ocp-elastica solve`) to other formats; the format is the extension of
each --to FILE (parent folders are created):
""" + "\n".join(f"  .{k}  {v}" for k, v in FORMATS.items()) + """

exit codes: 0 written (solution solved), 1 written but the solution is not solved (the files say so),
            2 invalid input (unknown extension, unreadable solution, SVG of a space curve, bad option):
            nothing written
"""


def add_parser(sub) -> None:
    """Register the ``export`` subcommand on the CLI's subparsers."""
    p = sub.add_parser("export", help="export a solution to CSV, NPZ, OBJ, SVG or VTP", description=EXPORT_HELP,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("solution", metavar="SOLUTION.json", help="a solution file written by ocp-elastica solve")
    p.add_argument("--to", action="append", required=True, metavar="FILE",
                   help="output file, format from its extension (repeat for several)")
    p.add_argument("--radius", type=float, metavar="R0",
                   help="OBJ tube radius where ϱ is largest, in file units (default L/100, smaller where the "
                        "curve bends too tightly for it)")
    p.add_argument("--radius-law", choices=tuple(RADIUS_LAWS), default="quartic-root",
                   help="OBJ radius r = r0·(ϱ/ϱ_max)^p: quartic-root p = 1/4 (round wire of one material, the "
                        "default), linear p = 1, constant p = 0")
    p.add_argument("--sides", type=int, default=DEFAULT_SIDES, metavar="N",
                   help=f"OBJ: sides of the tube's cross-section (default {DEFAULT_SIDES})")
    p.add_argument("--units", choices=tuple(UNITS_MM),
                   help="the length unit of the problem file: SVG and OBJ are then written in millimetres at "
                        "true scale (default: file units)")
    p.add_argument("--strip-width", type=float, metavar="W0",
                   help="SVG: width of the flat strip where ϱ is largest, in file units (default L/20); "
                        "elsewhere w = W0·ϱ/ϱ_max")


def command(args: argparse.Namespace) -> int:
    """Run ``ocp-elastica export``; returns the exit code (0 solved, 1 not solved, 2 invalid input)."""
    try:
        sol = load_solution(args.solution)
        written = export_all(sol, args.to, radius=args.radius, radius_law=args.radius_law, sides=args.sides,
                             units=args.units, strip_width=args.strip_width)
    except ExportError as exc:
        print(f"ocp-elastica export: invalid input: {exc}; nothing written", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"ocp-elastica export: cannot write {exc.filename or ''} ({exc.strerror}); nothing written",
              file=sys.stderr)
        return 2
    for path in written:
        print(f"wrote {path}")
    if sol.status != "solved":
        print(f"ocp-elastica export: warning: the solution is {sol.status.upper()}, not a valid elastic curve "
              f"({sol.message}); the files say so", file=sys.stderr)
        return 1
    return 0
