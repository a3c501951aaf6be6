"""Per-gamma-step metrics of a scenario (energies, volume error, membrane, checks) as CSV.

Stage :func:`spharm_mech.stages.scenario.steps_table`; by hand ``spharm-mech steps-table``.
"""

from _common import run_script


def _smk(s, log) -> None:
    from spharm_mech.stages.scenario import steps_table

    steps_table(s.input.summary, s.output.table, log=log)


run_script(__doc__, "steps-table", _smk, globals())
