"""Simulation sub-commands (``stages.simulate``, ``stages.scenario``): simulate and a run's
steps table, figures and viewer."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from spharm_mech.cli._common import add_level, add_mirror_option, add_output, given
from spharm_mech.stages.config import PlotConfig


def cmd_simulate(args: argparse.Namespace) -> int:
    from spharm_mech.stages.simulate import simulate_shape, staged_folder

    # written beside the target and moved into place when complete: a crash or Ctrl-C
    # leaves no partial folder and an existing result untouched
    with staged_folder(args.output) as tmp:
        summary = simulate_shape(args.shape, tmp, config_path=args.config)
    if summary["status"] != "ok":
        print(f"spharm-mech: error: {args.shape}: {summary['error']}", file=sys.stderr)
        return 3
    print(f"simulation: {len(summary['steps'])} steps in {args.output}")
    return 0


def cmd_steps_table(args: argparse.Namespace) -> int:
    from spharm_mech.stages.scenario import steps_table

    table = steps_table(args.summary, args.output)
    print(f"steps table: {args.output} ({len(table)} steps)")
    return 0


def cmd_plot_scenario(args: argparse.Namespace) -> int:
    from spharm_mech.stages.scenario import plot_scenario

    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    activity_png, displacement_png = out / "activity.png", out / "displacement.png"
    options = given(args, "level", "mirror")
    plot_scenario(args.activity, args.final, activity_png, displacement_png, **options)
    print(f"figures: {activity_png}, {displacement_png}")
    return 0


def cmd_viewer(args: argparse.Namespace) -> int:
    from spharm_mech.stages.scenario import write_scenario_viewer

    options = given(args, "level", "mirror", "title")
    path = write_scenario_viewer(args.reference, args.steps, args.output, **options)
    print(f"viewer: {path}")
    return 0


def add_simulate(sub) -> None:
    p = sub.add_parser("simulate", help="gamma-stepped shell mechanics of a canonical shape")
    p.add_argument("shape", type=Path, help="canonical .shp3 with the genes the events need")
    p.add_argument("--config", type=Path, help="simulation YAML (default: the paper's VFI run)")
    add_output(p, "output folder")
    p.set_defaults(func=cmd_simulate)


def add_steps_table(sub) -> None:
    p = sub.add_parser("steps-table", help="per gamma step of a run: energies, checks (CSV)")
    p.add_argument("summary", type=Path, help="a run's summary.json")
    add_output(p, "output CSV")
    p.set_defaults(func=cmd_steps_table)


def add_plot_scenario(sub) -> None:
    p = sub.add_parser(
        "plot-scenario", help="a run's activity map(s) and last step coloured by displacement"
    )
    p.add_argument("activity", type=Path, help="the run's activity.shp3 (undeformed + maps)")
    p.add_argument("final", type=Path, help="the last gamma step's shape.shp3")
    add_output(p, "folder: activity.png, displacement.png")
    add_level(p, PlotConfig.level, "icosphere level of the 3D view")
    add_mirror_option(p)
    p.set_defaults(func=cmd_plot_scenario)


def add_viewer(sub) -> None:
    p = sub.add_parser("viewer", help="interactive 3D viewer of a run (one self-contained HTML)")
    p.add_argument("reference", type=Path, help="the run's activity.shp3 (undeformed + fields)")
    p.add_argument("steps", type=Path, nargs="*", help="the gamma steps' shape.shp3, in order")
    add_output(p, "output .html")
    add_level(p, PlotConfig.level, "icosphere level")
    p.add_argument("--title", default="", help="page title")
    add_mirror_option(p)
    p.set_defaults(func=cmd_viewer)


#: This group's sub-commands, in the order ``--help`` lists them.
COMMANDS = (add_simulate, add_steps_table, add_plot_scenario, add_viewer)
