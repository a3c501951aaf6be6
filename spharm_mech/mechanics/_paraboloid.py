"""Compiled closest points on osculating paraboloids, for the membrane distance table.

numba, because :class:`~spharm_mech.mechanics.contact.MembraneDistance` projects the
~680,000 band nodes of its table twice at every simulation start (BDTNP embryo, L = 36),
and the numpy version of these six Newton steps on (N, 2) arrays took 0.9 s of the
membrane's 1.5 s build there, against 0.12 s for this loop over the nodes (measured on
this 2-core machine; see docs/architecture.md, "Membrane contact").
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray


@numba.njit(cache=True, boundscheck=False, nogil=True)
def _project(
    points, nearest, origin, e1, e2, normal, quad, iterations, out
):  # pragma: no cover - compiled
    # out[:, 0:2] frame coordinates p, out[:, 2] height pz, out[:, 3:5] foot w,
    # out[:, 5:7] Q w, out[:, 7] the foot's height ½ wᵀ Q w
    for n in range(points.shape[0]):
        s = nearest[n]
        rx = points[n, 0] - origin[s, 0]
        ry = points[n, 1] - origin[s, 1]
        rz = points[n, 2] - origin[s, 2]
        p0 = rx * e1[s, 0] + ry * e1[s, 1] + rz * e1[s, 2]
        p1 = rx * e2[s, 0] + ry * e2[s, 1] + rz * e2[s, 2]
        pz = rx * normal[s, 0] + ry * normal[s, 1] + rz * normal[s, 2]
        q00, q01, q10, q11 = quad[s, 0, 0], quad[s, 0, 1], quad[s, 1, 0], quad[s, 1, 1]
        w0, w1 = p0, p1
        for _ in range(iterations):
            qw0 = q00 * w0 + q01 * w1
            qw1 = q10 * w0 + q11 * w1
            resid = 0.5 * (w0 * qw0 + w1 * qw1) - pz
            g0 = (w0 - p0) + resid * qw0
            g1 = (w1 - p1) + resid * qw1
            # the 2x2 Hessian I + (Qw)(Qw)ᵀ + r Q, inverted in closed form
            h00 = 1.0 + qw0 * qw0 + resid * q00
            h01 = qw0 * qw1 + resid * q01
            h11 = 1.0 + qw1 * qw1 + resid * q11
            det = h00 * h11 - h01 * h01
            w0, w1 = w0 - (h11 * g0 - h01 * g1) / det, w1 - (h00 * g1 - h01 * g0) / det
        qw0 = q00 * w0 + q01 * w1
        qw1 = q10 * w0 + q11 * w1
        out[n, 0], out[n, 1], out[n, 2] = p0, p1, pz
        out[n, 3], out[n, 4], out[n, 5], out[n, 6] = w0, w1, qw0, qw1
        out[n, 7] = 0.5 * (w0 * qw0 + w1 * qw1)


def project(
    points: NDArray[np.float64],
    nearest: NDArray[np.int64],
    origin: NDArray[np.float64],
    e1: NDArray[np.float64],
    e2: NDArray[np.float64],
    normal: NDArray[np.float64],
    quad: NDArray[np.float64],
    iterations: int = 6,
) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
    """Newton on the osculating paraboloid of sample ``nearest[n]`` for ``points[n]``.

    Parameters
    ----------
    points : (N, 3) float
        Query points (µm).
    nearest : (N,) int
        The sample whose paraboloid each point is projected on.
    origin, e1, e2, normal : (S, 3) float
        The samples' positions (µm), tangent frame and outward normals.
    quad : (S, 2, 2) float
        Their second fundamental forms in the (e1, e2) frame (1/µm).
    iterations : int
        Newton steps (six: converged to rounding at the table's distances).

    Returns
    -------
    p : (N, 2) float
        The point's frame coordinates (µm).
    pz : (N,) float
        Its height along the normal (µm).
    w : (N, 2) float
        The foot point's frame coordinates (µm).
    qw : (N, 2) float
        ``Q w`` (the paraboloid's gradient at the foot, dimensionless).
    height : (N,) float
        The foot point's height ``½ wᵀ Q w`` (µm).
    """
    out = np.empty((len(points), 8))
    _project(
        np.ascontiguousarray(points, dtype=np.float64),
        np.ascontiguousarray(nearest, dtype=np.int64),
        origin,
        e1,
        e2,
        normal,
        quad,
        int(iterations),
        out,
    )
    return out[:, 0:2], out[:, 2], out[:, 3:5], out[:, 5:7], out[:, 7]
