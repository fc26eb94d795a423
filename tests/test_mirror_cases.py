"""Mirror cases of the documented conventions, checked against closed forms (NOTES.md) and the mirrored solution."""

import numpy as np
import pytest

import ocp_elastica as oe
from ocp_elastica import refinement
from conftest import constant_moment_exact, problem


def test_replace_turning_number_moves_the_default_circle_guess():
    """The circle guess's default turns are the turning number (README, [initial]); a replace of the turning
    number must move them as loading the edited file does, else replace(curve__turning_number=-1) starts from
    a counter-clockwise circle and stops at another stationary curve (B = 5.36 instead of 1.17 here)."""
    base = problem("paper_planar_3fold_k1")
    clockwise = base.replace(curve__turning_number=-1)
    assert clockwise.initial["turns"] == -1
    c, energy = constant_moment_exact(3, 1)
    sol = oe.solve(clockwise)
    assert sol.status == "solved" and sol.turning_number == -1
    assert abs(sol.energy - energy) < 1e-9 * energy          # the mirror image: same energy, c → −c
    assert abs(sol.multipliers["c"] + c) < 1e-9 and np.linalg.norm(sol.multipliers["a"]) < 1e-9
    assert np.all(np.asarray(sol.curvature) < 0)             # clockwise: κ < 0 throughout (ϱκ = c < 0)
    assert base.replace(initial__turns=2).replace(curve__turning_number=-1).initial["turns"] == 2  # given: kept
    zero = base.replace(curve__turning_number=0)              # as a file with turning_number = 0: figure-eight
    assert zero.initial["shape"] == "figure_eight" and "turns" not in zero.initial
    back = zero.replace(curve__turning_number=1)
    assert back.initial["shape"] == "circle" and back.initial["turns"] == 1


def _moved(p: oe.Problem, matrix: np.ndarray, shift: np.ndarray) -> oe.Problem:
    """The problem moved by x ↦ Mx + p: end positions, tangents and normals (a reflection's holonomy: 2π − h)."""
    changes = {}
    for end in ("start", "end"):
        for key in ("position", "tangent", "normal"):
            value = p.ends[end].get(key)
            if value is not None:
                changes[f"ends__{end}__{key}"] = (matrix @ np.asarray(value, float)
                                                  + (shift if key == "position" else 0.0)).tolist()
    if p.curve.get("holonomy") is not None and np.linalg.det(matrix) < 0:
        changes["curve__holonomy"] = 2 * np.pi - p.curve["holonomy"]
    return p.replace(**changes)


