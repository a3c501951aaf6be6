"""Gene-defined activity maps on an SH surface (Supplementary Note 8).

An *activity map* ``a(θ, φ) ∈ [0, 1]`` marks where tissue tries to bend
(the mechanics raises the preferred curvature and stiffness there). It is
built from gene fields of the shape in four steps:

1. **Normalise** each gene's grid values to [0, 1] over the surface
   (:func:`normalise_values`): min–max (the SH field's true extremes over
   the sphere, :func:`sh_field_range`), or area-weighted percentiles for
   robustness against SH ringing/outliers. Because the bounds are taken over
   the surface (with area weights for percentiles), not as an L2 norm over
   grid points as in the original, the result does not change with the grid.
2. **Combine** them into a signal (:func:`event_signal`):
   ``S = Π_g Ī_g^{α_g} · exp(−γ_h Ī_hkb)``. Exponents may be negative and
   then act as written (``Ī^{-1}`` is high where the gene is low); to keep
   ``0^{-1}`` finite, ``Ī`` is floored at :data:`EXPONENT_FLOOR` before a
   negative power. (The original silently treated negative exponents as +1.)
3. **Threshold** the signal at ε so that the active *area* equals a target
   (:func:`threshold_for_area`), measured with the surface-area quadrature
   weights (µm², not grid points). By default boundary nodes carry the
   covered fraction of their quadrature cell (``edge="cell"``,
   :func:`indicator`), which makes the area — and hence ε — converge at
   second order with the grid: the ε found on one grid gives the target area
   to ~0.3 % on any other. ``edge="sharp"`` gives a pure 0/1 node map.
4. **Store** the map on the shape as field ``activity_<name>``. A binary map
   projected onto SH at Lmax rings (Gibbs, ~9 % overshoot at the edge), so
   the *stored field* is that SH projection (for files, plots, viewers)
   while :class:`ActivityResult` also keeps the exact grid map for
   the mechanics. The mechanics should call :func:`activity_map` on its own
   quadrature grid (cheap) rather than resynthesise the ringing field.

Kinds of event (:class:`ActivityEvent`):

``"mesoderm"``
    ``Ī_sna^α Ī_twi^β exp(−γ_h Ī_hkb) > ε`` with ε giving ``target_fraction``
    of the total area (default 16 %: ~1,000 of ~6,000 cells, Note 8).
``"dorsal_band"``
    ``Ī_dl^α exp(−γ_h Ī_hkb) > ε`` with ε giving a band ``band_cells`` cells
    wide: the active area equals ``band_cells × nuclear_spacing × ℓ`` where ℓ
    is the band's a-p length along its midline (:func:`band_length`), solved
    self-consistently (ℓ depends on ε): the band's mean width, area / ℓ,
    equals ``band_cells × nuclear_spacing``. Of several ε with that mean
    width (a small round blob at the top of the signal can have it too) the
    one giving the largest region is taken.
``"gradient"``
    The continuous signal itself (no threshold), min–max rescaled to [0, 1]
    unless ``rescale=False``: a morphogen-gradient activity.
``"expression"``
    A single-gene threshold (e.g. Dfd for the cephalic furrow), ε as for
    ``"mesoderm"``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field

import numpy as np
from numpy.typing import NDArray

from spharm_mech.errors import InputError
from spharm_mech.genes import GENE_ALIASES, find_field, matching_fields  # noqa: F401 (re-exported)
from spharm_mech.sh.transform import SHGrid, evaluate
from spharm_mech.surface.align import first_order_matrix
from spharm_mech.surface.geometry import SurfaceGeometry
from spharm_mech.surface.shape import SHShape

KINDS = ("mesoderm", "dorsal_band", "gradient", "expression")

#: Floor applied to normalised gene values before a *negative* power, so
#: ``Ī^α`` stays finite where a gene is absent (largest factor ``1e-3^α``).
EXPONENT_FLOOR = 1e-3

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


# -- events -----------------------------------------------------------------------
@dataclass(frozen=True)
class ActivityEvent:
    """One named morphogenetic event and how its activity map is built.

    Parameters
    ----------
    name : str
        Event name; the map is stored as field ``activity_<name>``.
    kind : {"mesoderm", "dorsal_band", "gradient", "expression"}
        See the module docstring.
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


