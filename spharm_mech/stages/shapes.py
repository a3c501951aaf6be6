"""Stages of one shape, files in and out: synthetic embryo, reconstruction, measures, mesh export.

Each is a workflow rule's script and a ``spharm-mech`` sub-command (README, "What each
face exposes"); parameters and defaults are :mod:`spharm_mech.stages.config`'s.

    write_synthetic_embryo  the truth .shp3 (+ sidecar) and its nuclei CSV
    reconstruct_sample      points / mesh / an SH shape -> aligned .shp3 (+ sidecar)
    measure_shape           area, volume, curvature integrals (+ a one-row CSV)
    export_mesh             VTK/VTU/PLY with every field, curvature, normals
                            (+ displacement from a reference)
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from spharm_mech.fit.config import ReconstructConfig
from spharm_mech.stages.config import ExportConfig, MeasureConfig, SyntheticConfig

if TYPE_CHECKING:
    from spharm_mech.surface.shape import SHShape
    from spharm_mech.synthetic.embryo import SyntheticEmbryo

PathLike = str | os.PathLike
Log = Callable[[str], None]


def _quiet(line: str) -> None:
    pass


def write_synthetic_embryo(
    shape_path: PathLike,
    nuclei_path: PathLike,
    config: SyntheticConfig | None = None,
    *,
    log: Log | None = None,
) -> SyntheticEmbryo:
    """Write the synthetic embryo: the true shape and its nuclei table.

    Parameters
    ----------
    shape_path : path-like
        The ``.shp3`` of the true outline with its gene fields (+ ``.json`` sidecar).
    nuclei_path : path-like
        CSV of the nuclei: ``x, y, z`` (µm) and one column per gene.
    config : SyntheticConfig, optional
        ``point_noise`` > 0 adds gaussian noise (SD in µm, seeded by ``seed`` on its own
        stream, so the gene values do not change) to every nucleus coordinate.

    Returns
    -------
    SyntheticEmbryo
        The shape and the table as written.
    """
    import numpy as np

    from spharm_mech.io.shp3 import write_shp3
    from spharm_mech.synthetic.embryo import SyntheticEmbryo, synthetic_embryo

    config = config or SyntheticConfig()
    embryo = synthetic_embryo(
        lmax=config.lmax, n_nuclei=config.n_nuclei, seed=config.seed, noise=config.noise
    )
    nuclei = embryo.nuclei
    if config.point_noise > 0:
        rng = np.random.default_rng([config.seed, 1])
        nuclei = nuclei.copy()
        nuclei[["x", "y", "z"]] += rng.normal(0.0, config.point_noise, (len(nuclei), 3))
        embryo = SyntheticEmbryo(embryo.shape, nuclei)
    for path in (shape_path, nuclei_path):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
    write_shp3(embryo.shape, shape_path)
    nuclei.to_csv(nuclei_path, index=False, float_format="%.6f")
    say = log or _quiet
    say(f"synthetic embryo {config}: {shape_path}, {len(nuclei)} nuclei in {nuclei_path}")
    return embryo


def reconstruct_sample(
    output: PathLike,
    config: ReconstructConfig | None = None,
    *,
    points: PathLike | None = None,
    genes: PathLike | None = None,
    mesh: PathLike | None = None,
    shape: PathLike | None = None,
    log: Log | None = None,
) -> SHShape:
    """One sample to its aligned SH shape, from whichever input its samples-table row has.

    Exactly one of ``points`` (with optional ``genes``: :func:`~.reconstruct.from_points`),
    ``mesh`` (:func:`~.reconstruct.from_mesh`) or ``shape`` (an existing ``.shp3``,
    truncated or zero-padded to ``config.lmax`` and aligned: :func:`~.from_shape.from_shape`).
    Returns the written shape.
    """
    from spharm_mech.errors import InputError
    from spharm_mech.stages.from_shape import from_shape
    from spharm_mech.stages.reconstruct import from_mesh, from_points

    sources = {k: v for k, v in (("points", points), ("mesh", mesh), ("shape", shape)) if v}
    if len(sources) != 1:
        raise InputError(f"give exactly one of points, mesh or shape, got {sorted(sources)}")
    say = log or _quiet
    config = config or ReconstructConfig()
    if shape:
        result = from_shape(shape, output, config=config, progress=log)
        m = result.measure()
        say(f"shape {output}: L={m['lmax']}, area {m['area']:.6g} um^2, volume {m['volume']:.6g}")
        return result
    if mesh:
        chain = from_mesh(mesh, output, config=config, progress=log)
    else:
        chain = from_points(points, output, genes=genes or None, config=config, progress=log)
    m = chain.shape.measure()
    say(
        f"shape {output}: L={m['lmax']}, fields {m['fields']}, area {m['area']:.6g} um^2, "
        f"volume {m['volume']:.6g} um^3, {chain.timings.get('total', 0):.1f} s"
    )
    return chain.shape


def measure_shape(
    shape_path: PathLike,
    table: PathLike | None = None,
    config: MeasureConfig | None = None,
    *,
    log: Log | None = None,
) -> dict:
    """Area, volume, curvature integrals of a ``.shp3`` on a converged quadrature grid.

    Parameters
    ----------
    shape_path : path-like
        The shape.
    table : path-like, optional
        Also write the measures as a one-row CSV (the workflow's ``measurements.csv``:
        no field list but ``n_fields``, the grid as ``n_theta``, ``n_phi``,
        ``oversampling``, and ``quadrature_converged``).
    config : MeasureConfig, optional
        The grid: refined until the measures converge (default), or one fixed grid.

    Returns
    -------
    dict
        ``file``, ``lmax``, ``fields``, the measures, ``quadrature`` (``n_theta``,
        ``n_phi``, ``oversampling``, ``converged``: None on a fixed grid, and why not).
    """
    from spharm_mech.io.shp3 import read_shp3

    config = config or MeasureConfig()
    say = log or _quiet
    shape = read_shp3(shape_path)
    if config.fixed_grid:
        grid = shape.grid(config.oversampling)
        quadrature = {"n_theta": grid.n_theta, "n_phi": grid.n_phi}
        quadrature.update(oversampling=float(grid.oversampling), converged=None)
        measured = {**shape.measure(grid), "quadrature": quadrature}
    else:
        # on a grid refined until the measures converge (spharm_mech.surface.geometry)
        options = {"rtol": config.tolerance, "oversampling": config.oversampling}
        options["max_theta"] = config.max_theta
        measured = shape.measure_converged(**{k: v for k, v in options.items() if v is not None})
        if not measured["quadrature"]["converged"]:
            say(f"warning: {shape_path}: {measured['quadrature']['reason']}")
    if table is not None:
        import pandas as pd

        q = measured["quadrature"]
        row = {k: v for k, v in measured.items() if k not in ("fields", "quadrature")}
        row["n_fields"] = len(shape.fields)
        row.update(n_theta=q["n_theta"], n_phi=q["n_phi"], oversampling=q["oversampling"])
        row["quadrature_converged"] = q["converged"]
        pd.DataFrame([row]).to_csv(table, index=False, float_format="%.12g")
        say(f"measured {shape_path}: {row}")
    return {"file": str(shape_path), **measured}


def export_mesh(
    shape_path: PathLike,
    output: PathLike,
    config: ExportConfig | None = None,
    *,
    reference: PathLike | None = None,
    mirror: bool | None = None,
    log: Log | None = None,
) -> Path:
    """Triangulate a shape and write it (VTK/VTU/PLY) with per-vertex data for ParaView.

    Per vertex: every scalar field of the shape, ``mean_curvature`` (1/µm, +1/R on a
    sphere), ``gaussian_curvature`` (1/µm²), ``normal`` (outward 3-vector), ``theta``,
    ``phi`` (radians). With a ``reference`` (the undeformed shape; or, as for every
    analysis, its sagittal mirror projection when the simulation imposed mirror
    symmetry: ``mirror``, default as the step's sidecar says;
    :func:`~spharm_mech.analysis.reference.read_simulation_pair`), also the
    displacement at each material point (fixed θ, φ): ``displacement`` (µm, 3-vector),
    ``displacement_magnitude`` and ``displacement_normal`` (along the undeformed outward
    normal; negative = inward): :func:`~spharm_mech.io.mesh.export_shape`. Returns the
    path written.
    """
    from spharm_mech.analysis.reference import read_simulation_pair
    from spharm_mech.io.mesh import export_shape
    from spharm_mech.io.shp3 import read_shp3

    config = config or ExportConfig()
    say = log or _quiet
    ref = None
    if reference:
        ref, shape, _ = read_simulation_pair(reference, shape_path, mirror, say)
    else:
        shape = read_shp3(shape_path)
    path = export_shape(shape, output, level=config.level, reference=ref)
    with_ref = f", displacement from {reference}" if reference else ""
    say(f"mesh {output}: icosphere level {config.level}{with_ref}")
    return Path(path)


__all__ = ["export_mesh", "measure_shape", "reconstruct_sample", "write_synthetic_embryo"]
