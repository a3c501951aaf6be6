"""Differential geometry of an SH surface on a quadrature grid (Supplementary Note 3).

All quantities are evaluated at the nodes of an :class:`~spharm_mech.sh.transform.SHGrid`
(Gauss–Legendre in cos θ, uniform in φ; no node at a pole), so the
``1/sin θ`` factors of the parameterisation never divide by zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from spharm_mech.sh.transform import SHGrid


@dataclass(frozen=True)
class SurfaceGeometry:
    """Geometry of a parametric surface ``S(θ, φ)`` at grid nodes.

    Arrays are ``(nθ, nφ)`` (scalars) or ``(nθ, nφ, 3)`` (vectors), lengths in
    the shape's units (µm for embryos).

    Attributes
    ----------
    grid : SHGrid
    position, s_theta, s_phi, s_tt, s_tp, s_pp : (nθ, nφ, 3)
        ``S`` and its first and second partial derivatives.
    normal : (nθ, nφ, 3)
        Unit outward normal, whatever the parameterisation's handedness.
    orientation : int
        +1 if ``S_θ × S_φ`` points outward, −1 otherwise.
    area_element : (nθ, nφ)
        ``|S_θ × S_φ| = sqrt(EG − F²)`` (area per dθ dφ).
    E, F, G : (nθ, nφ)
        First fundamental form ``S_θ·S_θ, S_θ·S_φ, S_φ·S_φ``.
    L, M, N : (nθ, nφ)
        Second fundamental form ``S_θθ·n, S_θφ·n, S_φφ·n`` with the outward n.
    mean_curvature : (nθ, nφ)
        ``H = (κ1 + κ2)/2``, +1/R on a sphere of radius R.
    gaussian_curvature : (nθ, nφ)
        ``K = (LN − M²)/(EG − F²)``.
    area_weights : (nθ, nφ)
        Quadrature weights of dA: ``∮ f dA ≈ Σ f·area_weights``.
    """

    grid: SHGrid
    position: NDArray[np.float64]
    s_theta: NDArray[np.float64]
    s_phi: NDArray[np.float64]
    s_tt: NDArray[np.float64]
    s_tp: NDArray[np.float64]
    s_pp: NDArray[np.float64]
    normal: NDArray[np.float64]
    orientation: int
    area_element: NDArray[np.float64]
    E: NDArray[np.float64]
    F: NDArray[np.float64]
    G: NDArray[np.float64]
    L: NDArray[np.float64]
    M: NDArray[np.float64]
    N: NDArray[np.float64]
    mean_curvature: NDArray[np.float64]
    gaussian_curvature: NDArray[np.float64]
    area_weights: NDArray[np.float64]

    def integrate(self, values: NDArray[np.float64]) -> float | NDArray[np.float64]:
        """``∮ f dA`` of ``(nθ, nφ, ...)`` grid values."""
        return np.tensordot(self.area_weights, values, axes=([0, 1], [0, 1]))

    @property
    def area(self) -> float:
        """Total surface area."""
        return float(self.area_weights.sum())

    @property
    def volume(self) -> float:
        """Enclosed volume ``(1/3) ∮ S·n dA`` (positive)."""
        return float(self.integrate(np.einsum("ijk,ijk->ij", self.position, self.normal)) / 3.0)

    def measures(self) -> dict[str, float]:
        """Integral shape measures.

        Returns
        -------
        dict
            ``area``, ``volume``, ``mean_curvature_integral`` (∮H dA),
            ``mean_curvature_squared_integral`` (∮H² dA), ``willmore``
            (∮H² dA / 4π; 1 for a sphere), ``total_gaussian_curvature``
            (∮K dA / 4π; 1 for genus 0), ``reduced_volume`` (6√π V / A^{3/2}).
        """
        area = self.area
        volume = self.volume
        h2 = float(self.integrate(self.mean_curvature**2))
        return {
            "area": area,
            "volume": volume,
            "mean_curvature_integral": float(self.integrate(self.mean_curvature)),
            "mean_curvature_squared_integral": h2,
            "willmore": h2 / (4.0 * np.pi),
            "total_gaussian_curvature": float(self.integrate(self.gaussian_curvature))
            / (4.0 * np.pi),
            "reduced_volume": float(6.0 * np.sqrt(np.pi) * volume / area**1.5),
        }


def _dot(a: NDArray, b: NDArray) -> NDArray:
    return np.einsum("...k,...k->...", a, b)


def local_geometry(
    s_theta: NDArray, s_phi: NDArray, s_tt: NDArray, s_tp: NDArray, s_pp: NDArray, orientation: int
) -> dict[str, NDArray[np.float64]]:
    """Normals, fundamental forms and curvatures from partial derivatives.

    Parameters
    ----------
    s_theta, s_phi, s_tt, s_tp, s_pp : (..., 3) float
        First and second partial derivatives of S at any set of points.
    orientation : {+1, −1}
        +1 if ``S_θ × S_φ`` points outward.

    Returns
    -------
    dict of (...) or (..., 3) float
        ``normal`` (outward unit), ``area_element``, ``E, F, G, L, M, N``,
        ``mean_curvature`` (+1/R on a sphere), ``gaussian_curvature``.
    """
    cross = np.cross(s_theta, s_phi)
    area_element = np.linalg.norm(cross, axis=-1)
    normal = orientation * cross / area_element[..., None]
    E, F, G = _dot(s_theta, s_theta), _dot(s_theta, s_phi), _dot(s_phi, s_phi)
    L, M, N = _dot(s_tt, normal), _dot(s_tp, normal), _dot(s_pp, normal)
    det_first = E * G - F * F
    # with an outward normal the textbook (EN + GL − 2FM)/2(EG−F²) is −1/R on a sphere;
    # the project's sign makes it +1/R (conventions)
    return {
        "normal": normal,
        "area_element": area_element,
        "E": E,
        "F": F,
        "G": G,
        "L": L,
        "M": M,
        "N": N,
        "mean_curvature": -(E * N + G * L - 2.0 * F * M) / (2.0 * det_first),
        "gaussian_curvature": (L * N - M * M) / det_first,
    }


def parameterisation_orientation(
    position: NDArray, s_theta: NDArray, s_phi: NDArray, grid: SHGrid
) -> int:
    """+1 if ``S_θ × S_φ`` points outward (positive signed volume), else −1."""
    signed_volume = np.sum(_dot(position, np.cross(s_theta, s_phi)) * grid.parameter_weights)
    return 1 if signed_volume >= 0 else -1


def surface_geometry(coeffs: NDArray[np.float64], grid: SHGrid) -> SurfaceGeometry:
    """Evaluate the geometry of the surface with coordinate coefficients ``coeffs``.

    Parameters
    ----------
    coeffs : (ncoef, 3) float
        SH coefficients of x, y, z.
    grid : SHGrid
        Quadrature grid (its Lmax must be ≥ the series degree).

    Returns
    -------
    SurfaceGeometry
    """
    d = grid.synthesize_many(coeffs, ("value", "theta", "phi", "theta2", "thetaphi", "phi2"))
    orientation = parameterisation_orientation(d["value"], d["theta"], d["phi"], grid)
    local = local_geometry(d["theta"], d["phi"], d["theta2"], d["thetaphi"], d["phi2"], orientation)
    return SurfaceGeometry(
        grid=grid,
        position=d["value"],
        s_theta=d["theta"],
        s_phi=d["phi"],
        s_tt=d["theta2"],
        s_tp=d["thetaphi"],
        s_pp=d["phi2"],
        orientation=orientation,
        area_weights=local["area_element"] * grid.parameter_weights,
        **local,
    )
