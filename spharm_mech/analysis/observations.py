"""Observed tissue flow (tracked cells) and cell shapes (segmented cells), in the shape's frame.

Tracks
    A TrackMate *spots* CSV export (columns ``TRACK_ID, POSITION_X, POSITION_Y,
    POSITION_Z`` and ``FRAME`` or ``POSITION_T``; the three label/short-label/unit
    rows TrackMate writes under the header are recognised and skipped) or a
    plain ``track_id,t,x,y,z`` CSV. An optional ``source`` column with the value
    ``synthetic`` marks synthetic data, which every output then says.
Cells
    A CSV with ``x, y, z`` (centroid, µm) and either the three ellipsoid
    semi-axis vectors ``axis1_x … axis3_z`` or the covariance
    ``cov_xx, cov_xy, cov_xz, cov_yy, cov_yz, cov_zz``; an optional ``cell_id``.

Checks (one-line :class:`~spharm_mech.errors.InputError` or a warning with a
count; nothing is dropped silently): missing columns, non-numeric rows, spots
outside any track, tracks lacking one of the compared time points, tracks with
a single time point, duplicated (track, time) spots, a coordinate extent that
disagrees with the outline's (units off by ~1000× is an error), and points
far from the surface (flagged, excluded from comparisons, counted).
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from spharm_mech.analysis.flow import Projection, project_to_surface, projection_mesh
from spharm_mech.errors import InputError
from spharm_mech.surface.registration import RigidTransform, rigid_register
from spharm_mech.surface.shape import SHShape, Triangulation

PathLike = str | os.PathLike

TRACKMATE_COLUMNS = ("TRACK_ID", "POSITION_X", "POSITION_Y", "POSITION_Z")
PLAIN_COLUMNS = ("track_id", "t", "x", "y", "z")
AXIS_COLUMNS = tuple(f"axis{i}_{c}" for i in (1, 2, 3) for c in "xyz")
COV_COLUMNS = ("cov_xx", "cov_xy", "cov_xz", "cov_yy", "cov_yz", "cov_zz")
#: Default distance (µm) beyond which a point is "far from the surface".
DEFAULT_MAX_DISTANCE = 20.0


class ObservationWarning(UserWarning):
    """Something about the observations was unusual but could be handled (with a count)."""


def _warn(message: str, log: Callable[[str], None] | None) -> None:
    warnings.warn(message, ObservationWarning, stacklevel=3)
    if log is not None:
        log(f"warning: {message}")


# -- reading ---------------------------------------------------------------------------
def _read_text_csv(path: Path, **kwargs) -> pd.DataFrame:
    """``path`` as a table of strings (nothing converted), or a one-line InputError."""
    try:
        return pd.read_csv(path, dtype=str, keep_default_na=False, comment="#", **kwargs)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a readable CSV ({str(exc).splitlines()[0]})") from None


def _track_columns(path: Path, cols: Mapping[str, str]) -> tuple[dict[str, str], str]:
    """Our column name → the file's, and the format (``TrackMate`` or ``plain``)."""
    if all(c in cols for c in TRACKMATE_COLUMNS):
        if "FRAME" not in cols and "POSITION_T" not in cols:
            raise InputError(f"{path}: TrackMate spots file without FRAME or POSITION_T column")
        mapping = {
            "track_id": cols["TRACK_ID"],
            "x": cols["POSITION_X"],
            "y": cols["POSITION_Y"],
            "z": cols["POSITION_Z"],
        }
        if "POSITION_T" in cols:
            mapping["t"] = cols["POSITION_T"]
        if "FRAME" in cols:
            mapping["frame"] = cols["FRAME"]
        return mapping, "TrackMate"
    if all(c in cols for c in PLAIN_COLUMNS):
        return {c: cols[c] for c in PLAIN_COLUMNS}, "plain"
    raise InputError(
        f"{path}: missing columns; need TrackMate {list(TRACKMATE_COLUMNS)} + FRAME/POSITION_T"
        f" or plain {list(PLAIN_COLUMNS)}; found {list(cols)}"
    )


