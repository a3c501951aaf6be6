"""Parameters of every stage, one dataclass per workflow config block: the source of defaults.

The analysis blocks live with the analysis (:mod:`spharm_mech.analysis.config`), the
reconstruction's in :mod:`spharm_mech.fit.config`, the synthetic embryo's in
:mod:`spharm_mech.synthetic.config`, the mechanics' in :mod:`spharm_mech.mechanics`; this
module adds the remaining stages' and names the
dataclass of each block (:data:`CONFIG_BLOCKS`). Both faces build their parameters
here: the command line takes its options' defaults from the dataclasses, the workflow
scripts build them from the keys a rule passes (:func:`config_from`), and
``tests/test_defaults_once.py`` checks the schema's defaults against them.

Import-light on purpose (no numpy): the command-line parser reads it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

from spharm_mech.analysis.config import (
    CompareConfig,
    ObservationsConfig,
    PredictConfig,
    SymmetryConfig,
)
from spharm_mech.errors import InputError
from spharm_mech.fit.config import ReconstructConfig
from spharm_mech.synthetic.config import SyntheticConfig


@dataclass(frozen=True)
class PlotConfig:
    """The ``plot`` block: PNG maps and 3D views (also the scenario figures and viewer).

    Attributes
    ----------
    fields : tuple of str
        Fields drawn for each sample (gene fields where the sample has them).
    level : int
        Icosphere level of the 3D views and of the viewer's mesh (4: 2,562 vertices).
    """

    fields: tuple[str, ...] = ("mean_curvature", "sna")
    level: int = 4


@dataclass(frozen=True)
class ExportConfig:
    """The ``export`` block: ParaView meshes of shapes and steps.

    Attributes
    ----------
    level : int
        Icosphere level (5: 20,480 triangles).
    """

    level: int = 5


@dataclass(frozen=True)
class MeasureConfig:
    """Quadrature of ``measure`` (no workflow block: the workflow uses these defaults).

    ``None`` keeps the default of
    :func:`~spharm_mech.surface.geometry.converged_measures`, which states it once.

    Attributes
    ----------
    oversampling : float or None
        Quadrature nodes per (Lmax+1) in θ of the first grid.
    tolerance : float or None
        Relative change between successive grids at which the measures count as converged.
    max_theta : int or None
        Largest θ node count tried.
    fixed_grid : bool
        Measure on one grid only (no refinement).
    """

    oversampling: float | None = None
    tolerance: float | None = None
    max_theta: int | None = None
    fixed_grid: bool = False


#: The dataclass of each block of the workflow config that holds stage parameters
#: (``simulation`` is :func:`spharm_mech.mechanics.config.simulation_from_dict`'s).
CONFIG_BLOCKS: dict[str, type] = {
    "synthetic": SyntheticConfig,
    "reconstruct": ReconstructConfig,
    "plot": PlotConfig,
    "export": ExportConfig,
    "analysis": PredictConfig,
    "observations": ObservationsConfig,
    "compare": CompareConfig,
    "symmetry": SymmetryConfig,
}

C = TypeVar("C")


def config_from(cls: type[C], data: Mapping[str, Any] | None, where: str = "params") -> C:
    """A stage's dataclass from the keys given; the others keep its defaults.

    Parameters
    ----------
    cls : dataclass type
        E.g. :class:`~spharm_mech.analysis.config.PredictConfig`.
    data : mapping or None
        Keys given (a rule's ``params`` block, or the command line's options).
    where : str
        Named in the error (the file or block the keys came from).

    Raises
    ------
    InputError
        On an unknown key (the known ones are listed) or a value the dataclass refuses.
    """
    data = dict(data or {})
    known = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise InputError(f"{where}: unknown keys {unknown}; known keys {known}")
    if "fields" in data and isinstance(data["fields"], list):
        data["fields"] = tuple(data["fields"])  # frozen dataclasses hold tuples
    try:
        return cls(**data)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{where}: {exc}") from None


def given(config: object) -> dict[str, Any]:
    """The dataclass's fields as keyword arguments (``dataclasses.asdict``, shallow)."""
    return {f.name: getattr(config, f.name) for f in dataclasses.fields(config)}


__all__ = [
    "CONFIG_BLOCKS",
    "CompareConfig",
    "ExportConfig",
    "MeasureConfig",
    "ObservationsConfig",
    "PlotConfig",
    "PredictConfig",
    "ReconstructConfig",
    "SymmetryConfig",
    "SyntheticConfig",
    "config_from",
    "given",
]
