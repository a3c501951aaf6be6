"""Read and validate point clouds (nuclei positions with optional gene values).

Supported inputs
----------------
* CSV / TSV / whitespace-separated text with a header naming the coordinate
  columns ``x, y, z`` (case-insensitive; ``xcoord, ycoord, zcoord`` and
  ``position_x/y/z`` are accepted too). Every other column is a gene field
  and must be numeric. The separator is taken from the first line: tab, else
  comma, else runs of whitespace.
* The BDTNP / novoSpaRc pair ``geometry.txt`` (header ``xcoord ycoord
  zcoord``, space separated, µm) + ``dge.txt`` (tab separated, one column per
  gene, one row per nucleus for the *first* rows of ``geometry.txt`` only),
  see :func:`read_bdtnp`.
* PLY point clouds (read with open3d's tensor reader so that extra per-vertex
  float properties become gene fields; ``normals``/``colors`` are ignored).

Every reader returns a :class:`PointCloud` and runs :func:`validate_points`
(both in :mod:`spharm_mech.io.point_cloud`), which raises
:class:`~spharm_mech.errors.InputError` with a one-line message naming the file and
the problem; tables are parsed by :mod:`spharm_mech.io.point_tables`.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from spharm_mech.errors import InputError

# the cloud and its checks live in point_cloud.py; their names stay importable from here
from spharm_mech.io.point_cloud import PointCloud, cluster_sizes, validate_points
from spharm_mech.io.point_tables import check_file, coord_columns, numeric_column, read_table

__all__ = [
    "PointCloud",
    "read_points",
    "read_table_points",
    "read_ply_points",
    "read_ply_arrays",
    "read_bdtnp",
    "read_gene_table",
    "mirror_genes",
    "validate_points",
    "cluster_sizes",
]

#: PLY vertex attributes that are not gene fields.
_PLY_NON_GENE = {"positions", "normals", "colors"}

PathLike = str | os.PathLike


def read_table_points(path: PathLike, *, min_points: int = 100) -> PointCloud:
    """Read a CSV/TSV/whitespace table with x, y, z and optional gene columns.

    Parameters
    ----------
    path : path-like
        Table with a header row. Coordinate columns are found by name (see
        module docstring); all remaining columns are gene fields.
    min_points : int
        Fewest points accepted.

    Returns
    -------
    PointCloud
        ``xyz`` (N, 3) in µm and one (N,) array per gene column.

    Raises
    ------
    InputError
        Missing file, unparsable table, missing x/y/z columns, non-numeric
        values, or any :func:`validate_points` failure.
    """
    p = check_file(path)
    df = read_table(p)
    found = coord_columns(df.columns)
    for axis, column in found.items():
        if column is None:
            raise InputError(
                f"{p}: missing '{axis}' coordinate column (header: {', '.join(df.columns[:8])})"
            )
    coord_cols = list(found.values())
    xyz = np.column_stack([numeric_column(df, c, p) for c in coord_cols])
    genes = {c: numeric_column(df, c, p) for c in df.columns if c not in coord_cols}
    return validate_points(
        xyz, genes, source=str(p), min_points=min_points, lines=df.attrs["lines"]
    )


def read_ply_points(path: PathLike, *, min_points: int = 100) -> PointCloud:
    """Read a PLY point cloud (vertices only; faces, if any, are ignored).

    Extra float vertex properties (other than normals and colours) become
    gene fields.

    Parameters
    ----------
    path : path-like
        ``.ply`` file, ASCII or binary.
    min_points : int
        Fewest points accepted.

    Returns
    -------
    PointCloud
    """
    p = check_file(path)
    xyz, genes = read_ply_arrays(p)
    return validate_points(xyz, genes, source=str(p), min_points=min_points)


def read_ply_arrays(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Vertex positions and scalar vertex properties of a PLY file, unchecked.

    Parameters
    ----------
    path : Path
        An existing ``.ply`` file.

    Returns
    -------
    xyz : (N, 3) float ndarray
        Positions, file units.
    genes : dict of str -> (N,) float ndarray
        Every scalar vertex property but positions, normals and colours.
    """
    import open3d as o3d  # heavy import, only when needed

    from spharm_mech.io.mesh import read_ply

    read_ply(path)  # a malformed PLY can crash open3d's reader: refuse it first
    pcd = o3d.t.io.read_point_cloud(str(path))
    if "positions" not in pcd.point:
        raise InputError(f"{path}: no vertices could be read from the PLY file")
    xyz = pcd.point["positions"].numpy().astype(float)
    genes = {}
    for k in pcd.point:
        v = pcd.point[k].numpy()
        if k not in _PLY_NON_GENE and v.size == xyz.shape[0]:  # scalar properties only
            genes[k] = v.astype(float).reshape(-1)
    return xyz, genes


