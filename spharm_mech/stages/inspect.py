"""``spharm-mech inspect FILE``: what the tool sees in an input file, before anything runs.

One report (a dict, always valid JSON: :func:`to_json` writes null for NaN) per file, for
every input kind: ``points`` (nuclei tables, BDTNP ``geometry.txt``, PLY point clouds),
``genes`` (a gene table such as BDTNP ``dge.txt``), ``mesh``, ``shape`` (``.shp3``),
``tracks`` and ``cells``. Keys: ``file``, ``kind``, ``format``, the counts of the kind
(``n_points``; ``n_spots`` + ``n_tracks``; ``n_vertices`` + ``n_faces``; ``lmax`` +
``fields``), ``dimensions`` (2 or 3), ``extent`` (``min``, ``max``, ``size`` per axis),
``units`` as stated (``"unknown"`` when the file does not say), ``columns`` (the file's
column used for each role), ``time`` (tracks: range and step, minutes or frames),
``warnings`` (2D, pixel-like units, duplicates, several clusters, a mesh not closed or not
genus 0) and ``refused``: the one-line error the tool's reader or comparison would stop
with, or null.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from spharm_mech.errors import InputError
from spharm_mech.io import units as U

PathLike = str | os.PathLike
KINDS = ("points", "genes", "mesh", "shape", "tracks", "cells")
_MESH_SUFFIXES = (".obj", ".stl", ".off", ".gltf", ".glb")


# -- helpers ------------------------------------------------------------------------------
def _clean(value):
    """JSON-safe: numpy → Python, NaN/inf → None, tuples → lists."""
    if isinstance(value, Mapping):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_clean(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def to_json(report: Mapping, **kwargs) -> str:
    """``report`` as JSON with null where a number is undefined (never a bare NaN)."""
    return json.dumps(_clean(report), allow_nan=False, **kwargs)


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

    clean = _clean(report)
    for key, value in clean.items():
        if key not in ("warnings", "refused"):
            walk(key, value)
    lines += [f"warning: {w}" for w in clean.get("warnings", [])]
    if clean.get("refused"):
        lines.append(f"refused: {clean['refused']}")
    return "\n".join(lines)


def _extent(xyz: np.ndarray) -> dict:
    if len(xyz) == 0:
        return {"min": None, "max": None, "size": None}
    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    return {"min": lo.tolist(), "max": hi.tolist(), "size": (hi - lo).tolist()}


def _dimensions(xyz: np.ndarray) -> int:
    """2 when all z are equal or the points are (numerically) coplanar, else 3."""
    if len(xyz) < 4 or np.ptp(xyz[:, 2]) == 0:
        return 2
    s = np.linalg.svd(xyz - xyz.mean(axis=0), compute_uv=False)
    return 2 if s[-1] <= 1e-9 * s[0] else 3


def _geometry_warnings(xyz: np.ndarray, what: str, warnings: list[str], *, units_stated: bool):
    """2D, extent unlike an embryo's (when units are not stated), integer coordinates."""
    if len(xyz) == 0:
        return
    if _dimensions(xyz) == 2:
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


def _cluster_warnings(xyz: np.ndarray, what: str, report: dict, warnings: list[str]) -> None:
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


def _refusal(func, *args, **kwargs) -> str | None:
    try:
        func(*args, **kwargs)
    except InputError as exc:
        return str(exc)
    return None


# -- kinds --------------------------------------------------------------------------------
def _ply_faces(path: Path) -> int:
    """Faces declared in a PLY header (0 if none); InputError if it is not a PLY."""
    with open(path, "rb") as fh:
        head = fh.read(65536)
    if not head.startswith(b"ply"):
        raise InputError(f"{path}: not a PLY file (no 'ply' magic)")
    end = head.find(b"end_header")
    text = head[: end if end >= 0 else len(head)].decode("latin-1")
    for line in text.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0] == "element" and parts[1] == "face":
            try:
                return int(parts[2])
            except ValueError:
                raise InputError(f"{path}: bad PLY face count {parts[2]!r}") from None
    return 0


