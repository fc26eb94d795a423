"""Behaviour pinned for refactors: every shipped problem solves exactly as recorded in tests/golden.json
(tests/golden.py says how and when to regenerate it). Energies to 1e-12 relative (the same arithmetic on the
same mesh gives the same Ipopt iterates; 1e-12 leaves room for summation order), constants to 1e-9 of the
largest constant, statuses, turning numbers, holonomies, meshes and Ipopt iteration counts exactly."""

import json

import numpy as np
import pytest

from golden import GOLDEN, names, record

GOLD = json.loads(GOLDEN.read_text(encoding="utf-8"))


def test_every_shipped_problem_is_recorded():
    assert sorted(GOLD) == names()


@pytest.mark.parametrize("name", sorted(GOLD))
def test_shipped_problem_matches_golden(name):
    want, got = GOLD[name], record(name)
    assert got["status"] == want["status"]
    assert got["energy"] == pytest.approx(want["energy"], rel=1e-12)
    assert sorted(got["constants"]) == sorted(want["constants"])
    scale = max(np.max(np.abs(np.hstack(list(want["constants"].values())))), 1e-300)  # the constants' size
    for key, value in want["constants"].items():
        assert np.allclose(got["constants"][key], value, rtol=0, atol=1e-9 * scale), key
    assert got["turning_number"] == want["turning_number"]
    assert (got["holonomy"] is None) == (want["holonomy"] is None)
    if want["holonomy"] is not None:
        assert got["holonomy"] == pytest.approx(want["holonomy"], abs=1e-10)
    assert got["meshes"] == want["meshes"]
    assert got["iterations"] == want["iterations"]
