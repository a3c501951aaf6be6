"""Boundary loops of a triangle mesh and closing them (fans, an inner ring for big holes)."""

from __future__ import annotations

import numpy as np

from spharm_mech.reconstruct.cleaning import vertex_adjacency
from spharm_mech.reconstruct.genus import MeshCheckError

__all__ = ["boundary_loops", "close_holes"]


def boundary_loops(faces: np.ndarray) -> list[np.ndarray]:
    """Closed boundary loops of a mesh, each following the faces' winding.

    Returns
    -------
    list of (k,) int ndarray
        Vertex indices ``v0, v1, …`` such that each half-edge ``v_i → v_{i+1}``
        belongs to a face and has no opposite half-edge.

    Raises
    ------
    MeshCheckError
        ``boundary_manifold`` if a vertex starts two boundary half-edges
        (pinched boundary), which a fan fill cannot close.
    """
    he = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    n = int(he.max()) + 1
    key = he[:, 0] * n + he[:, 1]
    rkey = he[:, 1] * n + he[:, 0]
    bnd = he[~np.isin(key, rkey)]
    if len(bnd) == 0:
        return []
    if len(np.unique(bnd[:, 0])) != len(bnd):
        raise MeshCheckError(
            "mesh check 'boundary_manifold' failed: a vertex lies on two boundary loops",
            "boundary_manifold",
        )
    nxt = dict(zip(bnd[:, 0].tolist(), bnd[:, 1].tolist(), strict=True))
    loops, seen = [], set()
    for start in bnd[:, 0].tolist():  # loops over boundary vertices only (few)
        if start in seen:
            continue
        loop, v = [], start
        while v not in seen:
            seen.add(v)
            loop.append(v)
            v = nxt[v]
        loops.append(np.asarray(loop, dtype=np.int64))
    return loops


def close_holes(
    verts: np.ndarray, faces: np.ndarray, *, max_loop: int | None = None, relax: int = 10
) -> tuple[np.ndarray, np.ndarray]:
    """Close every boundary loop with a fan of triangles around a new centre vertex.

    A centre fan is robust for small, roughly planar holes like the two in
    the light-sheet mesh (34 boundary edges in total). For holes of more than
    ~8 edges a second, inner ring of vertices is inserted halfway between the
    loop and the centre so that the fill triangles stay reasonably shaped;
    the new vertices are then relaxed (``relax`` Laplacian steps with the
    original vertices fixed) so the patch is smooth.

    Parameters
    ----------
    verts : (V, 3) float ndarray
        Vertex positions, µm.
    faces : (F, 3) int ndarray
        Triangles, consistently wound.
    max_loop : int, optional
        Refuse (``MeshCheckError('hole_size')``) to close loops longer than
        this many edges, to avoid papering over a missing half of an embryo.
    relax : int
        Laplacian smoothing steps on the added vertices.

    Returns
    -------
    verts : (V', 3) float ndarray
    faces : (F', 3) int ndarray
        The input followed by the fill vertices/triangles, with the same winding.
    """
    loops = boundary_loops(faces)
    if not loops:
        return verts, faces
    new_v, new_f = [verts], [faces]
    nv = len(verts)
    for loop in loops:  # a handful of loops
        k = len(loop)
        if max_loop is not None and k > max_loop:
            raise MeshCheckError(
                f"mesh check 'hole_size' failed: boundary loop of {k} edges > max_loop={max_loop}",
                "hole_size",
            )
        ring = verts[loop]
        c = ring.mean(axis=0)
        a, b = loop, np.roll(loop, -1)  # boundary half-edges a -> b; fill uses b -> a
        if k <= 8:
            new_v.append(c[None])
            new_f.append(np.column_stack([b, a, np.full(k, nv)]))
            nv += 1
            continue
        inner = 0.5 * (ring + c)
        ii = nv + np.arange(k)  # inner ring, one per boundary vertex
        ic = nv + k  # centre
        ib = np.roll(ii, -1)
        new_v += [inner, c[None]]
        new_f += [
            np.column_stack([b, a, ii]),
            np.column_stack([b, ii, ib]),
            np.column_stack([ib, ii, np.full(k, ic)]),
        ]
        nv += k + 1
    V = np.concatenate(new_v)
    F = np.concatenate(new_f).astype(np.int64)
    if relax > 0 and nv > len(verts):
        V = _relax_new_vertices(V, F, len(verts), relax)
    return V, F


def _relax_new_vertices(V: np.ndarray, F: np.ndarray, n_fixed: int, steps: int) -> np.ndarray:
    """Uniform Laplacian smoothing of vertices ``n_fixed:`` with the rest fixed."""
    A, deg = vertex_adjacency(F, len(V))
    V = V.copy()
    for _ in range(steps):
        avg = (A @ V) / deg[:, None]
        V[n_fixed:] = avg[n_fixed:]
    return V
