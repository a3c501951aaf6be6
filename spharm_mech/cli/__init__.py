"""``spharm-mech`` command line: thin subcommands over the package's stage functions.

Bad input ends with one line ``spharm-mech: error: <file>: <problem>`` and exit
status 2, never a traceback.

One module per group of sub-commands, along the stage modules they call
(docs/architecture.md, "faces"): ``_shapes`` (measure, synthetic, export, align),
``_reconstruct`` (from-points, from-mesh, reconstruct, convergence, plot), ``_mechanics``
(simulate, steps-table, plot-scenario, viewer), ``_analysis`` (predict, compare-tracks,
compare-cells, synthetic-observations, symmetry), ``_sweep`` (sweep-point, sweep-gather),
``_tools`` (inspect, bench); options several groups share are in ``_common``. Each group's
``add_<command>(sub)`` adds one sub-command whose ``func`` calls one stage function.
"""

from __future__ import annotations

import argparse
import sys

from spharm_mech import __version__
from spharm_mech.cli import _analysis, _mechanics, _reconstruct, _shapes, _sweep, _tools
from spharm_mech.errors import InputError

#: One function per sub-command, in the order ``--help`` lists them.
SUBCOMMANDS = (
    *_shapes.COMMANDS,
    *_reconstruct.COMMANDS,
    *_mechanics.COMMANDS,
    *_analysis.COMMANDS,
    *_sweep.COMMANDS,
    *_tools.COMMANDS,
)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``spharm-mech``: one ``add_<command>`` per sub-command."""
    parser = argparse.ArgumentParser(prog="spharm-mech", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"spharm-mech {__version__}")
    parser.add_argument(
        "--threads",
        default=None,
        help="BLAS/OpenMP threads (default: $SPHARM_MECH_THREADS, else 1: threaded BLAS on "
        "these small products adds contention, not speed)",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for add in SUBCOMMANDS:
        add(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        from spharm_mech.threads import limit_threads

        limit_threads(args.threads)  # before any work: one BLAS thread unless asked
        return args.func(args)
    except InputError as exc:
        print(f"spharm-mech: error: {exc}", file=sys.stderr)
        return 2
    except (FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        print(f"spharm-mech: error: {exc.filename}: {exc.strerror}", file=sys.stderr)
        return 2


__all__ = ["SUBCOMMANDS", "build_parser", "main"]
