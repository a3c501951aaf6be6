"""Predicted vs observed tissue flow and cell-shape anisotropy: metrics in one tidy table.

Flow metrics (per region and overall) on paired tangential velocities
``s`` (simulation) and ``o`` (observation), ``(N, 3)`` µm/min, at the same
material points:

``mean_angular_deviation``
    Mean of the unsigned angle (deg) between ``s`` and ``o`` in the local
    tangent plane (``atan2(n·(s×o), s·o)``; frame-free), over points where both
    speeds exceed ``min_speed``. ``circular_mean_deviation`` is the circular
    mean of the signed angle (+: observation counter-clockwise of the
    prediction seen from outside).
``inner_product``
    ``Σ s·o / sqrt(Σ|s|² Σ|o|²)`` ∈ [−1, 1] (1 for identical directions and
    proportional speeds).
``fve``
    Fraction of the observed variance explained by the prediction,
    ``1 − Σ|o − s|² / Σ|o − ō|²``. If ``o = s + ε`` with ε isotropic noise of
    variance σ² per tangent component (2 components), ``E Σ|o − s|² = 2Nσ²`` and
    ``E Σ|o − ō|² = Σ|s − s̄|² + 2(N − 1)σ²``, so ``FVE → V/(V + 2σ²)`` with
    ``V = mean|s − s̄|²``; likewise ``inner_product → sqrt(M/(M + 2σ²))`` with
    ``M = mean|s|²``.
``speed_ks``, ``speed_ks_pvalue``, ``speed_wasserstein``
    Two-sample Kolmogorov–Smirnov statistic (and p-value) and 1-Wasserstein
    distance (µm/min) between the speed distributions (scipy.stats).
``circular_mean_angle_sim|obs``, ``resultant_length_sim|obs``
    Circular mean (deg) and mean resultant length of the flow angle ψ in the
    embryo frame (:mod:`spharm_mech.analysis.regions`): the rose plots' summary.

Confidence intervals: seeded nonparametric bootstrap (N points resampled with
replacement, per region), percentile 95 % intervals. Every bootstrapped metric is
a function of column sums of per-point terms, so a resample's metrics need only
its multiplicities: all resample indices are drawn at once and the sums are one
matrix product (:func:`bootstrap_sums`).

Table columns: ``comparison, source, region, metric, value, ci_low, ci_high, n, unit``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import NDArray
from scipy import stats

from spharm_mech.analysis.config import DEFAULT_DT, DEFAULT_N_BOOT
from spharm_mech.analysis.flow import flow_at, projection_mesh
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

TABLE_COLUMNS = (
    "comparison",
    "source",
    "region",
    "metric",
    "value",
    "ci_low",
    "ci_high",
    "n",
    "unit",
)
UNITS = {
    "mean_angular_deviation": "deg",
    "median_angular_deviation": "deg",
    "circular_mean_deviation": "deg",
    "inner_product": "1",
    "fve": "1",
    "mean_speed_sim": "um/min",
    "mean_speed_obs": "um/min",
    "speed_ks": "1",
    "speed_ks_pvalue": "1",
    "speed_wasserstein": "um/min",
    "circular_mean_angle_sim": "deg",
    "circular_mean_angle_obs": "deg",
    "resultant_length_sim": "1",
    "resultant_length_obs": "1",
    "pearson_r": "1",
    "spearman_r": "1",
    "mean_sim": "1",
    "mean_obs": "1",
    "ks": "1",
    "wasserstein": "1",
}


# -- elementary metrics -----------------------------------------------------------------------
def project_tangent(vectors: NDArray, normals: NDArray) -> NDArray[np.float64]:
    """Tangential parts ``v − (v·n) n`` of vectors ``(N, 3)`` for unit normals ``(N, 3)``."""
    return vectors - np.einsum("nk,nk->n", vectors, normals)[:, None] * normals


def signed_angle(a: NDArray, b: NDArray, normals: NDArray) -> NDArray[np.float64]:
    """Angle (deg, (−180, 180]) from ``a`` to ``b`` ``(N, 3)`` about the normals ``(N, 3)``."""
    cross = np.einsum("nk,nk->n", normals, np.cross(a, b))
    return np.degrees(np.arctan2(cross, np.einsum("nk,nk->n", a, b)))


def circular_mean(angles: NDArray, weights: NDArray | None = None) -> tuple[float, float]:
    """Circular mean (deg) and mean resultant length R ∈ [0, 1] of angles in degrees."""
    r = np.radians(np.asarray(angles, dtype=float))
    w = np.ones_like(r) if weights is None else np.asarray(weights, dtype=float)
    if r.size == 0 or w.sum() == 0:
        return float("nan"), float("nan")
    c, s = np.sum(w * np.cos(r)) / w.sum(), np.sum(w * np.sin(r)) / w.sum()
    return float(np.degrees(np.arctan2(s, c))), float(np.hypot(c, s))


def _per_point_terms(
    sim: NDArray, obs: NDArray, normals: NDArray, min_speed: float
) -> tuple[NDArray, NDArray]:
    """(N, 12) per-point terms whose (weighted) sums give every paired metric, and the
    signed angles (deg) from ``sim`` to ``obs``."""
    dev = signed_angle(sim, obs, normals)
    valid = (np.linalg.norm(sim, axis=1) > min_speed) & (np.linalg.norm(obs, axis=1) > min_speed)
    rad = np.radians(dev)
    terms = np.column_stack(
        [
            valid,
            np.where(valid, np.abs(dev), 0.0),
            np.where(valid, np.cos(rad), 0.0),
            np.where(valid, np.sin(rad), 0.0),
            np.einsum("nk,nk->n", sim, obs),
            np.einsum("nk,nk->n", sim, sim),
            np.einsum("nk,nk->n", obs, obs),
            np.einsum("nk,nk->n", obs - sim, obs - sim),
            obs,
            np.ones(len(sim)),
        ]
    )
    return terms, dev


def _metrics_from_sums(q: NDArray) -> dict[str, NDArray]:
    """Paired metrics from column sums ``(..., 12)`` of :func:`_per_point_terms`."""
    nv, dev, c, s, so, ss, oo, res, ox, oy, oz, n = np.moveaxis(q, -1, 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        tot = oo - (ox**2 + oy**2 + oz**2) / n
        return {
            "mean_angular_deviation": dev / nv,
            "circular_mean_deviation": np.degrees(np.arctan2(s, c)),
            "inner_product": so / np.sqrt(ss * oo),
            "fve": 1.0 - res / tot,
        }


def bootstrap_sums(
    terms: NDArray[np.float64],
    n_boot: int,
    rng: np.random.Generator,
    *,
    max_indices: int = 4_000_000,
) -> NDArray[np.float64]:
    """Column sums of ``terms`` over ``n_boot`` bootstrap resamples of its rows.

    The resample indices of a batch of replicates are drawn at once
    (``rng.integers``, ``(batch, N)``); each replicate's multiplicities come from
    one ``bincount`` and all sums from one matrix product multiplicities ×
    terms, so no ``(n_boot, N, T)`` gather is ever formed.

    Parameters
    ----------
    terms : (N, T) float
    n_boot : int
    rng : numpy.random.Generator
    max_indices : int
        Indices drawn per batch (memory ~ 12 bytes each).

    Returns
    -------
    (n_boot, T) float
        Row ``b`` is ``Σ_i terms[idx_b[i]]`` for the ``b``-th resample ``idx_b`` of size N.
    """
    n = terms.shape[0]
    out = np.empty((n_boot, terms.shape[1]))
    batch = max(1, max_indices // max(n, 1))
    dtype = np.int32 if n < 2**31 else np.int64
    for start in range(0, n_boot, batch):
        stop = min(n_boot, start + batch)
        idx = rng.integers(0, n, size=(stop - start, n), dtype=dtype)
        counts = np.empty((stop - start, n))
        for i, row in enumerate(idx):
            counts[i] = np.bincount(row, minlength=n)
        out[start:stop] = counts @ terms
    return out


def _paired_metrics(
    terms: NDArray, dev: NDArray, n_boot: int, seed: int
) -> dict[str, tuple[float, float, float]]:
    """Metrics with percentile intervals from the per-point terms and signed angles."""
    point = _metrics_from_sums(terms.sum(axis=0))
    out = {k: (float(v), np.nan, np.nan) for k, v in point.items()}
    if n_boot > 0 and len(terms) > 1:
        boot = _metrics_from_sums(bootstrap_sums(terms, n_boot, np.random.default_rng(seed)))
        for k, v in boot.items():
            lo, hi = np.nanpercentile(v, [2.5, 97.5]) if np.isfinite(v).any() else (np.nan,) * 2
            out[k] = (out[k][0], float(lo), float(hi))
    valid = np.abs(dev)[terms[:, 0] > 0]
    out["median_angular_deviation"] = (
        float(np.median(valid)) if valid.size else np.nan,
        np.nan,
        np.nan,
    )
    return out


def flow_metrics(
    sim: NDArray[np.float64],
    obs: NDArray[np.float64],
    normals: NDArray[np.float64],
    *,
    n_boot: int = DEFAULT_N_BOOT,
    seed: int = 0,
    min_speed: float = 1e-9,
) -> dict[str, tuple[float, float, float]]:
    """Paired flow metrics with bootstrap 95 % intervals (see the module docstring).

    Parameters
    ----------
    sim, obs : (N, 3) float
        Tangential velocities (µm/min) at the same points.
    normals : (N, 3) float
        Unit normals of the tangent planes.
    n_boot : int
        Bootstrap replicates (0: no intervals).
    seed : int
        Seed of the bootstrap.
    min_speed : float
        Points where either speed is ≤ this (µm/min) do not enter the angle metrics.

    Returns
    -------
    dict of str to (value, ci_low, ci_high)
    """
    sim, obs, normals = (np.asarray(a, dtype=float).reshape(-1, 3) for a in (sim, obs, normals))
    terms, dev = _per_point_terms(sim, obs, normals, min_speed)
    return _paired_metrics(terms, dev, n_boot, seed)


def speed_metrics(sim_speed: NDArray, obs_speed: NDArray) -> dict[str, float]:
    """KS statistic and p-value and Wasserstein distance of two speed samples, plus means."""
    if len(sim_speed) == 0 or len(obs_speed) == 0:
        return {}
    ks = stats.ks_2samp(sim_speed, obs_speed)
    return {
        "mean_speed_sim": float(np.mean(sim_speed)),
        "mean_speed_obs": float(np.mean(obs_speed)),
        "speed_ks": float(ks.statistic),
        "speed_ks_pvalue": float(ks.pvalue),
        "speed_wasserstein": float(stats.wasserstein_distance(sim_speed, obs_speed)),
    }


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
def anisotropy_metrics(
    sim: NDArray, obs: NDArray, *, n_boot: int = DEFAULT_N_BOOT, seed: int = 0
) -> dict[str, tuple[float, float, float]]:
    """Correlation and distribution distances of two anisotropy samples (NaNs dropped pairwise).

    ``pearson_r`` and ``spearman_r`` of ``log(ap_elongation)`` (log makes a-p and
    perpendicular elongation symmetric) with bootstrap intervals of the Pearson r;
    ``ks`` and ``wasserstein`` between the samples; ``mean_sim``, ``mean_obs``.
    """
    ok = np.isfinite(sim) & np.isfinite(obs) & (sim > 0) & (obs > 0)
    a, b = np.log(sim[ok]), np.log(obs[ok])
    out: dict[str, tuple[float, float, float]] = {}
    if len(a) < 3:
        return out
    r = float(stats.pearsonr(a, b).statistic)
    lo = hi = np.nan
    if n_boot > 0:
        rng = np.random.default_rng(seed)
        idx = rng.integers(0, len(a), size=(n_boot, len(a)))
        aa, bb = a[idx], b[idx]
        aa = aa - aa.mean(axis=1, keepdims=True)
        bb = bb - bb.mean(axis=1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            rb = (aa * bb).sum(1) / np.sqrt((aa**2).sum(1) * (bb**2).sum(1))
        lo, hi = np.nanpercentile(rb, [2.5, 97.5])
    out["pearson_r"] = (r, float(lo), float(hi))
    out["spearman_r"] = (float(stats.spearmanr(a, b).statistic), np.nan, np.nan)
    out["ks"] = (float(stats.ks_2samp(sim[ok], obs[ok]).statistic), np.nan, np.nan)
    out["wasserstein"] = (float(stats.wasserstein_distance(sim[ok], obs[ok])), np.nan, np.nan)
    out["mean_sim"] = (float(np.mean(sim[ok])), np.nan, np.nan)
    out["mean_obs"] = (float(np.mean(obs[ok])), np.nan, np.nan)
    return out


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