def test_planar_rigid_motion_reflection_and_reversal_transform_the_constants_as_documented():
    """README Conventions: x ↦ Rx + p gives a ↦ Ra, c ↦ c + ⟨JRa, p⟩, κ and Λ unchanged; a reflection S gives
    κ ↦ −κ, a ↦ Sa, c ↦ −c, ends_turning ↦ −ends_turning; the reversed curve κ(s) ↦ −κ(L − s), a ↦ −a, c ↦ −c,
    Λ(s) ↦ Λ(L − s). Tolerances: 1e-9 of each quantity's scale; the solves agree to 1e-11 (measured)."""
    base = problem("clamped_gaussian_bump")
    ref = oe.solve(base)
    angle, shift = 0.7, np.array([2.0, -1.0])
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    J = np.array([[0.0, -1.0], [1.0, 0.0]])
    a = np.asarray(ref.multipliers["a"])
    scale_a, scale_c = np.linalg.norm(a), abs(ref.multipliers["c"]) + np.linalg.norm(a)
    moved = oe.solve(_moved(base, rot, shift))
    assert moved.status == "solved"
    assert np.abs(np.asarray(moved.position) - (np.asarray(ref.position) @ rot.T + shift)).max() < 1e-9
    assert np.abs(np.asarray(moved.multipliers["a"]) - rot @ a).max() < 1e-9 * scale_a
    assert abs(moved.multipliers["c"] - (ref.multipliers["c"] + (J @ rot @ a) @ shift)) < 1e-9 * scale_c * 3
    assert np.abs(np.asarray(moved.curvature) - np.asarray(ref.curvature)).max() < 1e-9 * np.abs(ref.curvature).max()
    flip = np.diag([1.0, -1.0])
    turned = problem("clamped_gaussian_bump", ends__end__tangent=[0.0, 1.0], ends__end__position=[0.5, 0.3])
    up = oe.solve(turned)
    down = oe.solve(_moved(turned, flip, np.zeros(2)))
    assert up.status == down.status == "solved" and abs(up.ends_turning - 0.25) < 1e-12
    assert down.ends_turning == -up.ends_turning
    assert abs(down.energy - up.energy) < 1e-10 * up.energy
    assert np.abs(np.asarray(down.curvature) + np.asarray(up.curvature)).max() < 1e-9 * np.abs(up.curvature).max()
    assert np.abs(np.asarray(down.multipliers["a"]) - flip @ up.multipliers["a"]).max() < 1e-9 * np.linalg.norm(
        up.multipliers["a"])
    assert abs(down.multipliers["c"] + up.multipliers["c"]) < 1e-9 * abs(up.multipliers["c"])
    forward = problem("sinusoid_open_pinned_clamped")
    backward = forward.replace(stiffness__phase=np.pi, ends__start={"position": [1.2, 0.0]},
                               ends__end={"position": [0.0, 0.0], "tangent": [0.0, -1.0]})  # ϱ(L − s)
    f, b = oe.solve(forward), oe.solve(backward)
    assert f.status == b.status == "solved" and abs(b.energy - f.energy) < 1e-10 * f.energy
    assert np.abs(np.asarray(b.position) - np.asarray(f.position)[::-1]).max() < 1e-9
    assert np.abs(np.asarray(b.curvature) + np.asarray(f.curvature)[::-1]).max() < 1e-9 * np.abs(f.curvature).max()
    assert np.abs(np.asarray(b.multipliers["a"]) + f.multipliers["a"]).max() < 1e-9 * np.linalg.norm(f.multipliers["a"])
    assert abs(b.multipliers["c"] + f.multipliers["c"]) < 1e-9 * np.linalg.norm(f.multipliers["a"])
    lam = np.asarray(f.multipliers["Lambda"])
    assert np.abs(np.asarray(b.multipliers["Lambda"]) - lam[::-1]).max() < 1e-9 * np.abs(lam).max()


