"""The dorsal band: a-p length of an active region and the ε giving a band of a set width.

The ``"dorsal_band"`` kind of :mod:`spharm_mech.activity.maps`: the active area equals
``band_cells × nuclear_spacing × ℓ`` with ℓ the band's a-p length along its midline
(:func:`band_length`), solved self-consistently (:func:`band_threshold`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from spharm_mech.activity.thresholds import epsilon_between, indicator
from spharm_mech.surface.align import first_order_matrix
from spharm_mech.surface.geometry import SurfaceGeometry
from spharm_mech.surface.shape import SHShape


def ap_axis(shape: SHShape) -> NDArray[np.float64]:
    """(3,) unit vector of the long (a-p) axis of the L = 1 ellipsoid (any pose)."""
    u, _, _ = np.linalg.svd(first_order_matrix(shape.coeffs))
    return u[:, 0]


def ap_grid_step(geometry: SurfaceGeometry, axis: NDArray[np.float64]) -> float:
    """Median a-p distance (µm) between neighbouring grid nodes, along ``axis``.

    The larger of the θ and φ neighbour steps projected on the axis, so an
    a-p slice at least this thick always contains grid nodes.
    """
    grid = geometry.grid
    dtheta = np.gradient(grid.theta)[:, None]
    step_t = np.abs(geometry.s_theta @ axis) * dtheta
    step_p = np.abs(geometry.s_phi @ axis) * grid.dphi
    return float(np.median(np.maximum(step_t, step_p)))


def band_length(
    active: NDArray[np.float64],
    geometry: SurfaceGeometry,
    axis: NDArray[np.float64],
    *,
    bin_width: float | None = None,
) -> float:
    """a-p length ℓ (µm) of an active region, along its own midline.

    The region is cut into slices ``bin_width`` thick across the a-p ``axis``;
    ℓ is the length of the polyline through the area-weighted centroids of
    consecutive non-empty slices, plus one slice width per connected run of
    slices (the centroids of the end slices sit half a slice inside the
    ends). For a band along the ventral midline this is the arc length of the
    midline over which the map is active; it follows the surface's curvature
    towards the poles, unlike the projected a-p extent. A run of more than
    one empty slice splits the region (the gap is not counted).

    Parameters
    ----------
    active : (nθ, nφ) float
        Map values (weights; binary for a thresholded map).
    geometry : SurfaceGeometry
    axis : (3,) float
        Unit a-p direction.
    bin_width : float, optional
        Slice thickness (µm); at least twice the grid's a-p step
        (:func:`ap_grid_step`), which is also the default, so that slices
        are never empty for lack of grid nodes.

    Returns
    -------
    float
    """
    resolution = 2.0 * ap_grid_step(geometry, axis)
    bin_width = resolution if bin_width is None else max(bin_width, resolution)
    w = (np.asarray(active, dtype=float) * geometry.area_weights).ravel()
    keep = w > 0
    if not keep.any():
        return 0.0
    p = geometry.position.reshape(-1, 3)[keep]
    w = w[keep]
    s = p @ axis
    idx = np.floor((s - s.min()) / bin_width).astype(int)
    n_bins = idx.max() + 1
    mass = np.bincount(idx, weights=w, minlength=n_bins)
    sums = np.stack([np.bincount(idx, weights=w * p[:, i], minlength=n_bins) for i in range(3)])
    filled = mass > 0
    centroids = (sums[:, filled] / mass[filled]).T
    bins = np.flatnonzero(filled)
    steps = np.linalg.norm(np.diff(centroids, axis=0), axis=1)
    joined = np.diff(bins) <= 2  # bridge single empty slices, split at longer gaps
    n_runs = 1 + int((~joined).sum())
    return float(steps[joined].sum() + n_runs * bin_width)


#: Area fractions scanned when solving for a band's width (see :func:`band_threshold`).
_BAND_SCAN = np.geomspace(1e-3, 0.6, 160)
#: Length over mean width from which an active region counts as a band, not a blob.
_BAND_ASPECT = 2.0


def band_threshold(
    signal: NDArray[np.float64],
    geometry: SurfaceGeometry,
    axis: NDArray[np.float64],
    width: float,
    widths: NDArray[np.float64] | None,
) -> float:
    """ε giving the smallest *band* whose mean width area/ℓ is ``width`` (µm).

    The mean width is not monotonic in ε: the first points above a high ε
    form a round blob (width ≈ length) before the band lengthens along the
    a-p ridge, and a wide band can narrow again once it reaches round the
    poles. So the thresholds giving the area fractions :data:`_BAND_SCAN` are
    scanned from small to large area, and the first crossing of ``width`` from
    below by a region at least :data:`_BAND_ASPECT` times longer than wide is
    bisected in ε. (Measured on the paper's embryo: a 16-cell band has the
    width at 24 % of the area and, at L = 48 only, again at 46 %, a band
    round both poles; "the largest region", the rule before, took that one.)
    Without such a crossing the last scan point with mean width ≤ ``width``.
    """
    v = np.ravel(signal)
    v_sorted = -np.sort(-v)
    cum = np.cumsum(np.ravel(geometry.area_weights)[np.argsort(-v, kind="stable")])
    weights = geometry.area_weights

    def width_and_length(eps: float) -> tuple[float, float]:
        active = indicator(signal, eps, widths)
        length = band_length(active, geometry, axis)
        return ((active * weights).sum() / length if length > 0 else 0.0), length

    def mean_width(eps: float) -> float:
        return width_and_length(eps)[0]

    ks = np.unique(np.clip(np.searchsorted(cum, _BAND_SCAN * cum[-1]) + 1, 1, v.size - 1))
    eps_scan = np.array([epsilon_between(v_sorted, int(k)) for k in ks])  # decreasing
    # ~160 cheap O(N) evaluations
    widths_scan, lengths_scan = np.array([width_and_length(e) for e in eps_scan]).T
    below = widths_scan <= width
    if not below.any():
        return float(eps_scan[0])
    elongated = lengths_scan >= _BAND_ASPECT * widths_scan
    crossings = np.flatnonzero(below[:-1] & ~below[1:] & elongated[:-1])
    i = int(crossings[0]) if crossings.size else int(np.flatnonzero(below)[-1])
    if i == ks.size - 1:
        return float(eps_scan[-1])
    hi, lo = float(eps_scan[i]), float(eps_scan[i + 1])  # W(hi) <= width < W(lo)
    for _ in range(60):  # bisection in ε between the bracketing scan points
        mid = 0.5 * (lo + hi)
        if mean_width(mid) <= width:
            hi = mid
        else:
            lo = mid
        if hi - lo <= 1e-10 * max(np.ptp(v), 1e-300):
            break
    return hi
