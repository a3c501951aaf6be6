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
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from spharm_mech.mechanics.constraints import VitellineMembrane
from spharm_mech.mechanics.contact import ContactPenalty, SelfContact
from spharm_mech.mechanics.energy import ShellEnergy, area, volume
from spharm_mech.sh.basis import degree_order
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.align import mirror_mask

#: |ΔV|/V below which an iterate counts as feasible enough to restart from.
FEASIBLE_VOLUME_ERROR = 1e-5
#: After a failed line search: if the last STALL_WINDOW energies all lie within this
#: relative distance of the best feasible energy, the solve counts as converged.
STALL_TOLERANCE = 1e-7
STALL_WINDOW = 20
#: Free coefficients stay within this many µm of their start (box bounds): keeps L-BFGS's
#: first, gradient-sized steps from jumping to absurd shapes.
COEFFICIENT_BOUND = 25.0
#: First step (µm per coefficient) of the moving-asymptote methods (LD_MMA, LD_CCSAQ).
INITIAL_STEP = 0.1

#: Grid points are kept this far (µm) inside the membrane so the surface between them,
#: checked on a finer triangulation, stays within the 0.01 µm tolerance.
MEMBRANE_MARGIN = 0.05
#: Membrane penalty continuation: with the first weight a penetration of the full margin over
#: 1 % of the area costs about the starting energy (PENALTY_START / 100 of it per 1 %); each
#: level multiplies the weight by PENALTY_GROWTH, up to PENALTY_LEVELS levels.
PENALTY_START = 100.0
PENALTY_GROWTH = 10.0
PENALTY_LEVELS = 6
#: Largest factor of one level: with a force balance at contact the excess shrinks like
#: 1/weight, so a level multiplies the weight by twice the ratio of the excess to the
#: allowed one (at least PENALTY_GROWTH, at most this); a deep first crossing at a high γ
#: then takes one level, not three.
PENALTY_GROWTH_MAX = 1e3

