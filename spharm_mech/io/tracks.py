"""Tracked cells (spots over time) from the files labs have, in µm and minutes.

Formats (chosen by content, not by extension)
    * TrackMate spots CSV, version ≥ 7 (header ``LABEL, ID, TRACK_ID, …, POSITION_X,
      POSITION_Y, POSITION_Z, POSITION_T, FRAME`` then three rows: names, short names,
      units such as ``(micron)``, ``(sec)``) and the older single-header export (no units).
    * TrackMate tab-separated spots tables (``.xls``/``.tsv`` "export to IJ tables"), with
      the leading row-index column ImageJ writes; ``;``-separated tables too.
    * TrackMate native XML (``<TrackMate><Model spatialunits=… timeunits=…>``): spots from
      ``AllSpots``, track ids from the ``Edge`` elements of ``AllTracks`` (only the tracks
      listed in ``FilteredTracks`` when that element is present). A spot with two
      successors in time is a branch (a division): both daughters keep the track id.
    * TrackMate's simple tracks XML (``<Tracks spaceUnits=… frameInterval=… timeUnits=…>``
      of ``<particle>``/``<detection t x y z>``).
    * Plain ``track_id, t, x, y, z`` (µm, minutes by this package's convention).
    * Any other table with a column mapping (``columns={"track": "cell", "t": "time",
      "x": "x", …}``) plus ``scale`` (µm per unit) and ``time_scale`` (minutes per unit).

Units
    Stated units are converted (nm, µm/micron/um, mm; ms, s, min, h). ``scale`` and
    ``time_scale`` override what the file states. Pixel, frame or unknown units leave the
    values as they are and are recorded as such; :func:`check_tracks_for_comparison` then
    refuses them. ``z`` may be absent (2D; z = 0); tracks whose z are all equal are 2D.

What was read is in ``table.attrs["tracks"]`` (:func:`track_info`).
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from spharm_mech.errors import InputError
from spharm_mech.io import units as U

# options and warnings (track_options.py) and the XML readers (trackmate_xml.py) are
# imported here so every reader name stays importable from spharm_mech.io.tracks
from spharm_mech.io.track_options import (
    ROLES,
    ObservationWarning,
    TrackOptions,
    _warn,
    parse_columns,
    parse_scale,
    parse_time_scale,
    track_options,
)
from spharm_mech.io.trackmate_xml import _is_xml, _read_xml

PathLike = str | os.PathLike

TRACKMATE_COLUMNS = ("TRACK_ID", "POSITION_X", "POSITION_Y", "POSITION_Z")
PLAIN_COLUMNS = ("track_id", "t", "x", "y", "z")
#: Our table's column for each role.
_OUT = {"track": "track_id", "t": "t", "frame": "frame", "x": "x", "y": "y", "z": "z"}


# -- delimited text -----------------------------------------------------------------------
def _first_line(path: Path) -> str:
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if line.strip() and not line.lstrip().startswith("#"):
                return line
    return ""


def sniff_separator(path: Path) -> str:
    """Tab if the first data line has one, else ``;`` if it has no comma, else ``,``;
    runs of spaces (``\\s+``) for a line with none of these but spaces between words."""
    first = _first_line(path)
    if "\t" in first:
        return "\t"
    if ";" in first and "," not in first:
        return ";"
    if "," not in first and len(first.split()) > 1:
        return r"\s+"
    return ","


def _n_fields(line: str, sep: str) -> int:
    return len(line.split()) if sep == r"\s+" else len(line.split(sep))


def _read_text_table(path: Path, sep: str, **kwargs) -> pd.DataFrame:
    """``path`` as a table of strings (nothing converted), or a one-line InputError."""
    try:
        return pd.read_csv(
            path, sep=sep, dtype=str, keep_default_na=False, comment="#", **kwargs
        )
    except (ValueError, OverflowError) as exc:  # pandas' parser errors are ValueErrors
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{path}: not a readable table ({msg})") from None


def _role_columns(
    path: Path, cols: Mapping[str, str], mapping: Mapping[str, str] | None
) -> tuple[dict[str, str], str]:
    """Role → the file's column, and the format name."""
    if mapping:
        missing = [v for v in mapping.values() if v not in cols]
        if missing:
            raise InputError(
                f"{path}: mapped columns {missing} not in the file; found {list(cols)[:12]}"
            )
        need = [r for r in ("track", "x", "y") if r not in mapping]
        if need or ("t" not in mapping and "frame" not in mapping):
            raise InputError(
                f"{path}: the column mapping needs track, x, y and t or frame (z optional);"
                f" missing {need or ['t or frame']}"
            )
        return {r: cols[c] for r, c in mapping.items()}, "mapped table"
    if all(c in cols for c in TRACKMATE_COLUMNS[:3]):
        if "FRAME" not in cols and "POSITION_T" not in cols:
            raise InputError(f"{path}: TrackMate spots file without FRAME or POSITION_T column")
        out = {"track": cols["TRACK_ID"], "x": cols["POSITION_X"], "y": cols["POSITION_Y"]}
        if "POSITION_Z" in cols:
            out["z"] = cols["POSITION_Z"]
        if "POSITION_T" in cols:
            out["t"] = cols["POSITION_T"]
        if "FRAME" in cols:
            out["frame"] = cols["FRAME"]
        return out, "TrackMate"
    lower = {c.lower(): c for c in cols}
    if all(c in lower for c in PLAIN_COLUMNS[:4]):
        out = {"track": lower["track_id"], "t": lower["t"], "x": lower["x"], "y": lower["y"]}
        if "z" in lower:
            out["z"] = lower["z"]
        return {r: cols[c] for r, c in out.items()}, "plain"
    raise InputError(
        f"{path}: missing columns; need TrackMate {list(TRACKMATE_COLUMNS)} + FRAME/POSITION_T"
        f" or plain {list(PLAIN_COLUMNS)}, or give a column mapping (--columns track=..,t=..,"
        f"x=..,y=..,z=..); found {list(cols)[:12]}"
    )