# -- results ------------------------------------------------------------------------
@dataclass
class ActivityResult:
    """An activity map on a grid and its SH projection.

    Attributes
    ----------
    event : ActivityEvent
    grid : SHGrid
        Grid of ``values_grid`` and ``signal``.
    values_grid : (nθ, nφ) float
        The exact map in [0, 1] (binary for thresholded kinds): use this in
        the mechanics.
    coeffs : ((Lmax+1)²,) float
        SH projection of ``values_grid`` at the shape's Lmax (what is stored
        as the shape field; rings at the edges of a binary map).
    signal : (nθ, nφ) float
        The continuous gene product before thresholding.
    threshold : float
        ε on ``signal`` (NaN for ``"gradient"``).
    area_fraction : float
        ``∮ a dA / ∮ dA`` achieved on ``grid``.
    area : float
        ``∮ a dA`` (µm²).
    total_area : float
        Surface area (µm²).
    centroid : (3,) float
        Area-weighted centroid of the map (µm, shape frame).
    band_length : float
        a-p length ℓ of the active region (µm, :func:`band_length`);
        meaningful for regions elongated along a-p (mesoderm, dorsal band),
        not for circumferential stripes such as the cephalic furrow.
    mean_width : float
        ``area / band_length`` (µm).
    genes : dict of str to str
        Requested gene → field name actually used.
    """

    event: ActivityEvent
    grid: SHGrid
    values_grid: NDArray[np.float64]
    coeffs: NDArray[np.float64]
    signal: NDArray[np.float64]
    threshold: float
    area_fraction: float
    area: float
    total_area: float
    centroid: NDArray[np.float64]
    band_length: float
    mean_width: float
    genes: dict[str, str] = field(default_factory=dict)

    def summary(self) -> dict:
        """JSON-friendly numbers (for sidecars and logs)."""
        return {
            "name": self.event.name,
            "kind": self.event.kind,
            "genes": dict(self.genes),
            "threshold": self.threshold,
            "area_fraction": self.area_fraction,
            "area_um2": self.area,
            "total_area_um2": self.total_area,
            "centroid_um": [float(c) for c in self.centroid],
            "band_length_um": self.band_length,
            "mean_width_um": self.mean_width,
            "gamma": self.event.gamma,
            "stiffness_ratio": self.event.stiffness_ratio,
            "grid": [self.grid.n_theta, self.grid.n_phi],
        }


# -- gene lookup ----------------------------------------------------------------------
def find_gene_field(shape: SHShape, gene: str) -> str:
    """The field of ``shape`` holding ``gene``, accepting aliases.

    Exact tags win; otherwise the tag's gene part (cohort suffix ``__N``
    dropped, case ignored) is matched against ``gene`` and its aliases
    (:data:`GENE_ALIASES`, e.g. dl ↔ dorsal).

    Raises
    ------
    InputError
        If no field, or more than one, matches; the message lists the fields.
    """
    return find_field(gene, shape.fields)  # the one alias rule of every command


# -- normalisation ---------------------------------------------------------------------
def weighted_percentile(
    values: NDArray[np.float64], weights: NDArray[np.float64], q: float | NDArray
) -> NDArray[np.float64]:
    """Area-weighted percentile(s) ``q`` (0–100) of ``values`` (any shape, flattened).

    Linear interpolation of the weighted empirical CDF at the mid-points of
    each sample's weight; q = 0 and 100 give the exact min and max.
    """
    v = np.ravel(values)
    w = np.ravel(np.broadcast_to(weights, np.shape(values)))
    order = np.argsort(v)
    v, w = v[order], w[order]
    cdf = (np.cumsum(w) - 0.5 * w) / w.sum()
    cdf[0], cdf[-1] = 0.0, 1.0  # so 0 and 100 hit min and max exactly
    return np.interp(np.asarray(q, dtype=float) / 100.0, cdf, v)


