"""Reconstruction sub-commands (``stages.reconstruct``, ``stages.shapes``): from-points,
from-mesh, reconstruct, convergence, plot."""

from __future__ import annotations

import argparse
from pathlib import Path

from spharm_mech.cli._common import add_level, add_output, progress
from spharm_mech.errors import InputError
from spharm_mech.stages.config import PlotConfig, ReconstructConfig


def config_from_args(args: argparse.Namespace) -> ReconstructConfig:
    """A ReconstructConfig from the parsed options (unset options keep its defaults)."""
    from dataclasses import fields

    names = {f.name for f in fields(ReconstructConfig)}
    given = {k: v for k, v in vars(args).items() if k in names and v is not None}
    if getattr(args, "no_align", False):
        given["align"] = False
    for key in ("ventral_field", "anterior_field"):
        if given.get(key) == "none":
            given[key] = None
    return ReconstructConfig(**given)


def _report_result(result, output: Path) -> int:
    """Print the fitted shape's measures and its distance to the points; exit status 0."""
    m = result.shape.measure()
    fit = result.shape.metadata["fit"]
    print(
        f"shape: {output} (+ .json sidecar): L={m['lmax']}, {len(m['fields'])} fields, "
        f"area {m['area']:.6g} um^2, volume {m['volume']:.6g} um^3, "
        f"total {result.timings['total']:.2f} s"
    )
    if "point_distance" in fit:
        d = fit["point_distance"]
        print(f"points -> fitted surface: median {d['median_um']:.3f} um, p95 {d['p95_um']:.3f} um")
    return 0


def cmd_from_points(args: argparse.Namespace) -> int:
    from spharm_mech.stages.reconstruct import from_points

    result = from_points(
        args.points,
        args.output,
        genes=args.genes,
        config=config_from_args(args),
        progress=progress,
    )
    return _report_result(result, args.output)


def cmd_from_mesh(args: argparse.Namespace) -> int:
    from spharm_mech.stages.reconstruct import from_mesh

    result = from_mesh(args.mesh, args.output, config=config_from_args(args), progress=progress)
    return _report_result(result, args.output)


def cmd_reconstruct(args: argparse.Namespace) -> int:
    from spharm_mech.stages.shapes import reconstruct_sample

    reconstruct_sample(
        args.output,
        config_from_args(args),
        points=args.points,
        genes=args.genes,
        mesh=args.mesh,
        shape=args.shape,
        log=progress,
    )
    return 0


def cmd_convergence(args: argparse.Namespace) -> int:
    from spharm_mech.stages.reconstruct import convergence

    if any(L < 1 for L in args.lmaxes or []):
        raise InputError(f"--lmax values must be >= 1, got {args.lmaxes}")
    csv, png = convergence(
        args.source,
        args.output,
        genes=args.genes,
        lmaxes=args.lmaxes,
        config=config_from_args(args),
        progress=progress,
    )
    print(f"convergence: {csv} and {png}")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from spharm_mech.stages.reconstruct import plot_shape

    for path in plot_shape(args.shape, args.output, fields=args.field, level=args.level):
        print(f"figure: {path}")
    return 0


def _add_fit_options(p: argparse.ArgumentParser, *, lmax: bool = True) -> None:
    d = ReconstructConfig()
    if lmax:
        p.add_argument("--lmax", type=int, default=d.lmax, help=f"SH degree (default {d.lmax})")
    p.add_argument(
        "--smoothing",
        type=float,
        default=d.smoothing,
        help=f"Tikhonov weight on [L(L+1)]^2 c^2 (default {d.smoothing:g})",
    )
    p.add_argument(
        "--area-iterations",
        type=int,
        default=d.area_iterations,
        help="area-relaxation iterations of the sphere map",
    )


def _add_align_options(p: argparse.ArgumentParser) -> None:
    d = ReconstructConfig()
    p.add_argument(
        "--ventral-field",
        default=d.ventral_field,
        help="field orienting d-v (ventral at -z); 'auto' = sna, else twi; 'none' = shape only",
    )
    p.add_argument(
        "--anterior-field",
        default=d.anterior_field,
        help="field orienting a-p (anterior at -x); 'auto' = Dfd; 'none' = shape only",
    )
    p.add_argument("--no-align", action="store_true", help="keep the input frame")


