"""File-in/file-out wrapper of the mechanics: shape + config → γ steps on disk.

Output folder layout::

    OUTDIR/simulation.yaml           the config used, when given as a mapping (the record)
    OUTDIR/activity.shp3             the shape the maps were built on (its sagittal mirror
                                     projection when ``mirror``) with its activity map(s) as
                                     SH fields, for viewing (a binary map's SH series rings:
                                     not what the solver used)
    OUTDIR/reference.shp3            the undeformed shape the steps deform (after the sagittal
                                     mirror projection when ``mirror``), with its fields
    OUTDIR/solver_grid.npz           what the solver used on its quadrature grid: grid
                                     definition, activity, C0 of each step folder in order,
                                     stiffness scales, material
                                     (keys: spharm_mech.mechanics.problem.SOLVER_GRID_KEYS)
    OUTDIR/stepNN_gammaG/shape.shp3  each γ step's shape (+ .json sidecar, whose
                                     ``simulation.mirror`` says whether the run started
                                     from the sagittal mirror projection of activity.shp3)
    OUTDIR/stepNN_gammaG/summary.json
    OUTDIR/summary.json              all steps, written last (its presence = complete)

A step that violates a constraint is written as ``shape_VIOLATED.shp3`` with
its reasons in its summary, the top-level summary says ``failed`` and the
command exits non-zero.

Every step's energy can be rebuilt from the folder alone: ``ShellEnergy`` from
``reference.shp3`` and ``solver_grid.npz`` (:func:`spharm_mech.mechanics.problem.load_problem`)
evaluated at the step's ``shape.shp3``. :func:`staged_folder` gives the command line an
all-or-nothing output folder.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import sys
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

import numpy as np
import yaml

from spharm_mech.activity import activity_map, apply_activity
from spharm_mech.errors import InputError
from spharm_mech.io.shp3 import _atomic_write, read_shp3, write_shp3
from spharm_mech.mechanics.config import load_simulation_config, simulation_from_dict
from spharm_mech.mechanics.problem import build_problem
from spharm_mech.mechanics.simulate import (
    ConstraintViolation,
    simulate,
    solver_grid,
    write_step,
)
from spharm_mech.surface.align import symmetrize

PathLike = str | os.PathLike


#: The record of the simulation config a run was given as a mapping (in its folder).
SIMULATION_RECORD = "simulation.yaml"


def simulate_shape(
    shape_path: PathLike,
    output: PathLike,
    *,
    simulation: Mapping | None = None,
    config_path: PathLike | None = None,
    log: Callable[[str], None] | None = None,
) -> dict:
    """Run a simulation of a canonical ``.shp3`` shape; returns the top-level summary.

    Parameters
    ----------
    shape_path : path-like
        The canonical ``.shp3`` (with the gene fields the events need).
    output : path-like
        The run folder (layout: module docstring).
    simulation : mapping, optional
        The full simulation config in memory (keys of
        :func:`~spharm_mech.mechanics.config.simulation_from_dict`), as the workflow and
        the sweep pass it; also written to ``output/simulation.yaml``, the record of what
        was used (the summary's ``config`` names it).
    config_path : path-like, optional
        Or a YAML simulation config (the command line's ``--config``); neither: the
        defaults (the paper's VFI run).
    log : callable, optional
        Receives one line per γ step and check.
    """
    if simulation is not None and config_path is not None:
        raise ValueError("simulate_shape: give simulation or config_path, not both")
    shape = read_shp3(shape_path)
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    if simulation is not None:
        config_path = out / SIMULATION_RECORD
        config_path.write_text(yaml.safe_dump(dict(simulation), sort_keys=False))
        # built from the mapping itself; the file is the record, named in its errors
        config, events = simulation_from_dict(simulation, where=str(config_path))
    else:
        config, events = load_simulation_config(config_path)
    grid = solver_grid(shape.lmax, config)
    # the maps are built on the shell the solver deforms: on the input shape, mirror
    # averaging would blur every asymmetric edge node into a ≈ 0.5 strip whose area does
    # not shrink with the grid (docs/validation/README.md, "Quadrature")
    base = symmetrize(shape) if config.mirror else shape
    try:
        with_maps, maps = apply_activity(base, events, grid=grid)
    except InputError as exc:
        raise InputError(f"{config_path}: {exc}") from None
    # one map per event: the mechanics combines them with each event's own γ and λ
    layers = np.stack([maps[event.name].values_grid for event in events])
    # the SH series of each map is for viewing; the solver's exact grid values are in
    # solver_grid.npz (a binary map's series rings to about [-0.15, 1.18])
    with_maps.metadata["activity_fields"] = (
        "SH projections of the activity maps, for viewing only; the simulation used the "
        "grid values in solver_grid.npz (with reference.shp3)"
    )
    write_shp3(with_maps, out / "activity.shp3")
    # what the solver really used: built by the same public functions simulate() uses,
    # checked against each step's reported energy below, and saved with the C0 of every
    # step folder once the run is over (a γ bisection adds steps the config did not list)
    problem = build_problem(with_maps, layers, config, events)
    reference = problem.reference.copy(
        metadata={
            **with_maps.metadata,
            "simulation": {"mirror": bool(config.mirror), "role": "reference"},
        }
    )
    reference.metadata.pop("activity_fields", None)
    write_shp3(reference, out / "reference.shp3")
    # every step records what it deforms: with mirror on, the sagittal mirror projection
    # of activity.shp3 (spharm_mech.analysis.reference reads this)
    step_base = with_maps.copy(
        metadata={**with_maps.metadata, "simulation": {"mirror": bool(config.mirror)}}
    )
    steps: list[dict] = []
    rebuilt: list[float] = []

    def on_step(report):
        step_dir = write_step(report, step_base, out, len(steps))
        steps.append({**report.summary(), "folder": step_dir.name, "violations": report.violations})
        # solver_grid.npz must be what the solver used: its energy at the step's solution
        again = problem.energy_at(report.gamma)(report.coeffs, gradient=False).total
        total = report.energy["total"]
        rebuilt.append(abs(again - total) / max(abs(total), 1e-300))

    status, error, fold = "ok", None, None
    try:
        simulate(
            shape,
            layers,
            config,
            log=log,
            on_step=on_step,
            events=events,
            # the same maps on the quadrature-check grid, with the thresholds found here
            activity_on=lambda other: np.stack(
                [
                    activity_map(
                        base, event, grid=other, threshold=maps[event.name].threshold
                    ).values_grid
                    for event in events
                ]
            ),
        )
    except ConstraintViolation as exc:
        status, error, fold = "failed", str(exc), getattr(exc, "fold", None)
    problem.for_steps([step["gamma"] for step in steps]).save(out / "solver_grid.npz")
    summary = {
        "status": status,
        "error": error,
        "shape": str(shape_path),
        "config": str(config_path) if config_path else None,
        "mirror": bool(config.mirror),
        "events": [e.to_dict() for e in events],
        "steps": steps,
        # after a self-intersecting step: the largest γ without a violation, the first
        # violated one and where the shell crossed itself (a-p fraction, d-v angle)
        "fold": fold,
        # largest relative difference between each step's energy and the one rebuilt from
        # reference.shp3 + solver_grid.npz (rounding: ~1e-15)
        "solver_grid_energy_mismatch": max(rebuilt, default=0.0),
    }
    if summary["solver_grid_energy_mismatch"] > 1e-9:
        (log or (lambda line: print(line, file=sys.stderr, flush=True)))(
            "simulate: WARNING solver_grid.npz does not reproduce the step energies "
            f"(relative mismatch {summary['solver_grid_energy_mismatch']:.1e})"
        )
    _atomic_write(out / "summary.json", json.dumps(summary, indent=2, default=float) + "\n")
    return summary


#: Names a simulation run folder holds (what :func:`staged_folder` may replace).
RUN_ENTRIES = ("activity.shp3", "reference.shp3", "solver_grid.npz", "summary.json")


def _is_run_entry(name: str) -> bool:
    base = name[: -len(".json")] if name.endswith(".shp3.json") else name
    return base in RUN_ENTRIES or re.fullmatch(r"step\d\d+_gamma[^/]*", name) is not None


@contextlib.contextmanager
def staged_folder(target: PathLike) -> Iterator[Path]:
    """A temporary folder beside ``target`` that replaces it only if the block succeeds.

    The work is written into ``.<name>.partial-<pid>`` in the same parent (same file
    system, so the final rename is atomic). On success an existing ``target`` is moved
    aside, the new folder renamed into place and the old one deleted; on any exception
    (including Ctrl-C) the temporary folder is deleted and ``target`` is left as it was.

    Replacing deletes the old folder, so an existing ``target`` must hold nothing but a
    simulation's outputs (:data:`RUN_ENTRIES`); anything else (a config kept there, other
    work, the current directory) is refused up front with an :class:`InputError`.
    """
    target = Path(target).absolute()
    if target.exists():
        if not target.is_dir():
            raise InputError(f"{target}: exists and is not a folder")
        if Path.cwd().absolute().is_relative_to(target):
            raise InputError(f"{target}: the output folder contains the working directory")
        foreign = sorted(p.name for p in target.iterdir() if not _is_run_entry(p.name))
        if foreign:
            raise InputError(
                f"{target}: exists and holds files that are not a simulation's outputs "
                f"({', '.join(foreign[:5])}); give a new or a previous run's folder"
            )
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.parent / f".{target.name}.partial-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = target.parent / f".{target.name}.old-{os.getpid()}"
    if target.exists():
        os.replace(target, old)
    os.replace(tmp, target)
    shutil.rmtree(old, ignore_errors=True)
