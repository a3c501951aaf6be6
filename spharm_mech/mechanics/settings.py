"""Parameters of a simulation and of each of its solves, with their defaults (the paper's).

:class:`SimulationConfig` (γ steps, the model's choices, the checks of each step) holds a
:class:`SolverSettings` (algorithm and stopping rules of one constrained minimisation).
Both are the one place of these defaults: the workflow schema, ``config/simulation.yaml``
and the CLI are checked against them (docs/architecture.md, "Conventions");
:mod:`spharm_mech.mechanics.config` builds them from plain data.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from spharm_mech.mechanics.material import Material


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
class SimulationConfig:
    """Parameters of a simulation (defaults: the paper's)."""

    material: Material = field(default_factory=Material)
    gamma_steps: tuple[float, ...] = (2.0, 20.0)
    curvature_mode: str = "paper"
    #: how an edge node of a thresholded map combines the tissue it covers:
    #: "mixture" (exact for the covered fraction) or "linear" (C0 interpolated), see
    #: mechanics.step_fields
    activity_edge: str = "mixture"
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
        if self.activity_edge not in ("mixture", "linear"):
            raise ValueError(
                f"activity_edge must be 'mixture' or 'linear', got {self.activity_edge!r}"
            )
        if not self.gamma_steps:
            raise ValueError("gamma_steps must not be empty")
