"""The NLopt set-up of one solve: algorithm, preconditioning, bounds, tolerances, restarts.

Default ``LD_LBFGS`` with the analytic gradient and a per-degree preconditioner
(:func:`degree_scaling`; docs/architecture.md, "Solver"); with equality constraints it
runs inside NLopt's augmented Lagrangian (``LD_AUGLAG``, ``LN_AUGLAG`` for derivative-free
methods). :func:`optimise_with_restarts` restarts from the best feasible iterate after
line-search failures, within the solve's evaluation and time budget.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from spharm_mech.mechanics.energy import ShellEnergy
from spharm_mech.mechanics.objective import PenalisedObjective
from spharm_mech.mechanics.settings import SolverSettings
from spharm_mech.mechanics.unknowns import FreeCoefficients
from spharm_mech.sh.basis import degree_order

#: After a failed line search: if the last STALL_WINDOW energies all lie within this
#: relative distance of the best feasible energy, the solve counts as converged.
STALL_TOLERANCE = 1e-7
STALL_WINDOW = 20
#: Free coefficients stay within this many µm of their start (box bounds): keeps L-BFGS's
#: first, gradient-sized steps from jumping to absurd shapes.
COEFFICIENT_BOUND = 25.0
#: First step (µm per coefficient) of the moving-asymptote methods (LD_MMA, LD_CCSAQ).
INITIAL_STEP = 0.1

RESULT_NAMES = {
    1: "success",
    2: "stopval reached",
    3: "ftol reached",
    4: "xtol reached",
    5: "maxeval reached (not converged)",
    6: "maxtime reached (not converged)",
    -1: "failure",
    -2: "invalid arguments",
    -3: "out of memory",
    -4: "roundoff limited",
    -5: "forced stop",
}
#: NLopt result codes of a converged solve (success, ftol, xtol).
CONVERGED = (1, 3, 4)


def derivative_free(settings: SolverSettings) -> bool:
    """True for NLopt's derivative-free methods (``LN_*``)."""
    return settings.algorithm.startswith("LN_")


