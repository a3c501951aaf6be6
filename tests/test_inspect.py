"""``spharm-mech inspect``: reports on every input kind; PLY vertex fields through from-mesh."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import DATA, require_data

from spharm_mech.cli import main
from spharm_mech.stages.inspect import clusters, detect_kind, inspect_file, to_json


def _strict_json(text: str) -> dict:
    """Parse JSON, refusing the NaN/Infinity tokens Python's json would accept."""

    def refuse(token):
        raise AssertionError(f"invalid JSON token {token}")

    return json.loads(text, parse_constant=refuse)


def _cli_json(capsys, *args) -> dict:
    assert main(["inspect", *map(str, args), "--json"]) == 0
    return _strict_json(capsys.readouterr().out)


@pytest.fixture(scope="module")
def synthetic_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("synthetic")
    assert main(["synthetic", "-o", str(out), "--lmax", "12", "--n-nuclei", "1500"]) == 0
    return out


def test_synthetic_nuclei(synthetic_dir, capsys):
    path = synthetic_dir / "nuclei.csv"
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    report = _cli_json(capsys, path)
    assert report["kind"] == "points"
    assert report["n_points"] == len(lines) - 1
    assert report["columns"] == {"x": "x", "y": "y", "z": "z"}
    assert report["fields"] == [c for c in header if c not in ("x", "y", "z")]
    assert report["dimensions"] == 3 and report["units"]["length"] == "unknown"
    xyz = np.loadtxt(path, delimiter=",", skiprows=1, usecols=[header.index(c) for c in "xyz"])
    assert report["extent"]["size"] == pytest.approx(np.ptp(xyz, axis=0).tolist())
    assert report["clusters"]["n_clusters"] == 1
    assert report["warnings"] == [] and report["refused"] is None


def test_two_embryos_are_two_clusters(synthetic_dir, tmp_path):
    lines = (synthetic_dir / "nuclei.csv").read_text().splitlines()
    header = lines[0].split(",")
    ix = header.index("x")
    shifted = []
    for line in lines[1:]:
        cells = line.split(",")
        cells[ix] = str(float(cells[ix]) + 1000.0)  # a second embryo 1 mm away
        shifted.append(",".join(cells))
    two = tmp_path / "two.csv"
    two.write_text("\n".join(lines + shifted) + "\n")
    report = inspect_file(two)
    assert report["clusters"]["n_clusters"] == 2
    assert report["clusters"]["sizes"] == pytest.approx([0.5, 0.5])
    assert any("2 separate clusters" in w for w in report["warnings"])


def test_clusters_on_known_layouts():
    rng = np.random.default_rng(0)
    ball = rng.uniform(-1, 1, size=(500, 3))  # uniform: no sparse tails
    one = clusters(ball)
    assert one["n_clusters"] == 1
    far = clusters(np.vstack([ball, ball + 100, ball[:3] - 100]))
    assert far["n_clusters"] == 2 and far["n_outliers"] == 3


def test_synthetic_shape(synthetic_dir, capsys):
    report = _cli_json(capsys, synthetic_dir / "embryo.shp3")
    assert report["kind"] == "shape" and report["lmax"] == 12
    assert report["units"]["length"] == "um"  # from the sidecar
    assert "sna" in report["fields"] and report["warnings"] == []


def test_bdtnp_files(capsys):


    geometry, dge = DATA / "bdtnp" / "geometry.txt", DATA / "bdtnp" / "dge.txt"
    require_data(geometry, dge)
    report = _cli_json(capsys, geometry)
    # the data README: 6,078 nuclei, extent about 392 x 144 x 145 um, header xcoord ycoord zcoord
    assert report["kind"] == "points" and report["n_points"] == 6078
    assert report["columns"] == {"x": "xcoord", "y": "ycoord", "z": "zcoord"}
    assert report["extent"]["size"] == pytest.approx([392, 144, 145], abs=1.0)
    assert report["clusters"]["n_clusters"] == 1 and report["warnings"] == []
    genes = _cli_json(capsys, dge)
    assert genes["kind"] == "genes" and genes["n_rows"] == 3039 and genes["n_fields"] == 84
    assert {"sna", "twi", "hkb", "Dfd", "eve", "ftz"} <= set(genes["fields"])


