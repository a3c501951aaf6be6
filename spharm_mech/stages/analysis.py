"""File-in/file-out wrappers of the analysis: predicted fields, comparisons, symmetry study.

Outputs (each function writes into ``out_dir``)::

    predict_fields     fields.csv (per vertex), indicators.json, flow.png, anisotropy.png
    compare_tracks     metrics.csv (tidy), points.csv, regions.png, flow.png,
                       speed_histograms.png, rose.png, observed_interpolated.png, report.json
    compare_cells      metrics.csv (tidy), cells.csv, anisotropy.png, report.json
    make_synthetic     tracks.csv (plain), tracks_trackmate.csv, cells.csv, truth.json
    run_symmetry_study replicates.csv, summary.csv, summary.json, symmetry.png
                       (+ simulation.yaml when given the mechanics as a mapping)

Parameters and their defaults: :mod:`spharm_mech.analysis.config` (one dataclass per
workflow block); the workflow scripts and the command line call these functions.

Synthetic inputs are labelled ``synthetic`` in every table, JSON and figure title.

Displacements are taken from the undeformed shape the simulation really started
from: with mirror symmetry (``mirror``, default from the step's sidecar) the
sagittal mirror projection of the given reference
(:func:`~spharm_mech.analysis.reference.simulation_reference`); the JSON outputs
name the given file and say ``reference_mirrored``.
"""

from __future__ import annotations

import contextlib
import json
import numbers
import os
import time
import warnings
from collections.abc import Callable, Iterator, Mapping, MutableMapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from spharm_mech.analysis.compare import compare_anisotropy, compare_flow
from spharm_mech.analysis.config import (
    CompareConfig,
    ObservationsConfig,
    PredictConfig,
    SymmetryConfig,
)
from spharm_mech.analysis.flow import (
    flow_on_triangulation,
    projection_mesh,
    surface_frame_at,
)
from spharm_mech.analysis.indicators import flow_indicators
from spharm_mech.analysis.observations import (
    attach_to_surface,
    interpolate_on_surface,
    map_cells,
    read_cells,
    read_tracks,
    read_transform,
    track_displacements,
    transform_from_dict,
)
from spharm_mech.analysis.reference import read_simulation_pair
from spharm_mech.analysis.regions import embryo_coordinates, regions_from_config
from spharm_mech.analysis.strain import strain_at
from spharm_mech.errors import InputError
from spharm_mech.io.shp3 import read_shp3
from spharm_mech.io.tables import write_csv
from spharm_mech.io.tracks import check_tracks_for_comparison, frame_minutes, track_info

if TYPE_CHECKING:
    from spharm_mech.analysis.compare import FlowComparison
    from spharm_mech.analysis.observations import RigidTransform
    from spharm_mech.analysis.regions import Region
    from spharm_mech.surface.shape import SHShape, Triangulation

PathLike = str | os.PathLike


def _log(log: Callable[[str], None] | None) -> Callable[[str], None]:
    return log or (lambda line: None)


@contextlib.contextmanager
def _timed(timings: MutableMapping[str, float] | None, part: str) -> Iterator[None]:
    """Add the wall time of the block to ``timings[part]`` (s), if ``timings`` is given."""
    start = time.perf_counter()
    try:
        yield
    finally:
        if timings is not None:
            timings[part] = timings.get(part, 0.0) + time.perf_counter() - start


def _json(path: Path, data: Mapping) -> None:
    path.write_text(json.dumps(data, indent=2, default=lambda o: np.asarray(o).tolist()) + "\n")