def test_spatial_rigid_motion_and_reflection_transform_the_constants_as_documented():
    """README Conventions, 3-D: x ↦ Rx + p gives a ↦ Ra, b ↦ Rb − Ra×p, μ, Λ, |κ| unchanged; a reflection S gives
    a ↦ Sa, b ↦ −Sb, μ ↦ −μ and the holonomy h ↦ 2π − h (end normals given, twist free: the achieved one)."""
    rot = np.array([[0.36, 0.48, -0.8], [-0.8, 0.6, 0.0], [0.48, 0.64, 0.6]])  # a rotation (orthogonal, det 1)
    shift = np.array([1.0, 2.0, -0.5])
    base = problem("rod3d_clamped_clamped")
    ref = oe.solve(base)
    a, b = np.asarray(ref.multipliers["a"]), np.asarray(ref.multipliers["b"])
    scale = np.linalg.norm(a) + np.linalg.norm(b)
    moved = oe.solve(_moved(base, rot, shift))
    assert moved.status == "solved"
    assert np.abs(np.asarray(moved.position) - (np.asarray(ref.position) @ rot.T + shift)).max() < 1e-9
    assert np.abs(np.asarray(moved.multipliers["a"]) - rot @ a).max() < 1e-9 * scale
    assert np.abs(np.asarray(moved.multipliers["b"]) - (rot @ b - np.cross(rot @ a, shift))).max() < 1e-9 * scale * 3
    kappa = np.linalg.norm(ref.curvature, axis=1)
    assert np.abs(np.linalg.norm(moved.curvature, axis=1) - kappa).max() < 1e-9 * kappa.max()
    data = problem("rod3d_twisted_ends").to_dict()
    del data["curve"]["holonomy"]  # end normals, free twist: the holonomy is the achieved one
    data["ends"]["end"] = {"position": [0.5, 0.2, 0.1], "tangent": [0.0, 1.0, 0.0], "normal": [0.0, 0.0, 1.0]}
    framed = oe.problem_from_dict(data)
    flip = np.diag([1.0, -1.0, 1.0])
    right, left = oe.solve(framed), oe.solve(_moved(framed, flip, np.zeros(3)))
    assert right.status == left.status == "solved" and abs(right.holonomy - 3.9398013610) < 1e-8
    assert abs(left.holonomy - (2 * np.pi - right.holonomy)) < 1e-9
    a, b = np.asarray(right.multipliers["a"]), np.asarray(right.multipliers["b"])
    scale = np.linalg.norm(a) + np.linalg.norm(b)
    assert np.abs(np.asarray(left.multipliers["a"]) - flip @ a).max() < 1e-9 * scale
    assert np.abs(np.asarray(left.multipliers["b"]) + flip @ b).max() < 1e-9 * scale
    assert abs(left.multipliers["mu"] + right.multipliers["mu"]) < 1e-9 * scale
    assert np.abs(np.asarray(left.position) - np.asarray(right.position) @ flip).max() < 1e-9


@pytest.mark.parametrize("fallback", [False, True])
def test_a_problem_far_from_the_origin_is_estimated_and_certified_as_near_it(monkeypatch, fallback):
    """Moved by p = 100·L per axis, `clamped_gaussian_bump` and `rod3d_clamped_clamped` are the same problems: the
    constants that depend on the origin (2-D c ↦ c + ⟨Ja, p⟩, 3-D b ↦ b − a×p) carry the error of a times |p|,
    so their error estimate is taken referred to the start point (README Accuracy). Measured against it as such,
    c's estimate was 2e-7·ϱ_ref/L and b's 1.7e-7: the refinement ran to 229 and 226 intervals and stopped
    `not_converged` at a "rounding floor". Now both stay on 64 intervals, solved, their constants estimated to
    ≤ 1e-9 (measured 6e-11, 9e-11; the a estimates 5e-10, 3e-10: the coordinates' rounding, 100× the unmoved).
    The same with the halved-mesh fallback estimate (the difference of two solves, each referred to its start)."""
    if fallback:
        monkeypatch.setattr(refinement, "single_mesh", lambda solver, sol: None)
    turned = {"ends__end__tangent": [0.0, 1.0], "ends__end__position": [0.5, 0.3]}  # no mirror-image twin
    for name, dim, changes in (("clamped_gaussian_bump", 2, turned), ("rod3d_clamped_clamped", 3, {})):
        base = problem(name, **changes)
        shift = np.full(dim, 100.0)
        ref, far = oe.solve(base), oe.solve(_moved(base, np.eye(dim), shift))
        assert ref.status == far.status == "solved", far.message
        assert far.mesh["intervals"] == ref.mesh["intervals"] == 64
        key = "c" if dim == 2 else "b"
        assert far.error_estimate[key] <= 1e-9 and ref.error_estimate[key] <= 1e-9
        assert abs(far.energy - ref.energy) <= 1e-9 * ref.energy
        assert np.abs(np.asarray(far.position) - (np.asarray(ref.position) + shift)).max() < 1e-9
        a = np.asarray(ref.multipliers["a"])
        if dim == 2:
            moved = ref.multipliers["c"] + a[0] * shift[1] - a[1] * shift[0]
        else:
            moved = np.asarray(ref.multipliers["b"]) - np.cross(a, shift)
        # the moved constant is as accurate as a·|p|: a's error (≤ 1e-9·ϱ_ref/L², L = 1) times |p| ≤ 174
        assert np.abs(np.asarray(far.multipliers[key]) - moved).max() < 1e-9 * np.linalg.norm(a) * 174


