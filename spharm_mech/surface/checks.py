"""Load-time sanity of a shape's geometry: one place, used by every reader of ``.shp3``.

A shape whose coefficients are all zero (or only c₀₀: a point), a flat disc, or
coefficients so large that the integrals overflow has no meaningful area,
volume, normal or curvature. Left alone it flows through as NaN (``measure``
printing ``NaN``, meshes with NaN curvature, solver failures deep in
``simulate``); refusing it at load time gives one clear line instead.
"""

from __future__ import annotations

import numpy as np

from spharm_mech.errors import InputError

#: Reduced volume 6√π V / A^{3/2} (1 for a sphere, ~0.9 for an embryo) below which a
#: shape counts as flat: a disc of radius R would need a thickness below ~1e-6 R.
MIN_REDUCED_VOLUME = 1e-6


def check_geometry(shape, source: str) -> None:
    """Raise :class:`InputError` if ``shape`` is geometrically degenerate.

    Evaluated on the shape's default quadrature grid: the area and volume must be
    finite and positive (volume not negligible against area^{3/2}), and the
    normal and mean curvature finite at every node.

    Parameters
    ----------
    shape : SHShape
        Coefficients ``((Lmax+1)², 3)`` in µm.
    source : str
        File (or description) named in the message.

    Raises
    ------
    InputError
        One line: ``<source>: degenerate shape: <what>``.
    """
    with np.errstate(all="ignore"):  # the NaNs are what we look for
        geo = shape.geometry()
        area = geo.area
        if not np.isfinite(area):
            raise InputError(
                f"{source}: degenerate shape: the surface area overflows "
                f"(coefficients up to {np.abs(shape.coeffs).max():.3g} um)"
            )
        if not area > 0.0:
            raise InputError(
                f"{source}: degenerate shape: zero surface area (all x, y, z coefficients "
                "but c00 are zero: a point)"
            )
        bad = ~np.isfinite(geo.normal).all(axis=-1) | ~np.isfinite(geo.mean_curvature)
        if bad.any():
            raise InputError(
                f"{source}: degenerate shape: normal or curvature undefined at {int(bad.sum())} "
                f"of {bad.size} surface points (the parameterisation collapses there)"
            )
        volume = geo.volume
        if not np.isfinite(volume):
            raise InputError(f"{source}: degenerate shape: the enclosed volume is not finite")
        reduced = 6.0 * np.sqrt(np.pi) * volume / area**1.5
        if not reduced > MIN_REDUCED_VOLUME:
            raise InputError(
                f"{source}: degenerate shape: enclosed volume {volume:.3g} um^3 for area "
                f"{area:.3g} um^2 (flat: reduced volume {reduced:.2g})"
            )
