"""File-in/file-out wrappers of surfacing, parameterisation, fitting and alignment.

Used by the ``spharm-mech`` subcommands ``from-points``, ``from-mesh``,
``convergence`` and ``plot`` (and later by Snakemake rules). All parameters
come from :class:`spharm_mech.fit.config.ReconstructConfig`; the chain in memory is
:mod:`spharm_mech.stages.chain`.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from spharm_mech.errors import InputError
from spharm_mech.stages.chain import (
    Progress,
    ReconstructConfig,
    ReconstructResult,
    shape_from_mesh,
    shape_from_points,
)

PathLike = str | os.PathLike
#: Extensions always read as meshes; ``.ply`` is a mesh if it has faces, else points.
MESH_SUFFIXES = (".obj", ".stl", ".off", ".gltf", ".glb")


def from_points(
    points: PathLike,
    output: PathLike,
    *,
    genes: PathLike | None = None,
    config: ReconstructConfig | None = None,
    progress: Progress | None = None,
) -> ReconstructResult:
    """Points file (+ gene table) → ``.shp3`` (+ JSON sidecar with all reports).

    Parameters
    ----------
    points : path-like
        CSV/TSV/whitespace table with x, y, z [genes...], BDTNP
        ``geometry.txt``, or a PLY point cloud (µm).
    output : path-like
        The ``.shp3`` to write; ``<output>.json`` gets the sidecar.
    genes : path-like, optional
        Separate gene table (BDTNP ``dge.txt``), mirrored across y = 0 if shorter.
    config : ReconstructConfig, optional
    progress : callable, optional
        Receives one line per stage.
    """
    from spharm_mech.io.points import read_points
    from spharm_mech.io.shp3 import write_shp3

    config = config or ReconstructConfig()
    cloud = read_points(points, genes=genes, min_points=config.min_points)
    result = shape_from_points(cloud, config, progress=progress)
    write_shp3(result.shape, output)
    return result


def from_mesh(
    mesh: PathLike,
    output: PathLike,
    *,
    config: ReconstructConfig | None = None,
    progress: Progress | None = None,
) -> ReconstructResult:
    """Mesh file (PLY/OBJ/...) → hole fill + checks → ``.shp3`` (+ sidecar).

    A PLY's per-vertex scalar properties (other than normals, colours, texture
    coordinates) become fields of the shape, like the gene columns of :func:`from_points`.
    """
    from spharm_mech.io.mesh import read_mesh_fields
    from spharm_mech.io.shp3 import write_shp3
    from spharm_mech.reconstruct.mesh import load_mesh

    config = config or ReconstructConfig()
    verts, faces = load_mesh(mesh)
    fields = read_mesh_fields(mesh, len(verts))
    result = shape_from_mesh(
        verts, faces, config, name=str(mesh), progress=progress, fields=fields
    )
    write_shp3(result.shape, output)
    return result


def is_mesh_file(path: PathLike) -> bool:
    """True if ``path`` holds a triangle mesh rather than a point cloud."""
    p = Path(path)
    if p.suffix.lower() in MESH_SUFFIXES:
        return True
    if p.suffix.lower() != ".ply":
        return False
    if not p.is_file():
        raise InputError(f"{p}: file not found")
    import open3d as o3d

    return len(o3d.io.read_triangle_mesh(str(p)).triangles) > 0


def convergence(
    source: PathLike,
    outdir: PathLike,
    *,
    genes: PathLike | None = None,
    lmaxes: Sequence[int] | None = None,
    config: ReconstructConfig | None = None,
    progress: Progress | None = None,
) -> tuple[Path, Path]:
    """Fig. S2d for a mesh or a point cloud: ``convergence.csv`` + ``convergence.png``.

    A mesh is repaired and parameterised; points are surfaced first. Errors
    are relative to that mesh (see :mod:`spharm_mech.fit.convergence`).

    Returns
    -------
    csv, png : Path
    """
    import numpy as np

    from spharm_mech.fit.convergence import DEFAULT_LMAXES, convergence_study, plot_convergence

    config = config or ReconstructConfig()
    lmaxes = list(lmaxes or DEFAULT_LMAXES)
    # only the mesh and its parameterisation are needed: fit at a low degree, no alignment
    quick = ReconstructConfig(**{**config.__dict__, "lmax": min(lmaxes), "align": False})
    if is_mesh_file(source):
        from spharm_mech.reconstruct.mesh import load_mesh

        verts, faces = load_mesh(source)
        result = shape_from_mesh(verts, faces, quick, name=str(source), progress=progress)
    else:
        from spharm_mech.io.points import read_points

        cloud = read_points(source, genes=genes, min_points=config.min_points)
        result = shape_from_points(cloud, quick, progress=progress)
    if max(lmaxes) ** 2 > len(result.verts):
        raise InputError(
            f"{source}: {len(result.verts)} vertices are too few for Lmax={max(lmaxes)}"
        )
    table = convergence_study(
        result.verts,
        result.faces,
        result.theta,
        result.phi,
        lmaxes=lmaxes,
        smoothing=config.smoothing,
    )
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    csv = out / "convergence.csv"
    table.to_csv(csv, index=False, float_format="%.6g")
    png = plot_convergence(
        table, out / "convergence.png", title=f"SH convergence: {Path(source).name}"
    )
    if progress:
        last = table.iloc[-1]
        progress(
            f"convergence: L={int(last['lmax'])}: area {last['area_error_pct']:+.3f} %, volume "
            f"{last['volume_error_pct']:+.3f} %, mean distance {last['mean_distance_um']:.3f} um "
            f"(mesh area {table.attrs['mesh_area_um2']:.6g} um^2, {np.size(lmaxes)} degrees)"
        )
    return csv, png


def plot_shape(
    shape_path: PathLike,
    outdir: PathLike,
    *,
    fields: Sequence[str] | None = None,
    level: int = 4,
) -> list[Path]:
    """Angular (θ, φ) maps and a 3D view coloured by each field, as PNGs in ``outdir``.

    Parameters
    ----------
    shape_path : path-like
        A ``.shp3`` file.
    outdir : path-like
    fields : sequence of str, optional
        Fields to draw (also ``mean_curvature``, ``x``, ``y``, ``z``). Default:
        the first of sna/twi present, else ``mean_curvature``.
    level : int
        Icosphere level of the 3D view.

    Returns
    -------
    list of Path
        ``map_<field>.png`` and ``view3d_<field>.png`` per field.
    """
    from spharm_mech.genes import find_field, matching_fields
    from spharm_mech.io.shp3 import read_shp3
    from spharm_mech.plot.maps import DERIVED_QUANTITIES, plot_angular_maps
    from spharm_mech.plot.view3d import plot_embryo_3d

    shape = read_shp3(shape_path)
    if not fields:
        found = [g for g in ("sna", "twi") if len(matching_fields(g, shape.fields)) == 1]
        fields = found[:1] or ["mean_curvature"]
    # requested name -> field tag, with gene aliases (sna finds sna__6); files keep the name
    tags = {}
    for name in fields:
        if name in DERIVED_QUANTITIES and name not in shape.fields:
            tags[name] = name
            continue
        try:
            tags[name] = find_field(name, shape.fields, str(shape_path))
        except InputError as exc:
            raise InputError(f"{exc} (or one of {list(DERIVED_QUANTITIES)})") from None
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, tag in tags.items():
        safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
        paths.append(plot_angular_maps(shape, [tag], out / f"map_{safe}.png"))
        paths.append(plot_embryo_3d(shape, tag, out / f"view3d_{safe}.png", level=level))
    return paths


__all__ = ["convergence", "from_mesh", "from_points", "is_mesh_file", "plot_shape"]
