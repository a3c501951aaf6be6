"""Plumbing shared by the workflow scripts: threads, logs, one entry for both faces,
and the Snakemake parameters several scripts read.

Each script calls one stage function of :mod:`spharm_mech.stages`, the one the
``spharm-mech`` command line exposes too (README, "What each face exposes";
``tests/test_wrappers.py``). Every script in this folder runs two ways:

* from Snakemake's ``script:`` directive (a ``snakemake`` object is injected): the
  script's ``_smk(snakemake, log)`` passes the rule's inputs, outputs and parameters
  to the stage function, in memory;
* by hand: ``python workflow/scripts/<name>.py ...`` *is* ``spharm-mech <sub-command>
  ...`` (the same parser, options and exit statuses), plus ``--threads`` and ``--log``.

Nothing heavy is imported here: the thread variables must be set before numpy loads.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import traceback
from collections.abc import Callable
from pathlib import Path


def set_threads(n: int | None) -> None:
    """Let BLAS/OpenMP use ``n`` threads (None: ``$SPHARM_MECH_THREADS``, else 1).

    :func:`spharm_mech.threads.limit_threads` sets the thread variables before it loads
    numpy, then applies the count with threadpoolctl too.
    """
    # spharm_mech.threads imports nothing heavy at module level: numpy is not loaded yet
    from spharm_mech.threads import limit_threads

    limit_threads(None if n is None else max(1, int(n)))


@contextlib.contextmanager
def logged(path: str | os.PathLike | None):
    """Send stdout/stderr to ``path`` (if given); record a traceback there on failure."""
    if path is None:
        yield print
        return
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", buffering=1) as fh:
        old = sys.stdout, sys.stderr
        sys.stdout = sys.stderr = fh
        try:
            yield lambda line: print(line, file=fh, flush=True)
        except BaseException:
            traceback.print_exc(file=fh)
            raise
        finally:
            sys.stdout, sys.stderr = old


def run_script(
    description: str | None,
    command: str,
    from_snakemake: Callable[[object, Callable[[str], None]], None],
    namespace: dict,
) -> None:
    """Dispatch to Snakemake's object if injected, else to ``spharm-mech <command>``.

    Parameters
    ----------
    description : str
        The script's docstring: its ``--help`` text by hand.
    command : str
        The ``spharm-mech`` sub-command the script is by hand.
    from_snakemake : callable
        ``(snakemake, log)``: the rule's call of the stage function.
    namespace : dict
        The script's ``globals()`` (holds ``snakemake`` under Snakemake).
    """
    smk = namespace.get("snakemake")
    if smk is None:
        sys.exit(by_hand(description, command, sys.argv[1:]))
    set_threads(smk.threads)
    log_path = smk.log[0] if len(smk.log) else None
    with logged(log_path) as log:
        _, error = _one_line(log_path, _input_error_line, from_snakemake, smk, log)
    _exit_on(error)


def script_parser(description: str | None, command: str) -> argparse.ArgumentParser:
    """``spharm-mech <command>``'s parser under the script's name, with ``--threads``
    (as ``spharm-mech --threads``) and ``--log``."""
    from spharm_mech.cli import command_parser

    parser = command_parser(command)
    parser.prog = Path(sys.argv[0]).name
    parser.description = description
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    face = parser.add_argument_group("workflow script")
    face.add_argument(
        "--threads", help="BLAS/OpenMP threads (default: $SPHARM_MECH_THREADS, else 1)"
    )
    face.add_argument("--log", help="log file (default: the terminal)")
    return parser


def by_hand(description: str | None, command: str, argv: list[str]) -> int:
    """Parse ``argv`` as ``spharm-mech <command>`` does and run it; the exit status."""
    from spharm_mech.cli import error_line, run

    args = script_parser(description, command).parse_args(argv)
    with logged(args.log):
        status, error = _one_line(args.log, error_line, run, args)
    _exit_on(error)
    return status


def _input_error_line(exc: BaseException) -> str | None:
    """Under Snakemake only InputError is one line (an unreadable file: a traceback)."""
    from spharm_mech.cli import error_line
    from spharm_mech.errors import InputError

    return error_line(exc) if isinstance(exc, InputError) else None


def _one_line(log_path: str | None, message: Callable, func: Callable, *args):
    """``(func(*args), None)``; bad input (``message(exc)`` not None) gives ``(None, line)``,
    the line also logged.

    A traceback says nothing more than the message for bad input, and Snakemake would
    print it twice (log and console).
    """
    try:
        return func(*args), None
    except Exception as exc:
        line = message(exc)
        if line is None:
            raise
        if log_path is not None:
            print(line, file=sys.stderr, flush=True)  # stderr is the log here
        return None, line


def _exit_on(message: str | None) -> None:
    """Exit with status 2 and the message on the console, as the command line does."""
    if message is not None:
        print(message, file=sys.stderr, flush=True)
        sys.exit(2)


def output_folder(path: str | os.PathLike) -> str:
    """The folder a rule's output file is written in (the stage writes the whole folder)."""
    return str(Path(path).parent)


def mirror_param(params: dict) -> bool | None:
    """The ``mirror`` parameter: whether the run imposed sagittal mirror symmetry.

    Passed to the analysis stages, which then take displacements from the mirror
    projection of the reference (:func:`spharm_mech.analysis.reference.simulation_reference`);
    ``None`` (key absent, by hand) lets them read it from the step's sidecar.
    """
    value = params.get("mirror")
    return None if value is None else bool(value)


def registration(s) -> dict:
    """A comparison rule's registration keywords of
    :func:`spharm_mech.stages.compare.compare_tracks` / ``compare_cells``: ``mirror``, the
    sample's ``sidecar`` (its points' alignment) and ``canonical`` (synthetic observations)
    (:func:`spharm_mech.stages.compare.observation_transform`)."""
    return {
        "mirror": mirror_param(dict(s.params)),
        "transform_path": None,
        "sidecar": s.input.get("sidecar"),
        "canonical": bool(s.params.canonical),
    }


def comparison_files(s, observations: str) -> tuple[str, str, str, str]:
    """A comparison rule's reference, step, observations and output folder."""
    inputs = (s.input.reference, s.input.deformed, getattr(s.input, observations))
    return (*inputs, output_folder(s.output.metrics))
