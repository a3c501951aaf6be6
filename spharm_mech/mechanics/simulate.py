"""γ-stepped quasi-static simulation of an active shell (Methods, "Energy minimization").

:func:`simulate` raises γ step by step (paper: 2, then 20), each step a constrained
minimisation (:func:`~spharm_mech.mechanics.solve.minimise`) started from the previous
result and checked on its own terms; after a self-intersecting step γ is bisected back
towards the last clean one. The pieces live in their own modules and are importable from
here as well:

* the model per node — activity, preferred curvature C0, stiffness scales, the events'
  weights — in :mod:`~spharm_mech.mechanics.step_fields` (its docstring states the model);
* the step checks (:func:`check_step`, :class:`StepReport`) in
  :mod:`~spharm_mech.mechanics.checks`;
* the quadrature check (:class:`QuadratureCheck`) in
  :mod:`~spharm_mech.mechanics.quadrature_check`;
* the parameters (:class:`SimulationConfig`) in :mod:`~spharm_mech.mechanics.settings`.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from spharm_mech.mechanics.checks import (
    PenetrationCheck,
    StepReport,
    check_step,
    contact_position,
    max_membrane_penetration,
)
from spharm_mech.mechanics.constraints import VitellineMembrane
from spharm_mech.mechanics.contact import SelfContact, uniform_sample
from spharm_mech.mechanics.energy import ShellEnergy
from spharm_mech.mechanics.quadrature_check import QuadratureCheck
from spharm_mech.mechanics.settings import SimulationConfig
from spharm_mech.mechanics.solve import FreeCoefficients, minimise
from spharm_mech.mechanics.step_fields import (
    StepFields,
    combine_events,
    mirror_grid_values,
    preferred_curvature,
    solver_grid,
    solver_inputs,
    step_bending_target,
    step_energy,
    step_fields,
)
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.shape import SHShape

__all__ = [
    "SELF_CONTACT_EXCLUSION",
    "ConstraintViolation",
    "QuadratureCheck",
    "SimulationConfig",
    "StepFields",
    "StepReport",
    "check_step",
    "combine_events",
    "contact_position",
    "make_self_contact",
    "max_membrane_penetration",
    "mirror_grid_values",
    "preferred_curvature",
    "simulate",
    "solver_grid",
    "step_fields",
    "write_step",
]

#: Points closer than this (µm) in the undeformed shell never repel each other: about six
#: cell diameters, less than the walls of any fold that closes (the furrow's mouth is at
#: least twice its depth around), and it keeps the contact search to points that moved
#: more than ~15 µm.
SELF_CONTACT_EXCLUSION = 40.0


class ConstraintViolation(RuntimeError):
    """A simulated shape violates a hard constraint (volume, membrane, self-intersection)."""


def simulate(
    shape: SHShape,
    activity: NDArray[np.float64],
    config: SimulationConfig | None = None,
    *,
    log: Callable[[str], None] | None = None,
    on_step: Callable[[StepReport], None] | None = None,
    stop_on_violation: bool = True,
    events: Sequence | None = None,
    activity_on: Callable[[SHGrid], NDArray[np.float64]] | None = None,
    start: NDArray[np.float64] | None = None,
) -> list[StepReport]:
    """Run the γ steps on a canonical shape with an activity map.

    Parameters
    ----------
    shape : SHShape
        Undeformed shape in the canonical frame (µm).
    activity : (nθ, nφ) or (E, nθ, nφ) float
        Activity a ∈ [0, 1] on the shape's default grid, or one map per event
        (then ``events`` gives their γ and λ).
    config : SimulationConfig
    log : callable, optional
        Progress lines (default: stderr).
    on_step : callable, optional
        Called with each checked step (e.g. to write its files at once).
    stop_on_violation : bool
        Raise at the first violating step (default). Otherwise run every step, each from
        the previous result, and raise after the last one (benchmarks compare unconverged
        runs step by step this way).
    events : sequence, optional
        One object per activity layer with ``gamma`` and ``stiffness_ratio`` attributes
        (e.g. :class:`~spharm_mech.activity.ActivityEvent`), None meaning the step's γ
        and ``config.stiffness_ratio`` (the model: :mod:`~spharm_mech.mechanics.step_fields`).
    activity_on : callable, optional
        ``activity_on(grid) -> (E, nθ', nφ')`` the same maps on another grid (e.g.
        :func:`~spharm_mech.activity.activity_map` with the thresholds found on the solver
        grid): the quadrature check then also recomputes each step's energy on a grid with
        twice the nodes. Without it only the geometry (∮K dA, volume) is re-checked.
    start : (ncoef', 3) float, optional
        Coefficients the first step starts from instead of the undeformed shape (e.g. a
        lower-degree solution, zero-padded; degrees above the shape's are dropped). Only
        the free coefficients are taken (the mirror projection and c₀₀ stay the
        reference's).

    Returns
    -------
    list of StepReport
        One per γ step, each checked; a violation raises :class:`ConstraintViolation`
        after ``on_step`` saw the failing step.
    """
    config = config or SimulationConfig()
    log = log or (lambda line: print(line, file=sys.stderr, flush=True))
    events = list(events) if events is not None else None
    inputs = solver_inputs(shape, activity, config, events, activity_on=activity_on)
    reference, grid, probe, fields = inputs.reference, inputs.grid, inputs.probe, inputs.fields
    ref_coeffs, target_volume = reference.coeffs, inputs.target_volume
    weights = probe.reference.area_weights
    log(
        f"simulate: L={reference.lmax}, grid {grid.n_theta}x{grid.n_phi}, mirror={config.mirror}, "
        f"active area {float(np.sum(weights * fields.activity)):.0f} um^2, "
        f"C_ref={fields.c_ref:.4g} 1/um, membrane gap {config.membrane_gap} um"
    )
    t0 = time.perf_counter()
    membrane = VitellineMembrane(reference, config.membrane_gap, level=config.membrane_level)
    penetration = PenetrationCheck(membrane, config.membrane_level)
    log(f"simulate: membrane built in {time.perf_counter() - t0:.1f}s")
    free = FreeCoefficients(ref_coeffs, lmax_fit=config.lmax_fit, mirror=config.mirror)
    if start is None:
        start = free.base.copy()
    else:
        given = np.zeros_like(ref_coeffs)
        n = min(len(given), len(start))
        given[:n] = np.asarray(start, dtype=float)[:n]
        start = free.full(free.free(given))
    reports = []
    failures: list[str] = []
    fine = None
    if config.quadrature_check:
        fine = QuadratureCheck(probe, reference, activity_on, events, config, fields)
    self_contact = None
    if config.self_contact:
        self_contact = make_self_contact(probe, config)
        log(
            f"simulate: self-contact at {self_contact.contact_distance:g} um (pairs within "
            f"{self_contact.radius:.2f} um, farther than {self_contact.exclusion:.2f} um apart "
            "on the undeformed shell)"
        )

    def run_step(gamma: float, start: NDArray[np.float64], bisection: bool) -> StepReport:
        target = step_bending_target(fields, gamma, config.curvature_mode)
        energy = step_energy(
            fields, ref_coeffs, config.material, grid, target, mirror=config.mirror
        )
        result = minimise(
            energy,
            free,
            start,
            target_volume=target_volume,
            membrane=membrane,
            self_contact=self_contact,
            membrane_check=penetration,
            membrane_tolerance=config.membrane_tolerance,
            settings=config.solver,
            label=f"gamma={gamma:g}",
            log=log,
        )
        report = check_step(
            result, gamma, membrane, config, self_contact, bisection, log, penetration
        )
        if fine is not None:
            report.quadrature = fine(report, energy, log)
        return report

    clean_gamma, clean_start = None, start
    fold = None
    for gamma in config.gamma_steps:
        report = run_step(float(gamma), start, bisection=False)
        reports.append(report)
        if on_step is not None:
            on_step(report)
        if report.self_intersecting and config.bisection_steps > 0:
            # bisect γ back towards the last clean step: the largest γ without intersection
            # and where the fold closed are the answer, the kept steps stay on disk
            low = clean_gamma if clean_gamma is not None else 0.0
            high, closing = float(gamma), report
            for _ in range(config.bisection_steps):
                mid = 0.5 * (low + high)
                trial = run_step(mid, clean_start, bisection=True)
                reports.append(trial)
                if on_step is not None:
                    on_step(trial)
                if trial.violations:
                    high, closing = mid, trial
                else:
                    low, clean_start = mid, trial.coeffs
            where = closing.contact.get("intersection") or {}
            reason = "; ".join(closing.violations)
            log(
                f"simulate: the fold closes between gamma={low:g} (clean) and gamma={high:g} "
                f"({reason})"
                + (
                    f" at a-p {where['ap_fraction']:.2f} (0 anterior, 1 posterior), d-v "
                    f"{where['dv_angle_deg']:+.0f} deg (0 ventral)"
                    if where
                    else ""
                )
            )
            failures.append(
                f"gamma={gamma:g}: self-intersecting shell; largest gamma without a violation "
                f"{low:g}, violated at {high:g} ({reason})"
            )
            fold = {
                "gamma_clean": low,
                "gamma_violated": high,
                "violations": closing.violations,
                "intersection": where or None,
            }
            break
        if report.violations:
            failures.append(f"gamma={gamma:g}: " + "; ".join(report.violations))
            if stop_on_violation:
                break
        else:
            clean_gamma, clean_start = float(gamma), report.coeffs
        start = report.coeffs
    if failures:
        error = ConstraintViolation(" | ".join(failures))
        error.reports = reports  # what was computed stays available to the caller
        error.fold = fold  # where the γ bisection found the fold closing (or None)
        raise error
    return reports


def make_self_contact(probe: ShellEnergy, config: SimulationConfig) -> SelfContact:
    """The self-contact term of a simulation on ``probe``'s grid (defaults: see config)."""
    pos = probe.grid.synthesize_stack(probe.reference_coeffs, ("value",))[0]
    sample, omega, spacing = uniform_sample(pos, probe.reference.area_weights)
    distance = (
        config.material.thickness if config.contact_distance is None else config.contact_distance
    )
    # the sheets must see each other between sampled points: R above their spacing
    radius = max(1.5 * spacing, 2.0 * distance)
    return SelfContact(
        pos,
        omega,
        probe.orientation,
        contact_distance=distance,
        radius=radius,
        exclusion=max(3.0 * radius, SELF_CONTACT_EXCLUSION),
        sample=sample,
    )


def write_step(report: StepReport, reference: SHShape, out_dir: Path, index: int) -> Path:
    """Write one step's shape (``.shp3`` + sidecar) and its ``summary.json``."""
    from spharm_mech.io.shp3 import _atomic_write, write_shp3

    out_dir = Path(out_dir)
    step_dir = out_dir / f"step{index:02d}_gamma{report.gamma:g}"
    step_dir.mkdir(parents=True, exist_ok=True)
    meta = dict(reference.metadata)
    meta["simulation_step"] = report.summary()
    status = "ok" if not report.violations else "violated"
    shape = SHShape(report.coeffs, reference.fields, meta)
    name = "shape.shp3" if status == "ok" else "shape_VIOLATED.shp3"
    write_shp3(shape, step_dir / name)
    summary = {**report.summary(), "status": status, "violations": report.violations}
    _atomic_write(step_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    return step_dir
