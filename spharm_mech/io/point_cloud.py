"""A point cloud in µm and the checks every point reader runs on it.

:class:`PointCloud` is what the readers of :mod:`spharm_mech.io.points` return;
:func:`validate_points` raises :class:`~spharm_mech.errors.InputError` with a one-line
message naming the file and the first failed check (NaN/inf, too few points, gene
columns of the wrong length, duplicates, several clusters, a planar cloud).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from spharm_mech.errors import InputError

__all__ = ["PointCloud", "cluster_sizes", "validate_points"]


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
