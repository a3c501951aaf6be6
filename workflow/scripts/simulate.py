"""Gamma-stepped shell mechanics of one scenario on a canonical shape.

Writes the scenario's full simulation config (``simulation.yaml``, the exact
input of :func:`spharm_mech.stages.simulate.simulate_shape`), then the
activity shape, one folder per gamma step and ``summary.json`` (written last).
A violated constraint makes the script fail, so Snakemake keeps no output.
"""

from _common import load_params, run_script


def run(shape: str, outdir: str, sim: dict, log=print) -> dict:
    from pathlib import Path

    import yaml

    from spharm_mech.stages.simulate import simulate_shape

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    config_path = out / "simulation.yaml"
    config_path.write_text(yaml.safe_dump(sim, sort_keys=False))
    summary = simulate_shape(shape, out, config_path=config_path, log=log)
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
