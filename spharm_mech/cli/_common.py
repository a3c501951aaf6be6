"""Options and console helpers shared by the sub-command groups of ``spharm-mech``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from spharm_mech.stages.config import PredictConfig


def progress(line: str) -> None:
    """A progress line on standard output, flushed (long reconstructions)."""
    print(line, flush=True)


def to_stderr(line: str) -> None:
    """A stage's log line on standard error (warnings reach the console)."""
    print(line, file=sys.stderr, flush=True)


def add_output(p: argparse.ArgumentParser, help: str | None = None) -> None:
    """The required ``-o/--output`` path."""
    p.add_argument("-o", "--output", required=True, type=Path, help=help)


def add_level(p: argparse.ArgumentParser, default: int, help: str) -> None:
    """``--level``: the icosphere level of a triangulation."""
    p.add_argument("--level", type=int, default=default, help=help)


def add_dt(p: argparse.ArgumentParser, flag: str, help: str) -> None:
    """A minutes-per-step option with the ``analysis`` block's ``dt`` as default."""
    p.add_argument(flag, type=float, default=PredictConfig.dt, help=help)


def add_mirror_option(p: argparse.ArgumentParser) -> None:
    """``--mirror/--no-mirror``: the mirror setting of the step's simulation."""
    p.add_argument(
        "--mirror",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="the simulation imposed sagittal mirror symmetry, so displacements are taken "
        "from the mirror projection of the reference (default: as the step's sidecar "
        "says, else inferred from the shapes)",
    )


def add_reference_arguments(p: argparse.ArgumentParser, deformed: str = "deformed") -> None:
    """Positional reference + step, and the mirror setting of the step's simulation."""
    p.add_argument("reference", type=Path, help="undeformed .shp3 (a run's activity.shp3)")
    p.add_argument(deformed, type=Path, help="a simulated step's shape.shp3")
    add_mirror_option(p)


def add_track_columns(p: argparse.ArgumentParser) -> None:
    """``--columns``, ``--scale``, ``--time-scale``: how a tracks (or cells) table is read."""
    p.add_argument(
        "--columns",
        help="tracks: column for each role: track=..,t=..(or frame=..),x=..,y=..,z=.. ; or a "
        "YAML file with columns, scale, time_scale",
    )
    p.add_argument(
        "--scale",
        help="um per unit of x,y,z (one number or three); overrides the file's stated unit",
    )
    p.add_argument(
        "--time-scale",
        help="tracks: minutes per time unit (or per frame); overrides the file's stated unit",
    )


def given(args: argparse.Namespace, *names: str) -> dict:
    """The parsed options ``names`` as keyword arguments: an option's dest is the name of
    the stage function's keyword (or the config field) it sets."""
    return {name: getattr(args, name) for name in names}