def test_the_arc_guess_of_a_moved_problem_is_the_moved_guess():
    """The strip of `bump_strip` (end raised by 0.5, tangents e₁) has two equally bent arc guesses, mirror images
    under the half turn about the chord's midpoint (q = ±0.835 on sin 2πσ; ∫θ'² = 19.7353491475675 for both). The
    tie was broken by the unrounded (p, q): moved by (5, 7), the chord end − start = (0.5999999999999996, 0.5)
    picked the other one, and the solve stopped at another minimum (B = 10.4331 instead of 11.2995). Now the
    moved guess, the solve and its energy are the unmoved ones moved."""
    from conftest import bump_strip
    from ocp_elastica.guesses import planar_guess
    from ocp_elastica.stiffness import make_profile

    base = bump_strip(0.5)
    shift = np.array([5.0, 7.0])
    far = _moved(base, np.eye(2), shift)
    near_guess, far_guess = (planar_guess(p, make_profile(p.stiffness, p.closed)) for p in (base, far))
    assert np.abs(far_guess.theta - near_guess.theta).max() < 1e-9
    ref, moved = oe.solve(base), oe.solve(far)
    assert ref.status == moved.status == "solved"
    assert abs(moved.energy - ref.energy) < 1e-10 * ref.energy and abs(ref.energy - 11.2995184) < 1e-6
    assert np.abs(np.asarray(moved.position) - (np.asarray(ref.position) + shift)).max() < 1e-9


def _ratio_close(new, old, factor: float, rtol: float) -> bool:
    new, old = np.atleast_1d(np.asarray(new, float)), np.atleast_1d(np.asarray(old, float))
    return bool(np.abs(new - factor * old).max() <= rtol * factor * np.abs(old).max())


