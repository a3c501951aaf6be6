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

Every reader returns a :class:`PointCloud` and runs :func:`validate_points`,
which raises :class:`~spharm_mech.errors.InputError` with a one-line message
naming the file and the problem.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from spharm_mech.errors import InputError

__all__ = [
    "PointCloud",
    "read_points",
    "read_table_points",
    "read_ply_points",
    "read_bdtnp",
    "read_gene_table",
    "mirror_genes",
    "validate_points",
]

#: Accepted header spellings of the coordinate columns (lower-cased).
_COORD_ALIASES: dict[str, tuple[str, ...]] = {
    "x": ("x", "xcoord", "position_x", "pos_x"),
    "y": ("y", "ycoord", "position_y", "pos_y"),
    "z": ("z", "zcoord", "position_z", "pos_z"),
}
#: PLY vertex attributes that are not gene fields.
_PLY_NON_GENE = {"positions", "normals", "colors"}

PathLike = str | os.PathLike


@dataclass
class PointCloud:
    """Points in µm with optional per-point scalar fields.

    Attributes
    ----------
    xyz : (N, 3) float ndarray
        Point positions in µm.
    genes : dict of str -> (N,) float ndarray
        Per-point gene (or other scalar) values, in file column order.
    source : str
        Where the points came from (file name(s)), used in error messages.
    """

    xyz: np.ndarray
    genes: dict[str, np.ndarray] = field(default_factory=dict)
    source: str = "<array>"

    def __len__(self) -> int:
        return int(self.xyz.shape[0])

    @property
    def gene_names(self) -> list[str]:
        """Names of the gene fields, in file order."""
        return list(self.genes)


# --------------------------------------------------------------------------- validation


def validate_points(
    xyz: np.ndarray,
    genes: dict[str, np.ndarray] | None = None,
    *,
    source: str = "<array>",
    min_points: int = 100,
    duplicate_tol: float = 1e-9,
    planarity_tol: float = 1e-3,
    lines: np.ndarray | None = None,
) -> PointCloud:
    """Check a point set and wrap it as a :class:`PointCloud`.

    Parameters
    ----------
    xyz : (N, 3) array_like of float
        Positions in µm.
    genes : dict of str -> (N,) array_like, optional
        Per-point fields.
    source : str
        Name used in error messages (normally the file name).
    min_points : int
        Fewest points accepted.
    duplicate_tol : float
        Two points closer than ``duplicate_tol`` × (bounding-box diagonal)
        count as duplicates.
    planarity_tol : float
        The cloud is degenerate (planar or collinear) when its smallest
        principal singular value is below ``planarity_tol`` × the largest.
    lines : (N,) int, optional
        File line (1-based, counting the header) of each point, for the messages;
        without it points are named by 1-based position ("point 7").

    Returns
    -------
    PointCloud

    Raises
    ------
    InputError
        One line naming ``source`` and the first failed check.
    """
    xyz = np.asarray(xyz, dtype=float)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise InputError(f"{source}: expected (N, 3) coordinates, got shape {xyz.shape}")
    n = xyz.shape[0]

    def at(i: int) -> str:
        return f"line {int(lines[i])}" if lines is not None else f"point {i + 1}"

    bad = ~np.isfinite(xyz).all(axis=1)
    if bad.any():
        raise InputError(
            f"{source}: {int(bad.sum())} point(s) with NaN/inf or empty coordinates "
            f"(first at {at(int(np.flatnonzero(bad)[0]))})"
        )
    if n < min_points:
        raise InputError(f"{source}: only {n} points, at least {min_points} required")

    out_genes: dict[str, np.ndarray] = {}
    for name, values in (genes or {}).items():
        v = np.asarray(values, dtype=float).reshape(-1)
        if v.shape[0] != n:
            raise InputError(
                f"{source}: gene column '{name}' has {v.shape[0]} values for {n} points"
            )
        if not np.isfinite(v).all():
            first = at(int(np.flatnonzero(~np.isfinite(v))[0]))
            raise InputError(f"{source}: gene column '{name}' contains NaN/inf (first at {first})")
        out_genes[str(name)] = v

    extent = float(np.linalg.norm(xyz.max(axis=0) - xyz.min(axis=0)))
    d, j = cKDTree(xyz).query(xyz, k=2)
    dup = d[:, 1] <= duplicate_tol * max(extent, np.finfo(float).tiny)
    if dup.any():
        i0 = int(np.flatnonzero(dup)[0])
        raise InputError(
            f"{source}: {int(dup.sum())} duplicate point(s) (e.g. {at(i0)} and {at(int(j[i0, 1]))})"
        )

    sizes, link = cluster_sizes(xyz)
    if len(sizes) > 1 and sizes[1] >= max(10, 0.01 * n):
        shown = ", ".join(str(int(c)) for c in sizes[:5]) + (" ..." if len(sizes) > 5 else "")
        raise InputError(
            f"{source}: the points form {len(sizes)} separate clusters ({shown} points, more "
            f"than {link:.3g} um apart): one embryo per file, split it"
        )

    # Singular values of the centred cloud: a tiny smallest one means all
    # points lie (nearly) in a plane or on a line, which cannot bound a volume.
    s = np.linalg.svd(xyz - xyz.mean(axis=0), compute_uv=False)
    if s[-1] < planarity_tol * s[0]:
        raise InputError(
            f"{source}: degenerate (planar/collinear) point cloud, principal singular "
            f"values {s[0]:.3g}, {s[1]:.3g}, {s[2]:.3g}"
        )
    return PointCloud(xyz=xyz, genes=out_genes, source=source)


