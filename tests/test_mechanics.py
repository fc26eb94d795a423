"""The mechanics an engineer reads off a solution, against independent statics and closed forms (README,
Conventions, "Reading the mechanics"): the end reactions from the constants (by virtual work: the derivative
of the energy with respect to an end's position, angle or the length), the bending moment along the rod
against the moment of the end force, Euler's buckling loads and elastica mode shapes (scipy's elliptic
functions), a free end's zero force, the twisting moment about a rod's chord. Nothing here calls the
package's own residuals or equations: truth is numpy/scipy and the principle of virtual work."""

from __future__ import annotations

import copy
import re

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq
from scipy.special import ellipe, ellipj, ellipk

import ocp_elastica as oe
from conftest import problem

J = np.array([[0.0, -1.0], [1.0, 0.0]])
BUMP = {"profile": "gaussian", "offset": 1.0, "bumps": [{"amplitude": 4.0, "center": 0.5, "width": 0.08}]}


def _solve(data: dict) -> oe.Solution:
    sol = oe.solve(oe.problem_from_dict(data))
    assert sol.status == "solved", sol.message
    return sol


def _rod(ends: dict, stiffness: dict, length: float = 1.0, dimension: int = 2, **more) -> dict:
    return {"curve": {"dimension": dimension, "closed": False, "length": length}, "stiffness": stiffness,
            "ends": ends, "initial": {"shape": "arc"}, **more}


def _parameter(gap: float) -> float:
    """m = k² of the Euler elastica with end gap g (as a fraction of L, one half-wave per K): 2E/K − 1 = g."""
    return brentq(lambda m: 2 * ellipe(m) / ellipk(m) - 1 - gap, 1e-14, 1 - 1e-14)


