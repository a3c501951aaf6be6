"""``.shp3`` shape files of the original SPHARM-MECH, read and written both ways.

Format (text)::

    n_shapes = 1
    L_max = L
    n_components = 3+F
    x<TAB>y<TAB>z<TAB>field1...        tag line
    (L+1)² rows of 3+F numbers, row index L²+L+K

Quirks of the original's files, all accepted: 3-digit exponents
(``5.773503e-001``), CRLF line ends, a trailing newline kept in the last tag
(so a blank line may follow the tag line), odd tags such as ``hbP__6]``, and
single precision (7 digits). We write full double precision (17 significant
digits) in the same layout.

Convention border: the original evaluated its basis with the Condon–Shortley
phase, ours has none (:mod:`spharm_mech.conventions`), so every coefficient
with odd |K| changes sign on read and on write. (Geometrically the two
readings are the same surface reparameterised by φ → φ + π; converting keeps
each file's (θ, φ) ↔ point correspondence identical to the original's.)
A JSON sidecar ``<file>.json`` holds what ``.shp3`` cannot: units, frame,
provenance, software version.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from spharm_mech import __version__
from spharm_mech.conventions import LENGTH_UNIT, SH_NORMALISATION
from spharm_mech.errors import InputError
from spharm_mech.sh.basis import degree_order
from spharm_mech.surface.checks import check_geometry
from spharm_mech.surface.shape import SHShape


class ShapeFileError(InputError):
    """A malformed ``.shp3`` file; the message names the file and line."""


def condon_shortley_signs(lmax: int) -> NDArray[np.float64]:
    """``(−1)^|K|`` per flat coefficient: the factor between the original's basis and ours."""
    _, order = degree_order(lmax)
    return np.where(np.abs(order) % 2 == 1, -1.0, 1.0)


def _header_value(path: Path, line_no: int, line: str, key: str) -> int:
    name, sep, value = line.partition("=")
    if not sep or name.strip() != key:
        raise ShapeFileError(f"{path}:{line_no}: expected '{key} = <integer>', found {line!r}")
    try:
        number = int(value.strip())
    except ValueError:
        raise ShapeFileError(
            f"{path}:{line_no}: '{key}' must be an integer, found {value.strip()!r}"
        ) from None
    if number < 0:
        raise ShapeFileError(f"{path}:{line_no}: '{key}' must be >= 0, found {number}")
    return number


