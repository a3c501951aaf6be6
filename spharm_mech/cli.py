"""``spharm-mech`` command line: thin subcommands over the package's stage functions.

Bad input ends with one line ``spharm-mech: error: <file>: <problem>`` and exit
status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from spharm_mech import __version__
from spharm_mech.errors import InputError

# the options' defaults: one dataclass per stage (import-light, no numpy)
from spharm_mech.stages.config import (
    CompareConfig,
    ExportConfig,
    MeasureConfig,
    ObservationsConfig,
    PlotConfig,
    PredictConfig,
    ReconstructConfig,
    SymmetryConfig,
    SyntheticConfig,
)


def _cmd_measure(args: argparse.Namespace) -> int:
    from spharm_mech.stages.shapes import measure_shape

    config = MeasureConfig(
        oversampling=args.oversampling,
        tolerance=args.tolerance,
        max_theta=args.max_theta,
        fixed_grid=args.fixed_grid,
    )
    result = measure_shape(args.shape, args.csv, config)
    quadrature = result["quadrature"]
    if quadrature["converged"] is False:
        print(f"spharm-mech: warning: {args.shape}: {quadrature['reason']}", file=sys.stderr)
    if args.json:
        # valid JSON always: null where a value is undefined, never a bare NaN
        def safe(v):
            if isinstance(v, dict):
                return {k: safe(x) for k, x in v.items()}
            if isinstance(v, list):
                return [safe(x) for x in v]
            return None if isinstance(v, float) and not math.isfinite(v) else v

        print(json.dumps(safe(result), allow_nan=False))
    else:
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


def _cmd_synthetic(args: argparse.Namespace) -> int:
    from spharm_mech.stages.shapes import write_synthetic_embryo

    out = Path(args.output)
    config = SyntheticConfig(
        lmax=args.lmax,
        n_nuclei=args.n_nuclei,
        seed=args.seed,
        noise=args.gene_noise,
        point_noise=args.noise,
    )
    embryo = write_synthetic_embryo(out / "embryo.shp3", out / "nuclei.csv", config)
    print(
        f"synthetic embryo: {out / 'embryo.shp3'} and {len(embryo.nuclei)} nuclei in "
        f"{out / 'nuclei.csv'}"
    )
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from spharm_mech.stages.shapes import export_mesh

    path = export_mesh(
        args.shape,
        args.output,
        ExportConfig(level=args.level),
        reference=args.reference,
        mirror=args.mirror,
    )
    print(f"mesh: {path}")
    return 0


def _cmd_align(args: argparse.Namespace) -> int:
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


def _config_from_args(args: argparse.Namespace):
    """A ReconstructConfig from the parsed options (unset options keep its defaults)."""
    from dataclasses import fields

    from spharm_mech.fit.config import ReconstructConfig

    names = {f.name for f in fields(ReconstructConfig)}
    given = {k: v for k, v in vars(args).items() if k in names and v is not None}
    if getattr(args, "no_align", False):
        given["align"] = False
    for key in ("ventral_field", "anterior_field"):
        if given.get(key) == "none":
            given[key] = None
    return ReconstructConfig(**given)


def _progress(line: str) -> None:
    print(line, flush=True)


def _to_stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _report_result(result, output: Path) -> None:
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


def _cmd_from_points(args: argparse.Namespace) -> int:
    from spharm_mech.stages.reconstruct import from_points

    result = from_points(
        args.points,
        args.output,
        genes=args.genes,
        config=_config_from_args(args),
        progress=_progress,
    )
    _report_result(result, args.output)
    return 0


def _cmd_from_mesh(args: argparse.Namespace) -> int:
    from spharm_mech.stages.reconstruct import from_mesh

    result = from_mesh(args.mesh, args.output, config=_config_from_args(args), progress=_progress)
    _report_result(result, args.output)
    return 0


def _cmd_reconstruct(args: argparse.Namespace) -> int:
    from spharm_mech.stages.shapes import reconstruct_sample

    reconstruct_sample(
        args.output,
        _config_from_args(args),
        points=args.points,
        genes=args.genes,
        mesh=args.mesh,
        shape=args.shape,
        log=_progress,
    )
    return 0


def _cmd_convergence(args: argparse.Namespace) -> int:
    from spharm_mech.stages.reconstruct import convergence

    if any(L < 1 for L in args.lmaxes or []):
        raise InputError(f"--lmax values must be >= 1, got {args.lmaxes}")
    csv, png = convergence(
        args.source,
        args.output,
        genes=args.genes,
        lmaxes=args.lmaxes,
        config=_config_from_args(args),
        progress=_progress,
    )
    print(f"convergence: {csv} and {png}")
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    from spharm_mech.stages.reconstruct import plot_shape

    for path in plot_shape(args.shape, args.output, fields=args.field, level=args.level):
        print(f"figure: {path}")
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    from spharm_mech.stages.simulate import simulate_shape, staged_folder

    # written beside the target and moved into place when complete: a crash or Ctrl-C
    # leaves no partial folder and an existing result untouched
    with staged_folder(args.output) as tmp:
        summary = simulate_shape(args.shape, tmp, config_path=args.config)
    if summary["status"] != "ok":
        print(f"spharm-mech: error: {args.shape}: {summary['error']}", file=sys.stderr)
        return 3
    print(f"simulation: {len(summary['steps'])} steps in {args.output}")
    return 0


def _cmd_predict(args: argparse.Namespace) -> int:
    from spharm_mech.stages.analysis import predict_fields

    predict_fields(
        args.reference,
        args.deformed,
        args.output,
        dt=args.dt,
        level=args.level,
        mirror=args.mirror,
    )
    print(f"predicted flow and anisotropy: {args.output}")
    return 0


def _track_option_kwargs(args: argparse.Namespace) -> dict:
    """``--columns`` (ROLE=COLUMN,... or a YAML file), ``--scale``, ``--time-scale``,
    ``--allow-2d`` as keyword arguments of the track readers and comparisons."""
    from spharm_mech.io.tracks import track_options

    opts = track_options(args.columns, args.scale, args.time_scale, args.allow_2d)
    return {
        "columns": opts.columns,
        "scale": opts.scale,
        "time_scale": opts.time_scale,
        "allow_2d": opts.allow_2d,
    }


def _cmd_compare_tracks(args: argparse.Namespace) -> int:
    from spharm_mech.stages.compare import compare_tracks

    compare_tracks(
        args.reference,
        args.deformed,
        args.tracks,
        args.output,
        t0=args.t0,
        t1=args.t1,
        use_frames=args.frames or None,
        minutes_per_unit=args.minutes_per_unit,
        **_track_option_kwargs(args),
        transform_path=args.transform,
        sidecar=args.sidecar,
        canonical=args.canonical,
        dt_sim=args.dt_sim,
        regions=args.regions,
        max_distance=args.max_distance,
        n_boot=args.n_boot,
        seed=args.seed,
        mirror=args.mirror,
        log=_to_stderr,  # warnings (e.g. "assuming 1 min per frame") reach the console
    )
    print(f"flow comparison: {args.output}")
    return 0


def _cmd_compare_cells(args: argparse.Namespace) -> int:
    from spharm_mech.stages.compare import compare_cells

    compare_cells(
        args.reference,
        args.deformed,
        args.cells,
        args.output,
        transform_path=args.transform,
        sidecar=args.sidecar,
        canonical=args.canonical,
        scale=args.scale,
        max_distance=args.max_distance,
        n_boot=args.n_boot,
        seed=args.seed,
        mirror=args.mirror,
        log=_to_stderr,
    )
    print(f"anisotropy comparison: {args.output}")
    return 0


def _cmd_synthetic_observations(args: argparse.Namespace) -> int:
    from spharm_mech.stages.analysis import make_synthetic

    make_synthetic(
        args.reference,
        args.truth,
        args.output,
        n_tracks=args.n_tracks,
        n_cells=args.n_cells,
        noise=args.noise,
        cell_noise=args.cell_noise,
        seed=args.seed,
        mirror=args.mirror,
    )
    print(f"synthetic observations (labelled synthetic): {args.output}")
    return 0


def _cmd_symmetry(args: argparse.Namespace) -> int:
    from spharm_mech.stages.analysis import run_symmetry_study

    run_symmetry_study(
        args.shape,
        args.output,
        simulation=args.config,
        replicates=args.replicates,
        lmax=args.lmax,
        perturbation=args.perturbation,
        symmetric_activity=not args.asymmetric_activity,
        seed=args.seed,
        dt=args.dt,
        log=_to_stderr,
    )
    print(f"symmetry study: {args.output}")
    return 0


def _cmd_plot_scenario(args: argparse.Namespace) -> int:
    from spharm_mech.stages.scenario import plot_scenario

    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    activity_png, displacement_png = out / "activity.png", out / "displacement.png"
    plot_scenario(
        args.activity,
        args.final,
        activity_png,
        displacement_png,
        level=args.level,
        mirror=args.mirror,
    )
    print(f"figures: {activity_png}, {displacement_png}")
    return 0


def _cmd_viewer(args: argparse.Namespace) -> int:
    from spharm_mech.stages.scenario import write_scenario_viewer

    path = write_scenario_viewer(
        args.reference,
        args.steps,
        args.output,
        level=args.level,
        mirror=args.mirror,
        title=args.title,
    )
    print(f"viewer: {path}")
    return 0


def _cmd_steps_table(args: argparse.Namespace) -> int:
    from spharm_mech.stages.scenario import steps_table

    table = steps_table(args.summary, args.output)
    print(f"steps table: {args.output} ({len(table)} steps)")
    return 0


def _cmd_inspect(args: argparse.Namespace) -> int:
    from spharm_mech.stages.inspect import format_text, inspect_file, to_json

    report = inspect_file(
        args.file,
        kind=args.kind,
        columns=args.columns,
        scale=args.scale,
        time_scale=args.time_scale,
    )
    print(to_json(report, indent=2) if args.json else format_text(report))
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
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


def _add_reference_arguments(p: argparse.ArgumentParser, deformed: str = "deformed") -> None:
    """Positional reference + step, and the mirror setting of the step's simulation."""
    p.add_argument("reference", type=Path, help="undeformed .shp3 (a run's activity.shp3)")
    p.add_argument(deformed, type=Path, help="a simulated step's shape.shp3")
    _add_mirror_option(p)


