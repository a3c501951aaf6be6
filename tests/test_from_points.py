"""From points / meshes to an aligned SH embryo, held to numbers our code did not produce.

- BDTNP nuclei (../shared/data/bdtnp): the paper's area 0.1492 mm² and volume
  4.38e-3 mm³ (Supplementary Note 10), distances of the *input* nuclei to the
  fitted surface, gene patterns where biology (and the atlas' documented
  frame: anterior −x, ventral −z) puts them.
- Light-sheet mesh: area and volume of the input mesh with its two holes closed.
- Synthetic round trip: a known SH embryo, its nuclei with position noise.
- Bad inputs through the command line: one line, exit status 2.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from spharm_mech.fit.config import ReconstructConfig
from spharm_mech.io.points import PointCloud, read_bdtnp
from spharm_mech.io.shp3 import read_shp3, read_sidecar, write_shp3
from spharm_mech.reconstruct.mesh import (
    check_genus0,
    close_holes,
    load_mesh,
    mesh_area,
    signed_volume,
)
from spharm_mech.stages.chain import shape_from_mesh, shape_from_points
from spharm_mech.surface.registration import distances_to_mesh
from spharm_mech.surface.shape import SHShape
from spharm_mech.surface.triangulate import icosphere
from spharm_mech.synthetic.embryo import synthetic_embryo

PAPER_AREA_UM2 = 0.1492e6  # 0.1492 mm²
PAPER_VOLUME_UM3 = 4.38e6  # 4.38e-3 mm³
LIGHT_SHEET = "meshes/drosophila_CAAX-mCherry_mesh_remeshed.obj"


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "spharm_mech.cli", *map(str, args)], capture_output=True, text=True
    )


def to_input_frame(result, points):
    """Invert the alignment: canonical-frame points back into the input frame."""
    return (points - result.transform["translation"]) @ result.transform["rotation"]


def field_on_mesh(tri, name, triangle, bary):
    """Linear interpolation of a triangulation's point field at closest points."""
    return np.einsum("ij,ij->i", tri.point_fields[name][tri.faces[triangle]], bary)


# ---------------------------------------------------------------------------------- BDTNP
@pytest.fixture(scope="module")
def bdtnp(data_dir):
    cloud = read_bdtnp(data_dir / "bdtnp" / "geometry.txt", data_dir / "bdtnp" / "dge.txt")
    result = shape_from_points(cloud, ReconstructConfig(lmax=36))
    return cloud, result


def test_bdtnp_surface_passes_through_nuclei(bdtnp):
    cloud, result = bdtnp
    shape = result.shape
    tri = SHShape(shape.coeffs).triangulate(6)  # 40,962 vertices, ~2 µm edges
    d, _, _ = distances_to_mesh(result.to_shape_frame(cloud.xyz), tri.verts, tri.faces)
    assert np.median(d) <= 1.5
    assert np.percentile(d, 95) <= 4.0
    assert shape.lmax == 36


def test_bdtnp_area_and_volume_match_the_paper(bdtnp):
    m = bdtnp[1].shape.measure()
    # reached: area +0.90 %, volume +0.61 % (L = 36); allowed 1.5 % (the paper gives 4 digits)
    assert m["area"] == pytest.approx(PAPER_AREA_UM2, rel=0.015)
    assert m["volume"] == pytest.approx(PAPER_VOLUME_UM3, rel=0.015)
    assert m["total_gaussian_curvature"] == pytest.approx(1.0, abs=1e-6)  # a sphere


def _centroid(shape, name):
    geo = shape.geometry()
    values = shape.grid().synthesize(shape.fields[name])
    w = np.clip(values - values.min(), 0, None) * geo.area_weights
    return np.tensordot(w, geo.position, axes=([0, 1], [0, 1])) / w.sum()


