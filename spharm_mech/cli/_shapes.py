"""Sub-commands on one shape (``stages.shapes``): measure, synthetic, export, align."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from spharm_mech.cli._common import add_level, add_mirror_option, add_output, given

# the options' defaults: one dataclass per stage (import-light, no numpy)
from spharm_mech.stages.config import ExportConfig, MeasureConfig, SyntheticConfig


def _json_safe(value):
    """``value`` with every non-finite float as None: valid JSON, never a bare NaN."""
    if isinstance(value, dict):
        return {k: _json_safe(x) for k, x in value.items()}
    if isinstance(value, list):
        return [_json_safe(x) for x in value]
    return None if isinstance(value, float) and not math.isfinite(value) else value


def cmd_measure(args: argparse.Namespace) -> int:
    from spharm_mech.stages.shapes import measure_shape

    config = MeasureConfig(**given(args, "oversampling", "tolerance", "max_theta", "fixed_grid"))
    result = measure_shape(args.shape, args.csv, config)
    quadrature = result["quadrature"]
    if quadrature["converged"] is False:
        print(f"spharm-mech: warning: {args.shape}: {quadrature['reason']}", file=sys.stderr)
    if args.json:
        print(json.dumps(_json_safe(result), allow_nan=False))
        return 0
    q = result.pop("quadrature")
    result["grid"] = f"{q['n_theta']} x {q['n_phi']} (oversampling {q['oversampling']:g})"
    if q["converged"] is not None:
        result["converged"] = (
            f"{q['converged']} (change {q['change']:.1e}, tolerance {q['tolerance']:g})"
        )
    width = max(len(k) for k in result)
    for key, value in result.items():
        shown = ", ".join(value) if isinstance(value, list) else value
        print(f"{key:<{width}}  {shown}")
    return 0


def cmd_synthetic(args: argparse.Namespace) -> int:
    from spharm_mech.stages.shapes import write_synthetic_embryo

    out = Path(args.output)
    # --noise moves the points, --gene-noise is the workflow's ``noise`` (gene values)
    options = given(args, "lmax", "n_nuclei", "seed")
    config = SyntheticConfig(**options, noise=args.gene_noise, point_noise=args.noise)
    embryo = write_synthetic_embryo(out / "embryo.shp3", out / "nuclei.csv", config)
    print(
        f"synthetic embryo: {out / 'embryo.shp3'} and {len(embryo.nuclei)} nuclei in "
        f"{out / 'nuclei.csv'}"
    )
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from spharm_mech.stages.shapes import export_mesh

    config = ExportConfig(level=args.level)
    path = export_mesh(args.shape, args.output, config, **given(args, "reference", "mirror"))
    print(f"mesh: {path}")
    return 0


def cmd_align(args: argparse.Namespace) -> int:
    from spharm_mech.genes import find_field
    from spharm_mech.io.shp3 import read_shp3, write_shp3
    from spharm_mech.surface.align import canonical_alignment, symmetrize

    shape = read_shp3(args.shape)
    # gene aliases as everywhere else: sna finds sna__6
    ventral, anterior = (
        None if name is None else find_field(name, shape.fields, str(args.shape))
        for name in (args.ventral_field, args.anterior_field)
    )
    aligned, transform = canonical_alignment(shape, ventral_field=ventral, anterior_field=anterior)
    if args.mirror:
        aligned = symmetrize(aligned)
    aligned.metadata["alignment"] = {k: v.tolist() for k, v in transform.items()}
    write_shp3(aligned, args.output)
    print(f"aligned shape: {args.output}")
    return 0


def add_measure(sub) -> None:
    d = MeasureConfig()
    p = sub.add_parser("measure", help="area, volume and curvature integrals of a .shp3 shape")
    p.add_argument("shape", type=Path)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--csv",
        type=Path,
        default=None,
        help="also write the measures as a one-row CSV (the workflow's measurements.csv)",
    )
    p.add_argument(
        "--oversampling",
        type=float,
        default=d.oversampling,
        help="quadrature nodes per (Lmax+1) in theta of the first grid (default: the "
        "geometry's, 3)",
    )
    p.add_argument(
        "--tolerance",
        type=float,
        default=d.tolerance,
        help="relative change between successive grids (doubling the nodes) at which the "
        "measures count as converged (default: spharm_mech.surface.geometry.CONVERGENCE_RTOL)",
    )
    p.add_argument(
        "--max-theta",
        type=int,
        default=d.max_theta,
        help="largest theta node count tried (default: the geometry's MAX_THETA_NODES)",
    )
    p.add_argument(
        "--fixed-grid", action="store_true", help="measure on one grid only (no refinement)"
    )
    p.set_defaults(func=cmd_measure)


def add_synthetic(sub) -> None:
    d = SyntheticConfig()
    p = sub.add_parser("synthetic", help="write the synthetic embryo (.shp3 + nuclei CSV)")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--lmax", type=int, default=d.lmax)
    p.add_argument("--n-nuclei", type=int, default=d.n_nuclei)
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument(
        "--noise",
        type=float,
        default=d.point_noise,
        metavar="SIGMA_UM",
        help=f"gaussian noise added to each nucleus coordinate, um SD, seeded by --seed "
        f"(default {d.point_noise:g}: on the true surface)",
    )
    p.add_argument(
        "--gene-noise",
        type=float,
        default=d.noise,
        help=f"SD of the additive noise on nucleus gene values (default {d.noise:g})",
    )
    p.set_defaults(func=cmd_synthetic)


def add_export(sub) -> None:
    p = sub.add_parser("export", help="triangulate a shape to VTK/VTU/PLY with per-vertex fields")
    p.add_argument("shape", type=Path)
    add_output(p)
    level = ExportConfig.level
    add_level(p, level, f"icosphere level (default {level}: 20,480 triangles)")
    p.add_argument(
        "--reference",
        type=Path,
        default=None,
        help="undeformed .shp3 (a run's activity.shp3): add per-vertex displacement, "
        "displacement_magnitude, displacement_normal (um)",
    )
    add_mirror_option(p)
    p.set_defaults(func=cmd_export)


def add_align(sub) -> None:
    p = sub.add_parser("align", help="canonical pose (Brechbuehler, from L=1) and mirror symmetry")
    p.add_argument("shape", type=Path)
    add_output(p)
    p.add_argument("--ventral-field", help="field expressed ventrally (e.g. sna) to orient d-v")
    p.add_argument("--anterior-field", help="field expressed anteriorly (e.g. Dfd) to orient a-p")
    p.add_argument("--mirror", action="store_true", help="impose sagittal mirror symmetry")
    p.set_defaults(func=cmd_align)


#: This group's sub-commands, in the order ``--help`` lists them.
COMMANDS = (add_measure, add_synthetic, add_export, add_align)