def predict_fields(
    reference_path: PathLike,
    deformed_path: PathLike,
    out_dir: PathLike,
    *,
    dt: float = PredictConfig.dt,
    level: int = PredictConfig.level,
    mirror: bool | None = None,
    log: Callable[[str], None] | None = None,
) -> dict:
    """Displacement, velocity, strain and a-p anisotropy of a simulated step on a mesh.

    ``mirror``: whether the simulation imposed sagittal mirror symmetry, so that
    displacements are taken from the mirror projection of the reference (default:
    from the step's sidecar, else inferred;
    :func:`~spharm_mech.analysis.reference.read_simulation_pair`).

    ``dt``, ``level``: :class:`~spharm_mech.analysis.config.PredictConfig` (the
    workflow's ``analysis`` block). Returns the indicators
    (:func:`~spharm_mech.analysis.indicators.flow_indicators`).
    """
    from spharm_mech.analysis.plots import figure_anisotropy_map, figure_flow

    log = _log(log)
    reference, deformed, ref_info = read_simulation_pair(reference_path, deformed_path, mirror, log)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    flow, mesh = flow_on_triangulation(reference, deformed, level, dt)
    strain = strain_at(reference, deformed, mesh.theta, mesh.phi)
    ratio, elong = strain.ap_anisotropy()
    coords = embryo_coordinates(flow.position, (mesh.verts[:, 0].min(), mesh.verts[:, 0].max()))
    table = pd.DataFrame({"theta": flow.theta, "phi": flow.phi})
    table[["x", "y", "z"]] = flow.position
    table[["nx", "ny", "nz"]] = flow.normal
    table[["dx", "dy", "dz"]] = flow.displacement
    table["d_normal"] = flow.normal_displacement
    table[["vx", "vy", "vz"]] = flow.tangential_velocity
    table["speed"] = flow.speed
    table["stretch1"], table["stretch2"] = strain.stretches[:, 0], strain.stretches[:, 1]
    table["ap_ratio"], table["ap_elongation"] = ratio, elong
    table["s"], table["alpha"] = coords.s, coords.alpha
    write_csv(table, out / "fields.csv", float_format=None)  # exact: compared across runs
    indicators = flow_indicators(reference, deformed, dt)
    _json(
        out / "indicators.json",
        {**ref_info, "deformed": str(deformed_path), **indicators},
    )
    figure_flow(out / "flow.png", flow.position, [("simulation", flow.tangential_velocity)])
    figure_anisotropy_map(
        out / "anisotropy.png",
        flow.position,
        elong,
        "simulated a-p elongation w_ap / w_perp of initially round cells",
    )
    log(
        f"predict: posterior {indicators['posterior_direction']} "
        f"({indicators['posterior_vz']:+.4f} um/min), lateral->furrow "
        f"{indicators['lateral_ventral_flow']:+.4f} um/min, ventral a-p elongation "
        f"{indicators['ventral_ap_elongation']:.4f}"
    )
    return indicators


def _regions(regions: Sequence[Mapping] | PathLike | None):
    if regions is None or isinstance(regions, Sequence) and not isinstance(regions, str):
        return regions_from_config(regions)
    import yaml

    data = yaml.safe_load(Path(regions).read_text())
    return regions_from_config(data.get("regions") if isinstance(data, Mapping) else data)


def _check_comparison_parameters(
    *,
    max_distance: float,
    n_boot: int,
    t0: float | None = None,
    t1: float | None = None,
    minutes_per_unit: float | None = None,
    dt_sim: float | None = None,
) -> None:
    """One-line InputError for parameters that would give NaN or meaningless metrics.

    Checked before any file is read or folder made, so a bad option leaves nothing behind.
    Names are the keyword (workflow ``compare:`` key) with the command-line option.
    """

    def bad(key: str, value, need: str) -> InputError:
        option = "--" + key.replace("_", "-")
        return InputError(f"{key} ({option}) must be {need}, got {value!r}")

    for key, value in (("t0", t0), ("t1", t1)):
        if value is not None and not np.isfinite(value):
            raise bad(key, value, "a finite number")
    if t0 is not None and t1 is not None and not t1 > t0:
        raise InputError(
            f"t1 (--t1) = {t1:g} must be after t0 (--t0) = {t0:g}: the flow runs from t0 to t1"
        )
    for key, value, optional in (
        ("minutes_per_unit", minutes_per_unit, True),
        ("dt_sim", dt_sim, True),
        ("max_distance", max_distance, False),
    ):
        if (value is not None or not optional) and not 0 < float(value) < np.inf:
            raise bad(key, value, "a finite number > 0")
    if isinstance(n_boot, bool) or not isinstance(n_boot, numbers.Integral) or n_boot < 0:
        raise bad("n_boot", n_boot, "an integer >= 0")


