"""One-row CSV of a shape's measures: area, volume, curvature integrals, reduced volume,
and the quadrature grid they converged on (n_theta, n_phi, oversampling).

Calls :func:`spharm_mech.stages.shapes.measure_shape` (``spharm-mech measure --csv``)."""

from _common import run_script


def run(shape: str, table: str, log=print) -> None:
    from spharm_mech.stages.shapes import measure_shape

    measure_shape(shape, table, log=log)


def _args(p):
    p.add_argument("shape", help="a .shp3 file")
    p.add_argument("-o", "--output", required=True, help="output CSV")


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.shape, a.output, log),
    lambda s, log: run(s.input.shape, s.output.table, log),
    globals(),
)
