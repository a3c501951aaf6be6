"""The quadrature check of a γ step: its solution re-evaluated on a grid with twice the nodes
(docs/architecture.md, "Quadrature check")."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from spharm_mech.mechanics.checks import StepReport
from spharm_mech.mechanics.energy import ShellEnergy, volume
from spharm_mech.mechanics.settings import SimulationConfig
from spharm_mech.mechanics.step_fields import (
    StepFields,
    step_bending_target,
    step_energy,
    step_fields,
)
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.geometry import surface_geometry
from spharm_mech.surface.shape import SHShape


class QuadratureCheck:
    """Re-checks a step's solution on a grid with twice the nodes.

    Reports ∮K dA / 4π on both grids (a topological invariant: 1 for a closed genus-0
    surface), the volume and, when the activity can be rebuilt on the finer grid
    (``activity_on``), the energy; flags the step when the energy differs by more than
    ``config.quadrature_tolerance`` (relative) or ∮K/4π is off 1 by more than
    ``config.gauss_tolerance``.
    """

    #: Node-count factor of the check grid (oversampling × √2 → twice the nodes).
    REFINEMENT = np.sqrt(2.0)

    def __init__(
        self,
        probe: ShellEnergy,
        reference: SHShape,
        activity_on: Callable[[SHGrid], NDArray[np.float64]] | None,
        events: Sequence | None,
        config: SimulationConfig,
        fields: StepFields,
    ) -> None:
        """Set up the check grid (and, with ``activity_on``, the fields on it).

        Parameters
        ----------
        probe : ShellEnergy
            Energy of the reference on the solver grid.
        reference : SHShape
            The undeformed shape the steps deform.
        activity_on : callable, optional
            ``activity_on(grid) -> (E, nθ', nφ')`` the activity maps on the check grid.
        events : sequence, optional
            As for :func:`~spharm_mech.mechanics.step_fields.step_fields`.
        config : SimulationConfig
        fields : StepFields
            The solver grid's fields (their C_ref is kept on the check grid).
        """
        self.config = config
        self.grid = probe.grid
        self.fine_grid = SHGrid(probe.lmax, oversampling=probe.grid.oversampling * self.REFINEMENT)
        self.orientation = probe.orientation
        self.probe = probe  # the activity-free energy (C0 = H0, unit stiffness) on the solver grid
        self.fine_energy = None
        self.fields = None
        if activity_on is not None:
            fine_probe = ShellEnergy(reference.coeffs, config.material, grid=self.fine_grid)
            layers = np.asarray(activity_on(self.fine_grid), dtype=float)
            self.fields = step_fields(fine_probe, layers, events, config, c_ref=fields.c_ref)
            self.fine_probe = fine_probe

    def __call__(self, report: StepReport, energy: ShellEnergy, log: Callable[[str], None]) -> dict:
        """The check of ``report``'s solution (a JSON-ready dict with ``ok``, and ``warning``
        when flagged; the verdict goes to ``log``)."""
        config = self.config
        coarse = surface_geometry(report.coeffs, self.grid)
        fine = surface_geometry(report.coeffs, self.fine_grid)
        gauss = coarse.integrate(coarse.gaussian_curvature) / (4.0 * np.pi)
        gauss_fine = fine.integrate(fine.gaussian_curvature) / (4.0 * np.pi)
        vol = volume(report.coeffs, self.grid, self.orientation, gradient=False)[0]
        vol_fine = volume(report.coeffs, self.fine_grid, self.orientation, gradient=False)[0]
        out = {
            "grid": [self.grid.n_theta, self.grid.n_phi],
            "check_grid": [self.fine_grid.n_theta, self.fine_grid.n_phi],
            "gauss_total": float(gauss),
            "gauss_total_check": float(gauss_fine),
            "volume_relative_difference": float(abs(vol_fine - vol) / abs(vol)),
            "energy_check": None,
            "energy_relative_difference": None,
        }
        problems = []
        if abs(gauss - 1.0) > config.gauss_tolerance:
            problems.append(
                f"total Gaussian curvature/4pi {gauss:.9f} (off 1 by > {config.gauss_tolerance:g})"
            )
        if self.fields is not None:
            f = self.fields
            target = step_bending_target(f, report.gamma, config.curvature_mode)
            coeffs = self.fine_probe.reference_coeffs
            fine_energy = step_energy(
                f, coeffs, config.material, self.fine_grid, target, mirror=config.mirror
            )
            check = fine_energy(report.coeffs, gradient=False).total
            total = report.energy["total"]
            rel = abs(check - total) / max(abs(total), 1e-300)
            out["energy_check"] = float(check)
            out["energy_relative_difference"] = float(rel)
            out["energy_relative_difference_without_activity"] = None
            if rel > config.quadrature_tolerance:
                problems.append(
                    f"energy on the check grid differs by {rel:.1e} (> "
                    f"{config.quadrature_tolerance:g})"
                )
                # the same shape's energy with no activity (C0 = H0, unit stiffness): if
                # the grids agree on it, the difference is the activity map's edge, whose
                # fractional nodes enter the energy nonlinearly; more nodes shrink that
                # only slowly (docs/validation/README.md, "Quadrature")
                e0 = self.probe(report.coeffs, gradient=False).total
                e1 = self.fine_probe(report.coeffs, gradient=False).total
                out["energy_relative_difference_without_activity"] = float(
                    abs(e1 - e0) / max(abs(e0), 1e-300)
                )
        out["ok"] = not problems
        if problems:
            advice = (
                f"refine the quadrature: simulation key oversampling (now "
                f"{self.grid.oversampling:g}; the check grid is "
                f"{self.grid.oversampling * self.REFINEMENT:.3g})"
            )
            plain_rel = out.get("energy_relative_difference_without_activity")
            if plain_rel is not None and plain_rel <= config.quadrature_tolerance:
                advice = (
                    "the activity map's edge: without activity the grids agree to "
                    f"{plain_rel:.0e}; partial-activity nodes enter the energy nonlinearly, "
                    "so a finer grid (simulation key oversampling, now "
                    f"{self.grid.oversampling:g}) shrinks the difference only slowly"
                )
            out["warning"] = "; ".join(problems) + "; " + advice
            log(f"gamma={report.gamma:g}: WARNING quadrature: {out['warning']}")
        else:
            log(
                f"gamma={report.gamma:g}: quadrature ok on {out['check_grid'][0]}x"
                f"{out['check_grid'][1]}: int K/4pi {gauss:.10f}"
                + (
                    f", energy differs by {out['energy_relative_difference']:.1e}"
                    if out["energy_relative_difference"] is not None
                    else ""
                )
            )
        return out