def _to_numeric(raw: pd.DataFrame, mapping: Mapping[str, str]) -> pd.DataFrame:
    """The mapped string columns as numbers (NaN where a value is not a number)."""
    return pd.DataFrame(
        {k: pd.to_numeric(raw[v].str.strip(), errors="coerce") for k, v in mapping.items()}
    )


def _read_typed(
    path: Path, sep: str, mapping: Mapping[str, str], source: str | None, n_header: int
) -> tuple[pd.DataFrame, pd.Series | None] | None:
    """Fast path: only the needed columns, parsed as floats by pandas' C reader; None when
    that is not certain to read the file as the text path would (a value that is not a
    number; comment, blank or quoted lines among the first; a row-index column without a
    header): the text path then reads it and reports the problem."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        top = [fh.readline() for _ in range(n_header + 2)]
    if any(not line.strip() or "#" in line or '"' in line for line in top):
        return None
    if _n_fields(top[0], sep) != _n_fields(top[-1], sep):
        return None
    names = list(dict.fromkeys(mapping.values()))
    dtype: dict = dict.fromkeys(names, "float64")
    if source is not None:
        dtype[source] = str
    try:
        raw = pd.read_csv(
            path,
            sep=sep,
            usecols=[*names, *([source] if source is not None else [])],
            dtype=dtype,
            skiprows=range(1, n_header + 1),
            comment="#",
            engine="c",
        )
    except (ValueError, OverflowError):
        return None
    numeric = pd.DataFrame({k: raw[v] for k, v in mapping.items()})
    return numeric, raw[source] if source is not None else None


def _read_text(
    path: Path, sep: str, mapping: Mapping[str, str], source: str | None, n_header: int
) -> tuple[pd.DataFrame, pd.Series | None]:
    """Text path: every value read as a string, then converted."""
    raw = _read_text_table(path, sep).iloc[n_header:]
    src = raw[source] if source is not None else None
    return _to_numeric(raw, mapping), src


_UNIT_CELL = re.compile(r"^\s*\((.*)\)\s*$")


def _stated_units(head: pd.DataFrame, mapping: Mapping[str, str], n_header: int) -> dict:
    """Units from TrackMate's unit row (cells like ``(micron)``) among the header rows."""
    out: dict[str, str | None] = {"length": None, "time": None}
    for i in range(n_header):
        row = head.iloc[i]
        m = _UNIT_CELL.match(str(row[mapping["x"]]))
        if not m:
            continue
        out["length"] = U.clean_unit(m.group(1))
        if "t" in mapping:
            mt = _UNIT_CELL.match(str(row[mapping["t"]]))
            out["time"] = U.clean_unit(mt.group(1)) if mt else None
    return out


