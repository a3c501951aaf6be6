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


#: Measures :func:`converged_measures` checks, with the scale each change is relative to.
CONVERGED_KEYS = (
    "area",
    "volume",
    "mean_curvature_integral",
    "mean_curvature_squared_integral",
    "total_gaussian_curvature",
)
#: Default relative tolerance between successive grids.
CONVERGENCE_RTOL = 1e-10
#: Default cap on the θ nodes of the refinement (1024 × 2048 nodes, ~0.3 GB at L = 36).
MAX_THETA_NODES = 1024


@dataclass(frozen=True)
class ConvergedMeasures:
    """Integral measures on the first grid where they stopped changing.

    Attributes
    ----------
    measures : dict
        :meth:`SurfaceGeometry.measures` on the final grid.
    grid : SHGrid
        The final grid.
    converged : bool
        True if every measure of :data:`CONVERGED_KEYS` changed by at most ``rtol``
        (relative; ∮K/4π and ∮H² against their scales, see :func:`converged_measures`)
        between the last two grids.
    change : float
        Largest of those relative changes between the last two grids (NaN after one grid).
    tolerance : float
    history : list of dict
        Per grid: ``n_theta``, ``n_phi``, ``oversampling``, ``change`` (vs the previous).
    reason : str
        Why it did not converge ("" when it did).
    """

    measures: dict[str, float]
    grid: SHGrid
    converged: bool
    change: float
    tolerance: float
    history: list[dict]
    reason: str = ""

    def quadrature(self) -> dict:
        """JSON-ready description of the grid used and of the refinement."""
        out = {
            "n_theta": self.grid.n_theta,
            "n_phi": self.grid.n_phi,
            "oversampling": float(self.grid.oversampling),
            "converged": self.converged,
            "tolerance": self.tolerance,
            "change": self.change,
            "grids": [dict(h) for h in self.history],
        }
        if self.reason:
            out["reason"] = self.reason
        return out


def _relative_changes(new: dict, old: dict) -> dict[str, float]:
    """Relative change of each checked measure; scales keep near-zero ones meaningful.

    ∮H dA against sqrt(4π A) (its value on a sphere of that area), ∮H² dA against 4π (its
    lower bound on any closed surface), ∮K dA/4π absolutely (it is 1 for genus 0).
    """
    area = max(abs(new["area"]), 1e-300)
    scales = {
        "area": area,
        "volume": max(abs(new["volume"]), 1e-300),
        "mean_curvature_integral": max(
            abs(new["mean_curvature_integral"]), np.sqrt(4 * np.pi * area)
        ),
        "mean_curvature_squared_integral": max(
            abs(new["mean_curvature_squared_integral"]), 4 * np.pi
        ),
        "total_gaussian_curvature": 1.0,
    }
    return {k: abs(new[k] - old[k]) / scales[k] for k in CONVERGED_KEYS}


def converged_measures(
    coeffs: NDArray[np.float64],
    lmax: int,
    *,
    rtol: float = CONVERGENCE_RTOL,
    oversampling: float | None = None,
    max_theta: int = MAX_THETA_NODES,
) -> ConvergedMeasures:
    """Integral measures on a quadrature grid refined until they are converged.

    Starts on the default grid (``oversampling`` 3, at least 48 θ nodes) and doubles the
    oversampling (θ and φ nodes) until area, volume, ∮H dA, ∮H² dA and ∮K dA/4π change by
    at most ``rtol`` between successive grids. The Gauss–Legendre error falls
    exponentially with the nodes for these smooth integrands, so the change between two
    grids bounds the error of the coarser; the result of the finer is returned. A shape
    with detail much finer than its degree suggests (a flat rim, or a parameterisation that
    is nearly singular, area element close to zero, as in a deep fold squeezed into few
    nodes) needs many nodes; past ``max_theta`` the function stops and says so.

    Parameters
    ----------
    coeffs : ((Lmax+1)², 3) float
        Coordinate coefficients (any length unit).
    lmax : int
        Degree of the series.
    rtol : float
        Tolerance between successive grids (relative; see :func:`_relative_changes`).
    oversampling : float, optional
        Starting θ nodes per (Lmax+1) (default
        :data:`~spharm_mech.sh.transform.DEFAULT_OVERSAMPLING`).
    max_theta : int
        Largest number of θ nodes tried.

    Returns
    -------
    ConvergedMeasures
    """
    import scipy.fft

    from spharm_mech.sh.transform import DEFAULT_OVERSAMPLING

    grid = SHGrid(lmax, oversampling=float(oversampling or DEFAULT_OVERSAMPLING))
    history: list[dict] = []
    previous, change, worst = None, float("nan"), ""
    while True:
        with np.errstate(all="ignore"):
            measures = surface_geometry(coeffs, grid).measures()
        entry = {"n_theta": grid.n_theta, "n_phi": grid.n_phi, "oversampling": grid.oversampling}
        history.append(entry)
        if not all(np.isfinite(measures[k]) for k in CONVERGED_KEYS):
            entry["change"] = float("nan")
            reason = (
                f"non-finite measures on the {grid.n_theta}x{grid.n_phi} grid: the surface is "
                "degenerate (zero area element at a node)"
            )
            return ConvergedMeasures(measures, grid, False, float("nan"), rtol, history, reason)
        if previous is not None:
            changes = _relative_changes(measures, previous)
            worst = max(changes, key=changes.get)
            change = changes[worst]
        entry["change"] = change
        if previous is not None and change <= rtol:
            return ConvergedMeasures(measures, grid, True, change, rtol, history)
        n_next = 2 * grid.n_theta  # doubling θ (and φ) nodes
        if n_next > max_theta:
            if previous is None:
                reason = f"the cap of {max_theta} theta nodes leaves no finer grid to compare with"
            else:
                reason = (
                    f"not converged to {rtol:g} with {grid.n_theta} theta nodes (cap "
                    f"{max_theta}): {worst} changes by {change:.1e} between the last two grids; "
                    "the surface has detail finer than that grid (high curvature or a nearly "
                    "singular parameterisation): raise the cap (measure --max-theta)"
                )
            return ConvergedMeasures(measures, grid, False, change, rtol, history, reason)
        previous = measures
        grid = SHGrid(
            lmax,
            n_theta=n_next,
            n_phi=2 * scipy.fft.next_fast_len(n_next),
            oversampling=n_next / (lmax + 1),
        )
