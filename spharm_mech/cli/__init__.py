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


def command_parser(command: str) -> argparse.ArgumentParser:
    """The parser of one sub-command: what ``spharm-mech <command>`` parses after its name.

    A fresh parser each call (a workflow script adds its own ``--threads``/``--log``).
    """
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[command]


#: Bad input: one line and exit status 2, never a traceback.
INPUT_ERRORS = (InputError, FileNotFoundError, IsADirectoryError, PermissionError)


def error_line(exc: BaseException) -> str | None:
    """The one-line message of bad input (:data:`INPUT_ERRORS`), else None."""
    if isinstance(exc, InputError):
        return f"spharm-mech: error: {exc}"
    if isinstance(exc, INPUT_ERRORS):
        return f"spharm-mech: error: {exc.filename}: {exc.strerror}"
    return None


def run(args: argparse.Namespace) -> int:
    """Run parsed arguments (``args.threads``, ``args.func``); returns the exit status."""
    from spharm_mech.threads import limit_threads

    limit_threads(args.threads)  # before any work: one BLAS thread unless asked
    return args.func(args)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return run(args)
    except INPUT_ERRORS as exc:
        print(error_line(exc), file=sys.stderr)
        return 2


__all__ = [
    "INPUT_ERRORS",
    "SUBCOMMANDS",
    "build_parser",
    "command_parser",
    "error_line",
    "main",
    "run",
]
