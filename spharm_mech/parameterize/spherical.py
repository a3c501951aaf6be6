"""Bijective, low-area-distortion map of a closed genus-0 mesh onto the unit sphere.

Why this pipeline
    The least-squares SH fit samples the surface at the vertices' (θ, φ); it
    is well conditioned when those samples are spread over the sphere like
    the surface area is spread over the mesh, i.e. when the map is close to
    area preserving (Brechbühler et al. 1995; Khairy & Howard 2008). Area
    preservation alone is a non-convex problem with many local traps, so we
    start from the map that is cheapest to get *and* guaranteed bijective:

    1. :func:`~spharm_mech.parameterize.conformal.conformal_map` — a linear
       spherical conformal map (puncture + cotangent harmonic map to a
       triangle + inverse stereographic projection + a second solve that
       repairs the puncture region). Two sparse LU solves, no iteration, and
       fold-over free (a Tutte embedding) for any mesh because the weights are
       clamped positive. Chosen over conformalised mean-curvature flow
       because cMCF needs tens of solves and can pinch on thin necks.
    2. :func:`~spharm_mech.parameterize.mobius.mobius_normalize` — the boost
       that puts the mesh-area-weighted centroid at the origin: the best
       conformal starting point for area correction (removes the gross
       crowding at the ends of elongated shapes).
    3. :func:`~spharm_mech.parameterize.area.relax_area` — Riemannian L-BFGS
       on the authalic energy ``Σ w_t log²(solid-angle share / mesh share)``
       plus a small conformal regulariser, with a Sobolev (Laplacian)
       preconditioner and, for strongly distorted starts, continuation over
       the target shares; every trial step is checked for flipped triangles
       and covering degree and halved (backtracking) until valid, so the
       result stays bijective. A gradient method rather than an iterative
       area-weighted Laplacian or a density-equalising flow because it
       minimises a stated objective, converges in tens of iterations with
       the preconditioner, and makes the no-flip guarantee a simple check.

Conventions
    ``theta = arccos(z)`` ∈ [0, π] (polar angle from +z) and
    ``phi = atan2(y, x)`` ∈ [−π, π) of the unit vector, as in
    :mod:`spharm_mech.conventions`. The map keeps the mesh's outward
    orientation: every triangle is counter-clockwise seen from outside the
    sphere, i.e. ``det(a, b, c) > 0``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from spharm_mech.errors import InputError
from spharm_mech.surface.mesh import FloatArray, IntArray, signed_volumes, vertex_areas

from ._geometry import check_closed_genus0
from .area import relax_area
from .conformal import conformal_map
from .mobius import mobius_normalize
from .quality import map_quality


class SphereMapError(InputError, RuntimeError):
    """No fold-over-free starting map: a mesh too elongated for the conformal start.

    A RuntimeError as before, and an :class:`InputError` because the input's shape
    is the cause, so command-line faces print it as one line.
    """


@dataclass(frozen=True)
class SphericalMap:
    """A mesh's map onto the unit sphere.

    Attributes
    ----------
    sphere_xyz : (V, 3) float
        Unit vector of each mesh vertex.
    theta : (V,) float
        Polar angle ``arccos(z)`` in [0, π] (rad).
    phi : (V,) float
        Azimuth ``atan2(y, x)`` in [−π, π) (rad).
    quality : dict
        :func:`~spharm_mech.parameterize.quality.map_quality` of the final map
        plus provenance (stage diagnostics and wall times); plain JSON types.
    """

    sphere_xyz: FloatArray
    theta: FloatArray
    phi: FloatArray
    quality: dict = field(default_factory=dict)


def sphere_angles(sphere_xyz: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(θ, φ) of unit vectors: ``θ = arccos z`` ∈ [0, π], ``φ = atan2(y, x)`` ∈ [−π, π).

    Parameters
    ----------
    sphere_xyz : (N, 3) float

    Returns
    -------
    theta, phi : (N,) float
    """
    x, y, z = np.asarray(sphere_xyz, dtype=float).T
    theta = np.arccos(np.clip(z, -1.0, 1.0))
    phi = np.arctan2(y, x)
    phi = np.where(phi >= np.pi, phi - 2.0 * np.pi, phi)  # atan2 can return +π
    return theta, phi


