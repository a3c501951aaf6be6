"""The undeformed shape a simulated step really started from.

With mirror symmetry on (``SimulationConfig.mirror``, the default),
:func:`spharm_mech.mechanics.simulate.simulate` replaces the undeformed shape by
its sagittal mirror projection (:func:`~spharm_mech.surface.align.symmetrize`)
before solving, and every γ step is a deformation of *that* shape. Displacements
(flow, strain, indicators, comparisons) must therefore be taken from the
projection, not from the shape file a user hands in (a scenario's
``activity.shp3`` is the unprojected outline with its activity maps): otherwise
the mirror-asymmetric part of the outline shows up as spurious displacement.

:func:`simulation_reference` decides, in this order:

1. ``mirror`` given by the caller (e.g. the scenario's config);
2. the step's sidecar: the simulate stage records
   ``{"simulation": {"mirror": true|false}}`` in every step shape's metadata;
3. for step files written before that: inferred — a mirrored simulation keeps the
   mirror-odd coefficients of the shape at exactly zero, so a step that is
   mirror-symmetric to rounding from a reference that is not was mirrored.

Projecting a shape that is already symmetric changes nothing, so applying the
projection when in doubt is harmless.

Every consumer of a step's displacement goes through here: the analysis stages
(:func:`read_simulation_pair`) and the workflow's viewer, mesh export and scenario
figures (:func:`read_simulation_pair`, :func:`steps_reference`).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Sequence

import numpy as np

from spharm_mech.surface.align import mirror_mask, symmetrize
from spharm_mech.surface.shape import SHShape

#: Relative size (to the largest coefficient) below which mirror-odd coefficients count as zero.
SYMMETRY_RTOL = 1e-9


class ReferenceWarning(UserWarning):
    """The mirror setting given disagrees with what the step's files say."""


def mirror_asymmetry(shape: SHShape) -> float:
    """Largest |mirror-odd coordinate coefficient| relative to the largest coefficient."""
    coeffs = shape.coeffs
    scale = float(np.abs(coeffs).max())
    if scale == 0:
        return 0.0
    return float(np.abs(coeffs[~mirror_mask(shape.lmax)]).max(initial=0.0) / scale)


def is_mirror_symmetric(shape: SHShape, rtol: float = SYMMETRY_RTOL) -> bool:
    """True if the shape equals its sagittal mirror image (y → −y) to ``rtol``."""
    return mirror_asymmetry(shape) <= rtol


def simulation_mirror(deformed: SHShape) -> bool | None:
    """The mirror setting recorded in a simulated step's metadata (None if absent)."""
    sim = deformed.metadata.get("simulation")
    if isinstance(sim, dict) and isinstance(sim.get("mirror"), bool):
        return sim["mirror"]
    return None


def simulation_reference(
    reference: SHShape, deformed: SHShape, mirror: bool | None = None
) -> tuple[SHShape, dict]:
    """The undeformed shape the simulation of ``deformed`` started from.

    Parameters
    ----------
    reference : SHShape
        The undeformed shape as given (e.g. a scenario's ``activity.shp3``).
    deformed : SHShape
        A simulated step (as read from its ``shape.shp3`` with sidecar).
    mirror : bool, optional
        Whether the simulation imposed mirror symmetry; default: from the step's
        metadata, else inferred (see the module docstring).

    Returns
    -------
    reference : SHShape
        ``symmetrize(reference)`` (fields included) if the simulation was mirrored,
        else ``reference`` itself.
    info : dict
        ``reference_mirrored`` (bool: the projection is used), ``mirror`` (the
        simulation's setting; None when unknown and irrelevant) and ``mirror_source``
        (``"given"``, ``"sidecar"``, ``"inferred"``).
    """
    recorded = simulation_mirror(deformed)
    if mirror is not None:
        source = "given"
        if recorded is not None and recorded != mirror:
            warnings.warn(
                f"mirror={mirror} given, but the step's sidecar says the simulation ran with "
                f"mirror={recorded}; using mirror={mirror}",
                ReferenceWarning,
                stacklevel=2,
            )
    elif recorded is not None:
        mirror, source = recorded, "sidecar"
    else:
        source = "inferred"
        if is_mirror_symmetric(reference):  # nothing to project: the setting does not matter
            return reference, {"reference_mirrored": False, "mirror": None, "mirror_source": source}
        mirror = is_mirror_symmetric(deformed)
    info = {"reference_mirrored": bool(mirror), "mirror": mirror, "mirror_source": source}
    return (symmetrize(reference) if mirror else reference), info


def _log_reference(reference_path, info: dict, log: Callable[[str], None] | None) -> None:
    if log is not None and info["reference_mirrored"]:
        log(
            f"reference: the sagittal mirror projection of {reference_path} (the simulation "
            f"imposed mirror symmetry; {info['mirror_source']})"
        )


def read_simulation_pair(
    reference_path: str | os.PathLike,
    deformed_path: str | os.PathLike,
    mirror: bool | None = None,
    log: Callable[[str], None] | None = None,
) -> tuple[SHShape, SHShape, dict]:
    """Read a step and the undeformed shape its simulation started from.

    :func:`simulation_reference` on the two files; ``log`` is told when the mirror
    projection is used. Returns ``(reference, deformed, info)``, ``info`` with
    ``reference`` (the given path) added.
    """
    from spharm_mech.io.shp3 import read_shp3

    reference, deformed = read_shp3(reference_path), read_shp3(deformed_path)
    reference, info = simulation_reference(reference, deformed, mirror)
    _log_reference(reference_path, info, log)
    return reference, deformed, {"reference": str(reference_path), **info}


def steps_reference(
    reference: SHShape,
    steps: Sequence[SHShape],
    mirror: bool | None = None,
    reference_path: str | os.PathLike = "the reference",
    log: Callable[[str], None] | None = None,
) -> tuple[SHShape, dict]:
    """:func:`simulation_reference` for the steps of one run (they share one start).

    Decided from the first step; without steps, ``mirror`` alone decides (None: the
    reference as given).
    """
    if steps:
        reference, info = simulation_reference(reference, steps[0], mirror)
    else:
        info = {"reference_mirrored": bool(mirror), "mirror": mirror, "mirror_source": "given"}
        if mirror:
            reference = symmetrize(reference)
    _log_reference(reference_path, info, log)
    return reference, {"reference": str(reference_path), **info}


__all__ = [
    "ReferenceWarning",
    "SYMMETRY_RTOL",
    "is_mirror_symmetric",
    "mirror_asymmetry",
    "read_simulation_pair",
    "simulation_mirror",
    "simulation_reference",
    "steps_reference",
]
