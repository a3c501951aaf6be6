"""Analysis sub-commands (``stages.analysis``, ``stages.compare``): predict, the comparisons
with tracks and cells, synthetic observations, the symmetry study."""

from __future__ import annotations

import argparse
from pathlib import Path

from spharm_mech.cli._common import (
    add_dt,
    add_output,
    add_reference_arguments,
    add_track_columns,
    given,
    to_stderr,
)
from spharm_mech.stages.config import (
    CompareConfig,
    ObservationsConfig,
    PredictConfig,
    SymmetryConfig,
)


def cmd_predict(args: argparse.Namespace) -> int:
    from spharm_mech.stages.analysis import predict_fields

    predict_fields(
        args.reference, args.deformed, args.output, **given(args, "dt", "level", "mirror")
    )
    print(f"predicted flow and anisotropy: {args.output}")
    return 0


def _comparison_kwargs(args: argparse.Namespace) -> dict:
    """The keywords both comparisons take: registration, bootstrap, mirror, log."""
    return {
        "transform_path": args.transform,
        **given(args, "sidecar", "canonical", "max_distance", "n_boot", "seed", "mirror"),
        "log": to_stderr,  # warnings (e.g. "assuming 1 min per frame") reach the console
    }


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


def cmd_compare_tracks(args: argparse.Namespace) -> int:
    from spharm_mech.stages.compare import compare_tracks

    compare_tracks(
        args.reference,
        args.deformed,
        args.tracks,
        args.output,
        use_frames=args.frames or None,
        **given(args, "t0", "t1", "minutes_per_unit", "dt_sim", "regions"),
        **_track_option_kwargs(args),
        **_comparison_kwargs(args),
    )
    print(f"flow comparison: {args.output}")
    return 0


def cmd_compare_cells(args: argparse.Namespace) -> int:
    from spharm_mech.stages.compare import compare_cells

    files = (args.reference, args.deformed, args.cells, args.output)
    compare_cells(*files, scale=args.scale, **_comparison_kwargs(args))
    print(f"anisotropy comparison: {args.output}")
    return 0


def cmd_synthetic_observations(args: argparse.Namespace) -> int:
    from spharm_mech.stages.analysis import make_synthetic

    options = given(args, "n_tracks", "n_cells", "noise", "cell_noise", "seed", "mirror")
    make_synthetic(args.reference, args.truth, args.output, **options)
    print(f"synthetic observations (labelled synthetic): {args.output}")
    return 0


def cmd_symmetry(args: argparse.Namespace) -> int:
    from spharm_mech.stages.analysis import run_symmetry_study

    run_symmetry_study(
        args.shape,
        args.output,
        simulation=args.config,
        symmetric_activity=not args.asymmetric_activity,
        **given(args, "replicates", "lmax", "perturbation", "seed", "dt"),
        log=to_stderr,
    )
    print(f"symmetry study: {args.output}")
    return 0


def add_predict(sub) -> None:
    d = PredictConfig()
    p = sub.add_parser("predict", help="flow, strain and a-p anisotropy of a simulated step")
    add_reference_arguments(p)
    add_output(p)
    add_dt(p, "--dt", f"minutes per step (velocity = u/dt; {d.dt:g})")
    p.add_argument("--level", type=int, default=d.level, help="icosphere level of the output mesh")
    p.set_defaults(func=cmd_predict)


def _add_comparison_options(p: argparse.ArgumentParser) -> None:
    """How observations reach the canonical frame (stages.compare.observation_transform),
    and the distance cut and bootstrap of both comparisons."""
    d = CompareConfig()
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
    p.add_argument("--max-distance", type=float, default=d.max_distance, help="um from the surface")
    p.add_argument("--n-boot", type=int, default=d.n_boot, help="bootstrap resamples")
    p.add_argument("--seed", type=int, default=d.seed, help="bootstrap seed")


def add_compare_tracks(sub) -> None:
    d = CompareConfig()
    p = sub.add_parser("compare-tracks", help="simulated flow vs tracked cells, per region")
    add_reference_arguments(p)
    p.add_argument(
        "tracks",
        type=Path,
        help="TrackMate spots CSV/TSV or XML, track_id,t,x,y,z CSV, or any table with --columns",
    )
    add_output(p)
    p.add_argument("--t0", type=float, required=True, help="first time point (or frame)")
    p.add_argument("--t1", type=float, required=True, help="second time point (or frame)")
    p.add_argument("--frames", action="store_true", help="t0/t1 are frame numbers")
    p.add_argument(
        "--minutes-per-unit",
        type=float,
        default=d.minutes_per_unit,
        help="minutes per time unit (or per frame with --frames); --time-scale overrides it",
    )
    add_track_columns(p)
    p.add_argument(
        "--allow-2d",
        action="store_true",
        help="compare 2D tracks (all z equal) with the 3D surface anyway",
    )
    add_dt(p, "--dt-sim", "minutes the simulated step spans (the workflow's analysis.dt)")
    p.add_argument("--regions", type=Path, default=None, help="YAML region definitions")
    _add_comparison_options(p)
    p.set_defaults(func=cmd_compare_tracks)


def add_compare_cells(sub) -> None:
    p = sub.add_parser("compare-cells", help="simulated vs segmented-cell a-p anisotropy")
    add_reference_arguments(p)
    p.add_argument("cells", type=Path, help="CSV of centroids + semi-axes or covariances")
    p.add_argument("--scale", default=None, help="um per unit of x,y,z (one number or three)")
    add_output(p)
    _add_comparison_options(p)
    p.set_defaults(func=cmd_compare_cells)


def add_synthetic_observations(sub) -> None:
    d = ObservationsConfig()
    p = sub.add_parser(
        "synthetic-observations", help="synthetic tracks and cells from a known deformed shape"
    )
    add_reference_arguments(p, "truth")
    add_output(p)
    p.add_argument("--n-tracks", type=int, default=d.n_tracks)
    p.add_argument("--n-cells", type=int, default=d.n_cells)
    p.add_argument("--noise", type=float, default=d.noise, help="um of position noise")
    p.add_argument(
        "--cell-noise", type=float, default=d.cell_noise, help="relative noise on cell semi-axes"
    )
    p.add_argument("--seed", type=int, default=d.seed)
    p.set_defaults(func=cmd_synthetic_observations)


def add_symmetry(sub) -> None:
    d = SymmetryConfig()
    p = sub.add_parser("symmetry", help="the Fig. 4 symmetry study (reduced/mirrored outlines)")
    p.add_argument("shape", type=Path, help="canonical .shp3 with gene fields")
    add_output(p)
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
    add_dt(p, "--dt", "minutes per step")
    p.add_argument("--seed", type=int, default=d.seed)
    p.set_defaults(func=cmd_symmetry)


#: This group's sub-commands, in the order ``--help`` lists them.
COMMANDS = (
    add_predict,
    add_compare_tracks,
    add_compare_cells,
    add_synthetic_observations,
    add_symmetry,
)