def sh_field_range(
    coeffs: NDArray[np.float64],
    grid: SHGrid,
    values: NDArray[np.float64] | None = None,
    *,
    levels: int = 12,
    candidates: int = 16,
    margin: float = 0.02,
) -> tuple[float, float]:
    """Minimum and maximum of an SH field over the whole sphere (not just grid nodes).

    The best grid node can sit in the wrong basin: another local extremum, slightly
    worse on the grid, can be the true one (the BDTNP ``dorsal`` minimum near the
    posterior pole was missed by 2e-5 of the range that way). So every grid-local
    extremum (a node at least as extreme as its 8 neighbours, φ periodic) within
    ``margin`` of the range of the best node is refined — up to ``candidates`` of them,
    most extreme first — by safeguarded Newton steps in the tangent plane of the sphere
    (:func:`_polish_extrema`; no (θ, φ) pole singularity, and elongated basins near a pole
    do not trap it as zooming in (θ, φ) patches did). The bounds are values of the series
    at points actually evaluated, found to ~1e-10 of the range (tests check 1e-6 against a
    brute-force search), independent of where the grid puts its nodes.

    Parameters
    ----------
    coeffs : (ncoef,) float
    grid : SHGrid
    values : (nθ, nφ) float, optional
        ``grid.synthesize(coeffs)`` if already computed.
    levels : int
        Newton iterations per candidate.
    candidates : int
        Most grid-local extrema refined per bound.
    margin : float
        Grid-local extrema within this fraction of the grid range of the best are refined.

    Returns
    -------
    (float, float)
    """
    coeffs = np.asarray(coeffs, dtype=float)
    values = grid.synthesize(coeffs) if values is None else values
    span = float(np.ptp(values))
    step = float(np.max(np.diff(grid.theta)))  # radians of arc: the coarsest θ spacing
    out = []
    for sign in (-1.0, 1.0):
        f = sign * values  # maximise f
        peak = np.ones(f.shape, dtype=bool)
        padded = np.pad(f, ((1, 1), (0, 0)), constant_values=-np.inf)  # no θ neighbour
        for di in (-1, 0, 1):
            for dk in (-1, 0, 1):
                if di or dk:
                    peak &= f >= np.roll(padded, (di, dk), axis=(0, 1))[1:-1]
        flat = np.flatnonzero(peak & (f >= f.max() - margin * span))
        flat = flat[np.argsort(-f.ravel()[flat], kind="stable")][:candidates]
        j, k = np.unravel_index(flat, f.shape)
        best = _polish_extrema(coeffs, grid.theta[j], grid.phi[k], sign, step, levels)
        out.append(sign * float(max(best.max(), f.max())))
    return out[0], out[1]


#: Tangent-plane offsets (units of h): centre, ±u, ±v, then the four diagonals.
_STENCIL = np.array([[0, 0], [1, 0], [-1, 0], [0, 1], [0, -1], [1, 1], [1, -1], [-1, 1], [-1, -1]])


