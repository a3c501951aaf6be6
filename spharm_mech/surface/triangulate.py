"""Icosphere triangulations of the parameter sphere.

Written in numpy rather than taken from open3d so the SH core does not need
open3d (and its system libraries) to export or plot a shape.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import NDArray


def _icosahedron() -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    t = (1.0 + np.sqrt(5.0)) / 2.0
    verts = np.array(
        [
            [-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0],
            [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
            [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1],
        ],
        dtype=float,
    )  # fmt: skip
    faces = np.array(
        [
            [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
            [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
            [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
            [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
        ]
    )  # fmt: skip
    return verts / np.linalg.norm(verts, axis=1, keepdims=True), faces


@lru_cache(maxsize=8)
def _icosphere_cached(level: int) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    verts, faces = _icosahedron()
    for _ in range(level):
        edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
        edges.sort(axis=1)
        unique_edges, inverse = np.unique(edges, axis=0, return_inverse=True)
        mid = verts[unique_edges].mean(axis=1)
        mid /= np.linalg.norm(mid, axis=1, keepdims=True)
        n_faces = faces.shape[0]
        m = inverse.reshape(3, n_faces) + verts.shape[0]  # midpoints of edges 01, 12, 20
        a, b, c = faces.T
        ab, bc, ca = m
        faces = np.concatenate(
            [np.stack(f, axis=1) for f in ([a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca])]
        )
        verts = np.concatenate([verts, mid])
    verts.setflags(write=False)
    faces.setflags(write=False)
    return verts, faces


def icosphere(level: int) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Unit icosphere by midpoint subdivision, faces oriented outward.

    Parameters
    ----------
    level : int
        Subdivisions (0 = icosahedron); ``10·4^level + 2`` vertices,
        ``20·4^level`` triangles.

    Returns
    -------
    verts : (V, 3) float
        Unit vectors.
    faces : (F, 3) int
        Counter-clockwise seen from outside.
    """
    if level < 0 or level > 8:
        raise ValueError(f"icosphere level must be in 0..8, got {level}")
    verts, faces = _icosphere_cached(level)
    return verts.copy(), faces.copy()


def unit_vectors_to_angles(u: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """(θ, φ) of unit vectors ``(N, 3)``: θ = arccos(u_z), φ = atan2(u_y, u_x)."""
    return np.arccos(np.clip(u[:, 2], -1.0, 1.0)), np.arctan2(u[:, 1], u[:, 0])


def angles_to_unit_vectors(theta: NDArray, phi: NDArray) -> NDArray[np.float64]:
    """Unit vectors ``(N, 3)`` of polar angles θ and azimuths φ (radians)."""
    st = np.sin(theta)
    return np.stack([st * np.cos(phi), st * np.sin(phi), np.cos(theta)], axis=-1)
