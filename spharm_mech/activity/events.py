"""Activity events: what one morphogenetic event's map is built from (kinds, genes, defaults).

See :mod:`spharm_mech.activity.maps` for how a map is built from an event.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np

from spharm_mech.errors import InputError

KINDS = ("mesoderm", "dorsal_band", "gradient", "expression")

#: Default cell spacing (µm) for converting a band width in cells to µm: the
#: hexagonal-packing centre-to-centre distance ``sqrt(2A / (√3 N))`` of the
#: BDTNP blastoderm (A = 0.1492 mm² through cell centres, N ≈ 6,078 nuclei)
#: ≈ 5.3 µm, i.e. about one apical cell diameter. (The median nearest-
#: neighbour distance of the same nuclei, 4.1 µm, underestimates the spacing
#: because positional noise makes the *nearest* neighbour closer than the mean.)
DEFAULT_NUCLEAR_SPACING = 5.3

#: Default active-area fraction per thresholded kind.
DEFAULT_TARGET_FRACTION = {"mesoderm": 0.16, "expression": 0.05}

#: Default genes (gene → exponent) per kind.
DEFAULT_GENES = {
    "mesoderm": {"sna": 1.0, "twi": 1.0},
    "dorsal_band": {"dl": 1.0},
    "gradient": {"dl": 1.0},
    "expression": {"Dfd": 1.0},
}


def hexagonal_spacing(area: float, n_cells: int) -> float:
    """Centre-to-centre spacing (µm) of ``n_cells`` hexagonally packed over ``area`` (µm²)."""
    return float(np.sqrt(2.0 * area / (np.sqrt(3.0) * n_cells)))

@dataclass(frozen=True)
class ActivityEvent:
    """One named morphogenetic event and how its activity map is built.

    Parameters
    ----------
    name : str
        Event name; the map is stored as field ``activity_<name>``.
    kind : {"mesoderm", "dorsal_band", "gradient", "expression"}
        See :mod:`spharm_mech.activity.maps`.
    genes : mapping of str to float, optional
        Gene → exponent (α, β, ...). Names may be aliases (``"sna"`` finds
        ``"sna__6"``, ``"dl"`` finds ``"dorsal"``). Default per kind
        (:data:`DEFAULT_GENES`); ``"expression"`` needs exactly one gene.
    hkb_decay : float
        γ_h of the repressor factor ``exp(−γ_h Ī_hkb)``; 0 switches it off.
    repressor : str or None
        Gene of the decay factor (default ``"hkb"``); None switches it off.
    target_fraction : float, optional
        Active area / total area for ``"mesoderm"`` and ``"expression"``
        (default :data:`DEFAULT_TARGET_FRACTION`); for ``"dorsal_band"`` it
        overrides ``band_cells`` when given.
    band_cells : float
        Band width in cells for ``"dorsal_band"``.
    nuclear_spacing : float
        Cell spacing (µm) used to turn ``band_cells`` into µm.
    gamma : float, optional
        This event's γ at the *last* γ step (the paper's "γ = 20 for VFI and
        10 for the cephalic furrow"); earlier steps scale it like the steps'
        γ (γ_e,i = gamma · γ_i / γ_last). None (default): the step's γ.
        Read by the mechanics (:func:`spharm_mech.mechanics.simulate.simulate`).
    stiffness_ratio : float, optional
        This event's active/passive bending-stiffness ratio λ; None (default):
        the simulation's ``stiffness_ratio``. Read by the mechanics.
    percentiles : (float, float)
        Area-weighted percentiles mapped to 0 and 1 when normalising genes;
        (0, 100) is plain min–max.
    rescale : bool
        ``"gradient"`` only: min–max rescale the signal to [0, 1].
    edge : {"cell", "sharp"}
        Thresholded kinds: ``"sharp"`` gives a pure 0/1 map on the grid nodes;
        ``"cell"`` (default) gives each node the fraction of its quadrature
        cell above ε (linear interpolation of the signal across the cell), so
        only boundary nodes are fractional. The cell map's area converges at
        second order with the grid; a 0/1 node map has an O(grid step) error
        along the boundary (~1 % at the default grid), so ε and the forcing
        would depend on the grid.
    """

    name: str
    kind: str = "mesoderm"
    genes: Mapping[str, float] | None = None
    hkb_decay: float = 1.0
    repressor: str | None = "hkb"
    target_fraction: float | None = None
    band_cells: float = 8.0
    nuclear_spacing: float = DEFAULT_NUCLEAR_SPACING
    gamma: float | None = None
    stiffness_ratio: float | None = None
    percentiles: tuple[float, float] = (0.0, 100.0)
    rescale: bool = True
    edge: str = "cell"

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InputError(f"activity event {self.name!r}: kind {self.kind!r} not in {KINDS}")
        genes = dict(DEFAULT_GENES[self.kind] if self.genes is None else self.genes)
        if not genes:
            raise InputError(f"activity event {self.name!r}: no genes given")
        if self.kind == "expression" and len(genes) != 1:
            raise InputError(
                f"activity event {self.name!r}: kind 'expression' takes one gene, got {list(genes)}"
            )
        object.__setattr__(self, "genes", {str(k): float(v) for k, v in genes.items()})
        object.__setattr__(self, "percentiles", tuple(float(p) for p in self.percentiles))
        lo, hi = self.percentiles
        if not 0.0 <= lo < hi <= 100.0:
            raise InputError(f"activity event {self.name!r}: bad percentiles {self.percentiles}")
        if self.target_fraction is not None and not 0.0 < self.target_fraction < 1.0:
            raise InputError(
                f"activity event {self.name!r}: target_fraction must be in (0, 1), "
                f"got {self.target_fraction}"
            )
        if self.edge not in ("cell", "sharp"):
            raise InputError(f"activity event {self.name!r}: edge must be 'cell' or 'sharp'")
        if self.band_cells <= 0 or self.nuclear_spacing <= 0:
            raise InputError(f"activity event {self.name!r}: band_cells and spacing must be > 0")
        for key in ("gamma", "stiffness_ratio"):
            value = getattr(self, key)
            if value is not None and not float(value) > 0.0:
                raise InputError(f"activity event {self.name!r}: {key} must be > 0, got {value}")

    @property
    def field_name(self) -> str:
        """Name of the shape field holding this map."""
        return f"activity_{self.name}"

    @property
    def fraction(self) -> float | None:
        """The target area fraction in effect (None for gradient / width-defined bands)."""
        if self.target_fraction is not None:
            return self.target_fraction
        return DEFAULT_TARGET_FRACTION.get(self.kind)

    def to_dict(self) -> dict:
        """Plain-data form (for YAML/JSON configs and sidecars)."""
        out = asdict(self)
        out["genes"] = dict(self.genes)
        out["percentiles"] = list(self.percentiles)
        return out

    @classmethod
    def from_dict(cls, data: Mapping) -> ActivityEvent:
        """Inverse of :meth:`to_dict`; unknown keys are an :class:`InputError`."""
        known = set(cls.__dataclass_fields__)
        unknown = set(data) - known
        if unknown:
            raise InputError(
                f"activity event: unknown keys {sorted(unknown)}; known {sorted(known)}"
            )
        return cls(**dict(data))


def ventral_furrow_event(**changes) -> ActivityEvent:
    """The paper's VFI map: dl × exp(−hkb), an 8-cell band (Note 8, Fig. 2a)."""
    return ActivityEvent(**{"name": "vf", "kind": "dorsal_band", **changes})


def mesoderm_event(**changes) -> ActivityEvent:
    """The mesoderm primordium: sna × twi × exp(−hkb) over 16 % of the area (Note 8)."""
    return ActivityEvent(**{"name": "mesoderm", "kind": "mesoderm", **changes})


def cephalic_furrow_event(**changes) -> ActivityEvent:
    """The cephalic furrow from Dfd (Note 11); no hkb factor, 5 % of the area by default."""
    defaults = {"name": "cf", "kind": "expression", "genes": {"Dfd": 1.0}, "repressor": None}
    return ActivityEvent(**{**defaults, **changes})
