"""Gamma-stepped shell mechanics of one scenario on a canonical shape.

Passes the scenario's full simulation config in memory to
:func:`spharm_mech.stages.simulate.simulate_shape`, which records it as
``simulation.yaml`` and writes the activity shape, one folder per gamma step and
``summary.json`` (written last). A violated constraint makes the script fail, so
Snakemake keeps no output.
"""

from _common import load_params, run_script


def run(shape: str, outdir: str, sim: dict, log=print) -> dict:
    from spharm_mech.stages.simulate import simulate_shape

    summary = simulate_shape(shape, outdir, simulation=sim, log=log)
    if summary["status"] != "ok":
        raise RuntimeError(f"simulate {shape} -> {outdir}: {summary['error']}")
    log(f"simulation: {len(summary['steps'])} steps in {outdir}")
    return summary


def _args(p):
    p.add_argument("shape", help="canonical .shp3 with the genes the events need")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--params", help="simulation config: JSON object or a YAML/JSON file")


def _smk(s, log):
    import os

    run(s.input.shape, os.path.dirname(s.output.summary), dict(s.params.simulation), log)


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.shape, a.output, load_params(a.params), log),
    _smk,
    globals(),
)
