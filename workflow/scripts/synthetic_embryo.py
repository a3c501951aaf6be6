"""Write the embedded synthetic embryo: the true shape (.shp3 + sidecar) and its nuclei CSV.

The same as ``spharm-mech synthetic`` (plus the gene-noise option); the nuclei
are the workflow's input to from-points, the shape is the truth to compare with.
"""

from _common import load_params, run_script


def run(shape: str, nuclei: str, params: dict, log=print) -> None:
    from spharm_mech.io.shp3 import write_shp3
    from spharm_mech.synthetic.embryo import synthetic_embryo

    embryo = synthetic_embryo(
        lmax=int(params.get("lmax", 36)),
        n_nuclei=int(params.get("n_nuclei", 6000)),
        seed=int(params.get("seed", 0)),
        noise=float(params.get("noise", 0.03)),
    )
    write_shp3(embryo.shape, shape)
    embryo.nuclei.to_csv(nuclei, index=False, float_format="%.6f")
    log(f"synthetic embryo {params}: {shape}, {len(embryo.nuclei)} nuclei in {nuclei}")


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
