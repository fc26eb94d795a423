"""Exports read back with independent readers: csv, numpy, xml.etree (SVG, VTP) and trimesh (OBJ)."""

import csv
import dataclasses
import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import ocp_elastica as oe
from conftest import problem
from ocp_elastica.cli import main
from ocp_elastica.export import (FORMATS, ExportError, columns, hermite, parallel_frame, render, tube_mesh)

trimesh = pytest.importorskip("trimesh")

SVG = "{http://www.w3.org/2000/svg}"
CASES = {  # one solution of each kind: (dimension, closed)
    "planar_closed": "paper_planar_3fold_k1",  # ϱ = sin(s + ξ) + 1.5
    "planar_open": "sinusoid_open_pinned_clamped",
    "space_closed": "closed3d_gaussian_bumps",  # holonomy 0.8, two stiffness bumps
    "space_open": "rod3d_clamped_clamped",
}


@pytest.fixture(scope="module")
def loaded(tmp_path_factory):
    """Each case solved (draft accuracy), saved as JSON and loaded back, as the export command sees it."""
    folder = tmp_path_factory.mktemp("solutions")
    out = {}
    for key, name in CASES.items():
        sol = oe.solve(problem(name, solver__accuracy="draft"))
        assert sol.status == "solved", sol.message
        out[key] = oe.Solution.load(sol.save(folder / f"{name}.json"))
    return out


def arrays(sol):
    return {"s": np.asarray(sol.s), "position": np.asarray(sol.position), "tangent": np.asarray(sol.tangent),
            "curvature": np.asarray(sol.curvature), "stiffness": np.asarray(sol.stiffness),
            "Lambda": np.asarray(sol.multipliers["Lambda"])}


def test_an_unknown_option_of_the_api_is_an_export_error_naming_it(loaded, tmp_path):
    # it was a TypeError about the internal render() ("got an unexpected keyword argument 'radus'")
    sol = loaded["planar_closed"]
    with pytest.raises(oe.ExportError, match=r"unknown export option 'radus'; did you mean 'radius'\?"):
        oe.export(sol, tmp_path / "tube.obj", radus=0.1)
    assert not (tmp_path / "tube.obj").exists()


# ---------------------------------------------------------------------------------------------- CSV, NPZ, VTP
@pytest.mark.parametrize("case", CASES)
def test_csv_round_trip(loaded, case, tmp_path):
    sol = loaded[case]
    path = oe.export(sol, tmp_path / "deep" / "folder" / "curve.csv")  # parent folders created
    lines = path.read_text(encoding="utf-8").splitlines()
    header = [line for line in lines if line.startswith("#")]
    assert any("units" in line for line in header) and any("conventions" in line for line in header)
    assert any("status solved" in line for line in header)
    rows = list(csv.reader(line for line in lines if not line.startswith("#")))
    assert rows[0] == columns(sol.dimension)
    table = np.array(rows[1:], dtype=float)
    x = arrays(sol)
    d = sol.dimension
    expected = np.column_stack([x["s"], x["position"], x["tangent"], x["curvature"], x["stiffness"], x["Lambda"]])
    assert table.shape == (len(sol.s), 1 + 2 * d + (1 if d == 2 else 2) + 2)
    assert np.array_equal(table, expected)  # printed with repr: exact


def test_csv_curvature_columns_are_what_their_names_say(loaded, tmp_path):
    """3-D: κ₁ = −⟨T', U⟩ and κ₂ = −⟨T', T×U⟩ in the parallel frame, which a closed curve starts at U(0) = e₂
    (the closed gauge); at s = 0, against T'(0) of the solution's own polynomials (Solution.evaluate). 2-D: the
    signed κ with T' = κJT."""
    for case, e2 in (("space_closed", np.array([0.0, 1.0, 0.0])), ("planar_closed", None)):
        sol = loaded[case]
        text = oe.export(sol, tmp_path / f"{case}.csv").read_text(encoding="utf-8")
        first = next(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))
        at = sol.evaluate([0.0])
        t, dt = at["tangent"][0], at["curvature"][0]
        if e2 is None:
            assert float(first["kappa"]) == pytest.approx(float(dt), abs=1e-9 * abs(float(dt)) + 1e-12)
            continue
        assert float(first["kappa1"]) == pytest.approx(-dt @ e2, abs=1e-9)
        assert float(first["kappa2"]) == pytest.approx(-dt @ np.cross(t, e2), abs=1e-9)


@pytest.mark.parametrize("case", ["planar_closed", "space_closed"])
def test_npz_holds_the_whole_solution(loaded, case, tmp_path):
    sol = loaded[case]
    path = oe.export(sol, tmp_path / "curve.npz")
    with np.load(path, allow_pickle=False) as data:
        for key, value in arrays(sol).items():
            assert np.array_equal(data[key], value), key
        meta = json.loads(str(data["metadata"]))
    assert meta["energy"] == sol.energy and meta["multipliers"]["a"] == sol.multipliers["a"]
    assert meta["problem"] == sol.problem
    assert oe.read_npz(path).to_dict() == sol.to_dict()


