"""Benchmarks: our code against a baseline run in the same process, as ratios.

Every benchmark of the package lives here, one module per stage; this package
may import any layer and nothing in ``spharm_mech`` imports it (a contract
checked by ``lint-imports``, see ``docs/architecture.md``, "Layers").

==================  ============================================================
``sh``              :mod:`spharm_mech.bench.sh` — SH transforms vs dense products
``reconstruct``     :mod:`spharm_mech.bench.from_points` — from-points per stage
                    (its surfacing baselines: :mod:`spharm_mech.bench.surfacing`)
``compare``         :mod:`spharm_mech.bench.compare` — the comparison stage
``mechanics``       :mod:`spharm_mech.bench.mechanics` — energy cost and VFI runs
(script only)       :mod:`spharm_mech.bench.parameterize` — sphere maps
==================  ============================================================

Timings are medians over repeats (the machine is shared and noisy). Nothing
here asserts a time; ``spharm-mech bench`` prints the numbers, and
``spharm-mech bench --json FILE`` also writes every figure (ratios included)
as one JSON object, to compare across commits.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from spharm_mech.bench.timing import DATA_DIR, median_time

__all__ = ["DATA_DIR", "STAGES", "bench_record", "median_time", "run_benchmarks", "write_json"]

#: The stages ``run_benchmarks`` knows, in the order they run.
STAGES = ("sh", "reconstruct", "compare", "mechanics", "faces")


def run_benchmarks(
    stages: Sequence[str], print_line: Callable[[str], None] = print
) -> dict[str, dict]:
    """Run the named benchmark stages and print one line per result.

    Parameters
    ----------
    stages : sequence of str
        Any of :data:`STAGES`.
    print_line : callable
        Receives one human-readable line per result.

    Returns
    -------
    dict
        Stage name -> that benchmark's result dict (times in s, ratios, details);
        a stage whose data is missing maps to ``{"skipped": reason}``.
    """
    unknown = sorted(set(stages) - set(STAGES))
    if unknown:
        raise ValueError(f"unknown benchmark stage(s) {unknown}; known: {list(STAGES)}")
    results: dict[str, dict] = {}
    if "sh" in stages:
        from spharm_mech.bench.sh import bench_sh_transforms

        r = bench_sh_transforms()
        results["sh"] = r
        print_line(
            f"SH transforms L={r['lmax']} grid {r['grid'][0]}x{r['grid'][1]}: synthesis of x,y,z "
            f"+ 5 derivatives + analysis: fast {r['fast_s'] * 1e3:.2f} ms, dense "
            f"{r['dense_s'] * 1e3:.2f} ms -> {r['speedup']:.1f}x faster "
            f"(max |difference| {r['max_abs_difference']:.1e})"
        )
    if "reconstruct" in stages:
        bdtnp = DATA_DIR / "bdtnp"
        if not (bdtnp / "geometry.txt").is_file():
            reason = f"BDTNP data not found in {bdtnp}"
            results["reconstruct"] = {"skipped": reason}
            print_line(f"reconstruct: skipped, {reason}")
        else:
            from spharm_mech.bench.from_points import bench_from_points

            results["reconstruct"] = bench_from_points(
                bdtnp / "geometry.txt", bdtnp / "dge.txt", print_line=print_line
            )
    if "compare" in stages:
        from spharm_mech.bench.compare import bench_compare

        results["compare"] = bench_compare(print_line=print_line)
    # the mechanics benches and the faces bench run on the original's vfi_result.shp3
    original = DATA_DIR / "spharm_mech_original" / "vfi_result.shp3"
    for stage in ("mechanics", "faces"):
        if stage not in stages:
            continue
        if not original.is_file():
            reason = f"{original} not found"
            results[stage] = {"skipped": reason}
            print_line(f"{stage}: skipped, {reason}")
        elif stage == "mechanics":
            from spharm_mech.bench.mechanics import bench_mechanics

            results[stage] = bench_mechanics(DATA_DIR, print_line=print_line)
        else:
            from spharm_mech.bench.faces import bench_faces

            results[stage] = bench_faces(DATA_DIR, print_line=print_line)
    return results


def _git_commit() -> str | None:
    """The checked-out commit of the source tree (``None`` outside a git checkout)."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def bench_record(results: dict[str, dict], stages: Sequence[str]) -> dict:
    """One JSON-ready record: where and when it ran, and every stage's figures.

    Parameters
    ----------
    results : dict
        What :func:`run_benchmarks` returned.
    stages : sequence of str
        The stages asked for.

    Returns
    -------
    dict
        ``commit`` (git HEAD or null), ``time`` (UTC, ISO 8601), ``machine``
        (host, CPU count, Python, BLAS thread setting), ``stages`` and
        ``results`` (stage -> figures, exactly as the benchmark returned them).
    """
    return {
        "commit": _git_commit(),
        "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "machine": {
            "host": platform.node(),
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "openblas_num_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        },
        "stages": list(stages),
        "results": results,
    }


def write_json(record: dict, target: str | os.PathLike) -> None:
    """Write ``record`` as indented JSON to the file ``target`` (``-`` = standard output).

    Numbers that JSON cannot hold (NaN, inf) are written as ``null``.
    """
    text = json.dumps(_finite(record), indent=2, sort_keys=True, default=_to_builtin) + "\n"
    if str(target) == "-":
        print(text, end="")
    else:
        Path(target).write_text(text)


def _finite(obj):
    """Replace non-finite floats by None, recursively (strict JSON)."""
    if isinstance(obj, float):
        return obj if obj == obj and obj not in (float("inf"), float("-inf")) else None
    if isinstance(obj, dict):
        return {str(k): _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def _to_builtin(obj):
    """numpy scalars/arrays and paths as plain JSON values."""
    if hasattr(obj, "tolist"):
        return _finite(obj.tolist())
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")
