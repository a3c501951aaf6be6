"""One sweep point: simulate it (as a scenario) and write one table row per gamma step.

Calls :func:`spharm_mech.stages.sweep.run_point` (``spharm-mech sweep-point`` too); a point
whose checks fail is recorded in its table (``status`` ``violated``), not a failed job.
"""

from _common import load_params, run_script


def run(shape: str, table: str, run_dir: str, params: dict, log=print) -> None:
    from spharm_mech.stages.config import PredictConfig
    from spharm_mech.stages.sweep import run_point

    run_point(
        shape,
        run_dir,
        table,
        params["simulation"],
        labels=params.get("labels", {}),
        dt=float(params.get("dt", PredictConfig.dt)),  # the analysis block's dt
        log=log,
    )


def _args(p):
    p.add_argument("shape", help="canonical .shp3 with the genes the events need")
    p.add_argument("-o", "--output", required=True, help="the point's table (CSV)")
    p.add_argument("--run", required=True, help="folder of the point's simulation")
    p.add_argument(
        "--params",
        required=True,
        help="JSON/YAML: simulation (the point's config), labels (leading columns), dt",
    )


def _smk(s, log):
    params = {
        "simulation": dict(s.params.simulation),
        "labels": dict(s.params.labels),
        "dt": s.params.dt,
    }
    run(s.input.shape, s.output.table, s.output.run, params, log)


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.shape, a.output, a.run, load_params(a.params), log),
    _smk,
    globals(),
)
