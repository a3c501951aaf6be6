"""Stage *fit*: SH coefficients of a parameterised mesh and its fields, then alignment.

Entry points: :func:`~spharm_mech.fit.lsq.fit_sh` (scattered samples),
:func:`~spharm_mech.fit.pipeline.fit_mesh` (a parameterised mesh),
:func:`~spharm_mech.fit.pipeline.shape_from_points` and
:func:`~spharm_mech.fit.pipeline.shape_from_mesh` (whole chains),
:func:`~spharm_mech.fit.convergence.convergence_study` (error vs Lmax).
"""
