""".shp3 read/write: exact round trip, the original's files, bad input."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.spatial import cKDTree

from spharm_mech.io.shp3 import ShapeFileError, read_shp3, sidecar_path, write_shp3
from spharm_mech.surface.registration import distances_to_mesh, rigid_register
from spharm_mech.surface.shape import SHShape


def test_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(0)
    shape = SHShape(
        rng.normal(size=(49, 3)) * 1e3,
        {"sna": rng.normal(size=49), "hbP__6]": rng.random(49)},
        {"provenance": {"test": True}},
    )
    path = write_shp3(shape, tmp_path / "s.shp3")
    back = read_shp3(path)
    assert np.array_equal(back.coeffs, shape.coeffs)
    assert back.field_names == shape.field_names
    for name in shape.fields:
        assert np.array_equal(back.fields[name], shape.fields[name])
    assert back.metadata["provenance"] == {"test": True}
    assert sidecar_path(path).is_file()


def test_original_files_load(original_dir):
    for name in (
        "sphere_default.shp3",
        "basis_function.shp3",
        "Demo_curvature_accuracy.shp3",
        "vfi_result.shp3",
    ):
        shape = read_shp3(original_dir / name)
        assert abs(shape.measure()["total_gaussian_curvature"] - 1.0) < 1e-6
    vfi = read_shp3(original_dir / "vfi_result.shp3")
    assert vfi.lmax == 36 and len(vfi.fields) == 89
    assert "hbP__6]" in vfi.fields and "dorsal" in vfi.fields


def test_sphere_default_is_unit_sphere(original_dir):
    m = read_shp3(original_dir / "sphere_default.shp3").measure()
    r = np.sqrt(3) * 0.5773503  # the file's 7 digits
    assert m["area"] == pytest.approx(4 * np.pi * r**2, rel=1e-12)
    assert m["volume"] == pytest.approx(4 * np.pi * r**3 / 3, rel=1e-12)
    assert m["area"] == pytest.approx(4 * np.pi, rel=1e-6)
    assert m["volume"] == pytest.approx(4 * np.pi / 3, rel=1e-6)


def test_written_file_is_readable_by_original_layout(tmp_path, original_dir):
    """Our writer keeps the original's layout: header lines, tab-separated tags and rows."""
    shape = read_shp3(original_dir / "Demo_curvature_accuracy.shp3")
    text = write_shp3(shape, tmp_path / "d.shp3").read_text().splitlines()
    assert text[:3] == ["n_shapes = 1", "L_max = 6", "n_components = 3"]
    assert text[3].split("\t") == ["x", "y", "z"]
    assert len(text) == 4 + 49 and all(len(r.split("\t")) == 3 for r in text[4:])
    # the Condon–Shortley sign goes back on write: values equal the original file's
    orig = np.loadtxt(original_dir / "Demo_curvature_accuracy.shp3", skiprows=4)
    ours = np.loadtxt(tmp_path / "d.shp3", skiprows=4)
    np.testing.assert_allclose(ours, orig, rtol=0, atol=0)


@pytest.mark.realdata
def test_vfi_result_reproduces_bdtnp_embryo(original_dir, data_dir):
    """The original's fitted surface passes through the BDTNP nuclei and carries their genes."""
    vfi = read_shp3(original_dir / "vfi_result.shp3")
    xyz = pd.read_csv(data_dir / "bdtnp" / "geometry.txt", sep=" ").to_numpy(float)
    dge = pd.read_csv(data_dir / "bdtnp" / "dge.txt", sep="\t")
    n_half = len(dge)
    mirrored = xyz[n_half:] * [1.0, -1.0, 1.0]
    _, partner = cKDTree(xyz[:n_half]).query(mirrored)
    genes = ["sna", "twi", "hkb"]
    nuclei_values = {
        g: np.concatenate([dge[g].to_numpy(), dge[g].to_numpy()[partner]]) for g in genes
    }
    tri = vfi.triangulate(5)

    def unit(a):
        return (a - a.min()) / (a.max() - a.min())

    transform, _ = rigid_register(
        xyz,
        tri.verts,
        allow_reflection=True,
        point_features=np.column_stack([unit(nuclei_values[g]) for g in genes]),
        surface_features=np.column_stack([unit(tri.point_fields[g + "__6"]) for g in genes]),
    )
    distance, triangle, bary = distances_to_mesh(transform.apply(xyz), tri.verts, tri.faces)
    assert np.median(distance) < 3.0
    for g in genes:
        on_surface = (tri.point_fields[g + "__6"][tri.faces[triangle]] * bary).sum(axis=1)
        assert np.corrcoef(nuclei_values[g], on_surface)[0, 1] >= 0.8, g


def _write(tmp_path, text, name="bad.shp3"):
    path = tmp_path / name
    path.write_text(text)
    return path


GOOD_HEADER = "n_shapes = 1\nL_max = 1\nn_components = 3\nx\ty\tz\n"
ROWS = "0 0 0\n0 1 0\n0 0 1\n1 0 0\n"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "truncated header"),
        ("n_shapes = 1\nL_max = x\nn_components = 3\nx\ty\tz\n", ":2: 'L_max' must be an integer"),
        ("n_shapes = 2\nL_max = 1\nn_components = 3\nx\ty\tz\n", "only n_shapes = 1"),
        (GOOD_HEADER + "0 0 0\n", "truncated: 1 coefficient rows"),
        (GOOD_HEADER + ROWS.replace("0 1 0", "0 nan 0"), ":6: NaN or infinite"),
        (GOOD_HEADER + ROWS.replace("0 1 0", "0 1"), ":6: 2 values, expected"),
        (GOOD_HEADER + ROWS.replace("0 1 0", "0 a 0"), ":6: not a number: 'a'"),
        (GOOD_HEADER + ROWS + "1 1 1\n", "more than the 4 rows"),
        ("n_shapes = 1\nL_max = 1\nn_components = 4\nx\ty\tz\n", ":4: 3 tags"),
    ],
)
def test_bad_files_give_one_line_errors(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(ShapeFileError) as err:
        read_shp3(path)
    assert message in str(err.value)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_missing_file(tmp_path):
    with pytest.raises(ShapeFileError, match="no such shape file"):
        read_shp3(tmp_path / "none.shp3")