_RESULT_NAMES = {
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


class FreeCoefficients:
    """Which coefficients the optimiser moves, and the map to full coefficient arrays.

    Parameters
    ----------
    base : (ncoef, 3) float
        Full coefficients; entries that are not free keep these values.
    lmax_fit : int, optional
        Highest degree that is free (default: all).
    mirror : bool
        Keep only the sagittal-mirror-symmetric coefficients free (canonical frame),
        the others fixed at their (zero, for a symmetric start) base values.

    Notes
    -----
    The translation ``c₀₀`` is never free: with it free the volume drifts through
    quadrature error and the shape can wander off (defect 3 of the original).
    """

    def __init__(
        self, base: NDArray[np.float64], *, lmax_fit: int | None = None, mirror: bool = False
    ):
        self.base = np.array(base, dtype=float)
        lmax = int(round(np.sqrt(self.base.shape[0]))) - 1
        degree, _ = degree_order(lmax)
        mask = np.repeat((degree >= 1)[:, None], 3, axis=1)
        if lmax_fit is not None:
            mask &= (degree <= lmax_fit)[:, None]
        if mirror:
            keep = mirror_mask(lmax)
            mask &= keep
            self.base = np.where(keep, self.base, 0.0)  # a mirror-symmetric start
        self.mask = mask
        self.mirror = mirror

    @property
    def size(self) -> int:
        """Number of free coefficients."""
        return int(self.mask.sum())

    def full(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Full ``(ncoef, 3)`` coefficients from the free vector ``x``."""
        out = self.base.copy()
        out[self.mask] = x
        return out

    def free(self, coeffs: NDArray[np.float64]) -> NDArray[np.float64]:
        """Free vector of full coefficients."""
        return np.asarray(coeffs)[self.mask].copy()

    def restrict(self, gradient: NDArray[np.float64]) -> NDArray[np.float64]:
        """Gradient w.r.t. the free vector from a full-coefficient gradient."""
        return gradient[self.mask]


@dataclass
class SolverSettings:
    """Stopping rules and algorithm of one constrained minimisation.

    Attributes
    ----------
    algorithm : {"LD_LBFGS", "LD_MMA", "LD_CCSAQ", "LN_SBPLX"}
        Local method inside the augmented Lagrangian.
    ftol_rel : float
        Relative energy change at which the inner and outer loops stop.
    xtol_rel : float
        Relative coefficient change at which they stop.
    volume_tolerance : float
        Allowed |ΔV|/V in the optimiser (the final polish goes to 1e-9).
    max_evaluations : int
        Budget of energy evaluations; reaching it is reported as *not converged*.
    max_time : float
        Budget in seconds; reaching it is reported as *not converged*.
    progress_interval : float
        Seconds between progress lines (0 = silent).
    volume_by_scaling : bool
        Keep the volume exactly by scaling every iterate about c₀₀ (the optimiser then
        sees no equality constraint; the membrane stays an inequality). Otherwise the volume
        is an augmented-Lagrangian equality.
    restarts : int
        How often to restart after an NLopt failure or roundoff stop.
    memory : int
        L-BFGS correction pairs kept (NLopt's vector storage).
    precondition : bool
        Rescale the free coefficients degree by degree with the energy's curvature
        along each degree (gradient methods only): bending stiffness grows like L⁴,
        so unscaled L-BFGS crawls through the high degrees.
    """

    algorithm: str = "LD_LBFGS"
    ftol_rel: float = 1e-10
    xtol_rel: float = 1e-9
    volume_tolerance: float = 1e-8
    max_evaluations: int = 50000
    max_time: float = 1800.0
    progress_interval: float = 5.0
    precondition: bool = True
    restarts: int = 2
    volume_by_scaling: bool = True
    #: L-BFGS correction pairs kept (NLopt's vector storage)
    memory: int = 20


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
    import nlopt

    settings = settings or SolverSettings()
    log = log or (lambda line: print(line, file=sys.stderr, flush=True))
    grid = energy.grid
    orientation = energy.orientation
    ref_area = energy.reference.area
    contact = None
    if membrane is not None or self_contact is not None:
        # the penalties live on the energy's own grid: they reuse the energy's synthesis and
        # transposed synthesis, so a membrane-active evaluation costs little more than a free one
        contact = ContactPenalty(
            membrane.distance if membrane is not None else None,
            grid.synthesize_stack(energy.reference_coeffs, ("value",))[0],
            membrane_weights(grid, getattr(free, "mirror", False)),
            ref_area,
            margin=2.0 * MEMBRANE_MARGIN,
            self_contact=self_contact,
        )
    derivative_free = settings.algorithm.startswith("LN_")
    # exact volume by construction (scaling about c₀₀) unless another equality is present
    by_scaling = settings.volume_by_scaling and target_area is None
    n = free.size
    state = {
        "evals": 0,
        "last": time.perf_counter(),
        "best": np.inf,
        "history": [],
        "best_x": None,
        "f_trace": [],
        "max_distance": -np.inf,
    }
    t0 = time.perf_counter()

    def objective(y, grad):
        x = y * scale
        z = free.full(x)
        want_gradient = grad.size > 0
        if by_scaling:
            terms, _ = energy.at_volume(z, target_volume, gradient=want_gradient, contact=contact)
        else:
            terms = energy(z, gradient=want_gradient, contact=contact)
        if not np.isfinite(terms.total):
            # a degenerate parameterisation (folded grid): stop and keep the last good iterate
            raise nlopt.ForcedStop("non-finite energy")
        total = terms.total + terms.penalty
        g = free.restrict(terms.gradient) if want_gradient else None
        if contact is not None:
            state["max_distance"] = contact.max_distance
        state["x"] = x.copy()
        if want_gradient:
            grad[:] = g * scale
        state["evals"] += 1
        err = abs(terms.volume - target_volume) / target_volume
        if err <= FEASIBLE_VOLUME_ERROR and total < state["best"]:
            state["best"], state["best_x"] = total, x.copy()
        state["f_trace"].append(total)
        now = time.perf_counter()
        if settings.progress_interval and now - state["last"] >= settings.progress_interval:
            state["history"].append((state["evals"], terms.total, err))
            touching = ""
            if membrane is not None and np.isfinite(state.get("max_distance", -np.inf)):
                touching = f"  membrane {state['max_distance']:+.3f}um"
            log(
                f"{label} eval {state['evals']:6d}  E={terms.total:.6e} "
                f"(strain {terms.strain:.3e}, bending {terms.bending:.3e})  |dV|/V={err:.1e}"
                f"{touching}  t={now - t0:.0f}s"
            )
            state["last"] = now
        return total

    # NLopt's augmented Lagrangian starts (from a feasible point) with penalty ρ = 10 whatever
    # the energy scale; scale the constraints so a 0.1 % volume error costs about the starting
    # energy instead.
    f0 = max(abs(energy(start, gradient=False).total), 1e-3)
    scale = np.ones(n)
    if settings.precondition and not derivative_free:
        scale = degree_scaling(energy, free, start)
    eq_scale = 1e3 * np.sqrt(f0 / 5.0)
    # membrane: a quadratic penalty on the penetration beyond twice the margin, stiffened until
    # every grid point sits at least the margin inside (penalty continuation). The aggregated
    # penetration as an augmented-Lagrangian inequality had a vanishing gradient on its own
    # boundary, and the line searches stalled whenever a large area touched the membrane.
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
    if not by_scaling:
        equalities.append(volume_constraint)
    if target_area is not None:
        equalities.append(area_constraint)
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
        outer = nlopt.opt(nlopt.LN_AUGLAG if derivative_free else nlopt.LD_AUGLAG, n)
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
    if derivative_free:
        step = np.maximum(np.abs(free.free(start)), 1e-2)
        outer.set_initial_step(0.01 * step / scale)
    elif settings.algorithm in ("LD_MMA", "LD_CCSAQ"):
        # their first moves span the initial step (default: a fraction of the ±25 µm box),
        # which folds the surface; start with 0.1 µm per coefficient instead
        outer.set_initial_step(INITIAL_STEP / scale)
    x = free.free(start)
    state["x"] = x.copy()
    attempts: list[str] = []
    code = 1

    def _at_volume(coeffs):
        if by_scaling:
            coeffs = coeffs.copy()
            coeffs[1:] *= np.cbrt(target_volume / volume(coeffs, grid, orientation, False)[0])
        return coeffs

    membrane_ok = contact_ok = between_ok = True
    penetration = 0.0
    inside = MEMBRANE_MARGIN  # how far inside every grid point must be (µm)
    for level in range(PENALTY_LEVELS if contact is not None else 1):
        if level:
            state["best"], state["best_x"], state["f_trace"] = np.inf, None, []
            if not membrane_ok:
                # the penalty counts from −margin; the allowed excess is margin − inside
                growth = penalty_growth(
                    state["max_distance"] + contact.margin, contact.margin - inside
                )
                contact.membrane_weight *= growth
                log(
                    f"{label} membrane: a grid point {state['max_distance']:+.3f} um from the "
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
        x, code = _optimise_with_restarts(
            outer, nlopt, x, scale, state, settings, t0, attempts, label, log
        )
        if contact is None or code not in (1, 3, 4):
            break
        objective(x / scale, np.empty(0))  # the penetration and gaps at the accepted point
        membrane_ok = membrane is None or state["max_distance"] <= -inside
        contact_ok = self_contact is None or (
            self_contact.n_pairs == 0 or self_contact.min_gap >= 0.5 * self_contact.contact_distance
        )
        between_ok = True
        if membrane_ok and membrane_check is not None:
            penetration = membrane_check(_at_volume(free.full(x)))
            between_ok = penetration <= membrane_tolerance
        if membrane_ok and contact_ok and between_ok:
            break
        if not _budget_left(state, settings, t0):
            code = 6
            break
    else:
        problems = []
        if not membrane_ok:
            problems.append(f"membrane penetration {state['max_distance']:+.3f} um")
        if not between_ok:
            problems.append(f"membrane penetration between grid points {penetration:.3f} um")
        if not contact_ok:
            problems.append(f"self-contact gap {self_contact.min_gap:+.3f} um")
        attempts.append(f"{' and '.join(problems)} after {PENALTY_LEVELS} penalty levels")
        code = -4
    gradient_norm = float("nan")
    if not derivative_free:
        g_final = np.empty(n)
        objective(x / scale, g_final)
        gradient_norm = float(np.linalg.norm(g_final / scale))  # unpreconditioned variables
    final = free.full(x)
    if by_scaling:
        final[1:] *= np.cbrt(target_volume / volume(final, grid, orientation, gradient=False)[0])
    targets = [(lambda c, g=True: volume(c, grid, orientation, g), target_volume)]
    if target_area is not None:
        targets.append((lambda c, g=True: area(c, grid, g), target_area))
    coeffs = polish_equalities(free, final, targets)
    terms = energy(coeffs, gradient=False)
    vol = volume(coeffs, grid, orientation, gradient=False)[0]
    termination = " -> ".join(attempts)
    converged = code in (1, 3, 4)
    return StepResult(
        coeffs=coeffs,
        energy={"total": terms.total, "strain": terms.strain, "bending": terms.bending},
        volume_error=abs(vol - target_volume) / target_volume,
        evaluations=state["evals"],
        termination=termination,
        converged=converged,
        wall_time=time.perf_counter() - t0,
        history=state["history"],
        gradient_norm=gradient_norm,
    )


def penalty_growth(excess: float, allowed: float) -> float:
    """Factor for a penalty weight whose constraint is violated by ``excess`` > ``allowed``.

    A quadratic penalty ``w x²`` against a fixed force ``f`` settles at ``x = f / 2w``, so
    ``2 excess / allowed`` brings ``x`` to half the allowed excess; clipped to
    [:data:`PENALTY_GROWTH`, :data:`PENALTY_GROWTH_MAX`].
    """
    if not (allowed > 0 and np.isfinite(excess)):
        return PENALTY_GROWTH
    return float(np.clip(2.0 * excess / allowed, PENALTY_GROWTH, PENALTY_GROWTH_MAX))


def _budget_left(state: dict, settings: SolverSettings, t0: float) -> bool:
    return state["evals"] < settings.max_evaluations and (
        time.perf_counter() - t0 < settings.max_time
    )


def _optimise_with_restarts(outer, nlopt, x, scale, state, settings, t0, attempts, label, log):
    """Run NLopt from ``x`` within the remaining budget; restart after line-search failures.

    Returns the accepted free vector and NLopt's result code (3 also for a stall at the best
    feasible point, see :data:`STALL_TOLERANCE`).
    """
    code = -1
    for _ in range(1 + settings.restarts):
        outer.set_maxeval(max(settings.max_evaluations - state["evals"], 1))
        outer.set_maxtime(max(settings.max_time - (time.perf_counter() - t0), 1e-3))
        try:
            x = outer.optimize(x / scale) * scale
            code = outer.last_optimize_result()
        except nlopt.RoundoffLimited:
            code, x = -4, state["x"]
        except nlopt.ForcedStop:
            code, x = -5, state["x"]
        except Exception as exc:  # NLopt's generic failure (nlopt.runtime_error): keep the iterate
            log(f"{label} NLopt stopped: {type(exc).__name__}: {exc}")
            code, x = -1, state["x"]
        attempts.append(_RESULT_NAMES.get(code, str(code)))
        if code not in (-1, -4, -5):
            break
        # NLopt's L-BFGS line search fails (or hits roundoff) at a flat minimum as well as on
        # the way: go back to the best (volume-feasible) iterate, and call it converged when
        # the best value has stalled over the last stretch of evaluations
        if state["best_x"] is not None:
            x = state["best_x"]
        # converged only if the optimiser sits at the best feasible point: the last
        # evaluations' values agree with it (not merely "no feasible improvement", which
        # also happens while it wanders through slightly infeasible, lower-value points)
        recent = np.array(state["f_trace"][-STALL_WINDOW:])
        if state["best_x"] is not None and recent.size == STALL_WINDOW:
            spread = float(np.max(np.abs(recent - state["best"])) / abs(state["best"]))
            if spread < STALL_TOLERANCE:
                attempts[-1] += f" (at the best feasible point: last {STALL_WINDOW} values "
                attempts[-1] += f"within {spread:.1e})"
                code = 3
                break
            attempts[-1] += f" (last {STALL_WINDOW} values within {spread:.1e} of the best)"
        if not _budget_left(state, settings, t0):
            break
        log(
            f"{label} restarting from the best iterate after '{attempts[-1]}' "
            f"at evaluation {state['evals']}"
        )
    return x, code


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
