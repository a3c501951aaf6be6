"""One report per input kind for ``spharm-mech inspect``: points, genes, mesh, shape,
tracks and cells (keys in the docstring of :mod:`spharm_mech.stages.inspect`).

Each ``inspect_<kind>(path, ...)`` reads the file as the tool's reader would, states
what it found and, under ``refused``, the one-line error that reader (or the
comparison) would stop with.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from spharm_mech.errors import InputError
from spharm_mech.io import units as U
from spharm_mech.stages.inspect_report import (
    cluster_warnings,
    dimensions,
    duplicate_count,
    extent,
    geometry_warnings,
    refusal,
)

__all__ = [
    "inspect_cells",
    "inspect_genes",
    "inspect_mesh",
    "inspect_points",
    "inspect_shape",
    "inspect_tracks",
]


def inspect_points(path: Path) -> dict:
    """Report on a points table, BDTNP ``geometry.txt`` or PLY point cloud."""
    from spharm_mech.io.point_tables import coord_columns, numeric_column, read_table
    from spharm_mech.io.points import read_ply_arrays, validate_points

    warnings: list[str] = []
    if path.suffix.lower() == ".ply":
        xyz, genes = read_ply_arrays(path)
        fmt, cols = "PLY point cloud", {"x": "x", "y": "y", "z": "z"}
    else:
        df = read_table(path)
        cols = coord_columns(df.columns)
        for axis, column in cols.items():
            if column is None:
                raise InputError(f"{path}: missing '{axis}' coordinate column")
        xyz = np.column_stack([numeric_column(df, c, path) for c in cols.values()])
        genes = {c: numeric_column(df, c, path) for c in df.columns if c not in cols.values()}
        fmt = "points table" + (" (BDTNP geometry.txt)" if cols["x"] == "xcoord" else "")
    finite = np.isfinite(xyz).all(axis=1)
    if (~finite).any():
        warnings.append(f"{int((~finite).sum())} points with NaN/inf coordinates")
    good = xyz[finite]
    report: dict = {
        "kind": "points",
        "format": fmt,
        "n_points": int(len(xyz)),
        "dimensions": dimensions(good),
        "extent": extent(good),
        "units": {"length": "unknown"},
        "columns": cols,
        "fields": list(genes),
    }
    geometry_warnings(good, "points", warnings, units_stated=False)
    n_dup = duplicate_count(good)
    report["duplicates"] = n_dup
    if n_dup:
        warnings.append(f"{n_dup} duplicate points")
    if len(good) >= 3:
        cluster_warnings(good, "points", report, warnings)
    report["warnings"] = warnings
    report["refused"] = refusal(validate_points, xyz, genes, source=str(path))
    return report


def inspect_genes(path: Path) -> dict:
    """Report on a gene table (one column per gene, e.g. BDTNP ``dge.txt``)."""
    from spharm_mech.io.point_tables import numeric_column, read_table
    from spharm_mech.io.points import read_gene_table

    df = read_table(path)
    values = {c: numeric_column(df, c, path) for c in df.columns}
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
        "refused": refusal(read_gene_table, path),
    }


def inspect_mesh(path: Path) -> dict:
    """Report on a triangle mesh: counts, components, holes, genus, duplicates."""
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
        "dimensions": dimensions(verts),
        "extent": extent(verts),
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
    geometry_warnings(verts, "mesh", warnings, units_stated=False)
    n_dup = duplicate_count(verts)
    report["duplicate_vertices"] = n_dup
    if n_dup:
        warnings.append(f"{n_dup} duplicate vertices (merged by from-mesh)")
    report["warnings"] = warnings
    report["refused"] = None
    return report


def inspect_shape(path: Path) -> dict:
    """Report on an SH shape (``.shp3`` + optional sidecar): degree, fields, size."""
    from spharm_mech.io.shp3 import read_shp3

    shape = read_shp3(path)
    verts = shape.triangulate(3).verts
    units = shape.metadata.get("units", {}) if isinstance(shape.metadata, Mapping) else {}
    m = shape.measure()
    warnings: list[str] = []
    geometry_warnings(verts, "shape", warnings, units_stated="length" in units)
    return {
        "kind": "shape",
        "format": ".shp3" + ("" if "source_convention" in shape.metadata else " + JSON sidecar"),
        "lmax": int(shape.lmax),
        "fields": list(shape.field_names),
        "n_coefficients": int(shape.coeffs.shape[0]),
        "dimensions": 3,
        "extent": extent(verts),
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


def inspect_tracks(path: Path, columns, scale, time_scale) -> dict:
    """Report on a tracks file as :func:`~spharm_mech.io.tracks.read_tracks` reads it with
    these options: spots, tracks, time points, units, what a comparison would refuse."""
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
        "extent": extent(xyz),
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
    report["refused"] = refusal(
        check_tracks_for_comparison, df, str(path), use_frames="t" not in df
    )
    return report


def inspect_cells(path: Path, scale) -> dict:
    """Report on a cells table (centroids with shape axes or covariances)."""
    from spharm_mech.io.cells import read_cells

    table, tensors = read_cells(path, scale=scale)
    info = table.attrs["cells"]
    xyz = table[["x", "y", "z"]].to_numpy()
    warnings: list[str] = []
    geometry_warnings(xyz, "cells", warnings, units_stated=scale is not None)
    n_dup = duplicate_count(xyz)
    if n_dup:
        warnings.append(f"{n_dup} cells with duplicate centroids")
    return {
        "kind": "cells",
        "format": info["format"],
        "n_cells": int(len(table)),
        "dimensions": info["dimensions"],
        "extent": extent(xyz),
        "units": {"length": "unknown" if scale is None else "scaled to um"},
        "columns": info["columns"],
        "warnings": warnings,
        "refused": None,
    }
