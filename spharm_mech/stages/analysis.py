"""File-in/file-out wrappers of the analysis: predicted fields, synthetic observations,
symmetry study (the comparisons: :mod:`spharm_mech.stages.compare`).

Outputs (each function writes into ``out_dir``)::

    predict_fields     fields.csv (per vertex), indicators.json, flow.png, anisotropy.png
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

import os
from collections.abc import Callable, Mapping
from pathlib import Path

import pandas as pd

from spharm_mech.analysis.config import ObservationsConfig, PredictConfig, SymmetryConfig
from spharm_mech.analysis.flow import flow_on_triangulation
from spharm_mech.analysis.indicators import flow_indicators
from spharm_mech.analysis.reference import read_simulation_pair
from spharm_mech.analysis.regions import embryo_coordinates
from spharm_mech.analysis.strain import strain_at
from spharm_mech.io.shp3 import read_shp3
from spharm_mech.io.tables import write_csv
from spharm_mech.stages._files import quiet as _log
from spharm_mech.stages._files import write_json as _json

# the comparisons moved to stages.compare; importable from here as before
from spharm_mech.stages.compare import compare_cells, compare_tracks, observation_transform

PathLike = str | os.PathLike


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


__all__ = [
    "compare_cells",
    "compare_tracks",
    "make_synthetic",
    "observation_transform",
    "predict_fields",
    "run_symmetry_study",
]
