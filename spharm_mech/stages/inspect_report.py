"""What every ``spharm-mech inspect`` report holds, whatever the kind of file.

JSON and text output (:func:`to_json` writes null for NaN), the extent and
dimensionality of a set of points, the warnings on its geometry (2D, an extent
unlike an embryo's, integer coordinates, several clusters), duplicate counts and
the reader's refusal as one line. The reports themselves are built in
:mod:`spharm_mech.stages.inspect_kinds`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping

import numpy as np

from spharm_mech.errors import InputError
from spharm_mech.io import units as U

__all__ = [
    "clean",
    "cluster_warnings",
    "clusters",
    "dimensions",
    "duplicate_count",
    "extent",
    "format_text",
    "geometry_warnings",
    "refusal",
    "to_json",
]


def clean(value):
    """JSON-safe: numpy → Python, NaN/inf → None, tuples → lists."""
    if isinstance(value, Mapping):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [clean(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def to_json(report: Mapping, **kwargs) -> str:
    """``report`` as JSON with null where a number is undefined (never a bare NaN)."""
    return json.dumps(clean(report), allow_nan=False, **kwargs)


def format_text(report: Mapping) -> str:
    """``key: value`` lines (nested keys joined by dots), warnings last."""
    lines: list[str] = []

    def walk(prefix: str, value) -> None:
        if isinstance(value, Mapping) and value:
            for k, v in value.items():
                walk(f"{prefix}.{k}" if prefix else str(k), v)
        else:
            if isinstance(value, list) and len(value) > 12:
                value = [*value[:12], f"... ({len(value)} in all)"]
            lines.append(f"{prefix}: {value}")

    safe = clean(report)
    for key, value in safe.items():
        if key not in ("warnings", "refused"):
            walk(key, value)
    lines += [f"warning: {w}" for w in safe.get("warnings", [])]
    if safe.get("refused"):
        lines.append(f"refused: {safe['refused']}")
    return "\n".join(lines)


def extent(xyz: np.ndarray) -> dict:
    if len(xyz) == 0:
        return {"min": None, "max": None, "size": None}
    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    return {"min": lo.tolist(), "max": hi.tolist(), "size": (hi - lo).tolist()}


def dimensions(xyz: np.ndarray) -> int:
    """2 when all z are equal or the points are (numerically) coplanar, else 3."""
    if len(xyz) < 4 or np.ptp(xyz[:, 2]) == 0:
        return 2
    s = np.linalg.svd(xyz - xyz.mean(axis=0), compute_uv=False)
    return 2 if s[-1] <= 1e-9 * s[0] else 3


def geometry_warnings(xyz: np.ndarray, what: str, warnings: list[str], *, units_stated: bool):
    """2D, extent unlike an embryo's (when units are not stated), integer coordinates."""
    if len(xyz) == 0:
        return
    if dimensions(xyz) == 2:
        warnings.append(f"{what} are 2D (all z equal or coplanar); a 3D surface needs 3D data")
    if not units_stated:
        w = U.extent_warning(float(np.ptp(xyz, axis=0).max()), what)
        if w:
            warnings.append(w)
        if len(xyz) >= 20 and np.all(xyz == np.round(xyz)):
            warnings.append(f"{what}: every coordinate is an integer; pixel/voxel units?")


def duplicate_count(xyz: np.ndarray, rtol: float = 1e-9) -> int:
    """Points within ``rtol`` × bounding-box diagonal of another (counted once each)."""
    from scipy.spatial import cKDTree

    if len(xyz) < 2:
        return 0
    diag = float(np.linalg.norm(np.ptp(xyz, axis=0)))
    pairs = cKDTree(xyz).query_pairs(max(rtol * diag, 0.0), output_type="ndarray")
    return int(len(np.unique(pairs[:, 1]))) if len(pairs) else 0


def clusters(xyz: np.ndarray, *, factor: float = 4.0, max_points: int = 50_000) -> dict:
    """Connected components of the graph linking points closer than ``factor`` × the median
    nearest-neighbour distance (a random subsample of ``max_points`` for big clouds).

    Returns
    -------
    dict
        ``n_clusters`` (components with ≥ 1 % of the points and ≥ 10), ``sizes`` of those
        (largest first, as fractions of the points), ``n_outliers`` (points in smaller
        components), ``radius`` (the linking distance, file units).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    pts = np.unique(xyz, axis=0)
    if len(pts) > max_points:
        pts = pts[np.random.default_rng(0).choice(len(pts), max_points, replace=False)]
    n = len(pts)
    if n < 3:
        return {"n_clusters": 1, "sizes": [1.0], "n_outliers": 0, "radius": None}
    tree = cKDTree(pts)
    d = tree.query(pts, k=2)[0][:, 1]
    radius = factor * float(np.median(d))
    pairs = tree.query_pairs(radius, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    sizes = np.sort(np.bincount(labels))[::-1]
    big = sizes[sizes >= max(10, 0.01 * n)]
    return {
        "n_clusters": int(max(len(big), 1)),
        "sizes": (big / n).round(4).tolist(),
        "n_outliers": int(n - big.sum()),
        "radius": radius,
    }


def cluster_warnings(xyz: np.ndarray, what: str, report: dict, warnings: list[str]) -> None:
    info = clusters(xyz)
    report["clusters"] = info
    if info["n_clusters"] > 1:
        warnings.append(
            f"{what} form {info['n_clusters']} separate clusters (fractions {info['sizes']}, "
            f"linked within {info['radius']:.3g}): several embryos? only one surface is fitted"
        )
    elif info["n_outliers"]:
        warnings.append(
            f"{what}: {info['n_outliers']} stray points away from the main cloud "
            f"(farther than {info['radius']:.3g} from the rest)"
        )


def refusal(func, *args, **kwargs) -> str | None:
    try:
        func(*args, **kwargs)
    except InputError as exc:
        return str(exc)
    return None
