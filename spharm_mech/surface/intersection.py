"""Exact self-intersection test of a triangle mesh: which pairs of triangles cross.

The end-of-step verification of the shell (no tissue passes through itself,
docs/architecture.md "Constraints") runs this on the deformed shell's level-5 mesh
(20,480 triangles) after every γ step and every bisection step. open3d's
``TriangleMesh.get_self_intersecting_triangles`` answers the same question but tests all
F²/2 pairs (0.8 s on that mesh, every step); here a k-d tree on the triangles' centroids
keeps only pairs whose bounding spheres overlap, and the exact test runs on those
(~30 ms). The semantics are open3d's, which the tests compare against: pairs of
triangles that share no vertex and have a common point.

The exact test is the separating-axis theorem for two triangles: they are disjoint if
and only if one of 17 axes separates their projections — the two face normals, the nine
edge-edge cross products and, for coplanar triangles, the six in-plane edge normals.
All pairs are tested at once (vectorised numpy, in blocks to bound memory).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from spharm_mech.surface.mesh import cross

#: candidate pairs tested per block (17 axes × 6 projections each: ~100 MB per block)
_BLOCK = 100_000


def candidate_pairs(verts: NDArray[np.float64], faces: NDArray[np.int64]) -> NDArray[np.int64]:
    """Pairs (P, 2), ``i < j``, of triangles sharing no vertex whose bounding boxes overlap.

    Parameters
    ----------
    verts : (V, 3) float
        Vertex positions (any length unit).
    faces : (F, 3) int
        Triangle vertex indices.

    Returns
    -------
    (P, 2) int
        Every pair that can intersect is among them (bounding spheres about the
        centroids, then axis-aligned boxes).
    """
    tri = np.asarray(verts, dtype=float)[np.asarray(faces)]
    centre = tri.mean(axis=1)
    radius = np.linalg.norm(tri - centre[:, None], axis=2).max(axis=1)
    i, j = _sphere_pairs(centre, radius)
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    keep = np.all((lo[i] <= hi[j]) & (lo[j] <= hi[i]), axis=1)
    i, j = i[keep], j[keep]
    f = np.asarray(faces)
    shared = (f[i][:, :, None] == f[j][:, None, :]).any(axis=(1, 2))
    out = np.stack([i[~shared], j[~shared]], axis=1).astype(np.int64)
    out.sort(axis=1)
    return out


def _sphere_pairs(
    centre: NDArray[np.float64], radius: NDArray[np.float64]
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Pairs ``i < j`` with overlapping spheres, ``|c_i - c_j| <= r_i + r_j``.

    One query radius for all (twice the largest sphere) would return nearly all pairs
    once a step stretches a few triangles; so the spheres are grouped by radius (factors
    of 2), and each group is searched within itself and against the smaller groups with
    that group's own reach.
    """
    group = np.floor(np.log2(np.maximum(radius, 1e-300) / max(radius.min(), 1e-300)))
    found_i, found_j = [], []
    for g in np.unique(group):
        members, lower = np.flatnonzero(group == g), np.flatnonzero(group < g)
        tree, reach = cKDTree(centre[members]), radius[members].max()
        within = tree.query_pairs(2.0 * reach, output_type="ndarray")
        found_i.append(members[within[:, 0]])
        found_j.append(members[within[:, 1]])
        if len(lower):
            across = cKDTree(centre[lower]).sparse_distance_matrix(
                tree, reach + radius[lower].max(), output_type="ndarray"
            )
            found_i.append(lower[across["i"]])
            found_j.append(members[across["j"]])
    i = np.concatenate(found_i) if found_i else np.empty(0, dtype=np.int64)
    j = np.concatenate(found_j) if found_j else np.empty(0, dtype=np.int64)
    keep = np.linalg.norm(centre[i] - centre[j], axis=1) <= radius[i] + radius[j]
    return i[keep], j[keep]


def triangles_intersect(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether triangle ``a[k]`` and triangle ``b[k]`` have a common point (closed sets).

    Parameters
    ----------
    a, b : (P, 3, 3) float
        Vertices of the triangles (``[pair, vertex, xyz]``).

    Returns
    -------
    (P,) bool
    """
    ea = np.roll(a, -1, axis=1) - a  # edges p0→p1, p1→p2, p2→p0
    eb = np.roll(b, -1, axis=1) - b
    na = cross(ea[:, 0], ea[:, 1])
    nb = cross(eb[:, 0], eb[:, 1])
    axes = [na, nb]
    axes += [cross(ea[:, m], eb[:, n]) for m in range(3) for n in range(3)]
    axes += [cross(na, ea[:, m]) for m in range(3)] + [cross(nb, eb[:, n]) for n in range(3)]
    axis = np.stack(axes, axis=1)  # (P, 17, 3)
    pa = np.einsum("pkd,pvd->pkv", axis, a)
    pb = np.einsum("pkd,pvd->pkv", axis, b)
    # a zero axis (parallel edges) projects both to 0 and separates nothing, as it should
    separated = (pa.max(axis=2) < pb.min(axis=2)) | (pb.max(axis=2) < pa.min(axis=2))
    return ~separated.any(axis=1)


def self_intersecting_triangles(
    verts: NDArray[np.float64], faces: NDArray[np.int64]
) -> NDArray[np.int64]:
    """Pairs (M, 2) of triangles, sharing no vertex, that intersect each other.

    Parameters
    ----------
    verts : (V, 3) float
        Vertex positions (any length unit).
    faces : (F, 3) int
        Triangle vertex indices.

    Returns
    -------
    (M, 2) int
        Triangle indices, ``i < j``, rows sorted; empty (0, 2) for a mesh free of
        self-intersections.
    """
    verts = np.asarray(verts, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    if len(faces) < 2:
        return np.empty((0, 2), dtype=np.int64)
    pairs = candidate_pairs(verts, faces)
    hits = [
        block[triangles_intersect(verts[faces[block[:, 0]]], verts[faces[block[:, 1]]])]
        for block in (pairs[k : k + _BLOCK] for k in range(0, len(pairs), _BLOCK))
    ]
    out = np.concatenate(hits) if hits else np.empty((0, 2), dtype=np.int64)
    return out[np.lexsort((out[:, 1], out[:, 0]))]