def cluster_sizes(xyz: np.ndarray, *, k: int = 8, gap: float = 5.0) -> tuple[np.ndarray, float]:
    """Sizes of the groups of points joined by near-neighbour links, largest first.

    Each point links to its ``k`` nearest neighbours that lie within ``gap`` × the
    median nearest-neighbour distance. Nuclei of one embryo are evenly spaced, so
    they form one group; a second embryo in the same file (or a far cluster of
    debris) forms another.

    Parameters
    ----------
    xyz : (N, 3) float
        Positions, µm; finite, N ≥ 2.
    k : int
        Neighbours linked per point.
    gap : float
        Longest link, in median nearest-neighbour distances.

    Returns
    -------
    sizes : (C,) int
        Points per group, descending.
    link : float
        The longest link allowed (µm).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = len(xyz)
    k = min(k, n - 1)
    d, j = cKDTree(xyz).query(xyz, k=k + 1)
    link = gap * float(np.median(d[:, 1]))
    keep = (d[:, 1:] <= link).ravel()
    rows = np.repeat(np.arange(n), k)[keep]
    graph = coo_matrix((np.ones(rows.size), (rows, j[:, 1:].ravel()[keep])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    return np.sort(np.bincount(labels))[::-1], link


# --------------------------------------------------------------------------- readers


def _check_file(path: PathLike) -> Path:
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{p}: is a directory, not a points or gene table file")
    if not p.is_file():
        raise InputError(f"{p}: file not found")
    return p


def _sniff_sep(path: Path) -> str:
    with open(path, encoding="utf-8", errors="replace") as fh:
        first = fh.readline()
    if "\t" in first:
        return "\t"
    if "," in first:
        return ","
    return r"\s+"


def _read_table(path: Path) -> pd.DataFrame:
    sep = _sniff_sep(path)
    try:
        df = pd.read_csv(path, sep=sep, engine="python" if sep == r"\s+" else "c")
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{path}: cannot parse table ({msg})") from None
    df.columns = [str(c).strip() for c in df.columns]
    df.attrs["lines"] = _data_lines(path, len(df))
    return df


def _data_lines(path: Path, n_rows: int) -> np.ndarray:
    """File line (1-based, the header is line 1) of each data row.

    pandas skips blank lines, so row i is not always line i + 2: count the
    non-blank lines after the header. If that does not match the row count
    (quoted newlines, say), fall back to i + 2.
    """
    with open(path, encoding="utf-8", errors="replace") as fh:
        text = fh.read().splitlines()
    header = next((k for k, line in enumerate(text) if line.strip()), 0)
    lines = np.array([k + 1 for k in range(header + 1, len(text)) if text[k].strip()])
    return lines if len(lines) == n_rows else np.arange(n_rows) + header + 2


def _numeric_column(df: pd.DataFrame, col: str, path: Path) -> np.ndarray:
    values = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
    # Coercion turns text into NaN; report that as non-numeric, not as NaN data.
    text = values != values
    text &= df[col].notna().to_numpy()
    if text.any():
        i = int(np.flatnonzero(text)[0])
        line = int(df.attrs["lines"][i]) if "lines" in df.attrs else i + 2
        raise InputError(f"{path}:{line}: column '{col}' has non-numeric value {df[col].iloc[i]!r}")
    return values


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
    p = _check_file(path)
    df = _read_table(p)
    lower = {c.lower(): c for c in df.columns}
    coord_cols = []
    for axis, aliases in _COORD_ALIASES.items():
        found = next((lower[a] for a in aliases if a in lower), None)
        if found is None:
            raise InputError(
                f"{p}: missing '{axis}' coordinate column (header: {', '.join(df.columns[:8])})"
            )
        coord_cols.append(found)
    xyz = np.column_stack([_numeric_column(df, c, p) for c in coord_cols])
    genes = {c: _numeric_column(df, c, p) for c in df.columns if c not in coord_cols}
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
    import open3d as o3d  # heavy import, only when needed

    p = _check_file(path)
    from spharm_mech.io.mesh import read_ply

    read_ply(p)  # a malformed PLY can crash open3d's reader: refuse it first
    pcd = o3d.t.io.read_point_cloud(str(p))
    if "positions" not in pcd.point:
        raise InputError(f"{p}: no vertices could be read from the PLY file")
    xyz = pcd.point["positions"].numpy().astype(float)
    genes = {}
    for k in pcd.point:
        v = pcd.point[k].numpy()
        if k not in _PLY_NON_GENE and v.size == xyz.shape[0]:  # scalar properties only
            genes[k] = v.astype(float).reshape(-1)
    return validate_points(xyz, genes, source=str(p), min_points=min_points)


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
    p = _check_file(path)
    df = _read_table(p)
    if df.shape[1] == 0:
        raise InputError(f"{p}: no gene columns")
    genes = {c: _numeric_column(df, c, p) for c in df.columns}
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
    dp = _check_file(dge)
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
