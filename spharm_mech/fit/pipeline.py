"""Fit a parameterised mesh and its fields with SH, then align: the *fit* stage's core.

The whole chain (points or a mesh → surface → sphere map → this fit → canonical
pose) is driven by :mod:`spharm_mech.stages.chain`; file handling lives in
:mod:`spharm_mech.stages.reconstruct`. Defaults live once, in
:class:`~spharm_mech.fit.config.ReconstructConfig`.

Fit (Supplementary Note 5)
    x, y, z of the mesh vertices are fitted by weighted least squares at the
    vertices' parameter angles (θ, φ), rows weighted by the one-third-triangle
    vertex area so that denser mesh regions do not dominate
    (:mod:`spharm_mech.fit.lsq`). Gene fields are first carried from the
    points to the vertices (:mod:`spharm_mech.fit.fields`) and then fitted
    with the same design matrix and factorisation.
Align
    :func:`spharm_mech.surface.align.canonical_alignment`, oriented by a
    ventral gene (sna, else twi) and an anterior gene (Dfd) when present.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from spharm_mech.errors import InputError
from spharm_mech.fit.config import ANTERIOR_GENES, VENTRAL_GENES
from spharm_mech.fit.design import design_matrix_t, order_major_permutation
from spharm_mech.fit.lsq import (
    DEFAULT_SMOOTHING,
    fitted_values,
    normal_equations,
    solve_normal_equations,
)
from spharm_mech.genes import find_field
from spharm_mech.surface.mesh import vertex_areas
from spharm_mech.surface.shape import SHShape


def fit_mesh(
    verts: NDArray[np.float64],
    faces: NDArray[np.int64],
    theta: NDArray[np.float64],
    phi: NDArray[np.float64],
    *,
    lmax: int = 36,
    smoothing: float = DEFAULT_SMOOTHING,
    fields: Mapping[str, NDArray[np.float64]] | None = None,
) -> tuple[SHShape, dict]:
    """Area-weighted least-squares SH fit of a parameterised mesh and its vertex fields.

    Parameters
    ----------
    verts : (V, 3) float
        Vertex positions, µm.
    faces : (F, 3) int
    theta, phi : (V,) float
        Parameter angles of each vertex (radians).
    lmax : int
    smoothing : float
        Tikhonov weight λ (:mod:`spharm_mech.fit.lsq`).
    fields : mapping of str to (V,) float, optional
        Per-vertex scalar fields fitted with the same design matrix.

    Returns
    -------
    shape : SHShape
        Coefficients of x, y, z (µm) and the fields; metadata ``fit``.
    report : dict
        ``lmax``, ``smoothing``, ``n_samples``, ``weighting``,
        ``residual_rms_um`` (area-weighted RMS of |S(θ,φ) − v| at the vertices),
        ``residual_max_um``, ``field_residual_rms`` per field.
    """
    verts = np.asarray(verts, dtype=float)
    fields = dict(fields or {})
    if (lmax + 1) ** 2 > len(verts):
        raise InputError(
            f"lmax={lmax} needs more than {(lmax + 1) ** 2} samples; the mesh has {len(verts)} "
            "vertices (lower --lmax or refine the mesh)"
        )
    values = np.column_stack([verts, *fields.values()]) if fields else verts
    weights = vertex_areas(verts, np.asarray(faces))
    if np.any(weights <= 0):
        raise InputError("mesh has vertices without area (unreferenced or degenerate)")
    eq = normal_equations(lmax, theta, phi, values, weights, keep_design=True)
    coeffs, rms = solve_normal_equations(eq, smoothing=smoothing)
    names = list(fields)
    shape = SHShape(coeffs[:, :3], {n: coeffs[:, 3 + i] for i, n in enumerate(names)})
    residual = np.linalg.norm(fitted_values(eq, coeffs[:, :3]) - verts, axis=1)
    del eq  # release the design matrix before the caller continues
    report = {
        "lmax": int(lmax),
        "smoothing": float(smoothing),
        "penalty": "smoothing * sum_LK [L(L+1)]^2 c_LK^2 (Tikhonov on the surface Laplacian)",
        "n_samples": int(len(verts)),
        "weighting": "one-third-triangle vertex area",
        "solver": "normal equations, Jacobi-preconditioned CG",
        "residual_rms_um": float(np.sqrt(weights @ residual**2 / weights.sum())),
        "residual_max_um": float(residual.max()),
        "residual_p95_um": float(np.percentile(residual, 95)),
        "field_residual_rms": {n: float(rms[3 + i]) for i, n in enumerate(names)},
    }
    shape.metadata["fit"] = report
    return shape, report


def resolve_field(
    names: list[str], requested: str | None, candidates: tuple[str, ...], role: str
) -> str | None:
    """Pick the alignment field: an explicit name (must exist), "auto", or None.

    "auto" takes the first candidate present, matched exactly, else
    case-insensitively, else ignoring a cohort suffix (``sna__6``). Returns
    the field name or None.
    """
    if requested is None:
        return None
    if requested != "auto":
        return find_field(requested, names, f"{role} axis")  # sna finds sna__6
    rules = (
        lambda n, c: n == c,
        lambda n, c: n.lower() == c.lower(),
        lambda n, c: n.split("__")[0].lower() == c.lower(),
    )
    for cand in candidates:  # candidate order first: sna in any spelling before twi
        for match in rules:
            hits = [n for n in names if match(n, cand)]
            if hits:
                return hits[0]
    return None


def rotate_fields(
    fields: Mapping[str, NDArray[np.float64]], rotation: NDArray[np.float64], lmax: int
) -> dict[str, NDArray[np.float64]]:
    """Reparameterise scalar fields: new value at u′ = old value at ``rotation @ u′``.

    The same exact resample-and-project as
    :func:`spharm_mech.surface.align.rotate_parameters` (a rotation keeps each
    degree's subspace), but the resampling uses one dense design matrix for
    all fields at once: ~20× faster for the 84 BDTNP genes.
    """
    from spharm_mech.sh.transform import SHGrid
    from spharm_mech.surface.triangulate import angles_to_unit_vectors, unit_vectors_to_angles

    names = list(fields)
    if not names:
        return {}
    grid = SHGrid(lmax, n_theta=lmax + 1, n_phi=2 * lmax + 2)
    theta, phi = grid.mesh()
    u_new = angles_to_unit_vectors(theta.ravel(), phi.ravel())
    t_old, p_old = unit_vectors_to_angles(u_new @ np.asarray(rotation).T)
    stacked = np.column_stack([fields[n] for n in names])
    values = design_matrix_t(lmax, t_old, p_old).T @ stacked[order_major_permutation(lmax)]
    coeffs = grid.analyze(values.reshape(grid.n_theta, grid.n_phi, -1))
    return {n: coeffs[:, i] for i, n in enumerate(names)}


def align_shape(
    shape: SHShape, *, ventral_field: str | None = "auto", anterior_field: str | None = "auto"
) -> tuple[SHShape, dict]:
    """Canonical pose with field-based orientation; returns (shape, transform).

    ``transform`` maps the input frame to the canonical one
    (``x′ = rotation @ x + translation``), holds the ``parameter_rotation``
    and names the fields used. Only the outline and the orienting fields go
    through :func:`~spharm_mech.surface.align.canonical_alignment`; the other
    fields get the same parameter rotation via :func:`rotate_fields` (object
    motions do not change scalar fields).
    """
    from spharm_mech.surface.align import canonical_alignment

    ventral = resolve_field(shape.field_names, ventral_field, VENTRAL_GENES, "dorsal-ventral")
    anterior = resolve_field(
        shape.field_names, anterior_field, ANTERIOR_GENES, "anterior-posterior"
    )
    used = [n for n in dict.fromkeys((ventral, anterior)) if n is not None]
    light = SHShape(shape.coeffs, {n: shape.fields[n] for n in used}, dict(shape.metadata))
    aligned, transform = canonical_alignment(light, ventral_field=ventral, anterior_field=anterior)
    fields = rotate_fields(shape.fields, transform["parameter_rotation"], shape.lmax)
    aligned = SHShape(aligned.coeffs, fields, aligned.metadata)
    transform = dict(transform)
    transform["ventral_field"] = ventral
    transform["anterior_field"] = anterior
    return aligned, transform


def outline_mesh(shape: SHShape, level: int = 5) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Outward triangulation ``(verts, faces)`` of a shape's outline (fields skipped)."""
    tri = SHShape(shape.coeffs).triangulate(level)
    return tri.verts, tri.faces


__all__ = [
    "ANTERIOR_GENES",
    "VENTRAL_GENES",
    "align_shape",
    "fit_mesh",
    "outline_mesh",
    "resolve_field",
    "rotate_fields",
]
