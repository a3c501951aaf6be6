"""The finishing of one solve: penalty levels until the contacts hold, the polish onto the
equalities, and the :class:`StepResult`.

The membrane and self-contact penalties are stiffened level by level
(docs/architecture.md, "Vitelline membrane"): after each converged run the accepted point
is checked on the grid (every grid point at least the margin inside the membrane, no
self-contact pair closer than half the contact distance) and, through ``membrane_check``,
between the grid points on a fine triangulation. At the end the volume (and area) are
polished by Gauss–Newton steps (|ΔV|/V ≤ 1e-9); the step's own checks (membrane on a fine
triangulation, exact self-intersection) follow in :func:`~spharm_mech.mechanics.checks.check_step`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from spharm_mech.mechanics.contact import SelfContact
from spharm_mech.mechanics.energy import area, volume
from spharm_mech.mechanics.objective import MEMBRANE_MARGIN, PenalisedObjective
from spharm_mech.mechanics.optimiser import (
    CONVERGED,
    budget_left,
    derivative_free,
    optimise_with_restarts,
)
from spharm_mech.mechanics.settings import SolverSettings
from spharm_mech.mechanics.unknowns import FreeCoefficients

#: Each penalty level multiplies the weight by PENALTY_GROWTH at least, up to
#: PENALTY_LEVELS levels.
PENALTY_GROWTH = 10.0
PENALTY_LEVELS = 6
#: Largest factor of one level: with a force balance at contact the excess shrinks like
#: 1/weight, so a level multiplies the weight by twice the ratio of the excess to the
#: allowed one (at least PENALTY_GROWTH, at most this); a deep first crossing at a high γ
#: then takes one level, not three.
PENALTY_GROWTH_MAX = 1e3


@dataclass
class StepResult:
    """Outcome of one minimisation."""

    coeffs: NDArray[np.float64]
    energy: dict[str, float]
    volume_error: float
    evaluations: int
    termination: str
    converged: bool
    wall_time: float
    history: list[tuple[int, float, float]] = field(default_factory=list)
    #: L2 norm of the gradient of the minimised objective (energy at exact volume plus the
    #: membrane penalty) over the free coefficients at the solution (Pa·µm², energy per µm)
    gradient_norm: float = float("nan")


def penalty_growth(excess: float, allowed: float) -> float:
    """Factor for a penalty weight whose constraint is violated by ``excess`` > ``allowed``.

    A quadratic penalty ``w x²`` against a fixed force ``f`` settles at ``x = f / 2w``, so
    ``2 excess / allowed`` brings ``x`` to half the allowed excess; clipped to
    [:data:`PENALTY_GROWTH`, :data:`PENALTY_GROWTH_MAX`].
    """
    if not (allowed > 0 and np.isfinite(excess)):
        return PENALTY_GROWTH
    return float(np.clip(2.0 * excess / allowed, PENALTY_GROWTH, PENALTY_GROWTH_MAX))


def solve_with_penalty_levels(
    outer,
    x: NDArray[np.float64],
    objective: PenalisedObjective,
    settings: SolverSettings,
    *,
    has_membrane: bool,
    self_contact: SelfContact | None,
    membrane_check: Callable[[NDArray[np.float64]], float] | None,
    membrane_tolerance: float,
) -> tuple[NDArray[np.float64], int, list[str]]:
    """Optimise from ``x`` (n,), stiffening the contact penalties until they hold.

    Without contact penalties this is one :func:`optimise_with_restarts`. Otherwise, after
    each converged run: a grid point closer than the margin to the membrane raises the
    membrane weight (:func:`penalty_growth`), the surface between grid points outside the
    membrane by more than ``membrane_tolerance`` keeps the grid points farther inside, and
    a self-contact gap below half the contact distance raises the self-contact weight; at
    most :data:`PENALTY_LEVELS` levels.

    Returns
    -------
    x : (n,) float
        The accepted free vector.
    code : int
        NLopt's result code (6: the budget ran out between levels; −4: the contacts did
        not hold after the last level).
    attempts : list of str
        Each run's outcome and the levels' verdict (the solve's termination).
    """
    contact, label, log, free = objective.contact, objective.label, objective.log, objective.free
    objective.x = x.copy()
    attempts: list[str] = []
    code = 1
    membrane_ok = contact_ok = between_ok = True
    penetration = 0.0
    inside = MEMBRANE_MARGIN  # how far inside every grid point must be (µm)
    for level in range(PENALTY_LEVELS if contact is not None else 1):
        if level:
            objective.reset_best()
            if not membrane_ok:
                # the penalty counts from −margin; the allowed excess is margin − inside
                growth = penalty_growth(
                    objective.max_distance + contact.margin, contact.margin - inside
                )
                contact.membrane_weight *= growth
                log(
                    f"{label} membrane: a grid point {objective.max_distance:+.3f} um from the "
                    f"membrane (allowed {-inside:+.3f}); penalty x{growth:.3g}"
                )
            if not between_ok:
                # the grid points are inside but the surface between them bulges out (a coarse
                # grid): keep the points farther inside
                inside += penetration
                contact.margin = 2.0 * inside
                log(
                    f"{label} membrane: the surface between grid points is {penetration:.3f} um "
                    f"outside; grid points kept {inside:.3f} um inside"
                )
            if not contact_ok:
                delta = self_contact.contact_distance
                growth = penalty_growth(delta - self_contact.min_gap, 0.5 * delta)
                self_contact.weight *= growth
                log(
                    f"{label} self-contact: gap {self_contact.min_gap:+.3f} um (allowed "
                    f"{0.5 * delta:+.3f}); penalty x{growth:.3g}"
                )
        x, code = optimise_with_restarts(outer, x, objective, settings, attempts)
        if contact is None or code not in CONVERGED:
            break
        objective(x / objective.scale, np.empty(0))  # the penetration and gaps at the point
        membrane_ok = not has_membrane or objective.max_distance <= -inside
        contact_ok = self_contact is None or (
            self_contact.n_pairs == 0 or self_contact.min_gap >= 0.5 * self_contact.contact_distance
        )
        between_ok = True
        if membrane_ok and membrane_check is not None:
            penetration = membrane_check(objective.at_volume(free.full(x)))
            between_ok = penetration <= membrane_tolerance
        if membrane_ok and contact_ok and between_ok:
            break
        if not budget_left(objective, settings):
            code = 6
            break
    else:
        problems = []
        if not membrane_ok:
            problems.append(f"membrane penetration {objective.max_distance:+.3f} um")
        if not between_ok:
            problems.append(f"membrane penetration between grid points {penetration:.3f} um")
        if not contact_ok:
            problems.append(f"self-contact gap {self_contact.min_gap:+.3f} um")
        attempts.append(f"{' and '.join(problems)} after {PENALTY_LEVELS} penalty levels")
        code = -4
    return x, code, attempts


def polish_equalities(
    free: FreeCoefficients,
    coeffs: NDArray[np.float64],
    targets: list[tuple[Callable, float]],
    *,
    tolerance: float = 1e-10,
    max_steps: int = 10,
) -> NDArray[np.float64]:
    """Gauss–Newton steps of least norm onto equality constraints (volume, area).

    Parameters
    ----------
    free : FreeCoefficients
    coeffs : (ncoef, 3) float
    targets : list of (function, target)
        ``function(coeffs) -> (value, gradient (ncoef, 3))``.
    tolerance : float
        Relative residual at which to stop.
    """
    x = free.free(coeffs)
    for _ in range(max_steps):
        values, rows = [], []
        for func, target in targets:
            value, grad = func(free.full(x))
            values.append((value - target) / target)
            rows.append(free.restrict(grad) / target)
        residual = np.array(values)
        if np.all(np.abs(residual) <= tolerance):
            break
        jac = np.array(rows)
        x = x - jac.T @ np.linalg.solve(jac @ jac.T, residual)
    return free.full(x)


def finish(
    objective: PenalisedObjective,
    x: NDArray[np.float64],
    code: int,
    attempts: list[str],
    target_area: float | None,
) -> StepResult:
    """The :class:`StepResult` of the accepted free vector ``x`` (n,).

    The gradient norm at ``x`` (gradient methods), the coefficients scaled to the target
    volume and polished onto the equalities (:func:`polish_equalities`), their energies.
    """
    energy, free = objective.energy, objective.free
    grid, orientation = energy.grid, energy.orientation
    target_volume = objective.target_volume
    gradient_norm = float("nan")
    if not derivative_free(objective.settings):
        gradient_norm = objective.gradient_norm(x)
    final = objective.at_volume(free.full(x))
    targets = [(lambda c, g=True: volume(c, grid, orientation, g), target_volume)]
    if target_area is not None:
        targets.append((lambda c, g=True: area(c, grid, g), target_area))
    coeffs = polish_equalities(free, final, targets)
    terms = energy(coeffs, gradient=False)
    vol = volume(coeffs, grid, orientation, gradient=False)[0]
    return StepResult(
        coeffs=coeffs,
        energy={"total": terms.total, "strain": terms.strain, "bending": terms.bending},
        volume_error=abs(vol - target_volume) / target_volume,
        evaluations=objective.evals,
        termination=" -> ".join(attempts),
        converged=code in CONVERGED,
        wall_time=time.perf_counter() - objective.t0,
        history=objective.history,
        gradient_norm=gradient_norm,
    )
