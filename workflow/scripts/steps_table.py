"""Per-gamma-step metrics of a scenario (energies, volume error, membrane, checks) as CSV.

Calls :func:`spharm_mech.stages.scenario.steps_table` (``spharm-mech steps-table``)."""

from _common import positional_script


def run(summary: str, table: str, log=print) -> None:
    from spharm_mech.stages.scenario import steps_table

    steps_table(summary, table, log=log)


#: The positional input, also the rule's input of that name.
INPUT = ("summary", "a scenario's summary.json")

positional_script(__doc__, run, [INPUT], "table", globals(), output_help="output CSV")
