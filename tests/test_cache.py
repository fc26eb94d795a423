"""The solver cache: keys by structure, memory and disk hits, identical solutions, corrupt entries, settings.

Every test uses ``tmp_path`` as the cache directory (and ``OCP_ELASTICA_CACHE=off`` for anything the
Solver itself might cache), never the user's cache.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import ocp_elastica as oe
from conftest import problem
from ocp_elastica import cache


pytestmark = pytest.mark.usefixtures("fresh_memory")


class _Recorder:
    """Stands in for a solver Function and records the keyword arguments of its calls."""

    def __init__(self, function):
        self.function, self.calls = function, []

    def __call__(self, **kwargs):
        self.calls.append(kwargs)
        return self.function(**kwargs)

    def __getattr__(self, name):
        return getattr(self.function, name)


def _captured(monkeypatch, **changes) -> tuple[dict, dict, dict]:
    """(nlp, options, call arguments) of a small planar problem, through the real Solver: the arguments
    of its ``ca.nlpsol`` call and of its solver call."""
    seen = {}
    real = ca.nlpsol

    def capture(name, plugin, nlp, options):
        seen.update(name=name, plugin=plugin, nlp=nlp, options=options)
        return real(name, plugin, nlp, options)

    cache.clear_memory()
    monkeypatch.setattr(ca, "nlpsol", capture)
    solver = oe.Solver(problem("paper_planar_3fold_k1", **{"solver__intervals": 8, **changes}))
    monkeypatch.setattr(ca, "nlpsol", real)
    cache.clear_memory()
    assert seen["plugin"] == "ipopt"
    solver.nlpsol = _Recorder(solver.nlpsol)
    solver.solve()
    return seen["nlp"], seen["options"], solver.nlpsol.calls[0]


@pytest.fixture
def planar(monkeypatch):
    return _captured(monkeypatch)


def _cached(nlp, options, directory):
    """``cached_nlpsol`` storing every build (the test problem builds in milliseconds)."""
    return cache.cached_nlpsol("elastica", nlp, options, directory, min_build_seconds=0.0)


def _solve(function, args):
    x = np.asarray(function(**args)["x"]).ravel()
    return x, function.stats()["iter_count"]


def test_miss_then_hit_gives_the_same_solution(planar, tmp_path):
    nlp, options, args = planar
    built, info = _cached(nlp, options, tmp_path)
    assert not info["hit"] and info["source"] == "built"
    path = Path(info["path"])
    assert path == tmp_path / f"{info['key']}.casadi" and path.is_file()
    assert len(info["key"]) == 64 and info["seconds"] > 0

    again, info_memory = _cached(nlp, options, tmp_path)
    assert info_memory["hit"] and info_memory["source"] == "memory" and again is built

    cache.clear_memory()  # as a new process would: only the disk entry is left
    loaded, info_disk = _cached(nlp, options, tmp_path)
    assert info_disk["hit"] and info_disk["source"] == "disk" and info_disk["key"] == info["key"]
    assert loaded is not built
    x_built, it_built = _solve(built, args)
    x_loaded, it_loaded = _solve(loaded, args)
    assert it_loaded == it_built
    assert np.max(np.abs(x_loaded - x_built)) <= 1e-12


def test_without_directory_only_memory(planar):
    nlp, options, _ = planar
    first, info = cache.cached_nlpsol("elastica", nlp, options, None)
    assert not info["hit"] and info["path"] is None
    second, info = cache.cached_nlpsol("elastica", nlp, options, None)
    assert info["hit"] and second is first and info["path"] is None


def test_key_is_the_structure(planar, monkeypatch):
    nlp, options, _ = planar
    key = cache.cache_key("elastica", nlp, options)
    # an independently built graph of the same problem has the same key
    nlp_again, options_again, _ = _captured(monkeypatch)
    assert nlp_again["g"] is not nlp["g"]
    assert cache.cache_key("elastica", nlp_again, options_again) == key
    # structure, options (also Ipopt's print level), name
    nlp_finer, options_finer, _ = _captured(monkeypatch, solver__intervals=9)
    assert cache.cache_key("elastica", nlp_finer, options_finer) != key
    printing = {**options, "ipopt": {**options["ipopt"], "print_level": 5}}
    assert cache.cache_key("elastica", nlp, printing) != key
    assert cache.cache_key("elastica", nlp, {**options, "expand": not options.get("expand", False)}) != key
    assert cache.cache_key("other", nlp, options) != key


def test_key_sees_every_bit_of_a_baked_constant(planar):
    nlp, options, _ = planar
    key = cache.cache_key("elastica", nlp, options)
    for c in (0.25, np.nextafter(0.25, 1.0)):
        shifted = {**nlp, "g": nlp["g"] + c * ca.DM.ones(nlp["g"].shape)}
        assert cache.cache_key("elastica", shifted, options) != key
    x = ca.MX.sym("x", 2)
    keys = {cache.cache_key("f", {"x": x, "f": ca.sumsqr(x) * c}, {}) for c in (0.1, np.nextafter(0.1, 1.0))}
    assert len(keys) == 2


_CHILD = """
import casadi as ca, numpy as np
from ocp_elastica import cache
x = ca.SX.sym("x", 3, 4); p = ca.SX.sym("p")
interval = ca.Function("interval", [x, p], [ca.sin(x) * 0.1 + p * ca.DM(np.arange(12.0).reshape(3, 4))])
w, q = ca.MX.sym("w", 3, 4 * 5), ca.MX.sym("q", 1, 5)
g = ca.vec(interval.map(5, "serial")(w, q))
key = cache.cache_key("elastica", {"x": ca.vec(w), "p": ca.vec(q), "f": ca.sumsqr(g), "g": g},
                      {"ipopt": {"tol": 1e-10, "print_level": 0}, "expand": True})
