"""Parameters of the from-points / from-mesh chains: the single source of defaults.

Import-light on purpose (no numpy/scipy): the command-line parser reads its
defaults from here.
"""

from __future__ import annotations

from dataclasses import dataclass

from spharm_mech.errors import InputError

#: Default Tikhonov weight λ on the L(L+1)-weighted coefficients (see :mod:`.lsq`).
DEFAULT_SMOOTHING = 1e-8
#: Default k of the Gaussian k-nearest-neighbour field transfer (see :mod:`.fields`).
DEFAULT_NEIGHBOURS = 8

#: Genes tried, in order, to orient the d-v axis (ventral at −z) and the a-p axis (anterior −x).
VENTRAL_GENES = ("sna", "twi")
ANTERIOR_GENES = ("Dfd",)


@dataclass(frozen=True)
class ReconstructConfig:
    """Parameters of ``from-points`` / ``from-mesh`` (the single source of defaults).

    Attributes
    ----------
    lmax : int
        SH degree of the fit.
    smoothing : float
        Tikhonov weight λ on ``[L(L+1)]² c²`` (dimensionless, see :mod:`.lsq`).
    surface_method : {"rbf", "poisson"}
        Surfacing method (:func:`spharm_mech.reconstruct.reconstruct_surface`).
    target_triangles : int or None
        Triangles of the surfaced mesh (and of the parameterised mesh).
    spacing : float or None
        Surfacing grid step, µm (None: bounding box / 200).
    area_iterations, conformal_weight
        Area relaxation of :func:`spharm_mech.parameterize.parameterize_sphere`.
    field_neighbours : int
        k of the Gaussian k-NN transfer of point values to vertices.
    field_sigma : float or None
        Its Gaussian width, µm (None: median nucleus spacing).
    ventral_field, anterior_field : str, "auto" or None
        Fields orienting the canonical pose; "auto" picks the first of
        :data:`VENTRAL_GENES` / :data:`ANTERIOR_GENES` present, None uses the
        shape-only rule.
    align : bool
        Put the fitted shape in the canonical pose.
    max_hole_edges : int or None
        ``from-mesh`` refuses to close a boundary loop longer than this.
    min_points : int
        Fewest points accepted by the readers.
    """

    lmax: int = 36
    smoothing: float = DEFAULT_SMOOTHING
    surface_method: str = "rbf"
    target_triangles: int | None = 20000
    spacing: float | None = None
    area_iterations: int = 300
    conformal_weight: float = 0.02
    field_neighbours: int = DEFAULT_NEIGHBOURS
    field_sigma: float | None = None
    ventral_field: str | None = "auto"
    anterior_field: str | None = "auto"
    align: bool = True
    max_hole_edges: int | None = 200
    min_points: int = 100

    def __post_init__(self) -> None:
        if self.lmax < 1:
            raise InputError(f"lmax must be >= 1, got {self.lmax}")
        if not self.smoothing >= 0:
            raise InputError(f"smoothing must be >= 0, got {self.smoothing}")
        if self.field_neighbours < 1:
            raise InputError(f"field_neighbours must be >= 1, got {self.field_neighbours}")


__all__ = [
    "ANTERIOR_GENES",
    "DEFAULT_NEIGHBOURS",
    "DEFAULT_SMOOTHING",
    "VENTRAL_GENES",
    "ReconstructConfig",
]