def _read_delimited(path: Path, mapping_in: Mapping[str, str] | None):
    """(numeric table by role, source column, format, stated units, role → file column)."""
    sep = sniff_separator(path)
    head = _read_text_table(path, sep, nrows=3)
    cols = {str(c).strip(): c for c in head.columns}
    mapping, kind = _role_columns(path, cols, mapping_in)
    source = cols.get("source")
    # TrackMate ≥ 7 writes 3 rows (name, short name, unit) under the header: skip those at
    # the top with no number in any used column (a data row with one bad value is reported)
    top_bad = _to_numeric(head, mapping).isna().all(axis=1).to_numpy()
    n_header = 0
    while n_header < len(top_bad) and top_bad[n_header]:
        n_header += 1
    if kind == "plain":
        n_header = 0  # a plain file has no label rows: a bad first row is reported as such
    stated = _stated_units(head, mapping, n_header)
    numeric, src = _read_typed(path, sep, mapping, source, n_header) or _read_text(
        path, sep, mapping, source, n_header
    )
    if kind == "TrackMate":
        kind = {"\t": "TrackMate TSV", ";": "TrackMate CSV (;)", r"\s+": "TrackMate table"}.get(
            sep, "TrackMate CSV"
        )
        kind += " (v7 header)" if n_header == 3 else ""
    elif kind == "plain":
        stated = {"length": "um", "time": "min"}  # the plain format's convention
    numeric = numeric.rename(columns=_OUT)
    coords = numeric[["x", "y"] + (["z"] if "z" in numeric else [])].to_numpy(float)
    bad = ~np.isfinite(coords).all(axis=1)
    if bad.any():
        rows = np.flatnonzero(bad)[:5] + 2 + n_header
        raise InputError(
            f"{path}: {int(bad.sum())} rows with non-numeric coordinates "
            f"(first at lines {rows.tolist()})"
        )
    return numeric, src, kind, stated, {r: str(c).strip() for r, c in mapping.items()}


# -- reading ------------------------------------------------------------------------------
def _as_int(values: pd.Series, what: str, path: Path) -> np.ndarray:
    v = values.to_numpy(float)
    bad = ~np.isfinite(v) | (v != np.round(v)) | (np.abs(v) > 2**62)
    if bad.any():
        raise InputError(f"{path}: {int(bad.sum())} rows with a non-integer {what}")
    return v.astype(np.int64)


