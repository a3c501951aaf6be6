"""Plumbing shared by the workflow scripts: threads, logs, one entry for both faces,
and the whole of the comparison scripts (:func:`comparison_script`).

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
from collections.abc import Callable
from pathlib import Path

THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)


def set_threads(n: int | None) -> None:
    """Let BLAS/OpenMP use ``n`` threads (None: ``$SPHARM_MECH_THREADS``, else 1).

    The variables are set first (before numpy loads its BLAS), then
    :func:`spharm_mech.threads.limit_threads` applies the count with threadpoolctl too.
    """
    if n is not None:
        for name in THREAD_VARIABLES:
            os.environ[name] = str(max(1, int(n)))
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


def mirror_param(params: dict) -> bool | None:
    """The ``mirror`` parameter: whether the run imposed sagittal mirror symmetry.

    Passed to the analysis stages, which then take displacements from the mirror
    projection of the reference (:func:`spharm_mech.analysis.reference.simulation_reference`);
    ``None`` (key absent, by hand) lets them read it from the step's sidecar.
    """
    value = params.get("mirror")
    return None if value is None else bool(value)


@contextlib.contextmanager
def alignment_transform(sidecar: str | None, out_dir: str, canonical: bool = False):
    """The rigid transform that put a sample's points in the canonical frame, as a file.

    Read from the shape's sidecar (``alignment``: ``x_canonical = rotation @ x +
    translation``) so user tracks/cells are registered like the points; the identity
    for observations already in the canonical frame (``canonical``: the synthetic
    ones); ``None`` (registration by shape alone) without a sidecar or when the shape
    was not aligned.
    """
    alignment = None
    if canonical:
        alignment = {"rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "translation": [0, 0, 0]}
    elif sidecar:
        alignment = json.loads(Path(sidecar).read_text()).get("alignment")
    if not alignment or "rotation" not in alignment:
        yield None
        return
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / ".transform.json"
    keep = {k: alignment[k] for k in ("rotation", "translation") if k in alignment}
    tmp.write_text(json.dumps(keep))
    try:
        yield str(tmp)
    finally:
        tmp.unlink(missing_ok=True)


#: The optional ``--params`` keys every comparison script understands.
COMPARISON_PARAMS_HELP = (
    "mirror (true/false: the simulation imposed sagittal mirror symmetry; default: as the "
    "step's sidecar says), transform (a rigid transform JSON for the observations), sidecar "
    "(a shape's .shp3.json: the alignment that put its points in the canonical frame) or "
    "canonical (true: the observations are in the canonical frame already)"
)


def comparison_script(
    description: str | None,
    namespace: dict,
    *,
    stage: str,
    observations: tuple[str, str],
    example: str,
    keys: tuple[str, ...],
    extra: Callable[[dict], dict] | None = None,
    snakemake_extra: Callable[[object], dict] | None = None,
) -> None:
    """A script comparing a simulated step with observations, run by hand or by Snakemake.

    Parameters
    ----------
    description, namespace
        The script's ``__doc__`` and ``globals()``.
    stage : str
        Name of the comparison in :mod:`spharm_mech.stages.analysis`, called as
        ``stage(reference, deformed, observations, out_dir, transform_path=...,
        mirror=..., **params[keys], **extra(params), log=...)``; it returns the
        metrics table, which is logged.
    observations : (str, str)
        Name of the observations input (argument and Snakemake ``input``) and its help.
    example : str
        A ``--params`` example for the help.
    keys : tuple of str
        Parameters passed through as keyword arguments when present.
    extra : callable, optional
        Further keyword arguments from the parameters.
    snakemake_extra : callable, optional
        Further parameters from the Snakemake object (besides ``params.compare``,
        ``mirror``, ``canonical`` and the optional ``sidecar`` input).
    """
    name, help_text = observations

    def run(reference: str, deformed: str, observed: str, out_dir: str, params: dict, log):
        from spharm_mech.stages import analysis

        compare = getattr(analysis, stage)
        canonical = bool(params.get("canonical", False))
        with alignment_transform(params.get("sidecar"), out_dir, canonical) as transform:
            table = compare(
                reference,
                deformed,
                observed,
                out_dir,
                transform_path=params.get("transform") or transform,
                mirror=mirror_param(params),
                **{k: params[k] for k in keys if k in params},
                **(extra(params) if extra else {}),
                log=log,
            )
        log(table.to_string())

    def add_arguments(p: argparse.ArgumentParser) -> None:
        p.add_argument("reference", help="undeformed shape (a scenario's activity.shp3)")
        p.add_argument("deformed", help="a gamma step's shape.shp3")
        p.add_argument(name, help=help_text)
        p.add_argument("-o", "--output", required=True, help="output folder")
        p.add_argument(
            "--params",
            help=f"JSON object or file, e.g. {example}; optional keys: {COMPARISON_PARAMS_HELP}",
        )

    def from_args(a: argparse.Namespace, log) -> None:
        run(a.reference, a.deformed, getattr(a, name), a.output, load_params(a.params), log)

    def from_snakemake(s, log) -> None:
        params = {
            **s.params.compare,
            "mirror": s.params.mirror,
            "sidecar": getattr(s.input, "sidecar", None),
            "canonical": s.params.canonical,
            **(snakemake_extra(s) if snakemake_extra else {}),
        }
        out_dir = str(Path(s.output.metrics).parent)
        run(s.input.reference, s.input.deformed, getattr(s.input, name), out_dir, params, log)

    run_script(description, add_arguments, from_args, from_snakemake, namespace)
