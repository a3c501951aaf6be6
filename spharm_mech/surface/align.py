"""Canonical pose, sagittal mirror symmetry and the reduced embryo outlines.

Canonical alignment follows Brechbühler et al. (1995): from the L = 1
coefficients (the "first-order ellipsoid") find an object-space rotation that
puts the ellipsoid's principal axes on the frame axes and a parameter-space
rotation that makes its parameterisation axis-aligned. The canonical frame is
that of :mod:`spharm_mech.conventions` (x a-p, y l-r, z d-v; L = 1 part
``x = a u_z, y = b u_y, z = c u_x``, a, b, c > 0).

L = 1 alone cannot tell anterior from posterior or ventral from dorsal (an
ellipsoid is symmetric), nor reliably d-v from l-r on a nearly round
cross-section. Signs are therefore set by a shape-intrinsic rule (third
moments) and can be overridden by fields: ``ventral_field`` (e.g. sna, twi)
fixes which minor axis is d-v and that it points dorsally (+z);
``anterior_field`` (e.g. Dfd) fixes that anterior is −x (the BDTNP atlas
convention). The object transform is always a proper rotation: the embryo is
never mirrored.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from spharm_mech.conventions import CANONICAL_AXES, CANONICAL_PARAMETER_AXIS, coefficient_index
from spharm_mech.sh.basis import degree_order
from spharm_mech.sh.transform import SHGrid, evaluate
from spharm_mech.surface.shape import SHShape
from spharm_mech.surface.triangulate import angles_to_unit_vectors, unit_vectors_to_angles

_SQRT3 = np.sqrt(3.0)
_AXIS = {"x": 0, "y": 1, "z": 2}


def first_order_matrix(coeffs: NDArray[np.float64]) -> NDArray[np.float64]:
    """The L = 1 part as a matrix: ``S₁(u) = M u`` for parameter unit vectors u.

    Parameters
    ----------
    coeffs : (ncoef, 3) float

    Returns
    -------
    (3, 3) float
        Column j multiplies ``u_j`` (u_x ↔ y_11, u_y ↔ y_1,−1, u_z ↔ y_10).
    """
    cols = [coefficient_index(1, 1), coefficient_index(1, -1), coefficient_index(1, 0)]
    return _SQRT3 * coeffs[cols].T


def rotate_parameters(shape: SHShape, rotation: NDArray[np.float64]) -> SHShape:
    """Reparameterise: the new series at u′ equals the old one at ``rotation @ u′``.

    Rotations (and reflections) of the parameter sphere keep each degree's
    subspace, so resampling the old series on an exact grid and projecting
    back is exact to rounding.

    Parameters
    ----------
    shape : SHShape
    rotation : (3, 3) float
        Orthogonal matrix acting on parameter unit vectors.
    """
    grid = SHGrid(shape.lmax, n_theta=shape.lmax + 1, n_phi=2 * shape.lmax + 2)
    theta, phi = grid.mesh()
    u_new = angles_to_unit_vectors(theta.ravel(), phi.ravel())
    t_old, p_old = unit_vectors_to_angles(u_new @ np.asarray(rotation).T)
    values = evaluate(shape.all_coefficients(), t_old, p_old)
    coeffs = grid.analyze(values.reshape(grid.n_theta, grid.n_phi, -1))
    fields = {name: coeffs[:, 3 + i] for i, name in enumerate(shape.fields)}
    return shape.copy(coeffs=coeffs[:, :3], fields=fields)


def transform_object(
    shape: SHShape, rotation: NDArray[np.float64], translation: NDArray[np.float64] | None = None
) -> SHShape:
    """Rigid motion in object space: ``x′ = rotation @ x + translation``."""
    coeffs = shape.coeffs @ np.asarray(rotation, dtype=float).T
    if translation is not None:
        coeffs[0] += np.asarray(translation, dtype=float)  # y_00 = 1
    return shape.copy(coeffs=coeffs)


def _third_moment_signs(shape: SHShape) -> NDArray[np.float64]:
    """Sign of ∮ x_i³ dA per frame axis (+1 where zero), a shape-intrinsic tie-break."""
    geo = shape.geometry()
    moments = geo.integrate(geo.position**3)
    return np.where(moments < 0, -1.0, 1.0)


def _field_centroid(shape: SHShape, name: str) -> NDArray[np.float64]:
    if name not in shape.fields:
        raise KeyError(f"alignment field {name!r} not in shape; fields are {shape.field_names}")
    geo = shape.geometry()
    values = shape.grid().synthesize(shape.fields[name])
    weights = np.clip(values - values.min(), 0.0, None) * geo.area_weights
    return np.tensordot(weights, geo.position, axes=([0, 1], [0, 1])) / weights.sum()


def canonical_alignment(
    shape: SHShape,
    *,
    ventral_field: str | None = None,
    anterior_field: str | None = None,
) -> tuple[SHShape, dict]:
    """Put a shape in the canonical embryo pose and parameterisation.

    Parameters
    ----------
    shape : SHShape
    ventral_field : str, optional
        A field expressed ventrally (sna, twi); decides which minor axis is
        d-v and orients ventral to −z.
    anterior_field : str, optional
        A field expressed anteriorly (e.g. Dfd); orients anterior to −x.

    Returns
    -------
    aligned : SHShape
        Centred (``c₀₀ = 0``), L = 1 part ``x = a u_z, y = b u_y, z = c u_x``
        with a ≥ the others, metadata ``frame`` set.
    transform : dict
        ``rotation`` (3×3, proper, object space), ``translation`` (3,), with
        ``x_canonical = rotation @ x + translation``; ``parameter_rotation`` (3×3).
    """
    centre = shape.coeffs[0].copy()
    m = first_order_matrix(shape.coeffs)
    u_vecs, sigma, vt = np.linalg.svd(m)
    # largest singular value → a-p (x); the two minor axes → z then y by size
    order = [_AXIS["x"], _AXIS["z"], _AXIS["y"]]
    rotation = np.zeros((3, 3))
    for i, axis in enumerate(order):
        rotation[axis] = u_vecs[:, i]
    if np.linalg.det(rotation) < 0:
        rotation[_AXIS["y"]] *= -1.0
    posed = transform_object(shape, rotation, -rotation @ centre)

    if ventral_field is not None:
        c = _field_centroid(posed, ventral_field)
        if abs(c[_AXIS["y"]]) > abs(c[_AXIS["z"]]):  # the field sits on the y axis: swap y and z
            swap = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
            rotation = swap @ rotation
            posed = transform_object(posed, swap)
    signs = _third_moment_signs(posed)
    flip = np.ones(3)
    flip[_AXIS["x"]] = signs[_AXIS["x"]]
    flip[_AXIS["z"]] = signs[_AXIS["z"]]
    if anterior_field is not None:
        ap = _field_centroid(posed, anterior_field)[_AXIS["x"]]
        flip[_AXIS["x"]] = -1.0 if ap > 0 else 1.0
    if ventral_field is not None:
        dv = _field_centroid(posed, ventral_field)[_AXIS["z"]]
        flip[_AXIS["z"]] = -1.0 if dv > 0 else 1.0
    flip[_AXIS["y"]] = flip[_AXIS["x"]] * flip[_AXIS["z"]]  # keep a proper rotation
    rotation = np.diag(flip) @ rotation
    posed = transform_object(posed, np.diag(flip))
    if ventral_field is not None:
        # the L = 1 minor axes of a near-round cross-section are ill-defined: take the roll
        # about the a-p axis from the pattern, so the ventral midline lies in the plane y = 0
        c = _field_centroid(posed, ventral_field)
        roll = np.arctan2(c[_AXIS["y"]], -c[_AXIS["z"]])
        cr, sr = np.cos(roll), np.sin(roll)
        roll_matrix = np.array([[1.0, 0.0, 0.0], [0.0, cr, sr], [0.0, -sr, cr]])
        rotation = roll_matrix @ rotation
        posed = transform_object(posed, roll_matrix)
    aligned, parameter_rotation = _reparameterise_to_diagonal(posed, return_rotation=True)
    aligned.metadata["frame"] = dict(CANONICAL_AXES)
    aligned.metadata["frame_note"] = (
        "canonical (x a-p, y l-r, z d-v); "
        + ("anterior at -x" if anterior_field else "a-p sign from third moment")
        + ", "
        + (
            "ventral midline at -z in the plane y = 0"
            if ventral_field
            else "d-v axis from L=1, sign from third moment"
        )
    )
    transform = {
        "rotation": rotation,
        "translation": -rotation @ centre,
        "parameter_rotation": parameter_rotation,
        "singular_values": sigma,
    }
    return aligned, transform


def _reparameterise_to_diagonal(shape: SHShape, return_rotation: bool = False):
    """Rotate parameters so the L = 1 matrix is closest to ``x = a u_z, y = b u_y, z = c u_x``."""
    m = first_order_matrix(shape.coeffs)
    # object axis i is driven by parameter direction m[i] / |m[i]|; send it to its canonical u axis
    # orthogonal Procrustes: the parameter rotation q that brings M q closest to the canonical
    # pattern (x ↔ u_z, y ↔ u_y, z ↔ u_x). When the principal axes are on the frame axes this
    # diagonalises M exactly; after a roll fixed by a field it is the best rigid compromise.
    # q may be improper (the canonical parameterisation is left-handed); normals do not care.
    pattern = np.zeros((3, 3))
    for axis, param_axis in CANONICAL_PARAMETER_AXIS.items():
        pattern[_AXIS[axis], param_axis] = 1.0
    u, _, vt = np.linalg.svd(m.T @ pattern)
    q = u @ vt
    out = rotate_parameters(shape, q)
    return (out, q) if return_rotation else out


# -- symmetry ---------------------------------------------------------------------------------
#: Parity of the canonical coordinates (x, y, z) under the sagittal mirror y → −y
#: (φ → −φ): True where even (a cos series, K ≥ 0).
MIRROR_COORDINATE_PARITY = (True, False, True)


def mirror_mask(lmax: int, n_fields: int = 0) -> NDArray[np.bool_]:
    """Coefficients kept under mirror symmetry across the sagittal plane y = 0.

    In the canonical frame the mirror y → −y is φ → −φ on the parameter
    sphere, under which cos(Kφ) terms are even and sin terms odd: x, z and
    all scalar fields keep K ≥ 0, y keeps K < 0 (Supplementary Note 7, in
    our axis names).

    Returns
    -------
    (ncoef, 3 + n_fields) bool
    """
    _, order = degree_order(lmax)
    even = order >= 0
    columns = [even if p else ~even for p in MIRROR_COORDINATE_PARITY] + [even] * n_fields
    return np.column_stack(columns)


def symmetrize(shape: SHShape) -> SHShape:
    """Project a canonical shape onto its mirror-symmetric part (average with its mirror)."""
    mask = mirror_mask(shape.lmax, len(shape.fields))
    allc = np.where(mask, shape.all_coefficients(), 0.0)
    fields = {name: allc[:, 3 + i] for i, name in enumerate(shape.fields)}
    return shape.copy(coeffs=allc[:, :3], fields=fields)


# -- reduced outlines (Supplementary Note 7, Fig. 4a) -------------------------------------------
REDUCED_OUTLINE_COEFFICIENTS = (
    ("x", 1, 0, "a-p half-length (breaks spherical symmetry)"),
    ("z", 1, 1, "d-v half-width, with y from l-r (breaks axial symmetry)"),
    ("z", 2, 0, "d-v asymmetry / dorsal flattening"),
    ("x", 2, 0, "a-p asymmetry (anterior vs posterior pole)"),
)


def reduced_outline(shape: SHShape, n_coefficients: int) -> SHShape:
    """Few-coefficient approximation of a canonical embryo outline (Fig. 4a).

    ``0``: the sphere of equal volume. ``1``: a prolate spheroid with the
    embryo's a-p axis and the mean of its two minor axes. ``2``: the
    triaxial L = 1 ellipsoid. ``3``: plus ``C^z_20`` (d-v asymmetry).
    ``4``: plus ``C^x_20`` (a-p asymmetry) — the only one without a-p mirror
    symmetry. Fields are dropped.

    Parameters
    ----------
    shape : SHShape
        In the canonical pose (:func:`canonical_alignment`).
    n_coefficients : {0, 1, 2, 3, 4}
    """
    if n_coefficients not in range(5):
        raise ValueError(f"n_coefficients must be 0..4, got {n_coefficients}")
    c = shape.coeffs
    a = c[coefficient_index(1, 0), 0]
    b = c[coefficient_index(1, -1), 1]
    cz = c[coefficient_index(1, 1), 2]
    out = np.zeros((4 if n_coefficients < 3 else 9, 3))
    if n_coefficients == 0:
        r = np.cbrt(shape.measure()["volume"] * 3.0 / (4.0 * np.pi)) / _SQRT3
        a = b = cz = r
    elif n_coefficients == 1:
        b = cz = 0.5 * (b + cz)
    out[coefficient_index(1, 0), 0] = a
    out[coefficient_index(1, -1), 1] = b
    out[coefficient_index(1, 1), 2] = cz
    if n_coefficients >= 3:
        out[coefficient_index(2, 0), 2] = c[coefficient_index(2, 0), 2]
    if n_coefficients >= 4:
        out[coefficient_index(2, 0), 0] = c[coefficient_index(2, 0), 0]
    meta = dict(shape.metadata)
    meta["reduced_outline"] = n_coefficients
    return SHShape(out, {}, meta)


def mirror_anterior_posterior(shape: SHShape, keep: str) -> SHShape:
    """An a-p symmetric outline built from one half of a canonical embryo (Fig. 4c).

    Parameters
    ----------
    shape : SHShape
        Canonical pose (a-p = x, parameter polar axis along x).
    keep : {"anterior", "posterior"}
        The half whose features are preserved; the other half becomes its
        mirror image across the plane x = 0.

    Notes
    -----
    With a-p on the parameter polar axis, the mirror x → −x is θ → π − θ,
    under which ``y_LK`` has parity ``(−1)^(L+K)``. The x series keeps its odd
    part (``L + K`` odd) and y, z and the fields their even part; this is
    exactly symmetric. Which half dominates is set by evaluating the shape on
    the kept half and reflecting those values onto the other, then projecting.
    """
    if keep not in ("anterior", "posterior"):
        raise ValueError(f"keep must be 'anterior' or 'posterior', got {keep!r}")
    grid = SHGrid(shape.lmax, oversampling=2.0)
    theta, phi = grid.mesh()
    values = grid.synthesize(shape.all_coefficients())
    # the kept half in parameter space: the polar cap whose points have x of the kept sign
    x_mean = values[:, :, 0].mean(axis=1)
    kept_sign = -1.0 if keep == "anterior" else 1.0  # anterior at −x
    keep_row = np.sign(x_mean) == kept_sign
    mirrored_values = values[::-1].copy()  # θ → π − θ on a symmetric Gauss grid
    mirrored_values[:, :, 0] *= -1.0
    combined = np.where(keep_row[:, None, None], values, mirrored_values)
    coeffs = grid.analyze(combined)
    degree, order = degree_order(shape.lmax)
    odd = (degree + order) % 2 == 1
    parity = np.column_stack([odd] + [~odd] * (coeffs.shape[1] - 1))
    coeffs = np.where(parity, coeffs, 0.0)
    fields = {name: coeffs[:, 3 + i] for i, name in enumerate(shape.fields)}
    meta = dict(shape.metadata)
    meta["ap_mirrored"] = keep
    return SHShape(coeffs[:, :3], fields, meta)
