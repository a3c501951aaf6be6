"""TrackMate's XML files: the native model (``<TrackMate><Model>``) and the simple tracks export.

Native XML: spots from ``AllSpots``, track ids from the ``Edge`` elements of ``AllTracks``
(only the tracks listed in ``FilteredTracks`` when that element is present); a spot with
two successors in time is a branch (a division) and both daughters keep the track id.
Simple XML: ``<Tracks spaceUnits=… frameInterval=… timeUnits=…>`` of
``<particle>``/``<detection t x y z>``. Both readers return the raw table and what the file
states; :func:`spharm_mech.io.tracks.read_tracks` converts units and checks it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd

from spharm_mech.errors import InputError
from spharm_mech.io import units as U
from spharm_mech.io.track_options import _warn


def _xml_float(el: ET.Element, key: str, path: Path, what: str) -> float:
    value = el.get(key)
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        out = float("nan")
    if not np.isfinite(out):
        raise InputError(f"{path}: {what} has no numeric {key} ({value!r})")
    return out


def _read_trackmate_xml(path: Path, root: ET.Element, log) -> tuple:
    model = root.find("Model")
    if model is None:
        raise InputError(f"{path}: TrackMate XML without a Model element")
    spots = list(model.iter("Spot"))
    if not spots:
        raise InputError(f"{path}: TrackMate XML without spots (AllSpots/SpotsInFrame/Spot)")
    n = len(spots)
    ids = np.empty(n, np.int64)
    xyzt = np.zeros((n, 4))
    frame = np.zeros(n, np.int64)
    has_z = all("POSITION_Z" in s.attrib for s in spots)
    for i, s in enumerate(spots):
        what = f"Spot {s.get('ID')!r}"
        sid = _xml_float(s, "ID", path, what)
        fr = _xml_float(s, "FRAME", path, what)
        if sid != int(sid) or fr != int(fr) or abs(sid) > 2**62 or abs(fr) > 2**62:
            raise InputError(f"{path}: {what} has a non-integer ID or FRAME")
        ids[i], frame[i] = int(sid), int(fr)
        xyzt[i, 0] = _xml_float(s, "POSITION_X", path, what)
        xyzt[i, 1] = _xml_float(s, "POSITION_Y", path, what)
        xyzt[i, 2] = _xml_float(s, "POSITION_Z", path, what) if has_z else 0.0
        xyzt[i, 3] = (
            _xml_float(s, "POSITION_T", path, what) if "POSITION_T" in s.attrib else np.nan
        )
    if len(np.unique(ids)) != n:
        raise InputError(f"{path}: duplicated Spot IDs")
    index = pd.Index(ids)
    filtered = model.find("FilteredTracks")
    keep = None
    if filtered is not None:
        keep = {t.get("TRACK_ID") for t in filtered.iter("TrackID")}
    track = np.full(n, -1, np.int64)
    n_dropped = 0
    src_all, dst_all = [], []
    all_tracks = model.find("AllTracks")
    for tr in all_tracks.iter("Track") if all_tracks is not None else []:
        tid_text = tr.get("TRACK_ID")
        what = f"Track {tr.get('name', tid_text)!r}"
        if keep is not None and tid_text not in keep:
            n_dropped += 1
            continue
        tid = _xml_float(tr, "TRACK_ID", path, what)
        if tid != int(tid) or abs(tid) > 2**62:
            raise InputError(f"{path}: {what} has a non-integer TRACK_ID")
        edges = list(tr.iter("Edge"))
        src = np.array([_xml_float(e, "SPOT_SOURCE_ID", path, what + " edge") for e in edges])
        dst = np.array([_xml_float(e, "SPOT_TARGET_ID", path, what + " edge") for e in edges])
        ends = np.concatenate([src, dst])
        pos = index.get_indexer(ends.astype(np.int64)) if len(ends) else np.array([], int)
        if (pos < 0).any() or (ends != np.round(ends)).any():
            bad = ends[pos < 0][0] if (pos < 0).any() else ends[0]
            raise InputError(f"{path}: {what} has an edge to spot ID {bad:g}, not in AllSpots")
        if ((track[pos] >= 0) & (track[pos] != int(tid))).any():
            raise InputError(f"{path}: a spot belongs to two tracks ({what})")
        track[pos] = int(tid)
        src_all.append(pos[: len(src)])
        dst_all.append(pos[len(src) :])
    if n_dropped:
        _warn(f"{path}: {n_dropped} tracks not in FilteredTracks; ignored", log)
    # successors by time, whatever the edge direction: a branch has two
    a = np.concatenate(src_all) if src_all else np.array([], int)
    b = np.concatenate(dst_all) if dst_all else np.array([], int)
    later_b = frame[b] >= frame[a]
    parent, child = np.where(later_b, a, b), np.where(later_b, b, a)
    n_branch = int((np.bincount(parent, minlength=n) >= 2).sum()) if len(parent) else 0
    n_merge = int((np.bincount(child, minlength=n) >= 2).sum()) if len(child) else 0
    numeric = pd.DataFrame(
        {
            "track_id": np.where(track >= 0, track, np.nan),
            "t": xyzt[:, 3],
            "frame": frame,
            "x": xyzt[:, 0],
            "y": xyzt[:, 1],
            "z": xyzt[:, 2],
        }
    )
    if np.isnan(xyzt[:, 3]).all():
        numeric = numeric.drop(columns="t")
    elif np.isnan(xyzt[:, 3]).any():
        raise InputError(f"{path}: some spots lack POSITION_T")
    stated = {"length": U.clean_unit(model.get("spatialunits")), "time": None}
    stated["time"] = U.clean_unit(model.get("timeunits")) if "t" in numeric else None
    cols = {"track": "Edge (AllTracks)", "x": "POSITION_X", "y": "POSITION_Y", "frame": "FRAME"}
    if has_z:
        cols["z"] = "POSITION_Z"
    if "t" in numeric:
        cols["t"] = "POSITION_T"
    extra: dict = {"n_branches": n_branch, "n_merges": n_merge}
    image = root.find("Settings/ImageData")
    interval = image.get("timeinterval") if image is not None else None
    if interval is not None:
        f = U.time_factor(model.get("timeunits"))
        try:
            dt = float(interval)
        except ValueError:
            dt = float("nan")
        if f is not None and np.isfinite(dt) and dt > 0:
            extra["frame_interval_min"] = dt * f
    return numeric, None, "TrackMate XML", stated, cols, extra


def _read_simple_xml(path: Path, root: ET.Element) -> tuple:
    rows = []
    for k, particle in enumerate(root.iter("particle")):
        for d in particle.iter("detection"):
            what = f"particle {k} detection"
            t = _xml_float(d, "t", path, what)
            z = _xml_float(d, "z", path, what) if "z" in d.attrib else 0.0
            rows.append((k, t, _xml_float(d, "x", path, what), _xml_float(d, "y", path, what), z))
    if not rows:
        raise InputError(f"{path}: tracks XML without particle/detection elements")
    arr = np.array(rows)
    if (arr[:, 1] != np.round(arr[:, 1])).any() or np.abs(arr[:, 1]).max() > 2**62:
        raise InputError(f"{path}: detection t must be frame numbers (integers)")
    numeric = pd.DataFrame(
        {"track_id": arr[:, 0], "frame": arr[:, 1].astype(np.int64), "x": arr[:, 2]}
    )
    numeric["y"], numeric["z"] = arr[:, 3], arr[:, 4]
    stated = {"length": U.clean_unit(root.get("spaceUnits")), "time": None}
    extra: dict = {}
    f = U.time_factor(root.get("timeUnits"))
    try:
        dt = float(root.get("frameInterval", "nan"))
    except ValueError:
        dt = float("nan")
    if f is not None and np.isfinite(dt) and dt > 0:
        numeric["t"] = numeric["frame"] * dt
        stated["time"] = U.clean_unit(root.get("timeUnits"))
        extra["frame_interval_min"] = dt * f
    cols = {"track": "particle", "frame": "detection t", "x": "x", "y": "y", "z": "z"}
    return numeric, None, "TrackMate tracks XML", stated, cols, extra


def _read_xml(path: Path, log) -> tuple:
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"{path}: not a readable XML file ({exc})") from None
    if root.tag == "TrackMate":
        return _read_trackmate_xml(path, root, log)
    if root.tag == "Tracks":
        return _read_simple_xml(path, root)
    raise InputError(f"{path}: XML root <{root.tag}> is neither TrackMate nor Tracks")


def _is_xml(path: Path) -> bool:
    with open(path, "rb") as fh:
        start = fh.read(256).lstrip(b"\xef\xbb\xbf \t\r\n")
    return start.startswith(b"<")
