"""γ-stepped quasi-static simulation of an active shell (Methods, "Energy minimization").

Preferred curvature (units 1/µm, +1/R convention):

* ``curvature_mode="paper"`` (default): ``C0 = (1 − a) H0 + a · γ · C_ref`` —
  inside the activity map a ∈ [0, 1] the preferred curvature is γ multiples
  of a reference curvature. The paper takes C_ref from images ~10 min into
  gastrulation; without those, ``reference_curvature=None`` uses
  ``C_ref = −⟨H0⟩_active``: a furrow (concave, hence negative) with the
  magnitude of the blastoderm's own mean curvature over the active region.
* ``curvature_mode="additive"`` (the original code): ``C0 = H0 + a · γ · C_ref``.

Several events (maps a_e with their own γ_e and λ_e, e.g. the ventral and
cephalic furrows of Fig. 2d) combine as weights w_e = a_e / max(1, Σ a_e), so
that a = Σ w_e ∈ [0, 1]: C0 = (1 − a) H0 + γ C_ref Σ w_e g_e with
g_e = γ_e / γ_last the event's share of the step's γ (1 when the event sets
no γ), and λ → Σ w_e λ_e + (1 − a) in the bending scale below. One C_ref
(from the union of the maps when ``reference_curvature`` is None) serves all
events. A single event without its own γ, λ is exactly the one-map model.

Outside the map C0 = H0 (plasticity of the passive tissue). The bending
stiffness is ``k_b (1 + a (λ − 1))`` with λ the stiffness ratio; the in-plane
moduli are scaled by ``1 + a (λ_s − 1)`` (λ_s = 1 by default). Passive tissue
uses the shell's own k_b — not μ as the original did (docs/architecture.md,
"Defects of the original").

``legacy_stiffness=True`` reproduces the original code's stiffness handling
for comparison (clearly not the corrected model): bending modulus μ instead of
k_b for passive tissue, a bending term 16× Eq. 4 (``k (2H − 2C0)²``), and the
active region scaling in-plane *and* bending stiffness by the same λ.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from spharm_mech.mechanics.constraints import VitellineMembrane, self_intersecting_triangles
from spharm_mech.mechanics.contact import SelfContact, uniform_sample
from spharm_mech.mechanics.energy import ShellEnergy, volume
from spharm_mech.mechanics.material import Material
from spharm_mech.mechanics.solve import FreeCoefficients, SolverSettings, minimise
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.align import symmetrize
from spharm_mech.surface.geometry import surface_geometry
from spharm_mech.surface.shape import SHShape, default_grid

#: Points closer than this (µm) in the undeformed shell never repel each other: about six
#: cell diameters, less than the walls of any fold that closes (the furrow's mouth is at
#: least twice its depth around), and it keeps the contact search to points that moved
#: more than ~15 µm.
SELF_CONTACT_EXCLUSION = 40.0


class ConstraintViolation(RuntimeError):
    """A simulated shape violates a hard constraint (volume, membrane, self-intersection)."""


@dataclass
class SimulationConfig:
    """Parameters of a simulation (defaults: the paper's)."""

    material: Material = field(default_factory=Material)
    gamma_steps: tuple[float, ...] = (2.0, 20.0)
    curvature_mode: str = "paper"
    reference_curvature: float | None = None
    stiffness_ratio: float = 20.0
    stretch_ratio: float = 1.0
    membrane_gap: float = 5.25  # h/2 + 5 µm (Supplementary Note 10)
    mirror: bool = True
    lmax_fit: int | None = None
    solver: SolverSettings = field(default_factory=SolverSettings)
    intersection_level: int = 5
    membrane_level: int = 6
    volume_tolerance: float = 1e-6
    membrane_tolerance: float = 0.01
    legacy_stiffness: bool = False
    #: repulsion of parts of the shell that a fold brings together (see mechanics.contact)
    self_contact: bool = True
    #: gap (µm) a fold may close to; None: the shell thickness
    contact_distance: float | None = None
    #: γ bisection steps after a self-intersecting step (0: stop at once)
    bisection_steps: int = 3
    #: quadrature grid nodes per (Lmax + 1) in θ (None: the default, 3); raise it when the
    #: quadrature check flags a step
    oversampling: float | None = None
    #: re-check every step on a grid with twice the nodes (∮K dA/4π, volume, energy)
    quadrature_check: bool = True
    #: relative energy difference on the check grid above which a step is flagged
    quadrature_tolerance: float = 1e-4
    #: |∮K dA/4π − 1| above which a step is flagged
    gauss_tolerance: float = 1e-6

    def __post_init__(self) -> None:
        if self.curvature_mode not in ("paper", "additive"):
            raise ValueError(
                f"curvature_mode must be 'paper' or 'additive', got {self.curvature_mode!r}"
            )
        if not self.gamma_steps:
            raise ValueError("gamma_steps must not be empty")


@dataclass
class StepReport:
    """What one γ step produced and how it was checked."""

    gamma: float
    energy: dict[str, float]
    volume_error: float
    max_membrane_penetration: float
    self_intersecting: bool
    evaluations: int
    termination: str
    converged: bool
    wall_time: float
    coeffs: NDArray[np.float64] = field(repr=False)
    gradient_norm: float = float("nan")  # see StepResult.gradient_norm
    #: self-contact at the solution (pairs, min_gap, where) and, if the exact test failed,
    #: where the intersecting triangles are (see :func:`contact_position`)
    contact: dict = field(default_factory=dict)
    #: True for a step of the γ bisection after a self-intersecting step
    bisection: bool = False
    #: the quadrature check on a grid with twice the nodes (see :class:`QuadratureCheck`)
    quadrature: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """JSON-ready summary (without coefficients)."""
        out = asdict(self)
        out.pop("coeffs")
        return out

    @property
    def violations(self) -> list[str]:
        """Names of violated constraints (empty when all hold)."""
        return self._violations

    _violations: list[str] = field(default_factory=list, repr=False)


def mirror_grid_values(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Average of grid values with their sagittal mirror image (φ → −φ)."""
    n_phi = values.shape[1]
    return 0.5 * (values + values[:, (-np.arange(n_phi)) % n_phi])


def preferred_curvature(
    h0: NDArray, activity: NDArray, gamma: float, c_ref: float, mode: str
) -> NDArray[np.float64]:
    """C0 on the grid for activity ``a`` ∈ [0, 1] (see the module docstring)."""
    if mode == "paper":
        return (1.0 - activity) * h0 + activity * gamma * c_ref
    return h0 + activity * gamma * c_ref


def combine_events(
    layers: NDArray[np.float64],
    gamma_share: NDArray[np.float64],
    stiffness: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Union map, per-node γ share and per-node λ of several activity maps.

    Parameters
    ----------
    layers : (E, nθ, nφ) float
        Per-event activity in [0, 1].
    gamma_share : (E,) float
        g_e = γ_e / γ_last of each event (1: the step's γ).
    stiffness : (E,) float
        λ_e of each event.

    Returns
    -------
    activity : (nθ, nφ) float
        a = min(Σ a_e, 1) (overlaps saturate as the one-map sum-and-clip did).
    share : (nθ, nφ) float
        Σ w_e g_e / a (1 where a = 0): multiplies C_ref node by node.
    lam_minus_one : (nθ, nφ) float
        Σ w_e (λ_e − 1): the bending scale is ``1 + lam_minus_one``.
    """
    total = layers.sum(axis=0)
    weights = layers / np.maximum(total, 1.0)
    activity = weights.sum(axis=0) if len(layers) > 1 else weights[0]
    share_sum = np.tensordot(gamma_share, weights, axes=1)
    share = np.divide(share_sum, activity, out=np.ones_like(activity), where=activity > 0)
    lam_minus_one = np.tensordot(np.asarray(stiffness) - 1.0, weights, axes=1)
    return activity, share, lam_minus_one


def max_membrane_penetration(shape_coeffs, membrane: VitellineMembrane, level: int) -> float:
    """Largest distance (µm) of the shell outside the membrane, on a fine triangulation."""
    tri = SHShape(shape_coeffs).triangulate(level)
    dist, _ = membrane.signed_distance(tri.verts)
    return float(max(dist.max(), 0.0))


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
        and ``config.stiffness_ratio`` (module docstring).
    activity_on : callable, optional
        ``activity_on(grid) -> (E, nθ', nφ')`` the same maps on another grid (e.g.
        :func:`~spharm_mech.activity.activity_map` with the thresholds found on the solver
        grid): the quadrature check then also recomputes each step's energy on a grid with
        twice the nodes. Without it only the geometry (∮K dA, volume) is re-checked.

    Returns
    -------
    list of StepReport
        One per γ step, each checked; a violation raises :class:`ConstraintViolation`
        after ``on_step`` saw the failing step.
    """
    config = config or SimulationConfig()
    log = log or (lambda line: print(line, file=sys.stderr, flush=True))
    reference = symmetrize(shape) if config.mirror else shape
    ref_coeffs = reference.coeffs
    grid = solver_grid(reference.lmax, config)
    probe = ShellEnergy(ref_coeffs, config.material, grid=grid)
    events = list(events) if events is not None else None
    if np.shape(activity)[-2:] != (grid.n_theta, grid.n_phi) and activity_on is not None:
        activity = activity_on(grid)  # e.g. a refined grid (config.oversampling)
    fields = step_fields(probe, activity, events, config)
    activity, c_ref, h0 = fields.activity, fields.c_ref, fields.reference_mean_curvature
    weights = probe.reference.area_weights
    target_volume = volume(ref_coeffs, grid, probe.orientation, gradient=False)[0]
    log(
        f"simulate: L={reference.lmax}, grid {grid.n_theta}x{grid.n_phi}, mirror={config.mirror}, "
        f"active area {float(np.sum(weights * activity)):.0f} um^2, C_ref={c_ref:.4g} 1/um, "
        f"membrane gap {config.membrane_gap} um"
    )
    t0 = time.perf_counter()
    membrane = VitellineMembrane(reference, config.membrane_gap, level=config.membrane_level)
    log(f"simulate: membrane built in {time.perf_counter() - t0:.1f}s")
    free = FreeCoefficients(ref_coeffs, lmax_fit=config.lmax_fit, mirror=config.mirror)
    start = free.base.copy()
    reports = []
    failures: list[str] = []
    bending_scale, stretch_scale = fields.bending_scale, fields.stretch_scale
    c_ref_grid = fields.c_ref_grid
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
        energy = ShellEnergy(
            ref_coeffs,
            config.material,
            preferred_curvature=preferred_curvature(
                h0, activity, gamma, c_ref_grid, config.curvature_mode
            ),
            bending_scale=bending_scale,
            stretch_scale=stretch_scale,
            grid=grid,
        )
        result = minimise(
            energy,
            free,
            start,
            target_volume=target_volume,
            membrane=membrane,
            self_contact=self_contact,
            membrane_check=lambda c: max_membrane_penetration(c, membrane, config.membrane_level),
            membrane_tolerance=config.membrane_tolerance,
            settings=config.solver,
            label=f"gamma={gamma:g}",
            log=log,
        )
        report = check_step(result, gamma, membrane, config, self_contact, bisection, log)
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


def contact_position(
    points: NDArray[np.float64], reference_points: NDArray[np.float64]
) -> dict[str, float]:
    """Where contact occurred: mean a-p fraction and d-v angle of ``points`` (M, 3).

    Canonical frame: a-p along x (anterior at −x), ventral at −z. ``ap_fraction`` runs
    from 0 (anterior pole) to 1 (posterior) over the extent of ``reference_points``;
    ``dv_angle_deg`` is 0 on the ventral midline and ±180 dorsally.
    """
    x0, x1 = reference_points[:, 0].min(), reference_points[:, 0].max()
    centre = points.mean(axis=0)
    return {
        "ap_fraction": float((centre[0] - x0) / (x1 - x0)),
        "dv_angle_deg": float(np.degrees(np.arctan2(centre[1], -centre[2]))),
        "x": float(centre[0]),
        "y": float(centre[1]),
        "z": float(centre[2]),
        "n_points": int(len(points)),
    }


def check_step(
    result,
    gamma: float,
    membrane: VitellineMembrane,
    config: SimulationConfig,
    self_contact: SelfContact | None,
    bisection: bool,
    log: Callable[[str], None],
) -> StepReport:
    """Check a step's solution on its own terms and report it (volume, membrane, intersection)."""
    penetration = max_membrane_penetration(result.coeffs, membrane, config.membrane_level)
    tri = SHShape(result.coeffs).triangulate(config.intersection_level)
    crossing = self_intersecting_triangles(tri.verts, tri.faces)
    intersecting = len(crossing) > 0
    contact: dict = {}
    if self_contact is not None:
        contact = {
            "pairs": int(self_contact.n_pairs),
            "min_gap": float(self_contact.min_gap) if self_contact.n_pairs else None,
        }
        if self_contact.n_pairs:
            pos = self_contact.last_points
            contact["where"] = contact_position(
                pos[np.unique(self_contact.last_pairs)], self_contact.reference
            )
    if intersecting:
        centroids = tri.verts[tri.faces[np.unique(crossing)]].mean(axis=1)
        contact["intersection"] = contact_position(centroids, tri.verts)
    report = StepReport(
        gamma=float(gamma),
        energy=result.energy,
        volume_error=result.volume_error,
        max_membrane_penetration=penetration,
        self_intersecting=intersecting,
        evaluations=result.evaluations,
        termination=result.termination,
        converged=result.converged,
        wall_time=result.wall_time,
        coeffs=result.coeffs,
        gradient_norm=result.gradient_norm,
        contact=contact,
        bisection=bisection,
    )
    violations = []
    if result.volume_error > config.volume_tolerance:
        violations.append(f"volume error {result.volume_error:.2e} > {config.volume_tolerance}")
    if penetration > config.membrane_tolerance:
        violations.append(
            f"membrane penetration {penetration:.3f} um > {config.membrane_tolerance}"
        )
    if intersecting:
        violations.append("self-intersecting shell")
    if not result.converged:
        violations.append(f"optimiser did not converge ({result.termination})")
    report._violations = violations
    gap = contact.get("min_gap")
    log(
        f"gamma={gamma:g}{' (bisection)' if bisection else ''}: E={result.energy['total']:.6e} "
        f"(strain {result.energy['strain']:.4e}, bending {result.energy['bending']:.4e}), "
        f"|dV|/V={result.volume_error:.1e}, "
        f"membrane {penetration:.4f} um, self-intersecting={intersecting}"
        + (f", self-contact gap {gap:.3f} um" if gap is not None else "")
        + f", {result.evaluations} evals, {result.termination}, "
        f"|grad|={result.gradient_norm:.2e}, {result.wall_time:.1f}s"
    )
    return report


def solver_grid(lmax: int, config: SimulationConfig) -> SHGrid:
    """The quadrature grid of a simulation: the default one unless ``config.oversampling``."""
    if config.oversampling is None:
        return default_grid(lmax)
    return SHGrid(lmax, oversampling=float(config.oversampling))


@dataclass
class StepFields:
    """Per-node fields of a simulation on one grid (see :func:`step_fields`)."""

    activity: NDArray[np.float64]
    layers: NDArray[np.float64]
    c_ref: float
    c_ref_grid: NDArray[np.float64]
    reference_mean_curvature: NDArray[np.float64]
    bending_scale: NDArray[np.float64]
    stretch_scale: NDArray[np.float64]
    #: (E,) γ_e / γ_last and λ_e of each event
    event_gamma_share: NDArray[np.float64]
    event_stiffness_ratio: NDArray[np.float64]


def step_fields(
    probe: ShellEnergy,
    activity: NDArray[np.float64],
    events: Sequence | None,
    config: SimulationConfig,
    *,
    c_ref: float | None = None,
) -> StepFields:
    """Activity, C_ref per node and stiffness scales on ``probe``'s grid.

    Parameters
    ----------
    probe : ShellEnergy
        Energy of the reference on the grid (its mean curvature and area weights are used).
    activity : (nθ, nφ) or (E, nθ, nφ) float
        One map or one map per event, on ``probe.grid``.
    events : sequence or None
        Objects with ``gamma`` / ``stiffness_ratio`` (None: the step's γ and the config's λ).
    c_ref : float, optional
        Use this reference curvature (e.g. the solver grid's, on a check grid) instead of
        ``config.reference_curvature`` or the active region's mean curvature.
    """
    grid = probe.grid
    layers = np.clip(np.asarray(activity, dtype=float), 0.0, 1.0)
    layers = layers[None] if layers.ndim == 2 else layers
    if layers.shape[1:] != (grid.n_theta, grid.n_phi):
        raise ValueError(
            f"activity must be on the {grid.n_theta}x{grid.n_phi} grid, got {layers.shape}"
        )
    events = list(events) if events is not None else [None] * len(layers)
    if len(events) != len(layers):
        raise ValueError(f"{len(layers)} activity maps but {len(events)} events")
    if config.mirror:
        layers = np.stack([mirror_grid_values(layer) for layer in layers])
    gamma_last = float(config.gamma_steps[-1])
    gamma_share = np.array(
        [1.0 if getattr(e, "gamma", None) is None else float(e.gamma) / gamma_last for e in events]
    )
    stiffness = np.array(
        [
            config.stiffness_ratio
            if getattr(e, "stiffness_ratio", None) is None
            else float(e.stiffness_ratio)
            for e in events
        ]
    )
    union, gamma_node_share, lam_minus_one = combine_events(layers, gamma_share, stiffness)
    h0 = probe.reference.mean_curvature
    weights = probe.reference.area_weights
    if c_ref is None and config.reference_curvature is None:
        active_area = float(np.sum(weights * union))
        c_ref = -float(np.sum(weights * union * h0)) / max(active_area, 1e-300)
    elif c_ref is None:
        c_ref = float(config.reference_curvature)
    bending_scale = 1.0 + lam_minus_one
    stretch_scale = 1.0 + union * (config.stretch_ratio - 1.0)
    if config.legacy_stiffness:
        # the original: passive bending modulus μ (not k_b), term 16× Eq. 4, and λ on both
        legacy_factor = 16.0 * config.material.shear_modulus / config.material.bending_modulus
        bending_scale = bending_scale * legacy_factor
        stretch_scale = 1.0 + lam_minus_one
    # per-event γ: each event's target curvature γ g_e C_ref, averaged where maps overlap
    c_ref_grid = c_ref * gamma_node_share if np.any(gamma_share != 1.0) else np.full_like(h0, c_ref)
    return StepFields(
        union,
        layers,
        float(c_ref),
        c_ref_grid,
        h0,
        bending_scale,
        stretch_scale,
        gamma_share,
        stiffness,
    )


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

    def __init__(self, probe, reference, activity_on, events, config, fields) -> None:
        self.config = config
        self.grid = probe.grid
        self.fine_grid = SHGrid(probe.lmax, oversampling=probe.grid.oversampling * self.REFINEMENT)
        self.orientation = probe.orientation
        self.fine_energy = None
        self.fields = None
        if activity_on is not None:
            fine_probe = ShellEnergy(reference.coeffs, config.material, grid=self.fine_grid)
            layers = np.asarray(activity_on(self.fine_grid), dtype=float)
            self.fields = step_fields(fine_probe, layers, events, config, c_ref=fields.c_ref)
            self.fine_probe = fine_probe

    def __call__(self, report: StepReport, energy: ShellEnergy, log) -> dict:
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
            c0 = preferred_curvature(
                f.reference_mean_curvature,
                f.activity,
                report.gamma,
                f.c_ref_grid,
                config.curvature_mode,
            )
            check = ShellEnergy(
                self.fine_probe.reference_coeffs,
                config.material,
                preferred_curvature=c0,
                bending_scale=f.bending_scale,
                stretch_scale=f.stretch_scale,
                grid=self.fine_grid,
            )(report.coeffs, gradient=False).total
            total = report.energy["total"]
            rel = abs(check - total) / max(abs(total), 1e-300)
            out["energy_check"] = float(check)
            out["energy_relative_difference"] = float(rel)
            if rel > config.quadrature_tolerance:
                problems.append(
                    f"energy on the check grid differs by {rel:.1e} (> "
                    f"{config.quadrature_tolerance:g})"
                )
        out["ok"] = not problems
        if problems:
            advice = (
                f"refine the quadrature: simulation key oversampling (now "
                f"{self.grid.oversampling:g}; the check grid is "
                f"{self.grid.oversampling * self.REFINEMENT:.3g})"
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
