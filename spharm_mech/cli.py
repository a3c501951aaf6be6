"""``spharm-mech`` command line: thin subcommands over the package's stage functions.

Bad input ends with one line ``spharm-mech: error: <file>: <problem>`` and exit
status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from spharm_mech import __version__
from spharm_mech.errors import InputError


def _cmd_measure(args: argparse.Namespace) -> int:
    from spharm_mech.io.shp3 import read_shp3

    shape = read_shp3(args.shape)
    grid = shape.grid(args.oversampling) if args.oversampling else None
    result = {"file": str(args.shape), **shape.measure(grid)}
    if args.json:
        print(json.dumps(result))
    else:
        width = max(len(k) for k in result)
        for key, value in result.items():
            shown = ", ".join(value) if isinstance(value, list) else value
            print(f"{key:<{width}}  {shown}")
    return 0


def _cmd_synthetic(args: argparse.Namespace) -> int:
    from spharm_mech.io.shp3 import write_shp3
    from spharm_mech.synthetic.embryo import synthetic_embryo

    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    embryo = synthetic_embryo(lmax=args.lmax, n_nuclei=args.n_nuclei, seed=args.seed)
    write_shp3(embryo.shape, out / "embryo.shp3")
    embryo.nuclei.to_csv(out / "nuclei.csv", index=False, float_format="%.6f")
    print(
        f"synthetic embryo: {out / 'embryo.shp3'} and {len(embryo.nuclei)} nuclei in "
        f"{out / 'nuclei.csv'}"
    )
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from spharm_mech.io.mesh import export_shape
    from spharm_mech.io.shp3 import read_shp3

    path = export_shape(read_shp3(args.shape), args.output, level=args.level)
    print(f"mesh: {path}")
    return 0


def _cmd_align(args: argparse.Namespace) -> int:
    from spharm_mech.io.shp3 import read_shp3, write_shp3
    from spharm_mech.surface.align import canonical_alignment, symmetrize

    shape = read_shp3(args.shape)
    for name in (args.ventral_field, args.anterior_field):
        if name is not None and name not in shape.fields:
            raise InputError(f"{args.shape}: no field {name!r} to orient by")
    aligned, transform = canonical_alignment(
        shape, ventral_field=args.ventral_field, anterior_field=args.anterior_field
    )
    if args.mirror:
        aligned = symmetrize(aligned)
    aligned.metadata["alignment"] = {k: v.tolist() for k, v in transform.items()}
    write_shp3(aligned, args.output)
    print(f"aligned shape: {args.output}")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from spharm_mech.bench import run_benchmarks

    run_benchmarks(args.stage)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``spharm-mech``."""
    parser = argparse.ArgumentParser(prog="spharm-mech", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"spharm-mech {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("measure", help="area, volume and curvature integrals of a .shp3 shape")
    p.add_argument("shape", type=Path)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--oversampling",
        type=float,
        default=None,
        help="quadrature nodes per (Lmax+1) in theta (default 3)",
    )
    p.set_defaults(func=_cmd_measure)

    p = sub.add_parser("synthetic", help="write the synthetic embryo (.shp3 + nuclei CSV)")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--lmax", type=int, default=36)
    p.add_argument("--n-nuclei", type=int, default=6000)
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=_cmd_synthetic)

    p = sub.add_parser("export", help="triangulate a shape to VTK/VTU/PLY with per-vertex fields")
    p.add_argument("shape", type=Path)
    p.add_argument("-o", "--output", required=True, type=Path)
    p.add_argument("--level", type=int, default=5, help="icosphere level (5: 20,480 triangles)")
    p.set_defaults(func=_cmd_export)

    p = sub.add_parser("align", help="canonical pose (Brechbuehler, from L=1) and mirror symmetry")
    p.add_argument("shape", type=Path)
    p.add_argument("-o", "--output", required=True, type=Path)
    p.add_argument("--ventral-field", help="field expressed ventrally (e.g. sna) to orient d-v")
    p.add_argument("--anterior-field", help="field expressed anteriorly (e.g. Dfd) to orient a-p")
    p.add_argument("--mirror", action="store_true", help="impose sagittal mirror symmetry")
    p.set_defaults(func=_cmd_align)

    p = sub.add_parser("bench", help="benchmarks against in-process baselines, as ratios")
    p.add_argument(
        "--stage", nargs="+", default=["sh"], choices=["sh"], help="which benchmarks to run"
    )
    p.set_defaults(func=_cmd_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except InputError as exc:
        print(f"spharm-mech: error: {exc}", file=sys.stderr)
        return 2
    except (FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        print(f"spharm-mech: error: {exc.filename}: {exc.strerror}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
