"""Cache of built Ipopt solvers, keyed by the structure of the NLP.

A built solver (``ca.nlpsol``: derivative generation, sparsity patterns) depends only on the NLP's
expression graph and the options, not on the parameter values (ϱ̂ at the collocation points, boundary
values) it is later called with. :func:`cached_nlpsol` therefore keeps built solvers

* in memory, per process: a second ``Solver`` of the same structure reuses the Function (milliseconds);
* on disk with CasADi's own serialisation (``Function.save`` / ``Function.load``, which handles Ipopt
  solvers: the loaded one returns bit-identical iterates), so that a later run of the same structure loads
  the solver instead of building it. Only builds of at least :data:`MIN_BUILD_SECONDS` are written: loading
  is not faster than building an MX NLP with the transcription's assembled derivatives, which stays below
  that up to several hundred intervals; it pays for the largest meshes.

The key is a sha256 over the serialised NLP graph ``(x, p) -> (f, g)`` (which holds every constant baked
into it, to the last bit, and is the same in every process), the solver name and plugin, the options (JSON,
sorted keys: Ipopt's ``print_level`` is part of the key like every other option), the CasADi version and
the ocp_elastica version. Any change of structure, options or versions gives another key, so stale entries
are never read, only left behind (and pruned, least recently used first, past :data:`MAX_BYTES`).
Without a disk cache (``directory`` None) a key need not be the same in another process: the in-memory store is
then keyed by the identity of the NLP's graph objects and option Functions (:func:`memory_key`, held with the
solver so that their ids stay theirs) instead of serialising the graph, which costs milliseconds on a first build.

On disk an entry is ``<key>.casadi`` (what ``Function.save`` writes) and ``<key>.json`` (its sha256, size
and the versions): a file whose digest does not match, or that CasADi cannot read, is a miss and is rebuilt
and overwritten, never an error; so is an unwritable directory (the solver is just built). Both files are
written atomically (temporary file + ``os.replace``), so concurrent runs can only race to write the same
content. Files are large (they hold the derivative functions): 36 MB for the 3-D stationary problem of 64
intervals of degree 5, 110 MB for 256.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
import threading
import time
from collections import OrderedDict
from pathlib import Path
from typing import Any, Callable

import casadi as ca

ENV_DIRECTORY = "OCP_ELASTICA_CACHE"
"""Environment variable: the cache directory; ``off`` (or empty) disables the disk cache."""
FORMAT = 2
"""Layout version of the cache entries (part of the key; 2: the key hashes the graph's digest)."""
SUFFIX = ".casadi"
MIN_BUILD_SECONDS = 1.0
"""Builds faster than this are not written to disk: loading a solver takes about as long as building an MX NLP,
and pays off only for slower builds (docs/design-measurements.md)."""
MAX_BYTES = 2 * 1024 ** 3
"""After a write, the oldest entries (by last use) are removed until the ``.casadi`` files fit in this."""
MEMORY_ENTRIES = 8
"""Solvers kept in memory per process (least recently used dropped first): a 3-D solver of 256 intervals
holds a few hundred MB."""

_memory: OrderedDict[tuple[int, str], tuple[ca.Function, tuple]] = OrderedDict()  # (thread, key) → (solver, the
# objects a memory_key names): see cached_nlpsol
_lock = threading.Lock()
_forgetters: list[Callable[[], None]] = []  # other in-memory stores of built Functions: see on_clear_memory


def default_directory() -> Path | None:
    """The disk cache directory: ``$OCP_ELASTICA_CACHE`` if set (``off`` or empty: None, no disk cache),
    else ``$XDG_CACHE_HOME/ocp-elastica`` (when that is an absolute path), else ``~/.cache/ocp-elastica``;
    None when no home directory can be determined. The directory is not created here."""
    value = os.environ.get(ENV_DIRECTORY)
    if value is not None:
        value = value.strip()
        return None if value.lower() in ("", "off") else Path(value).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    if xdg and os.path.isabs(xdg):
        return Path(xdg) / "ocp-elastica"
    try:
        return Path.home() / ".cache" / "ocp-elastica"
    except (RuntimeError, KeyError):
        return None


def clear_memory() -> None:
    """Forget the solvers kept in memory by this process, and the transcriptions (every store registered with
    :func:`on_clear_memory`), so that the next build is cold; the disk cache is untouched."""
    with _lock:
        _memory.clear()
        _digests.clear()
    for forget in _forgetters:
        forget()


def on_clear_memory(forget: Callable[[], None]) -> Callable[[], None]:
    """Register ``forget`` (no arguments) to be called by :func:`clear_memory`; returns it (a decorator)."""
    _forgetters.append(forget)
    return forget


def _package_version() -> str:
    try:
        from . import __version__  # at call time: the package is imported by then
    except ImportError:
        return "unknown"
    return str(__version__)


def _jsonable(value: Any) -> Any:
    """JSON for option values that are not plain JSON (numpy scalars and arrays, CasADi matrices)."""
    for method in ("tolist", "full"):
        if hasattr(value, method):
            out = getattr(value, method)()
            return out.tolist() if hasattr(out, "tolist") else out
    return repr(value)


def graph_function(nlp: dict) -> ca.Function:
    """The NLP ``{x, p, f, g}`` as one Function ``(x, p) -> (f, g)``: its serialisation is the graph that
    the key hashes (missing ``p``/``f``/``g`` are empty or zero, as ``nlpsol`` takes them)."""
    x = nlp["x"]
    kind = ca.SX if isinstance(x, ca.SX) else ca.MX
    p = nlp.get("p", kind.sym("p", 0, 1))
    f = nlp.get("f", kind(0))
    g = nlp.get("g", kind(0, 1))
    return ca.Function("nlp", [x, p], [f, g])


def cache_key(name: str, nlp: dict, options: dict, plugin: str = "ipopt") -> str:
    """sha256 (hex) of the name, the plugin, the options (JSON with sorted keys), the CasADi and ocp_elastica
    versions, :data:`FORMAT` and the sha256 of the serialised NLP graph. The graph's serialisation is the same
    in every process (it numbers nodes in graph order and writes doubles bit-exactly), so equal structures
    give equal keys across runs and any changed baked-in constant gives another."""
    digest = _header(name, options, plugin)
    digest.update(b"\0")
    digest.update(_graph_digest(nlp).encode())
    return digest.hexdigest()


def _header(name: str, options: dict, plugin: str) -> "hashlib._Hash":
    """sha256 state of everything in a key but the graph: the name, plugin, options (JSON, sorted keys) and
    versions."""
    header = json.dumps({"format": FORMAT, "name": name, "plugin": plugin, "options": options,
                         "casadi": ca.__version__, "ocp_elastica": _package_version()},
                        sort_keys=True, separators=(",", ":"), default=_jsonable)
    return hashlib.sha256(header.encode())


def memory_key(name: str, nlp: dict, options: dict, plugin: str = "ipopt") -> tuple[str, tuple]:
    """(key, the objects it names) of the in-memory store when there is no disk cache: sha256 (hex) of what
    :func:`cache_key` hashes but the graph, and of the identities of the NLP's x, p, f, g and of the Functions
    among the options (the exact derivatives): the same objects give the same key, an equal graph built anew
    another (a miss, never a wrong hit, as long as the objects are held: :func:`cached_nlpsol` keeps them with
    the solver). No serialisation: the transcription hands out the same objects for the same structure."""
    parts = tuple(nlp.get(k) for k in ("x", "p", "f", "g")) + tuple(
        v for _, v in sorted(options.items()) if isinstance(v, ca.Function))
    digest = _header(name, options, plugin)
    digest.update(b"\0identity:")
    digest.update(repr(tuple(id(v) for v in parts)).encode())
    return digest.hexdigest(), parts


GRAPH_DIGESTS = 16
"""NLP graphs whose digest is remembered (by identity: a transcription built before hands out the same graph)."""
_digests: OrderedDict[tuple[int, ...], tuple[tuple, str]] = OrderedDict()


def _graph_digest(nlp: dict) -> str:
    """sha256 (hex) of :func:`graph_function` (nlp)'s serialisation, remembered for the same x, p, f and g objects
    (held, so that their ids stay theirs): serialising a large graph costs milliseconds."""
    parts = tuple(nlp.get(k) for k in ("x", "p", "f", "g"))
    ids = tuple(id(v) for v in parts)
    with _lock:
        hit = _digests.get(ids)
        if hit is not None and all(a is b for a, b in zip(hit[0], parts)):
            _digests.move_to_end(ids)
            return hit[1]
    digest = hashlib.sha256(graph_function(nlp).serialize().encode()).hexdigest()
    with _lock:
        _digests[ids] = (parts, digest)
        while len(_digests) > GRAPH_DIGESTS:
            _digests.popitem(last=False)
    return digest


def cached_nlpsol(name: str, nlp: dict, options: dict, directory: Path | None, *, plugin: str = "ipopt",
                  min_build_seconds: float | None = None) -> tuple[ca.Function, dict]:
    """``ca.nlpsol(name, plugin, nlp, options)``, from memory or from ``directory`` when an equal
    structure was built before; else built, and stored in memory and on disk (if ``directory`` is not None
    and writable, and the build took at least ``min_build_seconds``, default :data:`MIN_BUILD_SECONDS`:
    loading a solver costs about as much as building one that took less; 0 stores every build).

    Returns the solver and ``{"hit": bool, "key": str, "path": str | None, "seconds": float,
    "source": "memory" | "disk" | "built"}``: ``key`` is :func:`cache_key` (without a ``directory``
    :func:`memory_key`: a solver from memory then needs the same NLP objects, as the transcription hands out for one
    structure), ``path`` the entry's file (None when nothing is on disk),
    ``seconds`` the time spent here (key + load, or key + build + save). Never raises for cache trouble
    (unreadable, corrupt or foreign files, unwritable directory); errors of ``ca.nlpsol`` itself propagate.
    A solver from memory is the same Function object as one returned before in the same thread, never in
    another: one Ipopt Function called from two threads at once crashes the process (its memory is shared),
    so threads solving problems of one structure each build (or load) their own."""
    t0 = time.perf_counter()
    directory = Path(directory) if directory is not None else None
    key, parts = memory_key(name, nlp, options, plugin) if directory is None else (
        cache_key(name, nlp, options, plugin), ())
    expected = _shape(nlp)
    slot = (threading.get_ident(), key)
    with _lock:
        held = _memory.get(slot)
        solver = None if held is None else held[0]
        if held is not None:
            _memory.move_to_end(slot)
    path = directory / f"{key}{SUFFIX}" if directory is not None else None
    if solver is not None:
        on_disk = path is not None and path.is_file()
        return solver, _info(True, key, path if on_disk else None, t0, "memory")
    if path is not None:
        solver = _load(path, key, name, expected)
        if solver is not None:
            _remember(slot, solver, parts)
            return solver, _info(True, key, path, t0, "disk")
    t_build = time.perf_counter()
    solver = ca.nlpsol(name, plugin, nlp, options)
    build_seconds = time.perf_counter() - t_build
    _remember(slot, solver, parts)
    threshold = MIN_BUILD_SECONDS if min_build_seconds is None else min_build_seconds
    stored = None
    if directory is not None and build_seconds >= threshold:
        stored = _store(directory, key, solver, name, expected)
    return solver, _info(False, key, stored, t0, "built")


# ----------------------------------------------------------------------------------------------------
def _info(hit: bool, key: str, path: Path | None, t0: float, source: str) -> dict:
    return {"hit": hit, "key": key, "path": None if path is None else str(path),
            "seconds": time.perf_counter() - t0, "source": source}


def _remember(slot: tuple[int, str], solver: ca.Function, parts: tuple) -> None:
    """Keep ``solver`` in memory under ``slot``, with the objects its key names by identity (``parts``)."""
    with _lock:
        _memory[slot] = (solver, parts)
        _memory.move_to_end(slot)
        while len(_memory) > MEMORY_ENTRIES:
            _memory.popitem(last=False)


def _shape(nlp: dict) -> dict:
    """Sizes a loaded solver must have: variables, parameters, constraints."""
    return {"n_x": int(nlp["x"].numel()), "n_p": int(nlp["p"].numel()) if "p" in nlp else 0,
            "n_g": int(nlp["g"].numel()) if "g" in nlp else 0}


def _meta_path(path: Path) -> Path:
    return path.with_suffix(".json")


def _file_sha256(path: Path) -> str:
    with open(path, "rb") as stream:
        return hashlib.file_digest(stream, "sha256").hexdigest()


def _load(path: Path, key: str, name: str, expected: dict) -> ca.Function | None:
    """The solver stored at ``path``, or None for anything missing, foreign, corrupt or unreadable."""
    try:
        meta = json.loads(_meta_path(path).read_text(encoding="utf-8"))
        if not (isinstance(meta, dict) and meta.get("key") == key and meta.get("format") == FORMAT
                and meta.get("casadi") == ca.__version__ and meta.get("bytes") == path.stat().st_size
                and meta.get("sha256") == _file_sha256(path)):
            return None
        solver = ca.Function.load(str(path))
        if (solver.name() != name or solver.name_in(0) != "x0" or solver.name_out(0) != "x"
                or solver.numel_in("x0") != expected["n_x"] or solver.numel_in("p") != expected["n_p"]
                or solver.numel_out("g") != expected["n_g"]):
            return None
    except Exception:  # noqa: BLE001 - a cache entry that cannot be used is a miss, whatever the reason
        return None
    with contextlib.suppress(OSError):
        os.utime(path)  # last use, for pruning
    return solver


def _store(directory: Path, key: str, solver: ca.Function, name: str, expected: dict) -> Path | None:
    """Write ``solver`` to ``directory/<key>.casadi`` (+ ``.json``) atomically; None if that fails."""
    path = directory / f"{key}{SUFFIX}"
    try:
        directory.mkdir(parents=True, exist_ok=True)
        with _temporary(directory, key, SUFFIX) as tmp:
            solver.save(str(tmp))
            size, digest = tmp.stat().st_size, _file_sha256(tmp)
            os.replace(tmp, path)
        meta = {"key": key, "format": FORMAT, "name": name, "bytes": size, "sha256": digest,
                "casadi": ca.__version__, "ocp_elastica": _package_version(), **expected,
                "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        with _temporary(directory, key, ".json") as tmp:
            tmp.write_text(json.dumps(meta, indent=1, sort_keys=True), encoding="utf-8")
            os.replace(tmp, _meta_path(path))
    except Exception:  # noqa: BLE001 - not writable, disk full, …: the built solver is still fine
        return None
    _prune(directory, keep=path)
    return path


@contextlib.contextmanager
def _temporary(directory: Path, key: str, suffix: str):
    """A fresh temporary file name in ``directory`` (same file system, so ``os.replace`` is atomic);
    removed if it is still there afterwards."""
    fd, name = tempfile.mkstemp(dir=directory, prefix=f".{key[:16]}.", suffix=suffix + ".tmp")
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def _prune(directory: Path, keep: Path, max_bytes: int | None = None) -> None:
    """Remove the least recently used entries until the ``.casadi`` files fit in ``max_bytes``
    (default :data:`MAX_BYTES`), never ``keep``; also temporary files left by killed runs (> 1 day old)."""
    limit = MAX_BYTES if max_bytes is None else max_bytes
    try:
        now = time.time()
        entries = []
        for item in directory.iterdir():
            st = item.stat()
            if item.name.startswith(".") and item.name.endswith(".tmp") and now - st.st_mtime > 86400:
                with contextlib.suppress(OSError):
                    item.unlink()
            elif item.suffix == SUFFIX and item != keep:
                entries.append((st.st_mtime, st.st_size, item))
        total = sum(size for _, size, _ in entries) + (keep.stat().st_size if keep.exists() else 0)
        for _, size, item in sorted(entries, key=lambda e: e[0]):
            if total <= limit:
                break
            for victim in (item, _meta_path(item)):
                with contextlib.suppress(OSError):
                    victim.unlink()
            total -= size
    except OSError:
        pass
