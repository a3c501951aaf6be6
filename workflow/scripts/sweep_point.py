"""One sweep point: simulate it (as a scenario) and write one table row per gamma step; a
point whose checks fail is recorded in its table (``status`` ``violated``), not a failed job.

Stage :func:`spharm_mech.stages.sweep.run_point`; by hand ``spharm-mech sweep-point``
(the point's config from ``--config``, its labels from ``--label``).
"""

from _common import run_script


def _smk(s, log) -> None:
    from spharm_mech.stages.sweep import run_point

    simulation, labels = dict(s.params.simulation), dict(s.params.labels)
    files = (s.input.shape, s.output.run, s.output.table)
    run_point(*files, simulation, labels=labels, dt=float(s.params.dt), log=log)


run_script(__doc__, "sweep-point", _smk, globals())