def test_a_similar_problem_scales_every_number_as_documented():
    """README Conventions, similar problems: s ↦ λs (L ↦ λL, ϱ(s) ↦ kϱ(s/λ)) gives γ ↦ λγ, κ ↦ κ/λ, B ↦ kB/λ, a ↦ ka/λ²,
    c, b, μ ↦ k(c, b, μ)/λ, Λ ↦ kΛ/λ², eigenvalues ↦ k/λ times; turning number, holonomy, index, every relative error
    estimate and residual unchanged (NOTES.md, Scaling). λ = 3, k = 5 on `closed_table_stiffness` (a table: its knots
    scale), λ = 2, k = 3 on a closed 3-D loop of sinusoidal ϱ with holonomy 0.8. Measured: the constants and
    eigenvalues to 1e-12 relative, the estimates to 2e-3 where they are above 1e-10 (below, they measure where Ipopt
    stopped under its 1e-12, not the discretisation: the loop's a 2.0e-11 and 4.4e-11, its tangent 1.4e-12 and
    2.9e-12; 6.6e-12 and 6.4e-12, 3.6e-13 and 4.9e-13 before the collocation slopes came from the node values'
    changes, and either half of that change alone gives other numbers of the same size)."""
    table = problem("closed_table_stiffness", solver__stability=True)
    d = table.to_dict()
    lam, k = 3.0, 5.0
    d["curve"]["length"] = lam * d["curve"]["length"]
    d["stiffness"]["s"] = [lam * x for x in d["stiffness"]["s"]]
    d["stiffness"]["values"] = [k * v for v in d["stiffness"]["values"]]
    loop = problem("closed3d_gaussian_bumps", solver__stability=True,
                   stiffness={"profile": "sinusoid", "amplitude": 0.5, "offset": 1.5, "phase": 0.3})
    e = loop.to_dict()
    e["curve"]["length"] = 2 * e["curve"]["length"]
    e["stiffness"].update(amplitude=1.5, offset=4.5, wavenumber=0.5)  # 3·ϱ(s/2)
    for base, scaled, lam, k in ((table, oe.problem_from_dict(d), 3.0, 5.0), (loop, oe.problem_from_dict(e), 2.0, 3.0)):
        one, two = oe.solve(base), oe.solve(scaled)
        assert one.status == two.status == "solved"
        assert abs(two.energy - k / lam * one.energy) < 1e-12 * k / lam * one.energy
        assert np.abs(np.asarray(two.position) - lam * np.asarray(one.position)).max() < 1e-9 * lam
        assert _ratio_close(two.curvature, one.curvature, 1 / lam, 1e-9)
        assert _ratio_close(two.multipliers["a"], one.multipliers["a"], k / lam ** 2, 1e-9)
        assert _ratio_close(two.multipliers["Lambda"], one.multipliers["Lambda"], k / lam ** 2, 1e-9)
        for key in ("b", "c", "mu"):
            if one.multipliers.get(key) is not None:
                assert _ratio_close(two.multipliers[key], one.multipliers[key], k / lam, 1e-9), key
        assert two.turning_number == one.turning_number
        assert (two.holonomy is None) == (one.holonomy is None)
        if one.holonomy is not None:
            assert abs(two.holonomy - one.holonomy) < 1e-9
        s1, s2 = one.stability, two.stability
        assert s1["index"] == s2["index"] == 0 and s1["stable"] is s2["stable"] is True
        assert _ratio_close(s2["eigenvalues"], s1["eigenvalues"], k / lam, 1e-9)
        assert _ratio_close(s2["mesh_check"]["eigenvalues"], s1["mesh_check"]["eigenvalues"], k / lam, 1e-9)
        for key, value in one.error_estimate.items():  # relative measures: the same numbers above rounding
            assert abs(two.error_estimate[key] - value) <= 0.05 * value + 1e-10, key  # below: Ipopt's stop
        assert two.mesh["intervals"] == one.mesh["intervals"]


