"""File-in/file-out wrapper of the mechanics: shape + config → γ steps on disk.

Output folder layout::

    OUTDIR/activity.shp3             the shape with its activity map(s) as fields
    OUTDIR/stepNN_gammaG/shape.shp3  each γ step's shape (+ .json sidecar, whose
                                     ``simulation.mirror`` says whether the run started
                                     from the sagittal mirror projection of activity.shp3)
    OUTDIR/stepNN_gammaG/summary.json
    OUTDIR/summary.json              all steps, written last (its presence = complete)

A step that violates a constraint is written as ``shape_VIOLATED.shp3`` with
its reasons in its summary, the top-level summary says ``failed`` and the
command exits non-zero.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from spharm_mech.activity import activity_map
from spharm_mech.io.shp3 import _atomic_write, read_shp3, write_shp3
from spharm_mech.mechanics.config import load_simulation_config
from spharm_mech.mechanics.simulate import ConstraintViolation, simulate, write_step

PathLike = str | os.PathLike


def simulate_shape(
    shape_path: PathLike,
    output: PathLike,
    *,
    config_path: PathLike | None = None,
    log: Callable[[str], None] | None = None,
) -> dict:
    """Run a simulation of a canonical ``.shp3`` shape; returns the top-level summary."""
    shape = read_shp3(shape_path)
    config, events = load_simulation_config(config_path)
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    grid = shape.grid()
    maps = {}
    activity = np.zeros((grid.n_theta, grid.n_phi))
    for event in events:
        result = activity_map(shape, event, grid=grid)
        maps[event.field_name] = result
        activity = activity + result.values_grid
    activity = np.clip(activity, 0.0, 1.0)
    with_maps = shape.with_fields({name: r.coeffs for name, r in maps.items()})
    with_maps.metadata["activity"] = {name: r.summary() for name, r in maps.items()}
    write_shp3(with_maps, out / "activity.shp3")
    # every step records what it deforms: with mirror on, the sagittal mirror projection
    # of activity.shp3 (spharm_mech.analysis.reference reads this)
    step_base = with_maps.copy(
        metadata={**with_maps.metadata, "simulation": {"mirror": bool(config.mirror)}}
    )
    steps: list[dict] = []

    def on_step(report):
        step_dir = write_step(report, step_base, out, len(steps))
        steps.append({**report.summary(), "folder": step_dir.name, "violations": report.violations})

    status, error = "ok", None
    try:
        simulate(shape, activity, config, log=log, on_step=on_step)
    except ConstraintViolation as exc:
        status, error = "failed", str(exc)
    summary = {
        "status": status,
        "error": error,
        "shape": str(shape_path),
        "config": str(config_path) if config_path else None,
        "mirror": bool(config.mirror),
        "events": [e.to_dict() for e in events],
        "steps": steps,
    }
    _atomic_write(out / "summary.json", json.dumps(summary, indent=2, default=float) + "\n")
    return summary
