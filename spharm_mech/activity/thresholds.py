"""Thresholds of a signal: the ε whose region has a target area, and the (antialiased) 0/1 map.

Step 3 of :mod:`spharm_mech.activity.maps`. Areas are measured with the surface-area quadrature
weights (µm²), not grid points, so ε converges with the grid.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from spharm_mech.sh.transform import SHGrid


def edge_widths(signal: NDArray[np.float64], grid: SHGrid) -> NDArray[np.float64]:
    """(nθ, nφ) range of ``signal`` across each node's quadrature cell.

    ``|∂S/∂θ| Δθ_j + |∂S/∂φ| Δφ`` with centred differences (periodic in φ)
    and Δθ_j the node's θ cell width: the span of a locally linear signal
    over the cell, used by :func:`indicator` to antialias the threshold.
    """
    dtheta = np.gradient(grid.theta)
    ds_t = np.gradient(signal, grid.theta, axis=0)
    ds_p = (np.roll(signal, -1, axis=1) - np.roll(signal, 1, axis=1)) / (2.0 * grid.dphi)
    return np.abs(ds_t) * dtheta[:, None] + np.abs(ds_p) * grid.dphi


def indicator(
    signal: NDArray[np.float64], eps: float, widths: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """Map of ``signal > eps``: 0/1, or each cell's covered fraction given ``widths``.

    With ``widths`` (:func:`edge_widths`) a node whose cell the level ε crosses
    gets ``clip(1/2 + (S − ε)/width, 0, 1)``, the exact covered fraction for a
    signal linear across the cell in one direction.
    """
    if widths is None:
        return (signal > eps).astype(float)
    ramp = (signal - eps) / np.maximum(widths, 1e-300)
    return np.where(widths > 0, np.clip(0.5 + ramp, 0.0, 1.0), (signal > eps).astype(float))


def threshold_for_area(
    signal: NDArray[np.float64],
    area_weights: NDArray[np.float64],
    fraction: float,
    *,
    widths: NDArray[np.float64] | None = None,
) -> float:
    """ε such that ``∮ [signal > ε] dA = fraction · ∮ dA``.

    Sharp maps (``widths`` None): grid values are sorted in decreasing order
    and their area weights summed; ε is the mid-point between the last value
    included and the first one left out, choosing the cut whose cumulative
    area is closest to the target. Ties (plateaus) cannot be split: then the
    achieved fraction is off by the plateau's area (see
    :attr:`ActivityResult.area_fraction`). Cell maps: the area is continuous
    and monotone in ε, which is bisected to 1e-12 of the signal range.

    Parameters
    ----------
    signal, area_weights : (nθ, nφ) float
    fraction : float in (0, 1)
    widths : (nθ, nφ) float, optional
        Cell spans of the signal (:func:`edge_widths`) for antialiased maps.

    Returns
    -------
    float
    """
    v = np.ravel(signal)
    order = np.argsort(-v, kind="stable")
    cum = np.cumsum(np.ravel(area_weights)[order])
    k = _closest_cut(cum, fraction * cum[-1])
    eps = epsilon_between(v[order], k)
    if widths is None:
        return eps
    target = fraction * cum[-1]
    return _bisect(
        lambda e: (indicator(signal, e, widths) * area_weights).sum() - target,
        float(v.min()) - 1.0,
        float(v.max()),
        np.ptp(v),
    )


def _bisect(f, lo: float, hi: float, scale: float, tol: float = 1e-12) -> float:
    """Root of a non-increasing ``f`` on [lo, hi] with ``f(lo) ≥ 0 ≥ f(hi)``."""
    for _ in range(200):
        if hi - lo <= tol * max(scale, 1e-300):
            break
        mid = 0.5 * (lo + hi)
        if f(mid) > 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _closest_cut(cum: NDArray[np.float64], target: float) -> int:
    """Number k ≥ 1 of leading sorted points whose cumulative area is closest to target."""
    k = int(np.searchsorted(cum, target))  # cum[k-1] < target <= cum[k]
    k = min(max(k, 0), cum.size - 1)
    below = cum[k - 1] if k > 0 else 0.0
    return k + 1 if (cum[k] - target) < (target - below) else max(k, 1)


def epsilon_between(v_sorted: NDArray[np.float64], k: int) -> float:
    """Threshold between the k-th and (k+1)-th largest values."""
    if k >= v_sorted.size:
        return float(v_sorted[-1] - 1.0)
    return float(0.5 * (v_sorted[k - 1] + v_sorted[k]))