def compare_tracks(
    reference_path: PathLike,
    deformed_path: PathLike,
    tracks_path: PathLike,
    out_dir: PathLike,
    *,
    t0: float = CompareConfig.t0,
    t1: float = CompareConfig.t1,
    use_frames: bool | None = CompareConfig.use_frames,
    minutes_per_unit: float | None = CompareConfig.minutes_per_unit,
    transform_path: PathLike | Mapping | None = None,
    sidecar: PathLike | None = None,
    canonical: bool = False,
    dt_sim: float = PredictConfig.dt,
    regions: Sequence[Mapping] | PathLike | None = None,
    max_distance: float = CompareConfig.max_distance,
    n_boot: int = CompareConfig.n_boot,
    seed: int = CompareConfig.seed,
    figures: bool = True,
    mirror: bool | None = None,
    columns: str | Mapping[str, str] | None = None,
    scale: float | Sequence[float] | str | None = None,
    time_scale: float | None = None,
    allow_2d: bool = False,
    log: Callable[[str], None] | None = None,
    timings: MutableMapping[str, float] | None = None,
) -> pd.DataFrame:
    """Compare a simulated step with tracked cells; returns the tidy metrics table.

    ``mirror`` as in :func:`predict_fields`. ``timings``, if given, receives the wall
    time (s) of each part: ``read`` (the shapes, the tracks CSV, the transform),
    ``compute`` (displacements, projection mesh, registration and projection, the
    predicted flow, metrics and bootstraps), ``write_tables`` (metrics.csv, points.csv,
    report.json) and ``figures`` (all PNGs, with the interpolated observed flow).

    ``columns``, ``scale`` (µm per unit), ``time_scale`` (minutes per unit; the same as
    ``minutes_per_unit``, which it overrides) are passed to
    :func:`~spharm_mech.io.tracks.read_tracks`: the tracks are in µm and minutes, and
    ``t0``, ``t1`` are minutes (or frames). Unknown or pixel units and 2D tracks (unless
    ``allow_2d``) are refused (:func:`~spharm_mech.io.tracks.check_tracks_for_comparison`).

    The parameters' defaults are :class:`~spharm_mech.analysis.config.CompareConfig`'s
    (the workflow's ``compare`` block; ``dt_sim`` is ``analysis.dt``). The observations
    are registered to the canonical frame by :func:`observation_transform`
    (``transform_path``, ``canonical``, ``sidecar``).
    """
    log = _log(log)
    _check_comparison_parameters(
        max_distance=max_distance,
        n_boot=n_boot,
        t0=t0,
        t1=t1,
        minutes_per_unit=minutes_per_unit,
        dt_sim=dt_sim,
    )
    regs = _regions(regions)
    out = Path(out_dir)  # made once the inputs have been read: bad input leaves nothing
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with _timed(timings, "read"):
            reference, deformed, ref_info = read_simulation_pair(
                reference_path, deformed_path, mirror, log
            )
            tscale = time_scale if time_scale is not None else minutes_per_unit
            # comparing frames: a given time scale is minutes per frame, not per t unit
            tracks = read_tracks(
                tracks_path,
                columns=columns,
                scale=scale,
                time_scale=None if use_frames else tscale,
                log=log,
            )
            frames = "t" not in tracks if use_frames is None else bool(use_frames)
            check_tracks_for_comparison(
                tracks, str(tracks_path), use_frames=frames, allow_2d=allow_2d
            )
            per_frame = tscale if use_frames and tscale is not None else frame_minutes(tracks)
            transform = observation_transform(transform_path, sidecar, canonical)
        with _timed(timings, "compute"):
            observed = track_displacements(
                tracks,
                t0,
                t1,
                use_frames=use_frames,
                minutes_per_unit=per_frame if frames else 1.0,  # t is in minutes
                where=str(tracks_path),
                log=log,
            )
            mesh = projection_mesh(reference)
            observed = attach_to_surface(
                observed,
                reference,
                transform=transform,
                mesh=mesh,
                max_distance=max_distance,
                where=str(tracks_path),
                log=log,
            )
    with _timed(timings, "compute"):
        x_ext = (float(mesh.verts[:, 0].min()), float(mesh.verts[:, 0].max()))
        result = compare_flow(
            reference,
            deformed,
            observed,
            dt_sim=dt_sim,
            regions=regs,
            n_boot=n_boot,
            seed=seed,
            x_extent=x_ext,
        )
    with _timed(timings, "write_tables"):
        out.mkdir(parents=True, exist_ok=True)
        result.table.to_csv(out / "metrics.csv", index=False)
        write_csv(result.points, out / "points.csv")
        report = {
            "source": "synthetic" if observed.synthetic else "observed",
            **ref_info,
            "deformed": str(deformed_path),
            "tracks": str(tracks_path),
            "tracks_read": track_info(tracks),
            "t0": t0,
            "t1": t1,
            "dt_obs_min": observed.dt,
            "dt_sim_min": dt_sim,
            **observed.report,
            "warnings": [str(w.message) for w in caught],
            "regions": [r.__dict__ for r in regs],
        }
        _json(out / "report.json", report)
    if figures:
        with _timed(timings, "figures"):
            _flow_figures(out, reference, mesh, result, regs, observed.synthetic)
    overall = result.table[result.table["region"] == "all"].set_index("metric")["value"]
    log(
        f"compare: {int(observed.near_surface.sum())} tracks, deviation "
        f"{overall.get('mean_angular_deviation', np.nan):.1f} deg, inner product "
        f"{overall.get('inner_product', np.nan):.3f}, FVE {overall.get('fve', np.nan):.3f}"
    )
    return result.table


