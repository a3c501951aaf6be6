"""Mesh geometry (spharm_mech.surface.mesh) and mesh export against closed forms."""

from __future__ import annotations

import meshio
import numpy as np
import pytest

from spharm_mech.conventions import coefficient_index
from spharm_mech.io.mesh import export_shape
from spharm_mech.surface.shape import SHShape


def sphere(radius: float, lmax: int = 1) -> SHShape:
    """x = r sinθ cosφ, y = r sinθ sinφ, z = r cosθ: exactly degree 1 (4π: coefficient r/√3)."""
    co = np.zeros(((lmax + 1) ** 2, 3))
    rows = [coefficient_index(1, 1), coefficient_index(1, -1), coefficient_index(1, 0)]
    co[rows, [0, 1, 2]] = radius / np.sqrt(3.0)
    return SHShape(co)


def test_export_with_reference_writes_the_displacement_of_an_inflated_sphere(tmp_path):
    # a sphere of radius 10 inflated to 12 at fixed (θ, φ): every material point moves
    # 2 µm along the outward normal, whatever the triangulation
    path = export_shape(sphere(12.0, lmax=3), tmp_path / "m.vtk", level=2, reference=sphere(10.0))
    mesh = meshio.read(path)
    data = mesh.point_data
    r = np.linalg.norm(mesh.points, axis=1)
    np.testing.assert_allclose(r, 12.0, rtol=1e-12)
    np.testing.assert_allclose(data["displacement_normal"], 2.0, atol=1e-9)
    np.testing.assert_allclose(data["displacement_magnitude"], 2.0, atol=1e-9)
    np.testing.assert_allclose(data["displacement"], mesh.points / 6.0, atol=1e-9)
    np.testing.assert_allclose(data["mean_curvature"], 1 / 12.0, rtol=1e-9)
    plain = meshio.read(export_shape(sphere(12.0), tmp_path / "p.vtk", level=2))
    assert "displacement" not in plain.point_data and "normal" in plain.point_data


# -- surface.mesh against hand-built meshes ------------------------------------------------
def unit_cube() -> tuple[np.ndarray, np.ndarray]:
    """The unit cube [0, 1]³ as 12 outward (counter-clockwise from outside) triangles."""
    verts = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    return verts, faces


def torus(n: int = 8, m: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """An n × m quad grid on a torus, split into triangles (Euler characteristic 0)."""
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    a, b = 2 * np.pi * i.ravel() / n, 2 * np.pi * j.ravel() / m
    verts = np.column_stack([(3 + np.cos(b)) * np.cos(a), (3 + np.cos(b)) * np.sin(a), np.sin(b)])
    idx = lambda p, q: (p % n) * m + (q % m)  # noqa: E731
    faces = [(idx(p, q), idx(p + 1, q), idx(p + 1, q + 1)) for p in range(n) for q in range(m)]
    faces += [(idx(p, q), idx(p + 1, q + 1), idx(p, q + 1)) for p in range(n) for q in range(m)]
    return verts, np.array(faces)


def test_cube_area_volume_and_topology():
    from spharm_mech.surface.mesh import (
        edge_stats,
        euler_characteristic,
        face_areas,
        mesh_area,
        n_components,
        signed_volume,
        vertex_areas,
    )

    verts, faces = unit_cube()
    np.testing.assert_allclose(face_areas(verts, faces), 0.5, rtol=1e-15)
    assert mesh_area(verts, faces) == pytest.approx(6.0, rel=1e-15)
    assert vertex_areas(verts, faces).sum() == pytest.approx(6.0, rel=1e-15)
    # the divergence theorem does not care where the origin is
    assert signed_volume(verts + [10.0, -3.0, 7.0], faces) == pytest.approx(1.0, rel=1e-12)
    assert signed_volume(verts, faces[:, ::-1]) == pytest.approx(-1.0, rel=1e-15)
    es = edge_stats(faces)
    assert len(es["edges"]) == 18 and es["n_boundary"] == 0 and es["n_misoriented"] == 0
    assert euler_characteristic(faces) == 2 and n_components(len(verts), faces) == 1
    # two disjoint cubes: two components, χ = 4; an open cube (one side removed): χ = 1
    two = np.vstack([faces, faces + len(verts)])
    assert n_components(2 * len(verts), two) == 2 and euler_characteristic(two) == 4
    open_cube = faces[2:]
    assert edge_stats(open_cube)["n_boundary"] == 4 and euler_characteristic(open_cube) == 1
    # one face flipped: its three half-edges now repeat their neighbours'
    flipped = faces.copy()
    flipped[0] = flipped[0, ::-1]
    assert edge_stats(flipped)["n_misoriented"] == 3


def test_torus_is_genus_one_and_refused_by_the_genus0_check():
    from spharm_mech.parameterize._geometry import check_closed_genus0
    from spharm_mech.surface.mesh import euler_characteristic

    verts, faces = torus()
    assert euler_characteristic(faces) == 0
    with pytest.raises(ValueError, match="Euler characteristic is 0"):
        check_closed_genus0(verts, faces)
    check_closed_genus0(*unit_cube())  # a closed outward genus-0 mesh passes


def test_triangle_quality_and_median_spacing():
    from spharm_mech.surface.mesh import median_spacing, triangle_quality

    equilateral = np.array([[0, 0, 0], [1, 0, 0], [0.5, np.sqrt(3) / 2, 0]])
    right = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]])  # 4√3 · ½ / (1 + 1 + 2) = √3/2
    q = triangle_quality(np.vstack([equilateral, right]), np.array([[0, 1, 2], [3, 4, 5]]))
    np.testing.assert_allclose(q, [1.0, np.sqrt(3) / 2], rtol=1e-12)
    grid = np.stack(np.meshgrid(*(np.arange(5) * 2.5,) * 3), -1).reshape(-1, 3)
    assert median_spacing(grid) == pytest.approx(2.5, rel=1e-12)