def _add_mirror_option(p: argparse.ArgumentParser) -> None:
    """``--mirror/--no-mirror``: the mirror setting of the step's simulation."""
    p.add_argument(
        "--mirror",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="the simulation imposed sagittal mirror symmetry, so displacements are taken "
        "from the mirror projection of the reference (default: as the step's sidecar "
        "says, else inferred from the shapes)",
    )


def _add_track_options(p: argparse.ArgumentParser) -> None:
    """Column mapping, scales and the 2D switch of the commands that read tracks."""
    p.add_argument(
        "--columns",
        help="column for each role: track=..,t=..(or frame=..),x=..,y=..,z=.. ; or a YAML file "
        "with columns, scale, time_scale",
    )
    p.add_argument(
        "--scale",
        help="um per unit of x,y,z (one number or three); overrides the file's stated unit",
    )
    p.add_argument(
        "--time-scale",
        help="minutes per time unit (or per frame); overrides the file's stated unit",
    )
    p.add_argument(
        "--allow-2d",
        action="store_true",
        help="compare 2D tracks (all z equal) with the 3D surface anyway",
    )


def _add_measure(sub) -> None:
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
        default=MeasureConfig.oversampling,
        help="quadrature nodes per (Lmax+1) in theta of the first grid (default: the "
        "geometry's, 3)",
    )
    p.add_argument(
        "--tolerance",
        type=float,
        default=MeasureConfig.tolerance,
        help="relative change between successive grids (doubling the nodes) at which the "
        "measures count as converged (default: spharm_mech.surface.geometry.CONVERGENCE_RTOL)",
    )
    p.add_argument(
        "--max-theta",
        type=int,
        default=MeasureConfig.max_theta,
        help="largest theta node count tried (default: the geometry's MAX_THETA_NODES)",
    )
    p.add_argument(
        "--fixed-grid", action="store_true", help="measure on one grid only (no refinement)"
    )
    p.set_defaults(func=_cmd_measure)