def read_shp3(path: str | os.PathLike, *, check: bool = True) -> SHShape:
    """Read a ``.shp3`` file (and its JSON sidecar, if present).

    Parameters
    ----------
    path : path-like
    check : bool
        Refuse degenerate geometry (zero or non-finite area or volume, undefined
        normals: :func:`spharm_mech.surface.checks.check_geometry`).

    Returns
    -------
    SHShape
        Coefficients converted to the project's convention. ``metadata``
        holds the sidecar's content, or ``{"source_convention": "original"}``.

    Raises
    ------
    ShapeFileError
        Missing file, bad header, wrong counts, non-numeric or non-finite values;
        the message names the file and line.
    InputError
        Degenerate geometry (with ``check``).
    """
    path = Path(path)
    if path.is_dir():
        raise ShapeFileError(f"{path}: is a directory, not a .shp3 shape file")
    if not path.is_file():
        raise ShapeFileError(f"{path}: no such shape file")
    try:
        text = path.read_text(encoding="utf-8", errors="strict")
    except UnicodeDecodeError as exc:
        raise ShapeFileError(f"{path}: not a text .shp3 file ({exc.reason})") from None
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    if len(lines) < 4:
        raise ShapeFileError(f"{path}: truncated header ({len(lines)} lines, need 4)")
    n_shapes = _header_value(path, 1, lines[0], "n_shapes")
    if n_shapes != 1:
        raise ShapeFileError(f"{path}:1: only n_shapes = 1 is supported, found {n_shapes}")
    lmax = _header_value(path, 2, lines[1], "L_max")
    n_components = _header_value(path, 3, lines[2], "n_components")
    if n_components < 3:
        raise ShapeFileError(f"{path}:3: n_components must be >= 3 (x, y, z), found {n_components}")
    tags = [t.strip() for t in lines[3].split("\t")]
    tags = [t for t in tags if t]
    if len(tags) != n_components:
        raise ShapeFileError(
            f"{path}:4: {len(tags)} tags on the tag line but n_components = {n_components}"
        )
    if tags[:3] != ["x", "y", "z"]:
        raise ShapeFileError(f"{path}:4: the first three tags must be x, y, z, found {tags[:3]}")
    if len(set(tags)) != len(tags):
        raise ShapeFileError(f"{path}:4: duplicate field names in {tags}")
    n_rows = (lmax + 1) ** 2
    rows: list[list[float]] = []
    for line_no, line in enumerate(lines[4:], start=5):
        stripped = line.strip()
        if not stripped:
            continue  # the original's blank line after the tags, and trailing newlines
        if len(rows) == n_rows:
            raise ShapeFileError(
                f"{path}:{line_no}: more than the {n_rows} rows L_max = {lmax} needs"
            )
        parts = stripped.split()
        if len(parts) != n_components:
            raise ShapeFileError(
                f"{path}:{line_no}: {len(parts)} values, expected n_components = {n_components}"
            )
        try:
            values = [float(p) for p in parts]
        except ValueError:
            bad = next(p for p in parts if not _is_float(p))
            raise ShapeFileError(f"{path}:{line_no}: not a number: {bad!r}") from None
        if not all(math.isfinite(v) for v in values):
            raise ShapeFileError(f"{path}:{line_no}: NaN or infinite coefficient")
        rows.append(values)
    if len(rows) != n_rows:
        raise ShapeFileError(
            f"{path}: truncated: {len(rows)} coefficient rows, L_max = {lmax} needs {n_rows}"
        )
    data = np.array(rows) * condon_shortley_signs(lmax)[:, None]
    fields = {tag: data[:, 3 + i] for i, tag in enumerate(tags[3:])}
    metadata = read_sidecar(path) or {"source_convention": "original SPHARM-MECH .shp3"}
    shape = SHShape(data[:, :3], fields, metadata)
    if check:
        check_geometry(shape, str(path))
    return shape


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def sidecar_path(path: str | os.PathLike) -> Path:
    """The JSON sidecar that belongs to a shape file: ``<file>.json``."""
    return Path(str(path) + ".json")


def read_sidecar(path: str | os.PathLike) -> dict | None:
    """The sidecar of ``path`` as a dict, or None if there is none."""
    side = sidecar_path(path)
    if not side.is_file():
        return None
    try:
        return json.loads(side.read_text())
    except json.JSONDecodeError as exc:
        raise ShapeFileError(f"{side}:{exc.lineno}: invalid JSON sidecar ({exc.msg})") from None


def write_shp3(shape: SHShape, path: str | os.PathLike, *, sidecar: bool = True) -> Path:
    """Write a shape as ``.shp3`` (full double precision) plus its JSON sidecar.

    The file is written to a temporary name and renamed, so an interrupted
    write never leaves a partial file under the final name.

    Parameters
    ----------
    shape : SHShape
    path : path-like
    sidecar : bool
        Also write ``<path>.json`` with units, frame, provenance, version.

    Returns
    -------
    Path
    """
    path = Path(path)
    for name in shape.field_names:
        if not name or any(c in name for c in "\t\n\r "):
            raise ValueError(f"field name {name!r} cannot be written to .shp3 (whitespace)")
    data = shape.all_coefficients() * condon_shortley_signs(shape.lmax)[:, None]
    tags = ["x", "y", "z", *shape.field_names]
    header = (
        f"n_shapes = 1\nL_max = {shape.lmax}\nn_components = {len(tags)}\n" + "\t".join(tags) + "\n"
    )
    body = "\n".join("\t".join(f"{v:.17e}" for v in row) for row in data) + "\n"
    _atomic_write(path, header + body)
    if sidecar:
        meta = {
            "software": "spharm-mech",
            "version": __version__,
            "units": {"length": LENGTH_UNIT},
            "sh_convention_in_memory": SH_NORMALISATION,
            "sh_convention_in_file": "original SPHARM-MECH (Condon-Shortley phase)",
            "lmax": shape.lmax,
            "fields": shape.field_names,
        }
        meta.update(_jsonable(shape.metadata))
        _atomic_write(sidecar_path(path), json.dumps(meta, indent=2, sort_keys=True) + "\n")
    return path


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def _atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)
