"""Rigid registration of point sets to a surface, and point-to-surface distances.

Used to prove that a shape file reproduces the cloud it was fitted to, and to
bring observations (nuclei, tracks) into a shape's frame.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class RigidTransform:
    """``y = matrix @ x + translation`` (matrix orthogonal; det −1 for a reflection)."""

    matrix: NDArray[np.float64]
    translation: NDArray[np.float64]

    def apply(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Transform ``(N, 3)`` points."""
        return points @ self.matrix.T + self.translation


def _best_orthogonal(source: NDArray, target: NDArray, allow_reflection: bool) -> RigidTransform:
    """Least-squares orthogonal map + translation source → target (Kabsch)."""
    cs, ct = source.mean(axis=0), target.mean(axis=0)
    u, _, vt = np.linalg.svd((source - cs).T @ (target - ct))
    d = np.eye(3)
    if not allow_reflection and np.linalg.det(vt.T @ u.T) < 0:
        d[2, 2] = -1.0
    matrix = vt.T @ d @ u.T
    return RigidTransform(matrix, ct - matrix @ cs)


def _icp(
    points: NDArray,
    tree: cKDTree,
    targets: NDArray,
    transform: RigidTransform,
    *,
    point_features: NDArray | None,
    iterations: int,
    tolerance: float,
) -> RigidTransform:
    """Point-to-point ICP; correspondences in (xyz[, scaled features]) space, Kabsch on xyz."""
    previous = np.inf
    for _ in range(iterations):
        moved = transform.apply(points)
        query = moved if point_features is None else np.column_stack([moved, point_features])
        dist, idx = tree.query(query)
        mean = dist.mean()
        if abs(previous - mean) <= tolerance * max(mean, 1e-12):
            break
        previous = mean
        step = _best_orthogonal(moved, targets[idx], allow_reflection=False)
        transform = _compose(step, transform)
    return transform


def rigid_register(
    points: NDArray[np.float64],
    surface_points: NDArray[np.float64],
    *,
    allow_reflection: bool = False,
    point_features: NDArray[np.float64] | None = None,
    surface_features: NDArray[np.float64] | None = None,
    feature_scale: float = 10.0,
    iterations: int = 100,
    tolerance: float = 1e-7,
) -> tuple[RigidTransform, NDArray[np.float64]]:
    """Register ``points`` onto a densely sampled surface by ICP from every PCA start.

    Both sets are put on their principal axes; ICP (point-to-point, Kabsch
    steps) starts from each of the 4 proper (8 with reflections) sign
    combinations of the axes, and the start with the smallest final median
    distance wins, which avoids ICP's local minima on elongated shapes.

    A near-axisymmetric outline (an embryo's cross-section is almost round)
    barely constrains the roll about its long axis. Given scalar features on
    both sets (e.g. normalised gene expression), a second ICP pass matches in
    the joint space ``(x, y, z, feature_scale·features)`` — still a rigid
    motion of the points, but one whose roll agrees with the patterns.

    Parameters
    ----------
    points : (N, 3) float
    surface_points : (M, 3) float
        Dense samples of the target surface (e.g. mesh vertices).
    allow_reflection : bool
        Also try mirror images (for data whose handedness is unknown).
    point_features, surface_features : (N, G) and (M, G) float, optional
        Matching features, each scaled to [0, 1].
    feature_scale : float
        Length (µm) that a unit feature difference counts as.
    iterations : int
        Maximum ICP iterations per pass.
    tolerance : float
        Stop when the relative change of the mean distance falls below this.

    Returns
    -------
    transform : RigidTransform
        Maps ``points`` into the surface's frame.
    distances : (N,) float
        Distance from each transformed point to the nearest surface sample.
    """
    tree = cKDTree(surface_points)
    cp, cs = points.mean(axis=0), surface_points.mean(axis=0)
    _, _, vp = np.linalg.svd(points - cp, full_matrices=False)
    _, _, vs = np.linalg.svd(surface_points - cs, full_matrices=False)
    best: tuple[float, RigidTransform] | None = None
    for signs in itertools.product((1.0, -1.0), repeat=3):
        start = vs.T @ np.diag(signs) @ vp
        if not allow_reflection and np.linalg.det(start) < 0:
            continue
        transform = _icp(
            points,
            tree,
            surface_points,
            RigidTransform(start, cs - start @ cp),
            point_features=None,
            iterations=iterations,
            tolerance=tolerance,
        )
        score = float(np.median(tree.query(transform.apply(points))[0]))
        if best is None or score < best[0]:
            best = (score, transform)
    assert best is not None
    transform = best[1]
    if point_features is not None and surface_features is not None:
        joint = cKDTree(np.column_stack([surface_points, feature_scale * surface_features]))
        transform = _icp(
            points,
            joint,
            surface_points,
            transform,
            point_features=feature_scale * point_features,
            iterations=iterations,
            tolerance=tolerance,
        )
    return transform, tree.query(transform.apply(points))[0]


def _compose(outer: RigidTransform, inner: RigidTransform) -> RigidTransform:
    return RigidTransform(
        outer.matrix @ inner.matrix, outer.matrix @ inner.translation + outer.translation
    )


def distances_to_mesh(
    points: NDArray[np.float64], verts: NDArray[np.float64], faces: NDArray[np.int64]
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
    """Exact unsigned distance from points to a triangle mesh (open3d raycasting scene).

    Returns
    -------
    distance : (N,) float
    triangle : (N,) int
        Index of the closest triangle.
    barycentric : (N, 3) float
        Barycentric coordinates of the closest point in that triangle.
    """
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(np.asarray(verts, np.float32)),
        o3d.core.Tensor(np.asarray(faces, np.uint32)),
    )
    query = o3d.core.Tensor(np.asarray(points, np.float32))
    closest = scene.compute_closest_points(query)
    triangle = closest["primitive_ids"].numpy().astype(np.int64)
    uv = closest["primitive_uvs"].numpy().astype(float)
    barycentric = np.column_stack([1.0 - uv[:, 0] - uv[:, 1], uv[:, 0], uv[:, 1]])
    distance = np.linalg.norm(closest["points"].numpy() - np.asarray(points), axis=1)
    return distance, triangle, barycentric
