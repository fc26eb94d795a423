"""Property-style input-validation test: many deterministic mutations of the shipped problem files.

For every mutated file, ``load_problem`` must either return a Problem (which must round-trip through
``to_dict`` / ``problem_from_dict`` to the same problem) or raise ``ProblemError`` naming the file (and, when the
file is readable TOML, a field). Any other exception is a bug. A subset of always-rejected mutations also goes
through the real CLI in-process: exit code 2, the path on stderr, no traceback, no output directory.
No solves are run.
"""

from __future__ import annotations

import json
import math
import random
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

import independent
import ocp_elastica as oe
from ocp_elastica.cli import main

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
FILES = sorted(PROBLEMS.glob("*.toml"))
TEXTS = {p.stem: p.read_text(encoding="utf-8") for p in FILES}
DATA = {stem: tomllib.loads(text) for stem, text in TEXTS.items()}
STEMS = sorted(TEXTS)


# ---------------------------------------------------------------------------------------------- TOML writer
_BARE = re.compile(r"[A-Za-z0-9_-]+")


def _key(k: str) -> str:
    return k if _BARE.fullmatch(k) else _string(k)


def _string(s: str) -> str:
    out = []
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }" if v else "{}"
    raise TypeError(type(v))


def dumps(data: dict) -> str:
    """Top-level scalars first, then one [table] per top-level dict; deeper dicts are inline tables."""
    lines = [f"{_key(k)} = {_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            lines += ["", f"[{_key(k)}]"] + [f"{_key(kk)} = {_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------- dict paths
def _paths(obj, prefix=()):
    """Every path (tuple of keys / list indices) to a value inside dicts, lists of tables and number lists."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield prefix + (i,)
            yield from _paths(v, prefix + (i,))


def _key_paths(data):
    return [p for p in _paths(data) if isinstance(p[-1], str)]


def _get(data, path):
    for part in path:
        data = data[part]
    return data


def _parent(data, path):
    return _get(data, path[:-1]), path[-1]


def _copy(stem):
    return tomllib.loads(TEXTS[stem])  # a fresh deep copy


def _typo(rng, key: str) -> str:
    if len(key) >= 2 and rng.random() < 0.5:
        i = rng.randrange(len(key) - 1)
        swapped = key[:i] + key[i + 1] + key[i] + key[i + 2:]
        if swapped != key:
            return swapped
    i = rng.randrange(len(key))
    return key[:i] + key[i + 1:]


OTHER_VALUES = [
    "abc", "", "6*pi", "1/0", "pi**", "__import__('os')", "10**400", "(-8)**0.5", "1e308*10",
    True, False, [], [1.0], [1.0, 2.0, 3.0, 4.0], ["x", "y"], {}, {"x": 1},
    -1, -2.5, -1e-300, 0, 0.0, float("nan"), float("inf"), float("-inf"), 1e308, -1e308, 10**400, 2**63,
    5e-324, 1e-300, 1e20, 10**20, 2**63 - 1, "x" * 100_000,
]


# ---------------------------------------------------------------------------------------------- mutations
def m_delete(rng):
    stem = rng.choice(STEMS)
    data = _copy(stem)
    path = rng.choice(_key_paths(data))
    parent, last = _parent(data, path)
    del parent[last]
    return stem, f"delete {'.'.join(map(str, path))}", dumps(data)


def m_typo(rng):
    stem = rng.choice(STEMS)
    data = _copy(stem)
    path = rng.choice(_key_paths(data))
    parent, last = _parent(data, path)
    new = _typo(rng, last)
    items = [(new if k == last else k, v) for k, v in parent.items()]
    parent.clear()
    parent.update(items)
    return stem, f"rename {'.'.join(map(str, path))} -> {new!r}", dumps(data)


def m_retype(rng):
    stem = rng.choice(STEMS)
    data = _copy(stem)
    paths = list(_paths(data))
    leaves = [p for p in paths if not isinstance(_get(data, p), dict)]
    path = rng.choice(leaves if rng.random() < 0.8 else paths)
    parent, last = _parent(data, path)
    value = rng.choice(OTHER_VALUES)
    parent[last] = value
    return stem, f"set {'.'.join(map(str, path))} = {value!r:.40}", dumps(data)


def m_vector_length(rng):
    cands = []
    for stem in STEMS:
        for path in _paths(DATA[stem]):
            v = _get(DATA[stem], path)
            if isinstance(v, list) and v and all(isinstance(x, (int, float, str)) for x in v) and len(v) in (2, 3):
                cands.append((stem, path))
    stem, path = rng.choice(cands)
    data = _copy(stem)
    parent, last = _parent(data, path)
    vec = parent[last]
    n = rng.choice([n for n in (1, 2, 3, 4) if n != len(vec)])
    parent[last] = (vec + [0.5, 0.25, 0.125])[:n]
    return stem, f"{'.'.join(map(str, path))} length {len(vec)} -> {n}", dumps(data)


def m_truncate(rng):
    stem = rng.choice(STEMS)
    raw = TEXTS[stem].encode("utf-8")
    cut = rng.randrange(len(raw))
    return stem, f"truncate at byte {cut}", raw[:cut]


def m_dup_header(rng):
    stem = rng.choice(STEMS)
    lines = TEXTS[stem].splitlines()
    headers = [ln for ln in lines if re.fullmatch(r"\[[A-Za-z_]+\]", ln.strip())]
    header = rng.choice(headers)
    at = rng.randrange(lines.index(header) + 1, len(lines) + 1)
    extra = [header] + (["intervals = 8"] if rng.random() < 0.5 else [])
    return stem, f"duplicate {header} at line {at}", "\n".join(lines[:at] + extra + lines[at:]) + "\n"


GARBAGE = ['=', '[', ']', '{', '}', '"', "'", '#', ',', '\\', '\n', '\t', ' ', 'x', '0', '.', '-', '\x00', '\x07',
           'é', 'ϱ', '\u2028', '"""', '[[', '= =', 'nan', '\r']


def m_garbage(rng):
    stem = rng.choice(STEMS)
    raw = TEXTS[stem].encode("utf-8")
    for _ in range(rng.randint(1, 3)):
        at = rng.randrange(len(raw) + 1)
        junk = b"\xff\xfe" if rng.random() < 0.1 else rng.choice(GARBAGE).encode("utf-8")
        raw = raw[:at] + junk + raw[at:]
    return stem, "insert garbage", raw


def m_nonpositive(rng):
    stem = rng.choice(STEMS)
    data = _copy(stem)
    st = data["stiffness"]
    kind = st["profile"]
    if kind == "constant":
        st["value"] = rng.choice([0, 0.0, -1.0, -1e-300, "1-1"])
        how = f"value = {st['value']!r}"
    elif kind == "sinusoid":
        st["offset"] = round(abs(st["amplitude"]) * rng.uniform(-1.0, 0.999), 6)
        how = f"offset = {st['offset']} vs amplitude {st['amplitude']}"
    elif kind == "gaussian":
        if rng.random() < 0.5:
            st["offset"] = rng.choice([-1e-3, -0.5])
        else:
            bump = rng.choice(st["bumps"])
            bump["amplitude"] = -(st["offset"] + rng.uniform(0.0, 2.0))
        how = "gaussian dips below 0"
    else:
        i = rng.randrange(len(st["values"]))
        st["values"][i] = rng.choice([0.0, -0.1])
        how = f"values[{i}] = {st['values'][i]}"
    return stem, f"non-positive stiffness: {how}", dumps(data)


TABLE_STEMS = [s for s in STEMS if DATA[s]["stiffness"]["profile"] == "table"]


def m_table_s(rng):
    if TABLE_STEMS and rng.random() < 0.5:
        stem = rng.choice(TABLE_STEMS)
        data = _copy(stem)
        s, values = data["stiffness"]["s"], data["stiffness"]["values"]
    else:  # an open problem with a table profile made up here
        stem = rng.choice([x for x in STEMS if not DATA[x]["curve"]["closed"]])
        data = _copy(stem)
        L = data["curve"]["length"]
        s = [0.0, 0.25 * L, 0.5 * L, 0.75 * L, L]
        values = [1.0, 1.5, 2.0, 1.5, 1.0]
        data["stiffness"] = {"profile": "table", "s": s, "values": values}
    how = rng.choice(["swap", "repeat", "reverse", "shuffle"])
    i = rng.randrange(1, len(s) - 1)
    if how == "swap":
        s[i], s[i + 1] = s[i + 1], s[i]
    elif how == "repeat":
        s[i] = s[i - 1]
    elif how == "reverse":
        s.reverse()
    else:
        rng.shuffle(s)
    data["stiffness"]["s"], data["stiffness"]["values"] = s, values
    return stem, f"table s {how}", dumps(data)


OPEN_BOTH = [s for s in STEMS if not DATA[s]["curve"]["closed"]
             and "position" in DATA[s]["ends"].get("start", {}) and "position" in DATA[s]["ends"].get("end", {})]


def m_far_ends(rng):
    stem = rng.choice(OPEN_BOTH)
    data = _copy(stem)
    length = data["curve"]["length"]
    start = data["ends"]["start"]["position"]
    end = data["ends"]["end"]["position"]
    gap = math.dist(start, end)
    factor = rng.choice([1.001, 1.5, 10.0, 1e6])
    if rng.random() < 0.5:  # move the end point away
        data["ends"]["end"]["position"] = [a + (b - a) * factor * length / gap for a, b in zip(start, end)]
    else:  # shorten the curve
        data["curve"]["length"] = gap / factor
    return stem, f"end points {factor}x further apart than L", dumps(data)


def _solution_text(dimension: int, n: int = 9) -> dict:
    """A small well-formed solution file (a circle of length 1) to be broken by :func:`m_guess_file`."""
    t = np.linspace(0.0, 1.0, n)
    pos = np.column_stack([np.sin(2 * np.pi * t), 1 - np.cos(2 * np.pi * t)] + ([np.zeros(n)] if dimension == 3 else []))
    tan = np.column_stack([np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)] + ([np.zeros(n)] if dimension == 3 else []))
    curv = np.full(n, 2 * np.pi) if dimension == 2 else np.column_stack([np.full(n, 2 * np.pi), np.zeros(n)])
    return {"dimension": dimension, "s": t.tolist(), "position": pos.tolist(), "tangent": tan.tolist(),
            "curvature": curv.tolist(), "multipliers": {"a": [0.0] * dimension}}


def m_guess_file(rng):
    """[initial] shape = "file" with a solution file broken in one way (or intact: it must then be accepted)."""
    stem = rng.choice([x for x in STEMS if DATA[x]["curve"].get("closed")])
    data = _copy(stem)
    dim = data["curve"].get("dimension", 2)
    sol = _solution_text(rng.choice([2, 3]) if dim == 3 else 2)
    key = rng.choice(["s", "position", "tangent", "curvature", "dimension", "multipliers", None])
    how = rng.choice(["nan", "reverse", "constant", "shorten", "string", "empty", "delete", "null", "huge"])
    if key is not None:
        value = sol.get(key)
        if how == "delete":
            sol.pop(key, None)
        elif how == "nan" and isinstance(value, list):
            sol[key] = [float("nan")] + value[1:]
        elif how == "reverse" and isinstance(value, list):
            sol[key] = value[::-1]
        elif how == "constant" and isinstance(value, list):
            sol[key] = [value[0]] * len(value)
        elif how == "shorten" and isinstance(value, list):
            sol[key] = value[:1]
        elif how == "huge":
            sol[key] = 1e308
        else:
            sol[key] = {"string": "abc", "empty": [], "null": None}.get(how, 3)
    text = json.dumps(sol)
    if rng.random() < 0.15:
        text = rng.choice(["[1, 2, 3]", "null", "root:x:0:0", "", '{"s": [0, 1]}'])
    data["initial"] = {"shape": "file", "path": "guess.json"}
    return stem, f"guess file: {key} {how}", {"toml": dumps(data), "guess.json": text}


MUTATIONS = [m_delete, m_typo, m_retype, m_vector_length, m_truncate, m_dup_header, m_garbage, m_nonpositive,
             m_table_s, m_far_ends, m_guess_file]
COUNT = {m_delete: 30, m_typo: 30, m_retype: 80, m_vector_length: 25, m_truncate: 30, m_dup_header: 15,
         m_garbage: 30, m_nonpositive: 30, m_table_s: 15, m_far_ends: 15, m_guess_file: 30}  # 330 cases


def _cases():
    cases = []
    for k, fn in enumerate(MUTATIONS):
        for i in range(COUNT[fn]):
            rng = random.Random(1000 * k + i)
            stem, what, content = fn(rng)
            cid = f"{fn.__name__[2:]}-{i:02d}-{stem}"
            cases.append(pytest.param(stem, what, content, id=cid))
    return cases


def _edit(stem, *changes):
    data = _copy(stem)
    for path, value in changes:
        parent, last = _parent(data, path)
        parent[last] = value
    return dumps(data)


# Hand-picked edge cases of the same kinds (the random ones above may miss them).
EDGE = [
    ("paper_planar_3fold_k1", "negative turning number, default circle turns",
     _edit("paper_planar_3fold_k1", (("curve", "turning_number"), -1))),
    ("holonomy_circle_constant", "tiny negative holonomy",
     _edit("holonomy_circle_constant", (("curve", "holonomy"), -1e-300))),
    ("sinusoid_open_pinned_clamped", "huge tangent components",
     _edit("sinusoid_open_pinned_clamped", (("ends", "start", "tangent"), [1e200, 1.0]))),
    ("rod3d_twisted_ends", "huge normal components",
     _edit("rod3d_twisted_ends", (("ends", "start", "normal"), [0.0, 1e308, 1e308]))),
    ("closed_table_stiffness", "table with tiny steps in s",
     _edit("closed_table_stiffness", (("stiffness", "s"), [0.0, 1e-300, 2e-300, 3e-300, 4e-300, 5e-300, "2*pi"]))),
    ("pinned_pinned", "huge integer length", _edit("pinned_pinned", (("curve", "length"), 10**400))),
    ("pinned_pinned", "integer power overflow", _edit("pinned_pinned", (("curve", "length"), "10**400"))),
    ("pinned_pinned", "complex power", _edit("pinned_pinned", (("curve", "length"), "(-1)**0.5"))),
    ("pinned_pinned", "deeply nested unary minus", _edit("pinned_pinned", (("curve", "length"), "-" * 100_000 + "1"))),
    ("pinned_pinned", "empty top-level key", '"" = 1\n' + TEXTS["pinned_pinned"]),
]

CASES = _cases() + [pytest.param(stem, what, content, id=f"edge-{i:02d}-{stem}")
                    for i, (stem, what, content) in enumerate(EDGE)]


def _write(tmp_path, stem, content) -> Path:
    path = tmp_path / f"{stem}.toml"
    if isinstance(content, dict):  # the problem file and the files beside it
        for name, text in content.items():
            if name != "toml":
                (tmp_path / name).write_text(text, encoding="utf-8")
        content = content["toml"]
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


def _parses(path: Path) -> bool:
    try:
        tomllib.loads(path.read_bytes().decode("utf-8"))
        return True
    except (UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False


def _close(a, b, where="") -> None:
    """Deep equality with a relative tolerance on floats (re-normalising a unit vector may move the last bit)."""
    if isinstance(a, dict) and isinstance(b, dict):
        assert a.keys() == b.keys(), f"{where}: keys {sorted(a)} != {sorted(b)}"
        for k in a:
            _close(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list) and isinstance(b, list):
        assert len(a) == len(b), f"{where}: lengths {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            _close(x, y, f"{where}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-300), f"{where}: {a!r} != {b!r}"
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


# ---------------------------------------------------------------------------------------------- an oracle
def _is_number(x) -> bool:
    """A finite int or float, not a bool (ints beyond the float range are not finite numbers either)."""
    if isinstance(x, bool):
        return False
    return (isinstance(x, int) and abs(x) < 10 ** 308) or (isinstance(x, float) and math.isfinite(x))


def _vector(x, n: int) -> bool:
    return isinstance(x, list) and len(x) == n and all(_is_number(v) for v in x)


def _violations(d: dict) -> list[str]:
    """What makes an accepted problem (``Problem.to_dict()``) invalid by the README's rules: evident
    violations only (the stiffness is sampled on 200001 points, so a dip between them is not seen here)."""
    out = []
    c, st = d["curve"], d["stiffness"]
    dim, closed, L = c.get("dimension"), c.get("closed"), c.get("length")
    if dim not in (2, 3) or not isinstance(closed, bool):
        return [f"curve {c}"]
    if not (_is_number(L) and L > 0):
        return [f"length {L!r}"]
    if closed and dim == 2 and not isinstance(c.get("turning_number"), int):
        out.append(f"turning number {c.get('turning_number')!r}")
    if c.get("holonomy") is not None and (dim != 3 or not _is_number(c["holonomy"])):
        out.append(f"holonomy {c['holonomy']!r}")
    if st["profile"] == "table":
        s, v = st["s"], st["values"]
        if not (all(_is_number(x) for x in s + v) and len(s) == len(v) and np.all(np.diff(s) > 0)):
            return out + ["table s not strictly increasing, or values not numbers"]
        if (abs(s[0]) > 1e-12 * L or abs(s[-1] - L) > 1e-12 * L) if closed else s[0] > 0 or s[-1] < L * (1 - 1e-12):
            out.append(f"table s = [{s[0]}, …, {s[-1]}] does not span [0, L = {L}]")
        periodic = closed and abs(v[0] - v[-1]) <= 1e-12 * max(abs(v[0]), 1.0)
        if len(s) < (3 if periodic else 4):
            out.append(f"{len(s)} table points for a {'periodic' if periodic else 'not-a-knot'} spline")
    elif not all(_is_number(x) for x in st.values() if not isinstance(x, (str, list))):
        out.append(f"stiffness numbers {st}")
    if not out:
        x = np.linspace(0.0, L, 200_001)
        extra = np.asarray(st["s"], dtype=float) if st["profile"] == "table" else np.zeros(0)
        with np.errstate(all="ignore"):
            rho = independent.stiffness(st, closed)(np.concatenate([x, extra]))
        if not np.all(np.isfinite(rho)) or np.min(rho) <= 0:
            out.append(f"stiffness min {np.min(rho):.3g} on [0, L]")
    if not closed:
        ends = d.get("ends", {})
        start, end = ends.get("start", {}), ends.get("end", {})
        p0, p1 = start.get("position"), end.get("position")
        if p0 is None and p1 is None:
            out.append("no end position")
        for e in (start, end):
            for key in ("position", "tangent", "normal"):
                if e.get(key) is not None and not _vector(e[key], dim):
                    out.append(f"end {key} {e[key]!r}")
        if not out:
            if p0 is not None and p1 is not None and math.dist(p0, p1) > L * (1 + 1e-12):
                out.append(f"end points {math.dist(p0, p1)} apart > L = {L}")
            if (p0 is None or p1 is None) and start.get("tangent") is None and end.get("tangent") is None:
                out.append("a free position without any tangent")
            for e in (start, end):
                t, n = e.get("tangent"), e.get("normal")
                if t is not None and not math.isclose(np.linalg.norm(t), 1.0, rel_tol=1e-12):
                    out.append(f"tangent {t} not normalised")
                if n is not None and (t is None or abs(np.dot(t, n)) > 1e-9 or
                                      not math.isclose(np.linalg.norm(n), 1.0, rel_tol=1e-9)):
                    out.append(f"normal {n} not a unit vector ⊥ tangent {t}")
            if c.get("holonomy") is not None and (start.get("normal") is None or end.get("normal") is None):
                out.append("open curve with a holonomy but without both end normals")
    elif d.get("ends"):
        out.append("a closed curve with end conditions")
    so = d["solver"]
    if not (_is_number(so["tol"]) and 1e-16 <= so["tol"] <= 1e-1):
        out.append(f"solver.tol {so['tol']!r}")
    for key in ("intervals", "degree", "max_intervals", "max_iter"):
        if not (isinstance(so[key], int) and not isinstance(so[key], bool) and so[key] >= 1):
            out.append(f"solver.{key} {so[key]!r}")
    if so["mode"] not in ("minimize", "stationary") or so["scheme"] not in ("legendre", "radau"):
        out.append(f"solver mode/scheme {so['mode']!r}, {so['scheme']!r}")
    return out


def _unfaithful(raw, accepted, where=()) -> list[str]:
    """Keys of the file missing from the accepted problem, and numbers (not expressions) it changed. Unit
    vectors (tangents, normals) may be normalised: compared as directions."""
    out = []
    if isinstance(raw, dict):
        if not isinstance(accepted, dict):
            return [f"{'.'.join(map(str, where))}: a table became {accepted!r:.40}"]
        for k, v in raw.items():
            if k not in accepted:
                out.append(f"{'.'.join(map(str, where + (k,)))} dropped")
            else:
                out += _unfaithful(v, accepted[k], where + (k,))
    elif isinstance(raw, list) and where and where[-1] in ("tangent", "normal") and _vector(raw, len(raw)):
        u, w = np.asarray(raw, dtype=float), np.asarray(accepted, dtype=float)
        u = u / max(np.max(np.abs(u)), 1e-300)  # scaled first: components up to 1e308 must not overflow
        if u.shape != w.shape or np.linalg.norm(u) == 0 or \
                np.linalg.norm(u / np.linalg.norm(u) - w / max(np.linalg.norm(w), 1e-300)) > 1e-12:
            out.append(f"{'.'.join(map(str, where))}: {raw} became {accepted}")
    elif isinstance(raw, list):
        if not isinstance(accepted, list) or len(raw) != len(accepted):
            return [f"{'.'.join(map(str, where))}: {raw!r:.40} became {accepted!r:.40}"]
        for i, (x, y) in enumerate(zip(raw, accepted)):
            out += _unfaithful(x, y, where + (i,))
    elif isinstance(raw, bool) or isinstance(accepted, bool):
        if type(raw) is not type(accepted):
            out.append(f"{'.'.join(map(str, where))}: {raw!r} became {accepted!r}")
    elif _is_number(raw) and where[-1] != "holonomy":  # the holonomy is reduced mod 2π
        if not (_is_number(accepted) and math.isclose(raw, accepted, rel_tol=1e-12, abs_tol=1e-300)):
            out.append(f"{'.'.join(map(str, where))}: {raw!r} became {accepted!r}")
    return out


# ---------------------------------------------------------------------------------------------- tests
def test_writer_round_trips_shipped_files():
    for stem, data in DATA.items():
        assert tomllib.loads(dumps(data)) == data, stem


def test_cases_are_distinct():
    assert len(CASES) == 330 + len(EDGE)
    assert len({str(c.values[2]) for c in CASES}) >= 270  # mostly distinct contents


@pytest.mark.parametrize("stem, what, content", CASES)
def test_mutation_is_rejected_cleanly_or_valid(tmp_path, stem, what, content):
    path = _write(tmp_path, stem, content)
    try:
        problem = oe.load_problem(path)
    except oe.ProblemError as exc:
        msg = str(exc)
        assert str(path) in msg, f"[{what}] message does not name the file: {msg}"
        assert len(msg) < 2500, f"[{what}] message of {len(msg)} characters: quoted input must be cut"
        assert "Traceback" not in msg
        if _parses(path):
            assert exc.field and exc.field in msg, f"[{what}] message does not name a field: {msg}"
        return
    except Exception as exc:  # noqa: BLE001 - this is the property under test
        pytest.fail(f"[{what}] load_problem raised {type(exc).__name__}: {exc}")
    assert isinstance(problem, oe.Problem)
    data = problem.to_dict()
    # accepted: then it must be valid by the README's rules, checked here without the package's validator, and
    # carry the file's numbers (a validator that accepts too much, or silently replaces a value, fails here)
    problems = _violations(data) + (_unfaithful(tomllib.loads(path.read_text(encoding="utf-8")), data)
                                    if _parses(path) else [])
    assert not problems, f"[{what}] accepted an invalid problem: {problems}"
    try:
        again = oe.problem_from_dict(data)
    except Exception as exc:  # noqa: BLE001
        pytest.fail(f"[{what}] accepted problem does not round-trip: {type(exc).__name__}: {exc}")
    _close(data, again.to_dict(), "problem")


# A subset of 40 mutations that load_problem must reject, run through the real CLI in-process.
def _cli_cases():
    cases = []
    rejecting = [m_dup_header, m_far_ends, m_table_s, m_nonpositive]
    for j in range(40):
        fn = rejecting[j % len(rejecting)]
        rng = random.Random(50_000 + j)
        stem, what, content = fn(rng)
        if fn is m_nonpositive and j % 8 == 3:  # some invalid bytes as well
            content = (content if isinstance(content, bytes) else content.encode()) + b"\n# \xff\xfe\n"
        cases.append(pytest.param(stem, what, content, id=f"cli-{fn.__name__[2:]}-{j:02d}-{stem}"))
    return cases


@pytest.mark.parametrize("stem, what, content", _cli_cases())
def test_cli_rejects_cleanly(tmp_path, capsys, stem, what, content):
    path = _write(tmp_path, stem, content)
    with pytest.raises(oe.ProblemError):
        oe.load_problem(path)  # so that main() below never starts a solve
    outdir = tmp_path / "out"
    code = main(["solve", str(path), "-o", str(outdir)])
    err = capsys.readouterr().err
    assert code == 2, f"[{what}] exit code {code}"
    assert str(path) in err
    assert "Traceback" not in err
    assert not outdir.exists()


# A stiffness that is negative only between the 4001 grid points: the check also visits each profile's
# critical points (sinusoid troughs, Gaussian centres), so it must still be rejected.
def _aliased(kind):
    data = _copy("paper_planar_3fold_k1")
    L = 6 * math.pi
    if kind == "sinusoid":  # sin = 1 on every sample point, min ϱ = -1.5
        data["stiffness"] = {"profile": "sinusoid", "amplitude": 1.0, "offset": -0.5, "phase": math.pi / 2,
                             "wavenumber": 2 * math.pi * 4000 / L}
    else:  # a narrow negative bump between two sample points, min ϱ ≈ -1
        data["stiffness"] = {"profile": "gaussian", "offset": 1.0,
                             "bumps": [{"amplitude": -2.0, "center": 1000.5 * L / 4000, "width": L / 4000 / 40}]}
    return dumps(data)


def _min_stiffness(st: dict, L: float) -> float:
    s = np.linspace(0.0, L, 400_001)
    if st["profile"] == "sinusoid":
        rho = st["amplitude"] * np.sin(st["wavenumber"] * s + st["phase"]) + st["offset"]
    else:
        rho = st["offset"] + sum(b["amplitude"] * np.exp(-((s - b["center"]) ** 2) / (2 * b["width"] ** 2))
                                 for b in st["bumps"])
    return float(rho.min())


@pytest.mark.parametrize("kind", ["sinusoid", "gaussian"])
def test_stiffness_negative_between_samples_is_rejected(tmp_path, kind):
    content = _aliased(kind)
    st, L = tomllib.loads(content)["stiffness"], 6 * math.pi
    # the case is what it claims: negative on a fine grid, positive on the validator's 4001 sample points
    assert _min_stiffness(st, L) < -0.9
    grid = independent.stiffness(st, True)(np.linspace(0.0, L, 4001))
    assert np.min(grid) > 0
    path = _write(tmp_path, kind, content)
    with pytest.raises(oe.ProblemError, match="positive"):
        oe.load_problem(path)
