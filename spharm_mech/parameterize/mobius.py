"""Möbius (conformal-automorphism) normalisation of a spherical map.

A conformal map of a genus-0 surface to the sphere is unique only up to the
six-dimensional Möbius group; three of those dimensions are rotations, the
other three ("boosts") move area from one side of the sphere to the other
and are what makes a conformal map of an elongated shape crowd its ends.
We choose the boost that puts the mesh-area-weighted centroid of the mapped
vertices at the origin (the normalisation of Kazhdan et al. 2012, §5, and
Baden et al. 2018), which minimises the first-order area imbalance and is a
good starting point for area relaxation.

The boost sending a point ``c`` of the open unit ball to the origin, restricted
to the unit sphere, is ``x ↦ (1 − |c|²)(x − c)/|x − c|² − c``: an inversion
followed by a translation, so it maps the sphere onto itself and preserves
orientation. Iterating ``c ← centroid, x ← boost_c(x)`` converges quickly
(each step removes the first-order imbalance).
"""

from __future__ import annotations

import numpy as np

from ._geometry import FloatArray


def boost(points: FloatArray, c: FloatArray) -> FloatArray:
    """Apply the Möbius boost that maps ``c`` (``|c| < 1``) to the origin.

    Parameters
    ----------
    points : (N, 3) float
        Unit vectors.
    c : (3,) float
        Point inside the unit ball.

    Returns
    -------
    (N, 3) float
        Unit vectors (renormalised against rounding).
    """
    d = points - c
    out = (1.0 - c @ c) * d / (d * d).sum(1, keepdims=True) - c
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def mobius_normalize(
    points: FloatArray,
    weights: FloatArray,
    *,
    tol: float = 1e-9,
    max_iter: int = 200,
) -> tuple[FloatArray, int]:
    """Boost a spherical map until its weighted centroid is at the origin.

    Parameters
    ----------
    points : (N, 3) float
        Unit vectors (the spherical images of the mesh vertices).
    weights : (N,) float
        Non-negative weights, e.g. barycentric vertex areas of the mesh (µm²).
    tol : float
        Stop when the centroid's norm falls below this.
    max_iter : int
        Iteration cap.

    Returns
    -------
    points : (N, 3) float
        Normalised unit vectors.
    n_iter : int
        Iterations used.
    """
    w = np.asarray(weights, dtype=float) / float(np.sum(weights))
    x = np.asarray(points, dtype=float)
    it = 0
    for it in range(1, max_iter + 1):  # noqa: B007 - it is returned
        c = np.einsum("i,ij->j", w, x)  # not BLAS: see area._dot
        nc = float(np.linalg.norm(c))
        if nc < tol:
            break
        if nc > 0.9:  # far from balanced: take a shorter, safer step
            c *= 0.9 / nc
        x = boost(x, c)
    return x, it
