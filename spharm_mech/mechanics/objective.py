"""The function NLopt minimises: the shell energy at the target volume plus the contact
penalties, over the preconditioned free coefficients, with the counters of one solve.

The optimiser's variable is ``y = x / scale`` (``x`` the free coefficients, ``scale`` the
per-degree preconditioner of :func:`~spharm_mech.mechanics.optimiser.degree_scaling`).
With ``by_scaling`` every iterate is scaled about c₀₀ to the target volume
(:meth:`ShellEnergy.at_volume`, docs/architecture.md, "Constant volume by scaling");
otherwise the volume (and, for vesicles, the area) are equalities of an augmented
Lagrangian (:func:`equality_constraints`). The vitelline membrane and self-contact are
quadratic penalties evaluated on the energy's own grid (:func:`contact_penalty`).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from spharm_mech.mechanics.constraints import VitellineMembrane
from spharm_mech.mechanics.contact import ContactPenalty, SelfContact
from spharm_mech.mechanics.energy import ShellEnergy, area, volume
from spharm_mech.mechanics.settings import SolverSettings
from spharm_mech.mechanics.unknowns import FreeCoefficients
from spharm_mech.sh.transform import SHGrid

#: |ΔV|/V below which an iterate counts as feasible enough to restart from.
FEASIBLE_VOLUME_ERROR = 1e-5
#: Grid points are kept this far (µm) inside the membrane so the surface between them,
#: checked on a finer triangulation, stays within the 0.01 µm tolerance.
MEMBRANE_MARGIN = 0.05
#: Membrane penalty continuation: with the first weight a penetration of the full margin over
#: 1 % of the area costs about the starting energy (PENALTY_START / 100 of it per 1 %); each
#: level multiplies the weight (:mod:`spharm_mech.mechanics.finishing`).
PENALTY_START = 100.0


def membrane_weights(grid: SHGrid, mirror: bool) -> NDArray[np.float64]:
    """Quadrature weights of the membrane penalty on ``grid`` (nθ, nφ).

    For a mirror-symmetric shell (y → −y ⇔ φ → −φ) only the half φ ∈ [0, π] is queried,
    with doubled weights off the mirror plane: the same penalty for half the closest-point
    queries, which dominate the cost when much of the shell touches the membrane.
    """
    weights = np.array(grid.solid_angle_weights)
    if mirror and grid.n_phi % 2 == 0:
        half = grid.n_phi // 2
        weights[:, 1:half] *= 2.0
        weights[:, half + 1 :] = 0.0
    return weights


def contact_penalty(
    energy: ShellEnergy,
    free: FreeCoefficients,
    membrane: VitellineMembrane | None,
    self_contact: SelfContact | None,
) -> ContactPenalty | None:
    """The membrane and self-contact penalties on the energy's grid (None without either).

    The penalties reuse the energy's synthesis and transposed synthesis, so a
    membrane-active evaluation costs little more than a free one.
    """
    if membrane is None and self_contact is None:
        return None
    grid = energy.grid
    mirror = bool(getattr(free, "mirror", False)) and grid.n_phi % 2 == 0
    return ContactPenalty(
        membrane.distance if membrane is not None else None,
        grid.synthesize_stack(energy.reference_coeffs, ("value",))[0],
        membrane_weights(grid, mirror),
        energy.reference.area,
        margin=2.0 * MEMBRANE_MARGIN,
        self_contact=self_contact,
        mirror=mirror,
    )


def set_penalty_weights(
    contact: ContactPenalty | None, self_contact: SelfContact | None, f0: float
) -> None:
    """First weights of the membrane and self-contact penalties for a starting energy ``f0``.

    The membrane's is a quadratic penalty on the penetration beyond twice the margin,
    stiffened until every grid point sits at least the margin inside (penalty continuation).
    The aggregated penetration as an augmented-Lagrangian inequality had a vanishing
    gradient on its own boundary, and the line searches stalled whenever a large area
    touched the membrane.
    """
    if contact is not None:
        contact.membrane_weight = PENALTY_START * f0 / MEMBRANE_MARGIN**2
    if self_contact is not None:
        # as the membrane's: a shortfall of the full contact distance over 1 % of the area
        # costs about PENALTY_START / 100 of the starting energy (the pair sum over a disc
        # of radius R with the kernel's mean 1/3 gives the π R² / 3)
        self_contact.weight = (
            PENALTY_START
            * f0
            * 3.0
            * self_contact.area
            / (np.pi * self_contact.radius**2 * self_contact.contact_distance**2)
        )


class PenalisedObjective:
    """NLopt's objective ``f(y, grad)`` and what one solve keeps track of.

    Parameters
    ----------
    energy : ShellEnergy
    free : FreeCoefficients
    target_volume : float
        Enclosed volume to keep (µm³).
    contact : ContactPenalty, optional
        Membrane and self-contact penalties (:func:`contact_penalty`).
    by_scaling : bool
        Evaluate every iterate scaled to ``target_volume`` (no volume equality).
    settings : SolverSettings
    label : str
        Prefix of progress lines.
    log : callable
        Where progress lines go.
    show_membrane : bool
        Progress lines report the closest approach to the membrane.

    Attributes
    ----------
    scale : (n,) float
        ``x = y · scale``; ones until the caller sets the preconditioner.
    evals : int
        Evaluations so far (each call counts, with or without gradient).
    best, best_x : float, (n,) float or None
        Lowest value among volume-feasible iterates (|ΔV|/V ≤ :data:`FEASIBLE_VOLUME_ERROR`)
        and its free vector, since the last :meth:`reset_best`.
    f_trace : list of float
        Values since the last :meth:`reset_best` (the stall test of the restarts).
    x : (n,) float
        Free vector of the last evaluation.
    max_distance : float
        Largest signed distance (µm) of a grid point outside the membrane at the last
        evaluation (−inf without a membrane).
    history : list of (int, float, float)
        (evaluation, energy, |ΔV|/V) at each progress line.
    t0 : float
        ``time.perf_counter()`` at the start of the solve.
    """

    def __init__(
        self,
        energy: ShellEnergy,
        free: FreeCoefficients,
        target_volume: float,
        *,
        contact: ContactPenalty | None,
        by_scaling: bool,
        settings: SolverSettings,
        label: str,
        log: Callable[[str], None],
        show_membrane: bool,
    ) -> None:
        import nlopt

        self._forced_stop = nlopt.ForcedStop
        self.energy = energy
        self.free = free
        self.target_volume = target_volume
        self.contact = contact
        self.by_scaling = by_scaling
        self.settings = settings
        self.label = label
        self.log = log
        self.show_membrane = show_membrane
        self.scale = np.ones(free.size)
        self.evals = 0
        self.history: list[tuple[int, float, float]] = []
        self.max_distance = -np.inf
        self.x: NDArray[np.float64] | None = None
        self.reset_best()
        self._last = time.perf_counter()
        self.t0 = time.perf_counter()

    def reset_best(self) -> None:
        """Forget the best feasible iterate and the value trace (a new penalty level)."""
        self.best = np.inf
        self.best_x: NDArray[np.float64] | None = None
        self.f_trace: list[float] = []

    def __call__(self, y: NDArray[np.float64], grad: NDArray[np.float64]) -> float:
        """Energy plus penalties at ``y`` (n,); fills ``grad`` (n,) unless it is empty."""
        x = y * self.scale
        z = self.free.full(x)
        want_gradient = grad.size > 0
        if self.by_scaling:
            terms, _ = self.energy.at_volume(
                z, self.target_volume, gradient=want_gradient, contact=self.contact
            )
        else:
            terms = self.energy(z, gradient=want_gradient, contact=self.contact)
        if not np.isfinite(terms.total):
            # a degenerate parameterisation (folded grid): stop and keep the last good iterate
            raise self._forced_stop("non-finite energy")
        total = terms.total + terms.penalty
        g = self.free.restrict(terms.gradient) if want_gradient else None
        if self.contact is not None:
            self.max_distance = self.contact.max_distance
        self.x = x.copy()
        if want_gradient:
            grad[:] = g * self.scale
        self.evals += 1
        err = abs(terms.volume - self.target_volume) / self.target_volume
        if err <= FEASIBLE_VOLUME_ERROR and total < self.best:
            self.best, self.best_x = total, x.copy()
        self.f_trace.append(total)
        self._progress(terms, err)
        return total

    def _progress(self, terms, err: float) -> None:
        """A progress line every ``settings.progress_interval`` seconds."""
        now = time.perf_counter()
        interval = self.settings.progress_interval
        if not (interval and now - self._last >= interval):
            return
        self.history.append((self.evals, terms.total, err))
        touching = ""
        if self.show_membrane and np.isfinite(self.max_distance):
            touching = f"  membrane {self.max_distance:+.3f}um"
        self.log(
            f"{self.label} eval {self.evals:6d}  E={terms.total:.6e} "
            f"(strain {terms.strain:.3e}, bending {terms.bending:.3e})  |dV|/V={err:.1e}"
            f"{touching}  t={now - self.t0:.0f}s"
        )
        self._last = now

    def at_volume(self, coeffs: NDArray[np.float64]) -> NDArray[np.float64]:
        """Full coefficients (ncoef, 3) as the objective sees them: scaled about c₀₀ to
        the target volume when ``by_scaling`` (a copy), else unchanged."""
        if self.by_scaling:
            energy = self.energy
            coeffs = coeffs.copy()
            vol = volume(coeffs, energy.grid, energy.orientation, False)[0]
            coeffs[1:] *= np.cbrt(self.target_volume / vol)
        return coeffs

    def gradient_norm(self, x: NDArray[np.float64]) -> float:
        """|∇f| over the free coefficients (not the preconditioned variables) at ``x``.

        Counts as one evaluation.
        """
        g = np.empty(self.free.size)
        self(x / self.scale, g)
        return float(np.linalg.norm(g / self.scale))


def equality_constraints(
    objective: PenalisedObjective, target_area: float | None, eq_scale: float
) -> list[Callable[[NDArray[np.float64], NDArray[np.float64]], float]]:
    """NLopt equality constraints ``c(y, grad)`` of an augmented-Lagrangian solve.

    The volume (unless the objective keeps it by scaling) and the area (when
    ``target_area`` is given), each relative to its target and multiplied by
    ``eq_scale`` (NLopt's augmented Lagrangian starts with penalty ρ = 10 whatever the
    energy scale).
    """
    energy, free, scale = objective.energy, objective.free, objective.scale
    grid, orientation = energy.grid, energy.orientation
    target_volume = objective.target_volume

    def volume_constraint(y, grad):
        x = y * scale
        vol, g = volume(free.full(x), grid, orientation, gradient=grad.size > 0)
        if grad.size > 0:
            grad[:] = free.restrict(g) * (eq_scale / target_volume) * scale
        return eq_scale * (vol - target_volume) / target_volume

    def area_constraint(y, grad):
        x = y * scale
        value, g = area(free.full(x), grid, gradient=grad.size > 0)
        if grad.size > 0:
            grad[:] = free.restrict(g) * (eq_scale / target_area) * scale
        return eq_scale * (value - target_area) / target_area

    equalities = []
    if not objective.by_scaling:
        equalities.append(volume_constraint)
    if target_area is not None:
        equalities.append(area_constraint)
    return equalities
