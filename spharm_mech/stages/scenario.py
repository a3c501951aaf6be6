"""Stages of one simulated scenario besides the analysis: its steps table, figures and viewer.

Each is a workflow rule's script and a ``spharm-mech`` sub-command (README, "What each
face exposes"); defaults are :class:`~spharm_mech.stages.config.PlotConfig`'s.

    steps_table            per γ step: energies, volume error, membrane, checks (CSV)
    plot_scenario          activity map(s) and the last step coloured by displacement (PNG)
    write_scenario_viewer  the interactive 3D viewer (one self-contained HTML page)

The displacement is taken from the shape the simulation started from, as for every
analysis (:func:`spharm_mech.analysis.reference.steps_reference`: the sagittal mirror
projection of ``activity.shp3`` when the run imposed mirror symmetry; ``mirror``,
default as the steps' sidecars say).
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from spharm_mech.stages.config import PlotConfig

if TYPE_CHECKING:
    import pandas as pd

PathLike = str | os.PathLike
Log = Callable[[str], None]

#: Per-step keys of ``summary.json`` copied into the steps table (after the energies).
STEP_KEYS = (
    "volume_error",
    "max_membrane_penetration",
    "self_intersecting",
    "evaluations",
    "termination",
    "converged",
    "wall_time",
)


def _quiet(line: str) -> None:
    pass


def steps_table(summary: PathLike, table: PathLike, *, log: Log | None = None) -> pd.DataFrame:
    """One CSV row per γ step of a scenario's ``summary.json``; returns the table.

    Columns: ``step`` (folder), ``gamma``, ``energy_<term>`` for each energy term, then
    :data:`STEP_KEYS` (empty where a step does not record one).
    """
    import json

    import pandas as pd

    data = json.loads(Path(summary).read_text())
    rows = []
    for step in data["steps"]:
        row = {"step": step["folder"], "gamma": step["gamma"]}
        row.update({f"energy_{k}": v for k, v in step["energy"].items()})
        row.update({key: step.get(key) for key in STEP_KEYS})
        rows.append(row)
    frame = pd.DataFrame(rows)
    frame.to_csv(table, index=False, float_format="%.8g")
    (log or _quiet)(f"{len(rows)} steps from {summary} -> {table}")
    return frame


def plot_scenario(
    activity: PathLike,
    final: PathLike,
    activity_png: PathLike,
    displacement_png: PathLike,
    *,
    level: int = PlotConfig.level,
    mirror: bool | None = None,
    log: Log | None = None,
) -> float:
    """The activity map(s) of ``activity.shp3`` and the last step coloured by |displacement|.

    Parameters
    ----------
    activity : path-like
        The scenario's ``activity.shp3`` (the undeformed shape with its
        ``activity_<event>`` fields), drawn as given.
    final : path-like
        The last γ step's ``shape.shp3``.
    activity_png, displacement_png : path-like
        Angular maps of the activity fields; 3D view coloured by ``displacement_um``.
    level : int
        Icosphere level of the 3D view.

    Returns
    -------
    float
        Largest displacement component on the step's grid, µm.
    """
    import numpy as np

    from spharm_mech.analysis.reference import steps_reference
    from spharm_mech.io.shp3 import read_shp3
    from spharm_mech.plot.maps import plot_angular_maps
    from spharm_mech.plot.view3d import plot_embryo_3d

    say = log or _quiet
    ref = read_shp3(activity)
    names = [n for n in ref.field_names if n.startswith("activity_")]
    plot_angular_maps(ref, names, activity_png)  # the maps as given
    deformed = read_shp3(final)
    ref, _ = steps_reference(ref, [deformed], mirror, activity, say)
    grid = deformed.grid()
    d = grid.synthesize(deformed.coeffs - ref.truncate(deformed.lmax).coeffs)
    magnitude = grid.analyze(np.linalg.norm(d, axis=-1))
    shown = deformed.with_fields({"displacement_um": magnitude})
    plot_embryo_3d(shown, "displacement_um", displacement_png, level=level, cmap="magma")
    largest = float(np.abs(d).max())
    say(f"figures {activity_png}, {displacement_png} (max |u| {largest:.3g} um)")
    return largest


def step_label(path: PathLike) -> str:
    """``.../step01_gamma20/shape.shp3`` -> ``γ = 20 (step 1)`` (else the folder's name)."""
    m = re.fullmatch(r"step(\d+)_gamma(.+)", Path(path).parent.name)
    return f"γ = {m.group(2)} (step {int(m.group(1))})" if m else Path(path).parent.name


def write_scenario_viewer(
    reference: PathLike,
    steps: Sequence[PathLike],
    output: PathLike,
    *,
    level: int = PlotConfig.level,
    mirror: bool | None = None,
    title: str = "",
    log: Log | None = None,
) -> Path:
    """The viewer page of one scenario (:func:`spharm_mech.viewer.write_viewer`).

    ``reference``: the undeformed ``.shp3`` with its gene and activity fields (the
    scenario's ``activity.shp3``); ``steps``: every γ step's ``shape.shp3`` in step
    order, labelled by :func:`step_label`. Returns the page's path.
    """
    from spharm_mech.analysis.reference import steps_reference
    from spharm_mech.io.shp3 import read_shp3
    from spharm_mech.viewer import write_viewer

    say = log or _quiet
    shapes = {step_label(p): read_shp3(p) for p in steps}
    ref, _ = steps_reference(read_shp3(reference), list(shapes.values()), mirror, reference, say)
    write_viewer(ref, shapes, output, level=level, title=title)
    say(f"viewer {output}: {len(shapes)} steps, level {level}, fields of {reference}")
    return Path(output)


__all__ = ["STEP_KEYS", "plot_scenario", "step_label", "steps_table", "write_scenario_viewer"]