def _flow_figures(
    out: Path,
    reference: SHShape,
    mesh: Triangulation,
    result: FlowComparison,
    regs: Sequence[Region],
    syn: bool,
) -> None:
    """The figures of :func:`compare_tracks`."""
    from spharm_mech.analysis import plots

    plots.figure_regions(out / "regions.png", mesh.verts[::4], regs)
    pts = result.points[result.points["near_surface"]]
    pos = pts[["x", "y", "z"]].to_numpy()
    plots.figure_flow(
        out / "flow.png",
        pos,
        [
            ("simulation", pts[["sim_vx", "sim_vy", "sim_vz"]].to_numpy()),
            (
                f"{'synthetic ' if syn else ''}observation",
                pts[["obs_vx", "obs_vy", "obs_vz"]].to_numpy(),
            ),
        ],
        synthetic=syn,
    )
    coarse = projection_mesh(reference, 4)
    vn = surface_frame_at(reference.coeffs, coarse.theta, coarse.phi)["normal"]
    vi, _ = interpolate_on_surface(
        pos, pts[["obs_vx", "obs_vy", "obs_vz"]].to_numpy(), coarse.verts, vn
    )
    plots.figure_flow(
        out / "observed_interpolated.png",
        coarse.verts,
        [(f"{'synthetic ' if syn else ''}observation, interpolated", vi)],
        synthetic=syn,
    )
    plots.figure_speed_histograms(out / "speed_histograms.png", result.points, regs, synthetic=syn)
    plots.figure_rose(out / "rose.png", result.points, regs, synthetic=syn)


