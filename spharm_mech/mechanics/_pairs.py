"""Compiled broad phase of self-contact: facing point pairs on a uniform hash grid.

numba, because scipy's cKDTree took 0.1–0.3 s per evaluation on the BDTNP grid at L = 36
(4,800–23,000 query points against 24,864, in the 6-D space of positions and normals, and
0.2 s for the 650k same-sheet neighbour pairs of a plain 3-D search); this loop over the
27 neighbouring cells of each query point rejects same-sheet neighbours by their normals
before anything is stored (see docs/architecture.md, "Self-contact").
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray


@numba.njit(cache=True, boundscheck=False, nogil=True)
def _facing_pairs(
    points,
    normal,
    reference,
    queries,
    keys,
    order,
    cell,
    origin,
    dims,
    radius,
    exclusion,
    out,
):  # pragma: no cover - compiled
    reach2 = 2.0 * radius * radius
    r2n = radius * radius
    excl2 = exclusion * exclusion
    count = 0
    for q in range(queries.shape[0]):
        i = queries[q]
        cx = int((points[i, 0] - origin[0]) / cell)
        cy = int((points[i, 1] - origin[1]) / cell)
        cz = int((points[i, 2] - origin[2]) / cell)
        for ax in range(max(cx - 1, 0), min(cx + 2, dims[0])):
            for ay in range(max(cy - 1, 0), min(cy + 2, dims[1])):
                for az in range(max(cz - 1, 0), min(cz + 2, dims[2])):
                    key = (ax * dims[1] + ay) * dims[2] + az
                    lo = np.searchsorted(keys, key)
                    hi = np.searchsorted(keys, key + 1)
                    for k in range(lo, hi):
                        j = order[k]
                        if j == i:
                            continue
                        dx = points[i, 0] - points[j, 0]
                        dy = points[i, 1] - points[j, 1]
                        dz = points[i, 2] - points[j, 2]
                        sx = normal[i, 0] + normal[j, 0]
                        sy = normal[i, 1] + normal[j, 1]
                        sz = normal[i, 2] + normal[j, 2]
                        r2 = dx * dx + dy * dy + dz * dz + r2n * (sx * sx + sy * sy + sz * sz)
                        if r2 >= reach2:
                            continue
                        ex = reference[i, 0] - reference[j, 0]
                        ey = reference[i, 1] - reference[j, 1]
                        ez = reference[i, 2] - reference[j, 2]
                        if ex * ex + ey * ey + ez * ez <= excl2:
                            continue
                        if count < out.shape[0]:
                            out[count, 0] = min(i, j)
                            out[count, 1] = max(i, j)
                        count += 1
    return count


def facing_pairs(
    points: NDArray[np.float64],
    normal: NDArray[np.float64],
    reference: NDArray[np.float64],
    queries: NDArray[np.int64],
    radius: float,
    exclusion: float,
) -> NDArray[np.int64]:
    """Pairs (M, 2), i < j, with ``|S_i − S_j|² + R²|n_i + n_j|² < 2R²`` and reference
    distance above ``exclusion``, for i in ``queries``.

    Parameters
    ----------
    points, normal, reference : (N, 3) float
        Current positions (µm), unit outward normals, undeformed positions (µm).
    queries : (Q,) int
        Indices whose partners are searched.
    radius, exclusion : float
        R and the undeformed distance below which pairs never qualify (µm).
    """
    points = np.ascontiguousarray(points, dtype=np.float64)
    normal = np.ascontiguousarray(normal, dtype=np.float64)
    reference = np.ascontiguousarray(reference, dtype=np.float64)
    queries = np.ascontiguousarray(queries, dtype=np.int64)
    grid = _hash_grid(points, radius)
    args = (points, normal, reference, queries, *grid, float(radius), float(exclusion))
    # one pass into a buffer that holds the usual count; a second only if it overflows
    out = np.empty((8 * len(queries) + 64, 2), dtype=np.int64)
    n = _facing_pairs(*args, out)
    if n > len(out):
        out = np.empty((n, 2), dtype=np.int64)
        _facing_pairs(*args, out)
    out = out[:n]
    return np.unique(out, axis=0) if n else out


def _hash_grid(
    points: NDArray[np.float64], radius: float
) -> tuple[NDArray[np.int64], NDArray[np.int64], float, NDArray[np.float64], NDArray[np.int64]]:
    """Cells of side √2 R over ``points`` (N, 3): (keys, order, cell, origin, dims).

    ``order`` sorts the points by cell key, ``keys`` are the sorted keys (the points of
    one cell are a run of ``keys``), ``origin`` (3,) the lowest corner, ``dims`` (3,) the
    cell counts.
    """
    cell = float(np.sqrt(2.0) * radius)  # a qualifying pair is closer than √2 R in space
    origin = points.min(axis=0)
    index = ((points - origin) / cell).astype(np.int64)
    dims = index.max(axis=0) + 1
    keys_all = (index[:, 0] * dims[1] + index[:, 1]) * dims[2] + index[:, 2]
    order = np.argsort(keys_all, kind="stable").astype(np.int64)
    return keys_all[order], order, cell, origin, dims


@numba.njit(cache=True, boundscheck=False, nogil=True)
def _moved_beyond(points, reference, weights, reach2):  # pragma: no cover - compiled
    n = points.shape[1]
    mask = np.zeros(n, dtype=np.bool_)
    count = 0
    for i in range(n):
        dx = points[0, i] - reference[0, i]
        dy = points[1, i] - reference[1, i]
        dz = points[2, i] - reference[2, i]
        if dx * dx + dy * dy + dz * dz > reach2 and weights[i] > 0:
            mask[i] = True
            count += 1
    return mask, count


def moved_beyond(
    points: NDArray[np.float64],
    reference: NDArray[np.float64],
    weights: NDArray[np.float64],
    reach2: float,
) -> tuple[NDArray[np.bool_], int]:
    """Nodes that moved farther than ``√reach2`` from ``reference`` and carry weight.

    One pass over the nodes: the membrane penalty asks this at every evaluation, and in
    numpy (a difference, three squares, two comparisons on (3, nθ, nφ) temporaries) it
    was 0.8 ms of a ~7 ms evaluation at L = 36 with nothing near the membrane.

    Parameters
    ----------
    points, reference : (3, nθ, nφ) float
        Current and undeformed node positions (µm).
    weights : (nθ, nφ) float
    reach2 : float
        Squared distance (µm²); may be negative (every weighted node counts).

    Returns
    -------
    mask : (nθ, nφ) bool
    count : int
    """
    shape = points.shape[1:]
    n = int(np.prod(shape))
    mask, count = _moved_beyond(
        np.ascontiguousarray(points).reshape(3, n),
        np.ascontiguousarray(reference).reshape(3, n),
        np.ascontiguousarray(weights).reshape(n),
        float(reach2),
    )
    return mask.reshape(shape), int(count)


@numba.njit(cache=True, boundscheck=False, nogil=True)
def any_moved(points, reference, reach2):  # pragma: no cover - compiled
    """Whether any of ``points`` (N, 3) lies farther than ``√reach2`` from ``reference``
    (N, 3) (µm): the self-contact's early exit, without the (N,) temporaries of numpy."""
    for i in range(points.shape[0]):
        dx = points[i, 0] - reference[i, 0]
        dy = points[i, 1] - reference[i, 1]
        dz = points[i, 2] - reference[i, 2]
        if dx * dx + dy * dy + dz * dz >= reach2:
            return True
    return False
