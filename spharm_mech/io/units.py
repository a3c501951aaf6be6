"""Unit names as files state them, converted to the package's µm and minutes.

Lengths: ``nm``, ``µm`` (also ``um``, ``micron``, ``microns``, ``micrometer``), ``mm``,
``cm``, ``m``; pixel-like names (``pixel``, ``px``, ``voxel``) are recognised but have no
length. Times: ``ms``, ``s`` (``sec``, ``second``), ``min``, ``h`` (``hr``, ``hour``);
``frame`` is recognised but has no duration. See :mod:`spharm_mech.conventions`.
"""

from __future__ import annotations

import re

import numpy as np

#: µm per unit, by lower-cased name (µ as micro sign U+00B5 or Greek mu U+03BC).
LENGTH_UNITS: dict[str, float] = {
    "nm": 1e-3,
    "nanometer": 1e-3,
    "nanometers": 1e-3,
    "nanometre": 1e-3,
    "um": 1.0,
    "\u00b5m": 1.0,
    "\u03bcm": 1.0,
    "micron": 1.0,
    "microns": 1.0,
    "micrometer": 1.0,
    "micrometers": 1.0,
    "micrometre": 1.0,
    "mm": 1e3,
    "millimeter": 1e3,
    "cm": 1e4,
    "m": 1e6,
}
#: Minutes per unit, by lower-cased name.
TIME_UNITS: dict[str, float] = {
    "ms": 1 / 60000,
    "s": 1 / 60,
    "sec": 1 / 60,
    "secs": 1 / 60,
    "second": 1 / 60,
    "seconds": 1 / 60,
    "min": 1.0,
    "mins": 1.0,
    "minute": 1.0,
    "minutes": 1.0,
    "h": 60.0,
    "hr": 60.0,
    "hrs": 60.0,
    "hour": 60.0,
    "hours": 60.0,
}
#: Names that mean "no physical length": image pixels or voxels.
PIXEL_NAMES = frozenset({"pixel", "pixels", "px", "pix", "voxel", "voxels"})

#: Longest side (µm) of a plausible embryo; outside this a warning suggests other units.
EMBRYO_EXTENT_UM = (20.0, 1500.0)


def clean_unit(text: str | None) -> str | None:
    """A stated unit without brackets and spaces (``"(micron)"`` → ``"micron"``), None if empty."""
    if text is None:
        return None
    s = re.sub(r"[\s()\[\]]", "", str(text))
    return s or None


def length_factor(unit: str | None) -> float | None:
    """µm per ``unit``, or None if the name is not a physical length (pixels, unknown)."""
    s = clean_unit(unit)
    return None if s is None else LENGTH_UNITS.get(s.lower())


def time_factor(unit: str | None) -> float | None:
    """Minutes per ``unit``, or None if it is not a physical duration (frames, unknown)."""
    s = clean_unit(unit)
    return None if s is None else TIME_UNITS.get(s.lower())


def is_pixel_unit(unit: str | None) -> bool:
    """True for pixel/voxel names."""
    s = clean_unit(unit)
    return s is not None and s.lower() in PIXEL_NAMES


def extent_warning(longest: float, what: str = "coordinates") -> str | None:
    """A warning if the longest side (in the assumed µm) is unlike an embryo's, else None.

    Parameters
    ----------
    longest : float
        Largest bounding-box side, in the units the data will be used in (µm).
    what : str
        Words for the message (``"mesh"``, ``"points"``).
    """
    lo, hi = EMBRYO_EXTENT_UM
    if not np.isfinite(longest) or longest <= 0:
        return None
    if longest > hi:
        return (
            f"{what}: longest side {longest:.4g} is larger than an embryo in um "
            f"(> {hi:g}); pixel/voxel or nm units? convert to um or give a scale"
        )
    if longest < lo:
        return (
            f"{what}: longest side {longest:.4g} is smaller than an embryo in um "
            f"(< {lo:g}); mm units? convert to um or give a scale"
        )
    return None
