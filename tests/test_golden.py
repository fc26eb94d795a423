"""Behaviour pinned for refactors: every shipped problem solves exactly as recorded in tests/golden.json
(tests/golden.py says how and when to regenerate it). Energies to 1e-12 relative (the same arithmetic on the
same mesh gives the same Ipopt iterates; 1e-12 leaves room for summation order), constants to 1e-9 of the
largest constant, statuses, turning numbers, holonomies, meshes and Ipopt iteration counts exactly.

Where the solutions form a family (``refinement.in_family``: a closed curve of constant ϱ, clamped ends on one
axis) the Jacobian is singular along it, so rounding (another CPU's BLAS, MUMPS pivots) picks the member: the
constants turn with it (measured on two machines: a, b differ by 1e-6 … 5e-4 while |a|, ⟨a, b⟩ and μ agree to
3e-13) and Ipopt's path may take one iteration more or less. There the invariants of the family are pinned
instead of the constants, and the iteration counts to ±2."""

import json

import numpy as np
import pytest

from golden import GOLDEN, names, record
from ocp_elastica import load_problem
from ocp_elastica.refinement import in_family

GOLD = json.loads(GOLDEN.read_text(encoding="utf-8"))
ROOT = GOLDEN.parent.parent


def family_invariants(constants: dict) -> dict:
    """What a rigid motion of a member (rotation about the axis, the start point sliding along a closed curve
    in the gauge γ(0) = 0, T(0) = e₁) leaves unchanged: |a|, and in 3-D ⟨a, b⟩ (b gains p × a) and μ."""
    a = np.asarray(constants["a"], dtype=float)
    out = {"|a|": float(np.linalg.norm(a))}
    if "b" in constants:
        out["<a,b>"] = float(np.dot(a, np.asarray(constants["b"], dtype=float)))
    if "mu" in constants:
        out["mu"] = float(constants["mu"])
    return out


def test_every_shipped_problem_is_recorded():
    assert sorted(GOLD) == names()


@pytest.mark.parametrize("name", sorted(GOLD))
def test_shipped_problem_matches_golden(name):
    want, got = GOLD[name], record(name)
    assert got["status"] == want["status"]
    assert got["energy"] == pytest.approx(want["energy"], rel=1e-12)
    assert sorted(got["constants"]) == sorted(want["constants"])
    scale = max(np.max(np.abs(np.hstack(list(want["constants"].values())))), 1e-300)  # the constants' size
    family = in_family(load_problem(ROOT / "problems" / f"{name}.toml").to_dict())
    pinned, reached = ((family_invariants(want["constants"]), family_invariants(got["constants"])) if family
                       else (want["constants"], got["constants"]))
    for key, value in pinned.items():
        assert np.allclose(reached[key], value, rtol=0, atol=1e-9 * scale), key
    assert got["turning_number"] == want["turning_number"]
    assert (got["holonomy"] is None) == (want["holonomy"] is None)
    if want["holonomy"] is not None:
        assert got["holonomy"] == pytest.approx(want["holonomy"], abs=1e-10)
    assert got["meshes"] == want["meshes"]
    if family:
        assert len(got["iterations"]) == len(want["iterations"])
        assert all(abs(g - w) <= 2 for g, w in zip(got["iterations"], want["iterations"]))
    else:
        assert got["iterations"] == want["iterations"]
