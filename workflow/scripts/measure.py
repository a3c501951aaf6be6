"""One-row CSV of a shape's measures: area, volume, curvature integrals, reduced volume."""

from _common import run_script


def run(shape: str, table: str, log=print) -> None:
    import pandas as pd

    from spharm_mech.io.shp3 import read_shp3

    s = read_shp3(shape)
    row = {k: v for k, v in s.measure().items() if k != "fields"}
    row["n_fields"] = len(s.fields)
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