def compare_cells(
    reference_path: PathLike,
    deformed_path: PathLike,
    cells_path: PathLike,
    out_dir: PathLike,
    *,
    transform_path: PathLike | Mapping | None = None,
    sidecar: PathLike | None = None,
    canonical: bool = False,
    max_distance: float = CompareConfig.max_distance,
    n_boot: int = CompareConfig.n_boot,
    seed: int = CompareConfig.seed,
    mirror: bool | None = None,
    scale: float | Sequence[float] | str | None = None,
    log: Callable[[str], None] | None = None,
) -> pd.DataFrame:
    """Compare simulated a-p anisotropy with segmented cells; returns the tidy metrics table.

    ``mirror`` as in :func:`predict_fields`; ``scale``: µm per unit of the cells file
    (:func:`~spharm_mech.io.cells.read_cells`); the registration and defaults as in
    :func:`compare_tracks`.
    """
    from spharm_mech.analysis.plots import figure_anisotropy

    log = _log(log)
    _check_comparison_parameters(max_distance=max_distance, n_boot=n_boot)
    out = Path(out_dir)  # made once the inputs have been read: bad input leaves nothing
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        reference, deformed, ref_info = read_simulation_pair(
            reference_path, deformed_path, mirror, log
        )
        table, tensors = read_cells(cells_path, scale=scale)
        transform = observation_transform(transform_path, sidecar, canonical)
        cells = map_cells(
            table,
            tensors,
            reference,
            transform=transform,
            max_distance=max_distance,
            where=str(cells_path),
            log=log,
        )
    result = compare_anisotropy(reference, deformed, cells, n_boot=n_boot, seed=seed)
    out.mkdir(parents=True, exist_ok=True)
    result.table.to_csv(out / "metrics.csv", index=False)
    write_csv(result.cells, out / "cells.csv")
    _json(
        out / "report.json",
        {
            "source": "synthetic" if cells.synthetic else "observed",
            **ref_info,
            "deformed": str(deformed_path),
            "cells": str(cells_path),
            **cells.report,
            "warnings": [str(w.message) for w in caught],
        },
    )
    figure_anisotropy(out / "anisotropy.png", result.cells, synthetic=cells.synthetic)
    return result.table


def make_synthetic(
    reference_path: PathLike,
    truth_path: PathLike,
    out_dir: PathLike,
    *,
    n_tracks: int = ObservationsConfig.n_tracks,
    n_cells: int = ObservationsConfig.n_cells,
    noise: float = ObservationsConfig.noise,
    cell_noise: float = ObservationsConfig.cell_noise,
    seed: int = ObservationsConfig.seed,
    mirror: bool | None = None,
    log: Callable[[str], None] | None = None,
) -> dict:
    """Synthetic tracks (plain + TrackMate CSV) and cells from a *known* deformed shape.

    ``truth_path`` must be a different run from the one the data will be compared
    with (another resolution or parameter set); the tables say ``source = synthetic``.
    The tracks start on the shape the truth's simulation started from (``mirror`` as
    in :func:`predict_fields`). Defaults: :class:`~spharm_mech.analysis.config.ObservationsConfig`.
    """
    from spharm_mech.analysis.synthetic import (
        synthetic_cells,
        synthetic_tracks,
        write_trackmate_csv,
    )

    reference, truth, ref_info = read_simulation_pair(
        reference_path, truth_path, mirror, _log(None)
    )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tracks = synthetic_tracks(reference, truth, n_tracks, noise=noise, seed=seed)
    tracks.to_csv(out / "tracks.csv", index=False)
    write_trackmate_csv(tracks, out / "tracks_trackmate.csv")
    cells = synthetic_cells(reference, truth, n_cells, noise=cell_noise, seed=seed + 1)
    cells.to_csv(out / "cells.csv", index=False)
    info = {
        "source": "synthetic",
        **ref_info,
        "truth": str(truth_path),
        "n_tracks": n_tracks,
        "n_cells": n_cells,
        "position_noise_um": noise,
        "cell_axis_noise": cell_noise,
        "seed": seed,
        "times_min": [0.0, 5.0, 10.0],
    }
    _json(out / "truth.json", info)
    _log(log)(f"synthetic observations from {truth_path}: {info}")
    return info