def test_light_sheet_mesh(capsys):


    mesh = DATA / "meshes" / "drosophila_CAAX-mCherry_mesh_remeshed.obj"
    require_data(mesh)
    report = _cli_json(capsys, mesh)
    # the data README: 8,109 vertices, 16,184 faces, one component, two holes, 34 boundary edges
    assert report["kind"] == "mesh"
    assert (report["n_vertices"], report["n_faces"]) == (8109, 16184)
    assert report["n_components"] == 1 and report["n_boundary_edges"] == 34
    assert report["n_holes"] == 2 and report["genus"] == 0
    assert any("not closed" in w for w in report["warnings"])


def test_original_shp3_has_unknown_units(capsys):


    path = DATA / "spharm_mech_original" / "vfi_result.shp3"
    require_data(path)
    report = _cli_json(capsys, path)
    # the data README: L = 36, 92 components = x, y, z + 89 fields, no units in the file
    assert report["lmax"] == 36 and len(report["fields"]) == 89
    assert report["units"]["length"] == "unknown"


def test_tracks_report(tmp_path, capsys):
    from test_io_tracks import TRACKMATE_XML

    path = tmp_path / "model.xml"
    path.write_text(TRACKMATE_XML)
    report = _cli_json(capsys, path)
    assert report["kind"] == "tracks" and report["format"] == "TrackMate XML"
    assert (report["n_spots"], report["n_tracks"], report["n_branches"]) == (6, 2, 1)
    assert report["units"] == {"length": "nm", "time": "sec"}
    assert report["time"]["t"] == {
        "min": 0.0, "max": 4.0, "n_time_points": 3, "step": 2.0, "regular": True, "unit": "min"
    }
    assert report["time"]["frame"]["interval_min"] == pytest.approx(2.0)
    assert report["extent"]["size"] == pytest.approx([3.0, 3.0, 2.5])  # um
    assert report["refused"] is None
    assert any("branch" in w for w in report["warnings"])


def test_tracks_in_pixels_and_2d(tmp_path):
    path = tmp_path / "px.csv"
    path.write_text(
        "LABEL,ID,TRACK_ID,POSITION_X,POSITION_Y,POSITION_Z,POSITION_T,FRAME\n"
        "Label,Spot ID,Track ID,X,Y,Z,T,Frame\nLabel,Spot ID,Track ID,X,Y,Z,T,Frame\n"
        ",,,(pixel),(pixel),(pixel),(frame),\n"
        "a,0,0,10,20,0,0,0\nb,1,0,12,20,0,1,1\n"
    )
    report = inspect_file(path)
    assert report["units"] == {"length": "pixel", "time": "frame"}
    assert report["dimensions"] == 2
    assert "lengths are in pixels" in report["refused"]
    text = " ".join(report["warnings"])
    assert "2D" in text and "--scale" in text
    scaled = inspect_file(path, scale="0.5", time_scale="2")
    assert scaled["extent"]["size"] == pytest.approx([1.0, 0.0, 0.0])
    assert scaled["time"]["t"]["max"] == 2.0  # one frame of 2 min
    assert "2D" in scaled["refused"]


def test_cells_and_kind_detection(tmp_path):
    cells = tmp_path / "cells.csv"
    cells.write_text("cell_id,x,y,z,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz\n"
                     "0,1,2,3,4,0,0,1,0,1\n1,5,2,3,4,0,0,1,0,1\n")
    report = inspect_file(cells)
    assert report["kind"] == "cells" and report["n_cells"] == 2
    assert report["format"] == "cells table (covariances)"
    genes = tmp_path / "genes.tsv"
    genes.write_text("sna\ttwi\n0.1\t0.2\n0.3\t\n")
    rep = inspect_file(genes)
    assert rep["kind"] == "genes" and rep["value_range"] == [0.1, 0.3]
    assert rep["warnings"] == ["1 empty or non-finite values"] and "NaN" in rep["refused"]
    ply_points = tmp_path / "p.ply"
    ply_points.write_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                          "property float y\nproperty float z\nend_header\n0 0 0\n")
    assert detect_kind(ply_points) == "points"


