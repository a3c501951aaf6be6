"""Constrained energy minimisation with NLopt.

Default: ``LD_LBFGS`` with the analytic gradient and per-degree preconditioning. With
~2,000–4,000 free coefficients a dense-QP method (LD_SLSQP) does not scale
(docs/architecture.md, "Solver");
limited-memory quasi-Newton does. The constraints:

* enclosed volume: exact by construction, every iterate is scaled about c₀₀ to the target
  volume (:meth:`ShellEnergy.at_volume`); with a second equality (the vesicle's area) both
  go to an augmented Lagrangian (``LD_AUGLAG``) instead;
* vitelline membrane: a quadratic penalty on the penetration ``∮ relu(d + 2 m)² dA / A``
  (d the signed distance outside the membrane on a grid twice as fine as the energy's,
  m = :data:`MEMBRANE_MARGIN`), stiffened by continuation until every grid point lies at
  least m inside.

``LN_SBPLX`` (SubPlex, the original's choice, no gradient) is selectable on the same
objective for comparison.

At the end of a solve the volume is polished by Newton steps along its
gradient (|ΔV|/V ≤ 1e-9), then every constraint is checked on its own terms:
volume, membrane penetration on a fine triangulation, exact self-intersection.

:func:`minimise` joins three pieces: the objective and its counters
(:mod:`~spharm_mech.mechanics.objective`), the NLopt set-up and restarts
(:mod:`~spharm_mech.mechanics.optimiser`), and the penalty levels, polish and result
(:mod:`~spharm_mech.mechanics.finishing`). The unknowns are
:class:`~spharm_mech.mechanics.unknowns.FreeCoefficients`, the settings
:class:`~spharm_mech.mechanics.settings.SolverSettings`; both, and the names other
modules use from the pieces, are importable from here.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from spharm_mech.mechanics.constraints import VitellineMembrane
from spharm_mech.mechanics.contact import SelfContact
from spharm_mech.mechanics.energy import ShellEnergy
from spharm_mech.mechanics.finishing import (
    PENALTY_GROWTH,
    PENALTY_GROWTH_MAX,
    PENALTY_LEVELS,
    StepResult,
    finish,
    penalty_growth,
    polish_equalities,
    solve_with_penalty_levels,
)
from spharm_mech.mechanics.objective import (
    FEASIBLE_VOLUME_ERROR,
    MEMBRANE_MARGIN,
    PENALTY_START,
    PenalisedObjective,
    contact_penalty,
    equality_constraints,
    membrane_weights,
    set_penalty_weights,
)
from spharm_mech.mechanics.optimiser import (
    COEFFICIENT_BOUND,
    INITIAL_STEP,
    STALL_TOLERANCE,
    STALL_WINDOW,
    build_optimiser,
    degree_scaling,
    derivative_free,
)
from spharm_mech.mechanics.settings import SolverSettings
from spharm_mech.mechanics.unknowns import FreeCoefficients

__all__ = [
    "COEFFICIENT_BOUND",
    "FEASIBLE_VOLUME_ERROR",
    "INITIAL_STEP",
    "MEMBRANE_MARGIN",
    "PENALTY_GROWTH",
    "PENALTY_GROWTH_MAX",
    "PENALTY_LEVELS",
    "PENALTY_START",
    "STALL_TOLERANCE",
    "STALL_WINDOW",
    "FreeCoefficients",
    "SolverSettings",
    "StepResult",
    "degree_scaling",
    "membrane_weights",
    "minimise",
    "penalty_growth",
    "polish_equalities",
]


def minimise(
    energy: ShellEnergy,
    free: FreeCoefficients,
    start: NDArray[np.float64],
    *,
    target_volume: float,
    membrane: VitellineMembrane | None = None,
    self_contact: SelfContact | None = None,
    membrane_check: Callable[[NDArray[np.float64]], float] | None = None,
    membrane_tolerance: float = 0.01,
    target_area: float | None = None,
    settings: SolverSettings | None = None,
    label: str = "",
    log: Callable[[str], None] | None = None,
) -> StepResult:
    """Minimise ``energy`` over the free coefficients under the shell constraints.

    Parameters
    ----------
    energy : ShellEnergy
    free : FreeCoefficients
    start : (ncoef, 3) float
        Starting coefficients (e.g. the previous γ step's solution).
    target_volume : float
        Enclosed volume to keep (µm³).
    membrane : VitellineMembrane, optional
    self_contact : SelfContact, optional
        Repulsion between parts of the shell brought together by a fold; its weight is
        raised like the membrane's until no pair has crossed (gap ≥ half the contact
        distance).
    membrane_check : callable, optional
        ``membrane_check(coeffs) -> penetration (µm)`` on a fine triangulation; when the
        grid points are inside but the surface between them is more than
        ``membrane_tolerance`` outside (coarse grids), the points are kept farther inside.
    membrane_tolerance : float
    target_area : float, optional
        Also keep the area (vesicle problems).
    settings : SolverSettings
    label : str
        Prefix of progress lines.
    log : callable, optional
        Where progress lines go (default: stderr).

    Returns
    -------
    StepResult
    """
    settings = settings or SolverSettings()
    log = log or (lambda line: print(line, file=sys.stderr, flush=True))
    # exact volume by construction (scaling about c₀₀) unless another equality is present
    by_scaling = settings.volume_by_scaling and target_area is None
    contact = contact_penalty(energy, free, membrane, self_contact)
    objective = PenalisedObjective(
        energy,
        free,
        target_volume,
        contact=contact,
        by_scaling=by_scaling,
        settings=settings,
        label=label,
        log=log,
        show_membrane=membrane is not None,
    )
    # NLopt's augmented Lagrangian starts (from a feasible point) with penalty ρ = 10 whatever
    # the energy scale; scale the constraints so a 0.1 % volume error costs about the starting
    # energy instead (the contact penalties' first weights likewise).
    f0 = max(abs(energy(start, gradient=False).total), 1e-3)
    if settings.precondition and not derivative_free(settings):
        objective.scale = degree_scaling(energy, free, start)
    eq_scale = 1e3 * np.sqrt(f0 / 5.0)
    set_penalty_weights(contact, self_contact, f0)
    equalities = equality_constraints(objective, target_area, eq_scale)
    outer = build_optimiser(objective, start, equalities, settings, eq_scale)
    x, code, attempts = solve_with_penalty_levels(
        outer,
        free.free(start),
        objective,
        settings,
        has_membrane=membrane is not None,
        self_contact=self_contact,
        membrane_check=membrane_check,
        membrane_tolerance=membrane_tolerance,
    )
    return finish(objective, x, code, attempts, target_area)
