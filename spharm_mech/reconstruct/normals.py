"""Outward unit normals for a point cloud sampled from a closed surface."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from spharm_mech.surface.mesh import median_spacing

__all__ = ["estimate_normals", "exterior_mask"]


def exterior_mask(occupied: np.ndarray) -> np.ndarray:
    """Voxels connected (6-neighbourhood) to the grid border without crossing ``occupied``.

    Parameters
    ----------
    occupied : (nx, ny, nz) bool ndarray
        Voxels on or near the surface; must form a closed shell.

    Returns
    -------
    (nx, ny, nz) bool ndarray
        True outside the shell.
    """
    labels, _ = ndimage.label(~occupied)
    border = np.concatenate(
        [
            labels[[0, -1]].ravel(),
            labels[:, [0, -1]].ravel(),
            labels[:, :, [0, -1]].ravel(),
        ]
    )
    outside = np.unique(border[border > 0])
    return np.isin(labels, outside)


def _outside_votes(xyz: np.ndarray, normals: np.ndarray, spacing: float) -> np.ndarray:
    """+1 where ``p + t n`` is outside and ``p − t n`` is not, −1 for the reverse, else 0.

    "Outside" is decided by flood-filling a voxelisation of the cloud from
    the grid border, so it holds for any closed shape, star-shaped or not.
    """
    vox = 1.5 * spacing
    dil = 2  # voxels of dilation to close gaps between samples
    lo = xyz.min(axis=0) - (dil + 6) * vox
    shape = np.ceil((xyz.max(axis=0) - lo) / vox).astype(int) + dil + 7
    idx = np.floor((xyz - lo) / vox).astype(int)
    occ = np.zeros(shape, dtype=bool)
    occ[idx[:, 0], idx[:, 1], idx[:, 2]] = True
    occ = ndimage.binary_dilation(
        occ, structure=ndimage.generate_binary_structure(3, 1), iterations=dil
    )
    ext = exterior_mask(occ)
    if ext.all() or not (~ext & ~occ).any():
        return np.zeros(len(xyz), dtype=int)  # shell not closed: no opinion
    t = (dil + 2.0) * vox

    def is_out(q: np.ndarray) -> np.ndarray:
        j = np.clip(np.floor((q - lo) / vox).astype(int), 0, shape - 1)
        return ext[j[:, 0], j[:, 1], j[:, 2]]

    plus, minus = is_out(xyz + t * normals), is_out(xyz - t * normals)
    return plus.astype(int) - minus.astype(int)


def estimate_normals(xyz: np.ndarray, *, k: int = 20, orient_k: int = 10) -> np.ndarray:
    """Unit normals pointing out of the closed surface the points sample.

    1. PCA normals of the ``k`` nearest neighbours (open3d ``estimate_normals``).
    2. Consistent orientation by propagation over a neighbour graph
       (open3d ``orient_normals_consistent_tangent_plane``).
    3. Global sign: majority vote of an inside/outside oracle — each normal
       is tested by stepping a few sample spacings along ±n and asking
       whether the step lands in the flood-filled exterior of a voxelised
       copy of the cloud. Falls back to the sign of ``n · (p − centroid)``
       (right for a star-shaped embryo) if the oracle is undecided.
    4. Local repair: normals that the oracle decisively contradicts (both
       steps unambiguous) are flipped individually, which fixes islands that
       the propagation in step 2 occasionally gets wrong.

    Parameters
    ----------
    xyz : (N, 3) float ndarray
        Points on a closed surface, µm.
    k : int
        Neighbours for the PCA normal.
    orient_k : int
        Neighbours for the orientation-propagation graph.

    Returns
    -------
    (N, 3) float ndarray
        Unit outward normals.
    """
    import open3d as o3d

    xyz = np.asarray(xyz, dtype=float)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(knn=k))
    pcd.orient_normals_consistent_tangent_plane(orient_k)
    n = np.asarray(pcd.normals).copy()
    n /= np.linalg.norm(n, axis=1, keepdims=True)

    votes = _outside_votes(xyz, n, median_spacing(xyz))
    s = votes.sum()
    if s == 0:
        s = np.sign(np.einsum("ij,ij->i", n, xyz - xyz.mean(axis=0))).sum()
    if s < 0:
        n, votes = -n, -votes
    n[votes < 0] *= -1.0
    return n
