"""The symmetry study (paper Fig. 4): reduced and a-p mirrored outlines x replicates.

Calls :func:`spharm_mech.stages.analysis.run_symmetry_study` (``spharm-mech symmetry``)
with the rule's ``symmetry`` block, ``dt`` (``analysis.dt``) and a scenario's mechanics
(material, gamma steps, solver, first activity event): by hand its simulation.yaml; from
Snakemake the config the rule passes, in memory (the stage records it in
symmetry/simulation.yaml). Writes replicates.csv, summary.csv, summary.json, symmetry.png.
"""

from _common import output_folder, positional_script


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


def _smk(s, log) -> None:
    params = {**s.params.symmetry, "dt": s.params.dt}
    out_dir = output_folder(s.output.summary)
    run(s.input.shape, dict(s.params.simulation), out_dir, params, log)


positional_script(
    __doc__,
    run,
    [
        ("shape", "a sample's canonical shape.shp3 (with gene fields)"),
        ("simulation", "a scenario's simulation.yaml"),
    ],
    _smk,
    globals(),
    params_help='JSON object or file, e.g. {"replicates": 2, "dt": 10}',
)