def test_read_npz_refuses_what_is_no_export_naming_the_file(loaded, tmp_path):
    good = oe.export(loaded["planar_closed"], tmp_path / "curve.npz")
    with np.load(good, allow_pickle=False) as data:
        stored = {key: data[key] for key in data.files}
    cases = {"text.npz": None, "single.npy": None, "no_meta.npz": "metadata", "no_tangent.npz": "tangent",
             "bad_meta.npz": "not json", "list_meta.npz": "[1, 2]"}
    (tmp_path / "text.npz").write_text("s,x,y\n0,1,2\n")
    np.save(tmp_path / "single.npy", np.arange(3.0))
    for name, change in cases.items():
        if name in ("text.npz", "single.npy"):
            continue
        arrays_ = dict(stored)
        if name.startswith("no_"):
            arrays_.pop(change)
        else:
            arrays_["metadata"] = np.array(change)
        np.savez(tmp_path / name, **arrays_)
    reasons = {"text.npz": "not a NumPy archive", "single.npy": "a single NumPy array",
               "no_meta.npz": "missing arrays: metadata", "no_tangent.npz": "missing arrays: tangent",
               "bad_meta.npz": "metadata is not a solution's JSON", "list_meta.npz": "metadata is not a solution's JSON"}
    for name, reason in reasons.items():
        with pytest.raises(ExportError, match=re.escape(reason)) as info:
            oe.read_npz(tmp_path / name)
        assert str(tmp_path / name) in str(info.value) and "ocp-elastica" in str(info.value)
    meta = json.loads(str(stored["metadata"]))
    del meta["energy"]
    np.savez(tmp_path / "no_energy.npz", **{**stored, "metadata": np.array(json.dumps(meta))})
    with pytest.raises(ExportError, match="missing fields: energy"):
        oe.read_npz(tmp_path / "no_energy.npz")


