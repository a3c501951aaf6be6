"""Deformation gradient, principal stretches and the paper's a-p anisotropy (Fig. 5).

At a material point (θ, φ) the undeformed tangent basis ``S̄_θ, S̄_φ`` has the
contravariant (dual) basis ``S̄^α = ḡ^{αβ} S̄_β`` (``ḡ`` the undeformed first
fundamental form), and the surface deformation gradient is

    F = S_θ ⊗ S̄^θ + S_φ ⊗ S̄^φ,

a 3×3 map of rank 2 that sends undeformed tangent vectors to deformed ones
(``F S̄_α = S_α``) and annihilates the undeformed normal. Its two non-zero
singular values are the principal stretches λ1 ≥ λ2, the right singular
vectors the principal directions in the undeformed tangent plane and the left
ones their images.

a-p anisotropy — our reading of the paper
-----------------------------------------
The paper scores a cell by "approximating the cell outlines by ellipsoids,
projecting the axes of these ellipsoids onto the plane parallel to the
anterior-posterior axis, then projecting the result onto the anterior-posterior
axis and taking the ratio of largest to smallest projection". Literally,
projecting three axes onto one line gives three numbers whose ratio is
degenerate (the apico-basal axis projects to ~0), so we read it as:

1. the plane is the local tissue (tangent) plane at the cell, which is
   parallel to the a-p axis away from the poles;
2. the ellipsoid (shape tensor ``T = Σ aᵢ aᵢᵀ`` of its semi-axis vectors, or a
   covariance) is projected onto that plane, giving an ellipse;
3. the ellipse's extent is measured along the a-p axis projected into the
   plane, ``ê_ap``, and across it, ``ê_⊥ = n × ê_ap``:
   ``w = sqrt(êᵀ T ê)`` (support half-width of the projected ellipse);
4. ``ap_ratio = max(w_ap, w_⊥) / min(w_ap, w_⊥) ≥ 1`` (the paper's number) and
   ``ap_elongation = w_ap / w_⊥`` (> 1: elongated along a-p), which keeps the
   sense the ratio discards.

For the simulation the same applies to ``B = F Fᵀ``, the ellipse into which
an initially round cell (unit circle of the undeformed tangent plane) is
deformed, in the deformed tangent plane. Where the a-p axis is within
``acos(min_tangent)`` of the surface normal (the poles) the projection is
degenerate and the anisotropy is NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from spharm_mech.analysis.flow import POLE_EPS, _coeffs, pair_on_grid
from spharm_mech.sh.transform import SHGrid, evaluate_many
from spharm_mech.surface.shape import SHShape

#: a-p axis of the canonical frame (x; anterior at −x, so +x points posteriorly).
AP_AXIS = np.array([1.0, 0.0, 0.0])
#: Smallest |ê_ap projected into the tangent plane| for which anisotropy is defined.
MIN_TANGENT = 0.3


@dataclass
class Strain:
    """Surface strain at material points; leading shape ``(...)``.

    Attributes
    ----------
    F : (..., 3, 3) float
        Deformation gradient (dimensionless).
    stretches : (..., 2) float
        Principal stretches λ1 ≥ λ2 (1 = unstretched).
    directions_reference : (..., 2, 3) float
        Unit principal directions in the undeformed tangent plane (λ1 first).
    directions_deformed : (..., 2, 3) float
        Their images (unit), in the deformed tangent plane.
    normal_reference, normal_deformed : (..., 3) float
        Outward unit normals.
    """

    F: NDArray[np.float64]
    stretches: NDArray[np.float64]
    directions_reference: NDArray[np.float64]
    directions_deformed: NDArray[np.float64]
    normal_reference: NDArray[np.float64]
    normal_deformed: NDArray[np.float64]

    @property
    def area_ratio(self) -> NDArray[np.float64]:
        """(...) float: ``λ1 λ2`` (deformed / undeformed area)."""
        return self.stretches[..., 0] * self.stretches[..., 1]

    @property
    def left_cauchy_green(self) -> NDArray[np.float64]:
        """(..., 3, 3) float: ``B = F Fᵀ``, the deformed image of a unit circle."""
        return self.F @ np.swapaxes(self.F, -1, -2)

    def ap_anisotropy(
        self, ap_axis: NDArray = AP_AXIS, min_tangent: float = MIN_TANGENT
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(ap_ratio, ap_elongation)`` of initially round cells; see the module docstring."""
        return tensor_ap_anisotropy(
            self.left_cauchy_green, self.normal_deformed, ap_axis, min_tangent
        )


