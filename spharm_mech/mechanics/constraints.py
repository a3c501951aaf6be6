"""Hard constraints of the shell: vitelline membrane and self-intersection checks."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from spharm_mech.surface.shape import SHShape


class VitellineMembrane:
    """The rigid membrane: the undeformed outline offset outward by ``gap`` along its normals.

    Represented as a fine triangle mesh (icosphere ``level`` in parameter space)
    in an open3d raycasting scene for exact signed distances (positive outside).

    Parameters
    ----------
    reference : SHShape
        The undeformed outline (µm).
    gap : float
        Outward offset (µm). The original used h/2 + 5 µm (Supplementary Note 10).
    level : int
        Icosphere level of the membrane mesh (6 → 81,920 triangles; facet
        sagitta ≪ 0.01 µm on an embryo).
    """

    def __init__(self, reference: SHShape, gap: float, *, level: int = 6) -> None:
        import open3d as o3d

        if gap < 0:
            raise ValueError(f"membrane gap must be >= 0 µm, got {gap}")
        outline = SHShape(reference.coeffs)  # geometry only: fields are not needed here
        tri = outline.triangulate(level)
        normals = outline.local_geometry_at(tri.theta, tri.phi)["normal"]
        self.gap = float(gap)
        self.verts = tri.verts + gap * normals
        self.faces = tri.faces
        self._scene = o3d.t.geometry.RaycastingScene()
        self._scene.add_triangles(
            o3d.core.Tensor(self.verts.astype(np.float32)),
            o3d.core.Tensor(self.faces.astype(np.uint32)),
        )
        v = self.verts[self.faces]
        e1, e2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
        n = np.cross(e1, e2)
        self._face_normals = n / np.linalg.norm(n, axis=1, keepdims=True)
        # in-plane dual vectors: barycentrics of the projection of p are (p − v0)·dual
        g11, g12, g22 = (e1 * e1).sum(1), (e1 * e2).sum(1), (e2 * e2).sum(1)
        det = (g11 * g22 - g12 * g12)[:, None]
        self._duals = (
            (g22[:, None] * e1 - g12[:, None] * e2) / det,
            (g11[:, None] * e2 - g12[:, None] * e1) / det,
        )

    def tracker(self, n_points: int) -> MembraneTracker:
        """A closest-facet cache for a fixed set of ``n_points`` query slots (see the class)."""
        return MembraneTracker(self, n_points)

    def signed_distance(
        self, points: NDArray[np.float64], *, smooth: bool = False
    ) -> tuple[NDArray, NDArray]:
        """Signed distance (µm, > 0 outside the membrane) and outward normal of the closest facet.

        Parameters
        ----------
        points : (N, 3) float
        smooth : bool
            Return the distance to the closest facet's plane, in float64: smooth within a
            facet and free of the float32 rounding of open3d's closest points (~1e-5 µm),
            which made the optimiser's line searches fail near contact. It never exceeds the
            Euclidean distance, so checks use ``smooth=False``.

        Returns
        -------
        distance : (N,) float
        normal : (N, 3) float
        """
        import open3d as o3d

        points = np.asarray(points, dtype=float)
        query = o3d.core.Tensor(np.ascontiguousarray(points, dtype=np.float32))
        closest = self._scene.compute_closest_points(query)
        tri = closest["primitive_ids"].numpy()
        normal = self._face_normals[tri]
        if smooth:
            to_plane = points - self.verts[self.faces[tri, 0]]
            return np.einsum("ij,ij->i", to_plane, normal), normal
        offset = points - closest["points"].numpy().astype(float)
        distance = np.linalg.norm(offset, axis=1) * np.sign(np.einsum("ij,ij->i", offset, normal))
        return distance, normal


class MembraneTracker:
    """Smooth signed distances to the membrane for points that move a little per call.

    Remembers the closest facet of every query slot (e.g. the grid points of the optimiser's
    penalty) and keeps it while the point projects inside that facet, so the BVH query of
    open3d runs only for points that left their facet: near contact the optimiser moves the
    shell by fractions of a µm per evaluation, and querying ~10⁵ points every time was
    ~0.3 s per evaluation. Distances are to the facet plane in float64 (``smooth=True`` of
    :meth:`VitellineMembrane.signed_distance`).

    Parameters
    ----------
    membrane : VitellineMembrane
    n_points : int
        Number of query slots.
    """

    #: Barycentric slack: a point projecting this far outside its facet keeps it.
    SLACK = 1e-9

    def __init__(self, membrane: VitellineMembrane, n_points: int) -> None:
        self.membrane = membrane
        self.facet = np.full(n_points, -1, dtype=np.int64)
        self.queries = 0  # points sent to open3d, for diagnostics

    def signed_distance(
        self, points: NDArray[np.float64], slots: NDArray[np.int64]
    ) -> tuple[NDArray, NDArray]:
        """Signed plane distance (µm, > 0 outside) and facet normal of ``points`` (N, 3).

        ``slots`` (N,) are the points' slot indices.
        """
        m = self.membrane
        points = np.asarray(points, dtype=float)
        facet = self.facet[slots]
        known = facet >= 0
        stale = ~known
        if known.any():
            f = facet[known]
            w = points[known] - m.verts[m.faces[f, 0]]
            u = np.einsum("ij,ij->i", w, m._duals[0][f])
            v = np.einsum("ij,ij->i", w, m._duals[1][f])
            outside = (u < -self.SLACK) | (v < -self.SLACK) | (u + v > 1.0 + self.SLACK)
            stale[np.flatnonzero(known)[outside]] = True
        if stale.any():
            import open3d as o3d

            query = o3d.core.Tensor(np.ascontiguousarray(points[stale], dtype=np.float32))
            found = m._scene.compute_closest_points(query)["primitive_ids"].numpy()
            facet[stale] = found
            self.facet[slots[stale]] = found
            self.queries += int(stale.sum())
        normal = m._face_normals[facet]
        distance = np.einsum("ij,ij->i", points - m.verts[m.faces[facet, 0]], normal)
        return distance, normal


def self_intersects(verts: NDArray[np.float64], faces: NDArray[np.int64]) -> bool:
    """Exact triangle–triangle self-intersection test of a closed mesh (open3d)."""
    import open3d as o3d

    mesh = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(np.asarray(verts, float)),
        o3d.utility.Vector3iVector(np.asarray(faces, np.int32)),
    )
    return bool(mesh.is_self_intersecting())
