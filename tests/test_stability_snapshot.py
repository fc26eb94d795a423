"""tests/stability_snapshot.py's comparison: what it lets through and what it reports (on made-up reports; its dump
is the shipped files' ``stability.report``, run by hand before and after a change of the analysis)."""

from __future__ import annotations

import copy

import stability_snapshot


def report() -> dict:
    return {"p": {"index": 1, "eigenvalues": [-3.0, 2.0], "zero_modes": [{"generator": "+1·slide", "eigenvalue": 2e-13}],
                  "stable": False, "stationarity": 1e-12, "method": "inertia",
                  "mesh_check": {"eigenvalues": [-3.0, 2.0], "difference": 1e-12, "converged": True}}}


def test_equal_reports_and_rounding_pass():
    after = copy.deepcopy(report())
    after["p"]["eigenvalues"][1] *= 1 + 5e-11  # within rtol
    after["p"]["stationarity"] = 3e-12  # rounding itself: absolute 1e-9
    after["p"]["mesh_check"]["difference"] = 4e-13
    after["p"]["zero_modes"][0]["eigenvalue"] = -7e-13
    found, worst = stability_snapshot.differences(report(), after)
    assert found == [] and 4e-11 < worst < 6e-11


def test_every_kind_of_change_is_reported():
    after = copy.deepcopy(report())
    after["p"]["index"] = 2
    after["p"]["mesh_check"]["eigenvalues"][0] *= 1 + 1e-9
    after["p"]["zero_modes"] = []
    after["p"]["method"] = "dense (a pivot)"
    after["p"]["stable"] = None
    found, worst = stability_snapshot.differences(report(), after)
    where = sorted(f[0] for f in found)
    assert where == [".p.index", ".p.mesh_check.eigenvalues[0]", ".p.method", ".p.stable", ".p.zero_modes (length)"]
    assert abs(worst - 1e-9) < 1e-12
    assert stability_snapshot.differences(report(), {"q": report()["p"]})[0][0][0] == ""
