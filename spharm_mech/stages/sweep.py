"""A parameter sweep, file in → files out: each point simulated with one table row per γ
step (:func:`run_point`), then all points gathered (:func:`gather_sweep`).

The point's folder::

    RUN/simulation.yaml, activity.shp3, stepNN_gammaG/..., summary.json   (simulate_shape)
    TABLE                                                               (one row per step)

The gathered outputs: the sweep's table (all points), heatmaps of the furrow depth,
depth against the active area and one verdict line per stiffness reading
(:mod:`spharm_mech.analysis.sweep`).

Unlike a scenario, a point whose simulation violates a constraint (not converged,
membrane, volume, self-intersection) does not fail: a regime map needs those points
too. Its steps are in the table with the checks that failed (``status`` ``violated``);
the steps after the first violation are not run (no rows).
"""

from __future__ import annotations

import csv
import json
import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from spharm_mech.analysis.config import DEFAULT_DT
from spharm_mech.analysis.sweep import ACTIVITY_COLUMNS

PathLike = str | os.PathLike

#: Flow read-outs of :func:`spharm_mech.analysis.indicators.flow_indicators` in the table.
FLOW_COLUMNS = (
    "posterior_vz",
    "posterior_dorsal_fraction",
    "lateral_ventral_flow",
    "ventral_ap_elongation",
    "max_inward_displacement",
)

#: Columns of a sweep table, in order (axis columns come after ``point``).
PARAMETER_COLUMNS = (
    "reading",
    "young_modulus",
    "thickness",
    "bending_modulus",
    "stiffness_ratio",
    "stretch_ratio",
    "reference_curvature",
    "curvature_mode",
    "membrane_gap",
    "lmax",
    "gamma_steps",
    *ACTIVITY_COLUMNS,
)
#: Columns copied from each step's summary as they are: the checks and the cost.
STEP_CHECK_COLUMNS = (
    "converged",
    "volume_error",
    "max_membrane_penetration",
    "self_intersecting",
    "evaluations",
    "termination",
    "wall_time",
)
RESULT_COLUMNS = (
    "step",
    "gamma",
    "furrow_depth",
    "furrow",
    "concave_fraction",
    "midline_dv_curvature",
    "furrow_width",
    "furrow_depth_station",
    *FLOW_COLUMNS,
    "energy_total",
    "energy_strain",
    "energy_bending",
    "bending_fraction",
    "status",
    *STEP_CHECK_COLUMNS,
)


def parameter_row(simulation: Mapping, activity_meta: Mapping, lmax: int) -> dict:
    """The point's parameter columns from its simulation config and activity summaries."""
    from spharm_mech.mechanics.material import Material

    material = Material(**dict(simulation.get("material") or {}))
    events = list(simulation.get("events") or [])
    first = dict(events[0]) if events else {}
    # the simulate stage records each map's summary under its event's name
    # (spharm_mech.activity.apply_activity)
    summaries = [activity_meta.get(str(e.get("name")), {}) for e in events]
    kind = first.get("kind", "mesoderm")
    band = kind == "dorsal_band" and first.get("target_fraction") is None
    return {
        "reading": "legacy" if simulation.get("legacy_stiffness") else "corrected",
        "young_modulus": material.young_modulus,
        "thickness": material.thickness,
        "bending_modulus": material.bending_modulus,
        "stiffness_ratio": simulation.get("stiffness_ratio"),
        "stretch_ratio": simulation.get("stretch_ratio"),
        "reference_curvature": simulation.get("reference_curvature"),
        "curvature_mode": simulation.get("curvature_mode"),
        "membrane_gap": simulation.get("membrane_gap"),
        "lmax": simulation.get("lmax_fit") or lmax,
        "gamma_steps": "-".join(f"{float(g):g}" for g in simulation.get("gamma_steps", [])),
        "activity": "+".join(str(e.get("name")) for e in events),
        "activity_kind": kind,
        "band_cells": float(first.get("band_cells", 8.0)) if band else float("nan"),
        "target_fraction": first.get("target_fraction"),
        "active_fraction": sum(float(s.get("area_fraction", 0.0)) for s in summaries),
        "active_width_um": float(summaries[0].get("mean_width_um", float("nan")))
        if summaries
        else float("nan"),
    }


def step_rows(run_dir: PathLike, summary: Mapping, dt: float) -> list[dict]:
    """Indicators and checks of each simulated step of a run folder."""
    from spharm_mech.analysis.indicators import energy_split, flow_indicators, furrow_indicators
    from spharm_mech.analysis.reference import steps_reference
    from spharm_mech.io.shp3 import read_shp3

    run_dir = Path(run_dir)
    steps = list(summary.get("steps", []))
    shapes = []
    for step in steps:
        folder = run_dir / step["folder"]
        path = folder / "shape.shp3"
        shapes.append(read_shp3(path if path.is_file() else folder / "shape_VIOLATED.shp3"))
    if not shapes:
        return []
    reference, _ = steps_reference(read_shp3(run_dir / "activity.shp3"), shapes)
    rows = []
    for step, shape in zip(steps, shapes, strict=True):
        row = {"step": step["folder"], "gamma": step["gamma"]}
        row.update(furrow_indicators(reference, shape))
        flow = flow_indicators(reference, shape, dt)
        row.update({k: flow[k] for k in FLOW_COLUMNS})
        row.update(energy_split(step["energy"]))
        row["status"] = "violated" if step.get("violations") else "ok"
        for key in STEP_CHECK_COLUMNS:
            row[key] = step.get(key)
        rows.append(row)
    return rows