def _add_synthetic(sub) -> None:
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
    p.set_defaults(func=_cmd_synthetic)


def _add_export(sub) -> None:
    p = sub.add_parser("export", help="triangulate a shape to VTK/VTU/PLY with per-vertex fields")
    p.add_argument("shape", type=Path)
    p.add_argument("-o", "--output", required=True, type=Path)
    p.add_argument(
        "--level",
        type=int,
        default=ExportConfig.level,
        help=f"icosphere level (default {ExportConfig.level}: 20,480 triangles)",
    )
    p.add_argument(
        "--reference",
        type=Path,
        default=None,
        help="undeformed .shp3 (a run's activity.shp3): add per-vertex displacement, "
        "displacement_magnitude, displacement_normal (um)",
    )
    _add_mirror_option(p)
    p.set_defaults(func=_cmd_export)


def _add_align(sub) -> None:
    p = sub.add_parser("align", help="canonical pose (Brechbuehler, from L=1) and mirror symmetry")
    p.add_argument("shape", type=Path)
    p.add_argument("-o", "--output", required=True, type=Path)
    p.add_argument("--ventral-field", help="field expressed ventrally (e.g. sna) to orient d-v")
    p.add_argument("--anterior-field", help="field expressed anteriorly (e.g. Dfd) to orient a-p")
    p.add_argument("--mirror", action="store_true", help="impose sagittal mirror symmetry")
    p.set_defaults(func=_cmd_align)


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


