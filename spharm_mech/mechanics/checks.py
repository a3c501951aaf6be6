"""The checks of one γ step on its own terms, and what a step reports.

:func:`check_step` turns a solve's :class:`~spharm_mech.mechanics.finishing.StepResult`
into a :class:`StepReport`: the volume error, the membrane penetration on a fine
triangulation (:func:`max_membrane_penetration`), the exact self-intersection test, the
self-contact pairs and where contact or intersection occurred (:func:`contact_position`),
and the violations that fail the step (docs/architecture.md, "Mechanics").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np
from numpy.typing import NDArray

from spharm_mech.mechanics.constraints import VitellineMembrane, self_intersecting_triangles
from spharm_mech.mechanics.contact import SelfContact
from spharm_mech.mechanics.finishing import StepResult
from spharm_mech.mechanics.settings import SimulationConfig
from spharm_mech.surface.shape import SHShape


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
    #: the quadrature check on a grid with twice the nodes (see
    #: :class:`~spharm_mech.mechanics.quadrature_check.QuadratureCheck`)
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


def max_membrane_penetration(
    shape_coeffs: NDArray[np.float64], membrane: VitellineMembrane, level: int
) -> float:
    """Largest distance (µm) of the shell ``shape_coeffs`` (ncoef, 3) outside the membrane,
    on its triangulation at subdivision ``level`` (0 when it is inside everywhere)."""
    tri = SHShape(shape_coeffs).triangulate(level)
    dist, _ = membrane.signed_distance(tri.verts)
    return float(max(dist.max(), 0.0))


class PenetrationCheck:
    """:func:`max_membrane_penetration` of one membrane and level, remembering its last answer.

    The solver's last membrane check (``minimise(membrane_check=...)``) and the step's
    report (:func:`check_step`) ask about the same final shell; measured on the VFI run,
    the coefficients are identical, so the second ask (0.3 s at level 6) returns the
    first's value. A pure function of the coefficients: any other shell is recomputed.
    """

    def __init__(self, membrane: VitellineMembrane, level: int) -> None:
        self.membrane, self.level = membrane, int(level)
        self._last: tuple[NDArray[np.float64], float] | None = None

    def __call__(self, shape_coeffs: NDArray[np.float64]) -> float:
        """Largest distance (µm) of the shell ``shape_coeffs`` (ncoef, 3) outside the membrane."""
        if self._last is not None and np.array_equal(self._last[0], shape_coeffs):
            return self._last[1]
        value = max_membrane_penetration(shape_coeffs, self.membrane, self.level)
        self._last = (np.array(shape_coeffs, dtype=float, copy=True), value)
        return value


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
    result: StepResult,
    gamma: float,
    membrane: VitellineMembrane,
    config: SimulationConfig,
    self_contact: SelfContact | None,
    bisection: bool,
    log: Callable[[str], None],
    penetration: Callable[[NDArray[np.float64]], float] | None = None,
) -> StepReport:
    """Check a step's solution on its own terms and report it (volume, membrane, intersection).

    Parameters
    ----------
    result : StepResult
        The solve of the step.
    gamma : float
        The step's γ.
    membrane : VitellineMembrane
    config : SimulationConfig
        Tolerances and triangulation levels of the checks.
    self_contact : SelfContact, optional
        Its pairs at the solution (the last evaluation) are reported.
    bisection : bool
        The step belongs to the γ bisection after a self-intersecting step.
    log : callable
        Receives the step's one-line summary.
    penetration : callable, optional
        ``penetration(coeffs) -> µm`` (a :class:`PenetrationCheck`, shared with the
        solver); default :func:`max_membrane_penetration` at ``config.membrane_level``.

    Returns
    -------
    StepReport
        With its ``violations`` (empty when every check holds).
    """
    if penetration is None:
        penetration = PenetrationCheck(membrane, config.membrane_level)
    penetration = penetration(result.coeffs)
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
