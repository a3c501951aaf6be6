"""Per-gamma-step metrics of a scenario (energies, volume error, membrane, checks) as CSV.

Calls :func:`spharm_mech.stages.scenario.steps_table` (``spharm-mech steps-table``)."""

from _common import run_script


def run(summary: str, table: str, log=print) -> None:
    from spharm_mech.stages.scenario import steps_table

    steps_table(summary, table, log=log)


def _args(p):
    p.add_argument("summary", help="a scenario's summary.json")
    p.add_argument("-o", "--output", required=True, help="output CSV")


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.summary, a.output, log),
    lambda s, log: run(s.input.summary, s.output.table, log),
    globals(),
)
