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
    is_query,
    order,
    starts,
    cell,
    origin,
    dims,
    radius,
    exclusion,
    out,
):  # pragma: no cover - compiled
    # ``points``, ``normal``, ``reference`` are in cell order (``order[k]`` is the index of
    # row k): a cell's candidates are contiguous in memory, and the cells of one (x, y)
    # column of the 3 × 3 × 3 block are one run of ``starts``
    reach2 = 2.0 * radius * radius
    r2n = radius * radius
    excl2 = exclusion * exclusion
    rank = np.empty(order.shape[0], dtype=np.int64)
    rank[order] = np.arange(order.shape[0])
    count = 0
    for q in range(queries.shape[0]):
        i = queries[q]
        a = rank[i]
        px, py, pz = points[a, 0], points[a, 1], points[a, 2]
        nx, ny, nz = normal[a, 0], normal[a, 1], normal[a, 2]
        rx, ry, rz = reference[a, 0], reference[a, 1], reference[a, 2]
        cx = int((px - origin[0]) / cell)
        cy = int((py - origin[1]) / cell)
        cz = int((pz - origin[2]) / cell)
        z0, z1 = max(cz - 1, 0), min(cz + 1, dims[2] - 1)
        for ax in range(max(cx - 1, 0), min(cx + 2, dims[0])):
            for ay in range(max(cy - 1, 0), min(cy + 2, dims[1])):
                column = (ax * dims[1] + ay) * dims[2]
                for k in range(starts[column + z0], starts[column + z1 + 1]):
                    j = order[k]
                    # each pair once: from its lower end when both ends are queries
                    if j == i or (is_query[j] and j < i):
                        continue
                    dx = px - points[k, 0]
                    dy = py - points[k, 1]
                    dz = pz - points[k, 2]
                    sx = nx + normal[k, 0]
                    sy = ny + normal[k, 1]
                    sz = nz + normal[k, 2]
                    r2 = dx * dx + dy * dy + dz * dz + r2n * (sx * sx + sy * sy + sz * sz)
                    if r2 >= reach2:
                        continue
                    ex = rx - reference[k, 0]
                    ey = ry - reference[k, 1]
                    ez = rz - reference[k, 2]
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
    distance above ``exclusion``, for i in ``queries``; each pair once, sorted.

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
    cell = float(np.sqrt(2.0) * radius)  # a qualifying pair is closer than √2 R in space
    origin = points.min(axis=0)
    dims = ((points.max(axis=0) - origin) / cell).astype(np.int64) + 1
    order, starts, in_cells = _hash_grid(points, normal, reference, origin, cell, dims)
    is_query = np.zeros(len(points), dtype=np.bool_)
    is_query[queries] = True
    args = (*in_cells, queries, is_query, order, starts, cell, origin, dims)
    args = (*args, float(radius), float(exclusion))
    # one pass into a buffer that holds the usual count; a second only if it overflows
    out = np.empty((8 * len(queries) + 64, 2), dtype=np.int64)
    n = _facing_pairs(*args, out)
    if n > len(out):
        out = np.empty((n, 2), dtype=np.int64)
        _facing_pairs(*args, out)
    out = out[:n]
    # the canonical (lexicographic) order, so sums over pairs do not depend on the search
    return out[np.argsort(out[:, 0] * len(points) + out[:, 1], kind="stable")]


@numba.njit(cache=True, boundscheck=False, nogil=True)
def _hash_grid(points, normal, reference, origin, cell, dims):  # pragma: no cover - compiled
    """Cells of side ``cell`` over ``points`` (N, 3), by a counting sort (O(N); an
    argsort of the keys was 0.75 ms of a 3 ms self-contact evaluation at L = 36).

    Returns ``order`` (the points by cell key ``(ix·dims[1] + iy)·dims[2] + iz``, stable),
    ``starts`` (the points of cell c are ``order[starts[c]:starts[c + 1]]``) and the three
    arrays in that order.
    """
    n = points.shape[0]
    keys = np.empty(n, dtype=np.int64)
    starts = np.zeros(dims[0] * dims[1] * dims[2] + 1, dtype=np.int64)
    for i in range(n):
        ix = min(int((points[i, 0] - origin[0]) / cell), dims[0] - 1)
        iy = min(int((points[i, 1] - origin[1]) / cell), dims[1] - 1)
        iz = min(int((points[i, 2] - origin[2]) / cell), dims[2] - 1)
        keys[i] = (ix * dims[1] + iy) * dims[2] + iz
        starts[keys[i] + 1] += 1
    for c in range(1, starts.shape[0]):
        starts[c] += starts[c - 1]
    fill = starts[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    sorted_points = np.empty((n, 3))
    sorted_normal = np.empty((n, 3))
    sorted_reference = np.empty((n, 3))
    for i in range(n):
        k = fill[keys[i]]
        fill[keys[i]] += 1
        order[k] = i
        for c in range(3):
            sorted_points[k, c] = points[i, c]
            sorted_normal[k, c] = normal[i, c]
            sorted_reference[k, c] = reference[i, c]
    return order, starts, (sorted_points, sorted_normal, sorted_reference)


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


@numba.njit(cache=True, boundscheck=False, nogil=True)
def _sample_frames(value, theta, phi, sample, orientation):  # pragma: no cover - compiled
    n = sample.shape[0]
    points = np.empty((n, 3))
    s_t = np.empty((n, 3))
    s_p = np.empty((n, 3))
    normal = np.empty((n, 3))
    a_norm = np.empty(n)
    for q in range(n):
        i = sample[q]
        for c in range(3):
            points[q, c] = value[c, i]
            s_t[q, c] = theta[c, i]
            s_p[q, c] = phi[c, i]
        ax = orientation * (s_t[q, 1] * s_p[q, 2] - s_t[q, 2] * s_p[q, 1])
        ay = orientation * (s_t[q, 2] * s_p[q, 0] - s_t[q, 0] * s_p[q, 2])
        az = orientation * (s_t[q, 0] * s_p[q, 1] - s_t[q, 1] * s_p[q, 0])
        norm = np.sqrt(ax * ax + ay * ay + az * az)
        a_norm[q] = norm
        normal[q, 0] = ax / norm
        normal[q, 1] = ay / norm
        normal[q, 2] = az / norm
    return points, s_t, s_p, normal, a_norm


def sample_frames(
    d: NDArray[np.float64], sample: NDArray[np.int64], orientation: int
) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
    """Positions, S_θ, S_φ, unit outward normals (each (M, 3)) and |S_θ × S_φ| (M,) at
    the flat grid indices ``sample`` of the derivative stack ``d`` (≥3, 3, nθ, nφ).

    One compiled gather (three fancy-indexed copies, a cross product and a norm in numpy
    were ~0.6 ms of a self-contact evaluation at L = 36).
    """
    n = d.shape[2] * d.shape[3]
    value, theta, phi = (np.ascontiguousarray(d[k]).reshape(3, n) for k in range(3))
    return _sample_frames(value, theta, phi, np.asarray(sample, dtype=np.int64), orientation)
