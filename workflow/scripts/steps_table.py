"""Per-gamma-step metrics of a scenario (energies, volume error, membrane, checks) as CSV."""

from _common import run_script


def run(summary: str, table: str, log=print) -> None:
    import json

    import pandas as pd

    data = json.loads(open(summary).read())
    rows = []
    for step in data["steps"]:
        row = {"step": step["folder"], "gamma": step["gamma"]}
        row.update({f"energy_{k}": v for k, v in step["energy"].items()})
        for key in (
            "volume_error",
            "max_membrane_penetration",
            "self_intersecting",
            "evaluations",
            "termination",
            "converged",
            "wall_time",
        ):
            row[key] = step.get(key)
        rows.append(row)
    pd.DataFrame(rows).to_csv(table, index=False, float_format="%.8g")
    log(f"{len(rows)} steps from {summary} -> {table}")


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
