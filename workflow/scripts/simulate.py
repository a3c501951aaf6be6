"""Gamma-stepped shell mechanics of one scenario on a canonical shape: the activity shape,
one folder per gamma step and ``summary.json`` (written last); the scenario's simulation
config is passed in memory and recorded as ``simulation.yaml``. A violated constraint
makes the script fail, so Snakemake keeps no output.

Stage :func:`spharm_mech.stages.simulate.simulate_shape`; by hand ``spharm-mech simulate``
(the config from ``--config``).
"""

import os

from _common import run_script


def _smk(s, log) -> None:
    from spharm_mech.stages.simulate import simulate_shape

    shape, outdir = s.input.shape, os.path.dirname(s.output.summary)
    summary = simulate_shape(shape, outdir, simulation=dict(s.params.simulation), log=log)
    if summary["status"] != "ok":
        raise RuntimeError(f"simulate {shape} -> {outdir}: {summary['error']}")
    log(f"simulation: {len(summary['steps'])} steps in {outdir}")


run_script(__doc__, "simulate", _smk, globals())
