"""The reconstruct chain in memory: points or a mesh → surface → sphere map → SH fit → pose.

Drives :mod:`spharm_mech.reconstruct` (surfacing, mesh repair),
:mod:`spharm_mech.parameterize` (sphere map) and :mod:`spharm_mech.fit` (SH fit,
alignment) in order, with one progress line and one timing per stage. Plain
functions over arrays; the file-in/file-out wrappers are
:mod:`spharm_mech.stages.reconstruct`. Defaults live once, in
:class:`~spharm_mech.fit.config.ReconstructConfig`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field

import numpy as np
from numpy.typing import NDArray

from spharm_mech.conventions import LENGTH_UNIT
from spharm_mech.errors import InputError
from spharm_mech.fit.config import ReconstructConfig
from spharm_mech.fit.fields import transfer_fields
from spharm_mech.fit.pipeline import align_shape, fit_mesh, outline_mesh
from spharm_mech.genes import find_field
from spharm_mech.io.points import PointCloud
from spharm_mech.surface.shape import SHShape

Progress = Callable[[str], None]


@dataclass
class ReconstructResult:
    """Output of :func:`shape_from_points` / :func:`shape_from_mesh`.

    Attributes
    ----------
    shape : SHShape
        The fitted shape (canonical pose if ``config.align``); its metadata
        holds the surfacing, parameterisation, fit and alignment reports.
    verts : (V, 3) float
        The parameterised mesh (surfaced or hole-filled input), input frame, µm.
    faces : (F, 3) int
    theta, phi : (V,) float
        Parameter angles of the vertices (before alignment's reparameterisation).
    transform : dict
        ``rotation`` (3, 3) and ``translation`` (3,): ``x_shape = R x_input + t``
        (identity if not aligned).
    timings : dict of str to float
        Wall time per stage, s.
    """

    shape: SHShape
    verts: NDArray[np.float64]
    faces: NDArray[np.int64]
    theta: NDArray[np.float64]
    phi: NDArray[np.float64]
    transform: dict
    timings: dict = field(default_factory=dict)

    def to_shape_frame(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Map ``(N, 3)`` input-frame points into the shape's frame."""
        return points @ self.transform["rotation"].T + self.transform["translation"]


def _distance_stats(d: NDArray[np.float64]) -> dict:
    return {
        "median_um": float(np.median(d)),
        "mean_um": float(d.mean()),
        "p95_um": float(np.percentile(d, 95)),
        "max_um": float(d.max()),
    }


def _finish(
    shape: SHShape,
    config: ReconstructConfig,
    timings: dict,
    say: Progress,
    *,
    points: NDArray[np.float64] | None,
    verts: NDArray[np.float64],
) -> tuple[SHShape, dict]:
    """Distances, SH-mesh checks and alignment, shared by both entry points."""
    from spharm_mech.reconstruct.mesh import check_genus0
    from spharm_mech.surface.registration import distances_to_mesh

    t = time.perf_counter()
    fine_v, fine_f = outline_mesh(shape, 5)
    report = shape.metadata["fit"]
    report["mesh_vertex_distance"] = _distance_stats(distances_to_mesh(verts, fine_v, fine_f)[0])
    if points is not None:
        report["point_distance"] = _distance_stats(distances_to_mesh(points, fine_v, fine_f)[0])
    # the SH surface is a sphere by construction; what can fail is a fold or self-intersection
    coarse_v, coarse_f = outline_mesh(shape, 4)
    rep = check_genus0(coarse_v, coarse_f, raise_on_fail=False, name="fitted SH surface")
    report["sh_surface_checks"] = {
        k: rep[k] for k in ("n_vertices", "n_faces", "euler", "checks", "ok") if k in rep
    }
    timings["fit_report"] = time.perf_counter() - t
    fit = shape.metadata["fit"]
    line = f"fit     {timings['fit']:6.2f} s  L={config.lmax}, RMS residual "
    line += f"{fit['residual_rms_um']:.2f} um at {fit['n_samples']} vertices"
    if points is not None:
        pd_ = fit["point_distance"]
        line += f"; points -> surface median {pd_['median_um']:.2f} um, p95 {pd_['p95_um']:.2f} um"
    say(line)
    transform = {"rotation": np.eye(3), "translation": np.zeros(3)}
    if config.align:
        t = time.perf_counter()
        metadata = dict(shape.metadata)
        shape, transform = align_shape(
            shape, ventral_field=config.ventral_field, anterior_field=config.anterior_field
        )
        shape.metadata = {**metadata, **shape.metadata}
        timings["align"] = time.perf_counter() - t
        say(
            f"align   {timings['align']:6.2f} s  ventral field {transform['ventral_field']}, "
            f"anterior field {transform['anterior_field']}"
        )
        shape.metadata["alignment"] = {
            k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in transform.items()
        }
    timings["total"] = float(sum(v for k, v in timings.items() if k != "total"))
    shape.metadata["timings_s"] = dict(timings)
    shape.metadata["config"] = asdict(config)
    shape.metadata.setdefault("units", {"length": LENGTH_UNIT})
    return shape, transform


def _check_alignment_fields(names: list[str], config: ReconstructConfig, source: str) -> None:
    """Fail before any work if an explicitly named alignment field is missing."""
    if not config.align:
        return
    for requested, role in ((config.ventral_field, "d-v"), (config.anterior_field, "a-p")):
        if requested not in (None, "auto"):
            find_field(requested, names, f"{source}: {role} axis")  # gene aliases allowed


def _quiet(_: str) -> None:
    pass


def _parameterize(
    verts: NDArray[np.float64],
    faces: NDArray[np.int64],
    config: ReconstructConfig,
    timings: dict,
    say: Progress,
    source: str = "surface",
):
    """Sphere map with its progress line; refuses a map with flipped triangles."""
    from spharm_mech.parameterize import parameterize_sphere
    from spharm_mech.parameterize.spherical import SphereMapError

    t = time.perf_counter()
    try:
        smap = parameterize_sphere(
            verts,
            faces,
            area_iterations=config.area_iterations,
            conformal_weight=config.conformal_weight,
        )
    except SphereMapError as exc:
        raise InputError(f"{source}: {exc}") from None
    timings["parameterize"] = time.perf_counter() - t
    q = smap.quality
    if q["flipped_triangles"] != 0:
        raise InputError(
            f"parameterisation has {q['flipped_triangles']} flipped triangles (must be 0)"
        )
    say(
        f"param   {timings['parameterize']:6.2f} s  flipped {q['flipped_triangles']}, "
        f"|log area ratio| p95 {q['area_log_ratio_abs_p95']:.3f}, "
        f"conformal distortion p95 {q['conformal_distortion_p95']:.2f}"
    )
    return smap


def shape_from_points(
    points: PointCloud,
    config: ReconstructConfig | None = None,
    *,
    progress: Progress | None = None,
) -> ReconstructResult:
    """Points (+ gene values) → surfaced mesh → sphere map → SH fit → canonical pose.

    Parameters
    ----------
    points : PointCloud
        Nuclei centres (µm) and optional per-point gene values.
    config : ReconstructConfig, optional
    progress : callable, optional
        Receives one line per finished stage (with its wall time).

    Returns
    -------
    ReconstructResult
        ``shape.metadata`` holds ``surface`` (method, parameters, mesh checks,
        timings), ``parameterization`` (quality), ``field_transfer``, ``fit``
        (residuals, point distances), ``alignment`` and ``timings_s``.
    """
    from spharm_mech.reconstruct import reconstruct_surface

    config = config or ReconstructConfig()
    say = progress or _quiet
    _check_alignment_fields(points.gene_names, config, points.source)
    timings: dict[str, float] = {}
    t = time.perf_counter()
    surf = reconstruct_surface(
        points,
        method=config.surface_method,
        spacing=config.spacing,
        target_triangles=config.target_triangles,
    )
    timings["surface"] = time.perf_counter() - t
    chk = surf.checks
    say(
        f"surface {timings['surface']:6.2f} s  {config.surface_method}, {len(points)} points -> "
        f"{len(surf.verts)} vertices, {len(surf.faces)} triangles, Euler {chk.get('euler')}, "
        f"area {chk.get('area', float('nan')):.6g} um^2, volume {chk.get('volume', 0):.6g} um^3"
    )
    smap = _parameterize(surf.verts, surf.faces, config, timings, say, points.source)

    t = time.perf_counter()
    vertex_fields, transfer = transfer_fields(
        points.xyz,
        points.genes,
        surf.verts,
        k=config.field_neighbours,
        sigma=config.field_sigma,
    )
    shape, _ = fit_mesh(
        surf.verts,
        surf.faces,
        smap.theta,
        smap.phi,
        lmax=config.lmax,
        smoothing=config.smoothing,
        fields=vertex_fields,
    )
    timings["fit"] = time.perf_counter() - t
    shape.metadata.update(
        {
            "provenance": {"stage": "from-points", "input": points.source, "n_points": len(points)},
            "surface": {
                "params": surf.params,
                "checks": surf.checks,
                "timings_s": surf.timings,
            },
            "parameterization": smap.quality,
            "field_transfer": transfer if points.genes else None,
        }
    )
    shape, transform = _finish(shape, config, timings, say, points=points.xyz, verts=surf.verts)
    return ReconstructResult(
        shape, surf.verts, surf.faces, smap.theta, smap.phi, transform, timings
    )


def prepare_mesh(
    verts: NDArray[np.float64],
    faces: NDArray[np.int64],
    *,
    max_hole_edges: int | None = 200,
    name: str = "mesh",
) -> tuple[NDArray[np.float64], NDArray[np.int64], dict]:
    """Merge, close holes, orient outward and check that a mesh is a genus-0 sphere.

    Thin wrapper of :func:`spharm_mech.reconstruct.mesh.repair_mesh`.

    Returns
    -------
    verts, faces
        Repaired, outward mesh.
    report : dict
        ``n_holes_closed``, ``n_boundary_edges_in`` and the genus-0 check report.

    Raises
    ------
    MeshCheckError
        (an :class:`InputError`) naming the failed check.
    """
    from spharm_mech.reconstruct.mesh import repair_mesh

    return repair_mesh(verts, faces, max_loop=max_hole_edges, name=name)


def _carry_vertex_fields(
    old_verts: NDArray[np.float64],
    fields: Mapping[str, NDArray[np.float64]],
    new_verts: NDArray[np.float64],
) -> tuple[dict[str, NDArray[np.float64]], dict | None]:
    """Per-vertex fields of the input mesh on the repaired mesh's vertices.

    Repair merges duplicates, drops unused vertices and adds hole-filling ones: each new
    vertex takes the value of the nearest input vertex (distance 0 for the kept ones).
    """
    if not fields:
        return {}, None
    from scipy.spatial import cKDTree

    dist, idx = cKDTree(old_verts).query(new_verts)
    moved = dist > 1e-9 * max(float(np.ptp(old_verts, axis=0).max()), 1e-300)
    carried = {k: np.asarray(v, float)[idx] for k, v in fields.items()}
    report = {
        "method": "nearest input vertex",
        "n_fields": len(carried),
        "n_new_vertices": int(moved.sum()),
        "max_distance_um": float(dist.max()),
    }
    return carried, report


def shape_from_mesh(
    verts: NDArray[np.float64],
    faces: NDArray[np.int64],
    config: ReconstructConfig | None = None,
    *,
    name: str = "mesh",
    progress: Progress | None = None,
    fields: Mapping[str, NDArray[np.float64]] | None = None,
) -> ReconstructResult:
    """Mesh → hole fill / genus-0 check → sphere map → SH fit → canonical pose.

    Parameters
    ----------
    verts : (V, 3) float
        Vertex positions, µm.
    faces : (F, 3) int
    config : ReconstructConfig, optional
    name : str
        Name used in error messages (e.g. the file).
    progress : callable, optional
    fields : mapping of str to (V,) float, optional
        Per-vertex scalar fields (e.g. PLY vertex properties): carried through the
        repair (:func:`_carry_vertex_fields`) and fitted like the gene fields of
        :func:`shape_from_points`.
    """
    from spharm_mech.io.units import extent_warning

    config = config or ReconstructConfig()
    say = progress or _quiet
    fields = dict(fields or {})
    _check_alignment_fields(list(fields), config, name)
    timings: dict[str, float] = {}
    warn = extent_warning(float(np.ptp(np.asarray(verts, float), axis=0).max()), name)
    if warn:
        say(f"warning: {warn}")
    t = time.perf_counter()
    input_verts = np.asarray(verts, float)
    verts, faces, prep = prepare_mesh(
        input_verts, np.asarray(faces), max_hole_edges=config.max_hole_edges, name=name
    )
    vertex_fields, transfer = _carry_vertex_fields(input_verts, fields, verts)
    timings["prepare"] = time.perf_counter() - t
    say(
        f"mesh    {timings['prepare']:6.2f} s  closed {prep['n_holes_closed']} holes "
        f"({prep['n_boundary_edges_in']} boundary edges), {len(verts)} vertices, {len(faces)} "
        f"triangles, Euler {prep['euler']}, area {prep['area']:.6g} um^2, "
        f"volume {prep['volume']:.6g} um^3"
    )
    smap = _parameterize(verts, faces, config, timings, say, name)
    t = time.perf_counter()
    shape, _ = fit_mesh(
        verts,
        faces,
        smap.theta,
        smap.phi,
        lmax=config.lmax,
        smoothing=config.smoothing,
        fields=vertex_fields or None,
    )
    timings["fit"] = time.perf_counter() - t
    shape.metadata.update(
        {
            "provenance": {"stage": "from-mesh", "input": name},
            "mesh": prep,
            "parameterization": smap.quality,
            "field_transfer": transfer,
            **({"warnings": [warn]} if warn else {}),
        }
    )
    shape, transform = _finish(shape, config, timings, say, points=None, verts=verts)
    return ReconstructResult(shape, verts, faces, smap.theta, smap.phi, transform, timings)


__all__ = [
    "Progress",
    "ReconstructConfig",
    "ReconstructResult",
    "prepare_mesh",
    "shape_from_mesh",
    "shape_from_points",
]
