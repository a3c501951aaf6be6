"""The samples table's ``shape`` column: an SH shape entering at the canonical pose."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spharm_mech import workflow_config as wc
from spharm_mech.fit.config import ReconstructConfig
from spharm_mech.io.shp3 import read_shp3, write_shp3
from spharm_mech.stages.from_shape import from_shape
from spharm_mech.surface.align import transform_object
from spharm_mech.synthetic.embryo import synthetic_embryo


def assert_same_surface_and_sna(shape, reference) -> None:
    """The same outline up to a translation and the same sna field, at the same (θ, φ)."""
    theta = np.linspace(0.1, 3.0, 9)
    phi = np.linspace(0.0, 6.2, 9)
    p_shape = shape.positions(theta, phi) - shape.coeffs[0]
    p_ref = reference.positions(theta, phi) - reference.coeffs[0]
    np.testing.assert_allclose(p_shape, p_ref, atol=1e-6 * np.abs(p_ref).max())
    np.testing.assert_allclose(
        shape.field_values("sna", theta, phi), reference.field_values("sna", theta, phi), atol=1e-8
    )


def test_field_names_from_a_hand_written_header(tmp_path):
    path = tmp_path / "a.shp3"
    header = "n_shapes = 1\nL_max = 0\nn_components = 5\nx\ty\tz\tsna__6\thbP__6]\n\n"
    path.write_text(header + "1 2 3 4 5\n")
    assert wc.shp3_field_names(path) == ["sna__6", "hbP__6"]
    bad = tmp_path / "b.shp3"
    bad.write_text("n_shapes = 1\n")
    with pytest.raises(wc.WorkflowConfigError, match="no tag line"):
        wc.shp3_field_names(bad)


def test_samples_table_takes_exactly_one_source(tmp_path):
    path = tmp_path / "a.shp3"
    path.write_text("n_shapes = 1\nL_max = 0\nn_components = 4\nx\ty\tz\tdorsal\n1 2 3 4\n")
    (row,) = wc.check_samples([{"sample": "s", "shape": "{data_dir}/a.shp3"}], tmp_path)
    assert row["shape"] == str(path) and wc.sample_genes(row) == ["dorsal"]
    with pytest.raises(wc.WorkflowConfigError, match="exactly one of 'points', 'mesh' or 'shape'"):
        wc.check_samples([{"sample": "s", "shape": str(path), "points": "synthetic"}], tmp_path)
    with pytest.raises(wc.WorkflowConfigError, match="shape file .*missing.shp3 not found"):
        wc.check_samples([{"sample": "s", "shape": str(tmp_path / "missing.shp3")}], tmp_path)


def test_a_rotated_shifted_shape_is_put_back_in_the_canonical_pose(tmp_path):
    """The synthetic embryo (canonical: anterior −x, ventral −z) moved by a known rigid
    motion comes back: the recorded rotation is the motion's inverse, the outline's
    positions are the original ones (same parameterisation after alignment), the gene
    fields follow, and a finer lmax is truncated."""
    truth = synthetic_embryo(lmax=10, n_nuclei=600).shape
    rot = Rotation.from_euler("xyz", [30, -50, 110], degrees=True).as_matrix()
    moved = transform_object(truth, rot, np.array([10.0, -20.0, 5.0]))
    src = write_shp3(moved, tmp_path / "moved.shp3")
    out = from_shape(src, tmp_path / "shape.shp3", config=ReconstructConfig(lmax=8))
    back = read_shp3(tmp_path / "shape.shp3")
    assert back.lmax == 8 and back.metadata["source_shape"]["lmax"] == 10
    alignment = back.metadata["alignment"]
    np.testing.assert_allclose(np.array(alignment["rotation"]) @ rot, np.eye(3), atol=1e-6)
    assert alignment["ventral_field"] == "sna" and alignment["anterior_field"] == "Dfd"
    assert_same_surface_and_sna(out, truth.truncate(8))


def test_a_coarser_shape_is_zero_padded_to_lmax_after_alignment(tmp_path):
    """lmax above the file's degree: the same surface and fields (those of the known
    shape before the rigid motion), aligned on the data's own degrees, with exact zeros
    above them; the sidecar keeps the file's degree."""
    truth = synthetic_embryo(lmax=6, n_nuclei=600).shape
    rot = Rotation.from_euler("xyz", [-20, 40, 75], degrees=True).as_matrix()
    moved = transform_object(truth, rot, np.array([-5.0, 8.0, 2.0]))
    src = write_shp3(moved, tmp_path / "moved.shp3")
    out = from_shape(src, tmp_path / "shape.shp3", config=ReconstructConfig(lmax=10))
    back = read_shp3(tmp_path / "shape.shp3")
    assert out.lmax == back.lmax == 10 and back.metadata["source_shape"]["lmax"] == 6
    n6 = (6 + 1) ** 2
    assert np.all(back.coeffs[n6:] == 0.0) and np.any(back.coeffs[:n6] != 0.0)
    assert all(np.all(values[n6:] == 0.0) for values in back.fields.values())
    assert_same_surface_and_sna(back, truth)
    # the same transform as at the data's degree: padding does not enter the alignment
    same = from_shape(src, tmp_path / "shape6.shp3", config=ReconstructConfig(lmax=6))
    np.testing.assert_allclose(
        back.metadata["alignment"]["rotation"], same.metadata["alignment"]["rotation"], atol=1e-12
    )
