"""Stage 3, *parameterize*: bijective low-area-distortion maps of genus-0 meshes onto the sphere.

Main entry point :func:`parameterize_sphere`; quality report :func:`map_quality`.
See :mod:`spharm_mech.parameterize.spherical` for the method and its rationale.
"""

from .quality import map_quality
from .spherical import SphericalMap, parameterize_sphere, sphere_angles

__all__ = ["SphericalMap", "map_quality", "parameterize_sphere", "sphere_angles"]