"""


def test_key_is_the_same_in_another_process():
    env = {**os.environ, "PYTHONHASHSEED": "123"}
    child = subprocess.run([sys.executable, "-c", _CHILD + "print(key)"], capture_output=True, text=True,
                           check=True, env=env).stdout.strip()
    here: dict = {}
    exec(_CHILD, here)
    assert child == here["key"] and len(child) == 64


@pytest.mark.parametrize("damage", ["garbage", "truncated", "empty", "meta", "no_meta"])
def test_a_damaged_entry_is_rebuilt(planar, tmp_path, damage):
    nlp, options, args = planar
    built, info = _cached(nlp, options, tmp_path)
    path, meta = Path(info["path"]), Path(info["path"]).with_suffix(".json")
    good = path.read_bytes()
    if damage == "garbage":
        path.write_bytes(b"not a CasADi file\n" * 100)
    elif damage == "truncated":
        path.write_bytes(good[: len(good) // 2])
    elif damage == "empty":
        path.write_bytes(b"")
    elif damage == "meta":
        meta.write_text("{", encoding="utf-8")
    else:
        meta.unlink()
    cache.clear_memory()
    rebuilt, info_rebuilt = _cached(nlp, options, tmp_path)
    assert not info_rebuilt["hit"] and info_rebuilt["path"] == str(path)
    assert path.read_bytes() == good  # overwritten with a good entry (the serialisation is deterministic)
    assert json.loads(meta.read_text(encoding="utf-8"))["key"] == info["key"]
    x_built, _ = _solve(built, args)
    x_rebuilt, _ = _solve(rebuilt, args)
    assert np.max(np.abs(x_rebuilt - x_built)) <= 1e-12
    cache.clear_memory()
    assert _cached(nlp, options, tmp_path)[1]["source"] == "disk"


def test_fast_builds_stay_in_memory(planar, tmp_path, monkeypatch):
    nlp, options, _ = planar
    monkeypatch.setattr(cache, "MIN_BUILD_SECONDS", 1e9)
    solver, info = cache.cached_nlpsol("elastica", nlp, options, tmp_path)
    assert not info["hit"] and info["path"] is None and list(tmp_path.iterdir()) == []
    again, info_again = cache.cached_nlpsol("elastica", nlp, options, tmp_path)
    assert again is solver and info_again["source"] == "memory" and info_again["path"] is None


def test_a_foreign_entry_under_the_key_is_a_miss(planar, tmp_path):
    nlp, options, _ = planar
    key = cache.cache_key("elastica", nlp, options)
    x = ca.SX.sym("x")
    other = ca.nlpsol("elastica", "ipopt", {"x": x, "f": x ** 2}, {"print_time": False})
    cache._store(tmp_path, key, other, "elastica", {"n_x": 1, "n_p": 0, "n_g": 0})
    solver, info = _cached(nlp, options, tmp_path)
    assert not info["hit"] and solver.numel_in("x0") == nlp["x"].numel()


def test_an_unwritable_directory_just_builds(planar, tmp_path):
    nlp, options, _ = planar
    blocked = tmp_path / "a_file"
    blocked.write_text("", encoding="utf-8")
    solver, info = _cached(nlp, options, blocked / "cache")
    assert not info["hit"] and info["path"] is None
    assert solver.numel_in("x0") == nlp["x"].numel()


def test_prune_keeps_the_newest(tmp_path):
    for i, name in enumerate(("old", "mid", "new")):
        entry = tmp_path / f"{name}{cache.SUFFIX}"
        entry.write_bytes(b"x" * 100)
        entry.with_suffix(".json").write_text("{}", encoding="utf-8")
        os.utime(entry, (1000 + i, 1000 + i))
    cache._prune(tmp_path, keep=tmp_path / f"new{cache.SUFFIX}", max_bytes=250)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mid.casadi", "mid.json", "new.casadi", "new.json"]


def test_default_directory(monkeypatch, tmp_path):
    for off in ("off", "OFF", "", "  "):
        monkeypatch.setenv(cache.ENV_DIRECTORY, off)
        assert cache.default_directory() is None
    monkeypatch.setenv(cache.ENV_DIRECTORY, str(tmp_path / "here"))
    assert cache.default_directory() == tmp_path / "here"
    monkeypatch.delenv(cache.ENV_DIRECTORY)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.default_directory() == tmp_path / "xdg" / "ocp-elastica"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache.default_directory() == tmp_path / "home" / ".cache" / "ocp-elastica"
