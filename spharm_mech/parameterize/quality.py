"""Quality measures of a mesh → unit-sphere map, as JSON-ready plain numbers."""

from __future__ import annotations

import numpy as np

from spharm_mech.surface.mesh import FloatArray, IntArray, face_areas, signed_volumes, vertex_areas

from ._geometry import corner_angles, solid_angles


def _frame_coords(p0: FloatArray, p1: FloatArray, p2: FloatArray) -> FloatArray:
    """2-D coordinates of each triangle's edge vectors in its own plane.

    Returns
    -------
    (F, 2, 2) float
        Columns are ``p1 − p0`` and ``p2 − p0`` in an orthonormal in-plane
        frame whose first axis is along ``p1 − p0``.
    """
    e1, e2 = p1 - p0, p2 - p0
    l1 = np.linalg.norm(e1, axis=1)
    u = e1 / l1[:, None]
    n = np.cross(e1, e2)
    v = np.cross(n / np.linalg.norm(n, axis=1)[:, None], u)
    out = np.zeros((len(p0), 2, 2))
    out[:, 0, 0] = l1
    out[:, 0, 1] = np.einsum("ij,ij->i", e2, u)
    out[:, 1, 1] = np.einsum("ij,ij->i", e2, v)
    return out


def conformal_distortion(verts: FloatArray, faces: IntArray, sphere: FloatArray) -> FloatArray:
    """Per-triangle quasi-conformal distortion ``K = σ1/σ2 ≥ 1``.

    σ1 ≥ σ2 are the singular values of the affine map from each mesh triangle
    to the corresponding flat (chordal) triangle of the spherical image;
    K = 1 exactly for a similarity (angle preserving).

    Returns
    -------
    (F,) float
    """
    pm = _frame_coords(*(verts[faces[:, k]] for k in range(3)))
    ps = _frame_coords(*(sphere[faces[:, k]] for k in range(3)))
    jac = ps @ np.linalg.inv(pm)
    fro2 = (jac**2).sum(axis=(1, 2))
    det = np.abs(np.linalg.det(jac))
    s1sq = 0.5 * (fro2 + np.sqrt(np.maximum(fro2**2 - 4 * det**2, 0.0)))
    return s1sq / np.maximum(det, 1e-300)


def map_quality(verts: FloatArray, faces: IntArray, sphere_xyz: FloatArray) -> dict:
    """Distortion and validity statistics of a spherical parameterisation.

    Parameters
    ----------
    verts : (V, 3) float
        Mesh vertex positions (µm).
    faces : (F, 3) int
        Outward-oriented triangles.
    sphere_xyz : (V, 3) float
        Spherical image of each vertex (unit vectors).

    Returns
    -------
    dict
        Plain Python numbers (int counts, float statistics), JSON-ready:

        ``n_vertices``, ``n_faces``
        ``flipped_triangles``
            Triangles with ``det(a, b, c) ≤ 0`` on the sphere, i.e. whose
            orientation is not that of the outward-oriented mesh. Must be 0.
        ``covering_degree``
            Sum of signed geodesic-triangle solid angles / 4π. With no flips,
            1.0 means the map is a bijection (every point covered once).
        ``area_ratio_median``, ``area_ratio_p05``, ``area_ratio_p95``
            Ratio ``(Ω_t / 4π) / (A_t / A)`` of each triangle's share of the
            sphere (solid angle Ω_t) to its share of the mesh area.
        ``area_log_ratio_abs_median``, ``…_p95``, ``…_max``, ``…_mean``
            Statistics of ``|log ratio|`` (0 for an area-preserving map);
            the mean is weighted by mesh area.
        ``angle_log_ratio_abs_mean``, ``angle_log_ratio_abs_p95``
            ``|log(angle on sphere / angle on mesh)|`` over all corners, with
            the sphere angle taken on the flat chordal triangle.
        ``conformal_distortion_mean``, ``conformal_distortion_p95``
            Of ``K = σ1/σ2`` per triangle (1 = conformal).
        ``area_weighted_centroid_norm``
            ``|Σ m_i x_i / Σ m_i|`` with barycentric mesh vertex areas m_i:
            0 when the mesh's area is balanced over the sphere.
    """
    verts = np.asarray(verts, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    sphere = np.asarray(sphere_xyz, dtype=float)
    sphere = sphere / np.linalg.norm(sphere, axis=1, keepdims=True)
    det = signed_volumes(sphere, faces)
    omega = solid_angles(sphere, faces)
    area = face_areas(verts, faces)
    m = vertex_areas(verts, faces)
    m /= m.sum()

    share_mesh = area / area.sum()
    share_sphere = np.abs(omega) / (4.0 * np.pi)
    ratio = share_sphere / np.maximum(share_mesh, 1e-300)
    logr = np.abs(np.log(np.maximum(ratio, 1e-300)))

    ang_m = corner_angles(verts, faces)
    ang_s = corner_angles(sphere, faces)
    loga = np.abs(np.log(np.maximum(ang_s, 1e-300) / np.maximum(ang_m, 1e-300)))
    kdist = conformal_distortion(verts, faces, sphere)

    def q(x: FloatArray, pct: float) -> float:
        return float(np.percentile(x, pct))

    return {
        "n_vertices": int(len(verts)),
        "n_faces": int(len(faces)),
        "flipped_triangles": int(np.count_nonzero(det <= 0)),
        "covering_degree": float(omega.sum() / (4.0 * np.pi)),
        "area_ratio_median": q(ratio, 50),
        "area_ratio_p05": q(ratio, 5),
        "area_ratio_p95": q(ratio, 95),
        "area_log_ratio_abs_median": q(logr, 50),
        "area_log_ratio_abs_p95": q(logr, 95),
        "area_log_ratio_abs_max": float(logr.max()),
        "area_log_ratio_abs_mean": float(share_mesh @ logr),
        "angle_log_ratio_abs_mean": float(loga.mean()),
        "angle_log_ratio_abs_p95": q(loga.ravel(), 95),
        "conformal_distortion_mean": float(kdist.mean()),
        "conformal_distortion_p95": q(kdist, 95),
        "area_weighted_centroid_norm": float(np.linalg.norm(np.einsum("i,ij->j", m, sphere))),
    }