def _add_from_points(sub) -> None:
    p = sub.add_parser(
        "from-points", help="points (+ genes) -> surface -> sphere map -> SH fit -> canonical pose"
    )
    p.add_argument("points", type=Path, help="CSV/TSV/PLY points or BDTNP geometry.txt (um)")
    p.add_argument("-o", "--output", required=True, type=Path, help="output .shp3")
    _add_surface_options(p)
    _add_fit_options(p)
    _add_align_options(p)
    p.set_defaults(func=_cmd_from_points)


def _add_from_mesh(sub) -> None:
    p = sub.add_parser(
        "from-mesh", help="mesh -> hole fill/genus-0 check -> sphere map -> SH fit -> pose"
    )
    p.add_argument("mesh", type=Path, help="triangle mesh (PLY/OBJ/STL/OFF), um")
    p.add_argument("-o", "--output", required=True, type=Path, help="output .shp3")
    p.add_argument(
        "--max-hole-edges",
        type=int,
        default=ReconstructConfig.max_hole_edges,
        help="refuse to close a hole with more boundary edges",
    )
    _add_fit_options(p)
    _add_align_options(p)
    p.set_defaults(func=_cmd_from_mesh)


def _add_reconstruct(sub) -> None:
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
    p.add_argument("-o", "--output", required=True, type=Path, help="output .shp3")
    _add_surface_options(p)
    _add_fit_options(p)
    _add_align_options(p)
    p.set_defaults(func=_cmd_reconstruct)


def _add_convergence(sub) -> None:
    p = sub.add_parser(
        "convergence", help="percent error of area, volume, distance vs Lmax (CSV + PNG)"
    )
    p.add_argument("source", type=Path, help="mesh or points file")
    p.add_argument("-o", "--output", required=True, type=Path, help="output folder")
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
    p.set_defaults(func=_cmd_convergence)


def _add_plot(sub) -> None:
    p = sub.add_parser("plot", help="angular (theta, phi) maps and 3D views of a shape as PNG")
    p.add_argument("shape", type=Path)
    p.add_argument("-o", "--output", required=True, type=Path, help="output folder")
    p.add_argument(
        "--field",
        nargs="+",
        default=None,
        help="fields to draw (also mean_curvature, x, y, z); default sna/twi or mean_curvature",
    )
    p.add_argument(
        "--level", type=int, default=PlotConfig.level, help="icosphere level of the 3D view"
    )
    p.set_defaults(func=_cmd_plot)


def _add_simulate(sub) -> None:
    p = sub.add_parser("simulate", help="gamma-stepped shell mechanics of a canonical shape")
    p.add_argument("shape", type=Path, help="canonical .shp3 with the genes the events need")
    p.add_argument("--config", type=Path, help="simulation YAML (default: the paper's VFI run)")
    p.add_argument("-o", "--output", required=True, type=Path, help="output folder")
    p.set_defaults(func=_cmd_simulate)


