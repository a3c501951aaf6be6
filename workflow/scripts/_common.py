"""Plumbing shared by the workflow scripts: threads, logs, and one entry for both faces.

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


def set_threads(n: int) -> None:
    """Let BLAS/OpenMP use ``n`` threads (call before numpy is imported)."""
    for name in THREAD_VARIABLES:
        os.environ[name] = str(max(1, int(n)))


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
        with logged(smk.log[0] if len(smk.log) else None) as log:
            from_snakemake(smk, log)
        return
    parser = argparse.ArgumentParser(
        description=description, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_arguments(parser)
    parser.add_argument("--threads", type=int, default=1, help="BLAS/OpenMP threads")
    parser.add_argument("--log", help="log file (default: the terminal)")
    args = parser.parse_args()
    set_threads(args.threads)
    with logged(args.log) as log:
        from_args(args, log)


@contextlib.contextmanager
def started_from(reference: str, mirror: bool, out_dir: str):
    """The undeformed shape a simulation really started from, as a file path.

    With ``mirror`` the simulation starts from the sagittal mirror projection of the
    scenario's ``activity.shp3`` (spharm_mech.mechanics.simulate), so displacements
    must be taken from that projection: it is written next to the outputs for the
    duration of the call, and the JSON outputs name the original file (with
    ``"reference_mirrored": true``).
    """
    if not mirror:
        yield reference
        return
    from spharm_mech.io.shp3 import read_shp3, write_shp3
    from spharm_mech.surface.align import symmetrize

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / ".reference_mirrored.shp3"
    write_shp3(symmetrize(read_shp3(reference)), tmp, sidecar=False)
    try:
        yield str(tmp)
    finally:
        tmp.unlink(missing_ok=True)
        for path in out.glob("*.json"):
            data = json.loads(path.read_text())
            if isinstance(data, dict) and data.get("reference") == str(tmp):
                data["reference"] = str(reference)
                data["reference_mirrored"] = True
                path.write_text(json.dumps(data, indent=2) + "\n")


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
