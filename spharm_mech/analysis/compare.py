"""Predicted vs observed tissue flow and cell-shape anisotropy, per region, in one tidy table.

:func:`compare_flow` pairs the predicted tangential velocity with each track's at its
material point; :func:`compare_anisotropy` the simulated a-p elongation with each
segmented cell's. The metrics, their bootstrap intervals and the table's columns are
:mod:`spharm_mech.analysis.metrics` (their names stay importable from here).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from spharm_mech.analysis.config import DEFAULT_DT, DEFAULT_N_BOOT
from spharm_mech.analysis.flow import flow_at, projection_mesh
from spharm_mech.analysis.metrics import (
    TABLE_COLUMNS,
    UNITS,
    _paired_metrics,
    _per_point_terms,
    anisotropy_metrics,
    bootstrap_sums,
    circular_mean,
    flow_metrics,
    project_tangent,
    signed_angle,
    speed_metrics,
)
from spharm_mech.analysis.observations import ObservedCells, ObservedFlow
from spharm_mech.analysis.regions import (
    DEFAULT_REGIONS,
    Region,
    embryo_coordinates,
    flow_angles,
    region_masks,
    tangent_frame,
)
from spharm_mech.analysis.strain import strain_at
from spharm_mech.errors import InputError
from spharm_mech.surface.shape import SHShape

__all__ = [
    "TABLE_COLUMNS",
    "UNITS",
    "AnisotropyComparison",
    "FlowComparison",
    "anisotropy_metrics",
    "ap_extent",
    "bootstrap_sums",
    "circular_mean",
    "compare_anisotropy",
    "compare_flow",
    "flow_metrics",
    "project_tangent",
    "signed_angle",
    "speed_metrics",
]


def ap_extent(shape: SHShape) -> tuple[float, float]:
    """Smallest and largest canonical x (µm, a-p) of an outline (level-4 ring mesh, poles exact)."""
    verts = projection_mesh(shape, 4).verts
    return float(verts[:, 0].min()), float(verts[:, 0].max())


# -- the flow comparison ----------------------------------------------------------------------
@dataclass
class FlowComparison:
    """Result of :func:`compare_flow`.

    Attributes
    ----------
    table : pandas.DataFrame
        Tidy metrics (:data:`TABLE_COLUMNS`).
    points : pandas.DataFrame
        Per-track: ``track_id, x, y, z`` (canonical start), ``theta, phi, distance,
        near_surface, s, alpha, region`` flags, ``sim_vx..vz``, ``obs_vx..vz``
        (tangential, µm/min), ``sim_speed, obs_speed, sim_angle, obs_angle,
        deviation`` (deg).
    regions : tuple of Region
    synthetic : bool
    """

    table: pd.DataFrame
    points: pd.DataFrame
    regions: tuple[Region, ...]
    synthetic: bool


def compare_flow(
    reference: SHShape,
    deformed: SHShape,
    observed: ObservedFlow,
    *,
    dt_sim: float = DEFAULT_DT,
    regions: Sequence[Region] = DEFAULT_REGIONS,
    n_boot: int = DEFAULT_N_BOOT,
    seed: int = 0,
    name: str = "flow",
    x_extent: tuple[float, float] | None = None,
) -> FlowComparison:
    """Compare predicted and observed tangential velocities at the tracks' material points.

    Parameters
    ----------
    reference, deformed : SHShape
        Undeformed outline and simulated step (canonical frame, µm).
    observed : ObservedFlow
        Already attached to ``reference`` (:func:`~.observations.attach_to_surface`).
    dt_sim : float
        Minutes the simulated step represents.
    regions : sequence of Region
    n_boot, seed : int
        Bootstrap replicates and seed.
    name : str
        Value of the ``comparison`` column.
    x_extent : (float, float), optional
        a-p extent of the outline (default: from its triangulation).
    """
    if observed.projection is None or observed.near_surface is None:
        raise InputError("compare_flow: observations are not attached to the outline yet")
    proj = observed.projection
    pred = flow_at(reference, deformed, proj.theta, proj.phi, dt_sim)
    normals = pred.normal
    sim_v = pred.tangential_velocity
    obs_v = project_tangent(observed.velocity, normals)
    if x_extent is None:
        x_extent = ap_extent(reference)
    coords = embryo_coordinates(pred.position, x_extent)
    e_ap, e_dv = tangent_frame(pred.position, normals)
    masks = region_masks(coords, regions)
    near = observed.near_surface
    source = "synthetic" if observed.synthetic else "observed"
    sim_speed = np.linalg.norm(sim_v, axis=1)
    obs_speed = np.linalg.norm(obs_v, axis=1)
    sim_angle = flow_angles(sim_v, e_ap, e_dv)
    obs_angle = flow_angles(obs_v, e_ap, e_dv)
    terms, deviation = _per_point_terms(sim_v, obs_v, normals, 1e-9)
    rows = []
    for region, mask in masks.items():
        m = mask & near
        n = int(m.sum())
        if n == 0:
            rows.append((name, source, region, "n_points", 0.0, np.nan, np.nan, 0, "1"))
            continue
        metrics = _paired_metrics(terms[m], deviation[m], n_boot, seed)
        metrics.update(
            {k: (v, np.nan, np.nan) for k, v in speed_metrics(sim_speed[m], obs_speed[m]).items()}
        )
        for tag, ang, spd in (("sim", sim_angle, sim_speed), ("obs", obs_angle, obs_speed)):
            ok = m & (spd > 1e-9)
            mean, r = circular_mean(ang[ok])
            metrics[f"circular_mean_angle_{tag}"] = (mean, np.nan, np.nan)
            metrics[f"resultant_length_{tag}"] = (r, np.nan, np.nan)
        for metric, (v, lo, hi) in metrics.items():
            rows.append((name, source, region, metric, v, lo, hi, n, UNITS.get(metric, "")))
    table = pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
    pts = pd.DataFrame({"track_id": observed.track_id})
    pts[["x", "y", "z"]] = observed.start
    pts["theta"], pts["phi"], pts["distance"] = proj.theta, proj.phi, proj.distance
    pts["near_surface"] = near
    pts["s"], pts["alpha"] = coords.s, coords.alpha
    for region, mask in masks.items():
        if region != "all":
            pts[f"in_{region}"] = mask
    pts[["sim_vx", "sim_vy", "sim_vz"]] = sim_v
    pts[["obs_vx", "obs_vy", "obs_vz"]] = obs_v
    pts["sim_speed"], pts["obs_speed"] = sim_speed, obs_speed
    pts["sim_angle"], pts["obs_angle"] = sim_angle, obs_angle
    pts["deviation"] = deviation
    pts["source"] = source
    return FlowComparison(table, pts, tuple(regions), observed.synthetic)


# -- anisotropy ---------------------------------------------------------------------------------
@dataclass
class AnisotropyComparison:
    """Result of :func:`compare_anisotropy`: tidy ``table`` and per-cell ``cells``."""

    table: pd.DataFrame
    cells: pd.DataFrame
    synthetic: bool


def compare_anisotropy(
    reference: SHShape,
    deformed: SHShape,
    cells: ObservedCells,
    *,
    regions: Sequence[Region] = DEFAULT_REGIONS,
    extra_regions: Sequence[Region] = (Region("ventral", (0.15, 0.85), (0.0, 30.0)),),
    n_boot: int = DEFAULT_N_BOOT,
    seed: int = 0,
    name: str = "anisotropy",
) -> AnisotropyComparison:
    """Compare simulated a-p elongation (``B = F Fᵀ``) with segmented cells at their points."""
    t = cells.table
    strain = strain_at(reference, deformed, t["theta"].to_numpy(), t["phi"].to_numpy())
    ratio, elong = strain.ap_anisotropy()
    pos = reference.positions(t["theta"].to_numpy(), t["phi"].to_numpy())
    coords = embryo_coordinates(pos, ap_extent(reference))
    masks = region_masks(coords, tuple(regions) + tuple(extra_regions))
    near = t["near_surface"].to_numpy(bool)
    source = "synthetic" if cells.synthetic else "observed"
    rows = []
    for region, mask in masks.items():
        m = mask & near
        for metric, (v, lo, hi) in anisotropy_metrics(
            elong[m], t["ap_elongation"].to_numpy()[m], n_boot=n_boot, seed=seed
        ).items():
            rows.append(
                (name, source, region, metric, v, lo, hi, int(m.sum()), UNITS.get(metric, ""))
            )
    out = t.copy()
    out["s"], out["alpha"] = coords.s, coords.alpha
    out["sim_ap_ratio"], out["sim_ap_elongation"] = ratio, elong
    out["sim_stretch1"], out["sim_stretch2"] = strain.stretches[:, 0], strain.stretches[:, 1]
    return AnisotropyComparison(
        pd.DataFrame(rows, columns=list(TABLE_COLUMNS)), out, cells.synthetic
    )
