"""spharm-mech: whole-embryo thin-shell mechanics on spherical-harmonics surfaces.

A Python reimplementation of SPHARM-MECH (Khairy et al., Biophys J 2018).
Conventions (units, SH normalisation, index order, curvature sign, frames)
are stated once, in :mod:`spharm_mech.conventions`.
"""

__version__ = "0.1.0"
