"""An adversarial scan of issue 10's accuracy promise (README "Accuracy") on problems that are not shipped.

Run from the repository root:  PYTHONPATH=$PWD python tests/honesty_scan.py [--only SUBSTRING ...] [--jobs 2]
                                      [--json out.json] [--write-reproducers]

For every case (a problem a user could write: planar and 3-D, open with clamped, pinned and free ends, closed,
narrow and several Gaussian bumps, steep tables, high-wavenumber sinusoids, stiffness contrasts 10 … 1e4,
turning numbers 0, 2, 3, holonomy loops) and every setting (tol 1e-4 … 1e-10 through the accuracy presets and
refinement, both modes, and unrefined coarse meshes whose errors lie far above the 1e-12 floor) it prints one
row: problem, setting, status, and per field the estimate, the true error and their ratio, with flags

- ``TOL``: status solved but a true error above tol (beyond the reference's own uncertainty);
- ``LOW``: estimate < true/2 where the true error is above the floor;
- ``HIGH``: estimate > 100·true where the true error is above the floor;
- ``GATE``: status solved with a gated estimate above tol (the promise's "solved requires every estimate ≤ tol").

The true error, in the README's scales (position / L, tangent absolute, curvature / max(max|κ|, 1/L), Λ /
max(max ½ϱκ² + |a|, ϱ_ref/L²), a / (ϱ_ref/L²), b, c / (ϱ_ref/L), energy / max(|B|, ϱ_ref/L)), comes from

- ``exact``: a closed form. Planar curves with a = 0 have ϱκ ≡ c: the constant-moment closed curves of NOTES.md
  (c = 2πk/∫ϱ⁻¹) and the planar cantilever with a clamped start and a free end of prescribed tangent (no force,
  c = Δθ/∫ϱ⁻¹). ∫ϱ⁻¹ by scipy's adaptive quadrature, the curve θ = θ₀ + c∫ϱ⁻¹ by DOP853 at rtol 3e-14
  (tests/independent.py evaluates ϱ without the package);
- ``aligned``: a table on equal knot intervals: unrefined uniform meshes with every knot a mesh point (10 and
  20 intervals per knot interval, degree 7); their difference is the reference's uncertainty. (ϱ‴ jumps at a
  knot; an integrator stepping across one loses its order without noticing: tests/independent.py's DOP853 at rtol
  1e-13 re-integrates the closed steep table's tol-1e-11 solution with a closure gap of 3.5e-9 (1.7e-9 at rtol
  1e-14), against 1.7e-11 for DOP853 restarted at every knot and 1.9e-11 for Radau);
- ``reference``: where no closed form exists, the same problem solved at tol 1e-11 from the ``fine`` preset
  (128 × 6) with max_intervals 4096, compared at the same 401 samples. Its own error is bounded by its estimate
  (≤ 1e-11) and checked independently: its DOP853 re-integration from its start point and constants
  (tests/independent.py) must close / meet the end conditions to 1e-10, else the case is marked unreliable.
  True errors below ``max(FLOOR, 3·(reference's estimate of that field))`` are treated as the floor.

Each row also carries ``closure``: the largest end-condition violation of the solution's own independent
re-integration (from its start point and constants) — a residual, not an error, shown for information.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import quad, solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent))
import independent  # noqa: E402

FLOOR = 1e-12
EXACT_RTOL = 3e-14
REFERENCE_CLOSURE = 1e-10
FIELDS2 = ("position", "tangent", "curvature", "Lambda", "a", "c", "energy")
FIELDS3 = ("position", "tangent", "curvature", "Lambda", "a", "b", "energy")
HERE = Path(__file__).resolve().parent / "honesty"


# ------------------------------------------------------------------------------------------------ problems
def planar_open(start: dict, end: dict, stiffness: dict, length: float = 1.0, **solver) -> dict:
    return {"curve": {"dimension": 2, "closed": False, "length": length}, "stiffness": stiffness,
            "ends": {"start": start, "end": end}, "initial": {"shape": "arc"}, "solver": solver}


def planar_closed(stiffness: dict, length: float, turning: int, shape: str = "circle", **solver) -> dict:
    initial = {"shape": shape} if shape != "circle" else {"shape": "circle", "turns": turning}
    return {"curve": {"dimension": 2, "closed": True, "length": length, "turning_number": turning},
            "stiffness": stiffness, "initial": initial, "solver": solver}


def spatial_open(start: dict, end: dict, stiffness: dict, length: float = 1.0, holonomy: float | None = None,
                 **solver) -> dict:
    curve = {"dimension": 3, "closed": False, "length": length}
    if holonomy is not None:
        curve["holonomy"] = holonomy
    return {"curve": curve, "stiffness": stiffness, "ends": {"start": start, "end": end},
            "initial": {"shape": "arc"}, "solver": solver}


def spatial_closed(stiffness: dict, length: float, holonomy: float, turns: int = 1, tilt: float = 0.3,
                   **solver) -> dict:
    return {"curve": {"dimension": 3, "closed": True, "length": length, "holonomy": holonomy},
            "stiffness": stiffness, "initial": {"shape": "circle", "turns": turns, "tilt": tilt}, "solver": solver}


def gaussian(offset: float, *bumps: tuple[float, float, float]) -> dict:
    return {"profile": "gaussian", "offset": offset,
            "bumps": [{"amplitude": A, "center": m, "width": w} for A, m, w in bumps]}


def sinusoid(amplitude: float, offset: float, wavenumber: float = 1.0, phase: float = 0.0) -> dict:
    return {"profile": "sinusoid", "amplitude": amplitude, "offset": offset, "phase": phase,
            "wavenumber": wavenumber}


def contrast_sinusoid(r: float, wavenumber: float = 1.0, phase: float = 0.0) -> dict:
    """max ϱ / min ϱ = r with offset 1."""
    return sinusoid((r - 1) / (r + 1), 1.0, wavenumber, phase)


def table(s: list[float], values: list[float]) -> dict:
    return {"profile": "table", "s": s, "values": values}


# steps on uniform knots: the splines ring (ϱ from 0.92 to 13.1, and 1.14 to 10.9) with steep slopes at the steps
STEEP = table([i / 20 for i in range(21)], [12.0 if 6 <= i < 12 else 2.0 for i in range(21)])
STEEP_CLOSED = table([i * 2 * math.pi / 24 for i in range(25)], [10.0 if 4 <= i < 12 else 2.0 for i in range(25)])
CLAMP = {"position": [0.0, 0.0], "tangent": [1.0, 0.0]}
CLAMP3 = {"position": [0.0, 0.0, 0.0], "tangent": [1.0, 0.0, 0.0]}
TWO_PI = 2 * math.pi

# name → (problem dict, truth): truth "reference", or ("cantilever", θ₀, θ₁) / ("moment", k) for closed forms
CASES: dict[str, tuple[dict, Any]] = {
    # planar open
    "2d cc narrow bump 0.02L contrast 10": (planar_open(CLAMP, {"position": [0.7, 0.1], "tangent": [0.0, 1.0]},
                                                        gaussian(1.0, (9.0, 0.4, 0.02))), "reference"),
    "2d pinned-pinned 3 bumps contrast 1e2": (planar_open({"position": [0.0, 0.0]}, {"position": [0.5, 0.0]},
                                                          gaussian(1.0, (99.0, 0.3, 0.02), (20.0, 0.6, 0.05),
                                                                   (50.0, 0.85, 0.03))), "reference"),
    "2d clamped-pinned steep table": (planar_open(CLAMP, {"position": [0.4, 0.5]}, STEEP), ("aligned", 20)),
    "2d pinned-clamped sinusoid k=40 contrast 1e2": (planar_open({"position": [0.0, 0.0]},
                                                                 {"position": [0.6, 0.3], "tangent": [0.0, -1.0]},
                                                                 contrast_sinusoid(1e2, 40.0)), "reference"),
    "2d cc sinusoid k=60 contrast 1e3": (planar_open(CLAMP, {"position": [0.5, 0.4], "tangent": [-1.0, 0.0]},
                                                     contrast_sinusoid(1e3, 60.0, 0.3)), "reference"),
    "2d cantilever narrow bump contrast 1e4": (planar_open(CLAMP, {"tangent": [0.0, 1.0]},
                                                           gaussian(1.0, (9999.0, 0.5, 0.02))),
                                               ("cantilever", 0.0, math.pi / 2)),
    "2d cantilever sinusoid k=50 contrast 1e3, 2 turns": (planar_open(CLAMP, {"tangent": [1.0, 0.0], "turning": 1},
                                                                      contrast_sinusoid(1e3, 50.0)),
                                                          ("cantilever", 0.0, 0.0)),
    "2d cantilever steep table": (planar_open(CLAMP, {"tangent": [-1.0, 0.0]}, STEEP), ("cantilever", 0.0, math.pi)),
    # planar closed
    "2d closed moment k=2 contrast 1e3 wavenumber 20": (planar_closed(contrast_sinusoid(1e3, 20.0, 0.7),
                                                                      3 * TWO_PI / 20, 2), ("moment", 2)),
    "2d closed moment k=3 contrast 10 n=5": (planar_closed(contrast_sinusoid(10.0, 1.0, 0.2), 5 * TWO_PI, 3),
                                             ("moment", 3)),
    "2d closed moment k=1 contrast 1e4 wavenumber 8": (planar_closed(contrast_sinusoid(1e4, 8.0),
                                                                     3 * TWO_PI / 8, 1), ("moment", 1)),
    "2d closed moment k=1 nearly constant (A = 1e-6)": (planar_closed(sinusoid(1e-6, 1.0), 3 * TWO_PI, 1),
                                                        ("moment", 1)),
    "2d closed moment k=2 nearly constant (A = 1e-3) n=5": (planar_closed(sinusoid(1e-3, 1.0, 1.0, 0.4),
                                                                          5 * TWO_PI, 2), ("moment", 2)),
    "2d closed narrow bump 0.02L turning 1": (planar_closed(gaussian(1.0, (9.0, 2.0, 0.02 * TWO_PI)), TWO_PI, 1),
                                             "reference"),
    "2d closed 3 bumps turning 2": (planar_closed(gaussian(1.0, (20.0, 1.0, 0.15), (5.0, 3.0, 0.1),
                                                           (50.0, 5.0, 0.13)), TWO_PI, 2), "reference"),
    "2d closed bump figure-eight turning 0": (planar_closed(gaussian(1.0, (3.0, 1.5, 0.3)), TWO_PI, 0,
                                                            "figure_eight"), "reference"),
    "2d closed steep table turning 1": (planar_closed(STEEP_CLOSED, TWO_PI, 1), ("aligned", 24)),
    "2d closed sinusoid k=7.3 (jump) turning 3": (planar_closed(sinusoid(0.8, 1.0, 7.3), TWO_PI, 3), "reference"),
    # spatial open
    "3d cc narrow bump contrast 10": (spatial_open(CLAMP3, {"position": [0.4, 0.3, 0.3], "tangent": [0.0, 0.0, 1.0]},
                                                   gaussian(1.0, (9.0, 0.5, 0.02))), "reference"),
    "3d clamped-pinned steep table": (spatial_open(CLAMP3, {"position": [0.3, 0.4, -0.3]}, STEEP), ("aligned", 20)),
    "3d pinned-clamped sinusoid k=40 contrast 1e2": (spatial_open({"position": [0.0, 0.0, 0.0]},
                                                                  {"position": [0.5, 0.2, 0.3],
                                                                   "tangent": [0.0, 1.0, 0.0]},
                                                                  contrast_sinusoid(1e2, 40.0)), "reference"),
    "3d clamped-free-tangent 2 bumps": (spatial_open(CLAMP3, {"tangent": [0.0, 0.6, 0.8]},
                                                     gaussian(1.0, (30.0, 0.3, 0.03), (5.0, 0.7, 0.05))),
                                        "reference"),
    "3d twisted ends holonomy 1.2 sinusoid k=30 contrast 1e3": (
        spatial_open({"position": [0.0, 0.0, 0.0], "tangent": [1.0, 0.0, 0.0], "normal": [0.0, 1.0, 0.0]},
                     {"position": [0.3, 0.3, 0.3], "tangent": [0.0, 0.0, 1.0], "normal": [1.0, 0.0, 0.0]},
                     contrast_sinusoid(1e3, 30.0), holonomy=1.2), "reference"),
    "3d pinned-pinned on an axis (rotation family) bump": (spatial_open({"position": [0.0, 0.0, 0.0]},
                                                                        {"position": [0.6, 0.0, 0.0]},
                                                                        gaussian(1.0, (4.0, 0.4, 0.05))),
                                                           "reference"),
    # spatial closed
    "3d cc ends nearly on an axis (1e-6)": (spatial_open(CLAMP3, {"position": [0.5, 0.0, 0.0],
                                                                  "tangent": [1.0, 1e-6, 0.0]},
                                                         gaussian(1.0, (3.0, 0.3, 0.05))), "reference"),
    "3d closed nearly constant (A = 1e-5) holonomy 1.0": (spatial_closed(sinusoid(1e-5, 1.0, 2.0), TWO_PI, 1.0),
                                                          "reference"),
    "3d closed holonomy 0.8 narrow bump 0.02L": (spatial_closed(gaussian(1.0, (9.0, 2.0, 0.02 * TWO_PI)),
                                                                TWO_PI, 0.8), "reference"),
    "3d closed holonomy 2.0 steep table": (spatial_closed(STEEP_CLOSED, TWO_PI, 2.0), ("aligned", 24)),
    "3d closed holonomy 1.0 sinusoid k=6 contrast 1e2": (spatial_closed(contrast_sinusoid(1e2, 6.0), TWO_PI, 1.0),
                                                         "reference"),
    "3d closed holonomy 4.0 three bumps 2 turns": (spatial_closed(gaussian(1.0, (5.0, 1.0, 0.2), (3.0, 3.0, 0.1),
                                                                           (8.0, 5.0, 0.15)), TWO_PI, 4.0, turns=2,
                                                                  tilt=0.5), "reference"),
}

# setting name → solver changes
SETTINGS: dict[str, dict] = {
    "draft (16x4, tol 1e-4)": {"accuracy": "draft"},
    "tol 1e-6 from draft mesh": {"accuracy": "draft", "tol": 1e-6},
    "standard (64x5, tol 1e-8)": {"accuracy": "standard"},
    "fine (128x6, tol 1e-10)": {"accuracy": "fine"},
    "tol 1e-10 from 8x5": {"intervals": 8, "degree": 5, "tol": 1e-10},
    "stationary, tol 1e-8": {"accuracy": "standard", "mode": "stationary"},
    "stationary, tol 1e-10 from 16x4": {"intervals": 16, "degree": 4, "tol": 1e-10, "mode": "stationary"},
    "unrefined 16x4": {"intervals": 16, "degree": 4, "refine": False},
    "unrefined 32x3": {"intervals": 32, "degree": 3, "refine": False},
    "unrefined 48x5": {"intervals": 48, "degree": 5, "refine": False},
}


def build(data: dict, solver: dict):
    import ocp_elastica as oe
    d = json.loads(json.dumps(data))
    d["name"] = "scan"
    d["solver"] = {"max_intervals": 4096, **d.get("solver", {}), **solver}
    d.setdefault("output", {})["plot"] = False
    return oe.problem_from_dict(d)


# ------------------------------------------------------------------------------------------------ truth
def _scales(problem: dict, L: float) -> tuple[Any, float]:
    rho = independent.stiffness(problem["stiffness"], bool(problem["curve"]["closed"]))
    return rho, independent.reference_stiffness(rho, L)


def _inverse_integral(rho, a: float, b: float) -> float:
    value, _ = quad(lambda s: 1.0 / float(rho(np.array(s))), a, b, epsabs=0.0, epsrel=2e-14, limit=2000,
                    points=None)
    return value


def _exact_curve(rho, c: float, theta0: float, start: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """θ(s) = θ₀ + c∫₀ˢϱ⁻¹ by adaptive quadrature between consecutive points, and γ(s) by DOP853 (rtol 3e-14)
    chained from point to point, so that every value is a step's end and not DOP853's dense output (whose error,
    ~2e-12 in T on a contrast-1e3 curve, would sit above the floor)."""
    order = np.argsort(s)
    points = np.concatenate([[0.0], np.asarray(s, dtype=float)[order]])
    theta = np.empty(len(points))
    position = np.empty((len(points), 2))
    theta[0], position[0] = theta0, start
    f = lambda x, y: [math.cos(y[2]), math.sin(y[2]), c / float(rho(np.array(x)))]
    for i in range(1, len(points)):
        a, b = points[i - 1], points[i]
        if b == a:
            theta[i], position[i] = theta[i - 1], position[i - 1]
            continue
        theta[i] = theta[i - 1] + c * _inverse_integral(rho, a, b)
        out = solve_ivp(f, (a, b), [*position[i - 1], theta[i - 1]], method="DOP853", rtol=EXACT_RTOL, atol=1e-15)
        position[i] = out.y[0:2, -1]
    back = np.empty(len(s), dtype=int)
    back[order] = np.arange(1, len(points))
    return theta[back], position[back]


def exact_fields(sol, truth: tuple, s: np.ndarray | None = None) -> dict:
    """The closed-form curve (a = 0, ϱκ ≡ c) at the samples of ``sol`` (or at ``s``): position, tangent, curvature,
    Λ, a, c, B."""
    s = np.asarray(sol.s if s is None else s, dtype=float)
    L = float(sol.length)
    rho, _ = _scales(sol.problem, L)
    # ∫ϱ⁻¹ piecewise over the samples' spacing (narrow bumps): adaptive quadrature on each of 64 pieces
    edges = np.linspace(0.0, L, 65)
    inv = sum(_inverse_integral(rho, edges[i], edges[i + 1]) for i in range(64))
    if truth[0] == "moment":
        c = TWO_PI * truth[1] / inv
        theta0 = 0.0
    else:
        theta0, theta1 = truth[1], truth[2]
        turn = float(sol.ends_turning) * TWO_PI if getattr(sol, "ends_turning", None) is not None else None
        delta = turn if turn is not None else theta1 - theta0
        c = delta / inv
    start = np.asarray(sol.problem.get("ends", {}).get("start", {}).get("position", [0.0, 0.0]), dtype=float)
    theta, position = _exact_curve(rho, c, theta0, start, s)
    kappa = c / rho(s)
    return {"position": position, "tangent": np.column_stack([np.cos(theta), np.sin(theta)]),
            "curvature": kappa, "Lambda": 0.5 * rho(s) * kappa ** 2, "a": np.zeros(2), "c": c,
            "energy": 0.5 * c * c * inv}


def solution_fields(sol) -> dict:
    m = sol.multipliers
    out = {"position": np.asarray(sol.position, dtype=float), "tangent": np.asarray(sol.tangent, dtype=float),
           "curvature": np.asarray(sol.curvature, dtype=float), "Lambda": np.asarray(m["Lambda"], dtype=float),
           "a": np.atleast_1d(np.asarray(m["a"], dtype=float)), "energy": float(sol.energy)}
    for key in ("b", "c"):
        if key in m:
            out[key] = np.atleast_1d(np.asarray(m[key], dtype=float))
    return out


def true_errors(sol, ref: dict) -> dict:
    """The README's error measures of ``sol`` against the reference fields ``ref`` at the same samples."""
    L = float(sol.length)
    rho, rho_ref = _scales(sol.problem, L)
    now = solution_fields(sol)
    s = np.asarray(sol.s, dtype=float)
    kref = np.asarray(ref["curvature"], dtype=float).reshape(len(s), -1)
    k_scale = max(float(np.max(np.linalg.norm(kref, axis=1))), 1.0 / L)
    lam_scale = max(float(np.max(0.5 * rho(s) * np.sum(kref ** 2, axis=1))) + float(np.linalg.norm(ref["a"])),
                    rho_ref / L ** 2)
    if kref.shape[1] == 2:  # 3-D: (κ₁, κ₂) in a frame whose start normal is a free choice; fit its rotation
        z, zr = now["curvature"][:, 0] + 1j * now["curvature"][:, 1], kref[:, 0] + 1j * kref[:, 1]
        phase = np.sum(z * np.conj(zr))
        zr = zr * (phase / abs(phase) if abs(phase) > 0 else 1.0)
        ref = {**ref, "curvature": np.column_stack([zr.real, zr.imag])}
    diff = lambda key: np.linalg.norm((np.asarray(now[key]) - np.asarray(ref[key])).reshape(len(s), -1), axis=1)
    out = {"position": float(np.max(diff("position"))) / L, "tangent": float(np.max(diff("tangent"))),
           "curvature": float(np.max(diff("curvature"))) / k_scale,
           "Lambda": float(np.max(diff("Lambda"))) / lam_scale,
           "a": float(np.linalg.norm(now["a"] - np.atleast_1d(ref["a"]))) * L * L / rho_ref,
           "energy": abs(now["energy"] - ref["energy"]) / max(abs(ref["energy"]), rho_ref / L)}
    for key in ("b", "c"):
        if key in now:
            out[key] = float(np.linalg.norm(now[key] - np.atleast_1d(ref[key]))) * L / rho_ref
    return out


