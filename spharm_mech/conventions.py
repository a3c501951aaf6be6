"""The project's conventions, stated once.

Everything else imports from here; conversions to other conventions happen
only at I/O borders (see :mod:`spharm_mech.io.shp3`).

Units
    Lengths in µm, time in minutes, stresses/moduli in Pa. Gene values are
    normalised to [0, 1] before they are used for activity maps.

Spherical harmonics (Supplementary Note 1 of Khairy et al. 2018)
    Real basis ``y_LK(θ, φ) = P̄_L|K|(cos θ) cos(K φ)`` for K ≥ 0 and
    ``P̄_L|K|(cos θ) sin(|K| φ)`` for K < 0, where ``P̄`` carries the 4π
    ("geodesy", Heiskanen–Moritz) normalisation
    ``P̄_LK = sqrt((2 − δ_K0)(2L + 1)(L − K)!/(L + K)!) P_LK`` and *no*
    Condon–Shortley phase. Hence ``∮ y_LK² dΩ = 4π``.
    θ ∈ [0, π] is the polar angle from +u_z on the parameter sphere and φ the
    azimuth, so the unit parameter sphere is ``u = (sinθ cosφ, sinθ sinφ, cosθ)``
    and ``y_11 = √3 u_x``, ``y_1,−1 = √3 u_y``, ``y_10 = √3 u_z``.
    Coefficient index ``L² + L + K`` (L = 0..Lmax, K = −L..L), the row order
    of ``.shp3`` files.

Curvature and normals
    Normals point outward whatever the handedness of the parameterisation.
    Mean curvature ``H = (κ1 + κ2)/2`` with a sphere of radius R having
    ``H = +1/R``. The original SPHARM-MECH reports −1/R: convert when
    comparing.

Canonical embryo frame (after ``align``)
    x = anterior–posterior (long axis; parameter polar axis u_z),
    y = left–right (u_y; the sagittal mirror plane is y = 0, i.e. φ → −φ),
    z = dorsal–ventral (u_x). In the canonical pose the L = 1 part of the
    surface is ``x = a u_z, y = b u_y, z = c u_x`` with a, b, c > 0.
    This matches the BDTNP atlas axes (x a-p, y l-r, z d-v).

The original's files (only at the ``.shp3`` border)
    Legendre values carry the Condon–Shortley phase, so a coefficient with
    odd |K| changes sign between their files and ours. Their embryo frame is
    x ← +c(1,−1) (left–right), y ← −c(1,0) (long axis), z ← −c(1,1).
"""

from __future__ import annotations

#: Name of each embryo axis in the canonical frame.
CANONICAL_AXES: dict[str, str] = {
    "x": "anterior-posterior",
    "y": "left-right",
    "z": "dorsal-ventral",
}

#: Index of the parameter-sphere unit vector component (u_x, u_y, u_z) that
#: carries each object axis at L = 1 in the canonical pose.
CANONICAL_PARAMETER_AXIS: dict[str, int] = {"x": 2, "y": 1, "z": 0}

#: The SH normalisation, named for sidecars and error messages.
SH_NORMALISATION = "4pi-geodesy, no Condon-Shortley phase"
LENGTH_UNIT = "um"
TIME_UNIT = "min"
STRESS_UNIT = "Pa"


def coefficient_index(degree, order):
    """Flat coefficient index ``L² + L + K`` for degree L and order K (arrays ok)."""
    return degree * degree + degree + order


def n_coefficients(lmax: int) -> int:
    """Number of coefficients ``(Lmax + 1)²`` of a series truncated at ``lmax``."""
    return (lmax + 1) ** 2


def lmax_from_count(count: int) -> int:
    """Inverse of :func:`n_coefficients`; raises ``ValueError`` if ``count`` is no square."""
    lmax = int(round(count**0.5)) - 1
    if lmax < 0 or (lmax + 1) ** 2 != count:
        raise ValueError(f"{count} coefficients is not (Lmax+1)^2 for any Lmax")
    return lmax
