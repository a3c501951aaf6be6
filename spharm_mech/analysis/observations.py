"""Observed tissue flow (tracked cells) and cell shapes (segmented cells), in the shape's frame.

The readers live in :mod:`spharm_mech.io.tracks` (TrackMate CSV/TSV/XML, plain
``track_id,t,x,y,z``, mapped tables; units converted to µm and minutes),
:mod:`spharm_mech.io.cells` and :mod:`spharm_mech.io.transform` (the rigid transform of
the observations); their names stay importable from here.

Checks (one-line :class:`~spharm_mech.errors.InputError` or a warning with a
count; nothing is dropped silently): missing columns, non-numeric rows, spots
outside any track, tracks lacking one of the compared time points, tracks with
a single time point, duplicated (track, time) spots, a coordinate extent that
disagrees with the outline's (units off by ~1000× is an error), and points
far from the surface (flagged, excluded from comparisons, counted).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from spharm_mech.analysis.config import CompareConfig
from spharm_mech.analysis.flow import Projection, project_to_surface, projection_mesh
from spharm_mech.errors import InputError

# the file readers live in io/; their names stay importable from here
from spharm_mech.io.cells import AXIS_COLUMNS, COV_COLUMNS, read_cells  # noqa: F401
from spharm_mech.io.tracks import (  # noqa: F401
    PLAIN_COLUMNS,
    TRACKMATE_COLUMNS,
    ObservationWarning,
    _warn,
    read_tracks,
)
from spharm_mech.io.transform import read_transform, transform_from_dict  # noqa: F401
from spharm_mech.surface.registration import RigidTransform, rigid_register
from spharm_mech.surface.shape import SHShape, Triangulation

#: Default distance (µm) beyond which a point is "far from the surface": the ``compare``
#: block's, stated once in :class:`~spharm_mech.analysis.config.CompareConfig`.
DEFAULT_MAX_DISTANCE = CompareConfig.max_distance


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
    if len(points) < 10:
        # a rigid pose from a handful of points is meaningless (and fewer than 3 cannot
        # fix one at all): ask for the transform instead of guessing
        raise InputError(
            f"{where}: only {len(points)} observed points to register by shape; give the "
            "transform of the points into the outline's frame (--transform)"
        )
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