def dense_errors(sol, truth: Any, rsol: Any, s: np.ndarray) -> dict:
    """The true errors of ``sol.evaluate(s)`` (position / L, tangent, curvature: κ in 2-D, the vector T' in 3-D,
    / max(max|κ|, 1/L)) against the reference solution's ``evaluate(s)`` or the closed form."""
    L = float(sol.length)
    now = sol.evaluate(s)
    if rsol is not None:
        ref = rsol.evaluate(s)
    else:
        ref = exact_fields(sol, truth, s)
    kn = np.asarray(now["curvature"], dtype=float).reshape(len(s), -1)
    kr = np.asarray(ref["curvature"], dtype=float).reshape(len(s), -1)
    return {"dense position": float(np.max(np.linalg.norm(now["position"] - ref["position"], axis=1))) / L,
            "dense tangent": float(np.max(np.linalg.norm(now["tangent"] - ref["tangent"], axis=1))),
            "dense curvature": float(np.max(np.linalg.norm(kn - kr, axis=1)))
            / max(float(np.max(np.linalg.norm(kr, axis=1))), 1.0 / L)}


def aligned_reference(data: dict, knots: int) -> tuple[Any, dict, dict, str]:
    """The reference of a table on ``knots`` equal knot intervals: unrefined uniform meshes of 10 and 20 intervals
    per knot interval at degree 7, so that every knot is a mesh point and the collocation keeps its order (ϱ‴
    jumps at the knots: an integrator stepping across them loses it, see the module docstring). (the finer
    solution, its fields, the two meshes' difference per field as the reference's uncertainty, a note)."""
    import ocp_elastica as oe
    coarse, fine = (oe.solve(build(data, {"intervals": n * knots, "degree": 7, "refine": False, "tol": 1e-11}))
                    for n in (10, 20))
    spread = true_errors(coarse, solution_fields(fine))
    note = f"aligned ref {fine.status} N={fine.mesh['intervals']}x7, spread to N/2: " + \
        ", ".join(f"{k} {v:.0e}" for k, v in spread.items())
    if max(spread.values()) > 1e-9:
        note += " UNRELIABLE"
    return fine, solution_fields(fine), spread, note


