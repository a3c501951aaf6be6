"""Mesh export with per-vertex fields, for ParaView (VTK, VTU, PLY via meshio)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from spharm_mech.surface.shape import SHShape

_FORMATS = {".vtk": "vtk", ".vtu": "vtu", ".ply": "ply", ".obj": "obj"}


def write_mesh(
    path: str | os.PathLike,
    verts: NDArray[np.float64],
    faces: NDArray[np.int64],
    point_data: dict[str, NDArray[np.float64]] | None = None,
) -> Path:
    """Write a triangle mesh with per-vertex scalar or vector fields.

    Parameters
    ----------
    path : path-like
        ``.vtk`` (legacy VTK), ``.vtu``, ``.ply`` or ``.obj`` (no fields).
    verts : (V, 3) float
    faces : (F, 3) int
    point_data : dict of str to (V,) or (V, 3) float, optional
    """
    import meshio

    path = Path(path)
    fmt = _FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise ValueError(f"{path}: unsupported mesh format {path.suffix!r}; use {sorted(_FORMATS)}")
    data = {k: np.ascontiguousarray(v, dtype=float) for k, v in (point_data or {}).items()}
    for name, values in data.items():
        if values.shape[0] != len(verts):
            raise ValueError(
                f"point field {name!r} has {values.shape[0]} values for {len(verts)} vertices"
            )
    mesh = meshio.Mesh(
        np.asarray(verts, float),
        [("triangle", np.asarray(faces, np.int64))],
        point_data=data if fmt != "obj" else {},
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    kwargs = {"binary": True} if fmt in ("vtk", "ply") else {}
    meshio.write(tmp, mesh, file_format=fmt, **kwargs)
    os.replace(tmp, path)
    return path


def export_shape(shape: SHShape, path: str | os.PathLike, *, level: int = 5) -> Path:
    """Triangulate a shape and write it with curvature and every field per vertex.

    Per-vertex data: each scalar field of the shape, ``mean_curvature`` (1/µm,
    +1/R on a sphere), ``gaussian_curvature`` (1/µm²), ``normal`` (outward
    3-vector), ``theta`` and ``phi`` (parameter angles, radians).
    """
    tri = shape.triangulate(level)
    local = shape.local_geometry_at(tri.theta, tri.phi)
    point_data = dict(tri.point_fields)
    for key in ("mean_curvature", "gaussian_curvature", "normal"):
        point_data[key] = local[key]
    point_data["theta"] = tri.theta
    point_data["phi"] = tri.phi
    return write_mesh(path, tri.verts, tri.faces, point_data)