def test_bdtnp_genes_in_the_canonical_frame(bdtnp):
    cloud, result = bdtnp
    shape = result.shape
    assert result.transform["ventral_field"] == "sna"
    assert result.transform["anterior_field"] == "Dfd"
    half_length = shape.positions(np.array([0.0]), np.array([0.0]))[0, 0]
    # twi was not used for alignment: ventral (−z) like sna
    for gene in ("sna", "twi"):
        assert _centroid(shape, gene)[2] < -0.3 * 70.0, gene
    assert _centroid(shape, "Dfd")[0] < 0  # anterior at −x
    # hkb at both poles: its expression-weighted |x| is near the ends, on both ends
    geo = shape.geometry()
    hkb = shape.grid().synthesize(shape.fields["hkb"])
    x = geo.position[..., 0]
    w = np.clip(hkb - np.median(hkb), 0, None) * geo.area_weights
    area_mean_abs_x = np.sum(np.abs(x) * geo.area_weights) / geo.area_weights.sum()
    assert np.sum(np.abs(x) * w) / w.sum() > 1.4 * area_mean_abs_x
    assert np.sum(w[x > 0.7 * abs(half_length)]) > 0.15 * w.sum()
    assert np.sum(w[x < -0.7 * abs(half_length)]) > 0.15 * w.sum()
    # the atlas' own frame (data README: x a-p anterior −x, z d-v ventral −z) is kept
    rot = result.transform["rotation"]
    assert rot[0, 0] > 0.999  # same a-p axis and direction (< 2.6°)
    assert rot[2, 2] > 0.9  # same d-v direction (the round cross-section allows a roll)


def test_bdtnp_ventral_midline_on_the_sagittal_plane(bdtnp):
    """The ventral field sets the roll about a-p: sna lies on y = 0 (atlas: 0.3 deg off)."""
    c = _centroid(bdtnp[1].shape, "sna")
    assert abs(np.degrees(np.arctan2(c[1], -c[2]))) < 5.0


def test_bdtnp_fitted_fields_reproduce_the_nuclei_values(bdtnp):
    cloud, result = bdtnp
    tri = result.shape.triangulate(5)
    _, triangle, bary = distances_to_mesh(result.to_shape_frame(cloud.xyz), tri.verts, tri.faces)
    for gene in ("sna", "eve", "hkb", "Dfd"):
        fitted = field_on_mesh(tri, gene, triangle, bary)
        r = np.corrcoef(fitted, cloud.genes[gene])[0, 1]
        assert r > 0.9, (gene, r)


def test_bdtnp_sidecar_holds_quality_reports(bdtnp, tmp_path):
    _, result = bdtnp
    path = write_shp3(result.shape, tmp_path / "b.shp3")
    meta = read_sidecar(path)
    assert meta["parameterization"]["flipped_triangles"] == 0
    assert meta["surface"]["checks"]["euler"] == 2
    assert meta["fit"]["sh_surface_checks"]["ok"] is True
    assert meta["field_transfer"]["method"].startswith("gaussian")
    assert set(meta["timings_s"]) >= {"surface", "parameterize", "fit", "align", "total"}
    assert read_shp3(path).field_names == result.shape.field_names


# ---------------------------------------------------------------------------------- mesh
def test_light_sheet_mesh_area_volume_within_one_percent(data_dir):
    verts, faces = load_mesh(data_dir / LIGHT_SHEET)
    # reference: the input mesh with its holes closed (area/volume of the fill are tiny)
    ref_v, ref_f = close_holes(verts, faces)
    ref_area, ref_volume = mesh_area(ref_v, ref_f), abs(signed_volume(ref_v, ref_f))
    result = shape_from_mesh(verts, faces, ReconstructConfig(lmax=36))
    m = result.shape.measure()
    assert m["area"] == pytest.approx(ref_area, rel=0.01)
    assert m["volume"] == pytest.approx(ref_volume, rel=0.01)
    tri = SHShape(result.shape.coeffs).triangulate(5)
    report = check_genus0(tri.verts, tri.faces, self_intersection=True, raise_on_fail=False)
    assert report["ok"] and report["euler"] == 2
    assert result.shape.metadata["mesh"]["n_holes_closed"] == 2


# ---------------------------------------------------------------------------------- synthetic
@pytest.fixture(scope="module")
def synthetic_round_trip():
    truth = synthetic_embryo(lmax=8, n_nuclei=4000, seed=3, noise=0.0)
    rng = np.random.default_rng(7)
    table = truth.nuclei
    noise = 0.3  # µm, isotropic position noise
    xyz = table[["x", "y", "z"]].to_numpy() + rng.normal(0, noise, (len(table), 3))
    genes = {g: table[g].to_numpy() for g in ("sna", "twi", "hkb", "Dfd", "eve")}
    cloud = PointCloud(xyz, genes, "synthetic")
    result = shape_from_points(cloud, ReconstructConfig(lmax=8))
    return truth.shape, result, noise


