"""Shell energy (Eq. 2–5) with analytic gradients with respect to SH coefficients.

``E = E_strain + E_bending`` with

* ``E_strain = h ∮_{S0} [μ/2 (Ī1 − 3) + K/2 (J − 1)²] dA0`` (neo-Hookean, λ3 = 1,
  integrated over the undeformed surface; material points are fixed (θ, φ));
  ``λ1², λ2²`` are the eigenvalues of ``ḡ⁻¹ g`` (deformed vs undeformed first
  fundamental forms), so ``λ1² + λ2² = tr(ḡ⁻¹g)`` and ``J = sqrt(det g / det ḡ)``.
* ``E_bending = ∮_S k_b(θ,φ)/4 [(H − C0)² + t] dA`` (Eq. 4) over the current surface,
  with H = +1/R on a sphere; ``t ≥ 0`` (default 0) is the spread of C0 inside a node
  that mixes tissue of different C0 (the activity edge, see
  :mod:`~spharm_mech.mechanics.step_fields`).

All integrals use the Gauss–Legendre × uniform-φ quadrature of an
:class:`~spharm_mech.sh.transform.SHGrid`. The gradient is assembled on the
grid (∂e/∂S_θ, ∂e/∂S_φ, ∂e/∂S_θθ, …) and pulled back to coefficients with the
transposed fast transforms, so one energy + gradient costs a handful of
transforms, not dense matrix products.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from spharm_mech.mechanics._shell_kernel import add_volume_gradient, shell_terms, volume_sum
from spharm_mech.mechanics.material import Material
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.align import MIRROR_COORDINATE_PARITY, mirror_mask
from spharm_mech.surface.geometry import surface_geometry

DERIVS = ("value", "theta", "phi", "theta2", "thetaphi", "phi2")


@dataclass(frozen=True)
class EnergyTerms:
    """One evaluation: energies (Pa·µm³ = 1e-18 J) and the gradient (per µm of coefficient).

    ``penalty`` is the value of an optional contact term (:data:`ContactTerm`) that the
    optimiser adds to ``total``; ``gradient`` then includes its gradient.
    """

    total: float
    strain: float
    bending: float
    gradient: NDArray[np.float64] | None
    volume: float = float("nan")
    penalty: float = 0.0


#: A contact term evaluated on the energy's own grid (no extra transforms):
#: ``term(d, gradient) -> (value, grads)`` with ``d`` the (≥3, 3, nθ, nφ) derivative stack
#: of the shell (:data:`DERIVS`; a term reads S, S_θ and S_φ only) and ``grads`` None or
#: (3, 3, nθ, nφ): ∂value/∂(S, S_θ, S_φ).
ContactTerm = Callable[[NDArray, bool], tuple[float, NDArray | None]]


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
    cube_root = np.cbrt(jacobian)  # J^(-2/3) = 1/cbrt(J)²: ~2x cheaper than a general power
    i1 = (stretch_sq_sum + 1.0) / (cube_root * cube_root)
    return 0.5 * shear_modulus * (i1 - 3.0) + 0.5 * bulk_modulus * (jacobian - 1.0) ** 2


def stretch_invariants(E, F, G, E0, F0, G0) -> tuple[NDArray, NDArray]:
    """``λ1² + λ2²`` and ``J = λ1 λ2`` from deformed (E, F, G) and undeformed first forms.

    The principal stretches squared are the eigenvalues of ``ḡ⁻¹ g`` (the 2×2
    generalised eigenproblem ``g v = λ² ḡ v``); only their sum and product enter Eq. 2.
    """
    det0 = E0 * G0 - F0 * F0
    trace = (G0 * E - 2.0 * F0 * F + E0 * G) / det0
    return trace, np.sqrt((E * G - F * F) / det0)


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
    curvature_spread : (nθ, nφ) float, optional
        ``t`` (1/µm²) of the bending density ``k_b/4 [(H − C0)² + t]``: the k-weighted
        variance of C0 over the tissue a node stands for. Default 0.
    grid : SHGrid, optional
        Quadrature grid (default: the shape's default grid).
    include_strain, include_bending : bool
        Switch the terms (e.g. bending only for the vesicle check).
    mirror : bool
        The shell is mirror-symmetric across the sagittal plane (canonical frame; the
        reference and every node field must be): the energy is evaluated on the half grid
        φ ∈ [0, π] with doubled weights off the plane and the mirror syntheses of
        :class:`~spharm_mech.sh.transform.SHGrid`, about 0.6× the cost of the full grid
        for the same numbers (docs/architecture.md, "Mirror half grid"). A call reads only the
        symmetric part of its coefficients; the gradient is zero at the others.
    """

    def __init__(
        self,
        reference_coeffs: NDArray[np.float64],
        material: Material,
        *,
        preferred_curvature: NDArray[np.float64] | None = None,
        bending_scale: NDArray[np.float64] | None = None,
        stretch_scale: NDArray[np.float64] | None = None,
        curvature_spread: NDArray[np.float64] | None = None,
        grid: SHGrid | None = None,
        include_strain: bool = True,
        include_bending: bool = True,
        mirror: bool = False,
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
        self.curvature_spread = (
            np.zeros(shape2d) if curvature_spread is None else np.asarray(curvature_spread)
        )
        for name in ("preferred_curvature", "bending_scale", "stretch_scale", "curvature_spread"):
            if getattr(self, name).shape != shape2d:
                raise ValueError(f"{name} must be on the {shape2d} grid")
        self.include_strain = include_strain
        self.include_bending = include_bending
        det0 = ref.E * ref.G - ref.F**2
        # ḡ⁻¹ entries (over det ḡ) for tr(ḡ⁻¹ g) = (Ḡ E − 2F̄ F + Ē G)/det ḡ
        self._inv0 = (ref.G / det0, -2.0 * ref.F / det0, ref.E / det0)
        self._inv_det0 = 1.0 / det0
        self._strain_weights = material.thickness * ref.area_weights * self.stretch_scale
        self._kb = material.bending_modulus * self.bending_scale
        self._pw = np.ascontiguousarray(self.grid.parameter_weights)
        self._kw = self._kb * self._pw  # k_b times the dθ dφ weights
        self.mirror = bool(mirror) and self.grid.n_phi % 2 == 0
        if mirror:
            _check_mirror_symmetric(self)
        metric = (*self._inv0, self._inv_det0)
        weighted = (self._strain_weights, self._kw)
        targets = (self.preferred_curvature, self.curvature_spread)
        if self.mirror:
            # the half grid: the weighted fields (strain, bending, dθ dφ) count images twice
            count = self.grid.half_multiplicity
            half = count.size
            metric = tuple(f[:, :half] for f in metric)
            weighted = tuple(f[:, :half] * count for f in weighted)
            targets = tuple(f[:, :half] for f in targets)
            self._pw = np.ascontiguousarray(self._pw[:, :half] * count)
        self._node_fields = tuple(np.ascontiguousarray(f) for f in (*metric, *weighted, *targets))

    # -- energy -------------------------------------------------------------------------------
    def __call__(
        self,
        coeffs: NDArray[np.float64],
        gradient: bool = True,
        *,
        contact: ContactTerm | None = None,
    ) -> EnergyTerms:
        """Energy (and gradient) of the shell with coordinate coefficients ``coeffs``.

        Parameters
        ----------
        coeffs : (ncoef, 3) float
        gradient : bool
        contact : ContactTerm, optional
            Evaluated on the same grid; its value is ``penalty``, its gradient is included.

        Returns
        -------
        EnergyTerms
        """
        d = self._synthesize(coeffs)  # (6, 3, nθ, nφ) (half the φ nodes when mirror)
        strain, bending, grads, _ = self._grid_terms(d, gradient)
        contact = self._on_grid(contact)
        penalty, contact_grads = contact(d, gradient) if contact is not None else (0.0, None)
        grad = None
        if gradient and contact_grads is None:
            grad = self._adjoint(grads[1:], DERIVS[1:])
        elif gradient:
            grads[:3] += contact_grads
            grad = self._adjoint(grads, DERIVS)
        # the enclosed volume comes almost free here; the optimiser uses it to track feasibility
        enclosed = volume_sum(d, np.zeros(3), self._pw) * self.orientation / 3.0
        return EnergyTerms(strain + bending, strain, bending, grad, enclosed, penalty)

    def at_volume(
        self,
        coeffs: NDArray[np.float64],
        target_volume: float,
        gradient: bool = True,
        *,
        contact: ContactTerm | None = None,
    ) -> tuple[EnergyTerms, float]:
        """Energy of the shell scaled about c₀₀ to enclose exactly ``target_volume``.

        ``y = c₀₀ + λ (z − c₀₀)`` with ``λ = (V0 / V(z))^(1/3)``; the gradient is with
        respect to ``z`` (chain rule through λ, ``dλ/dz = −λ² ∇V(y) / (3 V0)``), from one
        synthesis and one transposed synthesis, like :meth:`__call__`; a ``contact`` term
        is evaluated on ``y`` and chained the same way.

        Returns
        -------
        terms : EnergyTerms
            Energies of ``y`` and the gradient w.r.t. ``z``; ``volume`` is that of ``y``.
        lam : float
            The scale factor λ (the caller rebuilds ``y`` from ``z`` with it).
        """
        dz = self._synthesize(coeffs)  # (6, 3, nθ, nφ) (half the φ nodes when mirror)
        centre = np.asarray(coeffs[0], dtype=float)  # c₀₀ (y_00 = 1)
        third = self.orientation / 3.0
        vol_z = volume_sum(dz, centre, self._pw) * third
        if not vol_z > 0:
            nan = float("nan")
            return EnergyTerms(nan, nan, nan, None, nan), nan
        lam = float(np.cbrt(target_volume / vol_z))
        # the kernel reads y's derivatives as lam × z's: no scaled copy of the grid fields
        strain, bending, grads, inner = self._grid_terms(dz, gradient, scale=lam)
        penalty, contact_grads = 0.0, None
        contact = self._on_grid(contact)
        if contact is not None:
            # contact reads the value and first derivatives only: build just those of y
            dy = dz[:3] * lam
            dy[0] += (1.0 - lam) * centre[:, None, None]
            penalty, contact_grads = contact(dy, gradient)
        grad = None
        if gradient:
            # inner = ⟨∂E/∂y, y − c₀₀⟩ through the grid (E does not depend on the value slot)
            if contact_grads is not None:
                grads[:3] += lam * contact_grads
                inner += float(np.vdot(contact_grads[1:], dy[1:3]))
                inner += float(np.vdot(contact_grads[0], dy[0] - centre[:, None, None]))
            # dλ/dz = −λ² ∇V(y)/(3 V0): ∇_z E = λ ∂E/∂y + ⟨∂E/∂y, z − c⟩ dλ/dz, and
            # ⟨∂E/∂y, z − c⟩ = inner / λ
            coef = -inner * lam / (3.0 * target_volume)
            add_volume_gradient(dz, centre, lam, self._pw * (coef * third), grads)
            grad = self._adjoint(grads, DERIVS)
        terms = EnergyTerms(strain + bending, strain, bending, grad, target_volume, penalty)
        return terms, lam

    # -- full or mirror half grid ----------------------------------------------------------
    def _synthesize(self, coeffs: NDArray[np.float64]) -> NDArray[np.float64]:
        if self.mirror:
            return self.grid.synthesize_stack_mirror(coeffs, DERIVS, MIRROR_COORDINATE_PARITY)
        return self.grid.synthesize_stack(coeffs, DERIVS)

    def _adjoint(self, grads: NDArray[np.float64], names: tuple[str, ...]) -> NDArray:
        if self.mirror:
            return self.grid.synthesize_adjoint_stack_mirror(grads, names, MIRROR_COORDINATE_PARITY)
        return self.grid.synthesize_adjoint_stack(grads, names)

    def _on_grid(self, contact: ContactTerm | None) -> ContactTerm | None:
        """``contact`` as a term on the energy's own nodes.

        On the mirror half grid a term that declares ``mirror`` (a
        :class:`~spharm_mech.mechanics.contact.ContactPenalty` built for it) takes the half
        stack itself; any other sees the stack mirrored out to the full grid, its gradient
        folded back onto the half grid (each image onto its node).
        """
        if contact is None or not self.mirror or getattr(contact, "mirror", False):
            return contact
        n_phi = self.grid.n_phi

        def on_half(d: NDArray, gradient: bool):
            value, grads = contact(mirror_expand(d, n_phi), gradient)
            return value, (None if grads is None else mirror_fold(grads))

        return on_half

    def _grid_terms(self, d: NDArray, gradient: bool, *, scale: float = 1.0):
        """Strain and bending energy from the grid derivatives, and their grid gradients.

        One compiled pass over the nodes (:func:`~spharm_mech.mechanics._shell_kernel.shell_terms`).

        Parameters
        ----------
        d : (6, 3, nθ, nφ) float
            Grid values of the :data:`DERIVS` of a surface ``z``.
        scale : float
            The shell is ``y = c₀₀ + scale (z − c₀₀)`` (1: ``z`` itself).

        Returns
        -------
        strain, bending : float
        grads : (6, 3, nθ, nφ) float or None
            ``∂E/∂(D z)`` for ``D`` in ``DERIVS[1:]`` in slots 1–5; slot 0 is zero (E does
            not depend on S itself).
        inner : float
            ``Σ ∂E/∂(D y)·(D y)`` (Pa·µm³), for the chain rule through ``scale``.
        """
        return shell_terms(
            d,
            self._node_fields,
            (self.material.shear_modulus, self.material.bulk_modulus),
            self.orientation,
            strain=self.include_strain,
            bending=self.include_bending,
            gradient=gradient,
            scale=scale,
        )


#: (S, S_θ, S_φ) × (x, y, z): +1 where the mirror image of a node carries the node's value,
#: −1 where its negative (y is odd; a φ derivative flips the parity), shaped for (3, 3, nθ, ·).
_MIRROR_SIGNS = np.array(
    [
        [1.0 if even == (phi_order == 0) else -1.0 for even in MIRROR_COORDINATE_PARITY]
        for phi_order in (0, 0, 1)
    ]
)[:, :, None, None]


def mirror_expand(d: NDArray[np.float64], n_phi: int) -> NDArray[np.float64]:
    """S, S_θ, S_φ of a mirror-symmetric shell on the full grid from the half grid.

    Parameters
    ----------
    d : (≥3, 3, nθ, nφ/2 + 1) float
        The half-grid derivative stack (:data:`DERIVS` order; only the first three read).
    n_phi : int
        Columns of the full grid (even).

    Returns
    -------
    (3, 3, nθ, nφ) float
        The node at −φ carries ± the value at φ (:data:`_MIRROR_SIGNS`).
    """
    half = d.shape[3]
    full = np.empty((3, *d.shape[1:3], n_phi))
    full[..., :half] = d[:3]
    full[..., half:] = _MIRROR_SIGNS * d[:3, ..., n_phi // 2 - 1 : 0 : -1]
    return full


def mirror_fold(grads: NDArray[np.float64]) -> NDArray[np.float64]:
    """Transpose of :func:`mirror_expand`: full-grid gradients (3, 3, nθ, nφ) onto the half
    grid (3, 3, nθ, nφ/2 + 1), each image's share added to its node."""
    n_phi = grads.shape[3]
    folded = grads[..., : n_phi // 2 + 1].copy()
    folded[..., 1 : n_phi // 2] += _MIRROR_SIGNS * grads[..., n_phi - 1 : n_phi // 2 : -1]
    return folded


def _check_mirror_symmetric(energy: ShellEnergy) -> None:
    """Refuse a mirror energy whose reference or node fields are not mirror-symmetric."""
    coeffs = energy.reference_coeffs
    odd = np.where(mirror_mask(energy.lmax), 0.0, coeffs)
    if np.abs(odd).max() > 1e-9 * np.abs(coeffs).max():
        raise ValueError("mirror energy: the reference shape is not mirror-symmetric")
    image = (-np.arange(energy.grid.n_phi)) % energy.grid.n_phi
    for name in ("preferred_curvature", "bending_scale", "stretch_scale", "curvature_spread"):
        field = getattr(energy, name)
        if np.abs(field - field[:, image]).max() > 1e-9 * max(np.abs(field).max(), 1e-300):
            raise ValueError(f"mirror energy: {name} is not mirror-symmetric on the grid")


def dot3(a: NDArray, b: NDArray) -> NDArray:
    """Pointwise dot product of component-major vector fields ``(3, ...)``."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross3(a: NDArray, b: NDArray, out: NDArray | None = None) -> NDArray:
    """Pointwise cross product of component-major vector fields ``(3, ...)``.

    ``np.cross`` on ``(..., 3)`` arrays was 1.3–1.8x slower here (strided components).
    """
    out = np.empty(np.broadcast_shapes(a.shape, b.shape)) if out is None else out
    np.subtract(a[1] * b[2], a[2] * b[1], out=out[0])
    np.subtract(a[2] * b[0], a[0] * b[2], out=out[1])
    np.subtract(a[0] * b[1], a[1] * b[0], out=out[2])
    return out


def volume(coeffs: NDArray[np.float64], grid: SHGrid, orientation: int, gradient: bool = True):
    """Enclosed volume ``(1/3)∮ S·n dA`` (µm³) and its coefficient gradient.

    The integrand ``S·(S_θ × S_φ)`` is a polynomial of degree ≤ 3·Lmax on the
    sphere, which the default grid (≥ 3(Lmax+1)/2 Gauss nodes) integrates exactly,
    so the constraint does not drift through quadrature error.
    """
    s, st, sp = grid.synthesize_stack(coeffs, ("value", "theta", "phi"))
    pw = grid.parameter_weights * (orientation / 3.0)
    cross = cross3(st, sp)
    value = float(np.vdot(s, cross * pw))
    if not gradient:
        return value, None
    grads = np.stack([cross * pw, cross3(sp, s) * pw, cross3(s, st) * pw])
    return value, grid.synthesize_adjoint_stack(grads, ("value", "theta", "phi"))


def area(coeffs: NDArray[np.float64], grid: SHGrid, gradient: bool = True):
    """Surface area ``∮ dA`` (µm²) and its coefficient gradient."""
    st, sp = grid.synthesize_stack(coeffs, ("theta", "phi"))
    cross = cross3(st, sp)
    W = np.sqrt(dot3(cross, cross))
    pw = grid.parameter_weights
    value = float(np.vdot(W, pw))
    if not gradient:
        return value, None
    unit = cross * (pw / W)
    grads = np.stack([cross3(sp, unit), cross3(unit, st)])
    return value, grid.synthesize_adjoint_stack(grads, ("theta", "phi"))
