"""Plumbing shared by the workflow scripts: threads, logs, one entry for both faces,
and the parameters shared by the comparison scripts.

Each script calls one stage function of :mod:`spharm_mech.stages`, the one the
``spharm-mech`` command line exposes too (README, "What each face exposes";
``tests/test_wrappers.py``).

Every script in this folder runs two ways:

* from Snakemake's ``script:`` directive (a ``snakemake`` object is injected), or
* by hand: ``python workflow/scripts/<name>.py --help``; parameters are given
  as one JSON object (``--params '{"lmax": 8}'`` or ``--params file.json``),
  the same mapping the rule passes through ``params:``.

Nothing heavy is imported here: the thread variables must be set before numpy loads.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import traceback
from collections.abc import Callable, Sequence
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


def load_params(text: str | None) -> dict:
    """``--params`` value: a JSON object or the path of a JSON/YAML file."""
    if not text:
        return {}
    path = Path(text)
    if path.is_file():
        raw = path.read_text()
        if path.suffix.lower() in (".yaml", ".yml"):
            import yaml

            return dict(yaml.safe_load(raw) or {})
        return dict(json.loads(raw))
    return dict(json.loads(text))


def run_script(
    description: str | None,
    add_arguments: Callable[[argparse.ArgumentParser], None],
    from_args: Callable[[argparse.Namespace, Callable[[str], None]], None],
    from_snakemake: Callable[[object, Callable[[str], None]], None],
    namespace: dict,
) -> None:
    """Dispatch to Snakemake's object if injected, else to the command line."""
    smk = namespace.get("snakemake")
    if smk is not None:
        set_threads(smk.threads)
        log_path = smk.log[0] if len(smk.log) else None
        with logged(log_path) as log:
            error = _input_error(log_path, from_snakemake, smk, log)
        _exit_on(error)
        return
    parser = argparse.ArgumentParser(
        description=description, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_arguments(parser)
    parser.add_argument(
        "--threads",
        type=int,
        default=None,
        help="BLAS/OpenMP threads (default: $SPHARM_MECH_THREADS, else 1)",
    )
    parser.add_argument("--log", help="log file (default: the terminal)")
    args = parser.parse_args()
    set_threads(args.threads)
    with logged(args.log) as log:
        error = _input_error(args.log, from_args, args, log)
    _exit_on(error)


def _input_error(log_path: str | None, func: Callable, *args) -> str | None:
    """Run ``func(*args)``; bad input (InputError) becomes its one-line message (also logged).

    A traceback says nothing more than the message for bad input, and Snakemake would
    print it twice (log and console).
    """
    from spharm_mech.errors import InputError

    try:
        func(*args)
    except InputError as exc:
        message = f"spharm-mech: error: {exc}"
        if log_path is not None:
            print(message, file=sys.stderr, flush=True)  # stderr is the log here
        return message
    return None


def _exit_on(message: str | None) -> None:
    """Exit with status 2 and the message on the console, as the command line does."""
    if message is not None:
        print(message, file=sys.stderr, flush=True)
        sys.exit(2)


#: The positional inputs of the scripts on a simulated step: its reference and the step.
REFERENCE = ("reference", "undeformed shape (a scenario's activity.shp3)")
STEP = ("deformed", "a gamma step's shape.shp3")


def positional_script(
    description: str | None,
    run: Callable[..., None],
    inputs: Sequence[tuple[str, str]],
    from_snakemake: Callable[[object, Callable[[str], None]], None] | str,
    namespace: dict,
    *,
    output_help: str = "output folder",
    params_help: str | None = None,
) -> None:
    """:func:`run_script` for a script whose command line is its input files in order,
    ``-o/--output`` and, with ``params_help``, ``--params``.

    By hand it calls ``run(*inputs, output, params, log)`` (``params`` from
    :func:`load_params`; without ``params_help``: ``run(*inputs, output, log)``).

    Parameters
    ----------
    inputs : sequence of (name, help)
        The positional arguments.
    from_snakemake : callable or str
        ``(snakemake, log)``: the rule's call of ``run``. A string names the rule's
        output file, for a rule without parameters whose inputs have the names of the
        positional arguments: ``run(*inputs, output, log)``.
    """
    names = [name for name, _ in inputs]
    if isinstance(from_snakemake, str):
        output = from_snakemake

        def from_snakemake(s, log: Callable[[str], None]) -> None:
            run(*[getattr(s.input, name) for name in names], getattr(s.output, output), log)

    def add_arguments(p: argparse.ArgumentParser) -> None:
        for name, text in inputs:
            p.add_argument(name, help=text)
        p.add_argument("-o", "--output", required=True, help=output_help)
        if params_help is not None:
            p.add_argument("--params", help=params_help)

    def from_args(a: argparse.Namespace, log: Callable[[str], None]) -> None:
        files = [getattr(a, name) for name in names]
        if params_help is None:
            run(*files, a.output, log)
        else:
            run(*files, a.output, load_params(a.params), log)

    run_script(description, add_arguments, from_args, from_snakemake, namespace)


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


def pop_mirror(params: dict) -> tuple[bool | None, dict]:
    """``(mirror_param(params), the other parameters)``."""
    return mirror_param(params), {k: v for k, v in params.items() if k != "mirror"}


#: The optional ``--params`` keys every comparison script understands.
COMPARISON_PARAMS_HELP = (
    "mirror (true/false: the simulation imposed sagittal mirror symmetry; default: as the "
    "step's sidecar says), transform (a rigid transform JSON for the observations), sidecar "
    "(a shape's .shp3.json: the alignment that put its points in the canonical frame) or "
    "canonical (true: the observations are in the canonical frame already)"
)


def registration_params(params: dict) -> tuple[dict, dict]:
    """Split a comparison's parameters: (the rest, the stage's registration keywords).

    ``mirror``, ``transform``, ``sidecar`` and ``canonical`` become the ``mirror``,
    ``transform_path``, ``sidecar`` and ``canonical`` arguments of
    :func:`spharm_mech.stages.compare.compare_tracks` / ``compare_cells``, which
    register the observations in memory
    (:func:`spharm_mech.stages.compare.observation_transform`).
    """
    mirror, rest = pop_mirror(params)
    keywords = {
        "mirror": mirror,
        "transform_path": rest.pop("transform", None),
        "sidecar": rest.pop("sidecar", None),
        "canonical": bool(rest.pop("canonical", False)),
    }
    return rest, keywords


def snakemake_comparison_params(s) -> dict:
    """A comparison rule's parameters: its ``compare`` keys, mirror, registration."""
    return {
        **s.params.compare,
        "mirror": s.params.mirror,
        "sidecar": getattr(s.input, "sidecar", None),
        "canonical": s.params.canonical,
    }


def comparison_script(
    description: str | None,
    run: Callable[..., None],
    observations: tuple[str, str],
    example: str,
    namespace: dict,
    *,
    extra: Callable[[object], dict] | None = None,
) -> None:
    """:func:`positional_script` for a comparison of a step with observations.

    By hand: ``reference deformed OBSERVATIONS -o FOLDER --params JSON``; from Snakemake:
    the rule's inputs of those names, the folder of its ``metrics`` output and
    :func:`snakemake_comparison_params` updated with ``extra(snakemake)``.

    Parameters
    ----------
    run : callable
        ``run(reference, deformed, observations, out_dir, params, log)``.
    observations : (name, help)
        The observations' argument and the rule's input of that name.
    example : str
        A ``--params`` example for the help.
    """
    name = observations[0]

    def from_snakemake(s, log: Callable[[str], None]) -> None:
        params = {**snakemake_comparison_params(s), **(extra(s) if extra else {})}
        files = (s.input.reference, s.input.deformed, getattr(s.input, name))
        run(*files, output_folder(s.output.metrics), params, log)

    positional_script(
        description,
        run,
        [REFERENCE, STEP, observations],
        from_snakemake,
        namespace,
        params_help=f"JSON object or file, e.g. {example}; optional keys: {COMPARISON_PARAMS_HELP}",
    )
