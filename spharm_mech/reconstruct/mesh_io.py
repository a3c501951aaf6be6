"""Triangle meshes in and out: mesh files and open3d's mesh type.

Meshes are plain arrays: ``verts`` (V, 3) float in µm and ``faces`` (F, 3) int vertex
indices (see :mod:`spharm_mech.reconstruct.mesh`).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from spharm_mech.errors import InputError

__all__ = ["from_open3d", "load_mesh", "to_open3d"]


def to_open3d(verts: np.ndarray, faces: np.ndarray):
    """Wrap arrays as an ``open3d.geometry.TriangleMesh``."""
    import open3d as o3d

    return o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(np.ascontiguousarray(verts, dtype=np.float64)),
        o3d.utility.Vector3iVector(np.ascontiguousarray(faces, dtype=np.int32)),
    )


def from_open3d(mesh) -> tuple[np.ndarray, np.ndarray]:
    """Arrays ``(verts (V, 3) float64, faces (F, 3) int64)`` of an open3d mesh."""
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.triangles, dtype=np.int64)


def load_mesh(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read a triangle mesh (PLY, OBJ, STL, OFF — whatever open3d reads).

    Parameters
    ----------
    path : path-like
        Mesh file, coordinates in µm.

    Returns
    -------
    verts : (V, 3) float ndarray
        Vertex positions, µm, as stored (no merging or reordering).
    faces : (F, 3) int ndarray
        Triangle vertex indices.

    Raises
    ------
    InputError
        Missing file, no triangles, or non-finite vertices.
    """
    import open3d as o3d

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: file not found")
    if p.suffix.lower() == ".ply":
        from spharm_mech.io.mesh import read_ply

        read_ply(p)  # a malformed PLY can crash open3d's reader: refuse it first
    mesh = o3d.io.read_triangle_mesh(str(p))
    verts, faces = from_open3d(mesh)
    if len(faces) == 0:
        raise InputError(f"{p}: no triangles could be read")
    if not np.isfinite(verts).all():
        raise InputError(f"{p}: mesh has NaN/inf vertex coordinates")
    if faces.min() < 0 or faces.max() >= len(verts):
        raise InputError(f"{p}: a face refers to a vertex index outside 0..{len(verts) - 1}")
    return verts, faces