def run_point(
    shape_path: PathLike,
    run_dir: PathLike,
    table_path: PathLike,
    simulation: Mapping,
    *,
    labels: Mapping[str, object],
    dt: float = DEFAULT_DT,
    log: Callable[[str], None] | None = None,
) -> list[dict]:
    """Simulate one sweep point and write its table (one row per γ step).

    Parameters
    ----------
    shape_path : path-like
        The sample's canonical ``.shp3``.
    run_dir : path-like
        Folder of the simulation (as a scenario's).
    table_path : path-like
        The point's CSV, written last (its presence = the point is complete).
    simulation : mapping
        The point's full simulation config (with ``events``).
    labels : mapping
        Leading columns: sample, sweep, point and one per axis key (values as labels).
    dt : float
        Minutes from the undeformed shape to a step, for the flow read-outs.
    """
    from spharm_mech.io.shp3 import _atomic_write, read_shp3
    from spharm_mech.stages.simulate import simulate_shape

    run_dir = Path(run_dir)
    # the point's CPU time measured here: Snakemake's benchmark samples a job's CPU time
    # every 30 s after its first 30 s, so its cpu_time misses up to 30 s of each job
    t0, cpu0 = time.perf_counter(), time.process_time()
    # the config in memory; simulate_shape records it as run_dir/simulation.yaml
    summary = simulate_shape(shape_path, run_dir, simulation=simulation, log=log)
    activity = read_shp3(run_dir / "activity.shp3")
    params = parameter_row(simulation, activity.metadata.get("activity", {}), activity.lmax)
    total, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    # an axis that is a parameter column (stiffness_ratio, ...) is that column, not a copy
    labels = {k: v for k, v in labels.items() if k not in PARAMETER_COLUMNS}
    columns = [*labels, *PARAMETER_COLUMNS, *RESULT_COLUMNS, "point_wall_time", "point_cpu_time"]
    rows = [{**labels, **params, **r} for r in step_rows(run_dir, summary, dt)]
    if not rows:  # nothing computed (e.g. the first step's solver failed outright)
        rows = [{**labels, **params, "status": summary.get("status", "failed")}]
    for r in rows:
        r["point_wall_time"] = total
        r["point_cpu_time"] = cpu  # all threads of this process (s)
    table_path = Path(table_path)
    table_path.parent.mkdir(parents=True, exist_ok=True)
    tmp = table_path.with_name(table_path.name + ".part")
    with open(tmp, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        for r in rows:
            writer.writerow({k: _cell(r.get(k)) for k in columns})
    os.replace(tmp, table_path)
    _atomic_write(
        run_dir / "point.json",
        json.dumps({"labels": dict(labels), "status": summary["status"]}, default=str) + "\n",
    )
    if log:
        log(f"sweep point {labels.get('point')}: {len(rows)} rows, {total:.1f} s -> {table_path}")
    return rows


#: The gathered outputs' names in a sweep's folder (the workflow's and the command line's).
GATHERED = {
    "table": "table.csv",
    "heatmap": "heatmap.png",
    "depth": "depth_vs_width.png",
    "verdict": "verdict.txt",
}


def gather_sweep(
    tables: Sequence[PathLike],
    table_path: PathLike,
    heatmap_path: PathLike,
    depth_path: PathLike,
    verdict_path: PathLike,
    *,
    axes: Sequence[str],
    plot: Mapping | None = None,
    log: Callable[[str], None] | None = None,
):
    """Gather the points' tables into the sweep's table, figures and verdicts.

    Parameters
    ----------
    tables : sequence of path-like
        The points' tables (:func:`run_point`), in point order.
    table_path : path-like
        The sweep's CSV: every point's rows, with each furrow read-out's change against
        the same point at the highest ``lmax``
        (:func:`~spharm_mech.analysis.sweep.add_lmax_change`).
    heatmap_path, depth_path : path-like
        PNGs: furrow depth over two axes; furrow depth against the active area fraction.
    verdict_path : path-like
        Text: one verdict line per stiffness reading.
    axes : sequence of str
        The sweep's axis keys (the points' label columns), e.g. ``stiffness_ratio``.
    plot : mapping, optional
        ``x``, ``y``: the heatmap's axes (default: the first two varying ones).
    log : callable, optional
        Receives the verdict lines and a closing line.

    Returns
    -------
    pandas.DataFrame
        The sweep's table, one row per point and γ step.
    """
    from spharm_mech.analysis.sweep import (
        add_lmax_change,
        gather,
        plot_depth_vs_width,
        plot_heatmaps,
        verdicts,
    )
    from spharm_mech.stages._files import quiet

    log = quiet(log)
    axes = list(axes)
    plot = dict(plot or {})
    table = add_lmax_change(gather(tables), axes)
    for path in (table_path, heatmap_path, depth_path, verdict_path):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(table_path, index=False)
    plot_heatmaps(table, axes, heatmap_path, x=plot.get("x"), y=plot.get("y"))
    plot_depth_vs_width(table, axes, depth_path)
    lines = verdicts(table, axes)
    Path(verdict_path).write_text("\n".join(lines) + "\n")
    for line in lines:
        log(line)
    log(f"sweep: {len(tables)} points, {len(table)} rows -> {table_path}")
    return table


def _cell(value):
    """CSV text of a value: floats with 10 significant digits, None empty."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float):
        return f"{value:.10g}"
    return value
