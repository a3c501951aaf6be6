"""Carry per-point values (gene expression at nuclei) onto mesh vertices.

Interpolation: a Gaussian-weighted average of the ``k`` nearest points,
``f(v) = Σ_i g_i f_i / Σ_i g_i`` with ``g_i = exp(−d_i² / 2σ²)`` over the k
points nearest to vertex v (Euclidean distance d_i in µm). σ defaults to the
median nearest-neighbour spacing of the points (4.1 µm for the BDTNP nuclei),
so the kernel spans about one nucleus and its immediate neighbours: it
averages out the per-nucleus noise of the atlas without blurring a pattern
boundary by more than a nucleus. Vertices farther than σ from every point
still get the weighted mean of their k neighbours (the weights are
renormalised), so no vertex is left undefined.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from spharm_mech.fit.config import DEFAULT_NEIGHBOURS
from spharm_mech.surface.mesh import median_spacing


def transfer_fields(
    points: NDArray[np.float64],
    values: Mapping[str, NDArray[np.float64]],
    targets: NDArray[np.float64],
    *,
    k: int = DEFAULT_NEIGHBOURS,
    sigma: float | None = None,
) -> tuple[dict[str, NDArray[np.float64]], dict]:
    """Gaussian-weighted k-nearest-neighbour average of point values at targets.

    Parameters
    ----------
    points : (N, 3) float
        Point positions (µm), e.g. nuclei.
    values : mapping of str to (N,) float
        Per-point fields.
    targets : (V, 3) float
        Where to evaluate (µm), e.g. mesh vertices.
    k : int
        Neighbours averaged (clipped to N).
    sigma : float, optional
        Gaussian width (µm); default :func:`median_spacing` of ``points``.

    Returns
    -------
    fields : dict of str to (V,) float
    report : dict
        ``method``, ``k``, ``sigma_um``, and the median / 95th percentile /
        maximum distance from a target to its nearest point (µm).
    """
    points = np.asarray(points, dtype=float)
    targets = np.asarray(targets, dtype=float)
    k = int(min(max(k, 1), len(points)))
    sigma = median_spacing(points) if sigma is None else float(sigma)
    if not sigma > 0:
        raise ValueError(f"sigma must be > 0, got {sigma}")
    dist, idx = cKDTree(points).query(targets, k=k)
    dist, idx = dist.reshape(len(targets), k), idx.reshape(len(targets), k)
    # subtract the nearest distance before exponentiating: same normalised
    # weights, but no underflow to 0/0 for targets far from every point
    g = np.exp(-(dist**2 - dist[:, :1] ** 2) / (2.0 * sigma**2))
    g /= g.sum(axis=1, keepdims=True)
    names = list(values)
    if names:
        stacked = np.column_stack([np.asarray(values[n], dtype=float) for n in names])
        out = np.einsum("vk,vkc->vc", g, stacked[idx])
        fields = {n: out[:, i] for i, n in enumerate(names)}
    else:
        fields = {}
    nearest = dist[:, 0]
    report = {
        "method": "gaussian-weighted k-nearest-neighbour average",
        "k": k,
        "sigma_um": sigma,
        "nearest_point_distance_median_um": float(np.median(nearest)),
        "nearest_point_distance_p95_um": float(np.percentile(nearest, 95)),
        "nearest_point_distance_max_um": float(nearest.max()),
    }
    return fields, report


__all__ = ["DEFAULT_NEIGHBOURS", "transfer_fields"]