def reference(data: dict) -> tuple[Any, dict, str]:
    """The reference solve (tol 1e-11, fine preset, max 4096 intervals): (solution, its fields, a note)."""
    import ocp_elastica as oe
    for tol in (1e-11, 2e-11, 5e-11):
        sol = oe.solve(build(data, {"accuracy": "fine", "tol": tol}))
        if sol.status == "solved":
            break
    note = f"ref {sol.status} tol {tol:g} N={sol.mesh['intervals']}"
    if sol.status != "solved":
        return sol, {}, note + " UNRELIABLE"
    closure = independent.check(sol)["closure"]
    note += f" ind.closure {closure:.1e}"
    if closure > REFERENCE_CLOSURE:
        note += " UNRELIABLE"
    return sol, solution_fields(sol), note


# ------------------------------------------------------------------------------------------------ scan
def scan_case(name: str, settings: dict | None = None) -> list[dict]:
    """Every row of the case ``name``: its reference (if any), then one per setting (``settings``, by default
    :data:`SETTINGS`)."""
    import ocp_elastica as oe
    from ocp_elastica.refinement import in_family
    from ocp_elastica.status import gated_keys
    data, truth = CASES[name]
    rows: list[dict] = []
    ref_floor: dict = {}
    rsol = None
    if truth == "reference" or truth[0] == "aligned":
        t0 = time.perf_counter()
        try:
            if truth == "reference":
                rsol, ref, note = reference(data)
                ref_floor = dict(rsol.error_estimate or {})
            else:
                rsol, ref, ref_floor, note = aligned_reference(data, truth[1])
        except Exception as exc:  # a case the package refuses is reported, not scanned
            return [{"case": name, "setting": "reference", "status": f"error: {exc}", "fields": {}, "flags": []}]
        rows.append({"case": name, "setting": "reference", "status": rsol.status, "fields": {},
                     "note": f"{note} {time.perf_counter() - t0:.1f}s", "flags": []})
        if "UNRELIABLE" in note:
            return rows
    for setting, changes in (SETTINGS if settings is None else settings).items():
        t0 = time.perf_counter()
        try:
            sol = oe.solve(build(data, changes))
        except Exception as exc:
            rows.append({"case": name, "setting": setting, "status": f"error: {type(exc).__name__}: {exc}",
                         "fields": {}, "flags": []})
            continue
        seconds = time.perf_counter() - t0
        row = {"case": name, "setting": setting, "status": sol.status, "tol": sol.solver["tol"],
               "intervals": sol.mesh["intervals"], "degree": sol.solver["degree"], "seconds": seconds,
               "fields": {}, "flags": [], "note": ""}
        rows.append(row)
        est = sol.error_estimate or {}
        if sol.status != "solved" and not est:
            row["note"] = (sol.message or "")[:100]
            continue
        if truth[0] in ("moment", "cantilever"):
            ref = exact_fields(sol, truth)
        if abs(sol.energy - ref["energy"]) > 1e-3 * max(abs(ref["energy"]), 1e-300):
            row["note"] = f"other branch: B {sol.energy:.6g} vs {ref['energy']:.6g}"
            continue
        true = true_errors(sol, ref)
        if true["position"] > 1e-3:  # same energy, another curve: a symmetric copy (e.g. ϱ's period shifts it)
            row["note"] = f"other branch of the same energy (position {true['position']:.2g}·L away)"
            continue
        dense_s = np.sort(np.random.default_rng(7).uniform(0.0, float(sol.length), 499))
        true.update(dense_errors(sol, truth, rsol, dense_s))
        try:
            row["closure"] = independent.check(sol)["closure"]
        except Exception as exc:  # noqa: BLE001
            row["note"] += f" independent check failed: {exc}"
        family = in_family(sol.problem)
        gated = gated_keys(family)
        tol = sol.solver["tol"]
        for key, value in true.items():
            field = key.replace("dense ", "")  # Solution.evaluate(s) promises the samples' accuracy
            e = est.get(field)
            # the reference's own error is at most twice its estimate (the honesty bound it is held to): the true
            # error lies in [value − u, value + u]; every flag needs the whole interval on the wrong side
            u = 2 * ref_floor.get(field, 0.0)
            floor = max(FLOOR, u)
            flags = []
            if e is not None and value > floor:
                if e < (value - u) / 2:
                    flags.append("LOW")
                if e > 100 * (value + u):
                    flags.append("HIGH")
            if sol.status == "solved" and value - u > max(tol, FLOOR) and field in gated:
                flags.append("TOL")
            if sol.status == "solved" and e is not None and e > tol and field in gated and field == key:
                flags.append("GATE")
            row["fields"][key] = {"estimate": e, "true": value, "floor": floor, "flags": flags}
            row["flags"] += [f"{f}:{key}" for f in flags]
        row["family"] = family
        # every refinement level's energy estimate against its true energy error (the mesh history keeps both)
        _, rho_ref = _scales(sol.problem, float(sol.length))
        energy_scale = max(abs(ref["energy"]), rho_ref / float(sol.length))
        for level in sol.mesh.get("history", [])[:-1]:
            if level.get("estimate") is None or level.get("energy") is None:
                continue
            value, e = abs(level["energy"] - ref["energy"]) / energy_scale, level["estimate"]["energy"]
            u = 2 * ref_floor.get("energy", 0.0)
            if value > max(FLOOR, u) and not (value - u) / 2 <= e <= 100 * (value + u):
                row["flags"].append(f"LEVEL:energy@{level['intervals']}({e:.1e}/{value:.1e})")
    return rows


