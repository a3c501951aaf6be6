"""Triangle-mesh geometry, stated once: areas, volume, edges, Euler characteristic, spacing.

Every stage that holds a triangle mesh measures it here: the surfacing
(:mod:`spharm_mech.reconstruct`), the sphere maps (:mod:`spharm_mech.parameterize`), the
SH fit (:mod:`spharm_mech.fit`), the synthetic observations and the input inspection.
All functions take ``verts : (V, 3) float`` (any length unit, µm in this package) and
``faces : (F, 3) int`` (vertex indices, counter-clockwise seen from outside), are
vectorised (no Python loop over vertices or faces) and need numpy/scipy only.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import sparse
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Row-wise cross product of two (N, 3) arrays (faster than ``np.cross`` here)."""
    out = np.empty_like(a)
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def face_areas(verts: FloatArray, faces: IntArray) -> FloatArray:
    """Unsigned area of each triangle.

    Parameters
    ----------
    verts : (V, 3) float
        Vertex positions (any length unit).
    faces : (F, 3) int
        Triangle vertex indices.

    Returns
    -------
    (F,) float
        Triangle areas, in the square of the unit of ``verts``.
    """
    a, b, c = (verts[faces[:, k]] for k in range(3))
    return 0.5 * np.linalg.norm(cross(b - a, c - a), axis=1)


def vertex_areas(verts: FloatArray, faces: IntArray) -> FloatArray:
    """Barycentric vertex areas: one third of the area of each adjacent triangle.

    Returns
    -------
    (V,) float
        Vertex areas (unit of ``verts`` squared); they sum to the total surface area.
    """
    third = np.repeat(face_areas(verts, faces) / 3.0, 3)
    return np.bincount(np.ravel(faces), weights=third, minlength=len(verts))


def mesh_area(verts: FloatArray, faces: IntArray) -> float:
    """Total surface area of a triangle mesh (unit of ``verts`` squared, µm²)."""
    return float(face_areas(verts, faces).sum())


def signed_volumes(points: FloatArray, faces: IntArray) -> FloatArray:
    """``det(a, b, c)`` per triangle: six times the signed volume of (0, a, b, c).

    For points on the unit sphere it is positive iff the triangle is
    counter-clockwise seen from outside.

    Returns
    -------
    (F,) float
    """
    a, b, c = (points[faces[:, k]] for k in range(3))
    return np.einsum("ij,ij->i", a, cross(b, c))


def signed_volume(verts: FloatArray, faces: IntArray) -> float:
    """Enclosed signed volume (unit of ``verts`` cubed, µm³); positive for outward faces.

    Exact for a closed mesh wherever the origin is (the divergence theorem).
    """
    return float(signed_volumes(verts, faces).sum() / 6.0)


def triangle_quality(verts: FloatArray, faces: IntArray) -> FloatArray:
    """Per-triangle quality ``q = 4√3 A / Σ ℓ²`` (1 = equilateral, 0 = degenerate).

    Returns
    -------
    (F,) float ndarray
    """
    v = verts[faces]
    e = np.stack([v[:, 1] - v[:, 0], v[:, 2] - v[:, 1], v[:, 0] - v[:, 2]], axis=1)
    area = 0.5 * np.linalg.norm(np.cross(e[:, 0], -e[:, 2]), axis=1)
    return 4.0 * np.sqrt(3.0) * area / np.maximum((e**2).sum(axis=(1, 2)), 1e-300)


def edge_stats(faces: IntArray) -> dict[str, np.ndarray | int]:
    """Undirected/directed edge incidence of a triangle list.

    Returns
    -------
    dict with
        ``edges`` (E, 2) int — unique undirected edges (sorted pairs);
        ``counts`` (E,) int — faces per undirected edge;
        ``n_boundary`` — edges used once; ``n_nonmanifold`` — edges used > 2 times;
        ``n_misoriented`` — directed half-edges occurring more than once
        (neighbouring faces with inconsistent winding).
    """
    he = np.asarray(faces)[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    und = np.sort(he, axis=1)
    edges, counts = np.unique(und, axis=0, return_counts=True)
    _, dcounts = np.unique(he, axis=0, return_counts=True)
    return {
        "edges": edges,
        "counts": counts,
        "n_boundary": int((counts == 1).sum()),
        "n_nonmanifold": int((counts > 2).sum()),
        "n_misoriented": int((dcounts > 1).sum()),
    }


def n_components(n_verts: int, faces: IntArray) -> int:
    """Connected components of the faces (through shared vertices; unused vertices ignored)."""
    faces = np.asarray(faces)
    used = np.unique(faces)
    he = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    g = sparse.coo_matrix((np.ones(len(he)), (he[:, 0], he[:, 1])), shape=(n_verts, n_verts))
    _, labels = connected_components(g, directed=False)
    return int(len(np.unique(labels[used])))


def euler_characteristic(faces: IntArray, n_edges: int | None = None) -> int:
    """``V − E + F`` over the vertices the faces use (2 for one closed genus-0 surface).

    Parameters
    ----------
    faces : (F, 3) int
    n_edges : int, optional
        Undirected edge count if already known (``len(edge_stats(faces)["edges"])``).

    Returns
    -------
    int
        For a manifold surface of C components, genus g and b boundary loops,
        ``2C − 2g − b``.
    """
    if n_edges is None:
        n_edges = len(edge_stats(faces)["edges"])
    return int(len(np.unique(faces)) - n_edges + len(faces))


def median_spacing(xyz: FloatArray) -> float:
    """Median distance from each point to its nearest other point (unit of ``xyz``, µm).

    Parameters
    ----------
    xyz : (N, 3) float
        N ≥ 2 points.
    """
    d, _ = cKDTree(xyz).query(xyz, k=2)
    return float(np.median(d[:, 1]))


__all__ = [
    "cross",
    "edge_stats",
    "euler_characteristic",
    "face_areas",
    "median_spacing",
    "mesh_area",
    "n_components",
    "signed_volume",
    "signed_volumes",
    "triangle_quality",
    "vertex_areas",
]