def _unit(v: NDArray) -> NDArray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def deformation_gradient(
    ref_theta: NDArray, ref_phi: NDArray, def_theta: NDArray, def_phi: NDArray, orientation: int
) -> Strain:
    """Strain from the first derivatives of the undeformed and deformed surfaces.

    Parameters
    ----------
    ref_theta, ref_phi : (..., 3) float
        ``S̄_θ, S̄_φ`` of the undeformed surface.
    def_theta, def_phi : (..., 3) float
        ``S_θ, S_φ`` of the deformed surface at the same (θ, φ).
    orientation : {+1, −1}
        +1 if ``S_θ × S_φ`` points outward (same for both surfaces).
    """
    E = np.einsum("...k,...k->...", ref_theta, ref_theta)
    Fm = np.einsum("...k,...k->...", ref_theta, ref_phi)
    G = np.einsum("...k,...k->...", ref_phi, ref_phi)
    det = E * G - Fm * Fm
    # contravariant basis S̄^θ = (G S̄_θ − F S̄_φ)/det, S̄^φ = (E S̄_φ − F S̄_θ)/det
    up_theta = (G[..., None] * ref_theta - Fm[..., None] * ref_phi) / det[..., None]
    up_phi = (E[..., None] * ref_phi - Fm[..., None] * ref_theta) / det[..., None]
    F = np.einsum("...i,...j->...ij", def_theta, up_theta)
    F += np.einsum("...i,...j->...ij", def_phi, up_phi)
    u, s, vt = np.linalg.svd(F)
    n_ref = orientation * _unit(np.cross(ref_theta, ref_phi))
    n_def = orientation * _unit(np.cross(def_theta, def_phi))
    return Strain(
        F=F,
        stretches=s[..., :2],
        directions_reference=vt[..., :2, :],
        directions_deformed=np.swapaxes(u[..., :, :2], -1, -2),
        normal_reference=n_ref,
        normal_deformed=n_def,
    )


def strain_on_grid(
    reference: SHShape | NDArray, deformed: SHShape | NDArray, grid: SHGrid | None = None
) -> Strain:
    """Strain on a quadrature grid (default: the reference's default grid); ``(nθ, nφ)``."""
    dfm, grid, geo = pair_on_grid(reference, deformed, grid)
    d = grid.synthesize_many(dfm, ("theta", "phi"))
    return deformation_gradient(geo.s_theta, geo.s_phi, d["theta"], d["phi"], geo.orientation)


def strain_at(
    reference: SHShape | NDArray, deformed: SHShape | NDArray, theta: NDArray, phi: NDArray
) -> Strain:
    """Strain at material points (θ, φ) ``(N,)``; θ at a pole is nudged by ``POLE_EPS``."""
    ref, dfm = _coeffs(reference), _coeffs(deformed)
    theta = np.clip(np.ravel(theta), POLE_EPS, np.pi - POLE_EPS)
    phi = np.ravel(phi)
    orientation = SHShape(ref).geometry().orientation
    r = evaluate_many(ref, theta, phi, ("theta", "phi"))
    d = evaluate_many(dfm, theta, phi, ("theta", "phi"))
    return deformation_gradient(r["theta"], r["phi"], d["theta"], d["phi"], orientation)


def tensor_ap_anisotropy(
    tensor: NDArray[np.float64],
    normal: NDArray[np.float64],
    ap_axis: NDArray = AP_AXIS,
    min_tangent: float = MIN_TANGENT,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """a-p anisotropy of shape tensors seen in the tissue plane.

    Parameters
    ----------
    tensor : (..., 3, 3) float
        Symmetric shape tensor: ``Σ aᵢ aᵢᵀ`` of ellipsoid semi-axis vectors, a
        covariance, or ``B = F Fᵀ``. Only ratios matter, so its scale is free.
    normal : (..., 3) float
        Unit normal of the tissue plane.
    ap_axis : (3,) float
        The a-p axis (canonical: x).
    min_tangent : float
        Anisotropy is NaN where ``|ê_ap − (ê_ap·n) n| < min_tangent``.

    Returns
    -------
    ap_ratio : (...) float
        ``max(w_ap, w_⊥) / min(w_ap, w_⊥)`` ≥ 1.
    ap_elongation : (...) float
        ``w_ap / w_⊥``.
    """
    ap = np.asarray(ap_axis, dtype=float) / np.linalg.norm(ap_axis)
    normal = np.asarray(normal, dtype=float)
    e_ap = ap - np.einsum("...k,k->...", normal, ap)[..., None] * normal
    tangent = np.linalg.norm(e_ap, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        e_ap = e_ap / tangent[..., None]
        e_perp = np.cross(normal, e_ap)
        w_ap = np.sqrt(np.clip(np.einsum("...i,...ij,...j->...", e_ap, tensor, e_ap), 0, None))
        w_perp = np.sqrt(
            np.clip(np.einsum("...i,...ij,...j->...", e_perp, tensor, e_perp), 0, None)
        )
        elongation = w_ap / w_perp
        ratio = np.maximum(w_ap, w_perp) / np.minimum(w_ap, w_perp)
    bad = tangent < min_tangent
    return np.where(bad, np.nan, ratio), np.where(bad, np.nan, elongation)
