"""Tidying and smoothing triangle meshes: winding, clean-up, decimation, tangential relaxation.

The uniform vertex adjacency (:func:`vertex_adjacency`) is shared with the hole
filling's Laplacian relaxation (:mod:`spharm_mech.reconstruct.holes`).
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

from spharm_mech.reconstruct.mesh_io import from_open3d, to_open3d
from spharm_mech.surface.mesh import edge_stats, signed_volume

__all__ = ["clean_mesh", "orient_outward", "relax_tangential", "vertex_adjacency"]


def vertex_adjacency(faces: np.ndarray, n: int) -> tuple[sparse.csr_matrix, np.ndarray]:
    """Symmetric 0/1 vertex adjacency of a triangle mesh and each vertex's degree.

    Parameters
    ----------
    faces : (F, 3) int ndarray
    n : int
        Number of vertices.

    Returns
    -------
    A : (n, n) float CSR matrix
        1 where two vertices share an edge.
    deg : (n,) float ndarray
        Neighbours per vertex, at least 1 (isolated vertices average to themselves).
    """
    he = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    A = sparse.coo_matrix((np.ones(len(he)), (he[:, 0], he[:, 1])), shape=(n, n)).tocsr()
    A = ((A + A.T) > 0).astype(float)
    deg = np.maximum(np.asarray(A.sum(axis=1)).ravel(), 1.0)
    return A, deg


def orient_outward(verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Flip the winding of a closed, consistently wound mesh if its volume is negative."""
    return faces[:, ::-1].copy() if signed_volume(verts, faces) < 0 else faces


def clean_mesh(
    verts: np.ndarray,
    faces: np.ndarray,
    *,
    target_triangles: int | None = None,
    taubin_iterations: int = 10,
    keep_largest: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Tidy a marching-cubes/Poisson mesh into a compact, smooth triangle mesh.

    Steps (open3d): merge duplicated vertices, drop degenerate/duplicated
    triangles and unreferenced vertices, keep the largest connected component,
    optionally quadric-decimate to ``target_triangles`` (QEM keeps the shape
    while merging marching-cubes slivers into well-shaped triangles), then a
    few Taubin λ/μ smoothing steps (smoothing without shrinkage).

    Parameters
    ----------
    verts : (V, 3) float ndarray
    faces : (F, 3) int ndarray
    target_triangles : int, optional
        Decimate to about this many triangles (only if the mesh has more).
    taubin_iterations : int
        Taubin smoothing iterations (0 = none).
    keep_largest : bool
        Keep only the connected component with the most triangles.

    Returns
    -------
    verts : (V', 3) float ndarray
    faces : (F', 3) int ndarray
        Outward oriented if the result is closed.
    """
    m = to_open3d(verts, faces)
    m.remove_duplicated_vertices()
    m.remove_degenerate_triangles()
    m.remove_duplicated_triangles()
    m.remove_unreferenced_vertices()
    if keep_largest:
        labels, counts, _ = m.cluster_connected_triangles()
        labels = np.asarray(labels)
        if len(counts) > 1:
            m.remove_triangles_by_mask(labels != int(np.argmax(counts)))
            m.remove_unreferenced_vertices()
    if target_triangles is not None and len(m.triangles) > target_triangles:
        m = m.simplify_quadric_decimation(target_number_of_triangles=int(target_triangles))
        m.remove_degenerate_triangles()
        m.remove_unreferenced_vertices()
    if taubin_iterations > 0:
        m = m.filter_smooth_taubin(number_of_iterations=int(taubin_iterations))
    v, f = from_open3d(m)
    return v, orient_outward(v, f)


def relax_tangential(
    verts: np.ndarray, faces: np.ndarray, *, iterations: int = 5, step: float = 0.5
) -> np.ndarray:
    """Even out triangle shapes by moving vertices within their tangent planes.

    Each step moves every vertex a fraction ``step`` toward the mean of its
    neighbours, with the component along the vertex normal removed, so the
    surface shape is kept (to second order in the move) while triangles
    become closer to equilateral.

    Parameters
    ----------
    verts : (V, 3) float ndarray
    faces : (F, 3) int ndarray
        Closed or open mesh (boundary vertices are held fixed).
    iterations : int
    step : float
        In (0, 1].

    Returns
    -------
    (V, 3) float ndarray
        Relaxed vertex positions; connectivity unchanged.
    """
    n = len(verts)
    A, deg = vertex_adjacency(faces, n)
    es = edge_stats(faces)
    fixed = np.zeros(n, dtype=bool)
    fixed[es["edges"][es["counts"] == 1].ravel()] = True
    V = np.asarray(verts, dtype=float).copy()
    for _ in range(iterations):
        v = V[faces]
        fn = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])  # area-weighted face normals
        vn = np.zeros_like(V)
        for k in range(3):
            np.add.at(vn, faces[:, k], fn)
        vn /= np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-300)
        d = (A @ V) / deg[:, None] - V
        d -= np.einsum("ij,ij->i", d, vn)[:, None] * vn
        d[fixed] = 0.0
        V += step * d
    return V
