"""Shell energy (Eq. 2–5) with analytic gradients with respect to SH coefficients.

``E = E_strain + E_bending`` with

* ``E_strain = h ∮_{S0} [μ/2 (Ī1 − 3) + K/2 (J − 1)²] dA0`` (neo-Hookean, λ3 = 1,
  integrated over the undeformed surface; material points are fixed (θ, φ));
  ``λ1², λ2²`` are the eigenvalues of ``ḡ⁻¹ g`` (deformed vs undeformed first
  fundamental forms), so ``λ1² + λ2² = tr(ḡ⁻¹g)`` and ``J = sqrt(det g / det ḡ)``.
* ``E_bending = ∮_S k_b(θ,φ)/4 (H − C0)² dA`` (Eq. 4) over the current surface,
  with H = +1/R on a sphere.

All integrals use the Gauss–Legendre × uniform-φ quadrature of an
:class:`~spharm_mech.sh.transform.SHGrid`. The gradient is assembled on the
grid (∂e/∂S_θ, ∂e/∂S_φ, ∂e/∂S_θθ, …) and pulled back to coefficients with the
transposed fast transforms, so one energy + gradient costs a handful of
transforms, not dense matrix products.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from spharm_mech.mechanics.material import Material
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.geometry import surface_geometry

DERIVS = ("value", "theta", "phi", "theta2", "thetaphi", "phi2")


def _dot(a: NDArray, b: NDArray) -> NDArray:
    return np.einsum("...k,...k->...", a, b)


@dataclass(frozen=True)
class EnergyTerms:
    """One evaluation: energies (Pa·µm³ = 1e-18 J) and the gradient (per µm of coefficient)."""

    total: float
    strain: float
    bending: float
    gradient: NDArray[np.float64] | None
    volume: float = float("nan")


def neo_hookean_density(
    stretch_sq_sum: NDArray, jacobian: NDArray, shear_modulus: float, bulk_modulus: float
) -> NDArray[np.float64]:
    """Neo-Hookean energy density (Eq. 2) with λ3 = 1 (Pa).

    Parameters
    ----------
    stretch_sq_sum : array
        ``λ1² + λ2²`` (= tr(ḡ⁻¹ g)).
    jacobian : array
        ``J = λ1 λ2``.
    shear_modulus, bulk_modulus : float
        μ and K (Pa).
    """
    i1 = jacobian ** (-2.0 / 3.0) * (stretch_sq_sum + 1.0)
    return 0.5 * shear_modulus * (i1 - 3.0) + 0.5 * bulk_modulus * (jacobian - 1.0) ** 2


def stretch_invariants(E, F, G, E0, F0, G0) -> tuple[NDArray, NDArray]:
    """``λ1² + λ2²`` and ``J = λ1 λ2`` from deformed (E, F, G) and undeformed first forms.

    The principal stretches squared are the eigenvalues of ``ḡ⁻¹ g`` (the 2×2
    generalised eigenproblem ``g v = λ² ḡ v``); only their sum and product enter Eq. 2.
    """
    det0 = E0 * G0 - F0 * F0
    trace = (G0 * E - 2.0 * F0 * F + E0 * G) / det0
    return trace, np.sqrt((E * G - F * F) / det0)


def pull_back(grid: SHGrid, grid_gradients: dict[str, NDArray]) -> NDArray[np.float64]:
    """Coefficient gradient ``(ncoef, 3)`` from gradients w.r.t. grid derivatives of S.

    Parameters
    ----------
    grid : SHGrid
    grid_gradients : dict of str to (nθ, nφ, 3)
        ``∂E/∂(D S)_jk`` for derivative names D of :data:`DERIVS` (missing = 0).
    """
    return grid.synthesize_adjoint_many(grid_gradients)


class ShellEnergy:
    """Strain + bending energy of a deformed shell relative to its undeformed shape.

    Parameters
    ----------
    reference_coeffs : (ncoef, 3) float
        Undeformed surface (µm).
    material : Material
    preferred_curvature : (nθ, nφ) float, optional
        C0 on the grid (1/µm, +1/R convention). Default: the undeformed H.
    bending_scale, stretch_scale : (nθ, nφ) float, optional
        Multipliers of k_b and of (μ, K) per grid point (stiffness ratio λ in the
        active region). Default 1.
    grid : SHGrid, optional
        Quadrature grid (default: the shape's default grid).
    include_strain, include_bending : bool
        Switch the terms (e.g. bending only for the vesicle check).
    """

    def __init__(
        self,
        reference_coeffs: NDArray[np.float64],
        material: Material,
        *,
        preferred_curvature: NDArray[np.float64] | None = None,
        bending_scale: NDArray[np.float64] | None = None,
        stretch_scale: NDArray[np.float64] | None = None,
        grid: SHGrid | None = None,
        include_strain: bool = True,
        include_bending: bool = True,
    ) -> None:
        from spharm_mech.conventions import lmax_from_count
        from spharm_mech.surface.shape import default_grid

        self.reference_coeffs = np.asarray(reference_coeffs, dtype=float)
        self.lmax = lmax_from_count(self.reference_coeffs.shape[0])
        self.grid = grid or default_grid(self.lmax)
        self.material = material
        ref = surface_geometry(self.reference_coeffs, self.grid)
        self.reference = ref
        self.orientation = ref.orientation
        shape2d = (self.grid.n_theta, self.grid.n_phi)
        self.preferred_curvature = (
            ref.mean_curvature.copy()
            if preferred_curvature is None
            else np.asarray(preferred_curvature)
        )
        self.bending_scale = (
            np.ones(shape2d) if bending_scale is None else np.asarray(bending_scale)
        )
        self.stretch_scale = (
            np.ones(shape2d) if stretch_scale is None else np.asarray(stretch_scale)
        )
        for name in ("preferred_curvature", "bending_scale", "stretch_scale"):
            if getattr(self, name).shape != shape2d:
                raise ValueError(f"{name} must be on the {shape2d} grid")
        self.include_strain = include_strain
        self.include_bending = include_bending
        det0 = ref.E * ref.G - ref.F**2
        # ḡ⁻¹ entries (over det ḡ) for tr(ḡ⁻¹ g) = (Ḡ E − 2F̄ F + Ē G)/det ḡ
        self._inv0 = (ref.G / det0, -2.0 * ref.F / det0, ref.E / det0)
        self._det0 = det0
        self._strain_weights = material.thickness * ref.area_weights * self.stretch_scale
        self._kb = material.bending_modulus * self.bending_scale
        self._pw = self.grid.parameter_weights

    # -- energy -------------------------------------------------------------------------------
    def __call__(self, coeffs: NDArray[np.float64], gradient: bool = True) -> EnergyTerms:
        """Energy (and gradient) of the shell with coordinate coefficients ``coeffs``.

        Parameters
        ----------
        coeffs : (ncoef, 3) float
        gradient : bool

        Returns
        -------
        EnergyTerms
        """
        d = self.grid.synthesize_many(coeffs, DERIVS)
        strain, bending, grads = self._grid_terms(d, gradient)
        grad = pull_back(self.grid, grads) if gradient else None
        # the enclosed volume comes almost free here; the optimiser uses it to track feasibility
        enclosed = float(
            np.sum(_dot(d["value"], np.cross(d["theta"], d["phi"])) * self._pw)
            * self.orientation
            / 3.0
        )
        return EnergyTerms(strain + bending, strain, bending, grad, enclosed)

    def at_volume(
        self, coeffs: NDArray[np.float64], target_volume: float, gradient: bool = True
    ) -> tuple[EnergyTerms, float]:
        """Energy of the shell scaled about c₀₀ to enclose exactly ``target_volume``.

        ``y = c₀₀ + λ (z − c₀₀)`` with ``λ = (V0 / V(z))^(1/3)``; the gradient is with
        respect to ``z`` (chain rule through λ, ``dλ/dz = −λ² ∇V(y) / (3 V0)``), from one
        synthesis and one transposed synthesis, like :meth:`__call__`.

        Returns
        -------
        terms : EnergyTerms
            Energies of ``y`` and the gradient w.r.t. ``z``; ``volume`` is that of ``y``.
        lam : float
            The scale factor λ (the caller rebuilds ``y`` from ``z`` with it).
        """
        dz = self.grid.synthesize_many(coeffs, DERIVS)
        centre = np.asarray(coeffs[0], dtype=float)
        offset = dz["value"] - centre  # the value grid of z − c₀₀ (y_00 = 1)
        cross_z = np.cross(dz["theta"], dz["phi"])
        vol_z = float(np.sum(_dot(offset, cross_z) * self._pw) * self.orientation / 3.0)
        if not vol_z > 0:
            nan = float("nan")
            return EnergyTerms(nan, nan, nan, None, nan), nan
        lam = float(np.cbrt(target_volume / vol_z))
        dy = {k: lam * v for k, v in dz.items() if k != "value"}
        dy["value"] = centre + lam * offset
        strain, bending, grads = self._grid_terms(dy, gradient)
        grad = None
        if gradient:
            # ⟨∂E/∂y, z − c₀₀⟩ through the grid (the transpose of synthesis is pull_back)
            inner = sum(
                float(np.sum(g * (offset if k == "value" else dz[k]))) for k, g in grads.items()
            )
            coef = -inner * lam**2 / (3.0 * target_volume)
            pw = self._pw[..., None] * (self.orientation / 3.0)
            cross_y = lam**2 * cross_z
            vol_grads = {
                "value": cross_y * pw,
                "theta": np.cross(dy["phi"], dy["value"]) * pw,
                "phi": np.cross(dy["value"], dy["theta"]) * pw,
            }
            combined = {k: lam * g for k, g in grads.items()}
            for k, g in vol_grads.items():
                combined[k] = combined.get(k, 0.0) + coef * g
            grad = pull_back(self.grid, combined)
        return EnergyTerms(strain + bending, strain, bending, grad, target_volume), lam

    def _grid_terms(self, d: dict[str, NDArray], gradient: bool):
        """Strain and bending energy from grid derivatives, and their grid gradients."""
        st, sp = d["theta"], d["phi"]
        E, F, G = _dot(st, st), _dot(st, sp), _dot(sp, sp)
        grads: dict[str, NDArray] = {}
        dE = np.zeros_like(E)
        dF = np.zeros_like(E)
        dG = np.zeros_like(E)
        strain = bending = 0.0
        if self.include_strain:
            strain, (e_, f_, g_) = self._strain(E, F, G, gradient)
            if gradient:
                dE += e_
                dF += f_
                dG += g_
        if self.include_bending:
            bending, parts = self._bending(d, E, F, G, gradient)
            if gradient:
                b_e, b_f, b_g, g_a, a, g_l, g_m, g_n = parts
                dE += b_e
                dF += b_f
                dG += b_g
                # a = s (S_θ × S_φ): ∂(g_a·a)/∂S_θ = s S_φ × g_a, ∂/∂S_φ = s g_a × S_θ
                grads["theta"] = self.orientation * np.cross(sp, g_a)
                grads["phi"] = self.orientation * np.cross(g_a, st)
                grads["theta2"] = g_l[..., None] * a
                grads["thetaphi"] = g_m[..., None] * a
                grads["phi2"] = g_n[..., None] * a
        if gradient:
            grads["theta"] = grads.get("theta", 0.0) + 2.0 * dE[..., None] * st + dF[..., None] * sp
            grads["phi"] = grads.get("phi", 0.0) + dF[..., None] * st + 2.0 * dG[..., None] * sp
        return strain, bending, grads

    def _strain(self, E, F, G, gradient):
        mu = self.material.shear_modulus
        bulk = self.material.bulk_modulus
        a_e, a_f, a_g = self._inv0
        ref = self.reference
        trace, J = stretch_invariants(E, F, G, ref.E, ref.F, ref.G)
        j23 = J ** (-2.0 / 3.0)
        i1 = j23 * (trace + 1.0)  # Ī1 with λ3 = 1
        density = neo_hookean_density(trace, J, mu, bulk)
        w = self._strain_weights
        energy = float(np.sum(density * w))
        if not gradient:
            return energy, (None, None, None)
        # ∂W/∂trace and ∂W/∂J, then chain through trace(E,F,G) and J(E,F,G)
        dw_dtrace = 0.5 * mu * j23
        dw_dj = 0.5 * mu * (-2.0 / 3.0) * i1 / J + bulk * (J - 1.0)
        inv = 1.0 / (2.0 * J * self._det0)
        dj_de, dj_df, dj_dg = G * inv, -2.0 * F * inv, E * inv
        return energy, (
            w * (dw_dtrace * a_e + dw_dj * dj_de),
            w * (dw_dtrace * a_f + dw_dj * dj_df),
            w * (dw_dtrace * a_g + dw_dj * dj_dg),
        )

    def _bending(self, d, E, F, G, gradient):
        st, sp = d["theta"], d["phi"]
        a = self.orientation * np.cross(st, sp)  # outward, |a| = W
        W = np.sqrt(E * G - F * F)
        lp, mp, np_ = _dot(d["theta2"], a), _dot(d["thetaphi"], a), _dot(d["phi2"], a)
        num = E * np_ + G * lp - 2.0 * F * mp
        H = -num / (2.0 * W**3)
        diff = H - self.preferred_curvature
        k = self._kb * self._pw
        energy = float(np.sum(0.25 * k * diff**2 * W))
        if not gradient:
            return energy, None
        # e = k/4 (H − C0)² W with H = −num / (2 W³)
        g_num = -k * diff / (4.0 * W**2)  # ∂e/∂H · ∂H/∂num
        g_w = 0.25 * k * diff**2 - 1.5 * k * diff * H  # ∂e/∂W at fixed num
        dw_de, dw_df, dw_dg = G / (2.0 * W), -F / W, E / (2.0 * W)
        b_e = g_num * np_ + g_w * dw_de
        b_f = -2.0 * g_num * mp + g_w * dw_df
        b_g = g_num * lp + g_w * dw_dg
        g_l, g_m, g_n = g_num * G, -2.0 * g_num * F, g_num * E
        g_a = (
            g_l[..., None] * d["theta2"]
            + g_m[..., None] * d["thetaphi"]
            + g_n[..., None] * d["phi2"]
        )
        return energy, (b_e, b_f, b_g, g_a, a, g_l, g_m, g_n)


def volume(coeffs: NDArray[np.float64], grid: SHGrid, orientation: int, gradient: bool = True):
    """Enclosed volume ``(1/3)∮ S·n dA`` (µm³) and its coefficient gradient.

    The integrand ``S·(S_θ × S_φ)`` is a polynomial of degree ≤ 3·Lmax on the
    sphere, which the default grid (≥ 3(Lmax+1)/2 Gauss nodes) integrates exactly,
    so the constraint does not drift through quadrature error.
    """
    d = grid.synthesize_many(coeffs, ("value", "theta", "phi"))
    s, st, sp = d["value"], d["theta"], d["phi"]
    pw = grid.parameter_weights[..., None] * (orientation / 3.0)
    value = float(np.sum(_dot(s, np.cross(st, sp)) * pw[..., 0]))
    if not gradient:
        return value, None
    grads = {
        "value": np.cross(st, sp) * pw,
        "theta": np.cross(sp, s) * pw,
        "phi": np.cross(s, st) * pw,
    }
    return value, pull_back(grid, grads)


def area(coeffs: NDArray[np.float64], grid: SHGrid, gradient: bool = True):
    """Surface area ``∮ dA`` (µm²) and its coefficient gradient."""
    d = grid.synthesize_many(coeffs, ("theta", "phi"))
    st, sp = d["theta"], d["phi"]
    cross = np.cross(st, sp)
    W = np.linalg.norm(cross, axis=-1)
    pw = grid.parameter_weights
    value = float(np.sum(W * pw))
    if not gradient:
        return value, None
    unit = cross / W[..., None] * pw[..., None]
    return value, pull_back(grid, {"theta": np.cross(sp, unit), "phi": np.cross(unit, st)})
