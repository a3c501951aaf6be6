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


def read_ply(path: str | os.PathLike):
    """Parse a PLY file with meshio's pure-Python reader, or raise a one-line InputError.

    Used to check a PLY before open3d reads it: open3d's legacy reader crashes the
    process (segmentation fault) on some malformed ASCII bodies, and meshio's
    ``meshio.read`` loops forever on a header without ``end_header`` and calls
    ``sys.exit`` on other errors, so the header is checked here first and meshio's PLY
    reader is called directly.

    Returns
    -------
    meshio.Mesh
    """
    from meshio import ply

    from spharm_mech.errors import InputError

    path = Path(path)
    with open(path, "rb") as fh:
        head = fh.read(65536)
    if not head.startswith(b"ply") or b"end_header" not in head:
        raise InputError(f"{path}: not a PLY file (no 'ply' magic or no end_header)")
    try:
        return ply.read(str(path))
    except Exception as exc:  # meshio's PLY reader raises many types for a malformed file
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{path}: malformed PLY ({msg})") from None


def read_mesh_fields(path: str | os.PathLike, n_vertices: int) -> dict[str, NDArray[np.float64]]:
    """Per-vertex scalar properties of a PLY mesh (``x, y, z``, normals, colours excluded).

    Parameters
    ----------
    path : path-like
        A ``.ply`` file (other formats carry no vertex fields: empty dict).
    n_vertices : int
        Vertices of the mesh as read for its geometry (file order); every field must have
        that many values.

    Returns
    -------
    dict of str to (V,) float
        In file order; a property that is not finite everywhere is an InputError.
    """
    from spharm_mech.errors import InputError

    path = Path(path)
    if path.suffix.lower() != ".ply":
        return {}
    mesh = read_ply(path)
    skip = {"nx", "ny", "nz", "red", "green", "blue", "alpha", "s", "t", "u", "v"}
    out: dict[str, NDArray[np.float64]] = {}
    for name, values in mesh.point_data.items():
        v = np.asarray(values)
        if name.lower() in skip or v.ndim != 1 or v.dtype.kind not in "fiu":
            continue
        if len(v) != n_vertices:
            raise InputError(
                f"{path}: vertex property {name!r} has {len(v)} values for {n_vertices} vertices"
            )
        v = v.astype(float)
        if not np.isfinite(v).all():
            raise InputError(f"{path}: vertex property {name!r} has NaN/inf values")
        out[name] = v
    return out


def export_shape(
    shape: SHShape,
    path: str | os.PathLike,
    *,
    level: int = 5,
    reference: SHShape | None = None,
) -> Path:
    """Triangulate a shape and write it with curvature and every field per vertex.

    Per-vertex data: each scalar field of the shape, ``mean_curvature`` (1/µm,
    +1/R on a sphere), ``gaussian_curvature`` (1/µm²), ``normal`` (outward
    3-vector), ``theta`` and ``phi`` (parameter angles, radians). With
    ``reference`` (the undeformed shape of the same material parameterisation)
    also the displacement at each material point (fixed θ, φ): ``displacement``
    (µm, 3-vector), ``displacement_magnitude`` (µm) and ``displacement_normal``
    (µm along the undeformed outward normal; negative = inward).

    Parameters
    ----------
    shape : SHShape
    path : path-like
        ``.vtk``, ``.vtu``, ``.ply`` or ``.obj`` (see :func:`write_mesh`).
    level : int
        Icosphere level of the triangulation (5 → 20,480 triangles).
    reference : SHShape, optional
        Truncated or zero-padded to ``shape``'s Lmax.

    Returns
    -------
    Path
    """
    tri = shape.triangulate(level)
    local = shape.local_geometry_at(tri.theta, tri.phi)
    point_data = dict(tri.point_fields)
    for key in ("mean_curvature", "gaussian_curvature", "normal"):
        point_data[key] = local[key]
    point_data["theta"] = tri.theta
    point_data["phi"] = tri.phi
    if reference is not None:
        if reference.lmax != shape.lmax:
            reference = reference.truncate(shape.lmax)
        d = tri.verts - reference.positions(tri.theta, tri.phi)
        n0 = reference.normals_at(tri.theta, tri.phi)
        point_data["displacement"] = d
        point_data["displacement_magnitude"] = np.linalg.norm(d, axis=1)
        point_data["displacement_normal"] = np.einsum("ij,ij->i", d, n0)
    return write_mesh(path, tri.verts, tri.faces, point_data)
