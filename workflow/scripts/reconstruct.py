"""Points (+ genes), a mesh or an SH shape -> aligned SH shape (.shp3 + json).

Calls :func:`spharm_mech.stages.shapes.reconstruct_sample` (``spharm-mech reconstruct``)
with a :class:`~spharm_mech.fit.config.ReconstructConfig` built from the params mapping.
"""

from _common import load_params, run_script


def run(output: str, params: dict, inputs: dict, log=print) -> None:
    from spharm_mech.fit.config import ReconstructConfig
    from spharm_mech.stages.config import config_from
    from spharm_mech.stages.shapes import reconstruct_sample

    config = config_from(ReconstructConfig, params, "reconstruct")
    sources = {k: inputs.get(k) for k in ("points", "genes", "mesh", "shape")}
    reconstruct_sample(output, config, **sources, log=log)


def _args(p):
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--points", help="nuclei table / BDTNP geometry.txt / PLY points")
    src.add_argument("--mesh", help="triangle mesh (PLY/OBJ/STL/OFF)")
    src.add_argument("--shape", help="an SH shape (.shp3 [+ .json sidecar]): align only")
    p.add_argument("--genes", help="separate gene table (BDTNP dge.txt)")
    p.add_argument("-o", "--output", required=True, help="output .shp3")
    p.add_argument("--params", help="JSON object of ReconstructConfig keys (default: its defaults)")


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.output, load_params(a.params), vars(a), log),
    lambda s, log: run(s.output.shape, dict(s.params.reconstruct), dict(s.input.items()), log),
    globals(),
)