def detect_kind(path: PathLike, columns=None) -> str:
    """The input kind of ``path`` (one of :data:`KINDS`), from its name and content."""
    from spharm_mech.io import points as P
    from spharm_mech.io.cells import AXIS_COLUMNS, COV_COLUMNS
    from spharm_mech.io.tracks import TRACKMATE_COLUMNS, _is_xml, sniff_separator

    p = Path(path)
    if p.is_dir():
        raise InputError(f"{p}: is a directory, not a file")
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    suffix = p.suffix.lower()
    if suffix == ".shp3":
        return "shape"
    if suffix in _MESH_SUFFIXES:
        return "mesh"
    if suffix == ".ply":
        return "mesh" if _ply_faces(p) > 0 else "points"
    if _is_xml(p):
        return "tracks"
    if columns:
        return "tracks"
    sep = sniff_separator(p)
    with open(p, encoding="utf-8", errors="replace") as fh:
        header = next((ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")), "")
    if sep in (",", r"\s+") and "," not in header:  # whitespace-separated (geometry.txt)
        names = header.split()
    else:
        names = [c.strip() for c in header.split(sep)]
    lower = {c.lower() for c in names}
    if all(c in names for c in TRACKMATE_COLUMNS[:3]) or {"track_id", "t", "x", "y"} <= lower:
        return "tracks"
    if {"x", "y", "z"} <= set(names) and (
        all(c in names for c in AXIS_COLUMNS) or all(c in names for c in COV_COLUMNS)
    ):
        return "cells"
    if all(any(a in lower for a in aliases) for aliases in P._COORD_ALIASES.values()):
        return "points"
    return "genes"


def _inspect_points(path: Path) -> dict:
    from spharm_mech.io import points as P

    warnings: list[str] = []
    if path.suffix.lower() == ".ply":
        import open3d as o3d

        from spharm_mech.io.mesh import read_ply

        read_ply(path)  # a malformed PLY can crash open3d's reader: refuse it first
        pcd = o3d.t.io.read_point_cloud(str(path))
        if "positions" not in pcd.point:
            raise InputError(f"{path}: no vertices could be read from the PLY file")
        xyz = pcd.point["positions"].numpy().astype(float)
        genes = {
            k: pcd.point[k].numpy().reshape(-1).astype(float)
            for k in pcd.point
            if k not in ("positions", "normals", "colors") and pcd.point[k].numpy().size == len(xyz)
        }
        fmt, cols = "PLY point cloud", {"x": "x", "y": "y", "z": "z"}
    else:
        df = P._read_table(path)
        lower = {c.lower(): c for c in df.columns}
        cols = {}
        for axis, aliases in P._COORD_ALIASES.items():
            found = next((lower[a] for a in aliases if a in lower), None)
            if found is None:
                raise InputError(f"{path}: missing '{axis}' coordinate column")
            cols[axis] = found
        xyz = np.column_stack([P._numeric_column(df, c, path) for c in cols.values()])
        genes = {c: P._numeric_column(df, c, path) for c in df.columns if c not in cols.values()}
        fmt = "points table" + (" (BDTNP geometry.txt)" if cols["x"] == "xcoord" else "")
    finite = np.isfinite(xyz).all(axis=1)
    if (~finite).any():
        warnings.append(f"{int((~finite).sum())} points with NaN/inf coordinates")
    good = xyz[finite]
    report: dict = {
        "kind": "points",
        "format": fmt,
        "n_points": int(len(xyz)),
        "dimensions": _dimensions(good),
        "extent": _extent(good),
        "units": {"length": "unknown"},
        "columns": cols,
        "fields": list(genes),
    }
    _geometry_warnings(good, "points", warnings, units_stated=False)
    n_dup = duplicate_count(good)
    report["duplicates"] = n_dup
    if n_dup:
        warnings.append(f"{n_dup} duplicate points")
    if len(good) >= 3:
        _cluster_warnings(good, "points", report, warnings)
    report["warnings"] = warnings
    report["refused"] = _refusal(P.validate_points, xyz, genes, source=str(path))
    return report


def _inspect_genes(path: Path) -> dict:
    from spharm_mech.io import points as P

    df = P._read_table(path)
    values = {c: P._numeric_column(df, c, path) for c in df.columns}
    arr = np.column_stack(list(values.values())) if values else np.zeros((0, 0))
    warnings = []
    n_bad = int((~np.isfinite(arr)).sum()) if arr.size else 0
    if n_bad:
        warnings.append(f"{n_bad} empty or non-finite values")
    finite = arr[np.isfinite(arr)] if arr.size else np.zeros(0)
    return {
        "kind": "genes",
        "format": "gene table",
        "n_rows": int(len(df)),
        "n_fields": int(len(values)),
        "fields": list(values),
        "dimensions": None,
        "extent": None,
        "value_range": [float(finite.min()), float(finite.max())] if finite.size else None,
        "units": {"values": "unknown"},
        "columns": {"fields": f"every column ({len(values)})"},
        "warnings": warnings,
        "refused": _refusal(P.read_gene_table, path),
    }


def _inspect_mesh(path: Path) -> dict:
    from spharm_mech.io.mesh import read_mesh_fields
    from spharm_mech.reconstruct.mesh import load_mesh
    from spharm_mech.surface.mesh import edge_stats, euler_characteristic, n_components

    verts, faces = load_mesh(path)
    fields = read_mesh_fields(path, len(verts)) if path.suffix.lower() == ".ply" else {}
    es = edge_stats(faces)
    euler = euler_characteristic(faces, len(es["edges"]))
    n_comp = n_components(len(verts), faces)
    closed = es["n_boundary"] == 0
    manifold = es["n_nonmanifold"] == 0
    warnings: list[str] = []
    report: dict = {
        "kind": "mesh",
        "format": f"{path.suffix.lower().lstrip('.').upper()} mesh",
        "n_vertices": int(len(verts)),
        "n_faces": int(len(faces)),
        "dimensions": _dimensions(verts),
        "extent": _extent(verts),
        "units": {"length": "unknown"},
        "columns": {"x": "x", "y": "y", "z": "z"},
        "fields": list(fields),
        "n_components": n_comp,
        "n_boundary_edges": es["n_boundary"],
        "n_nonmanifold_edges": es["n_nonmanifold"],
        "euler": euler,
    }
    n_holes = 0
    if not closed and manifold:
        from spharm_mech.reconstruct.mesh import boundary_loops

        n_holes = len(boundary_loops(faces))
    # manifold surface with b boundary loops: chi = 2 C - 2 g - b
    genus2 = 2 * n_comp - euler - n_holes
    report["genus"] = (genus2 // 2 if genus2 % 2 == 0 else genus2 / 2) if manifold else None
    if not closed:
        warnings.append(
            f"mesh not closed: {es['n_boundary']} boundary edges"
            + (f" in {n_holes} holes" if n_holes is not None else "")
            + " (from-mesh closes holes up to --max-hole-edges)"
        )
        report["n_holes"] = n_holes
    if not manifold:
        warnings.append(f"mesh not manifold: {es['n_nonmanifold']} edges in > 2 faces")
    if n_comp > 1:
        warnings.append(f"mesh has {n_comp} connected components (one surface is needed)")
    if manifold and report["genus"] != 0:
        warnings.append(
            f"mesh is not genus 0 (Euler characteristic {euler}, genus {report['genus']:g})"
        )
    _geometry_warnings(verts, "mesh", warnings, units_stated=False)
    n_dup = duplicate_count(verts)
    report["duplicate_vertices"] = n_dup
    if n_dup:
        warnings.append(f"{n_dup} duplicate vertices (merged by from-mesh)")
    report["warnings"] = warnings
    report["refused"] = None
    return report


def _inspect_shape(path: Path) -> dict:
    from spharm_mech.io.shp3 import read_shp3

    shape = read_shp3(path)
    verts = shape.triangulate(3).verts
    units = shape.metadata.get("units", {}) if isinstance(shape.metadata, Mapping) else {}
    m = shape.measure()
    warnings: list[str] = []
    _geometry_warnings(verts, "shape", warnings, units_stated="length" in units)
    return {
        "kind": "shape",
        "format": ".shp3" + ("" if "source_convention" in shape.metadata else " + JSON sidecar"),
        "lmax": int(shape.lmax),
        "fields": list(shape.field_names),
        "n_coefficients": int(shape.coeffs.shape[0]),
        "dimensions": 3,
        "extent": _extent(verts),
        "units": {"length": units.get("length", "unknown")},
        "columns": {"x": "x", "y": "y", "z": "z"},
        "area": m.get("area"),
        "volume": m.get("volume"),
        "warnings": warnings,
        "refused": None,
    }


def _time_summary(values: np.ndarray) -> dict:
    u = np.unique(values)
    steps = np.diff(u)
    return {
        "min": u.min().item(),  # frames stay integers
        "max": u.max().item(),
        "n_time_points": int(len(u)),
        "step": np.median(steps).item() if len(steps) else None,
        "regular": bool(np.allclose(steps, steps[0], rtol=1e-6)) if len(steps) else None,
    }


def _inspect_tracks(path: Path, columns, scale, time_scale) -> dict:
    import warnings as _w

    from spharm_mech.io.tracks import check_tracks_for_comparison, read_tracks, track_info

    notes: list[str] = []
    with _w.catch_warnings(record=True) as caught:
        _w.simplefilter("always")
        df = read_tracks(path, columns=columns, scale=scale, time_scale=time_scale)
    notes += [str(w.message).removeprefix(f"{path}: ") for w in caught]
    info = track_info(df)
    xyz = df[["x", "y", "z"]].to_numpy()
    time: dict = {}
    if "t" in df:
        unit = "min" if info["time_scale_min"] is not None else info["units"]["time"]
        time["t"] = {**_time_summary(df["t"].to_numpy()), "unit": unit}
    if "frame" in df:
        time["frame"] = _time_summary(df["frame"].to_numpy())
        if info.get("frame_interval_min") is not None:
            time["frame"]["interval_min"] = info["frame_interval_min"]
    per_track = df.groupby("track_id").size()
    key = "t" if "t" in df else "frame"
    dup = int(df.duplicated(["track_id", key], keep=False).sum())
    report: dict = {
        "kind": "tracks",
        "format": info["format"],
        "n_spots": int(len(df)),
        "n_tracks": int(per_track.size),
        "n_branches": info.get("n_branches"),
        "dimensions": info["dimensions"],
        "extent": _extent(xyz),
        "extent_unit": "um" if info["length_scale_um"] is not None else info["units"]["length"],
        "units": info["units"],
        "scale_um_per_unit": info["length_scale_um"],
        "columns": info["columns"],
        "time": time,
    }
    if info["dimensions"] == 2:
        notes.append("tracks are 2D (all z equal): refused for a 3D comparison without --allow-2d")
    if info["length_scale_um"] is None:
        kind = "pixel" if U.is_pixel_unit(info["units"]["length"]) else "unknown"
        notes.append(f"length unit {kind}: a comparison needs --scale")
    else:
        w = U.extent_warning(float(np.ptp(xyz, axis=0).max()), "tracks (um)")
        if w and np.ptp(xyz, axis=0).max() > U.EMBRYO_EXTENT_UM[1]:
            notes.append(w)
    if dup:
        notes.append(f"{dup} spots share a (track, {key}) (divisions or duplicates)")
    if info.get("n_branches"):
        notes.append(
            f"{info['n_branches']} branch points (divisions): daughters share the track id"
        )
    singles = int((per_track < 2).sum())
    if singles:
        notes.append(f"{singles} tracks with a single spot")
    report["warnings"] = notes
    report["refused"] = _refusal(
        check_tracks_for_comparison, df, str(path), use_frames="t" not in df
    )
    return report


def _inspect_cells(path: Path, scale) -> dict:
    from spharm_mech.io.cells import read_cells

    table, tensors = read_cells(path, scale=scale)
    info = table.attrs["cells"]
    xyz = table[["x", "y", "z"]].to_numpy()
    warnings: list[str] = []
    _geometry_warnings(xyz, "cells", warnings, units_stated=scale is not None)
    n_dup = duplicate_count(xyz)
    if n_dup:
        warnings.append(f"{n_dup} cells with duplicate centroids")
    return {
        "kind": "cells",
        "format": info["format"],
        "n_cells": int(len(table)),
        "dimensions": info["dimensions"],
        "extent": _extent(xyz),
        "units": {"length": "unknown" if scale is None else "scaled to um"},
        "columns": info["columns"],
        "warnings": warnings,
        "refused": None,
    }


def inspect_file(
    path: PathLike,
    *,
    kind: str | None = None,
    columns=None,
    scale=None,
    time_scale=None,
) -> dict:
    """Report what the tool reads from ``path`` (see the module docstring).

    Parameters
    ----------
    path : path-like
    kind : str, optional
        One of :data:`KINDS`; default: :func:`detect_kind`.
    columns, scale, time_scale
        Track-reading options (:func:`spharm_mech.io.tracks.read_tracks`); ``scale`` also
        for cells.

    Raises
    ------
    InputError
        The file cannot be read at all as that kind.
    """
    p = Path(path)
    kind = kind or detect_kind(p, columns)
    if kind not in KINDS:
        raise InputError(f"{p}: unknown kind {kind!r}; choose from {list(KINDS)}")
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    if kind == "points":
        body = _inspect_points(p)
    elif kind == "genes":
        body = _inspect_genes(p)
    elif kind == "mesh":
        body = _inspect_mesh(p)
    elif kind == "shape":
        body = _inspect_shape(p)
    elif kind == "tracks":
        body = _inspect_tracks(p, columns, scale, time_scale)
    else:
        body = _inspect_cells(p, scale)
    return _clean({"file": str(p), **body})


__all__ = [
    "KINDS",
    "clusters",
    "detect_kind",
    "duplicate_count",
    "format_text",
    "inspect_file",
    "to_json",
]