def test_round_trip_recovers_measures_and_pose(synthetic_round_trip):
    truth, result, _ = synthetic_round_trip
    fit = result.shape
    mt, mf = truth.measure(), fit.measure()
    for key in ("area", "volume", "mean_curvature_integral"):
        assert mf[key] == pytest.approx(mt[key], rel=5e-3), key
    # extents along the canonical axes (parameterisation-independent, unlike coefficients)
    t_v = SHShape(truth.coeffs).triangulate(5).verts
    f_v = to_input_frame(result, SHShape(fit.coeffs).triangulate(5).verts)
    assert np.allclose(np.ptp(f_v, axis=0), np.ptp(t_v, axis=0), rtol=5e-3)
    # the truth is already canonical: the fitted pose must be the identity (≲ 1°)
    assert np.allclose(result.transform["rotation"], np.eye(3), atol=0.02)


def test_round_trip_surfaces_coincide_to_noise_level(synthetic_round_trip):
    truth, result, noise = synthetic_round_trip
    # compare in the input (= truth) frame: the canonical centre c00 depends on the
    # parameterisation (here ~10 µm between the truth's and an area-preserving one)
    t_tri = SHShape(truth.coeffs).triangulate(5)
    f_tri = SHShape(result.shape.coeffs).triangulate(5)
    f_verts = to_input_frame(result, f_tri.verts)
    d_tf, _, _ = distances_to_mesh(t_tri.verts, f_verts, f_tri.faces)
    d_ft, _, _ = distances_to_mesh(f_verts, t_tri.verts, t_tri.faces)
    for d in (d_tf, d_ft):
        assert np.median(d) < noise
        assert np.percentile(d, 99) < 3 * noise


def test_round_trip_recovers_fields(synthetic_round_trip):
    truth, result, _ = synthetic_round_trip
    t_tri = truth.triangulate(5)
    f_tri = result.shape.triangulate(5)
    f_verts = to_input_frame(result, f_tri.verts)
    _, triangle, bary = distances_to_mesh(t_tri.verts, f_verts, f_tri.faces)
    for gene in ("sna", "hkb", "Dfd"):  # not eve: 7 stripes are beyond L = 8
        fitted = field_on_mesh(f_tri, gene, triangle, bary)
        true = t_tri.point_fields[gene]
        rms = np.sqrt(np.mean((fitted - true) ** 2))
        # both are L = 8 approximations of the same sharp patterns, in different
        # parameterisations; the patterns span [0, 1]
        assert rms < 0.05, (gene, rms)


# ---------------------------------------------------------------------------------- CLI
def _write_points(path, xyz, extra=""):
    lines = ["x,y,z"] + [f"{a},{b},{c}" for a, b, c in xyz]
    path.write_text("\n".join(lines) + "\n" + extra)
    return path


def _sphere_points(n=400, r=50.0):
    v, _ = icosphere(3)
    return v[:n] * r


def _write_obj(path, verts, faces):
    lines = [f"v {a} {b} {c}" for a, b, c in verts] + [
        f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces
    ]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize(
    ("case", "message"),
    [
        ("missing", "not found"),
        ("nan", "NaN"),
        ("few", "points"),
        ("lmax", "lmax must be >= 1"),
        ("ventral", "no field 'zen'"),
    ],
)
def test_from_points_bad_input_one_line_exit_2(tmp_path, case, message):
    out = tmp_path / "o.shp3"
    pts = tmp_path / "p.csv"
    args = ["from-points", pts, "-o", out]
    if case == "nan":
        _write_points(pts, _sphere_points(), "nan,1,2\n")
    elif case == "few":
        _write_points(pts, _sphere_points(20))
    elif case in ("lmax", "ventral"):
        _write_points(pts, _sphere_points())
        args += ["--lmax", "0"] if case == "lmax" else ["--ventral-field", "zen"]
    res = run(*args)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("spharm-mech: error:"), res.stderr
    assert message in lines[0]
    assert not out.exists()


