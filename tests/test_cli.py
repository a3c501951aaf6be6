"""The spharm-mech command line as a user runs it (subprocess, real files)."""

from __future__ import annotations

import json
import subprocess
import sys

import meshio
import numpy as np
import pytest

from spharm_mech.io.shp3 import write_shp3
from spharm_mech.surface.shape import SHShape


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "spharm_mech.cli", *map(str, args)], capture_output=True, text=True
    )


@pytest.fixture()
def ellipsoid_file(tmp_path):
    c = np.zeros((4, 3))
    c[3, 0], c[1, 1], c[2, 2] = 3 / np.sqrt(3), 2 / np.sqrt(3), 1 / np.sqrt(3)
    return write_shp3(SHShape(c, {"g": np.arange(4.0)}), tmp_path / "e.shp3")


def test_measure_json(ellipsoid_file):
    out = run("measure", ellipsoid_file, "--json")
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    for key in (
        "lmax",
        "fields",
        "area",
        "volume",
        "mean_curvature_integral",
        "willmore",
        "total_gaussian_curvature",
        "reduced_volume",
    ):
        assert key in result
    assert result["area"] == pytest.approx(48.8821463, rel=1e-9)
    assert result["fields"] == ["g"]


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (None, "no such shape file"),
        ("n_shapes = 1\nL_max = 1\n", "truncated header"),
        ("n_shapes = 1\nL_max = 0\nn_components = 3\nx\ty\tz\nnan 0 0\n", ":5: NaN"),
    ],
)
def test_bad_input_is_one_line_without_traceback(tmp_path, content, message):
    path = tmp_path / "bad.shp3"
    if content is not None:
        path.write_text(content)
    out = run("measure", path, "--json")
    assert out.returncode == 2
    assert message in out.stderr and "Traceback" not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_synthetic_export_align(tmp_path):
    out = run("synthetic", "-o", tmp_path, "--lmax", "10", "--n-nuclei", "600")
    assert out.returncode == 0, out.stderr
    shape = tmp_path / "embryo.shp3"
    assert (tmp_path / "nuclei.csv").is_file() and (tmp_path / "embryo.shp3.json").is_file()
    out = run("export", shape, "-o", tmp_path / "embryo.vtk", "--level", "3")
    assert out.returncode == 0, out.stderr
    mesh = meshio.read(tmp_path / "embryo.vtk")
    assert {"sna", "mean_curvature", "normal"} <= set(mesh.point_data)
    v = mesh.points[mesh.cells_dict["triangle"]]
    volume = np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6
    measured = json.loads(run("measure", shape, "--json").stdout)["volume"]
    assert volume == pytest.approx(measured, rel=0.02)  # outward faces on a 1,280-triangle mesh
    out = run("align", shape, "-o", tmp_path / "a.shp3", "--ventral-field", "sna", "--mirror")
    assert out.returncode == 0, out.stderr
    out = run("align", shape, "-o", tmp_path / "b.shp3", "--ventral-field", "nope")
    assert out.returncode == 2 and "no field 'nope'" in out.stderr


def test_predict_takes_the_mirror_projection_the_simulation_used(tmp_path):
    from spharm_mech.surface.align import mirror_mask, symmetrize
    from spharm_mech.synthetic.embryo import egg_outline

    egg = egg_outline(4)
    egg[~mirror_mask(4)] += 2.0  # a mirror-asymmetric outline (um)
    ref = write_shp3(SHShape(egg), tmp_path / "activity.shp3")
    step = symmetrize(SHShape(egg))  # what a mirror: true run deforms ...
    step = SHShape(step.coeffs * 1.01, {}, {"simulation": {"mirror": True}})  # ... and records
    step_file = write_shp3(step, tmp_path / "shape.shp3")
    for flag, mirrored, source in (([], True, "sidecar"), (["--no-mirror"], False, "given")):
        out = run("predict", ref, step_file, "-o", tmp_path / "p", "--level", "2", *flag)
        assert out.returncode == 0, out.stderr
        ind = json.loads((tmp_path / "p" / "indicators.json").read_text())
        assert ind["reference_mirrored"] is mirrored and ind["mirror_source"] == source
        assert ind["reference"] == str(ref)
