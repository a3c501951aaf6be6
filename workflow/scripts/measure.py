"""One-row CSV of a shape's measures: area, volume, curvature integrals, reduced volume,
and the quadrature grid they converged on (n_theta, n_phi, oversampling).

Stage :func:`spharm_mech.stages.shapes.measure_shape`; by hand ``spharm-mech measure``
(the table with ``--csv``).
"""

from _common import run_script


def _smk(s, log) -> None:
    from spharm_mech.stages.shapes import measure_shape

    measure_shape(s.input.shape, s.output.table, log=log)


run_script(__doc__, "measure", _smk, globals())
