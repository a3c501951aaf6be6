"""Points → clean, outward-oriented, genus-0 triangle mesh.

``method="rbf"`` (default): outward normals → partition-of-unity RBF implicit
function with Carr's on/off-surface constraints (:mod:`.rbf`) → scikit-image
marching cubes (Lewiner, no degenerate triangles) → open3d clean-up
(largest component, Taubin smoothing, quadric decimation) → tangential
relaxation toward equilateral triangles → genus-0 checks.

``method="poisson"``: the same, with open3d's screened Poisson reconstruction
in place of the RBF + marching cubes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from spharm_mech.errors import InputError
from spharm_mech.io.points import PointCloud
from spharm_mech.reconstruct.mesh import (
    MeshCheckError,
    check_genus0,
    clean_mesh,
    orient_outward,
    relax_tangential,
)
from spharm_mech.reconstruct.normals import estimate_normals
from spharm_mech.reconstruct.rbf import rbf_implicit_surface

__all__ = ["SurfaceResult", "reconstruct_surface", "surface_from_points", "poisson_mesh"]

METHODS = ("rbf", "poisson")


@dataclass
class SurfaceResult:
    """A reconstructed surface with its quality report.

    Attributes
    ----------
    verts : (V, 3) float ndarray
        Vertex positions, µm.
    faces : (F, 3) int ndarray
        Outward-oriented triangles.
    checks : dict
        :func:`~spharm_mech.reconstruct.mesh.check_genus0` report (empty if
        checks were skipped).
    timings : dict of str -> float
        Wall time per step, s.
    params : dict
        The parameters actually used (resolved defaults), for provenance.
    """

    verts: np.ndarray
    faces: np.ndarray
    checks: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    params: dict = field(default_factory=dict)


def _marching_cubes(values: np.ndarray, origin: np.ndarray, spacing: float):
    from skimage.measure import marching_cubes

    verts, faces, _, _ = marching_cubes(
        values, 0.0, spacing=(spacing,) * 3, method="lewiner", allow_degenerate=False
    )
    return verts + origin, faces.astype(np.int64)


def poisson_mesh(
    xyz: np.ndarray, normals: np.ndarray, *, spacing: float, scale: float = 1.1
) -> tuple[np.ndarray, np.ndarray]:
    """open3d screened Poisson reconstruction at an octree depth matching ``spacing``.

    Parameters
    ----------
    xyz : (N, 3) float ndarray
        Points, µm.
    normals : (N, 3) float ndarray
        Unit outward normals.
    spacing : float
        Desired finest cell size, µm; depth = ⌈log2(scale · extent / spacing)⌉.
    scale : float
        Ratio of the reconstruction cube to the bounding box.

    Returns
    -------
    verts : (V, 3) float ndarray
    faces : (F, 3) int ndarray
    """
    import open3d as o3d

    extent = float((xyz.max(axis=0) - xyz.min(axis=0)).max())
    depth = int(np.clip(np.ceil(np.log2(scale * extent / spacing)), 4, 11))
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(xyz))
    pcd.normals = o3d.utility.Vector3dVector(normals)
    mesh, _ = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(
        pcd, depth=depth, scale=scale, linear_fit=True
    )
    return np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.triangles, dtype=np.int64)


def _simplify(v, f, target_triangles, relax_iterations):
    """Decimate (if requested) and relax a cleaned dense mesh; returns outward (v, f)."""
    if target_triangles is not None and len(f) > target_triangles:
        v, f = clean_mesh(v, f, target_triangles=target_triangles, taubin_iterations=0)
    if relax_iterations > 0:
        v = relax_tangential(v, f, iterations=relax_iterations)
    return v, orient_outward(v, f)


def _not_closed(exc: MeshCheckError, xyz: np.ndarray, spacing: float, name: str) -> MeshCheckError:
    """The 'closed' failure of a surfaced cloud, said as what it is, with a spacing to try.

    The isosurface of an implicit function has no holes of its own: boundary edges
    mean the surface did not close at this grid step, typically because the cloud
    is only a few grid steps across somewhere (a needle, a thin sheet).
    """
    centred = xyz - xyz.mean(axis=0)
    axes = np.linalg.svd(centred, full_matrices=False)[2]
    thinnest = float(np.ptp(centred @ axes[-1]))  # extent along the shortest principal axis
    steps = thinnest / spacing
    if steps < 8:  # ~10 grid steps across the thinnest part
        hint = f"try --spacing {thinnest / 10:.2g}"
    else:  # fine enough already: the points are too sparse for the shape; bridge them
        hint = f"the points may be too sparse for so thin a shape; try --spacing {2 * spacing:.2g}"
    return MeshCheckError(
        f"{name}: could not close the surface at spacing {spacing:.3g} um "
        f"({exc.report.get('n_boundary_edges', 'some')} open edges; the cloud is "
        f"{thinnest:.3g} um across at its thinnest, {steps:.1f} grid steps): {hint} "
        "(workflow: reconstruct.spacing)",
        "closed",
        exc.report,
    )


def reconstruct_surface(
    points: PointCloud | np.ndarray,
    *,
    method: str = "rbf",
    spacing: float | None = None,
    target_triangles: int | None = 20000,
    normals: np.ndarray | None = None,
    taubin_iterations: int = 20,
    relax_iterations: int = 10,
    patch_size: int = 150,
    overlap: float = 2.0,
    smoothing: float = 0.0,
    offset: float | None = None,
    check: bool = True,
    self_intersection: bool = True,
) -> SurfaceResult:
    """Surface a point cloud into one closed genus-0 triangle mesh.

    Parameters
    ----------
    points : PointCloud or (N, 3) float ndarray
        Points on the surface (nuclei centres), µm.
    method : {"rbf", "poisson"}
        Partition-of-unity Carr RBF + marching cubes, or open3d screened Poisson.
    spacing : float, optional
        Grid step (RBF) / finest octree cell (Poisson), µm. Default: longest
        bounding-box side / 200 (≈ 2 µm for a 400 µm embryo).
    target_triangles : int or None
        Quadric-decimate to this many triangles (None: keep marching-cubes size).
    normals : (N, 3) float ndarray, optional
        Outward unit normals; estimated with :func:`estimate_normals` if None.
    taubin_iterations : int
        Taubin smoothing steps on the raw isosurface (removes the grid's
        staircase without shrinking).
    relax_iterations : int
        Tangential relaxation steps after decimation (triangle quality).
    patch_size, overlap, smoothing, offset
        RBF parameters, see :func:`~spharm_mech.reconstruct.rbf.rbf_implicit_surface`.
    check : bool
        Run :func:`~spharm_mech.reconstruct.mesh.check_genus0` and raise
        :class:`~spharm_mech.reconstruct.mesh.MeshCheckError` (naming the
        failed check) on failure. If the decimated/relaxed mesh fails, it is
        rebuilt once without relaxation and then without decimation; the
        variant used is recorded in ``params["fallback"]`` (None normally).
    self_intersection : bool
        Include the (slowest) self-intersection test in the checks.

    Returns
    -------
    SurfaceResult
    """
    if method not in METHODS:
        raise InputError(f"unknown surfacing method {method!r}; choose one of {METHODS}")
    xyz = points.xyz if isinstance(points, PointCloud) else np.asarray(points, dtype=float)
    name = points.source if isinstance(points, PointCloud) else "points"
    if spacing is None:
        spacing = float((xyz.max(axis=0) - xyz.min(axis=0)).max()) / 200.0
    timings: dict[str, float] = {}
    t0 = time.perf_counter()

    def lap(key: str) -> None:
        nonlocal t0
        t = time.perf_counter()
        timings[key] = t - t0
        t0 = t

    if normals is None:
        normals = estimate_normals(xyz)
        lap("normals")
    if method == "rbf":
        grid = rbf_implicit_surface(
            xyz,
            normals,
            spacing=spacing,
            offset=offset,
            patch_size=patch_size,
            overlap=overlap,
            smoothing=smoothing,
        )
        lap("implicit")
        v, f = _marching_cubes(grid.values, grid.origin, grid.spacing)
        lap("isosurface")
    else:
        v, f = poisson_mesh(xyz, normals, spacing=spacing)
        lap("poisson")
    # Smooth the dense isosurface first (grid staircase), then decimate.
    v_dense, f_dense = clean_mesh(v, f, taubin_iterations=taubin_iterations)
    v, f = _simplify(v_dense, f_dense, target_triangles, relax_iterations)
    lap("clean")
    checks, fallback = {}, None
    if check:
        try:
            checks = check_genus0(v, f, self_intersection=self_intersection, name=name)
        except MeshCheckError as exc:
            # Decimation/relaxation can (rarely) fold a triangle; the dense
            # isosurface itself is manifold by construction. Retry once without
            # relaxation, then fall back to the dense mesh, and record it.
            for fb, (tt, ri) in (("no_relax", (target_triangles, 0)), ("dense", (None, 0))):
                v, f = _simplify(v_dense, f_dense, tt, ri)
                try:
                    checks = check_genus0(v, f, self_intersection=self_intersection, name=name)
                    fallback = f"{fb} (after '{exc.check}' failed)"
                    break
                except MeshCheckError:
                    continue
            else:
                if exc.check == "closed":
                    raise _not_closed(exc, xyz, spacing, name) from None
                raise exc from None
        lap("check")
    timings["total"] = float(sum(timings.values()))
    params = {
        "method": method,
        "spacing": float(spacing),
        "target_triangles": target_triangles,
        "taubin_iterations": taubin_iterations,
        "relax_iterations": relax_iterations,
        "fallback": fallback,
    }
    if method == "rbf":
        params.update(
            patch_size=patch_size,
            overlap=overlap,
            smoothing=smoothing,
            offset=float(grid.model.offset) if grid.model else offset,
            grid_shape=list(grid.values.shape),
            n_evaluated=int(grid.band.sum()),
            n_patches=len(grid.model.patches) if grid.model else 0,
        )
    return SurfaceResult(verts=v, faces=f, checks=checks, timings=timings, params=params)


def surface_from_points(
    points: PointCloud | np.ndarray,
    *,
    method: str = "rbf",
    spacing: float | None = None,
    target_triangles: int | None = 20000,
    **kwargs,
) -> tuple[np.ndarray, np.ndarray]:
    """Points → checked genus-0 mesh ``(verts (V, 3) µm, faces (F, 3))``.

    Thin wrapper of :func:`reconstruct_surface` (same parameters) that
    returns only the arrays.
    """
    res = reconstruct_surface(
        points, method=method, spacing=spacing, target_triangles=target_triangles, **kwargs
    )
    return res.verts, res.faces