def test_json_is_valid_with_undefined_values(tmp_path, capsys):
    assert to_json({"a": float("nan"), "b": [np.inf, np.float32(1.5)]}) == (
        '{"a": null, "b": [null, 1.5]}'
    )
    # a points table with a NaN row: the report is valid JSON and says the reader refuses it
    path = tmp_path / "nan.csv"
    rows = ["x,y,z"] + [f"{np.cos(i)},{np.sin(i)},{i % 7}" for i in range(150)] + ["nan,1,2"]
    path.write_text("\n".join(rows) + "\n")
    report = _cli_json(capsys, path)
    assert "NaN/inf" in report["refused"] and report["n_points"] == 151


def test_inspect_errors_are_one_line(tmp_path, capsys):
    assert main(["inspect", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "is a directory" in err
    bad = tmp_path / "bad.xml"
    bad.write_text("<TrackMate><Model>")
    assert main(["inspect", str(bad)]) == 2
    assert "not a readable XML" in capsys.readouterr().err


def _sphere_ply(path, radius=100.0, level=3, scale=1.0):
    """An icosphere written as ASCII PLY with two vertex properties: height (= z) and one."""
    from spharm_mech.surface.triangulate import icosphere

    verts, faces = icosphere(level)
    verts = verts * radius * np.array([1.4, 1.0, 0.8]) * scale
    lines = [
        "ply", "format ascii 1.0", f"element vertex {len(verts)}",
        "property float x", "property float y", "property float z",
        "property float height", "property float one",
        f"element face {len(faces)}", "property list uchar int vertex_indices", "end_header",
    ]
    lines += [f"{x:.6f} {y:.6f} {z:.6f} {z:.6f} 1" for x, y, z in verts]
    lines += [f"3 {a} {b} {c}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    return verts


def test_from_mesh_carries_ply_vertex_fields(tmp_path, capsys):
    from spharm_mech.io.shp3 import read_shp3

    mesh = tmp_path / "ellipsoid.ply"
    _sphere_ply(mesh)
    report = _cli_json(capsys, mesh)
    assert report["kind"] == "mesh" and report["fields"] == ["height", "one"]
    assert report["genus"] == 0 and report["warnings"] == []
    out = tmp_path / "shape.shp3"
    assert main(["from-mesh", str(mesh), "-o", str(out), "--lmax", "6", "--no-align"]) == 0
    capsys.readouterr()
    shape = read_shp3(out)
    assert shape.field_names == ["height", "one"]
    # the same least-squares fit as z (values equal to z at every vertex, to 6 decimals)
    assert shape.fields["height"] == pytest.approx(shape.coeffs[:, 2], abs=1e-4)
    values = shape.triangulate(3).point_fields["one"]
    assert values == pytest.approx(1.0, abs=1e-3)


def test_from_mesh_warns_on_voxel_sized_extent(tmp_path):
    from spharm_mech.fit.config import ReconstructConfig
    from spharm_mech.stages.chain import shape_from_mesh
    from spharm_mech.surface.triangulate import icosphere

    verts, faces = icosphere(2)
    lines: list[str] = []
    cfg = ReconstructConfig(lmax=2, align=False)
    shape_from_mesh(verts * 2000.0, faces, cfg, name="big.ply", progress=lines.append)
    assert any(ln.startswith("warning: big.ply: longest side") for ln in lines)
    lines.clear()
    shape_from_mesh(verts * 200.0, faces, cfg, name="ok.ply", progress=lines.append)
    assert not any(ln.startswith("warning") for ln in lines)