def read_tracks(
    path: PathLike,
    *,
    columns: str | Mapping[str, str] | None = None,
    scale=None,
    time_scale=None,
    log: Callable[[str], None] | None = None,
) -> pd.DataFrame:
    """Read tracked spots from any supported format (see the module docstring).

    Parameters
    ----------
    path : path-like
    columns : str or mapping, optional
        Column mapping, role → file column (``"track=cell,t=time,x=x,y=y,z=z"``).
    scale : float or (3,) float or str, optional
        µm per unit of x, y, z; overrides the file's stated length unit.
    time_scale : float, optional
        Minutes per unit of the time column (or per frame without one); overrides the
        file's stated time unit.
    log : callable, optional
        Receives warning lines.

    Returns
    -------
    pandas.DataFrame
        ``track_id`` (int), ``t`` (float: minutes when the unit is known, else file units;
        absent without a time column), ``frame`` (int, if the file has frames), ``x, y, z``
        (float: µm when the unit is known, else file units), ``source`` (``"synthetic"``
        or ``"observed"``). ``attrs["tracks"]`` describes the read (:func:`track_info`).
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such tracks file")
    mapping = parse_columns(columns)
    scale3 = parse_scale(scale)
    tscale = parse_time_scale(time_scale)
    extra: dict = {}
    if _is_xml(path):
        if mapping:
            raise InputError(f"{path}: a column mapping applies to tables, not to XML")
        numeric, src, kind, stated, used, extra = _read_xml(path, log)
    else:
        numeric, src, kind, stated, used = _read_delimited(path, mapping)
    no_track = numeric["track_id"].isna()
    if no_track.any():
        _warn(f"{path}: {int(no_track.sum())} spots belong to no track; ignored", log)
        numeric = numeric[~no_track.to_numpy()]
        if src is not None:
            src = src[~no_track.to_numpy()]
    if len(numeric) == 0:
        raise InputError(f"{path}: no spots with a track")
    out = pd.DataFrame({"track_id": _as_int(numeric["track_id"], "track id", path)})
    if "t" in numeric:
        t = numeric["t"].to_numpy(float)
        if not np.isfinite(t).all():
            raise InputError(f"{path}: {int((~np.isfinite(t)).sum())} rows with non-numeric t")
    if "frame" in numeric:
        out["frame"] = _as_int(numeric["frame"], "frame", path)
    # units: a given scale wins over the stated unit; unknown stays in file units
    f_len = scale3 if scale3 is not None else U.length_factor(stated["length"])
    f_time = tscale if tscale is not None else U.time_factor(stated["time"])
    if "t" in numeric:
        out.insert(1, "t", t * (f_time if f_time is not None else 1.0))
    f3 = np.broadcast_to(np.asarray(f_len if f_len is not None else 1.0, float), 3)
    for j, c in enumerate("xyz"):
        values = numeric[c].to_numpy(float) if c in numeric else np.zeros(len(numeric))
        out[c] = values * f3[j]
    if not np.isfinite(out[["x", "y", "z"]].to_numpy()).all():
        raise InputError(f"{path}: coordinates overflow after unit conversion")
    if "t" in out and not np.isfinite(out["t"].to_numpy()).all():
        raise InputError(f"{path}: times overflow after unit conversion")
    labels = pd.unique(src.dropna()) if src is not None else []
    synthetic = any(str(v).strip().lower() == "synthetic" for v in labels)
    out["source"] = "synthetic" if synthetic else "observed"
    # frame interval: given (frames only), stated in the XML, or implied by t / frame
    if "frame" in out and "frame_interval_min" not in extra:
        if "t" not in out and tscale is not None:
            extra["frame_interval_min"] = tscale
        elif "t" in out and f_time is not None:
            extra.update(_implied_interval(out))
    z = out["z"].to_numpy()
    info = {
        "format": kind,
        "columns": used,
        "units": {
            "length": stated["length"] or "unknown",
            "time": (stated["time"] or "unknown") if "t" in out else "frames",
        },
        "length_scale_um": None if f_len is None else [float(v) for v in f3],
        "time_scale_min": None if f_time is None or "t" not in out else float(f_time),
        "scale_given": scale3 is not None,
        "time_scale_given": tscale is not None,
        "dimensions": 2 if ("z" not in numeric or np.ptp(z) == 0) else 3,
        "spots_without_track": int(no_track.sum()),
        **extra,
    }
    out.attrs["tracks"] = info
    return out


def _implied_interval(out: pd.DataFrame) -> dict:
    """Minutes per frame when ``t`` is an exact multiple of ``frame`` (as TrackMate writes)."""
    fr, t = out["frame"].to_numpy(), out["t"].to_numpy()
    sel = fr != 0
    if not sel.any():
        return {}
    ratio = t[sel] / fr[sel]
    dt = float(np.median(ratio))
    if dt > 0 and np.allclose(ratio, dt, rtol=1e-6) and np.allclose(t[~sel], 0, atol=1e-9 * dt):
        return {"frame_interval_min": dt}
    return {}


def track_info(tracks: pd.DataFrame) -> dict:
    """What :func:`read_tracks` found: ``format``, ``columns`` (role → file column),
    ``units`` as stated (``"unknown"``, ``"frames"``), ``length_scale_um`` (µm per file
    unit, None if unknown), ``time_scale_min``, ``dimensions`` (2 or 3),
    ``spots_without_track`` and, where known, ``frame_interval_min``, ``n_branches``."""
    return dict(tracks.attrs.get("tracks", {}))


def check_tracks_for_comparison(
    tracks: pd.DataFrame,
    where: str,
    *,
    use_frames: bool,
    allow_2d: bool = False,
) -> None:
    """Refuse tracks whose units are not physical or that are 2D, for a 3D comparison.

    Raises
    ------
    InputError
        Lengths in pixels or unknown units without a scale; times in unknown units
        without a time scale (when times, not frames, are compared); 2D tracks unless
        ``allow_2d``.
    """
    info = track_info(tracks)
    if not info:
        return  # a table built in code: taken as µm and minutes
    if info["length_scale_um"] is None:
        stated = info["units"]["length"]
        kind = "pixels" if U.is_pixel_unit(stated) else f"{stated!r}"
        raise InputError(
            f"{where}: lengths are in {kind}, not a known physical unit; give the scale "
            "(--scale UM_PER_UNIT, or x,y,z; samples table: tracks_scale)"
        )
    if not use_frames and "t" in tracks and info["time_scale_min"] is None:
        raise InputError(
            f"{where}: times are in {info['units']['time']!r}, not a known unit; give the "
            "time scale (--time-scale MIN_PER_UNIT; samples table: tracks_time_scale) "
            "or compare frames (--frames)"
        )
    if info["dimensions"] == 2 and not allow_2d:
        raise InputError(
            f"{where}: the tracks are 2D (all z equal) but the surface is 3D; project them "
            "yourself or pass --allow-2d (samples table: tracks_allow_2d) to compare anyway"
        )


def frame_minutes(tracks: pd.DataFrame) -> float | None:
    """Minutes per frame if the file states or implies it (None otherwise)."""
    return track_info(tracks).get("frame_interval_min")


__all__ = [
    "ObservationWarning",
    "PLAIN_COLUMNS",
    "ROLES",
    "TRACKMATE_COLUMNS",
    "TrackOptions",
    "check_tracks_for_comparison",
    "frame_minutes",
    "parse_columns",
    "parse_scale",
    "parse_time_scale",
    "read_tracks",
    "sniff_separator",
    "track_info",
    "track_options",
]
