"""Metrics of predicted against observed flow and cell-shape anisotropy, and their table.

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

Anisotropy metrics (:func:`anisotropy_metrics`): correlations of log a-p elongation
and distances between the two samples.

Table columns: ``comparison, source, region, metric, value, ci_low, ci_high, n, unit``
(:data:`TABLE_COLUMNS`, units per metric in :data:`UNITS`). The comparisons on shapes
that fill the table are :mod:`spharm_mech.analysis.compare`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import stats

from spharm_mech.analysis.config import DEFAULT_N_BOOT

__all__ = [
    "TABLE_COLUMNS",
    "UNITS",
    "anisotropy_metrics",
    "bootstrap_sums",
    "circular_mean",
    "flow_metrics",
    "project_tangent",
    "signed_angle",
    "speed_metrics",
]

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
