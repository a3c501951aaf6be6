"""One-row CSV of a shape's measures: area, volume, curvature integrals, reduced volume,
and the quadrature grid they converged on (n_theta, n_phi, oversampling)."""

from _common import run_script


def run(shape: str, table: str, log=print) -> None:
    import pandas as pd

    from spharm_mech.io.shp3 import read_shp3

    s = read_shp3(shape)
    # on a grid refined until the measures converge (spharm_mech.surface.geometry)
    measured = s.measure_converged()
    q = measured.pop("quadrature")
    row = {k: v for k, v in measured.items() if k != "fields"}
    row["n_fields"] = len(s.fields)
    row.update(n_theta=q["n_theta"], n_phi=q["n_phi"], oversampling=q["oversampling"])
    row["quadrature_converged"] = q["converged"]
    if not q["converged"]:
        log(f"warning: {shape}: {q['reason']}")
    pd.DataFrame([row]).to_csv(table, index=False, float_format="%.12g")
    log(f"measured {shape}: {row}")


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
