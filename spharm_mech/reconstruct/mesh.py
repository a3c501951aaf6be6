"""Triangle-mesh utilities: loading, cleaning, hole filling and genus-0 checks.

Meshes are passed around as plain arrays: ``verts`` (V, 3) float in µm and
``faces`` (F, 3) int vertex indices, counter-clockwise seen from outside
(outward normals, positive signed volume).

One idea a module: files and open3d (:mod:`~spharm_mech.reconstruct.mesh_io`), the
genus-0 check (:mod:`~spharm_mech.reconstruct.genus`), hole filling
(:mod:`~spharm_mech.reconstruct.holes`), clean-up and smoothing
(:mod:`~spharm_mech.reconstruct.cleaning`); this module repairs an input mesh with them
(:func:`repair_mesh`) and keeps all their names importable.
"""

from __future__ import annotations

import numpy as np

from spharm_mech.reconstruct.cleaning import clean_mesh, orient_outward, relax_tangential
from spharm_mech.reconstruct.genus import MeshCheckError, check_genus0
from spharm_mech.reconstruct.holes import boundary_loops, close_holes
from spharm_mech.reconstruct.mesh_io import from_open3d, load_mesh, to_open3d

# the measures are stated once in surface/mesh.py; their names stay importable from here
from spharm_mech.surface.mesh import (
    edge_stats,
    mesh_area,
    signed_volume,
    triangle_quality,
)

__all__ = [
    "MeshCheckError",
    "load_mesh",
    "to_open3d",
    "from_open3d",
    "mesh_area",
    "signed_volume",
    "edge_stats",
    "boundary_loops",
    "close_holes",
    "clean_mesh",
    "orient_outward",
    "check_genus0",
    "triangle_quality",
    "relax_tangential",
    "repair_mesh",
]


def repair_mesh(
    verts: np.ndarray,
    faces: np.ndarray,
    *,
    max_loop: int | None = 200,
    self_intersection: bool = True,
    name: str = "mesh",
) -> tuple[np.ndarray, np.ndarray, dict]:
    """Make an input mesh (e.g. a segmented light-sheet surface) a checked genus-0 sphere.

    Merges duplicated vertices, drops degenerate/duplicated triangles and
    unused vertices, closes holes (:func:`close_holes`), orients faces
    outward and runs :func:`check_genus0`.

    Parameters
    ----------
    verts : (V, 3) float ndarray
        µm.
    faces : (F, 3) int ndarray
    max_loop : int, optional
        Largest hole (boundary edges per loop) that will be closed.
    self_intersection : bool
        Include the self-intersection test.
    name : str
        Used in error messages (e.g. the file name).

    Returns
    -------
    verts : (V', 3) float ndarray
    faces : (F', 3) int ndarray
    report : dict
        :func:`check_genus0` report plus ``n_holes_closed`` and
        ``n_boundary_edges_in``.

    Raises
    ------
    MeshCheckError
        Naming the failed check.
    """
    m = to_open3d(verts, faces)
    m.remove_duplicated_vertices()
    m.remove_degenerate_triangles()
    m.remove_duplicated_triangles()
    m.remove_unreferenced_vertices()
    v, f = from_open3d(m)
    loops = boundary_loops(f)
    n_bnd = int(sum(len(lp) for lp in loops))
    v, f = close_holes(v, f, max_loop=max_loop)
    f = orient_outward(v, f)
    rep = check_genus0(v, f, self_intersection=self_intersection, name=name)
    rep.update(n_holes_closed=len(loops), n_boundary_edges_in=n_bnd)
    return v, f, rep
