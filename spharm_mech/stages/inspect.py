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

import os
from pathlib import Path

from spharm_mech.errors import InputError
from spharm_mech.stages.inspect_kinds import (
    inspect_cells,
    inspect_genes,
    inspect_mesh,
    inspect_points,
    inspect_shape,
    inspect_tracks,
)

# the report's parts live in inspect_report.py; their names stay importable from here
from spharm_mech.stages.inspect_report import (
    clean,
    clusters,
    duplicate_count,
    format_text,
    to_json,
)

PathLike = str | os.PathLike
KINDS = ("points", "genes", "mesh", "shape", "tracks", "cells")
_MESH_SUFFIXES = (".obj", ".stl", ".off", ".gltf", ".glb")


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
    from spharm_mech.io.cells import AXIS_COLUMNS, COV_COLUMNS
    from spharm_mech.io.point_tables import coord_columns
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
    if None not in coord_columns(names).values():
        return "points"
    return "genes"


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
        body = inspect_points(p)
    elif kind == "genes":
        body = inspect_genes(p)
    elif kind == "mesh":
        body = inspect_mesh(p)
    elif kind == "shape":
        body = inspect_shape(p)
    elif kind == "tracks":
        body = inspect_tracks(p, columns, scale, time_scale)
    else:
        body = inspect_cells(p, scale)
    return clean({"file": str(p), **body})


__all__ = [
    "KINDS",
    "clusters",
    "detect_kind",
    "duplicate_count",
    "format_text",
    "inspect_file",
    "to_json",
]