def test_a_closed_loop_started_elsewhere_and_a_reversed_rod_keep_their_invariants():
    """A closed 3-D loop of sinusoidal ϱ = 0.5 sin(s + φ) + 1.5 (holonomy 0.8) started 1.1 and 2.5 further along (φ
    shifted: the same curve, moved rigidly by the gauge γ(0) = 0, T(0) = e₁): B, the holonomy, μ, |a|, ⟨a, b⟩, the
    index and the eigenvalues are the same (measured to 1e-13 relative; 1e-8 asked, the mesh check's 3e-9). The
    reversed `rod3d_clamped_clamped` (ϱ(L − s), ends swapped, tangents negated), README Conventions 3-D: a ↦ −a,
    b ↦ −b, μ and the holonomy unchanged, Λ(s) ↦ Λ(L − s), the same eigenvalues (measured 1e-12)."""
    loop = problem("closed3d_gaussian_bumps", solver__stability=True,
                   stiffness={"profile": "sinusoid", "amplitude": 0.5, "offset": 1.5, "phase": 0.3})
    shifts = (0.0, 1.1, 2.5)
    sols = [oe.solve(loop.replace(stiffness__phase=0.3 + shift)) for shift in shifts]
    ref = sols[0]
    a0, b0 = np.asarray(ref.multipliers["a"]), np.asarray(ref.multipliers["b"])
    for shift, sol in zip(shifts[1:], sols[1:]):
        a, b = np.asarray(sol.multipliers["a"]), np.asarray(sol.multipliers["b"])
        assert sol.status == "solved" and abs(sol.energy - ref.energy) < 1e-10 * ref.energy
        assert abs(sol.holonomy - ref.holonomy) < 1e-9 and abs(sol.multipliers["mu"] - ref.multipliers["mu"]) < 1e-8
        assert abs(np.linalg.norm(a) - np.linalg.norm(a0)) < 1e-8 and abs(a @ b - a0 @ b0) < 1e-8
        # the same curve started further along: |T'| at s is the reference's at s + shift (re-evaluated there)
        L = sol.length
        along = np.linalg.norm(ref.evaluate((np.asarray(sol.s) + shift) % L)["curvature"], axis=1)
        assert np.abs(np.linalg.norm(sol.curvature, axis=1) - along).max() < 1e-8 * along.max()
        assert sol.stability["index"] == 0
        assert np.allclose(sol.stability["eigenvalues"], ref.stability["eigenvalues"], rtol=1e-8)
    rod = problem("rod3d_clamped_clamped", solver__stability=True)  # ϱ = 0.4 sin(5s + 0.5) + 1, L = 1
    back = rod.replace(stiffness__phase=np.pi - 5.5, ends__start={"position": [0.3, 0.4, 0.2], "tangent": [0, 0, -1.0]},
                       ends__end={"position": [0.0, 0.0, 0.0], "tangent": [-1.0, 0.0, 0.0]})
    f, b = oe.solve(rod), oe.solve(back)
    assert f.status == b.status == "solved" and abs(b.energy - f.energy) < 1e-10 * f.energy
    scale = np.linalg.norm(f.multipliers["a"]) + np.linalg.norm(f.multipliers["b"])
    assert np.abs(np.asarray(b.multipliers["a"]) + f.multipliers["a"]).max() < 1e-9 * scale
    assert np.abs(np.asarray(b.multipliers["b"]) + f.multipliers["b"]).max() < 1e-9 * scale
    assert abs(b.multipliers["mu"] - f.multipliers["mu"]) < 1e-9 * scale
    lam = np.asarray(f.multipliers["Lambda"])
    assert np.abs(np.asarray(b.multipliers["Lambda"]) - lam[::-1]).max() < 1e-9 * np.abs(lam).max()
    assert np.abs(np.asarray(b.position) - np.asarray(f.position)[::-1]).max() < 1e-9
    assert np.allclose(b.stability["eigenvalues"], f.stability["eigenvalues"], rtol=1e-8)


def test_a_reversed_clamped_strip_negates_its_end_turning_and_mirrors_its_inflection_points():
    """README Conventions, reversal in 2-D: `ends_turning` ↦ −`ends_turning`, inflection points s ↦ L − s (the same
    points of the plane), the pendulum's q kept and φ ↦ φ + π (a ↦ −a). The bump strip turned up (end tangent e₂):
    0.25 ↦ −0.25, inflections 0.1687, 0.8666 ↦ 0.1334, 0.8313 (measured: to 1e-12)."""
    turned = problem("clamped_gaussian_bump", ends__end__tangent=[0.0, 1.0], ends__end__position=[0.5, 0.3])
    back = turned.replace(ends__start={"position": [0.5, 0.3], "tangent": [0.0, -1.0]},
                          ends__end={"position": [0.0, 0.0], "tangent": [-1.0, 0.0]})  # ϱ symmetric about L/2
    f, b = oe.solve(turned), oe.solve(back)
    assert f.status == b.status == "solved" and abs(b.energy - f.energy) < 1e-10 * f.energy
    assert f.ends_turning == 0.25 and b.ends_turning == -0.25
    fi, bi = f.connections["inflection_points"], b.connections["inflection_points"]
    assert len(fi["s"]) == len(bi["s"]) == 2
    assert np.allclose(sorted(f.length - np.asarray(fi["s"])), sorted(bi["s"]), atol=1e-9)
    assert np.allclose(np.asarray(fi["position"])[::-1], bi["position"], atol=1e-9)
    fp, bp = f.connections["pendulum"], b.connections["pendulum"]
    assert abs(bp["q"] - fp["q"]) < 1e-9 * fp["q"]
    assert abs(np.angle(np.exp(1j * (bp["phi"] - fp["phi"] - np.pi)))) < 1e-9
