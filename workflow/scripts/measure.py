"""One-row CSV of a shape's measures: area, volume, curvature integrals, reduced volume,
and the quadrature grid they converged on (n_theta, n_phi, oversampling).

Calls :func:`spharm_mech.stages.shapes.measure_shape` (``spharm-mech measure --csv``)."""

from _common import positional_script


def run(shape: str, table: str, log=print) -> None:
    from spharm_mech.stages.shapes import measure_shape

    measure_shape(shape, table, log=log)


#: The positional input, also the rule's input of that name.
INPUT = ("shape", "a .shp3 file")

positional_script(__doc__, run, [INPUT], "table", globals(), output_help="output CSV")