def fmt(row: dict) -> str:
    head = f"{row['case'][:52]:52s} | {row['setting'][:32]:32s} | {row['status'][:14]:14s}"
    if "intervals" in row:
        head += f" | {row['intervals']:5d}x{row['degree']} {row['seconds']:5.1f}s"
    parts = []
    for key, f in row["fields"].items():
        e, t = f["estimate"], f["true"]
        ratio = e / t if e is not None and t > 0 else float("nan")
        mark = "" if t > f["floor"] else "~"
        parts.append(f"{key.replace('dense ', 'd.')}: {e if e is not None else float('nan'):.1e}/{t:.1e}{mark}({ratio:.2g})")
    if "closure" in row:
        parts.append(f"closure {row['closure']:.1e}")
    tail = " | " + ", ".join(parts) if parts else ""
    flags = " | FLAGS " + " ".join(row["flags"]) if row["flags"] else ""
    note = f" | {row['note']}" if row.get("note") else ""
    return head + tail + flags + note


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(type(v))


def write_reproducer(row: dict, directory: Path = HERE) -> Path:
    """A problem file of the row's case and setting, with its flags in the description."""
    data, _ = CASES[row["case"]]
    d = json.loads(json.dumps(data))
    d["solver"] = {"max_intervals": 4096, **d.get("solver", {}), **SETTINGS[row["setting"]]}
    slug = "".join(ch if ch.isalnum() else "_" for ch in f"{row['case']}__{row['setting']}").strip("_")
    while "__" in slug.replace("__", "\0", 1) and "___" in slug:
        slug = slug.replace("___", "__")
    lines = [f"# honesty scan: {row['case']}, {row['setting']}: {row['status']}; flags {' '.join(row['flags'])}",
             f"description = {json.dumps('honesty scan reproducer: ' + row['case'])}", ""]
    for section in ("curve", "stiffness", "ends", "initial", "solver"):
        if section in d:
            lines.append(f"[{section}]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in d[section].items()]
            lines.append("")
    directory.mkdir(exist_ok=True)
    path = directory / f"{slug[:90]}.toml"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--only", nargs="*", default=None, help="cases whose name contains one of these")
    parser.add_argument("--settings", nargs="*", default=None, help="settings whose name contains one of these")
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--json", default=None, help="write every row to this JSON file")
    parser.add_argument("--write-reproducers", action="store_true", help="problem files of violating rows")
    args = parser.parse_args(argv)
    if args.settings:
        for key in list(SETTINGS):
            if not any(word in key for word in args.settings):
                del SETTINGS[key]
    names = [n for n in CASES if args.only is None or any(word in n for word in args.only)]
    print(f"load average {os.getloadavg()[0]:.2f}; {len(names)} cases × {len(SETTINGS)} settings", flush=True)
    rows: list[dict] = []
    if args.jobs > 1:
        with multiprocessing.get_context("fork").Pool(args.jobs) as pool:
            for case_rows in pool.imap_unordered(scan_case, names):
                for row in case_rows:
                    print(fmt(row), flush=True)
                rows += case_rows
    else:
        for name in names:
            for row in scan_case(name):
                print(fmt(row), flush=True)
                rows.append(row)
    violations = [r for r in rows if r["flags"]]
    print(f"load average {os.getloadavg()[0]:.2f}; {len(rows)} rows, {len(violations)} with flags")
    for r in violations:
        print("VIOLATION", fmt(r))
        if args.write_reproducers:
            print("  reproducer", write_reproducer(r))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1, default=float), encoding="utf-8")
    return 1 if violations else 0


if __name__ == "__main__":
    sys.exit(main())
