"""What each γ step minimises, node by node: activity, preferred curvature C0 and stiffness.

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

Outside the map C0 = H0 (plasticity of the passive tissue).

**Activity edge.** A node on the edge of a thresholded map carries the covered fraction
of its quadrature cell (``activity.maps``, ``edge="cell"``), i.e. it stands for passive
tissue (fraction 1 − a, stiffness 1, C0 = H0) and active tissue (fractions w_e, λ_e,
C0_e) side by side. ``activity_edge="mixture"`` (default) integrates that exactly for a
node of one H: ``Σ_p f_p k_p (H − C0_p)² = k̄ [(H − C̄0)² + t]`` with k̄ = Σ f_p k_p
(the bending scale below), C̄0 = Σ f_p k_p C0_p / k̄ and
t = Σ f_p k_p C0_p² / k̄ − C̄0² ≥ 0 (:func:`step_bending_target`).
``activity_edge="linear"`` interpolates C0 as written above and drops t: that rule
treats the edge as tissue of an intermediate C0, and its energy converges only slowly
with the grid (docs/validation/README.md, "Quadrature"). For a continuous map (a
"gradient" event, a level rather than a covered fraction) the linear rule is the model. The bending
stiffness is ``k_b (1 + a (λ − 1))`` with λ the stiffness ratio; the in-plane
moduli are scaled by ``1 + a (λ_s − 1)`` (λ_s = 1 by default). Passive tissue
uses the shell's own k_b — not μ as the original did (docs/architecture.md,
"Defects of the original").

``legacy_stiffness=True`` reproduces the original code's stiffness handling
for comparison (clearly not the corrected model): bending modulus μ instead of
k_b for passive tissue, a bending term 16× Eq. 4 (``k (2H − 2C0)²``), and the
active region scaling in-plane *and* bending stiffness by the same λ.

:func:`solver_inputs` prepares all of it from a shape and its activity, once per
simulation; :func:`~spharm_mech.mechanics.simulate.simulate` and
:func:`~spharm_mech.mechanics.problem.build_problem` both use it, so a run's
``solver_grid.npz`` holds exactly what its solver used.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from spharm_mech.mechanics.energy import ShellEnergy, volume
from spharm_mech.mechanics.material import Material
from spharm_mech.mechanics.settings import SimulationConfig
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.align import symmetrize
from spharm_mech.surface.shape import SHShape, default_grid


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


def solver_grid(lmax: int, config: SimulationConfig) -> SHGrid:
    """The quadrature grid of a simulation: the default one unless ``config.oversampling``."""
    if config.oversampling is None:
        return default_grid(lmax)
    return SHGrid(lmax, oversampling=float(config.oversampling))


@dataclass(frozen=True)
class StepFields:
    """Per-node fields of a simulation on one grid (see :func:`step_fields`).

    Attributes
    ----------
    activity : (nθ, nφ) float
        Activity in [0, 1] as used: the union of the events' maps (clipped,
        mirror-averaged when the config's ``mirror``).
    layers : (E, nθ, nφ) float
        Each event's map as used (clipped, mirror-averaged).
    c_ref : float
        Reference curvature (1/µm) before the events' γ shares.
    c_ref_grid : (nθ, nφ) float
        C_ref per node: ``c_ref`` times each node's share of the step's γ (equal to
        ``c_ref`` everywhere unless events set their own γ).
    reference_mean_curvature : (nθ, nφ) float
        H0 of the reference (1/µm).
    bending_scale, stretch_scale : (nθ, nφ) float
        Multipliers of k_b and of (μ, K).
    event_gamma_share, event_stiffness_ratio : (E,) float
        Each event's γ_e / γ_last (1: the step's γ) and λ_e.
    activity_edge : {"mixture", "linear"}
        How a fractional node combines the tissue it covers (module docstring).
    """

    activity: NDArray[np.float64]
    layers: NDArray[np.float64]
    c_ref: float
    c_ref_grid: NDArray[np.float64]
    reference_mean_curvature: NDArray[np.float64]
    bending_scale: NDArray[np.float64]
    stretch_scale: NDArray[np.float64]
    event_gamma_share: NDArray[np.float64]
    event_stiffness_ratio: NDArray[np.float64]
    activity_edge: str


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
        config.activity_edge,
    )


def step_bending_target(
    fields: StepFields, gamma: float, curvature_mode: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """C0 and the curvature spread t of the step at ``gamma`` (module docstring).

    Parameters
    ----------
    fields : StepFields
    gamma : float
    curvature_mode : {"paper", "additive"}

    Returns
    -------
    c0 : (nθ, nφ) float
        The preferred curvature (1/µm): :func:`preferred_curvature` under the linear
        rule, the stiffness-weighted mean of the covered tissue's C0 under the mixture.
    spread : (nθ, nφ) float
        t (1/µm²) of the bending density ``k̄/4 [(H − C0)² + t]`` (zero: linear rule).
    """
    h0 = fields.reference_mean_curvature
    if fields.activity_edge == "linear":
        c0 = preferred_curvature(h0, fields.activity, gamma, fields.c_ref_grid, curvature_mode)
        return c0, np.zeros_like(h0)
    layers = fields.layers
    weights = layers / np.maximum(layers.sum(axis=0), 1.0)  # as combine_events
    passive = 1.0 - weights.sum(axis=0)
    # each event's tissue: C0_e = γ g_e C_ref (paper) or H0 + γ g_e C_ref (additive)
    targets = gamma * fields.c_ref * fields.event_gamma_share[:, None, None]
    targets = targets + (h0 if curvature_mode == "additive" else 0.0)
    stiff = weights * fields.event_stiffness_ratio[:, None, None]  # f_e k_e (passive k = 1)
    k_mean = passive + stiff.sum(axis=0)
    first = passive * h0 + np.sum(stiff * targets, axis=0)
    second = passive * h0 * h0 + np.sum(stiff * targets * targets, axis=0)
    c0 = first / k_mean
    # t is a variance: ≥ 0 up to rounding, exactly 0 away from the edge
    spread = np.maximum(second / k_mean - c0 * c0, 0.0)
    return c0, spread


def step_energy(
    fields: StepFields,
    reference_coeffs: NDArray[np.float64],
    material: Material,
    grid: SHGrid,
    target: tuple[NDArray[np.float64], NDArray[np.float64]],
    *,
    mirror: bool = False,
) -> ShellEnergy:
    """The shell energy a step minimises: ``fields``' stiffness scales and the bending
    target ``(c0, spread)`` (each (nθ, nφ), :func:`step_bending_target`), on ``grid``.

    Parameters
    ----------
    fields : StepFields
        On ``grid``.
    reference_coeffs : (ncoef, 3) float
        The undeformed shape (µm).
    material : Material
    grid : SHGrid
    target : ((nθ, nφ) float, (nθ, nφ) float)
        C0 (1/µm) and the curvature spread t (1/µm²).
    mirror : bool
        The shell is mirror-symmetric (the config's ``mirror``): evaluate on the half grid
        (:class:`~spharm_mech.mechanics.energy.ShellEnergy`'s ``mirror``).
    """
    c0, spread = target
    return ShellEnergy(
        reference_coeffs,
        material,
        preferred_curvature=c0,
        bending_scale=fields.bending_scale,
        stretch_scale=fields.stretch_scale,
        curvature_spread=spread,
        grid=grid,
        mirror=mirror,
    )


@dataclass(frozen=True)
class SolverInputs:
    """What a simulation solves on (see :func:`solver_inputs`).

    Attributes
    ----------
    reference : SHShape
        Undeformed shape the steps deform (the sagittal mirror projection when the
        config's ``mirror``), µm.
    grid : SHGrid
        The solver's quadrature grid (:func:`solver_grid`).
    probe : ShellEnergy
        Energy of the reference on ``grid`` (its geometry: H0, area weights, orientation).
    fields : StepFields
    target_volume : float
        Enclosed volume of the reference (µm³), held fixed.
    """

    reference: SHShape
    grid: SHGrid
    probe: ShellEnergy
    fields: StepFields
    target_volume: float


def solver_inputs(
    shape: SHShape,
    activity: NDArray[np.float64],
    config: SimulationConfig,
    events: Sequence | None = None,
    *,
    activity_on: Callable[[SHGrid], NDArray[np.float64]] | None = None,
) -> SolverInputs:
    """Reference, grid and per-node fields of a simulation of ``shape``.

    Parameters
    ----------
    shape : SHShape
        Undeformed shape in the canonical frame (µm).
    activity : (nθ, nφ) or (E, nθ, nφ) float
        One map or one map per event on the solver grid, or on another grid when
        ``activity_on`` can rebuild them on the solver grid.
    config : SimulationConfig
    events : sequence, optional
        Objects with ``gamma`` / ``stiffness_ratio`` (None: the step's γ and the config's λ).
    activity_on : callable, optional
        ``activity_on(grid) -> (E, nθ, nφ)`` the maps on another grid; used when
        ``activity`` is not on the solver grid (e.g. ``config.oversampling``).
    """
    reference = symmetrize(shape) if config.mirror else shape
    grid = solver_grid(reference.lmax, config)
    probe = ShellEnergy(reference.coeffs, config.material, grid=grid)
    if np.shape(activity)[-2:] != (grid.n_theta, grid.n_phi) and activity_on is not None:
        activity = activity_on(grid)  # e.g. a refined grid (config.oversampling)
    fields = step_fields(probe, activity, events, config)
    target_volume = volume(reference.coeffs, grid, probe.orientation, gradient=False)[0]
    return SolverInputs(reference, grid, probe, fields, target_volume)
