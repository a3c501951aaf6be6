"""Mesh geometry (spharm_mech.surface.mesh) and mesh export against closed forms."""

from __future__ import annotations

import meshio
import numpy as np

from spharm_mech.conventions import coefficient_index
from spharm_mech.io.mesh import export_shape
from spharm_mech.surface.shape import SHShape


def ellipsoid(a: float, b: float, c: float, lmax: int = 1) -> SHShape:
    """x = a sinθ cosφ, y = b sinθ sinφ, z = c cosθ: exactly degree 1 (4π: coefficient r/√3)."""
    co = np.zeros(((lmax + 1) ** 2, 3))
    co[coefficient_index(1, 1), 0] = a / np.sqrt(3.0)
    co[coefficient_index(1, -1), 1] = b / np.sqrt(3.0)
    co[coefficient_index(1, 0), 2] = c / np.sqrt(3.0)
    return SHShape(co)


def test_export_with_reference_writes_the_displacement_of_an_inflated_sphere(tmp_path):
    # a sphere of radius 10 inflated to 12 at fixed (θ, φ): every material point moves
    # 2 µm along the outward normal, whatever the triangulation
    path = export_shape(ellipsoid(12, 12, 12, lmax=3), tmp_path / "m.vtk", level=2,
                        reference=ellipsoid(10, 10, 10))
    mesh = meshio.read(path)
    data = mesh.point_data
    r = np.linalg.norm(mesh.points, axis=1)
    np.testing.assert_allclose(r, 12.0, rtol=1e-12)
    np.testing.assert_allclose(data["displacement_normal"], 2.0, atol=1e-9)
    np.testing.assert_allclose(data["displacement_magnitude"], 2.0, atol=1e-9)
    np.testing.assert_allclose(data["displacement"], mesh.points / 6.0, atol=1e-9)
    np.testing.assert_allclose(data["mean_curvature"], 1 / 12.0, rtol=1e-9)
    plain = meshio.read(export_shape(ellipsoid(12, 12, 12), tmp_path / "p.vtk", level=2))
    assert "displacement" not in plain.point_data and "normal" in plain.point_data