def vtp_arrays(path):
    root = ET.parse(path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "PolyData"
    piece = root.find("PolyData/Piece")

    def values(node):
        kind = float if node.get("type") == "Float64" else int
        flat = np.array([kind(v) for v in node.text.split()])
        k = int(node.get("NumberOfComponents", "1"))
        return flat.reshape(-1, k) if k > 1 else flat

    point_data = {a.get("Name"): values(a) for a in piece.find("PointData")}
    field = {a.get("Name"): values(a) for a in root.find("PolyData/FieldData")}
    lines = {a.get("Name"): values(a) for a in piece.find("Lines")}
    return piece, values(piece.find("Points/DataArray")), point_data, field, lines


@pytest.mark.parametrize("case", CASES)
def test_vtp_round_trip(loaded, case, tmp_path):
    sol = loaded[case]
    piece, points, data, field, lines = vtp_arrays(oe.export(sol, tmp_path / "curve.vtp"))
    n, d = len(sol.s), sol.dimension
    x = arrays(sol)
    assert int(piece.get("NumberOfPoints")) == n and int(piece.get("NumberOfLines")) == 1
    assert points.shape == (n, 3) and np.array_equal(points[:, :d], x["position"])
    assert np.all(points[:, d:] == 0)
    assert np.array_equal(lines["connectivity"], np.arange(n)) and np.array_equal(lines["offsets"], [n])
    assert np.array_equal(data["s"], x["s"]) and np.array_equal(data["tangent"][:, :d], x["tangent"])
    assert np.array_equal(data["curvature"], x["curvature"])
    assert np.array_equal(data["stiffness"], x["stiffness"]) and np.array_equal(data["Lambda"], x["Lambda"])
    assert field["energy"][0] == sol.energy and field["length"][0] == sol.length
    if sol.holonomy is not None:
        assert field["holonomy"][0] == sol.holonomy


def test_vtp_of_a_solution_without_energy_holds_only_numbers_vtk_reads(loaded, tmp_path):
    # a not-converged file whose energy is null was written with energy "nan" in the field data: VTK's ASCII
    # parser reads numbers with a C++ stream, which stops at "nan" (ParaView: "Error reading ascii data"); the
    # field is now left out, like a null holonomy
    sol = dataclasses.replace(loaded["space_closed"], status="not_converged", message="Ipopt gave up", energy=None)
    root = ET.fromstring(render(sol, "vtp"))
    number = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")  # what a C++ stream reads as a double
    for array in root.iter("DataArray"):
        assert all(number.match(token) for token in array.text.split()), array.get("Name")
    field = {a.get("Name"): [float(v) for v in a.text.split()] for a in root.find("PolyData/FieldData")}
    constants = {name: np.ravel(sol.multipliers[name]).tolist() for name in ("a", "b", "mu")}  # qa19: finite here
    assert field == {"length": [sol.length], "holonomy": [sol.holonomy], **constants}
    assert b"NOT_CONVERGED" in render(sol, "vtp")


# ---------------------------------------------------------------------------------------------- OBJ
def load_obj(path):
    mesh = trimesh.load(path, process=False, force="mesh")
    normals = np.array([[float(v) for v in line.split()[1:]] for line in path.read_text().splitlines()
                        if line.startswith("vn ")])
    return mesh, normals


def polygon_area_factor(sides):
    """Area of the regular polygon inscribed in the unit circle."""
    return 0.5 * sides * math.sin(2 * math.pi / sides)


LAWS = {"quartic-root": 0.25, "linear": 1.0, "constant": 0.0}


@pytest.mark.parametrize("case, law", [(case, "quartic-root") for case in CASES]
                         + [("planar_closed", "linear"), ("planar_closed", "constant"), ("space_open", "linear")])
def test_obj_tube_is_a_watertight_solid_with_radii_from_the_stiffness(loaded, case, law, tmp_path):
    sol, power = loaded[case], LAWS[law]
    sides = 12
    mesh, normals = load_obj(oe.export(sol, tmp_path / "tube.obj", radius_law=law, sides=sides))
    n = len(sol.s)
    rings = n - 1 if sol.closed else n
    assert len(mesh.vertices) == rings * sides + (0 if sol.closed else 2)
    assert len(mesh.faces) == 2 * sides * (rings if sol.closed else rings - 1) + (0 if sol.closed else 2 * sides)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.is_volume
    # radii: every ring vertex lies at r = r₀(ϱ/ϱ_max)^p from its curve point, r₀ = the default L/100 here
    pos = np.zeros((n, 3))
    pos[:, :sol.dimension] = sol.position
    rho = np.asarray(sol.stiffness)
    r = 0.01 * sol.length * (rho / rho.max()) ** power
    ring = mesh.vertices[:rings * sides].reshape(rings, sides, 3)
    distance = np.linalg.norm(ring - pos[:rings, None, :], axis=2)
    assert np.allclose(distance, r[:rings, None], rtol=0, atol=1e-9 * sol.length)  # OBJ: 10 digits
    # the rings lie in the normal planes
    tangent = np.zeros((n, 3))
    tangent[:, :sol.dimension] = sol.tangent
    assert np.max(np.abs(np.einsum("ijk,ik->ij", ring - pos[:rings, None, :], tangent[:rings]))) < 1e-9 * sol.length
    # volume of a tube = cross-section area × length (Pappus), here ∫ polygon area ds, trapezoidal in s
    cross = polygon_area_factor(sides) * r ** 2
    expected = np.trapezoid(cross, sol.s)
    assert mesh.volume == pytest.approx(expected, rel=2e-4)
    # outward: every face normal points away from the centreline (caps: along ∓T at the ends), and so do the
    # vertex normals
    tube_faces = 2 * sides * (rings if sol.closed else rings - 1)
    centroids = mesh.triangles_center[:tube_faces]
    ring_of = mesh.faces[:tube_faces].min(axis=1) // sides  # nearest curve sample: among that ring's neighbours
    near = np.clip(ring_of[:, None] + np.arange(-1, 3)[None, :], 0, n - 1)
    gaps = np.linalg.norm(centroids[:, None, :] - pos[near], axis=2)
    away = centroids - pos[near[np.arange(tube_faces), np.argmin(gaps, axis=1)]]
    assert np.all(np.einsum("ij,ij->i", mesh.face_normals[:tube_faces], away[:tube_faces]) > 0)
    if not sol.closed:
        assert np.allclose(mesh.face_normals[tube_faces:tube_faces + sides], -tangent[0], atol=1e-6)
        assert np.allclose(mesh.face_normals[tube_faces + sides:], tangent[-1], atol=1e-6)
    # vertex normals: those of the tube surface, within 3° of the area-weighted mean of the faces around each
    # tube vertex (the cap rims take the mean of the tube's and the cap's normal)
    assert len(normals) == len(mesh.vertices)
    mean = np.zeros_like(normals)
    for corner in range(3):
        np.add.at(mean, mesh.faces[:, corner], mesh.face_normals * mesh.area_faces[:, None])
    mean /= np.linalg.norm(mean, axis=1, keepdims=True)
    inner = slice(0 if sol.closed else sides, rings * sides - (0 if sol.closed else sides))
    assert np.min(np.einsum("ij,ij->i", normals[inner], mean[inner])) > math.cos(math.radians(3))
    assert np.all(np.einsum("ij,ij->i", normals, mean) > 0)


def test_closed_space_curve_tube_takes_out_the_holonomy_without_a_seam(loaded):
    sol = loaded["space_closed"]
    tube = tube_mesh(sol, sides=16)
    # the transported frame fails to close by the holonomy angle: the solver's h, from its own ODE for U
    assert tube.twist % (2 * math.pi) == pytest.approx(sol.holonomy, abs=1e-6)
    # the twist is spread evenly: the edges along the curve are as long at the seam as elsewhere
    rings = len(sol.s) - 1
    ring = tube.vertices.reshape(rings, 16, 3)
    along = np.linalg.norm(np.roll(ring, -1, axis=0) - ring, axis=2)  # ring i → ring i + 1, the last → the first
    h = np.diff(sol.s)[0]
    assert along.max() < 1.5 * h
    assert np.max(along[-1]) / np.median(along) < 1.1


def test_parallel_frame_agrees_with_the_closed_form_on_a_helix():
    # helix of radius R and pitch 2πc: the parallel frame turns against the Frenet frame at the torsion's rate;
    # the double-reflection frame converges at order 4
    R, c = 1.0, 0.4
    w = 1 / math.hypot(R, c)
    errors = []
    for samples in (201, 401, 801):
        s = np.linspace(0.0, 20.0, samples)
        pos = np.column_stack([R * np.cos(w * s), R * np.sin(w * s), c * w * s])
        tan = np.column_stack([-R * w * np.sin(w * s), R * w * np.cos(w * s), np.full_like(s, c * w)])
        normal = np.column_stack([-np.cos(w * s), -np.sin(w * s), np.zeros_like(s)])  # Frenet normal
        binormal = np.cross(tan, normal)
        u = parallel_frame(pos, tan, normal[0])
        tau = c * w ** 2
        exact = np.cos(tau * s)[:, None] * normal - np.sin(tau * s)[:, None] * binormal  # U' = −⟨U, T'⟩T
        errors.append(np.max(np.linalg.norm(u - exact, axis=1)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 3.8) and errors[-1] < 1e-9, (errors, orders)


def test_planar_tube_frame_closes_without_twist(loaded):
    assert tube_mesh(loaded["planar_closed"]).twist == 0.0


def synthetic_circle(radius, stiffness=1.0, samples=201):
    """A circle of the given radius (closed, constant ϱ): exact positions, tangents, curvature."""
    length = 2 * math.pi * radius
    s = np.linspace(0.0, length, samples)
    phi = s / radius
    return oe.Solution(
        status="solved", message="synthetic circle", name="circle", dimension=2, closed=True, length=length,
        s=s.tolist(), position=np.column_stack([radius * np.sin(phi), radius * (1 - np.cos(phi))]).tolist(),
        tangent=np.column_stack([np.cos(phi), np.sin(phi)]).tolist(), curvature=[1 / radius] * samples,
        stiffness=[stiffness] * samples, energy=math.pi * stiffness / radius, turning_number=1, holonomy=None,
        multipliers={"a": [0.0, 0.0], "c": stiffness / radius, "Lambda": [0.5 * stiffness / radius ** 2] * samples},
        residuals={}, certificate={}, solver={}, problem={})


def test_torus_volume_and_radius_limit():
    sol = synthetic_circle(2.0)
    mesh, _ = load_obj_from_bytes(render(sol, "obj", radius=0.5, sides=64))
    # the polyhedral torus: N = 200 planar cross-sections (a 64-gon of area A, centroid at distance R from the
    # axis) joined by planar trapezoids; each wedge has volume sin(2π/N)·∫ρ dA = sin(2π/N)·A·R
    area = polygon_area_factor(64) * 0.5 ** 2
    assert mesh.volume == pytest.approx(200 * math.sin(2 * math.pi / 200) * area * 2.0, rel=1e-9)
    with pytest.raises(ExportError, match="too large.*below 2"):
        render(sol, "obj", radius=2.0)
    assert tube_mesh(sol).r0 == pytest.approx(0.01 * sol.length)  # default L/100, far below the limit 2


def test_the_largest_admissible_radius_quoted_is_admissible():
    # the refusal quoted the folding limit 1/max(shape·|κ|) = 1.23456789 as "use a radius below 1.235" (rounded up),
    # and a radius of 1.2349 below that was refused again, "1/|κ| = 1.235 against r = 1.235"
    sol = synthetic_circle(1.23456789)
    with pytest.raises(ExportError, match="too large") as refused:
        render(sol, "obj", radius=1.3)
    quoted = float(re.search(r"use a radius below ([0-9.e+-]+)$", str(refused.value)).group(1))
    assert quoted <= 1.23456789 and quoted == pytest.approx(1.23456789, rel=1e-3)
    tube = tube_mesh(sol, radius=0.9999 * quoted)  # just below the quoted value: accepted
    assert tube.r0 == pytest.approx(0.9999 * quoted)
    with pytest.raises(ExportError, match=r"1/\|κ\| = 1\.23457 against r = 1\.2349\)"):
        render(sol, "obj", radius=1.2349)  # above the limit: refused, and the comparison shows why


def test_default_radius_shrinks_where_the_curve_bends_tightly():
    sol = synthetic_circle(1.0)
    kappa = np.full(len(sol.s), 1.0)
    kappa[50] = 1000.0  # a kink: curvature radius 1e-3 at one sample
    kinky = dataclasses.replace(sol, curvature=kappa.tolist())
    r0 = tube_mesh(kinky).r0
    assert r0 < 0.5e-3 and r0 > 0.2e-3  # halved from L/100 until below half the limit 1e-3


def load_obj_from_bytes(data):
    import io

    return trimesh.load(io.BytesIO(data), file_type="obj", process=False, force="mesh"), None


def test_units_scale_obj_and_svg_to_millimetres(loaded):
    sol = loaded["planar_open"]
    plain, _ = load_obj_from_bytes(render(sol, "obj"))
    inches, _ = load_obj_from_bytes(render(sol, "obj", units="in"))
    assert np.allclose(inches.vertices, 25.4 * plain.vertices, rtol=1e-9, atol=1e-12)
    root = ET.fromstring(render(sol, "svg", units="cm"))
    width = float(root.get("viewBox").split()[2])
    assert root.get("width") == f"{10 * width:.9g}mm"


# ---------------------------------------------------------------------------------------------- SVG
def bezier_segments(d):
    """(start, control 1, control 2, end) of every cubic segment of an SVG path made of M, C and Z."""
    tokens = re.findall(r"[MCZ]|-?[\d.]+(?:e-?\d+)?", d)
    assert tokens[0] == "M"
    current = np.array([float(tokens[1]), float(tokens[2])])
    segments, i = [], 3
    while i < len(tokens):
        if tokens[i] == "Z":
            i += 1
            continue
        assert tokens[i] == "C"
        q = np.array([float(v) for v in tokens[i + 1:i + 7]]).reshape(3, 2)
        segments.append((current, *q))
        current = q[2]
        i += 7
    return segments


@pytest.mark.parametrize("case", ["planar_closed", "planar_open"])
def test_svg_centreline_at_true_scale_and_strip_width_from_stiffness(loaded, case):
    sol = loaded[case]
    root = ET.fromstring(render(sol, "svg", units="mm", strip_width=0.7))
    vb = [float(v) for v in root.get("viewBox").split()]
    assert root.get("width") == f"{vb[2]:.9g}mm" and root.get("height") == f"{vb[3]:.9g}mm"  # 1 unit = 1 mm
    path = root.find(f".//{SVG}path[@id='centreline']")
    segments = bezier_segments(path.get("d"))
    n = len(sol.s)
    assert len(segments) == n - 1
    ends = np.array([seg[0] for seg in segments] + [segments[-1][3]])
    pos = np.asarray(sol.position)
    # y is flipped (SVG y points down), not mirrored: the drawing is the curve translated
    drawn = np.column_stack([ends[:, 0], -ends[:, 1]])
    offset = drawn[0] - pos[0]
    gap = drawn - offset - pos
    if sol.closed:
        gap[-1] = drawn[-1] - offset - pos[0]  # welded: the path ends exactly at its start
    assert np.max(np.abs(gap)) < 1e-7 * sol.length
    assert (path.get("d").strip().endswith("Z")) == sol.closed
    # strip: length L, half-width w0/2 · ϱ/ϱ_max at every sample
    outline = root.find(f".//{SVG}path[@id='strip-outline']").get("d")
    pts = np.array([[float(a), float(b)] for a, b in re.findall(r"(-?[\d.e-]+) (-?[\d.e-]+)", outline)])
    top, bottom = pts[:n], pts[n:][::-1]
    assert np.allclose(top[:, 0] - top[0, 0], sol.s, atol=1e-7) and np.allclose(bottom[:, 0], top[:, 0])
    rho = np.asarray(sol.stiffness)
    assert np.allclose(bottom[:, 1] - top[:, 1], 0.7 * rho / rho.max(), rtol=1e-7, atol=1e-8)
    marks = root.findall(f".//{SVG}g[@id='strip-marks']/{SVG}line")
    assert len(marks) == 11
    assert float(marks[-1].get("x1")) - float(marks[0].get("x1")) == pytest.approx(sol.length, rel=1e-8)
    assert "status solved" in "".join(root.itertext())


def thinned(sol):
    """Every other sample of ``sol``."""
    keep = slice(None, None, 2)
    return dataclasses.replace(sol, s=sol.s[keep], position=sol.position[keep], tangent=sol.tangent[keep],
                               curvature=sol.curvature[keep], stiffness=sol.stiffness[keep],
                               multipliers={**sol.multipliers, "Lambda": sol.multipliers["Lambda"][keep]})


def bezier_midpoints(sol):
    """Midpoints (t = 1/2) of the centreline's Bézier segments in file coordinates (the first one at γ(0))."""
    root = ET.fromstring(render(sol, "svg"))
    segments = bezier_segments(root.find(f".//{SVG}path[@id='centreline']").get("d"))
    mid = np.array([(p0 + 3 * p1 + 3 * p2 + p3) / 8 for p0, p1, p2, p3 in segments])
    start = np.array(segments[0][0])
    return np.column_stack([mid[:, 0] - start[0], start[1] - mid[:, 1]]) + np.asarray(sol.position[0])


def test_svg_bezier_follows_the_curve_between_samples(loaded):
    # a circle of radius R drawn from every other sample: at the left-out samples (the segments' midpoints) the
    # cubic Hermite curve is off by h⁴·|γ⁗|/384 = h⁴/(384 R³)
    R = 1.5
    full = synthetic_circle(R, samples=161)
    thin = thinned(full)
    h = thin.s[1] - thin.s[0]
    error = np.linalg.norm(bezier_midpoints(thin) - np.asarray(full.position)[1::2], axis=1)
    # to 5 %: the SVG prints 9 digits, ±3e-9 on coordinates of order R, against an error of 1.5e-7
    assert error == pytest.approx(np.full_like(error, h ** 4 / (384 * R ** 3)), rel=0.05)
    # a solution: the path is the curve that hermite() evaluates
    sol = loaded["planar_closed"]
    thin = thinned(sol)
    assert np.allclose(bezier_midpoints(thin), hermite(np.asarray(thin.s), np.asarray(thin.position),
                                                       np.asarray(thin.tangent), np.asarray(sol.s[1::2])),
                       rtol=0, atol=1e-7 * sol.length)


def test_svg_of_a_space_curve_is_refused(loaded):
    with pytest.raises(ExportError, match="planar curves only"):
        render(loaded["space_open"], "svg")


def test_unsolved_solution_says_so_in_every_format(loaded, tmp_path):
    sol = dataclasses.replace(loaded["planar_open"], status="not_converged", message="Ipopt gave up")
    for fmt in FORMATS:
        data = render(sol, fmt)
        if fmt == "npz":
            path = tmp_path / "x.npz"
            path.write_bytes(data)
            assert oe.read_npz(path).status == "not_converged"
        else:
            assert b"NOT_CONVERGED" in data, fmt


# ---------------------------------------------------------------------------------------------- CLI
@pytest.fixture
def solution_file(loaded, tmp_path):
    def write(case, **changes):
        sol = dataclasses.replace(loaded[case], **changes) if changes else loaded[case]
        return sol.save(tmp_path / f"{case}.json")
    return write


@pytest.mark.parametrize("wrong", ["sol.json", Path("sol.json"), {"status": "solved"}])
def test_export_of_what_is_not_a_solution_is_a_type_error_naming_the_loader(tmp_path, wrong):
    # a path given to oe.export raised AttributeError: 'str' object has no attribute 'name'
    for call in (lambda: oe.export(wrong, tmp_path / "a.csv"), lambda: oe.export_all(wrong, [tmp_path / "a.csv"])):
        with pytest.raises(TypeError, match=r"^oe\.export and oe\.export_all expect a Solution, got .*"
                                            r"oe\.Solution\.load\(path\)"):
            call()
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("single", ["a.csv", Path("a.csv")])
def test_export_all_of_a_single_path_is_a_type_error(loaded, tmp_path, single):
    # a string was read character by character: ExportError "/: no file extension"
    with pytest.raises(TypeError, match=r"^oe\.export_all expects a list of paths, got the single path 'a\.csv'"):
        oe.export_all(loaded["planar_open"], single)
    assert [p.name for p in oe.export_all(loaded["planar_open"], [tmp_path / single])] == ["a.csv"]


def test_cli_export_every_format(solution_file, tmp_path, capsys):
    src = solution_file("planar_closed")
    targets = [tmp_path / "out" / "sub" / f"curve.{f}" for f in FORMATS]
    code = main(["export", str(src), *sum((["--to", str(t)] for t in targets), []), "--units", "mm",
                 "--radius", "0.05", "--radius-law", "linear", "--sides", "8", "--strip-width", "1"])
    assert code == 0, capsys.readouterr().err
    printed = capsys.readouterr().out
    for t in targets:
        assert t.stat().st_size > 1000 and f"wrote {t}" in printed
    mesh, _ = load_obj_from_bytes((tmp_path / "out" / "sub" / "curve.obj").read_bytes())
    assert len(mesh.vertices) == 400 * 8 and mesh.is_watertight
    rho = np.asarray(loaded_planar_closed_stiffness(src))
    ring = mesh.vertices.reshape(400, 8, 3)
    radius = np.linalg.norm(ring - ring.mean(axis=1, keepdims=True), axis=2)
    assert np.allclose(radius, 0.05 * rho[:-1, None] / rho.max(), rtol=1e-6)  # linear law, in mm = file units


def loaded_planar_closed_stiffness(path):
    return json.loads(path.read_text())["stiffness"]


@pytest.mark.parametrize("args, expected", [
    (["--to", "{out}/a.stl"], "unknown export format '.stl'"),
    (["--to", "{out}/a.csv", "--to", "{out}/b.xyz"], "unknown export format '.xyz'"),
    (["--to", "{out}/noext"], "no file extension"),
    (["--to", "{out}/a.svg"], "SVG holds planar curves only"),
    (["--to", "{out}/a.obj", "--radius", "-1"], "radius must be a positive number"),
    (["--to", "{out}/a.obj", "--radius", "nan"], "radius must be a positive number"),
    (["--to", "{out}/a.obj", "--radius", "10"], "is too large: the tube would fold"),
    (["--to", "{out}/a.obj", "--sides", "2"], "sides must be an integer from 3"),
    (["--to", "{out}/a.csv", "--radius", "0"], "radius must be a positive number"),  # whatever the format
    (["--to", "{out}/a.csv", "--to", "{out}/a.svg"], "SVG holds planar curves only"),  # all or none
    (["--to", "{out}/a.csv", "--strip-width", "0"], "strip width must be a positive number"),
])
def test_cli_export_bad_input_exit_2_nothing_written(solution_file, tmp_path, capsys, args, expected):
    src = solution_file("space_open")
    out = tmp_path / "out"
    code = main(["export", str(src), *(a.format(out=out) for a in args)])
    err = capsys.readouterr().err
    assert code == 2 and expected in err and "Traceback" not in err
    assert not out.exists()


def test_cli_export_bad_strip_width(solution_file, tmp_path, capsys):
    code = main(["export", str(solution_file("planar_open")), "--to", str(tmp_path / "o" / "a.svg"),
                 "--strip-width", "-2"])
    assert code == 2 and "strip width must be a positive number" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("content, expected", [
    (None, "no such file"),
    ("{not json", "invalid JSON"),
    ('{"status": "solved"}', "not a solution JSON file written by ocp-elastica"),
    ("[1, 2]", "not a solution JSON file written by ocp-elastica"),
])
def test_cli_export_unreadable_solution_exit_2(tmp_path, capsys, content, expected):
    src = tmp_path / "sol.json"
    if content is not None:
        src.write_text(content)
    code = main(["export", str(src), "--to", str(tmp_path / "o" / "a.csv")])
    err = capsys.readouterr().err
    assert code == 2 and expected in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("field, change, expected", [
    ("position", lambda v: v[:-1], "field 'position': expected 401 samples of 2 numbers"),
    ("tangent", lambda v: [[0.0, 0.0]] * len(v), "field 'tangent': expected unit vectors"),
    ("stiffness", lambda v: [-1.0] * len(v), "field 'stiffness': expected positive values"),
    ("s", lambda v: v[::-1], "field 's': expected increasing arc lengths"),
    ("curvature", lambda v: [[1.0, 2.0]] * len(v), "field 'curvature': expected 401 samples"),
    ("dimension", lambda v: 4, "field 'dimension': expected 2 or 3"),
])
def test_cli_export_inconsistent_samples_exit_2(solution_file, loaded, tmp_path, capsys, field, change, expected):
    sol = loaded["planar_open"]
    src = solution_file("planar_open", **{field: change(getattr(sol, field))})
    code = main(["export", str(src), "--to", str(tmp_path / "o" / "a.csv")])
    assert code == 2 and expected in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("field, value", [("energy", "x"), ("energy", True), ("holonomy", [1.0])])
@pytest.mark.parametrize("fmt", FORMATS)
def test_cli_export_non_numeric_energy_or_holonomy_exit_2(solution_file, tmp_path, capsys, field, value, fmt):
    src = solution_file("planar_open", **{field: value})
    code = main(["export", str(src), "--to", str(tmp_path / "o" / f"a.{fmt}")])
    err = capsys.readouterr().err
    assert code == 2 and f"field '{field}': expected a number or null" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("field, value, expected", [
    ("dimension", [], "expected 2 or 3"), ("dimension", 2.0, "expected 2 or 3"),
    ("status", None, "expected one of solved, not_certified, not_converged"),
    ("status", "great", "expected one of solved, not_certified, not_converged"),
    ("name", 3, "expected a string"), ("message", None, "expected a string"), ("conventions", [], "expected a string"),
    ("closed", "x", "expected true or false"), ("closed", None, "expected true or false"),
    ("length", True, "expected a number"),
])
@pytest.mark.parametrize("fmt", FORMATS)
def test_cli_export_mistyped_fields_exit_2(solution_file, tmp_path, capsys, field, value, expected, fmt):
    # each of these was a traceback (exit 1, an NPZ already written for a null status) or a file whose header
    # says "STATUS GREAT", or an open curve's OBJ welded shut by a truthy "closed"
    src = solution_file("planar_open", **{field: value})
    code = main(["export", str(src), "--to", str(tmp_path / "o" / f"a.{fmt}")])
    err = capsys.readouterr().err
    assert code == 2 and f"field '{field}': {expected}" in err and "Traceback" not in err, err
    assert not (tmp_path / "o").exists()


def test_cli_export_onto_a_folder_names_that_target_not_a_temporary(solution_file, tmp_path, capsys):
    (tmp_path / "o" / "b.csv").mkdir(parents=True)
    code = main(["export", str(solution_file("planar_open")), "--to", str(tmp_path / "o" / "a.csv"),
                 "--to", str(tmp_path / "o" / "b.csv")])
    err = capsys.readouterr().err
    assert code == 2 and f"cannot write {tmp_path / 'o' / 'b.csv'} (Is a directory); nothing written" in err, err
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["b.csv"]


def test_export_under_a_file_names_the_folder_and_leaves_no_folder_behind(solution_file, tmp_path, capsys):
    # a --to whose folder is a file was "cannot write afile (File exists)" (oe.export: a bare FileExistsError), and
    # the folders made for the other --to stayed; now it is the folder's error, as solve's -o gives it, and
    # nothing of the export remains
    (tmp_path / "afile").write_text("x")
    first, bad = tmp_path / "o" / "new" / "a.csv", tmp_path / "afile" / "b.csv"
    code = main(["export", str(solution_file("planar_open")), "--to", str(first), "--to", str(bad)])
    err = capsys.readouterr().err
    assert code == 2 and err == (f"ocp-elastica export: invalid input: {bad}: output folder {tmp_path / 'afile'} "
                                 "is not a folder; nothing written\n"), err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "planar_open.json"]  # no folder o
    with pytest.raises(ExportError, match=r"b\.csv: output folder .*afile/deeper is inside .*afile, which is "
                                             r"not a folder"):
        oe.export(oe.Solution.load(solution_file("planar_open")), tmp_path / "afile" / "deeper" / "b.csv")


def test_cli_export_of_an_unsolved_solution_exits_1(solution_file, tmp_path, capsys):
    src = solution_file("planar_open", status="not_certified", message="certificate failed")
    target = tmp_path / "a.csv"
    assert main(["export", str(src), "--to", str(target)]) == 1
    assert "NOT_CERTIFIED" in capsys.readouterr().err and "NOT_CERTIFIED" in target.read_text()


def test_solve_writes_the_formats_of_the_problem_file(tmp_problem, tmp_path, capsys):
    text = open(problem("pinned_pinned").source).read()
    path = tmp_problem(text + '\n[output]\nformats = ["csv", "SVG", "csv"]\nplot = false\n', "pp.toml")
    out = tmp_path / "o"
    assert main(["solve", str(path), "-o", str(out), "--accuracy", "draft"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["pp.csv", "pp.json", "pp.svg"]
    data = json.loads((out / "pp.json").read_text())
    assert data["problem"]["output"]["formats"] == ["csv", "svg"]
    rows = [r for r in csv.reader((out / "pp.csv").read_text().splitlines()) if not r[0].startswith("#")]
    assert np.array_equal(np.array(rows[1:], dtype=float)[:, 0], data["s"])
    assert main(["solve", str(path), "-o", str(tmp_path / "p"), "--accuracy", "draft", "--formats", "vtp,obj"]) == 0
    assert sorted(p.name for p in (tmp_path / "p").iterdir()) == ["pp.json", "pp.obj", "pp.vtp"]


@pytest.mark.parametrize("formats, expected", [
    ('["stl"]', "unknown format 'stl'"),
    ('["json"]', "the JSON is always written"),
    ('["svgg"]', "did you mean 'svg'"),
    ('"csv"', "expected a list of format names"),
    ('["csv", 3]', "expected a list of format names"),
])
def test_bad_formats_in_the_problem_file_exit_2(tmp_problem, tmp_path, capsys, formats, expected):
    text = open(problem("pinned_pinned").source).read()
    path = tmp_problem(text + f"\n[output]\nformats = {formats}\n")
    assert main(["solve", str(path), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "output.formats" in err and expected in err and f":{len(text.splitlines()) + 3}:" in err
    assert not (tmp_path / "o").exists()


def test_obj_of_a_closed_curve_with_fewer_than_4_samples_exit_2_before_the_solve(tmp_path, capsys):
    # was: solved, exit 0, JSON and PNG written, and none of the asked exports ("no exports written: a closed
    # curve's tube needs at least 4 samples") -- not even the CSV
    args = ["solve", str(problem("figure_eight").source), "-o", str(tmp_path / "o"), "-q"]
    assert main(args + ["--samples", "3", "--formats", "csv,obj"]) == 2
    err = capsys.readouterr().err
    assert "--samples: expected at least 4 for the obj export of a closed curve" in err and "got 3" in err
    assert not (tmp_path / "o").exists()
    assert main(args + ["--samples", "4", "--formats", "csv,obj"]) == 0
    assert sorted(p.suffix for p in (tmp_path / "o").iterdir()) == [".csv", ".json", ".obj", ".png"]


def test_svg_format_of_a_space_problem_exit_2(tmp_path, capsys):
    code = main(["solve", str(problem("rod3d_clamped_clamped").source), "-o", str(tmp_path / "o"),
                 "--formats", "obj,svg"])
    err = capsys.readouterr().err
    assert code == 2 and "output.formats" in err and "planar curves only" in err
    assert not (tmp_path / "o").exists()


def test_failed_solve_exports_say_so(tmp_problem, tmp_path, capsys):
    # a mesh too coarse for the tolerance, no refinement: Ipopt converges, the certificate fails
    text = open(problem("paper_planar_3fold_k1").source).read()
    path = tmp_problem(text + "\n[solver]\nintervals = 4\ndegree = 2\ntol = 1e-10\nrefine = false\n"
                       "[output]\nplot = false\nformats = [\"csv\", \"obj\"]\n", "coarse.toml")
    out = tmp_path / "o"
    assert main(["solve", str(path), "-o", str(out)]) == 1
    assert "NOT_CERTIFIED" in (out / "coarse.csv").read_text().splitlines()[1]
    assert "NOT_CERTIFIED" in (out / "coarse.obj").read_text().splitlines()[1]


def test_exports_get_the_mode_of_the_umask(loaded, tmp_path):
    import os

    old = os.umask(0o027)
    try:
        path = oe.export(loaded["planar_open"], tmp_path / "a.vtp")
    finally:
        os.umask(old)
    assert path.stat().st_mode & 0o777 == 0o640
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary left behind


@pytest.mark.parametrize("case", CASES)
def test_csv_and_vtp_carry_the_end_reactions(loaded, case, tmp_path):
    """The constants are the rod's end force and moment (README, Conventions, Reading the mechanics): an engineer
    who takes the CSV to a spreadsheet or the VTP to ParaView needs them as exactly as the JSON has them (they
    were in neither file). 2-D: a, c; 3-D: a, b, mu; a value that is not finite (null in the JSON) reads null in
    the CSV and is left out of the VTP (VTK's ASCII reader cannot read nan, qa21). Checked against the JSON's
    numbers, and on pinned_pinned against the independent load ϱ(2K/L)²."""
    sol = loaded[case]
    names = ("a", "c") if sol.dimension == 2 else ("a", "b", "mu")
    header = [line for line in oe.export(sol, tmp_path / "c.csv").read_text(encoding="utf-8").splitlines()
              if line.startswith("# constants")]
    assert len(header) == 1
    written = dict(part.split(" = ") for part in header[0].split(": ", 1)[1].split("; "))
    assert list(written) == list(names)
    field = vtp_arrays(oe.export(sol, tmp_path / "c.vtp"))[3]
    for name in names:
        assert np.array_equal(np.asarray(json.loads(written[name]), float), sol.multipliers[name])
        assert np.array_equal(np.ravel(field[name]), np.ravel(sol.multipliers[name]))
    broken = dataclasses.replace(sol, multipliers={**sol.multipliers, "a": [None] * sol.dimension})
    assert "a = [null, " in oe.export(broken, tmp_path / "b.csv").read_text(encoding="utf-8")
    kept = vtp_arrays(oe.export(broken, tmp_path / "b.vtp"))[3]
    assert "a" not in kept and all(name in kept for name in names[1:])


def test_a_pinned_rod_exports_eulers_load(tmp_path):
    from scipy.optimize import brentq
    from scipy.special import ellipe, ellipk

    sol = oe.solve(problem("pinned_pinned"))
    m = brentq(lambda m: 2 * ellipe(m) / ellipk(m) - 1.5, 1e-12, 1 - 1e-12)   # end gap 0.5·L, ϱ = L = 1
    header = next(line for line in oe.export(sol, tmp_path / "p.csv").read_text(encoding="utf-8").splitlines()
                  if line.startswith("# constants"))
    a = json.loads(header.split("a = ", 1)[1].split(";", 1)[0])
    assert abs(a[0] - (2 * ellipk(m)) ** 2) < 1e-9 * a[0] and abs(a[1]) < 1e-9 * a[0]


@pytest.mark.parametrize("value", [[1.0], "x", [[1.0, 2.0]]])
def test_a_malformed_constant_is_an_export_error_naming_it(loaded, tmp_path, value):
    broken = dataclasses.replace(loaded["planar_open"], multipliers={**loaded["planar_open"].multipliers, "a": value})
    for fmt in ("csv", "vtp", "npz"):
        with pytest.raises(oe.ExportError, match=r"field 'multipliers\.a': expected 2 numbers \(null where not finite\)"):
            oe.export(broken, tmp_path / f"a.{fmt}")
        assert not (tmp_path / f"a.{fmt}").exists()
