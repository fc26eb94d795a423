"""Sweep benchmark (``python -m pytest tests/test_sweep_benchmark.py -m benchmark -s``; 28 minutes on a loaded
2 cores): points per second for one process with re-solves, a 2-process pool and a Dask LocalCluster of 2
workers, on a 400-point planar sweep and a 100-point 3-D holonomy sweep; a sample of points against fresh
single solves; worker and coordinator memory over a 2,000-point sweep. Prints Markdown tables."""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

import ocp_elastica as oe
from ocp_elastica.sweep import plan_sweep, resident_mb

from conftest import problem

SWEEPS = {
    "planar 400": ("paper_planar_3fold_k1", ["stiffness.amplitude=0.2:1.2:20", "curve.length=15:25:20"]),
    "3-D holonomy 100": ("holonomy_circle_constant", ["curve.holonomy=0.5:2.5:100"]),
}


def _timed(base, vary, out, **kw):
    t0 = time.perf_counter()
    result = oe.run_sweep(base, vary, out, **kw)
    return result, time.perf_counter() - t0


def _sample_check(base, vary, table, count, seed=1):
    """Relative energy differences of ``count`` random solved points against fresh single solves (those the
    fresh solve does not certify are counted apart)."""
    plan = plan_sweep(base, vary)
    solved = np.flatnonzero(table["status"] == "solved")
    picks = np.random.default_rng(seed).choice(solved, size=min(count, len(solved)), replace=False)
    diffs, fresh_failed = [], 0
    for i in picks:
        sol = oe.solve(base.replace(**plan.points[i].changes))
        if sol.status != "solved":
            fresh_failed += 1
            continue
        diffs.append(abs(sol.energy - table["energy"][i]) / abs(sol.energy))
    return diffs, fresh_failed, len(picks)


@pytest.mark.benchmark
def test_sweep_benchmark(tmp_path):
    from dask.distributed import LocalCluster

    lines = ["| sweep | runner | points | solved | wall s | points/s | efficiency vs 1 worker | s per point in its "
             "worker | workers busy | Ipopt iterations |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    checks = []
    dask_overhead = []
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    try:
        for label, (name, vary) in SWEEPS.items():
            base = problem(name)
            walls = {}
            for runner, kw in (("1 process, re-solves", {"workers": 1}), ("--workers 2", {"workers": 2}),
                               ("Dask LocalCluster, 2 workers", {"scheduler": cluster.scheduler_address})):
                out = tmp_path / f"{name}-{len(walls)}"
                result, wall = _timed(base, vary, out, plot=False, **kw)
                walls[runner] = wall
                rate = result.total / wall
                single = runner.startswith("1 ")
                eff = "" if single else f"{walls['1 process, re-solves'] / (2 * wall):.2f}"
                t = result.table()
                busy = np.nansum(t["seconds"]) / ((1 if single else 2) * wall)  # share of wall time spent solving
                lines.append(f"| {label} | {runner} | {result.total} | {result.solved} | {wall:.1f} | {rate:.2f} "
                             f"| {eff} | {np.nanmean(t['seconds']):.3f} | {busy:.2f} | {int(np.nansum(t['iterations']))} |")
                print(lines[-1], flush=True)
                if single:
                    table = t
            dask_overhead.append((label, (walls["Dask LocalCluster, 2 workers"] - walls["--workers 2"]) / result.total))
            diffs, fresh_failed, n = _sample_check(base, vary, table, 10 if name.startswith("paper") else 5)
            checks.append(f"| {label} | {n} | {len(diffs)} | {fresh_failed} | {max(diffs) if diffs else float('nan'):.1e} |")
            print(checks[-1], flush=True)
    finally:
        cluster.close()
    print("\n".join(lines))
    print("\nDask overhead per point (Dask wall − pool wall) / points: "
          + ", ".join(f"{label}: {o * 1e3:+.0f} ms" for label, o in dask_overhead))
    print("\n| sweep | sampled | fresh solves certified | fresh not certified | max relative energy difference |")
    print("| --- | --- | --- | --- | --- |")
    print("\n".join(checks))

    # memory: 2,000 points, 2 workers; each worker's resident memory over its points, the coordinator's
    base = problem("paper_planar_3fold_k1")
    before = resident_mb()
    result, wall = _timed(base, ["stiffness.amplitude=0.2:1.2:40", "curve.length=15:25:50"], tmp_path / "mem",
                          workers=2, plot=False)
    after = resident_mb()
    table = result.table()
    print(f"\n2,000 points, --workers 2: {result.solved} solved in {wall:.0f} s ({result.total / wall:.2f} points/s); "
          f"coordinator resident memory {before:.0f} → {after:.0f} MB")
    print("| worker | points | RSS after its first 10 % MB | RSS after its last 10 % MB | peak MB |")
    print("| --- | --- | --- | --- | --- |")
    for worker in sorted(set(table["worker"])):
        rows = np.flatnonzero(table["worker"] == worker)
        rows = rows[np.argsort(table["worker_points"][rows])]  # in the order the worker solved them
        rss = table["rss_mb"][rows]
        k = max(1, len(rows) // 10)
        print(f"| {worker} | {len(rows)} | {np.nanmedian(rss[:k]):.0f} | {np.nanmedian(rss[-k:]):.0f} | "
              f"{np.nanmax(rss):.0f} |")
    assert result.solved == result.total
    assert os.path.exists(tmp_path / "mem" / "sweep.csv")