def _to_numeric(raw: pd.DataFrame, mapping: Mapping[str, str]) -> pd.DataFrame:
    """The mapped string columns as numbers (NaN where a value is not a number)."""
    return pd.DataFrame(
        {k: pd.to_numeric(raw[v].str.strip(), errors="coerce") for k, v in mapping.items()}
    )


def _read_tracks_typed(
    path: Path, mapping: Mapping[str, str], source: str | None, n_header: int
) -> tuple[pd.DataFrame, pd.Series | None] | None:
    """Fast path of :func:`read_tracks`: only the needed columns, parsed as floats by
    pandas' C reader; None when that is not certain to read the file as the text path
    would (a value that is not a number, comment or blank lines or quotes among the
    lines above the data): the text path then reads it and reports the problem."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        top = [fh.readline() for _ in range(n_header + 1)]
    if any(not line.strip() or "#" in line or '"' in line for line in top):
        return None
    names = list(mapping.values())
    dtype: dict = dict.fromkeys(names, "float64")
    if source is not None:
        dtype[source] = str
    try:
        raw = pd.read_csv(
            path,
            usecols=[*names, *([source] if source is not None else [])],
            dtype=dtype,
            skiprows=range(1, n_header + 1),
            comment="#",
            engine="c",
        )
    except (ValueError, pd.errors.ParserError, UnicodeDecodeError):
        return None
    numeric = pd.DataFrame({k: raw[v] for k, v in mapping.items()})
    return numeric, raw[source] if source is not None else None


def _read_tracks_text(
    path: Path, mapping: Mapping[str, str], source: str | None, n_header: int
) -> tuple[pd.DataFrame, pd.Series | None]:
    """Text path of :func:`read_tracks`: every value read as a string, then converted."""
    raw = _read_text_csv(path).iloc[n_header:]
    src = raw[source] if source is not None else None
    return _to_numeric(raw, mapping), src


def read_tracks(path: PathLike, *, log: Callable[[str], None] | None = None) -> pd.DataFrame:
    """Read a TrackMate spots CSV or a plain ``track_id,t,x,y,z`` CSV.

    Only the needed columns are read, as numbers by pandas' C reader; a file where
    that fails (e.g. a value that is not a number) is read again as text, which finds
    and reports the problem.

    Returns
    -------
    pandas.DataFrame
        Columns ``track_id`` (int), ``t`` (float; TrackMate: ``POSITION_T``),
        ``frame`` (int, TrackMate with ``FRAME`` only, else absent), ``x, y, z``
        (float, file units), and ``source`` (``"synthetic"`` or ``"observed"``).
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such tracks file")
    head = _read_text_csv(path, nrows=3)
    cols = {c.strip(): c for c in head.columns}
    mapping, kind = _track_columns(path, cols)
    source = cols.get("source")
    # TrackMate writes 3 rows (name, short name, unit) under the header: skip those at the top
    n_header = 0
    if kind == "TrackMate":
        top_bad = ~_to_numeric(head, mapping)[["x", "y", "z"]].notna().all(axis=1).to_numpy()
        while n_header < len(top_bad) and top_bad[n_header]:
            n_header += 1
    numeric, src = _read_tracks_typed(path, mapping, source, n_header) or _read_tracks_text(
        path, mapping, source, n_header
    )
    coords_ok = numeric[["x", "y", "z"]].notna().all(axis=1)
    if (~coords_ok).any():
        rows = np.flatnonzero(~coords_ok.to_numpy())[:5] + 2 + n_header
        raise InputError(
            f"{path}: {int((~coords_ok).sum())} rows with non-numeric coordinates "
            f"(first at lines {rows.tolist()})"
        )
    no_track = numeric["track_id"].isna()
    if no_track.any():
        _warn(f"{path}: {int(no_track.sum())} spots belong to no track; ignored", log)
        numeric = numeric[~no_track]
    time_cols = [c for c in ("t", "frame") if c in numeric]
    for c in time_cols:
        if numeric[c].isna().any():
            raise InputError(f"{path}: {int(numeric[c].isna().sum())} rows with non-numeric {c}")
    out = pd.DataFrame({"track_id": numeric["track_id"].to_numpy().astype(np.int64)})
    for c in time_cols:
        values = numeric[c].to_numpy()
        out[c] = values.astype(np.int64) if c == "frame" else values.astype(float)
    for c in "xyz":
        out[c] = numeric[c].to_numpy().astype(float)
    labels = pd.unique(src.dropna()) if src is not None else []
    synthetic = any(str(v).strip().lower() == "synthetic" for v in labels)
    out["source"] = "synthetic" if synthetic else "observed"
    if len(out) == 0:
        raise InputError(f"{path}: no spots with a track")
    return out