def _add_steps_table(sub) -> None:
    p = sub.add_parser("steps-table", help="per gamma step of a run: energies, checks (CSV)")
    p.add_argument("summary", type=Path, help="a run's summary.json")
    p.add_argument("-o", "--output", required=True, type=Path, help="output CSV")
    p.set_defaults(func=_cmd_steps_table)


def _add_plot_scenario(sub) -> None:
    p = sub.add_parser(
        "plot-scenario", help="a run's activity map(s) and last step coloured by displacement"
    )
    p.add_argument("activity", type=Path, help="the run's activity.shp3 (undeformed + maps)")
    p.add_argument("final", type=Path, help="the last gamma step's shape.shp3")
    p.add_argument(
        "-o", "--output", required=True, type=Path, help="folder: activity.png, displacement.png"
    )
    p.add_argument(
        "--level", type=int, default=PlotConfig.level, help="icosphere level of the 3D view"
    )
    _add_mirror_option(p)
    p.set_defaults(func=_cmd_plot_scenario)


def _add_viewer(sub) -> None:
    p = sub.add_parser("viewer", help="interactive 3D viewer of a run (one self-contained HTML)")
    p.add_argument("reference", type=Path, help="the run's activity.shp3 (undeformed + fields)")
    p.add_argument("steps", type=Path, nargs="*", help="the gamma steps' shape.shp3, in order")
    p.add_argument("-o", "--output", required=True, type=Path, help="output .html")
    p.add_argument("--level", type=int, default=PlotConfig.level, help="icosphere level")
    p.add_argument("--title", default="", help="page title")
    _add_mirror_option(p)
    p.set_defaults(func=_cmd_viewer)


def _add_predict(sub) -> None:
    d = PredictConfig()
    p = sub.add_parser("predict", help="flow, strain and a-p anisotropy of a simulated step")
    _add_reference_arguments(p)
    p.add_argument("-o", "--output", required=True, type=Path)
    p.add_argument(
        "--dt", type=float, default=d.dt, help=f"minutes per step (velocity = u/dt; {d.dt:g})"
    )
    p.add_argument("--level", type=int, default=d.level, help="icosphere level of the output mesh")
    p.set_defaults(func=_cmd_predict)


def _add_registration_options(p: argparse.ArgumentParser) -> None:
    """How observations reach the canonical frame (stages.compare.observation_transform)."""
    p.add_argument("--transform", type=Path, default=None, help="JSON rigid transform to canonical")
    p.add_argument(
        "--sidecar",
        type=Path,
        default=None,
        help="a shape's .shp3.json: register with the alignment that put its points in the "
        "canonical frame (as the workflow does for the samples table's files)",
    )
    p.add_argument(
        "--canonical",
        action="store_true",
        help="the observations are in the canonical frame already (identity transform)",
    )


def _add_compare_tracks(sub) -> None:
    d = CompareConfig()
    p = sub.add_parser("compare-tracks", help="simulated flow vs tracked cells, per region")
    _add_reference_arguments(p)
    p.add_argument(
        "tracks",
        type=Path,
        help="TrackMate spots CSV/TSV or XML, track_id,t,x,y,z CSV, or any table with --columns",
    )
    p.add_argument("-o", "--output", required=True, type=Path)
    p.add_argument("--t0", type=float, required=True, help="first time point (or frame)")
    p.add_argument("--t1", type=float, required=True, help="second time point (or frame)")
    p.add_argument("--frames", action="store_true", help="t0/t1 are frame numbers")
    p.add_argument(
        "--minutes-per-unit",
        type=float,
        default=d.minutes_per_unit,
        help="minutes per time unit (or per frame with --frames); --time-scale overrides it",
    )
    _add_track_options(p)
    _add_registration_options(p)
    p.add_argument(
        "--dt-sim",
        type=float,
        default=PredictConfig.dt,
        help="minutes the simulated step spans (the workflow's analysis.dt)",
    )
    p.add_argument("--regions", type=Path, default=None, help="YAML region definitions")
    p.add_argument("--max-distance", type=float, default=d.max_distance, help="um from the surface")
    p.add_argument("--n-boot", type=int, default=d.n_boot)
    p.add_argument("--seed", type=int, default=d.seed)
    p.set_defaults(func=_cmd_compare_tracks)


