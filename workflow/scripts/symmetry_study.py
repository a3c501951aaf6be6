"""The symmetry study (paper Fig. 4): reduced and a-p mirrored outlines x replicates.

Uses a scenario's simulation config (material, gamma steps, solver, first activity
event): its simulation.yaml by hand; from Snakemake, the config the rule passes (written
to symmetry/simulation.yaml).
Writes replicates.csv, summary.csv, summary.json and symmetry.png into the output folder.
"""

from pathlib import Path

from _common import load_params, run_script


def run(shape: str, simulation: str, out_dir: str, params: dict, log=print) -> None:
    from spharm_mech.stages.analysis import run_symmetry_study

    summary = run_symmetry_study(
        shape,
        out_dir,
        config_path=simulation,
        n_replicates=int(params.get("replicates", 6)),
        lmax=int(params.get("lmax", 8)),
        perturbation=float(params.get("perturbation", 0.5)),
        symmetric_activity=bool(params.get("symmetric_activity", True)),
        seed=int(params.get("seed", 0)),
        log=log,
    )
    log(summary.to_string())


def _args(p):
    p.add_argument("shape", help="a sample's canonical shape.shp3 (with gene fields)")
    p.add_argument("simulation", help="a scenario's simulation.yaml")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--params", help='JSON object or file, e.g. {"replicates": 2}')


def _from_snakemake(s, log):
    import yaml

    # the exact mechanics of the study, next to its results
    Path(s.output.simulation).write_text(yaml.safe_dump(dict(s.params.simulation), sort_keys=False))
    run(
        s.input.shape,
        s.output.simulation,
        str(Path(s.output.summary).parent),
        dict(s.params.symmetry),
        log,
    )


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.shape, a.simulation, a.output, load_params(a.params), log),
    _from_snakemake,
    globals(),
)
