"""Shape measures against independent ellipsoid values and the sphere.

Ellipsoid values: docs/architecture.md, "Reference values".
"""

from __future__ import annotations

import numpy as np
import pytest

from spharm_mech.conventions import coefficient_index
from spharm_mech.surface.shape import SHShape

# semi-axes a, b, c → area, ∮H dA, ∮H² dA / 4π (computed independently of our code)
ELLIPSOIDS = [
    ((1, 1, 2), 21.47843533, 17.34376541, 1.2295997881),
    ((1, 1, 0.5), 8.671882703, 10.73921766, 1.3450432495),
    ((3, 2, 1), 48.8821463, 26.40485739, 1.6889861666),
    ((250, 100, 100), 261518.3638, 2000.445092, 1.4005485077),
]


def ellipsoid(a: float, b: float, c: float, lmax: int = 1) -> SHShape:
    """x = a sinθcosφ, y = b sinθsinφ, z = c cosθ: exactly degree 1, coefficient a/√3."""
    coeffs = np.zeros(((lmax + 1) ** 2, 3))
    coeffs[coefficient_index(1, 1), 0] = a / np.sqrt(3)
    coeffs[coefficient_index(1, -1), 1] = b / np.sqrt(3)
    coeffs[coefficient_index(1, 0), 2] = c / np.sqrt(3)
    return SHShape(coeffs)


@pytest.mark.parametrize(("axes", "area", "h_int", "willmore"), ELLIPSOIDS)
def test_ellipsoid_measures(axes, area, h_int, willmore):
    m = ellipsoid(*axes).measure()
    # the table's values carry 10 significant digits
    assert m["area"] == pytest.approx(area, rel=1e-9)
    assert m["mean_curvature_integral"] == pytest.approx(h_int, rel=1e-9)
    assert m["willmore"] == pytest.approx(willmore, rel=1e-9)
    assert m["volume"] == pytest.approx(4 * np.pi * np.prod(axes) / 3, rel=1e-12)
    assert abs(m["total_gaussian_curvature"] - 1.0) < 1e-10


def test_measures_do_not_depend_on_handedness():
    right = ellipsoid(3, 2, 1)
    left = right.copy()
    left.coeffs[:, 1] *= -1.0  # mirror y: a left-handed parameterisation of the mirrored shape
    m_r, m_l = right.measure(), left.measure()
    for key in ("area", "volume", "mean_curvature_integral", "willmore"):
        assert m_l[key] == pytest.approx(m_r[key], rel=1e-12)
    geo = left.geometry()
    assert geo.orientation == -1
    assert np.all(np.einsum("ijk,ijk->ij", geo.normal, geo.position) > 0)  # outward


def test_sphere_pointwise_curvature_sign():
    r = 7.0
    geo = ellipsoid(r, r, r).geometry()
    np.testing.assert_allclose(geo.mean_curvature, 1.0 / r, rtol=1e-12)
    np.testing.assert_allclose(geo.gaussian_curvature, 1.0 / r**2, rtol=1e-12)
    np.testing.assert_allclose(geo.E, r**2, rtol=1e-12)
    np.testing.assert_allclose(geo.F, 0.0, atol=1e-10)


def test_pointwise_geometry_matches_grid_geometry():
    shape = ellipsoid(3, 2, 1, lmax=4)
    shape.coeffs[coefficient_index(2, 0), 2] = 0.3
    grid = shape.geometry()
    theta, phi = grid.grid.mesh()
    local = shape.local_geometry_at(theta.ravel()[::37], phi.ravel()[::37])
    np.testing.assert_allclose(
        local["mean_curvature"], grid.mean_curvature.ravel()[::37], rtol=1e-10
    )


def test_truncate_and_triangulate():
    shape = ellipsoid(3, 2, 1, lmax=6)
    assert shape.truncate(1).lmax == 1
    assert shape.truncate(8).measure()["area"] == pytest.approx(48.8821463, rel=1e-9)
    tri = shape.triangulate(4)
    v = tri.verts[tri.faces]
    volume = np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6
    assert volume == pytest.approx(4 * np.pi * 6 / 3, rel=5e-3)  # outward faces, fine mesh
    assert len(tri.verts) - len(tri.faces) / 2 == 2  # Euler characteristic (V − E + F, E = 3F/2)


def test_reduced_volume_and_field_shape_check():
    assert ellipsoid(2, 2, 2).measure()["reduced_volume"] == pytest.approx(1.0, rel=1e-12)
    with pytest.raises(ValueError, match="field 'g'"):
        SHShape(np.zeros((4, 3)), {"g": np.zeros(3)})


@pytest.mark.parametrize("axes", [(3.0, 2.0, 1.0), (50.0, 40.0, 30.0)])
def test_normals_at_scattered_points_are_the_ellipsoids(axes):
    """Outward normals at scattered (θ, φ), poles included, against ∇(x²/a² + y²/b² + z²/c²)."""
    shape = ellipsoid(*axes, lmax=4)
    rng = np.random.default_rng(5)
    theta = np.concatenate([[0.0, np.pi], np.arccos(rng.uniform(-1, 1, 200))])
    phi = rng.uniform(0, 2 * np.pi, theta.size)
    p = shape.positions(theta, phi)
    expected = p / np.asarray(axes) ** 2
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    normals = shape.normals_at(theta, phi)
    assert np.abs(normals - expected).max() < 1e-5  # the poles are nudged by 1e-6 rad
    assert np.abs(normals[2:] - expected[2:]).max() < 1e-12
    local = shape.local_geometry_at(theta, phi)["normal"]
    assert np.abs(normals - local).max() < 1e-14