def degree_scaling(
    energy: ShellEnergy, free: FreeCoefficients, start: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Per-degree variable scale ``1/sqrt(h_L)`` from the energy's curvature along each degree.

    ``h_L = dᵀ H d / |d|²`` for a random direction d restricted to degree L, from a central
    difference of the analytic gradient (two gradients per degree, once per solve).
    """
    lmax = energy.lmax
    degree, _ = degree_order(lmax)
    free_degree = np.repeat(degree[:, None], 3, axis=1)[free.mask]
    rng = np.random.default_rng(0)
    x0 = free.free(start)
    curvature = np.ones(lmax + 1)
    h = 1e-3 * max(np.abs(x0).max(), 1.0)
    for L in range(1, lmax + 1):
        sel = free_degree == L
        if not sel.any():
            continue
        d = np.zeros_like(x0)
        d[sel] = rng.normal(size=sel.sum())
        d /= np.linalg.norm(d)
        g_plus = free.restrict(energy(free.full(x0 + h * d)).gradient)
        g_minus = free.restrict(energy(free.full(x0 - h * d)).gradient)
        curvature[L] = abs(d @ (g_plus - g_minus)) / (2.0 * h)
    curvature = np.maximum(curvature, 1e-12 * curvature.max())
    scale = 1.0 / np.sqrt(curvature[free_degree])
    return scale / scale.max()


def build_optimiser(
    objective: PenalisedObjective,
    start: NDArray[np.float64],
    equalities: list[Callable],
    settings: SolverSettings,
    eq_scale: float,
):
    """The NLopt optimiser of one solve, minimising ``objective`` from ``start``.

    Parameters
    ----------
    objective : PenalisedObjective
        With its preconditioner ``scale`` already set.
    start : (ncoef, 3) float
        Starting coefficients; the box bounds are :data:`COEFFICIENT_BOUND` µm around them.
    equalities : list of callable
        NLopt equality constraints (:func:`~spharm_mech.mechanics.objective.equality_constraints`);
        none: the method runs on its own, otherwise inside the augmented Lagrangian.
    settings : SolverSettings
    eq_scale : float
        Multiplier of the equalities (their tolerance is ``volume_tolerance · eq_scale``).

    Returns
    -------
    nlopt.opt
    """
    import nlopt

    n, scale, free = objective.free.size, objective.scale, objective.free
    no_gradient = derivative_free(settings)
    algorithm = getattr(nlopt, settings.algorithm)
    if settings.algorithm == "LD_SLSQP":
        # handles equality constraints itself; dense QP, small problems only
        outer = nlopt.opt(nlopt.LD_SLSQP, n)
    elif equalities:
        local = nlopt.opt(algorithm, n)
        local.set_ftol_rel(settings.ftol_rel)
        local.set_xtol_rel(settings.xtol_rel)
        if settings.algorithm == "LD_LBFGS":
            local.set_vector_storage(settings.memory)
        outer = nlopt.opt(nlopt.LN_AUGLAG if no_gradient else nlopt.LD_AUGLAG, n)
        outer.set_local_optimizer(local)
    else:  # the volume is exact by scaling and the membrane is a penalty: no constraints left
        outer = nlopt.opt(algorithm, n)
        if settings.algorithm == "LD_LBFGS":
            outer.set_vector_storage(settings.memory)
    outer.set_min_objective(objective)
    y_start = free.free(start) / scale
    outer.set_lower_bounds(y_start - COEFFICIENT_BOUND / scale)
    outer.set_upper_bounds(y_start + COEFFICIENT_BOUND / scale)
    for constraint in equalities:
        outer.add_equality_constraint(constraint, settings.volume_tolerance * eq_scale)
    outer.set_ftol_rel(settings.ftol_rel)
    outer.set_xtol_rel(settings.xtol_rel)
    if no_gradient:
        step = np.maximum(np.abs(free.free(start)), 1e-2)
        outer.set_initial_step(0.01 * step / scale)
    elif settings.algorithm in ("LD_MMA", "LD_CCSAQ"):
        # their first moves span the initial step (default: a fraction of the ±25 µm box),
        # which folds the surface; start with 0.1 µm per coefficient instead
        outer.set_initial_step(INITIAL_STEP / scale)
    return outer


def budget_left(objective: PenalisedObjective, settings: SolverSettings) -> bool:
    """Evaluations and time remain in the solve's budget."""
    return objective.evals < settings.max_evaluations and (
        time.perf_counter() - objective.t0 < settings.max_time
    )


def optimise_with_restarts(
    outer,
    x: NDArray[np.float64],
    objective: PenalisedObjective,
    settings: SolverSettings,
    attempts: list[str],
) -> tuple[NDArray[np.float64], int]:
    """Run NLopt from ``x`` within the remaining budget; restart after line-search failures.

    Parameters
    ----------
    outer : nlopt.opt
        From :func:`build_optimiser`.
    x : (n,) float
        Free vector to start from.
    objective : PenalisedObjective
    settings : SolverSettings
    attempts : list of str
        Each run's outcome is appended (the solve's termination string).

    Returns
    -------
    x : (n,) float
        The accepted free vector.
    code : int
        NLopt's result code (3 also for a stall at the best feasible point, see
        :data:`STALL_TOLERANCE`).
    """
    import nlopt

    scale, label, log = objective.scale, objective.label, objective.log
    code = -1
    for _ in range(1 + settings.restarts):
        outer.set_maxeval(max(settings.max_evaluations - objective.evals, 1))
        outer.set_maxtime(max(settings.max_time - (time.perf_counter() - objective.t0), 1e-3))
        try:
            x = outer.optimize(x / scale) * scale
            code = outer.last_optimize_result()
        except nlopt.RoundoffLimited:
            code, x = -4, objective.x
        except nlopt.ForcedStop:
            code, x = -5, objective.x
        except Exception as exc:  # NLopt's generic failure (nlopt.runtime_error): keep the iterate
            log(f"{label} NLopt stopped: {type(exc).__name__}: {exc}")
            code, x = -1, objective.x
        attempts.append(RESULT_NAMES.get(code, str(code)))
        if code not in (-1, -4, -5):
            break
        # NLopt's L-BFGS line search fails (or hits roundoff) at a flat minimum as well as on
        # the way: go back to the best (volume-feasible) iterate, and call it converged when
        # the best value has stalled over the last stretch of evaluations
        if objective.best_x is not None:
            x = objective.best_x
        # converged only if the optimiser sits at the best feasible point: the last
        # evaluations' values agree with it (not merely "no feasible improvement", which
        # also happens while it wanders through slightly infeasible, lower-value points)
        recent = np.array(objective.f_trace[-STALL_WINDOW:])
        if objective.best_x is not None and recent.size == STALL_WINDOW:
            spread = float(np.max(np.abs(recent - objective.best)) / abs(objective.best))
            if spread < STALL_TOLERANCE:
                attempts[-1] += f" (at the best feasible point: last {STALL_WINDOW} values "
                attempts[-1] += f"within {spread:.1e})"
                code = 3
                break
            attempts[-1] += f" (last {STALL_WINDOW} values within {spread:.1e} of the best)"
        if not budget_left(objective, settings):
            break
        log(
            f"{label} restarting from the best iterate after '{attempts[-1]}' "
            f"at evaluation {objective.evals}"
        )
    return x, code