def parameterize_sphere(
    verts: FloatArray,
    faces: IntArray,
    *,
    area_iterations: int = 300,
    conformal_weight: float = 0.02,
    area_tol: float = 1e-4,
    check_input: bool = True,
) -> SphericalMap:
    """Map a closed, outward-oriented genus-0 triangle mesh bijectively onto the unit sphere.

    Parameters
    ----------
    verts : (V, 3) float
        Vertex positions (µm; the result does not depend on the unit).
    faces : (F, 3) int
        Triangles, counter-clockwise seen from outside.
    area_iterations : int
        Maximum L-BFGS iterations of the area relaxation; 0 returns the
        Möbius-normalised conformal map.
    conformal_weight : float
        Weight of the conformal regulariser in the relaxation. 0 gives the
        most nearly area-preserving map but lets triangles shear freely;
        the default 0.02 costs ~1 % area error (95th percentile of
        ``|log ratio|`` ≈ 0.01 on a 2.5:1 ellipsoid) and keeps the local
        anisotropy near the unavoidable minimum.
    area_tol : float
        Relaxation stops when the energy falls by less than this fraction over
        10 iterations.
    check_input : bool
        Verify that the mesh is closed, manifold, consistently and outwardly
        oriented, connected and of Euler characteristic 2.

    Returns
    -------
    SphericalMap

    Raises
    ------
    ValueError
        If the mesh fails a check (message says which).
    SphereMapError
        If no fold-over-free starting map can be built: on very elongated meshes
        (~15:1 and beyond) the conformal map crowds the ends into a few
        float-precision rounding errors.
    """
    t0 = time.perf_counter()
    verts = np.asarray(verts, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    if check_input:
        check_closed_genus0(verts, faces)

    sphere, info = conformal_map(verts, faces)
    weights_used = "cotangent"
    if np.any(signed_volumes(sphere, faces) <= 0):
        # Strongly non-Delaunay meshes: a uniform-weight Tutte map is still valid.
        sphere, info = conformal_map(verts, faces, weights="uniform")
        weights_used = "uniform"
        if np.any(signed_volumes(sphere, faces) <= 0):
            c = verts - verts.mean(axis=0)
            ext = np.ptp(c @ np.linalg.svd(c, full_matrices=False)[2].T, axis=0)
            raise SphereMapError(
                "could not map the surface onto the sphere without fold-overs: the conformal "
                f"start fails on very elongated shapes (principal extents "
                f"{' x '.join(f'{e:.3g}' for e in ext)} um, {ext[0] / ext[-1]:.0f}:1)"
            )
    t1 = time.perf_counter()

    balanced, n_mobius = mobius_normalize(sphere, vertex_areas(verts, faces))
    # A boost keeps geodesic triangles positive; a huge chordal triangle could
    # still change sign, so keep the unbalanced map in that (unseen) case.
    mobius_applied = bool(np.all(signed_volumes(balanced, faces) > 0))
    if mobius_applied:
        sphere = balanced
    initial = map_quality(verts, faces, sphere)
    t2 = time.perf_counter()

    sphere, relax = relax_area(
        verts,
        faces,
        sphere,
        iterations=area_iterations,
        conformal_weight=conformal_weight,
        tol=area_tol,
    )
    t3 = time.perf_counter()

    quality = map_quality(verts, faces, sphere)
    quality.update(
        {
            "method": "linear conformal + Möbius + area relaxation (L-BFGS)",
            "conformal_weights": weights_used,
            "conformal_pole_fix": bool(info.pole_fix_applied),
            "mobius_applied": mobius_applied,
            "mobius_iterations": int(n_mobius),
            "initial_area_log_ratio_abs_p95": initial["area_log_ratio_abs_p95"],
            "initial_conformal_distortion_p95": initial["conformal_distortion_p95"],
            "relax_iterations": int(relax.iterations),
            "relax_stages": int(relax.stages),
            "relax_stop_reason": relax.stop_reason,
            "relax_conformal_weight": float(conformal_weight),
            "relax_rejected_steps": int(relax.rejected_for_flips),
            "time_conformal_s": float(t1 - t0),
            "time_mobius_s": float(t2 - t1),
            "time_relax_s": float(t3 - t2),
            "time_total_s": float(time.perf_counter() - t0),
        }
    )
    theta, phi = sphere_angles(sphere)
    return SphericalMap(sphere_xyz=sphere, theta=theta, phi=phi, quality=quality)