def _add_surface_options(p: argparse.ArgumentParser) -> None:
    d = ReconstructConfig()
    p.add_argument("--genes", type=Path, help="gene table (e.g. BDTNP dge.txt)")
    p.add_argument("--surface-method", choices=["rbf", "poisson"], default=d.surface_method)
    p.add_argument(
        "--target-triangles",
        type=int,
        default=d.target_triangles,
        help="triangles of the surfaced mesh",
    )
    p.add_argument("--spacing", type=float, help="surfacing grid step, um (default extent/200)")


#: The rest of the workflow's ``reconstruct`` block (ReconstructConfig): (field, type, help).
_BLOCK_OPTIONS = (
    ("conformal_weight", float, "conformal term of the sphere map's area relaxation"),
    ("field_neighbours", int, "k of the k-NN transfer of point values to vertices"),
    ("field_sigma", float, "its Gaussian width, um (default: median nucleus spacing)"),
    ("max_hole_edges", int, "a mesh: refuse to close a hole with more boundary edges"),
    ("min_points", int, "fewest points the readers accept"),
)


def _add_block_options(p: argparse.ArgumentParser) -> None:
    """:data:`_BLOCK_OPTIONS` as ``--conformal-weight`` and so on, defaults from the config."""
    d = ReconstructConfig()
    for name, kind, text in _BLOCK_OPTIONS:
        flag = "--" + name.replace("_", "-")
        p.add_argument(flag, type=kind, default=getattr(d, name), help=text)


def _add_chain_options(p: argparse.ArgumentParser, func, *, surface: bool = True) -> None:
    """The output, the chain's options (surfacing if ``surface``, fit, pose) and ``func``."""
    add_output(p, "output .shp3")
    if surface:
        _add_surface_options(p)
    _add_fit_options(p)
    _add_align_options(p)
    p.set_defaults(func=func)


def add_from_points(sub) -> None:
    p = sub.add_parser(
        "from-points", help="points (+ genes) -> surface -> sphere map -> SH fit -> canonical pose"
    )
    p.add_argument("points", type=Path, help="CSV/TSV/PLY points or BDTNP geometry.txt (um)")
    _add_chain_options(p, cmd_from_points)


def add_from_mesh(sub) -> None:
    p = sub.add_parser(
        "from-mesh", help="mesh -> hole fill/genus-0 check -> sphere map -> SH fit -> pose"
    )
    p.add_argument("mesh", type=Path, help="triangle mesh (PLY/OBJ/STL/OFF), um")
    p.add_argument(
        "--max-hole-edges",
        type=int,
        default=ReconstructConfig.max_hole_edges,
        help="refuse to close a hole with more boundary edges",
    )
    _add_chain_options(p, cmd_from_mesh, surface=False)


def add_reconstruct(sub) -> None:
    p = sub.add_parser(
        "reconstruct",
        help="the workflow's reconstruct stage: points, a mesh or an SH shape -> aligned .shp3",
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--points", type=Path, help="nuclei table / BDTNP geometry.txt / PLY")
    src.add_argument("--mesh", type=Path, help="triangle mesh (PLY/OBJ/STL/OFF)")
    src.add_argument(
        "--shape", type=Path, help="an SH shape (.shp3 [+ .json sidecar]): truncate and align"
    )
    _add_chain_options(p, cmd_reconstruct)
    _add_block_options(p)


def add_convergence(sub) -> None:
    p = sub.add_parser(
        "convergence", help="percent error of area, volume, distance vs Lmax (CSV + PNG)"
    )
    p.add_argument("source", type=Path, help="mesh or points file")
    add_output(p, "output folder")
    p.add_argument(
        "--lmax",
        dest="lmaxes",
        type=int,
        nargs="+",
        default=None,
        help="degrees to fit (default 4 6 ... 36)",
    )
    _add_surface_options(p)
    _add_fit_options(p, lmax=False)
    p.set_defaults(func=cmd_convergence)


def add_plot(sub) -> None:
    p = sub.add_parser("plot", help="angular (theta, phi) maps and 3D views of a shape as PNG")
    p.add_argument("shape", type=Path)
    add_output(p, "output folder")
    p.add_argument(
        "--field",
        nargs="+",
        default=None,
        help="fields to draw (also mean_curvature, x, y, z); default sna/twi or mean_curvature",
    )
    add_level(p, PlotConfig.level, "icosphere level of the 3D view")
    p.set_defaults(func=cmd_plot)


#: This group's sub-commands, in the order ``--help`` lists them.
COMMANDS = (add_from_points, add_from_mesh, add_reconstruct, add_convergence, add_plot)
