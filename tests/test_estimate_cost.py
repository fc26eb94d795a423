"""What the single-mesh error estimate costs against the rest of the call it certifies (issue 10: ≤ 20 %).

A benchmark (``pytest -m benchmark tests/test_estimate_cost.py -s``): every shipped problem at its own settings,
each ``oe.solve`` in a fresh process (so the first estimate of a process pays for building its CasADi
Functions), cache off, no plot, medians of 3. With ``OCP_ELASTICA_BEFORE`` set to another source tree (e.g. an
unchanged checkout of main) the two trees alternate and both are printed: the README's table (Accuracy, Cost).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from estimate_cost import ROOT, measure


@pytest.mark.benchmark
def test_estimate_cost_benchmark(capsys):
    names = sorted(p.stem for p in (ROOT / "problems").glob("*.toml"))
    before = os.environ.get("OCP_ELASTICA_BEFORE")
    trees = ([Path(before).resolve()] if before else []) + [ROOT]
    figures = measure(names, trees)
    head = "| problem | mesh | whole call s | estimate s | estimate / rest of the call |"
    if before:
        head = ("| problem | mesh | whole call s: before / now | estimate s: before / now | "
                "estimate / rest of the call: before / now |")
    rows = [head, "| --- | --- | --- | --- | --- |"]
    for name in names:
        got = [figures[(name, tree)] for tree in trees]
        rows.append(f"| `{name}` | {got[-1]['intervals']} | " + " | ".join(
            " / ".join(fmt.format(g[key]) for g in got)
            for key, fmt in (("total", "{:.3f}"), ("estimate", "{:.3f}"), ("share", "{:.0%}"))) + " |")
    shares = sorted(figures[(name, ROOT)]["share"] for name in names)
    rows.append(f"\nnow: {sum(s <= 0.2 for s in shares)} of {len(shares)} within 20 %, "
                f"median {shares[len(shares) // 2]:.0%}, at most {shares[-1]:.0%}; "
                f"load average {os.getloadavg()[0]:.1f}")
    with capsys.disabled():
        print("\n" + "\n".join(rows))
    assert all(figures[(name, ROOT)]["status"] == "solved" for name in names)
