"""The exact self-intersection test (spharm_mech.surface.intersection) against hand-made
triangle pairs with known answers and, pair for pair, against open3d's own test."""

from __future__ import annotations

import numpy as np
import pytest

from spharm_mech.surface.intersection import (
    candidate_pairs,
    self_intersecting_triangles,
    triangles_intersect,
)
from spharm_mech.surface.triangulate import icosphere

UNIT = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def _pair(b: np.ndarray) -> bool:
    return bool(triangles_intersect(UNIT[None], np.asarray(b, float)[None])[0])


@pytest.mark.parametrize(
    ("other", "expected"),
    [
        # pierces the unit triangle's interior through (0.2, 0.2, 0)
        ([[0.2, 0.2, -1.0], [0.2, 0.2, 1.0], [0.2, 1.5, 1.0]], True),
        # the same triangle lifted above the plane
        ([[0.2, 0.2, 0.1], [0.2, 0.2, 1.0], [0.2, 1.5, 1.0]], False),
        # crosses the plane, but beyond the hypotenuse x + y = 1
        ([[0.8, 0.8, -1.0], [0.8, 0.8, 1.0], [0.8, 1.5, 1.0]], False),
        # coplanar and overlapping
        ([[0.2, 0.2, 0.0], [1.2, 0.2, 0.0], [0.2, 1.2, 0.0]], True),
        # coplanar, disjoint (only an in-plane edge normal separates them)
        ([[0.6, 0.6, 0.0], [1.6, 0.6, 0.0], [0.6, 1.6, 0.0]], False),
        # parallel plane
        ([[0.0, 0.0, 0.5], [1.0, 0.0, 0.5], [0.0, 1.0, 0.5]], False),
        # edge through edge: the x axis segment [0.5, 0.5] region crossed by a vertical edge
        ([[0.5, -0.5, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 1.0]], True),
    ],
)
def test_pairs_with_known_answers(other, expected) -> None:
    assert _pair(other) is expected


def _dented_sphere(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A radius-100 icosphere with a Gaussian dent pushed in far enough to cross the
    other side (or not), plus noise: meshes with and without self-intersections."""
    rng = np.random.default_rng(seed)
    verts, faces = icosphere(4)
    verts = 100.0 * verts
    centre = verts[rng.integers(len(verts))]
    width = rng.uniform(15.0, 40.0)
    depth = rng.uniform(60.0, 260.0)
    weight = np.exp(-((np.linalg.norm(verts - centre, axis=1) / width) ** 2))
    verts = verts - weight[:, None] * (centre / 100.0) * depth
    return verts + rng.normal(scale=0.5, size=verts.shape), faces


def _sorted_pairs(pairs: np.ndarray) -> np.ndarray:
    pairs = np.sort(np.asarray(pairs, dtype=np.int64).reshape(-1, 2), axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def test_same_pairs_as_open3d() -> None:
    """On dented, noisy spheres (some crossing themselves, some not) every intersecting
    pair equals open3d's brute-force answer (which skips pairs sharing a vertex too)."""
    o3d = pytest.importorskip("open3d")
    crossing = 0
    for seed in range(8):
        verts, faces = _dented_sphere(seed)
        mesh = o3d.geometry.TriangleMesh(
            o3d.utility.Vector3dVector(verts), o3d.utility.Vector3iVector(faces.astype(np.int32))
        )
        expected = _sorted_pairs(np.asarray(mesh.get_self_intersecting_triangles()))
        found = self_intersecting_triangles(verts, faces)
        np.testing.assert_array_equal(found, expected)
        crossing += len(expected) > 0
    assert 0 < crossing < 8  # both kinds of mesh were tested


def test_broad_phase_keeps_pairs_of_stretched_triangles() -> None:
    """One needle-like triangle across the mesh: its pairs with small triangles far from
    its centroid are still candidates (the radius groups), and the crossing is found."""
    verts, faces = icosphere(3)
    verts = 100.0 * verts
    # a long thin triangle through the sphere, from outside one pole to outside the other
    extra = np.array([[0.0, 0.0, -150.0], [0.0, 0.0, 150.0], [0.0, 1.0, 150.0]])
    verts = np.vstack([verts, extra])
    n = len(verts)
    faces = np.vstack([faces, [[n - 3, n - 2, n - 1]]])
    pairs = self_intersecting_triangles(verts, faces)
    needle = len(faces) - 1
    assert np.any(pairs == needle)
    # it crosses the sphere at both poles: triangles near (0, 0, ±100) only
    others = np.unique(pairs[pairs != needle])
    z = verts[faces[others]].mean(axis=1)[:, 2]
    assert np.all(np.abs(z) > 90.0)
    assert {np.sign(v) for v in z} == {-1.0, 1.0}


def test_clean_sphere_has_no_pairs_and_excludes_neighbours() -> None:
    verts, faces = icosphere(4)
    assert self_intersecting_triangles(verts, faces).shape == (0, 2)
    pairs = candidate_pairs(verts, faces)
    shared = (faces[pairs[:, 0]][:, :, None] == faces[pairs[:, 1]][:, None, :]).any(axis=(1, 2))
    assert not shared.any()
