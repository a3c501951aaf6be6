"""The symmetry study (paper Fig. 4): reduced and a-p mirrored outlines x replicates.

Calls :func:`spharm_mech.stages.analysis.run_symmetry_study` (``spharm-mech symmetry``)
with the rule's ``symmetry`` block, ``dt`` (``analysis.dt``) and a scenario's mechanics
(material, gamma steps, solver, first activity event): by hand its simulation.yaml; from
Snakemake the config the rule passes, in memory (the stage records it in
symmetry/simulation.yaml). Writes replicates.csv, summary.csv, summary.json, symmetry.png.
"""

from pathlib import Path

from _common import load_params, run_script


def run(shape: str, simulation, out_dir: str, params: dict, log=print) -> None:
    from spharm_mech.analysis.config import SymmetryConfig
    from spharm_mech.stages.analysis import run_symmetry_study
    from spharm_mech.stages.config import config_from, given

    rest = dict(params)
    dt = {"dt": float(rest.pop("dt"))} if "dt" in rest else {}
    config = config_from(SymmetryConfig, rest, "symmetry")
    summary = run_symmetry_study(
        shape, out_dir, simulation=simulation, **given(config), **dt, log=log
    )
    log(summary.to_string())


def _args(p):
    p.add_argument("shape", help="a sample's canonical shape.shp3 (with gene fields)")
    p.add_argument("simulation", help="a scenario's simulation.yaml")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--params", help='JSON object or file, e.g. {"replicates": 2, "dt": 10}')


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.shape, a.simulation, a.output, load_params(a.params), log),
    lambda s, log: run(
        s.input.shape,
        dict(s.params.simulation),
        str(Path(s.output.summary).parent),
        {**s.params.symmetry, "dt": s.params.dt},
        log,
    ),
    globals(),
)
