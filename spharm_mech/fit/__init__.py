"""Stage *fit*: SH coefficients of a parameterised mesh and its fields, then alignment.

Entry points: :func:`~spharm_mech.fit.lsq.fit_sh` (scattered samples),
:func:`~spharm_mech.fit.pipeline.fit_mesh` (a parameterised mesh),
:func:`~spharm_mech.fit.pipeline.align_shape` (canonical pose with its fields),
:func:`~spharm_mech.fit.convergence.convergence_study` (error vs Lmax). The whole
chain from points or a mesh is :mod:`spharm_mech.stages.chain`.
"""
