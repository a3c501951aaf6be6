"""Sweep sub-commands (``stages.sweep``): one point of a parameter sweep, and the gather of
all points' tables, as the workflow's ``sweep_point`` and ``sweep_gather`` rules."""

from __future__ import annotations

import argparse
from pathlib import Path

from spharm_mech.cli._common import add_dt, add_output, to_stderr
from spharm_mech.errors import InputError


def simulation_mapping(path: Path) -> dict:
    """A simulation YAML as the mapping a sweep point takes, checked as ``simulate --config``
    checks it (one-line errors naming the file and key)."""
    import yaml

    from spharm_mech.mechanics.config import load_simulation_config

    load_simulation_config(path)
    return dict(yaml.safe_load(Path(path).read_text()) or {})


def labels_from(items: list[str] | None) -> dict[str, str]:
    """``KEY=VALUE`` strings as the table's leading label columns, in the order given."""
    labels = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise InputError(f"--label {item!r}: expected KEY=VALUE (e.g. point=p1)")
        labels[key] = value
    return labels


def cmd_sweep_point(args: argparse.Namespace) -> int:
    from spharm_mech.stages.sweep import run_point

    rows = run_point(
        args.shape,
        args.run,
        args.output,
        simulation_mapping(args.config),
        labels=labels_from(args.label),
        dt=args.dt,
        log=to_stderr,
    )
    print(f"sweep point: {len(rows)} rows in {args.output} (run: {args.run})")
    return 0


def cmd_sweep_gather(args: argparse.Namespace) -> int:
    from spharm_mech.stages.sweep import GATHERED, gather_sweep

    out = {key: args.output / name for key, name in GATHERED.items()}
    gather_sweep(
        args.tables,
        out["table"],
        out["heatmap"],
        out["depth"],
        out["verdict"],
        axes=args.axis or [],
        plot={"x": args.plot_x, "y": args.plot_y},
        log=print,  # the verdicts and where the table went: the command's result
    )
    return 0


def add_sweep_point(sub) -> None:
    p = sub.add_parser(
        "sweep-point", help="one sweep point: simulate it, one table row per gamma step (CSV)"
    )
    p.add_argument("shape", type=Path, help="canonical .shp3 with the genes the events need")
    p.add_argument(
        "--config",
        type=Path,
        required=True,
        help="the point's full simulation YAML (a point's run/simulation.yaml)",
    )
    add_output(p, "the point's table (CSV), written last")
    p.add_argument("--run", type=Path, required=True, help="folder of the point's simulation")
    p.add_argument(
        "--label",
        action="append",
        metavar="KEY=VALUE",
        help="a leading table column (sample, sweep, point, one per axis key); repeatable",
    )
    add_dt(p, "--dt", "minutes per step, for the flow read-outs (the workflow's analysis.dt)")
    p.set_defaults(func=cmd_sweep_point)


def add_sweep_gather(sub) -> None:
    p = sub.add_parser(
        "sweep-gather", help="a sweep's table, heatmaps, depth vs active area and verdicts"
    )
    p.add_argument("tables", type=Path, nargs="+", help="the points' tables (CSV), in order")
    add_output(p, "folder: table.csv, heatmap.png, depth_vs_width.png, verdict.txt")
    p.add_argument(
        "--axis",
        nargs="+",
        default=None,
        metavar="KEY",
        help="the sweep's axis keys (the points' label columns, e.g. stiffness_ratio)",
    )
    p.add_argument("--plot-x", default=None, help="heatmap x axis (default: first varying)")
    p.add_argument("--plot-y", default=None, help="heatmap y axis (default: second varying)")
    p.set_defaults(func=cmd_sweep_gather)


#: This group's sub-commands, in the order ``--help`` lists them.
COMMANDS = (add_sweep_point, add_sweep_gather)
