"""Linear spherical conformal map of a closed genus-0 mesh (two sparse solves).

In the spirit of Choi, Lam & Lui (2015, "FLASH"), simplified:

1. *Puncture* one well-shaped triangle ``(a, b, c)`` and solve the discrete
   harmonic (Laplace) equation on the remaining topological disk with
   ``a, b, c`` pinned to a planar triangle of the same shape. With
   positive edge weights and a convex (triangular) boundary this is a Tutte
   embedding, so the planar map has no fold-overs (Floater 2003). We use
   cotangent weights clamped to a small positive floor: they are exactly the
   conformal (Dirichlet-energy) weights on Delaunay edges.
2. *Inverse stereographic projection* to the unit sphere, scaled so that
   half the mesh area lands in each hemisphere; the puncture becomes a cap
   around the north pole. The map is close to conformal except near that
   cap, where the three pinned corners distort it.
3. *Pole fix*: project stereographically from the south pole (the puncture
   region is now bounded, near the origin), keep the well-mapped southern
   half fixed and re-solve the harmonic equation, on the full closed mesh,
   for the northern half. The result is the first pass everywhere except a
   repaired northern half. If the second solve introduces a fold-over
   (possible only in pathological meshes, because its boundary is convex
   only approximately), the first-pass map is kept.

Both solves are sparse LU factorisations of the same Laplacian (sub)matrix
shape, O(V^1.5)-ish in practice; no iteration is needed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from spharm_mech.surface.mesh import FloatArray, IntArray, face_areas, signed_volumes, vertex_areas

from ._geometry import clamp_positive, corner_angles, cotangent_weights, factor_spd, laplacian


@dataclass(frozen=True)
class ConformalInfo:
    """Diagnostics of :func:`conformal_map`.

    Attributes
    ----------
    puncture_face : int
        Index of the punctured triangle.
    pole_fix_applied : bool
        Whether the second (pole-fixing) solve was kept.
    n_free_second_pass : int
        Number of vertices re-solved in the second pass.
    """

    puncture_face: int
    pole_fix_applied: bool
    n_free_second_pass: int


def _choose_puncture(verts: FloatArray, faces: IntArray) -> int:
    """Pick a large, near-equilateral triangle to puncture.

    Shape quality ``q = 4√3 A / Σ ℓ²`` is 1 for an equilateral triangle; we
    take the largest among the well-shaped ones, because a big, regular
    puncture keeps the pinned corners' distortion small and well spread.
    """
    a, b, c = (verts[faces[:, k]] for k in range(3))
    area = face_areas(verts, faces)
    l2 = ((b - a) ** 2).sum(1) + ((c - b) ** 2).sum(1) + ((a - c) ** 2).sum(1)
    q = 4.0 * np.sqrt(3.0) * area / np.maximum(l2, 1e-300)
    good = q >= min(0.9, float(q.max()))
    return int(np.flatnonzero(good)[np.argmax(area[good])])


def _solve_dirichlet(lap: sp.csr_matrix, fixed: np.ndarray, fixed_values: FloatArray) -> FloatArray:
    """Harmonic extension: solve ``L_ff u_f = −L_fb u_b`` for the free vertices.

    Parameters
    ----------
    lap : (V, V) sparse Laplacian.
    fixed : (V,) bool mask of pinned vertices.
    fixed_values : (n_fixed, k) values at the pinned vertices.

    Returns
    -------
    (V, k) float
        Values at all vertices (pinned ones unchanged).
    """
    free = ~fixed
    l_ff = lap[free][:, free].tocsc()
    l_fb = lap[free][:, fixed]
    out = np.empty((len(fixed), fixed_values.shape[1]))
    out[fixed] = fixed_values
    out[free] = factor_spd(l_ff).solve(-(l_fb @ fixed_values))
    return out


def _inverse_stereo_north(w: FloatArray) -> FloatArray:
    """Plane (u, v) → unit sphere, projecting from the north pole (0, 0, 1)."""
    r2 = (w**2).sum(1)
    return np.column_stack([2 * w[:, 0], 2 * w[:, 1], r2 - 1.0]) / (1.0 + r2)[:, None]


def _stereo_south(x: FloatArray) -> FloatArray:
    """Unit sphere → plane, projecting from the south pole (0, 0, −1)."""
    return x[:, :2] / (1.0 + x[:, 2])[:, None]


def _inverse_stereo_south(w: FloatArray) -> FloatArray:
    """Inverse of :func:`_stereo_south`."""
    r2 = (w**2).sum(1)
    return np.column_stack([2 * w[:, 0], 2 * w[:, 1], 1.0 - r2]) / (1.0 + r2)[:, None]


def _weighted_median(values: FloatArray, weights: FloatArray) -> float:
    order = np.argsort(values)
    cum = np.cumsum(weights[order])
    return float(values[order][np.searchsorted(cum, 0.5 * cum[-1])])


def conformal_map(
    verts: FloatArray,
    faces: IntArray,
    *,
    puncture: int | None = None,
    fix_pole: bool = True,
    weights: str = "cotangent",
) -> tuple[FloatArray, ConformalInfo]:
    """Near-conformal bijective map of a closed genus-0 mesh onto the unit sphere.

    Parameters
    ----------
    verts : (V, 3) float
        Vertex positions (µm or any unit; the map is scale invariant).
    faces : (F, 3) int
        Outward-oriented triangles of a closed genus-0 mesh.
    puncture : int, optional
        Triangle to puncture; default: a large near-equilateral one.
    fix_pole : bool
        Run the second, pole-fixing solve (see module docstring).
    weights : {"cotangent", "uniform"}
        Edge weights: clamped cotangent (near conformal) or uniform (a plain
        Tutte embedding: not conformal, but the most robust fallback for
        badly shaped meshes).

    Returns
    -------
    sphere : (V, 3) float
        Unit vectors; triangles keep their counter-clockwise orientation.
    info : ConformalInfo
    """
    verts = np.asarray(verts, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    n = len(verts)
    if weights == "cotangent":
        w_edge = clamp_positive(cotangent_weights(verts, faces))
    elif weights == "uniform":
        w_edge = cotangent_weights(verts, faces)
        w_edge.data[:] = 1.0
    else:
        raise ValueError(f"weights must be 'cotangent' or 'uniform', not {weights!r}")
    lap = laplacian(w_edge)
    p = _choose_puncture(verts, faces) if puncture is None else int(puncture)
    ia, ib, ic = faces[p]

    # Pin the puncture's corners to a planar copy of the triangle itself.
    ang_a = corner_angles(verts, faces[p : p + 1])[0, 0]
    lab = np.linalg.norm(verts[ib] - verts[ia])
    lac = np.linalg.norm(verts[ic] - verts[ia])
    corners = np.array([[0.0, 0.0], [lab, 0.0], [lac * np.cos(ang_a), lac * np.sin(ang_a)]])
    corners -= corners.mean(axis=0)
    fixed = np.zeros(n, dtype=bool)
    fixed[[ia, ib, ic]] = True
    plane = _solve_dirichlet(lap, fixed, corners)

    # Scale so that the unit circle (→ equator) splits the mesh area in half.
    m = vertex_areas(verts, faces)
    plane /= _weighted_median(np.linalg.norm(plane, axis=1), m)
    sphere = _inverse_stereo_north(plane)
    # Stereographic projection reverses or keeps orientation depending on the
    # side we view from; pick the reflection that makes triangles CCW outside.
    keep = np.ones(len(faces), dtype=bool)
    keep[p] = False
    if np.median(signed_volumes(sphere, faces[keep])) < 0:
        sphere[:, 1] *= -1.0

    info = ConformalInfo(puncture_face=p, pole_fix_applied=False, n_free_second_pass=0)
    if not fix_pole:
        return sphere, info

    # Second pass: re-solve the northern half (around the puncture) with the
    # southern half pinned, in the plane of the south-pole projection.
    fixed2 = sphere[:, 2] <= 0.0
    if fixed2.all() or not fixed2.any():  # only in tiny meshes: nothing to repair
        return sphere, info
    # Only pinned vertices next to free ones enter the solve; keep the others
    # (possibly at the projection pole itself) out of the projection.
    w = np.zeros((n, 2))
    safe = sphere[:, 2] > -1.0 + 1e-9
    w[safe] = _stereo_south(sphere[safe])
    w2 = _solve_dirichlet(lap, fixed2, w[fixed2])
    sphere2 = sphere.copy()
    sphere2[~fixed2] = _inverse_stereo_south(w2[~fixed2])
    if np.all(signed_volumes(sphere2, faces) > 0) or not np.all(signed_volumes(sphere, faces) > 0):
        sphere = sphere2
        info = ConformalInfo(
            puncture_face=p, pole_fix_applied=True, n_free_second_pass=int((~fixed2).sum())
        )
    return sphere, info
