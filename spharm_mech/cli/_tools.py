"""Tool sub-commands: ``inspect`` (what the tool sees in an input file, ``stages.inspect``)
and ``bench`` (the only importer of :mod:`spharm_mech.bench`: docs/architecture.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from spharm_mech.cli._common import add_track_columns, given


def cmd_inspect(args: argparse.Namespace) -> int:
    from spharm_mech.stages.inspect import format_text, inspect_file, to_json

    report = inspect_file(args.file, **given(args, "kind", "columns", "scale", "time_scale"))
    print(to_json(report, indent=2) if args.json else format_text(report))
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    import os

    # one BLAS thread: the targets are per core, and threaded BLAS on a shared 2-core
    # machine adds noise, not speed, to these small products
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    from spharm_mech.bench import bench_record, run_benchmarks, write_json

    # with --json on standard output, the human-readable lines go to stderr
    to_stdout = args.json is None or args.json != "-"
    results = run_benchmarks(
        args.stage, print_line=lambda line: print(line, file=None if to_stdout else sys.stderr)
    )
    if args.json is not None:
        write_json(bench_record(results, args.stage), args.json)
    return 0


def add_inspect(sub) -> None:
    p = sub.add_parser(
        "inspect", help="what the tool sees in an input file (points, genes, mesh, shp3, tracks)"
    )
    p.add_argument("file", type=Path)
    p.add_argument("--json", action="store_true", help="print one JSON object (null for NaN)")
    p.add_argument(
        "--kind",
        choices=["points", "genes", "mesh", "shape", "tracks", "cells"],
        help="read the file as this kind (default: from its name and header)",
    )
    add_track_columns(p)  # as the comparisons read tracks (--scale: cells too)
    p.set_defaults(func=cmd_inspect)


def add_bench(sub) -> None:
    p = sub.add_parser("bench", help="benchmarks against in-process baselines, as ratios")
    p.add_argument(
        "--stage",
        nargs="+",
        default=["sh"],
        choices=["sh", "reconstruct", "mechanics", "compare", "faces"],
        help="which benchmarks to run",
    )
    p.add_argument(
        "--json",
        nargs="?",
        const="-",
        default=None,
        metavar="FILE",
        help="also write every figure (times, ratios, commit, machine) as one JSON object "
        "to FILE, or to standard output without FILE (the lines then go to stderr)",
    )
    p.set_defaults(func=cmd_bench)


#: This group's sub-commands, in the order ``--help`` lists them.
COMMANDS = (add_inspect, add_bench)
