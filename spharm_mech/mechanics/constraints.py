"""Hard constraints of the shell: vitelline membrane and self-intersection checks."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from spharm_mech.surface.intersection import self_intersecting_triangles
from spharm_mech.surface.shape import SHShape

__all__ = ["VitellineMembrane", "self_intersecting_triangles"]


class VitellineMembrane:
    """The rigid membrane: the undeformed outline offset outward by ``gap`` along its normals.

    Represented twice: a tabulated smooth signed distance (:attr:`distance`, a
    :class:`~spharm_mech.mechanics.contact.MembraneDistance`, what the optimiser queries)
    and a fine triangle mesh (icosphere ``level`` in parameter space) in an open3d
    raycasting scene for the independent end-of-step check (positive outside).

    Parameters
    ----------
    reference : SHShape
        The undeformed outline (µm).
    gap : float
        Outward offset (µm). The original used h/2 + 5 µm (Supplementary Note 10).
    level : int
        Icosphere level of the membrane mesh (6 → 81,920 triangles; facet
        sagitta ≪ 0.01 µm on an embryo).
    spacing : float
        Node spacing of the tabulated distance (µm).
    """

    def __init__(
        self, reference: SHShape, gap: float, *, level: int = 6, spacing: float = 2.5
    ) -> None:
        import open3d as o3d

        from spharm_mech.mechanics.contact import MembraneDistance

        if gap < 0:
            raise ValueError(f"membrane gap must be >= 0 µm, got {gap}")
        outline = SHShape(reference.coeffs)  # geometry only: fields are not needed here
        tri = outline.triangulate(level, normals=True)
        self.gap = float(gap)
        self.verts = tri.verts + gap * tri.normals
        self.faces = tri.faces
        self._scene = o3d.t.geometry.RaycastingScene()
        self._scene.add_triangles(
            o3d.core.Tensor(self.verts.astype(np.float32)),
            o3d.core.Tensor(self.faces.astype(np.uint32)),
        )
        v = self.verts[self.faces]
        n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        self._face_normals = n / np.linalg.norm(n, axis=1, keepdims=True)
        #: the optimiser's distance: exact to ~1e-5 µm, C² smooth, with its gradient
        self.distance = MembraneDistance(
            outline.coeffs,
            self.gap,
            spacing=spacing,
            level=level,
            fallback=lambda points: self.signed_distance(points, smooth=True),
        )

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