def read_gene_table(path: PathLike) -> dict[str, np.ndarray]:
    """Read a gene table (one column per gene, one row per point, header row).

    Parameters
    ----------
    path : path-like
        Tab-, comma- or whitespace-separated table, e.g. BDTNP ``dge.txt``.

    Returns
    -------
    dict of str -> (M,) float ndarray
        Columns in file order.
    """
    p = check_file(path)
    df = read_table(p)
    if df.shape[1] == 0:
        raise InputError(f"{p}: no gene columns")
    genes = {c: numeric_column(df, c, p) for c in df.columns}
    for name, v in genes.items():
        if not np.isfinite(v).all():
            line = int(df.attrs["lines"][int(np.flatnonzero(~np.isfinite(v))[0])])
            raise InputError(f"{p}:{line}: gene column '{name}' contains NaN/inf or empty cells")
    return genes


def mirror_genes(
    xyz: np.ndarray, genes: dict[str, np.ndarray], *, axis: int = 1, plane: float = 0.0
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Extend per-point values given for the first M points to all N points by mirroring.

    Point ``j ≥ M`` takes the values of the point ``i < M`` whose reflection
    across the plane ``xyz[:, axis] = plane`` is nearest to it.

    Parameters
    ----------
    xyz : (N, 3) float ndarray
        All positions, µm.
    genes : dict of str -> (M,) ndarray
        Values for the first M points (M ≤ N, equal lengths).
    axis : int
        Coordinate normal to the mirror plane (1 = y, the BDTNP left-right axis).
    plane : float
        Position of the mirror plane along ``axis``, µm.

    Returns
    -------
    genes : dict of str -> (N,) ndarray
        Values for every point.
    dist : (N - M,) float ndarray
        Distance (µm) from each filled point to its mirrored donor, for QC.
    """
    m = len(next(iter(genes.values())))
    donors = xyz[:m].copy()
    donors[:, axis] = 2.0 * plane - donors[:, axis]
    dist, idx = cKDTree(donors).query(xyz[m:])
    out = {k: np.concatenate([v, v[idx]]) for k, v in genes.items()}
    return out, dist


def read_bdtnp(
    geometry: PathLike,
    dge: PathLike | None = None,
    *,
    min_points: int = 100,
    mirror_axis: int = 1,
) -> PointCloud:
    """Read the BDTNP / novoSpaRc pair ``geometry.txt`` + ``dge.txt``.

    ``geometry.txt`` holds all N nuclei (header ``xcoord ycoord zcoord``,
    µm; x = anterior-posterior, y = left-right, z = dorsal-ventral).
    ``dge.txt`` holds one column per gene and M ≤ N rows: row i is nucleus i
    of ``geometry.txt``. In the distributed atlas M = 3,039 = the first rows,
    which are (almost all) the y > 0 half of the embryo. Expression for the
    remaining nuclei is **mirrored across the left-right plane y = 0**: nucleus
    j ≥ M receives the values of the nucleus i < M whose reflection
    (x, −y, z) is nearest to it (median donor distance ≈ 1 µm for the atlas).
    If M = N no mirroring is done.

    Parameters
    ----------
    geometry, dge : path-like
        The two files. ``dge`` may be None (positions only).
    min_points : int
        Fewest nuclei accepted.
    mirror_axis : int
        Coordinate normal to the mirror plane (1 = y).

    Returns
    -------
    PointCloud
        ``source`` names both files.

    Raises
    ------
    InputError
        Missing file, missing columns, NaN, too few/duplicate/degenerate
        points, or a gene table longer than the geometry.
    """
    geo = _read_any(geometry, min_points=min_points)
    if dge is None:
        return geo
    dp = check_file(dge)
    genes = read_gene_table(dp)
    n, m = len(geo), len(next(iter(genes.values())))
    source = f"{geo.source} + {dp}"
    if m > n:
        raise InputError(f"{dp}: gene table has {m} rows but {geo.source} has only {n} nuclei")
    if m < n:
        genes, _ = mirror_genes(geo.xyz, genes, axis=mirror_axis)
    genes = {**geo.genes, **genes}
    return validate_points(geo.xyz, genes, source=source, min_points=min_points)


def read_points(
    path: PathLike,
    *,
    genes: PathLike | None = None,
    min_points: int = 100,
) -> PointCloud:
    """Read points from any supported file, choosing the reader by extension.

    Parameters
    ----------
    path : path-like
        ``.ply`` → :func:`read_ply_points`; anything else is read as a table
        (:func:`read_table_points`).
    genes : path-like, optional
        Separate gene table (e.g. BDTNP ``dge.txt``); its rows are the first
        points of ``path`` and are mirrored across y = 0 to the rest if it is
        shorter (see :func:`read_bdtnp`).
    min_points : int
        Fewest points accepted.

    Returns
    -------
    PointCloud
    """
    if genes is not None:
        return read_bdtnp(path, genes, min_points=min_points)
    return _read_any(path, min_points=min_points)


def _read_any(path: PathLike, *, min_points: int) -> PointCloud:
    if Path(path).suffix.lower() == ".ply":
        return read_ply_points(path, min_points=min_points)
    return read_table_points(path, min_points=min_points)