def run_symmetry_study(
    shape_path: PathLike,
    out_dir: PathLike,
    *,
    simulation: Mapping | PathLike | None = None,
    replicates: int = SymmetryConfig.replicates,
    lmax: int = SymmetryConfig.lmax,
    perturbation: float = SymmetryConfig.perturbation,
    symmetric_activity: bool = SymmetryConfig.symmetric_activity,
    seed: int = SymmetryConfig.seed,
    dt: float = PredictConfig.dt,
    log: Callable[[str], None] | None = None,
) -> pd.DataFrame:
    """The Fig. 4 study on a canonical ``.shp3`` (with gene fields); returns the summary.

    Parameters
    ----------
    shape_path, out_dir : path-like
        The shape; the folder of ``replicates.csv``, ``summary.csv``, ``summary.json``,
        ``symmetry.png``.
    simulation : mapping or path-like, optional
        The mechanics (as for ``simulate``: material, γ steps, solver and the first
        activity event): a mapping, also written to ``out_dir/simulation.yaml`` (the
        exact mechanics of the study, next to its results), or a YAML file; without
        one, coarse constraint meshes (level 4) are used.
    replicates, lmax, perturbation, symmetric_activity, seed
        :class:`~spharm_mech.analysis.config.SymmetryConfig` (the ``symmetry`` block).
    dt : float
        Minutes per simulated step (the workflow's ``analysis.dt``).
    """
    from spharm_mech.analysis.symmetry import symmetry_study
    from spharm_mech.mechanics.config import load_simulation_config, simulation_from_dict

    shape = read_shp3(shape_path)
    if simulation is None:
        config, events = None, [None]
    elif isinstance(simulation, Mapping):
        import yaml

        config, events = simulation_from_dict(simulation, where="symmetry: simulation")
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "simulation.yaml").write_text(yaml.safe_dump(dict(simulation), sort_keys=False))
    else:
        config, events = load_simulation_config(simulation)
    _, summary = symmetry_study(
        shape,
        events[0],
        config,
        replicates,
        lmax,
        out_dir,
        perturbation=perturbation,
        symmetric_activity=symmetric_activity,
        dt=dt,
        seed=seed,
        log=log,
    )
    return summary


#: The transform of observations made in the canonical frame (``canonical``).
_IDENTITY = {"rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "translation": [0, 0, 0]}


def observation_transform(
    transform: PathLike | Mapping | None = None,
    sidecar: PathLike | None = None,
    canonical: bool = False,
) -> RigidTransform | None:
    """The rigid transform taking observations to the canonical frame, in memory.

    In order of precedence: ``transform`` (a JSON file or mapping: ``rotation`` +
    ``translation`` or a 4×4 ``matrix``); the identity when the observations are in the
    canonical frame already (``canonical``: the synthetic ones); the ``alignment`` a
    shape's sidecar (``.shp3.json``) records (``x_canonical = rotation @ x +
    translation``), so tracks and cells in the points' frame are registered like the
    points. ``None`` (registration by shape alone) when none applies.
    """
    if transform and not isinstance(transform, Mapping):
        return read_transform(transform)
    if transform:
        return transform_from_dict(transform)
    if canonical:
        return transform_from_dict(_IDENTITY, "canonical frame")
    if not sidecar:
        return None
    try:
        alignment = json.loads(Path(sidecar).read_text()).get("alignment")
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"{sidecar}: cannot read the shape's sidecar ({exc})") from None
    if not alignment or "rotation" not in alignment:
        return None
    keep = {k: alignment[k] for k in ("rotation", "translation") if k in alignment}
    return transform_from_dict(keep, f"{sidecar}: alignment")