def _polish_extrema(
    coeffs: NDArray[np.float64],
    theta: NDArray[np.float64],
    phi: NDArray[np.float64],
    sign: float,
    step: float,
    iterations: int,
) -> NDArray[np.float64]:
    """Largest values of ``sign · f`` found near each start point ``(C,)`` (θ, φ).

    Each iteration takes a 9-point stencil of half-width h (arc length on the unit sphere)
    in the tangent plane at the current point, gets the gradient and Hessian by central
    differences, and tries the Newton step (a gradient step of length h where the Hessian
    is not negative definite), at most 2h long; it is kept only if it improves. h follows
    the step length down to 1e-5 rad (finite differences stay accurate there). All
    candidates move together: one series evaluation per stencil.
    """
    c = _unit(theta, phi)
    h = np.full(theta.size, step)
    best = sign * evaluate(coeffs, theta, phi)
    for _ in range(iterations):
        e1, e2 = _tangent_basis(c)
        uv = _STENCIL[None, :, :] * h[:, None, None]  # (C, 9, 2)
        pts = c[:, None] + uv[..., :1] * e1[:, None] + uv[..., 1:] * e2[:, None]
        fv = sign * _evaluate_at(coeffs, pts)  # (C, 9)
        best = np.maximum(best, fv.max(axis=1))
        f0 = fv[:, 0]
        g = np.stack([fv[:, 1] - fv[:, 2], fv[:, 3] - fv[:, 4]], axis=1) / (2 * h[:, None])
        huu = (fv[:, 1] - 2 * f0 + fv[:, 2]) / h**2
        hvv = (fv[:, 3] - 2 * f0 + fv[:, 4]) / h**2
        huv = (fv[:, 5] - fv[:, 6] - fv[:, 7] + fv[:, 8]) / (4 * h**2)
        det = huu * hvv - huv**2
        concave = (huu < 0) & (det > 0)
        safe_det = np.where(concave, det, 1.0)
        newton = -np.stack([hvv * g[:, 0] - huv * g[:, 1], huu * g[:, 1] - huv * g[:, 0]], 1)
        newton /= safe_det[:, None]
        gnorm = np.maximum(np.linalg.norm(g, axis=1), 1e-300)
        s = np.where(concave[:, None], newton, g * (h / gnorm)[:, None])
        length = np.linalg.norm(s, axis=1)
        s *= np.minimum(1.0, 2 * h / np.maximum(length, 1e-300))[:, None]
        trial = c + s[:, :1] * e1 + s[:, 1:] * e2
        ft = sign * _evaluate_at(coeffs, trial[:, None])[:, 0]
        improved = ft > np.maximum(f0, best)
        best = np.maximum(best, ft)
        c = np.where(improved[:, None], trial / np.linalg.norm(trial, axis=1)[:, None], c)
        # shrink the stencil towards the step length (not below 1e-5 rad), faster when stuck
        h = np.where(improved, np.clip(np.minimum(h, length), 1e-5, None), np.maximum(h / 4, 1e-5))
    return best


def _unit(theta: NDArray, phi: NDArray) -> NDArray[np.float64]:
    st = np.sin(theta)
    return np.stack([st * np.cos(phi), st * np.sin(phi), np.cos(theta)], axis=-1)


