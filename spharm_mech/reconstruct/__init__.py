"""Surfacing: point clouds → closed, outward, genus-0 triangle meshes.

Main entry points: :func:`surface_from_points` / :func:`reconstruct_surface`
(points → mesh), :func:`load_mesh`, :func:`close_holes` and
:func:`check_genus0`, :func:`repair_mesh` (mesh inputs), :func:`estimate_normals`,
:func:`rbf_implicit_surface`.
"""

from spharm_mech.reconstruct.mesh import (
    MeshCheckError,
    check_genus0,
    clean_mesh,
    close_holes,
    load_mesh,
    mesh_area,
    orient_outward,
    repair_mesh,
    signed_volume,
    triangle_quality,
)
from spharm_mech.reconstruct.normals import estimate_normals
from spharm_mech.reconstruct.rbf import rbf_implicit_surface
from spharm_mech.reconstruct.surface import (
    SurfaceResult,
    reconstruct_surface,
    surface_from_points,
)

__all__ = [
    "MeshCheckError",
    "SurfaceResult",
    "check_genus0",
    "clean_mesh",
    "close_holes",
    "estimate_normals",
    "load_mesh",
    "mesh_area",
    "orient_outward",
    "rbf_implicit_surface",
    "reconstruct_surface",
    "repair_mesh",
    "signed_volume",
    "surface_from_points",
    "triangle_quality",
]