@pytest.mark.parametrize(("case", "check"), [("hole", "hole_size"), ("two", "connected")])
def test_from_mesh_bad_mesh_names_the_failed_check(tmp_path, case, check):
    v, f = icosphere(3)
    if case == "hole":  # a hemisphere: one boundary loop of many edges
        keep = np.all(v[f][:, :, 2] > -0.05, axis=1)
        f = f[keep]
        args = ["--max-hole-edges", "10"]
    else:  # two disjoint spheres
        f = np.concatenate([f, f + len(v)])
        v = np.concatenate([v, v + [5.0, 0, 0]])
        args = []
    mesh = _write_obj(tmp_path / "m.obj", 50.0 * v, f)
    res = run("from-mesh", mesh, "-o", tmp_path / "o.shp3", *args)
    assert res.returncode == 2, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    assert check in res.stderr


def test_plot_and_convergence_bad_inputs(tmp_path):
    res = run("plot", tmp_path / "none.shp3", "-o", tmp_path)
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    c = np.zeros((4, 3))
    c[3, 0], c[1, 1], c[2, 2] = 3.0, 2.0, 1.0
    shape = write_shp3(SHShape(c, {"g": np.arange(4.0)}), tmp_path / "e.shp3")
    res = run("plot", shape, "--field", "nope", "-o", tmp_path)
    assert res.returncode == 2 and "no field 'nope'" in res.stderr
    res = run("convergence", tmp_path / "none.obj", "-o", tmp_path)
    assert res.returncode == 2 and "not found" in res.stderr


def test_cli_from_mesh_plot_convergence_on_a_small_shape(tmp_path):
    # a smooth egg as an OBJ: from-mesh → .shp3 + sidecar, plot PNGs, convergence CSV + PNG
    from spharm_mech.synthetic.embryo import egg_outline

    tri = SHShape(egg_outline(4)).triangulate(4)
    mesh = _write_obj(tmp_path / "egg.obj", tri.verts, tri.faces)
    out = tmp_path / "egg.shp3"
    res = run("from-mesh", mesh, "--lmax", "8", "-o", out)
    assert res.returncode == 0, res.stderr
    assert "param" in res.stdout and "fit" in res.stdout and "align" in res.stdout
    assert read_sidecar(out)["parameterization"]["flipped_triangles"] == 0
    res = run("plot", out, "--field", "mean_curvature", "-o", tmp_path / "fig")
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "fig" / "map_mean_curvature.png").stat().st_size > 10_000
    assert (tmp_path / "fig" / "view3d_mean_curvature.png").stat().st_size > 10_000
    res = run("convergence", mesh, "--lmax", "2", "4", "8", "-o", tmp_path / "conv")
    assert res.returncode == 0, res.stderr
    import pandas as pd

    table = pd.read_csv(tmp_path / "conv" / "convergence.csv")
    assert list(table["lmax"]) == [2, 4, 8]
    assert abs(table["area_error_pct"].iloc[-1]) < 0.5
    assert (tmp_path / "conv" / "convergence.png").stat().st_size > 10_000


@pytest.fixture(scope="module")
def synthetic_csv(tmp_path_factory):
    folder = tmp_path_factory.mktemp("synthetic")
    res = run("synthetic", "-o", folder, "--lmax", "6", "--n-nuclei", "2500", "--seed", "2")
    assert res.returncode == 0, res.stderr
    return folder / "nuclei.csv"


def test_cli_from_points_on_synthetic_nuclei(synthetic_csv, tmp_path):
    out = tmp_path / "s.shp3"
    res = run("from-points", synthetic_csv, "--lmax", "10", "-o", out)
    assert res.returncode == 0, res.stderr
    for stage in ("surface", "param", "fit", "align"):
        assert any(line.startswith(stage) for line in res.stdout.splitlines()), res.stdout
    meta = read_sidecar(out)
    assert meta["alignment"]["ventral_field"] == "sna"
    assert meta["alignment"]["anterior_field"] == "Dfd"
    assert meta["fit"]["point_distance"]["p95_um"] < 1.0  # nuclei lie on the synthetic surface
    shape = read_shp3(out)
    assert shape.lmax == 10 and "sna" in shape.fields


def test_bench_from_points_reports_every_stage(synthetic_csv):
    from spharm_mech.bench.from_points import bench_from_points

    lines = []
    r = bench_from_points(synthetic_csv, lmax=8, baselines=False, print_line=lines.append)
    for stage in ("surface", "parameterize", "fit", "from_points"):
        assert r[stage]["wall_s"] > 0
        assert r[stage]["peak_rss_mb"] >= r[stage]["import_rss_mb"] > 10
    assert len(lines) == 5 and "peak RSS" in lines[-1]