def _add_compare_cells(sub) -> None:
    d = CompareConfig()
    p = sub.add_parser("compare-cells", help="simulated vs segmented-cell a-p anisotropy")
    _add_reference_arguments(p)
    p.add_argument("cells", type=Path, help="CSV of centroids + semi-axes or covariances")
    p.add_argument("--scale", default=None, help="um per unit of x,y,z (one number or three)")
    p.add_argument("-o", "--output", required=True, type=Path)
    _add_registration_options(p)
    p.add_argument("--max-distance", type=float, default=d.max_distance)
    p.add_argument("--n-boot", type=int, default=d.n_boot)
    p.add_argument("--seed", type=int, default=d.seed)
    p.set_defaults(func=_cmd_compare_cells)


def _add_synthetic_observations(sub) -> None:
    d = ObservationsConfig()
    p = sub.add_parser(
        "synthetic-observations", help="synthetic tracks and cells from a known deformed shape"
    )
    _add_reference_arguments(p, "truth")
    p.add_argument("-o", "--output", required=True, type=Path)
    p.add_argument("--n-tracks", type=int, default=d.n_tracks)
    p.add_argument("--n-cells", type=int, default=d.n_cells)
    p.add_argument("--noise", type=float, default=d.noise, help="um of position noise")
    p.add_argument(
        "--cell-noise", type=float, default=d.cell_noise, help="relative noise on cell semi-axes"
    )
    p.add_argument("--seed", type=int, default=d.seed)
    p.set_defaults(func=_cmd_synthetic_observations)


def _add_symmetry(sub) -> None:
    d = SymmetryConfig()
    p = sub.add_parser("symmetry", help="the Fig. 4 symmetry study (reduced/mirrored outlines)")
    p.add_argument("shape", type=Path, help="canonical .shp3 with gene fields")
    p.add_argument("-o", "--output", required=True, type=Path)
    p.add_argument("--config", type=Path, default=None, help="simulation YAML")
    p.add_argument("--replicates", type=int, default=d.replicates)
    p.add_argument("--lmax", type=int, default=d.lmax)
    p.add_argument(
        "--perturbation", type=float, default=d.perturbation, help="um, breaks exact symmetry"
    )
    p.add_argument(
        "--asymmetric-activity",
        action="store_true",
        default=not d.symmetric_activity,
        help="keep the gene-derived map as is (default: a-p symmetrised)",
    )
    p.add_argument("--dt", type=float, default=PredictConfig.dt, help="minutes per step")
    p.add_argument("--seed", type=int, default=d.seed)
    p.set_defaults(func=_cmd_symmetry)


def _add_inspect(sub) -> None:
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
    p.add_argument("--columns", help="tracks: ROLE=COLUMN,... mapping or a YAML file")
    p.add_argument("--scale", help="tracks, cells: um per unit of x,y,z (one number or three)")
    p.add_argument("--time-scale", help="tracks: minutes per time unit (or per frame)")
    p.set_defaults(func=_cmd_inspect)


def _add_bench(sub) -> None:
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
    p.set_defaults(func=_cmd_bench)


#: One function per sub-command, in the order ``--help`` lists them.
SUBCOMMANDS = (
    _add_measure,
    _add_synthetic,
    _add_export,
    _add_align,
    _add_from_points,
    _add_from_mesh,
    _add_reconstruct,
    _add_convergence,
    _add_plot,
    _add_simulate,
    _add_steps_table,
    _add_plot_scenario,
    _add_viewer,
    _add_predict,
    _add_compare_tracks,
    _add_compare_cells,
    _add_synthetic_observations,
    _add_symmetry,
    _add_inspect,
    _add_bench,
)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``spharm-mech``: one ``_add_<command>`` per sub-command."""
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


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        from spharm_mech.threads import limit_threads

        limit_threads(args.threads)  # before any work: one BLAS thread unless asked
        return args.func(args)
    except InputError as exc:
        print(f"spharm-mech: error: {exc}", file=sys.stderr)
        return 2
    except (FileNotFoundError, IsADirectoryError, PermissionError) as exc:
        print(f"spharm-mech: error: {exc.filename}: {exc.strerror}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
