"""File-in/file-out comparisons of a simulated step with observations.

Outputs (each function writes into ``out_dir``)::

    compare_tracks     metrics.csv (tidy), points.csv, regions.png, flow.png,
                       speed_histograms.png, rose.png, observed_interpolated.png, report.json
    compare_cells      metrics.csv (tidy), cells.csv, anisotropy.png, report.json

Parameters and their defaults: :class:`~spharm_mech.analysis.config.CompareConfig` (the
workflow's ``compare`` block). The observations are registered to the canonical frame
in memory (:func:`observation_transform`); displacements are taken from the shape the
simulation really started from, as in :mod:`spharm_mech.stages.analysis`. Synthetic
observations are labelled ``synthetic`` in every table, JSON and figure title.
"""

from __future__ import annotations

import json
import numbers
import os
import warnings
from collections.abc import Callable, Mapping, MutableMapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from spharm_mech.analysis.compare import compare_anisotropy, compare_flow
from spharm_mech.analysis.config import CompareConfig, PredictConfig
from spharm_mech.analysis.flow import projection_mesh, surface_frame_at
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
from spharm_mech.analysis.regions import regions_from_config
from spharm_mech.errors import InputError
from spharm_mech.io.tables import write_csv
from spharm_mech.io.tracks import check_tracks_for_comparison, frame_minutes, track_info
from spharm_mech.stages._files import quiet as _log
from spharm_mech.stages._files import timed as _timed
from spharm_mech.stages._files import write_json as _json

if TYPE_CHECKING:
    from spharm_mech.analysis.compare import FlowComparison
    from spharm_mech.analysis.observations import RigidTransform
    from spharm_mech.analysis.regions import Region
    from spharm_mech.surface.shape import SHShape, Triangulation

PathLike = str | os.PathLike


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
