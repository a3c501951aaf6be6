"""Write the embedded synthetic embryo: the true shape (.shp3 + sidecar) and its nuclei CSV.

Calls :func:`spharm_mech.stages.shapes.write_synthetic_embryo` (``spharm-mech synthetic``)
with the rule's ``synthetic`` block; the nuclei are the workflow's input to from-points,
the shape is the truth to compare with.
"""

from _common import load_params, run_script


def run(shape: str, nuclei: str, params: dict, log=print) -> None:
    from spharm_mech.stages.config import SyntheticConfig, config_from
    from spharm_mech.stages.shapes import write_synthetic_embryo

    config = config_from(SyntheticConfig, params, "synthetic")
    write_synthetic_embryo(shape, nuclei, config, log=log)


def _args(p):
    p.add_argument("--shape", required=True, help="output .shp3 (the truth)")
    p.add_argument("--nuclei", required=True, help="output nuclei CSV")
    p.add_argument("--params", help='JSON, e.g. {"lmax": 36, "n_nuclei": 6000, "seed": 0}')


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.shape, a.nuclei, load_params(a.params), log),
    lambda s, log: run(s.output.shape, s.output.nuclei, dict(s.params.synthetic), log),
    globals(),
)
