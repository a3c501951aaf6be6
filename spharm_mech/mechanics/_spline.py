"""Compiled tricubic B-spline evaluation (value and gradient) for the membrane distance.

numba, because the membrane distance is queried at every optimiser evaluation for ~10⁴
shell points: scipy's ``ndimage.map_coordinates`` (order 3, value only) took 2.3 ms for
12,432 grid-coherent points and ``interpolate.NdBSpline`` 16 ms + 39 ms per derivative,
against 0.95 ms here for value *and* gradient (measured on this 2-core machine; see
docs/architecture.md, "Membrane contact").
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray


@numba.njit(inline="always", cache=True)
def _weights(t, w, d):  # pragma: no cover - compiled
    """Uniform cubic B-spline weights ``w`` and their derivatives ``d`` at fraction ``t``."""
    t2 = t * t
    t3 = t2 * t
    u = 1.0 - t
    w[0] = u * u * u / 6.0
    w[1] = (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0
    w[2] = (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0
    w[3] = t3 / 6.0
    d[0] = -u * u / 2.0
    d[1] = (3.0 * t2 - 4.0 * t) / 2.0
    d[2] = (-3.0 * t2 + 2.0 * t + 1.0) / 2.0
    d[3] = t2 / 2.0


@numba.njit(cache=True, boundscheck=False, nogil=True)
def _tricubic(coeffs, index, out_value, out_gradient):  # pragma: no cover - compiled
    n = index.shape[0]
    wx = np.empty(4)
    wy = np.empty(4)
    wz = np.empty(4)
    dx = np.empty(4)
    dy = np.empty(4)
    dz = np.empty(4)
    for p in range(n):
        fx = np.floor(index[p, 0])
        fy = np.floor(index[p, 1])
        fz = np.floor(index[p, 2])
        ix = int(fx) - 1
        iy = int(fy) - 1
        iz = int(fz) - 1
        _weights(index[p, 0] - fx, wx, dx)
        _weights(index[p, 1] - fy, wy, dy)
        _weights(index[p, 2] - fz, wz, dz)
        v = 0.0
        gx = 0.0
        gy = 0.0
        gz = 0.0
        for a in range(4):
            sv = 0.0
            sy = 0.0
            sz = 0.0
            for b in range(4):
                r = 0.0
                rz = 0.0
                for k in range(4):
                    c = coeffs[ix + a, iy + b, iz + k]
                    r += c * wz[k]
                    rz += c * dz[k]
                sv += r * wy[b]
                sy += r * dy[b]
                sz += rz * wy[b]
            v += sv * wx[a]
            gx += sv * dx[a]
            gy += sy * wx[a]
            gz += sz * wx[a]
        out_value[p] = v
        out_gradient[p, 0] = gx
        out_gradient[p, 1] = gy
        out_gradient[p, 2] = gz


def tricubic(
    coeffs: NDArray[np.float64], index: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Cubic B-spline ``s = Σ c_ijk B(x−i) B(y−j) B(z−k)`` and ``∇s`` at fractional indices.

    Parameters
    ----------
    coeffs : (nx, ny, nz) float
        B-spline coefficients (e.g. ``scipy.ndimage.spline_filter(values, order=3)``),
        C-contiguous.
    index : (N, 3) float
        Fractional node indices; every point must satisfy ``1 <= index < n - 2`` per axis
        (the caller checks).

    Returns
    -------
    value : (N,) float
    gradient : (N, 3) float
        With respect to the index coordinates (divide by the node spacing for µm).
    """
    index = np.ascontiguousarray(index, dtype=np.float64)
    value = np.empty(index.shape[0])
    gradient = np.empty((index.shape[0], 3))
    _tricubic(coeffs, index, value, gradient)
    return value, gradient