@pytest.mark.parametrize("gap, rho, length", [(0.999, 1.0, 1.0), (0.999, 2e5, 1000.0), (0.5, 3.0, 2.0)])
def test_pinned_pinned_rod_carries_eulers_load_in_the_elastica_shape(gap, rho, length):
    """Pinned ends held g·L apart along e₁: the support pushes the rod at s = 0 along +e₁ with Euler's elastica
    load a₁ = ϱ(2K/L)² (→ π²ϱ/L² as g → L), no transverse force, no moment at the pins (c = ϱκ(0) = ϱκ(L) = 0),
    the end angle 2 arcsin k and the deflection y(s) = −(2k/ω)·cn(ωs + K) ≥ 0, ω = 2K/L (up to the mirror image):
    y_max = kL/K. Units: ϱ in N·mm² and L in mm (the second case) give the same numbers scaled as ϱ/L²."""
    sol = _solve(_rod({"start": {"position": [0.0, 0.0]}, "end": {"position": [gap * length, 0.0]}},
                      {"profile": "constant", "value": rho}, length))
    m = _parameter(gap)
    K, k = ellipk(m), np.sqrt(m)
    omega = 2 * K / length
    a = np.asarray(sol.multipliers["a"])
    force = rho * omega ** 2
    assert abs(a[0] - force) < 1e-9 * force and abs(a[1]) < 1e-9 * force
    if gap > 0.99:
        assert 0 < a[0] * length ** 2 / (np.pi ** 2 * rho) - 1 < 1e-3     # just above Euler's π²ϱ/L²
    moment = rho * np.asarray(sol.curvature)
    assert max(abs(sol.multipliers["c"]), abs(moment[0]), abs(moment[-1])) < 1e-9 * force * length
    assert max(abs(sol.reactions["start"]["moment"]), abs(sol.reactions["end"]["moment"])) < 1e-9 * force * length
    s = np.asarray(sol.s)
    y = np.asarray(sol.position)[:, 1]
    side = np.sign(y[len(y) // 2])
    assert np.max(np.abs(side * y + (2 * k / omega) * ellipj(omega * s + K, m)[1])) < 1e-9 * length
    assert abs(np.max(side * y) - k * length / K) < 1e-9 * length
    start_angle = np.arctan2(sol.tangent[0][1], sol.tangent[0][0])
    assert abs(abs(start_angle) - 2 * np.arcsin(k)) < 1e-9


def test_clamped_clamped_rod_carries_four_times_eulers_load_in_the_one_minus_cn_shape():
    """Clamped–clamped along e₁, gap 0.999·L: one full wave of the elastica, a₁ = ϱ(4K/L)² (→ 4π²ϱ/L²),
    y(s) = (2k/ω)(1 − cn ωs), ω = 4K/L (→ the 1 − cos(2πs/L) mode), and the clamp moment |c| = |ϱκ(0)| = 2kωϱ."""
    rho, length, gap = 2.0, 1.0, 0.999
    sol = _solve(_rod({"start": {"position": [0.0, 0.0], "tangent": [1.0, 0.0]},
                       "end": {"position": [gap * length, 0.0], "tangent": [1.0, 0.0]}},
                      {"profile": "constant", "value": rho}, length))
    m = _parameter(gap)
    K, k = ellipk(m), np.sqrt(m)
    omega = 4 * K / length
    a = np.asarray(sol.multipliers["a"])
    assert abs(a[0] - rho * omega ** 2) < 1e-9 * a[0] and abs(a[1]) < 1e-9 * a[0]
    assert 0 < a[0] * length ** 2 / (4 * np.pi ** 2 * rho) - 1 < 1e-3
    moment = rho * np.asarray(sol.curvature)
    assert abs(abs(sol.multipliers["c"]) - 2 * k * omega * rho) < 1e-9 * rho
    assert abs(moment[0] - sol.multipliers["c"]) < 1e-9 * rho and abs(moment[-1] - moment[0]) < 1e-9 * rho
    s = np.asarray(sol.s)
    y = np.asarray(sol.position)[:, 1]
    side = np.sign(y[len(y) // 2])
    assert np.max(np.abs(side * y - (2 * k / omega) * (1 - ellipj(omega * s, m)[1]))) < 1e-9 * length


@pytest.mark.parametrize("n", [2, 3])
def test_higher_pinned_modes_carry_n_squared_times_the_load(n):
    """The n-th pinned–pinned mode (stationary mode from a shooting guess 2 % off): |a| = ϱ(2nK/L)²,
    L·B = 8n²ϱK(E − (1 − m)K), the force along the chord (compression). Started at T(0) = e₁, so the chord
    is turned by −2 arcsin k."""
    gap = 0.5
    m = _parameter(gap)
    K, alpha = ellipk(m), 2 * np.arcsin(np.sqrt(m))
    chord = np.array([np.cos(alpha), -np.sin(alpha)])
    force = (2 * n * K) ** 2
    sol = _solve(_rod({"start": {"position": [0.0, 0.0]}, "end": {"position": (gap * chord).tolist()}},
                      {"profile": "constant", "value": 1.0}, solver={"mode": "stationary"},
                      initial={"shape": "shooting", "a": (1.02 * force * chord).tolist(), "c": 0.0}))
    a = np.asarray(sol.multipliers["a"])
    assert abs(a @ chord - force) < 1e-9 * force and abs(a @ J @ chord) < 1e-9 * force
    assert abs(sol.energy - 8 * n * n * K * (ellipe(m) - (1 - m) * K)) < 1e-9 * sol.energy


def _central(base: dict, change, h: float) -> float:
    """dB/dp by central differences of two solves of ``base`` with ``change(data, ±h)`` applied."""
    energies = []
    for sign in (1, -1):
        data = copy.deepcopy(base)
        change(data, sign * h)
        energies.append(_solve(data).energy)
    return (energies[0] - energies[1]) / (2 * h)


def _unit(angle: float) -> list[float]:
    return [float(np.cos(angle)), float(np.sin(angle))]


def test_planar_constants_are_the_end_reactions_by_virtual_work():
    """Virtual work on a clamped strip with a stiff bump, end raised and turned: moving an end by δx changes B
    by (force of the support on the rod there)·δx, turning it by δθ by (moment on the rod)·δθ, growing the rod
    at s = L by δL (ends held) by −Λ(L)·δL. So the force on the rod is a at s = 0 and −a at s = L, the moment on
    the rod ϱκ(L) at s = L and −ϱκ(0) at s = 0 (ϱκ the bending moment about +e₃ that the part beyond s exerts on
    the part before it), c = ϱκ(0) with γ(0) = 0. h = 1e-4: the truncation error h²·B''' is below 1e-7·|a|."""
    base = _rod({"start": {"position": [0.0, 0.0], "tangent": [1.0, 0.0]},
                 "end": {"position": [0.6, 0.1], "tangent": _unit(0.3)}}, BUMP)
    sol = _solve(base)
    a, c = np.asarray(sol.multipliers["a"]), sol.multipliers["c"]
    moment = np.asarray(sol.stiffness) * np.asarray(sol.curvature)
    scale = np.linalg.norm(a)
    h = 1e-4

    def end_x(data, e, axis=0, which="end"):
        data["ends"][which]["position"][axis] += e

    force_end = [_central(base, end_x, h), _central(base, lambda d, e: end_x(d, e, 1), h)]
    force_start_x = _central(base, lambda d, e: end_x(d, e, 0, "start"), h)
    moment_end = _central(base, lambda d, e: d["ends"]["end"].update(tangent=_unit(0.3 + e)), h)
    moment_start = _central(base, lambda d, e: d["ends"]["start"].update(tangent=_unit(e)), h)
    assert np.max(np.abs(np.add(force_end, a))) < 1e-6 * scale and abs(force_start_x - a[0]) < 1e-6 * scale
    assert abs(moment_end - moment[-1]) < 1e-6 * scale and abs(moment_start + moment[0]) < 1e-6 * scale
    assert abs(c - moment[0]) < 1e-9 * scale
    assert abs(_central(base, lambda d, e: d["curve"].update(length=1.0 + e), h)
               + sol.multipliers["Lambda"][-1]) < 1e-6 * scale
    # the solution's own reading of them: `reactions`, the force and moment of each support on the rod
    reactions = sol.reactions
    assert np.max(np.abs(np.subtract(reactions["end"]["force"], force_end))) < 1e-6 * scale
    assert abs(reactions["start"]["force"][0] - force_start_x) < 1e-6 * scale
    assert abs(reactions["end"]["moment"] - moment_end) < 1e-6 * scale
    assert abs(reactions["start"]["moment"] - moment_start) < 1e-6 * scale


def test_spatial_constants_are_the_end_reactions_by_virtual_work():
    """In 3-D the sign of a is the other one (a₃ᴰ = −(a, 0) embeds the plane): the force on the rod is a at
    s = L and −a at s = 0, the moment on the rod at s = L is a×γ(L) + b (`reactions`); dB/dL = −Λ(L) as in 2-D;
    on `rod3d_clamped_clamped` (sinusoidal ϱ, free twist, end tangent e₃)."""
    base = problem("rod3d_clamped_clamped").to_dict()
    sol = _solve(base)
    a = np.asarray(sol.multipliers["a"])
    scale = np.linalg.norm(a)
    h = 1e-4
    for axis in range(3):
        def move(data, e, axis=axis):
            data["ends"]["end"]["position"][axis] += e
        derivative = _central(base, move, h)
        assert abs(derivative - a[axis]) < 1e-6 * scale
        assert abs(sol.reactions["end"]["force"][axis] - derivative) < 1e-6 * scale
    # turning the end tangent e₃ about e₁ and e₂ by δ: dB/dδ = the support's moment on the rod about that axis
    for axis, turned in ((0, lambda e: [0.0, -np.sin(e), np.cos(e)]), (1, lambda e: [np.sin(e), 0.0, np.cos(e)])):
        derivative = _central(base, lambda d, e, turned=turned: d["ends"]["end"].update(tangent=turned(e)), h)
        assert abs(sol.reactions["end"]["moment"][axis] - derivative) < 1e-6 * scale
    assert abs(_central(base, lambda d, e: d["curve"].update(length=1.0 + e), h)
               + sol.multipliers["Lambda"][-1]) < 1e-6 * scale
    assert abs(sol.multipliers["mu"]) < 1e-9 * scale                  # free twist: no twisting moment


@pytest.mark.parametrize("name", ["clamped_gaussian_bump", "sinusoid_open_pinned_clamped", "closed_table_stiffness",
                                  "pinned_pinned"])
def test_planar_bending_moment_is_the_moment_of_the_end_force(name):
    """Statics of every section: the bending moment ϱ(s)κ(s) on the JSON's samples equals the end moment c plus
    the moment about γ(s) of the force −a that the part beyond s carries, c + (γ(s) × a)·e₃ = c − ⟨Ja, γ(s)⟩;
    pinned ends carry no moment."""
    sol = oe.solve(problem(name))
    assert sol.status == "solved", sol.message
    position, a = np.asarray(sol.position), np.asarray(sol.multipliers["a"])
    moment = np.asarray(sol.stiffness) * np.asarray(sol.curvature)
    statics = sol.multipliers["c"] + position[:, 0] * a[1] - position[:, 1] * a[0]
    scale = np.max(np.abs(moment))
    assert np.max(np.abs(moment - statics)) < 1e-9 * scale
    for which, index in (("start", 0), ("end", -1)):
        if not sol.closed and "tangent" not in sol.problem["ends"][which]:
            assert abs(moment[index]) < 1e-9 * scale


def test_a_stiff_middle_curves_less_than_a_uniform_strip():
    """The same clamped strip (gap 0.6·L) with ϱ ≡ 1 and with a stiff Gaussian middle (gaussian profile) and the
    same middle as a table: where ϱ ≥ 3 the stiff strip's |κ| stays below 70 % of the uniform strip's there (measured 4.66 against 6.97), and at the
    soft clamps it bends more; the table strip agrees with the Gaussian one to its spline error."""
    ends = {"start": {"position": [0.0, 0.0], "tangent": [1.0, 0.0]}, "end": {"position": [0.6, 0.0], "tangent": [1.0, 0.0]}}
    knots = np.linspace(0.0, 1.0, 41)
    table = {"profile": "table", "s": knots.tolist(),
             "values": (1 + 4 * np.exp(-(knots - 0.5) ** 2 / (2 * 0.08 ** 2))).tolist()}
    uniform, bump, tab = (_solve(_rod(ends, p)) for p in ({"profile": "constant", "value": 1.0}, BUMP, table))
    rho = np.asarray(bump.stiffness)
    stiff = rho >= 3.0
    assert stiff.sum() > 10
    assert np.max(np.abs(bump.curvature)[stiff]) < 0.7 * np.min(np.abs(uniform.curvature)[stiff])
    assert abs(bump.curvature[0]) > 1.3 * abs(uniform.curvature[0])
    assert np.max(np.abs(np.asarray(tab.curvature) - bump.curvature)) < 0.05 * np.max(np.abs(bump.curvature))


@pytest.mark.parametrize("dimension", [2, 3])
def test_a_cantilever_with_a_free_end_carries_no_force_and_a_constant_moment(dimension):
    """Clamped at s = 0, free end position, end tangent prescribed (the only load a file can put on a free
    end: a pure end moment): no force (a = 0), so the moment is constant, ϱκ = c with c·∫ϱ⁻¹ = the turning
    angle (2-D: θ(L) = 1 rad; 3-D: the end tangent at 1 rad from e₁ in the plane of e₁ and (0, 0.6, 0.8), b = the
    constant moment vector ϱT×T', perpendicular to that plane, |b|·∫ϱ⁻¹ = 1)."""
    stiffness = {"profile": "sinusoid", "amplitude": 0.3, "offset": 1.0, "wavenumber": 4.0}
    integral = quad(lambda s: 1 / (0.3 * np.sin(4 * s) + 1.0), 0.0, 1.0)[0]
    if dimension == 2:
        ends = {"start": {"position": [0.0, 0.0], "tangent": [1.0, 0.0]}, "end": {"tangent": _unit(1.0)}}
    else:
        normal = np.array([0.0, 0.6, 0.8])
        tangent = np.cos(1.0) * np.array([1.0, 0.0, 0.0]) + np.sin(1.0) * normal
        ends = {"start": {"position": [0.0, 0.0, 0.0], "tangent": [1.0, 0.0, 0.0]},
                "end": {"tangent": tangent.tolist()}}
    sol = _solve(_rod(ends, stiffness, dimension=dimension))
    assert np.linalg.norm(sol.multipliers["a"]) < 1e-9
    if dimension == 2:
        assert abs(sol.multipliers["c"] * integral - 1.0) < 1e-9
        moment = np.asarray(sol.stiffness) * np.asarray(sol.curvature)
        assert np.max(np.abs(moment - sol.multipliers["c"])) < 1e-9
    else:
        b = np.asarray(sol.multipliers["b"])
        assert abs(np.linalg.norm(b) * integral - 1.0) < 1e-9
        assert np.linalg.norm(np.cross(b, np.cross([1.0, 0.0, 0.0], normal))) < 1e-9
        assert abs(sol.multipliers["mu"]) < 1e-9


@pytest.mark.parametrize("name", ["rod3d_twisted_ends", "rod3d_clamped_clamped", "rod3d_free_tangent"])
def test_spatial_moment_balance_on_the_samples(name):
    """Condition 3 read as statics: the internal moment, bending ϱT×T' plus twist μT, equals a×γ + b at every
    sample (T' from a cubic spline through the JSON's tangents: error ~ (L/400)³·|T''''|, below 1e-6 of the
    moment away from the two end samples); μ = ⟨a×γ + b, T⟩ is the twisting moment. `rod3d_twisted_ends`
    (clamped along its chord d = e₁): the torque about the chord is the same at both ends and equals μ = ⟨b, d⟩,
    the holonomy's multiplier dB/dh (tests/test_continuation_3d.py)."""
    sol = oe.solve(problem(name))
    assert sol.status == "solved", sol.message
    s, position, tangent = np.asarray(sol.s), np.asarray(sol.position), np.asarray(sol.tangent)
    a, b, mu = np.asarray(sol.multipliers["a"]), np.asarray(sol.multipliers["b"]), sol.multipliers["mu"]
    bend = np.asarray(sol.stiffness)[:, None] * np.cross(tangent, CubicSpline(s, tangent).derivative()(s))
    statics = np.cross(a, position) + b
    scale = np.max(np.linalg.norm(statics, axis=1))
    assert np.max(np.abs(bend + mu * tangent - statics)[3:-3]) < 1e-6 * scale
    assert np.max(np.abs(np.sum(statics * tangent, axis=1) - mu)) < 1e-9 * scale
    if name == "rod3d_free_tangent":                                   # a pin holds no moment: m(L) = 0
        assert np.linalg.norm(sol.reactions["end"]["moment"]) < 1e-9 * scale
    if name == "rod3d_twisted_ends":
        chord = position[-1] / np.linalg.norm(position[-1])
        assert abs(statics[0] @ chord - mu) < 1e-9 * scale and abs(statics[-1] @ chord - mu) < 1e-9 * scale
        assert abs(b @ chord - mu) < 1e-9 * scale and abs(mu) > 1e-3


def test_the_conventions_say_where_the_constants_act():
    """The JSON's (and CSV's) `conventions` string states the reading the tests above verify: which end a acts
    on and with which sign (opposite in 2-D and 3-D), what ϱκ and μ are, the tension and dB/dL = −Λ(L)."""
    planar = oe.solve(problem("pinned_pinned")).conventions
    spatial = oe.solve(problem("rod3d_free_tangent")).conventions
    assert "a = force on the rod at s = 0 (−a at s = L)" in planar
    assert "ϱκ = bending moment about +e₃ on the part before s (the moment on the rod at s = L" in planar
    assert "axial tension −⟨a, T⟩, dB/dL = −Λ(L)" in planar
    assert "a = force on the rod at s = L (−a at s = 0; the 2-D a's opposite)" in spatial
    assert "μ = twisting moment = dB/dh, axial tension ⟨a, T⟩, dB/dL = −Λ(L)" in spatial


def test_the_bump_strip_file_states_its_own_curvatures():
    """`clamped_gaussian_bump.toml` tells the reader how the stiff middle shows in the curvature; its figures
    (read from the file's comment) must be the solve's: the largest |κ| on 0.4 ≤ s ≤ 0.6, the clamps' κ (signed:
    since branch qa17 the strip bends below the chord, c < 0), the same for ϱ ≡ 1, and B. They said |κ| ≤ 4.8
    (it is 4.94) and κ = 12.5 at the clamps (it is −12.48)."""
    from conftest import PROBLEMS
    text = (PROBLEMS / "clamped_gaussian_bump.toml").read_text(encoding="utf-8")
    comment = " ".join(line.lstrip("# ") for line in text.splitlines() if line.startswith("#"))
    number = r"(−?[0-9]+(?:\.[0-9]+)?)"
    found = re.search(rf"\|κ\| ≤ {number} on {number} ≤ s ≤ {number} \(ϱ ≡ 1: {number}\) and κ = {number} at the "
                      rf"clamps \(ϱ ≡ 1: {number}[^)]*\); B = {number}", comment)
    assert found, comment
    bound, lo, hi, uniform_mid, clamp, uniform_clamp, energy = (float(g.replace("−", "-")) for g in found.groups())
    for sol, mid, ends in ((oe.solve(problem("clamped_gaussian_bump")), bound, clamp),
                           (oe.solve(problem("clamped_gaussian_bump", stiffness={"profile": "constant", "value": 1.0})),
                            uniform_mid, uniform_clamp)):
        assert sol.status == "solved", sol.message
        s, kappa = np.asarray(sol.s), np.asarray(sol.curvature)
        middle = np.max(np.abs(kappa[(s >= lo) & (s <= hi)]))
        assert middle <= mid and middle > mid - 0.05                 # the bound is stated to two digits
        assert abs(kappa[0] - ends) < 0.005 and abs(kappa[-1] - ends) < 0.005
    assert abs(oe.solve(problem("clamped_gaussian_bump")).energy - energy) < 1e-8


def test_a_cantilever_under_a_tip_load_is_the_clamped_pinned_rod_through_its_tip():
    """README's recipe for a dead load: the rod clamped at s = 0 and pinned at the tip of a cantilever loaded by
    P·e₂ carries at its pin the force −a = P·e₂ and no moment. The tip is found independently: the tapered
    cantilever (ϱθ')' = −P cos θ, θ(0) = 0, ϱθ'(L) = 0 (moment balance about the tip) shot with scipy, P = 2,
    ϱ = 1 + 0.3 sin 4s, L = 1 (a large deflection: the tip turns by 0.71 rad)."""
    from scipy.integrate import solve_ivp

    load = 2.0
    rho = lambda s: 1 + 0.3 * np.sin(4 * s)

    def shoot(moment0):
        rhs = lambda s, y: [y[1] / rho(s), -load * np.cos(y[0]), np.cos(y[0]), np.sin(y[0])]  # θ, M = ϱθ', x, y
        return solve_ivp(rhs, (0.0, 1.0), [0.0, moment0, 0.0, 0.0], rtol=1e-12, atol=1e-12).y[:, -1]

    moment0 = brentq(lambda m0: shoot(m0)[1], 0.0, 2 * load)
    theta, _, x_tip, y_tip = shoot(moment0)
    assert theta > 0.5
    sol = _solve(_rod({"start": {"position": [0.0, 0.0], "tangent": [1.0, 0.0]}, "end": {"position": [x_tip, y_tip]}},
                      {"profile": "sinusoid", "amplitude": 0.3, "offset": 1.0, "wavenumber": 4.0}))
    a = np.asarray(sol.multipliers["a"])
    assert np.linalg.norm(-a - [0.0, load]) < 1e-8 * load                # measured 8e-11
    assert abs(sol.multipliers["c"] - moment0) < 1e-8 * load            # the clamp moment ϱκ(0) = P·x_tip
    assert abs(np.arctan2(sol.tangent[-1][1], sol.tangent[-1][0]) - theta) < 1e-8
    tip, clamp = sol.reactions["end"], sol.reactions["start"]           # the load at the tip, the clamp's reaction
    assert np.linalg.norm(np.subtract(tip["force"], [0.0, load])) < 1e-8 * load and abs(tip["moment"]) < 1e-8 * load
    assert np.linalg.norm(np.add(clamp["force"], [0.0, load])) < 1e-8 * load
    assert abs(clamp["moment"] + load * x_tip) < 1e-8 * load           # the clamp holds the moment −P·x_tip


def test_the_figure_eight_ring_carries_the_elastica_force_through_every_section():
    """A closed ring has no support: −a is the force each part exerts on the other across every section, and
    statics of the section gives ϱκ(s) = c − ⟨Ja, γ(s)⟩ on the samples. The figure-eight (ϱ ≡ 1, L = 2π) is one
    period of the elastica with m = 0.8261147659849704 (NOTES.md): |a| = ϱ(4K/L)², and its inflection points,
    where the moment vanishes, lie on the line of action of a."""
    sol = oe.solve(problem("figure_eight"))
    assert sol.status == "solved", sol.message
    a, c = np.asarray(sol.multipliers["a"]), sol.multipliers["c"]
    force = (4 * ellipk(0.8261147659849704) / sol.length) ** 2
    assert abs(np.linalg.norm(a) - force) < 1e-9 * force
    position = np.asarray(sol.position)
    moment = np.asarray(sol.stiffness) * np.asarray(sol.curvature)
    assert np.max(np.abs(moment - (c + position[:, 0] * a[1] - position[:, 1] * a[0]))) < 1e-9 * np.max(np.abs(moment))
    inflections = np.asarray(sol.connections["inflection_points"]["position"])
    assert len(inflections) == 2
    assert np.max(np.abs(c + inflections[:, 0] * a[1] - inflections[:, 1] * a[0])) < 1e-8 * force * sol.length


def test_reactions_are_kept_by_the_json_and_absent_where_there_are_no_supports(tmp_path):
    """`reactions` goes through the JSON file unchanged; a closed ring has none; a file of an earlier version
    (without the field) reads None; a constant that is not finite (null) gives none rather than a number."""
    from ocp_elastica.reactions import end_reactions

    sol = oe.solve(problem("sinusoid_open_pinned_clamped"))
    assert oe.Solution.load(sol.save(tmp_path / "s.json")).reactions == sol.reactions
    data = sol.to_dict()
    del data["reactions"]
    assert oe.Solution.from_dict(data).reactions is None
    assert oe.solve(problem("paper_planar_3fold_k1")).reactions is None
    assert end_reactions(2, False, {"a": [1.0, None], "c": 0.0}, [0.0, 0.0], [1.0, 0.0]) is None
    assert end_reactions(3, False, {"a": [0.0] * 3, "b": [0.0, 0.0, float("nan")]}, [0.0] * 3, [1.0] * 3) is None
    assert end_reactions(2, False, {"a": [1.0, 2.0], "c": 3.0}, [0.0, 0.0], [1.0, 0.5]) == {
        "start": {"force": [1.0, 2.0], "moment": -3.0}, "end": {"force": [-1.0, -2.0], "moment": 3.0 + 2.0 - 0.5}}


def test_a_rod_held_straight_at_its_length_reports_no_force_its_buckled_neighbour_eulers():
    """README: the straight segment's force is statically indeterminate; the solver reports a = 0 (one of the
    forces that hold it), while the gap 1e-7·L shorter is the buckled rod carrying Euler's π²ϱ/L² (to 1e-6, the
    elliptic correction being 1e-7): an engineer must not read the taut rod's 0 as the limit of the loaded one."""
    def pinned(gap):
        return _solve(_rod({"start": {"position": [0.0, 0.0]}, "end": {"position": [gap, 0.0]}},
                           {"profile": "constant", "value": 1.0}))

    straight, buckled = pinned(1.0), pinned(1.0 - 1e-7)
    assert np.linalg.norm(straight.multipliers["a"]) < 1e-9 and straight.energy < 1e-12
    assert abs(buckled.multipliers["a"][0] / np.pi ** 2 - 1) < 1e-6


@pytest.mark.parametrize("dimension", [2, 3])
def test_reaction_moments_are_the_bending_moments_at_the_ends_of_a_rod_away_from_the_origin(dimension):
    """`reactions` moments at the supports of a bump strip started at (5, 7[, 1]) (c, b are moments about the
    origin, not about the start): 2-D −ϱκ(0) and ϱκ(L) from the samples' curvature (to 1e-9 of the moment);
    3-D −m(0) and m(L), m = ϱT×T' + μT with T' from a cubic spline through the sampled tangents (its end
    derivative one-sided: 1e-4 of the moment; measured 4e-6)."""
    if dimension == 2:
        ends = {"start": {"position": [5.0, 7.0], "tangent": [0.0, 1.0]},
                "end": {"position": [5.1, 7.6], "tangent": [0.0, 1.0]}}
    else:
        ends = {"start": {"position": [5.0, 7.0, 1.0], "tangent": [0.0, 1.0, 0.0]},
                "end": {"position": [5.1, 7.6, 1.2], "tangent": [0.0, 0.0, 1.0]}}
    sol = _solve(_rod(ends, BUMP, dimension=dimension))
    rho = np.asarray(sol.stiffness)
    if dimension == 2:
        moment = rho * np.asarray(sol.curvature)
        tolerance = 1e-9
    else:
        s, tangent = np.asarray(sol.s), np.asarray(sol.tangent)
        moment = (rho[:, None] * np.cross(tangent, CubicSpline(s, tangent).derivative()(s))
                  + sol.multipliers["mu"] * tangent)
        tolerance = 1e-4
    scale = np.max(np.abs(moment))
    assert np.max(np.abs(np.add(sol.reactions["start"]["moment"], moment[0]))) < tolerance * scale
    assert np.max(np.abs(np.subtract(sol.reactions["end"]["moment"], moment[-1]))) < tolerance * scale


def test_a_nearly_straight_rods_energy_estimate_says_what_it_is_relative_to(tmp_path, capsys):
    """The energy estimate is |δB| / max(|B|, ϱ_ref/L) (README, Accuracy). A rod buckled by a gap 1e-5·L short of
    straight has B·L/ϱ ≈ π²·1e-5/2, so that figure is 1e4 smaller than the energy's own relative error: the message
    and the summary said "(relative)" (6.46e-09 against a true 6.5e-05 on 4 × 2 intervals). They now give the
    floor and the error relative to B, which is checked against the elliptic-integral energy (within a factor 2:
    the estimate of an unrefined 4-interval mesh)."""
    from ocp_elastica.cli import main

    gap = 0.99999
    data = _rod({"start": {"position": [0.0, 0.0]}, "end": {"position": [gap, 0.0]}},
                {"profile": "constant", "value": 1.0}, solver={"intervals": 4, "degree": 2, "tol": 1e-2})
    sol = _solve(data)
    m = _parameter(gap)
    exact = 8 * ellipk(m) * (ellipe(m) - (1 - m) * ellipk(m))
    found = re.search(r"energy ([0-9.e+-]+) of ϱ_ref/L \(([0-9.e+-]+) of B\)", sol.message)
    assert found, sol.message
    floor_figure, of_energy = (float(g) for g in found.groups())
    true_relative = abs(sol.energy - exact) / exact
    assert 0.5 < of_energy / true_relative < 2
    assert abs(floor_figure - sol.error_estimate["energy"]) <= 0.01 * floor_figure
    path = tmp_path / "near.toml"
    path.write_text('[curve]\ndimension = 2\nclosed = false\nlength = 1.0\n[stiffness]\nprofile = "constant"\n'
                    f'value = 1.0\n[ends]\nstart = {{ position = [0.0, 0.0] }}\nend = {{ position = [{gap}, 0.0] }}\n'
                    '[solver]\nintervals = 4\ndegree = 2\ntol = 1e-2\n', encoding="utf-8")
    assert main(["solve", str(path), "-o", str(tmp_path / "o"), "--no-plot"]) == 0
    line = next(l for l in capsys.readouterr().out.splitlines() if l.lstrip().startswith("error estimate"))
    assert f"of ϱ_ref/L ({of_energy:.1e} of B)" in line and "(relative)" not in line, line