def read_cells(path: PathLike) -> tuple[pd.DataFrame, NDArray[np.float64]]:
    """Read a segmented-cells CSV.

    Returns
    -------
    table : pandas.DataFrame
        ``cell_id, x, y, z, source``.
    tensors : (N, 3, 3) float
        Shape tensor per cell: ``Σ aᵢ aᵢᵀ`` of the semi-axis vectors, or the covariance.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such cells file")
    try:
        raw = pd.read_csv(path, comment="#")
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a readable CSV ({str(exc).splitlines()[0]})") from None
    raw.columns = [c.strip() for c in raw.columns]
    missing = [c for c in "xyz" if c not in raw]
    has_axes = all(c in raw for c in AXIS_COLUMNS)
    has_cov = all(c in raw for c in COV_COLUMNS)
    if missing or not (has_axes or has_cov):
        raise InputError(
            f"{path}: need columns x, y, z and either {list(AXIS_COLUMNS)} or {list(COV_COLUMNS)};"
            f" found {list(raw.columns)}"
        )
    use = list("xyz") + list(AXIS_COLUMNS if has_axes else COV_COLUMNS)
    values = raw[use].apply(pd.to_numeric, errors="coerce")
    if values.isna().any().any():
        bad = values.isna().any(axis=1)
        raise InputError(f"{path}: {int(bad.sum())} cells with missing or non-numeric values")
    v = values.to_numpy(float)
    if has_axes:
        axes = v[:, 3:].reshape(-1, 3, 3)  # (N, axis, xyz)
        tensors = np.einsum("nai,naj->nij", axes, axes)
    else:
        xx, xy, xz, yy, yz, zz = v[:, 3:].T
        tensors = np.stack(
            [np.stack([xx, xy, xz], -1), np.stack([xy, yy, yz], -1), np.stack([xz, yz, zz], -1)],
            axis=1,
        )
        eig = np.linalg.eigvalsh(tensors)
        if (eig[:, 0] < -1e-9 * np.abs(eig).max(axis=1)).any():
            n = int((eig[:, 0] < -1e-9 * np.abs(eig).max(axis=1)).sum())
            raise InputError(f"{path}: {n} covariances are not positive semi-definite")
    table = pd.DataFrame(
        {
            "cell_id": raw["cell_id"].to_numpy() if "cell_id" in raw else np.arange(len(raw)),
            "x": v[:, 0],
            "y": v[:, 1],
            "z": v[:, 2],
        }
    )
    src = raw["source"].astype(str).str.lower() if "source" in raw else None
    table["source"] = "synthetic" if src is not None and (src == "synthetic").any() else "observed"
    if len(table) == 0:
        raise InputError(f"{path}: no cells")
    return table, tensors


def read_transform(path: PathLike) -> RigidTransform:
    """A rigid transform from JSON ``{"rotation": 3×3, "translation": 3}`` or ``{"matrix": 4×4}``.

    ``x_canonical = rotation @ x + translation`` — the ``transform`` that
    :func:`~spharm_mech.surface.align.canonical_alignment` returns.
    """
    path = Path(path)
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: cannot read transform ({exc})") from None
    return transform_from_dict(data, str(path))


def transform_from_dict(data: Mapping | RigidTransform, where: str = "transform") -> RigidTransform:
    """See :func:`read_transform`."""
    if isinstance(data, RigidTransform):
        return data
    if "matrix" in data:
        m = np.asarray(data["matrix"], dtype=float)
        if m.shape != (4, 4):
            raise InputError(f"{where}: matrix must be 4x4")
        rot, trans = m[:3, :3], m[:3, 3]
    elif "rotation" in data:
        rot = np.asarray(data["rotation"], dtype=float)
        trans = np.asarray(data.get("translation", np.zeros(3)), dtype=float)
    else:
        raise InputError(f"{where}: needs 'rotation' (+ 'translation') or a 4x4 'matrix'")
    if rot.shape != (3, 3) or trans.shape != (3,):
        raise InputError(f"{where}: rotation must be 3x3 and translation 3 values")
    if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-6):
        raise InputError(f"{where}: rotation is not orthogonal")
    return RigidTransform(rot, trans)


# -- checks ------------------------------------------------------------------------------
def check_units(
    points: NDArray[np.float64],
    mesh: Triangulation,
    where: str,
    *,
    log: Callable[[str], None] | None = None,
) -> float:
    """Ratio of the points' largest extent to the outline's; error if off by ≳30×.

    Observations may cover only part of the embryo, so ratios in [0.2, 1.5]
    pass silently, others in [1/30, 30] warn, and beyond that (typically a
    factor 1000 from nm or mm) raise an :class:`InputError`.
    """
    ext_p = float(np.ptp(points, axis=0).max())
    ext_s = float(np.ptp(mesh.verts, axis=0).max())
    if ext_p == 0:
        raise InputError(f"{where}: all points coincide")
    ratio = ext_p / ext_s
    if ratio > 30 or ratio < 1 / 30:
        hint = 1000 if ratio > 300 else (0.001 if ratio < 1 / 300 else ratio)
        raise InputError(
            f"{where}: extent {ext_p:.4g} vs outline {ext_s:.4g} um (ratio {ratio:.3g}); "
            f"units look wrong (off by ~{hint:g}x?) - convert to um"
        )
    if not 0.2 <= ratio <= 1.5:
        _warn(f"{where}: extent is {ratio:.2f}x the outline's; check units and coverage", log)
    return ratio


# -- tracks → observed displacements -------------------------------------------------------
@dataclass
class ObservedFlow:
    """Displacements of tracked cells between two time points, in the shape's frame.

    Attributes
    ----------
    track_id : (N,) int
    start, end : (N, 3) float
        Positions at the first and second time point (µm, canonical frame).
    dt : float
        Minutes between them.
    synthetic : bool
        True when the tracks are synthetic (every output says so).
    projection : Projection, optional
        Material points of ``start`` on the reference outline.
    near_surface : (N,) bool
        False for tracks whose start is farther than the tolerance from the outline.
    report : dict
        Counts of everything excluded or flagged.
    """

    track_id: NDArray[np.int64]
    start: NDArray[np.float64]
    end: NDArray[np.float64]
    dt: float
    synthetic: bool = False
    projection: Projection | None = None
    near_surface: NDArray[np.bool_] | None = None
    report: dict = field(default_factory=dict)

    @property
    def displacement(self) -> NDArray[np.float64]:
        """(N, 3) float: ``end − start`` (µm)."""
        return self.end - self.start

    @property
    def velocity(self) -> NDArray[np.float64]:
        """(N, 3) float: displacement / dt (µm/min)."""
        return self.displacement / self.dt


def track_displacements(
    tracks: pd.DataFrame,
    t0: float,
    t1: float,
    *,
    use_frames: bool | None = None,
    minutes_per_unit: float | None = None,
    where: str = "tracks",
    log: Callable[[str], None] | None = None,
) -> ObservedFlow:
    """Positions of each track at two time points (or frames).

    Parameters
    ----------
    tracks : pandas.DataFrame
        From :func:`read_tracks`.
    t0, t1 : float
        The two time points (values of ``t``) or frames (values of ``frame``).
    use_frames : bool, optional
        Compare frames rather than times (default: frames if there is no ``t``).
    minutes_per_unit : float, optional
        Minutes per unit of the time column (or per frame). Default 1 for ``t``
        (assumed minutes); for frames it is needed for speeds — without it 1 min
        per frame is assumed with a warning.
    """
    if use_frames is None:
        use_frames = "t" not in tracks
    col = "frame" if use_frames else "t"
    if col not in tracks:
        raise InputError(f"{where}: no {col!r} column to select time points from")
    if t1 == t0:
        raise InputError(f"{where}: the two time points are equal ({t0})")
    if minutes_per_unit is None:
        minutes_per_unit = 1.0
        if use_frames:
            _warn(f"{where}: no frame interval given; assuming 1 min per frame", log)
    dt = float((t1 - t0) * minutes_per_unit)
    report: dict = {"spots": int(len(tracks)), "tracks": int(tracks["track_id"].nunique())}
    per_track = tracks.groupby("track_id")[col].nunique()
    singles = int((per_track < 2).sum())
    report["tracks_single_time_point"] = singles
    if singles:
        _warn(f"{where}: {singles} tracks have a single time point; excluded", log)
    dup = tracks.duplicated(["track_id", col], keep=False)
    report["duplicate_spots"] = int(dup.sum())
    if dup.any():
        _warn(
            f"{where}: {int(dup.sum())} spots share a (track, {col}); their positions are averaged",
            log,
        )
    times = tracks[col].to_numpy(float)
    xyz = ["x", "y", "z"]
    at0 = tracks[np.isclose(times, t0)].groupby("track_id")[xyz].mean()
    at1 = tracks[np.isclose(times, t1)].groupby("track_id")[xyz].mean()
    common = at0.index.intersection(at1.index)
    eligible = per_track[per_track >= 2].index
    missing = int(len(eligible) - len(common.intersection(eligible)))
    report["tracks_missing_time_point"] = missing
    if missing:
        _warn(f"{where}: {missing} tracks lack {col} {t0} or {t1}; excluded", log)
    if len(common) == 0:
        available = np.unique(tracks[col])[:10].tolist()
        raise InputError(
            f"{where}: no track has both {col} {t0} and {t1} (available {col}s: {available} ...)"
        )
    start = at0.loc[common, xyz].to_numpy(float)
    end = at1.loc[common, xyz].to_numpy(float)
    pos = at0.loc[common]
    report["tracks_used"] = int(len(pos))
    synthetic = bool((tracks.get("source") == "synthetic").any()) if "source" in tracks else False
    return ObservedFlow(pos.index.to_numpy(np.int64), start, end, dt, synthetic, report=report)


def register_observations(
    points: NDArray[np.float64],
    mesh: Triangulation,
    transform: RigidTransform | Mapping | None = None,
    *,
    refine: bool = False,
    where: str = "observations",
    log: Callable[[str], None] | None = None,
) -> tuple[RigidTransform, dict]:
    """The rigid transform of observations into the outline's (canonical) frame.

    With ``transform`` (the one applied to the points the shape was fitted
    to) it is used as given, or, with ``refine``, as the start of a
    point-to-point ICP onto the outline's vertices. Without it the points are
    registered by :func:`~spharm_mech.surface.registration.rigid_register`
    (ICP from every PCA start, proper rotations only). An embryo outline is
    nearly symmetric under half-turns, so that search can land on a flipped
    pose with a small residual: a warning says so; prefer a given transform.
    """
    from scipy.spatial import cKDTree

    from spharm_mech.surface.registration import _icp

    if transform is not None:
        tr = transform_from_dict(transform, where)
        check_units(tr.apply(points), mesh, where, log=log)
        if not refine:
            return tr, {"registration": "given"}
        tree = cKDTree(mesh.verts)
        tr = _icp(points, tree, mesh.verts, tr, point_features=None, iterations=100, tolerance=1e-7)
        dist = tree.query(tr.apply(points))[0]
        return tr, {"registration": "given+icp", "median_residual_um": float(np.median(dist))}
    check_units(points, mesh, where, log=log)
    tr, dist = rigid_register(points, mesh.verts)
    info = {"registration": "rigid_register", "median_residual_um": float(np.median(dist))}
    _warn(
        f"{where}: registered by shape alone (median residual {np.median(dist):.2f} um); a "
        "near-symmetric outline can be matched flipped - pass the points' transform if known",
        log,
    )
    return tr, info


def _registration_mesh(
    reference: SHShape,
    level: int | None,
    transform: RigidTransform | Mapping | None,
    refine: bool,
    projection: Triangulation,
) -> Triangulation:
    """What :func:`register_observations` matches against: for ICP the icosphere
    vertices it was validated with (point-to-vertex ICP on a smooth outline depends on
    the vertex layout), else the projection mesh (only its extent is used, for the
    units check)."""
    if transform is None or refine:
        return SHShape(reference.coeffs).triangulate(6 if level is None else level)
    return projection


def attach_to_surface(
    observed: ObservedFlow,
    reference: SHShape,
    *,
    transform: RigidTransform | Mapping | None = None,
    refine: bool = False,
    level: int | None = None,
    max_distance: float = DEFAULT_MAX_DISTANCE,
    mesh: Triangulation | None = None,
    where: str = "tracks",
    log: Callable[[str], None] | None = None,
) -> ObservedFlow:
    """Register observed tracks to the reference outline and project their starts onto it.

    Returns a new :class:`ObservedFlow` in the canonical frame with ``projection``
    and ``near_surface`` set; tracks farther than ``max_distance`` (µm) from the
    outline are flagged (and counted in ``report``), not removed.

    ``mesh`` (default :func:`~spharm_mech.analysis.flow.projection_mesh` of
    ``level``) is the projection mesh; registration by ICP (``refine`` or no
    ``transform``) matches against the vertices of the icosphere triangulation of
    ``level`` (default 6), built only then.
    """
    mesh = mesh or projection_mesh(reference, level)
    tr, info = register_observations(
        observed.start,
        _registration_mesh(reference, level, transform, refine, mesh),
        transform,
        refine=refine,
        where=where,
        log=log,
    )
    start, end = tr.apply(observed.start), tr.apply(observed.end)
    proj = project_to_surface(reference, start, mesh=mesh)
    near = proj.distance <= max_distance
    report = {**observed.report, **info, "max_distance_um": max_distance}
    report["tracks_far_from_surface"] = int((~near).sum())
    if (~near).any():
        _warn(
            f"{where}: {int((~near).sum())} of {len(near)} tracks start > {max_distance} um "
            "from the outline; excluded from the comparison",
            log,
        )
    if not near.any():
        raise InputError(f"{where}: no track starts within {max_distance} um of the outline")
    return ObservedFlow(
        observed.track_id, start, end, observed.dt, observed.synthetic, proj, near, report
    )


@dataclass
class ObservedCells:
    """Segmented cells mapped onto the outline.

    Attributes
    ----------
    table : pandas.DataFrame
        ``cell_id, x, y, z`` (canonical µm), ``theta, phi, distance``, ``near_surface``,
        ``ap_ratio``, ``ap_elongation``, ``source``.
    tensors : (N, 3, 3) float
        Shape tensors in the canonical frame.
    report : dict
    """

    table: pd.DataFrame
    tensors: NDArray[np.float64]
    report: dict

    @property
    def synthetic(self) -> bool:
        """True for synthetic cells."""
        return bool((self.table["source"] == "synthetic").any())


def map_cells(
    table: pd.DataFrame,
    tensors: NDArray[np.float64],
    reference: SHShape,
    *,
    transform: RigidTransform | Mapping | None = None,
    refine: bool = False,
    surface: SHShape | None = None,
    level: int | None = None,
    max_distance: float = DEFAULT_MAX_DISTANCE,
    where: str = "cells",
    log: Callable[[str], None] | None = None,
) -> ObservedCells:
    """Register cells to an outline, project them onto it and score their a-p anisotropy.

    Parameters
    ----------
    reference : SHShape
        The undeformed outline (used for registration and as the default surface).
    surface : SHShape, optional
        The outline the cells lie on when segmented (e.g. the simulated or observed
        shape at that time), sharing the reference's material parameterisation.
        Centroids are projected onto it for their material point (θ, φ), and its
        tangent plane there is the cell's tissue plane
        (:func:`~spharm_mech.analysis.strain.tensor_ap_anisotropy`). Default: ``reference``.
    """
    from spharm_mech.analysis.flow import surface_frame_at
    from spharm_mech.analysis.strain import tensor_ap_anisotropy

    mesh = projection_mesh(reference, level)
    surface = surface or reference
    points = table[["x", "y", "z"]].to_numpy(float)
    tr, info = register_observations(
        points,
        _registration_mesh(reference, level, transform, refine, mesh),
        transform,
        refine=refine,
        where=where,
        log=log,
    )
    moved = tr.apply(points)
    rot = tr.matrix
    tensors = np.einsum("ij,njk,lk->nil", rot, tensors, rot)
    proj = project_to_surface(
        surface,
        moved,
        mesh=mesh if surface is reference else projection_mesh(surface, level),
    )
    normal = surface_frame_at(surface.coeffs, proj.theta, proj.phi)["normal"]
    ratio, elong = tensor_ap_anisotropy(tensors, normal)
    near = proj.distance <= max_distance
    out = table.copy()
    out[["x", "y", "z"]] = moved
    out["theta"], out["phi"], out["distance"] = proj.theta, proj.phi, proj.distance
    out["near_surface"] = near
    out["ap_ratio"], out["ap_elongation"] = ratio, elong
    report = {**info, "cells": int(len(out)), "cells_far_from_surface": int((~near).sum())}
    report["cells_at_poles_no_anisotropy"] = int(np.isnan(ratio).sum())
    if (~near).any():
        _warn(
            f"{where}: {int((~near).sum())} of {len(near)} cells are > {max_distance} um "
            "from the outline; excluded from the comparison",
            log,
        )
    if np.isnan(ratio).any():
        _warn(
            f"{where}: {int(np.isnan(ratio).sum())} cells sit where the a-p axis is almost "
            "normal to the surface (poles); their a-p anisotropy is undefined (NaN)",
            log,
        )
    return ObservedCells(out, tensors, report)


def interpolate_on_surface(
    points: NDArray[np.float64],
    vectors: NDArray[np.float64],
    targets: NDArray[np.float64],
    target_normals: NDArray[np.float64],
    *,
    bandwidth: float = 15.0,
    k: int = 16,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Gaussian-kernel interpolation of observed vectors onto surface points (Fig. 3b).

    Parameters
    ----------
    points, vectors : (N, 3) float
        Observation positions (µm) and vectors (e.g. velocities).
    targets, target_normals : (M, 3) float
        Surface points and their unit normals.
    bandwidth : float
        Kernel standard deviation (µm).
    k : int
        Nearest observations used per target.

    Returns
    -------
    vectors : (M, 3) float
        Interpolated vectors projected into the target tangent planes (NaN where
        no observation is within 3 bandwidths).
    support : (M,) float
        Sum of kernel weights (an observation-density proxy).
    """
    from scipy.spatial import cKDTree

    k = min(k, len(points))
    dist, idx = cKDTree(points).query(targets, k=k)
    dist, idx = dist.reshape(len(targets), k), idx.reshape(len(targets), k)
    w = np.exp(-0.5 * (dist / bandwidth) ** 2) * (dist <= 3 * bandwidth)
    total = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        v = np.einsum("mk,mkc->mc", w, vectors[idx]) / total[:, None]
    v -= np.einsum("mc,mc->m", v, target_normals)[:, None] * target_normals
    v[total == 0] = np.nan
    return v, total