def _tangent_basis(c: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
    """Orthonormal tangent vectors ``(C, 3)`` at unit vectors ``c`` (any point, poles too)."""
    helper = np.where(np.abs(c[:, 2:3]) < 0.9, [[0.0, 0.0, 1.0]], [[1.0, 0.0, 0.0]])
    e1 = np.cross(helper, c)
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    return e1, np.cross(c, e1)


def _evaluate_at(coeffs: NDArray[np.float64], points: NDArray[np.float64]) -> NDArray:
    """Series values at the directions of ``points`` ``(C, S, 3)`` (need not be unit)."""
    flat = points.reshape(-1, 3)
    r = np.linalg.norm(flat, axis=1)
    theta = np.arccos(np.clip(flat[:, 2] / r, -1.0, 1.0))
    phi = np.arctan2(flat[:, 1], flat[:, 0])
    return evaluate(coeffs, theta, phi).reshape(points.shape[:-1])


def normalise_values(
    values: NDArray[np.float64],
    weights: NDArray[np.float64] | None = None,
    *,
    percentiles: tuple[float, float] = (0.0, 100.0),
    bounds: tuple[float, float] | None = None,
) -> NDArray[np.float64]:
    """Map grid values to [0, 1] over the surface.

    Parameters
    ----------
    values : (nθ, nφ) float
        A field on the grid.
    weights : (nθ, nφ) float, optional
        Surface-area quadrature weights (µm²); needed for percentiles other
        than (0, 100) so the bounds are area quantiles, not grid-point ones.
    percentiles : (float, float)
        Values at these area percentiles map to 0 and 1; outside is clipped.
        (0, 100) is min–max.
    bounds : (float, float), optional
        Use these as the values mapped to 0 and 1 (e.g. the exact range of
        an SH field from :func:`sh_field_range`) instead of computing them.

    Returns
    -------
    (nθ, nφ) float in [0, 1]; a constant field maps to zeros.
    """
    values = np.asarray(values, dtype=float)
    lo_q, hi_q = percentiles
    if bounds is not None:
        lo, hi = bounds
    elif (lo_q, hi_q) == (0.0, 100.0):
        lo, hi = values.min(), values.max()
    else:
        if weights is None:
            raise ValueError("percentile normalisation needs the area weights")
        lo, hi = weighted_percentile(values, weights, [lo_q, hi_q])
    span = hi - lo
    if span <= 0:
        return np.zeros_like(values)
    return np.clip((values - lo) / span, 0.0, 1.0)


def _power(values: NDArray[np.float64], exponent: float) -> NDArray[np.float64]:
    """``Ī^α`` with the documented floor for negative α (see :data:`EXPONENT_FLOOR`)."""
    if exponent == 0.0:
        return np.ones_like(values)
    if exponent < 0.0:
        return np.maximum(values, EXPONENT_FLOOR) ** exponent
    return values**exponent


def event_signal(
    shape: SHShape, event: ActivityEvent, grid: SHGrid, geometry: SurfaceGeometry
) -> tuple[NDArray[np.float64], dict[str, str]]:
    """The continuous gene product ``Π Ī_g^{α_g} · exp(−γ_h Ī_hkb)`` on ``grid``.

    Returns
    -------
    signal : (nθ, nφ) float
    used : dict of str to str
        Requested gene → field name.
    """
    genes = dict(event.genes)
    use_repressor = event.repressor is not None and event.hkb_decay != 0.0
    names = {g: find_gene_field(shape, g) for g in genes}
    if use_repressor:
        names["__repressor__"] = find_gene_field(shape, event.repressor)
    fields = np.stack([_coeffs_for(shape.fields[n], grid) for n in names.values()], axis=-1)
    raw = grid.synthesize(fields)  # (nθ, nφ, F): all genes in one transform
    minmax = event.percentiles == (0.0, 100.0)
    norm = {}
    for i, key in enumerate(names):
        # min–max: the series' true extremes over the sphere, so no grid dependence
        bounds = sh_field_range(fields[:, i], grid, raw[..., i]) if minmax else None
        norm[key] = normalise_values(
            raw[..., i], geometry.area_weights, percentiles=event.percentiles, bounds=bounds
        )
    signal = np.ones(raw.shape[:2])
    for gene, exponent in genes.items():
        signal = signal * _power(norm[gene], exponent)
    if use_repressor:
        signal = signal * np.exp(-event.hkb_decay * norm["__repressor__"])
    used = {g: names[g] for g in genes}
    if use_repressor:
        used[event.repressor] = names["__repressor__"]
    return signal, used


def _coeffs_for(coeffs: NDArray[np.float64], grid: SHGrid) -> NDArray[np.float64]:
    """Truncate a series to the grid's Lmax (padding is done by the transform)."""
    n = (grid.lmax + 1) ** 2
    return coeffs[:n]


# -- thresholds -------------------------------------------------------------------------
def edge_widths(signal: NDArray[np.float64], grid: SHGrid) -> NDArray[np.float64]:
    """(nθ, nφ) range of ``signal`` across each node's quadrature cell.

    ``|∂S/∂θ| Δθ_j + |∂S/∂φ| Δφ`` with centred differences (periodic in φ)
    and Δθ_j the node's θ cell width: the span of a locally linear signal
    over the cell, used by :func:`indicator` to antialias the threshold.
    """
    dtheta = np.gradient(grid.theta)
    ds_t = np.gradient(signal, grid.theta, axis=0)
    ds_p = (np.roll(signal, -1, axis=1) - np.roll(signal, 1, axis=1)) / (2.0 * grid.dphi)
    return np.abs(ds_t) * dtheta[:, None] + np.abs(ds_p) * grid.dphi


def indicator(
    signal: NDArray[np.float64], eps: float, widths: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """Map of ``signal > eps``: 0/1, or each cell's covered fraction given ``widths``.

    With ``widths`` (:func:`edge_widths`) a node whose cell the level ε crosses
    gets ``clip(1/2 + (S − ε)/width, 0, 1)``, the exact covered fraction for a
    signal linear across the cell in one direction.
    """
    if widths is None:
        return (signal > eps).astype(float)
    ramp = (signal - eps) / np.maximum(widths, 1e-300)
    return np.where(widths > 0, np.clip(0.5 + ramp, 0.0, 1.0), (signal > eps).astype(float))


def threshold_for_area(
    signal: NDArray[np.float64],
    area_weights: NDArray[np.float64],
    fraction: float,
    *,
    widths: NDArray[np.float64] | None = None,
) -> float:
    """ε such that ``∮ [signal > ε] dA = fraction · ∮ dA``.

    Sharp maps (``widths`` None): grid values are sorted in decreasing order
    and their area weights summed; ε is the mid-point between the last value
    included and the first one left out, choosing the cut whose cumulative
    area is closest to the target. Ties (plateaus) cannot be split: then the
    achieved fraction is off by the plateau's area (see
    :attr:`ActivityResult.area_fraction`). Cell maps: the area is continuous
    and monotone in ε, which is bisected to 1e-12 of the signal range.

    Parameters
    ----------
    signal, area_weights : (nθ, nφ) float
    fraction : float in (0, 1)
    widths : (nθ, nφ) float, optional
        Cell spans of the signal (:func:`edge_widths`) for antialiased maps.

    Returns
    -------
    float
    """
    v = np.ravel(signal)
    order = np.argsort(-v, kind="stable")
    cum = np.cumsum(np.ravel(area_weights)[order])
    k = _closest_cut(cum, fraction * cum[-1])
    eps = _epsilon_between(v[order], k)
    if widths is None:
        return eps
    target = fraction * cum[-1]
    return _bisect(
        lambda e: (indicator(signal, e, widths) * area_weights).sum() - target,
        float(v.min()) - 1.0,
        float(v.max()),
        np.ptp(v),
    )


def _bisect(f, lo: float, hi: float, scale: float, tol: float = 1e-12) -> float:
    """Root of a non-increasing ``f`` on [lo, hi] with ``f(lo) ≥ 0 ≥ f(hi)``."""
    for _ in range(200):
        if hi - lo <= tol * max(scale, 1e-300):
            break
        mid = 0.5 * (lo + hi)
        if f(mid) > 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _closest_cut(cum: NDArray[np.float64], target: float) -> int:
    """Number k ≥ 1 of leading sorted points whose cumulative area is closest to target."""
    k = int(np.searchsorted(cum, target))  # cum[k-1] < target <= cum[k]
    k = min(max(k, 0), cum.size - 1)
    below = cum[k - 1] if k > 0 else 0.0
    return k + 1 if (cum[k] - target) < (target - below) else max(k, 1)


def _epsilon_between(v_sorted: NDArray[np.float64], k: int) -> float:
    """Threshold between the k-th and (k+1)-th largest values."""
    if k >= v_sorted.size:
        return float(v_sorted[-1] - 1.0)
    return float(0.5 * (v_sorted[k - 1] + v_sorted[k]))


def ap_axis(shape: SHShape) -> NDArray[np.float64]:
    """(3,) unit vector of the long (a-p) axis of the L = 1 ellipsoid (any pose)."""
    u, _, _ = np.linalg.svd(first_order_matrix(shape.coeffs))
    return u[:, 0]


def ap_grid_step(geometry: SurfaceGeometry, axis: NDArray[np.float64]) -> float:
    """Median a-p distance (µm) between neighbouring grid nodes, along ``axis``.

    The larger of the θ and φ neighbour steps projected on the axis, so an
    a-p slice at least this thick always contains grid nodes.
    """
    grid = geometry.grid
    dtheta = np.gradient(grid.theta)[:, None]
    step_t = np.abs(geometry.s_theta @ axis) * dtheta
    step_p = np.abs(geometry.s_phi @ axis) * grid.dphi
    return float(np.median(np.maximum(step_t, step_p)))


def band_length(
    active: NDArray[np.float64],
    geometry: SurfaceGeometry,
    axis: NDArray[np.float64],
    *,
    bin_width: float | None = None,
) -> float:
    """a-p length ℓ (µm) of an active region, along its own midline.

    The region is cut into slices ``bin_width`` thick across the a-p ``axis``;
    ℓ is the length of the polyline through the area-weighted centroids of
    consecutive non-empty slices, plus one slice width per connected run of
    slices (the centroids of the end slices sit half a slice inside the
    ends). For a band along the ventral midline this is the arc length of the
    midline over which the map is active; it follows the surface's curvature
    towards the poles, unlike the projected a-p extent. A run of more than
    one empty slice splits the region (the gap is not counted).

    Parameters
    ----------
    active : (nθ, nφ) float
        Map values (weights; binary for a thresholded map).
    geometry : SurfaceGeometry
    axis : (3,) float
        Unit a-p direction.
    bin_width : float, optional
        Slice thickness (µm); at least twice the grid's a-p step
        (:func:`ap_grid_step`), which is also the default, so that slices
        are never empty for lack of grid nodes.

    Returns
    -------
    float
    """
    resolution = 2.0 * ap_grid_step(geometry, axis)
    bin_width = resolution if bin_width is None else max(bin_width, resolution)
    w = (np.asarray(active, dtype=float) * geometry.area_weights).ravel()
    keep = w > 0
    if not keep.any():
        return 0.0
    p = geometry.position.reshape(-1, 3)[keep]
    w = w[keep]
    s = p @ axis
    idx = np.floor((s - s.min()) / bin_width).astype(int)
    n_bins = idx.max() + 1
    mass = np.bincount(idx, weights=w, minlength=n_bins)
    sums = np.stack([np.bincount(idx, weights=w * p[:, i], minlength=n_bins) for i in range(3)])
    filled = mass > 0
    centroids = (sums[:, filled] / mass[filled]).T
    bins = np.flatnonzero(filled)
    steps = np.linalg.norm(np.diff(centroids, axis=0), axis=1)
    joined = np.diff(bins) <= 2  # bridge single empty slices, split at longer gaps
    n_runs = 1 + int((~joined).sum())
    return float(steps[joined].sum() + n_runs * bin_width)


#: Area fractions scanned when solving for a band's width (see :func:`_band_threshold`).
_BAND_SCAN = np.geomspace(1e-3, 0.6, 160)


def _band_threshold(
    signal: NDArray[np.float64],
    geometry: SurfaceGeometry,
    axis: NDArray[np.float64],
    width: float,
    widths: NDArray[np.float64] | None,
) -> float:
    """ε giving the *largest* region whose mean width area/ℓ is ``width`` (µm).

    The mean width is not monotonic in ε: the first points above a high ε
    form a round blob (width ≈ length) before the band lengthens along the
    a-p ridge. So the thresholds giving the area fractions :data:`_BAND_SCAN`
    are scanned from small to large area, the last one with mean width ≤
    ``width`` is kept, and the crossing to the next one is bisected in ε.
    """
    v = np.ravel(signal)
    v_sorted = -np.sort(-v)
    cum = np.cumsum(np.ravel(geometry.area_weights)[np.argsort(-v, kind="stable")])
    weights = geometry.area_weights

    def mean_width(eps: float) -> float:
        active = indicator(signal, eps, widths)
        length = band_length(active, geometry, axis)
        return (active * weights).sum() / length if length > 0 else 0.0

    ks = np.unique(np.clip(np.searchsorted(cum, _BAND_SCAN * cum[-1]) + 1, 1, v.size - 1))
    eps_scan = np.array([_epsilon_between(v_sorted, int(k)) for k in ks])  # decreasing
    widths_scan = np.array([mean_width(e) for e in eps_scan])  # ~160 cheap O(N) evaluations
    below = np.flatnonzero(widths_scan <= width)
    if below.size == 0:
        return float(eps_scan[0])
    i = below[-1]
    if i == ks.size - 1:
        return float(eps_scan[-1])
    hi, lo = float(eps_scan[i]), float(eps_scan[i + 1])  # W(hi) <= width < W(lo)
    for _ in range(60):  # bisection in ε between the bracketing scan points
        mid = 0.5 * (lo + hi)
        if mean_width(mid) <= width:
            hi = mid
        else:
            lo = mid
        if hi - lo <= 1e-10 * max(np.ptp(v), 1e-300):
            break
    return hi


# -- the map ------------------------------------------------------------------------------
def activity_map(
    shape: SHShape,
    event: ActivityEvent,
    *,
    grid: SHGrid | None = None,
    threshold: float | None = None,
) -> ActivityResult:
    """Build one event's activity map on ``shape``.

    Parameters
    ----------
    shape : SHShape
        Outline (µm) with the event's gene fields.
    event : ActivityEvent
    grid : SHGrid, optional
        Quadrature grid (default ``shape.grid()``); pass the mechanics' grid to
        get the exact map there.
    threshold : float, optional
        Use this ε instead of solving for the target area (e.g. to apply an ε
        found on another grid).

    Returns
    -------
    ActivityResult
    """
    grid = grid or shape.grid()
    geometry = shape.geometry(grid)
    weights = geometry.area_weights
    total = float(weights.sum())
    signal, used = event_signal(shape, event, grid, geometry)
    axis = ap_axis(shape)

    if event.kind == "gradient":
        eps = float("nan")
        values = normalise_values(signal) if event.rescale else signal
    else:
        widths = edge_widths(signal, grid) if event.edge == "cell" else None
        if threshold is not None:
            eps = float(threshold)
        elif event.kind == "dorsal_band" and event.target_fraction is None:
            width = event.band_cells * event.nuclear_spacing
            eps = _band_threshold(signal, geometry, axis, width, widths)
        else:
            eps = threshold_for_area(signal, weights, event.fraction, widths=widths)
        values = indicator(signal, eps, widths)

    area = float((values * weights).sum())
    if area > 0:
        centroid = np.tensordot(values * weights, geometry.position, axes=([0, 1], [0, 1])) / area
    else:
        centroid = np.full(3, np.nan)
    length = band_length(values, geometry, axis)
    coeffs = grid.analyze(values)
    ncoef = shape.coeffs.shape[0]
    if coeffs.shape[0] >= ncoef:  # store at the shape's Lmax
        coeffs = coeffs[:ncoef]
    else:
        coeffs = np.concatenate([coeffs, np.zeros(ncoef - coeffs.shape[0])])
    return ActivityResult(
        event=event,
        grid=grid,
        values_grid=values,
        coeffs=coeffs,
        signal=signal,
        threshold=eps,
        area_fraction=area / total,
        area=area,
        total_area=total,
        centroid=centroid,
        band_length=length,
        mean_width=area / length if length > 0 else 0.0,
        genes=used,
    )


def apply_activity(
    shape: SHShape, events: list[ActivityEvent] | tuple[ActivityEvent, ...], *, grid=None
) -> tuple[SHShape, dict[str, ActivityResult]]:
    """Build several events' maps and store them as fields ``activity_<name>``.

    The returned shape also records each event and its numbers under
    ``metadata["activity"][name]`` (JSON-friendly, for the sidecar).

    Returns
    -------
    shape : SHShape
        A copy with the new fields.
    results : dict of str to ActivityResult
    """
    names = [e.name for e in events]
    if len(set(names)) != len(names):
        raise InputError(f"activity event names must be unique, got {names}")
    results = {e.name: activity_map(shape, e, grid=grid) for e in events}
    out = shape.with_fields({r.event.field_name: r.coeffs for r in results.values()})
    meta = dict(out.metadata.get("activity", {}))
    for name, r in results.items():
        meta[name] = {"event": r.event.to_dict(), **r.summary()}
    out.metadata["activity"] = meta
    return out, results
