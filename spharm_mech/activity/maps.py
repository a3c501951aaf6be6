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

Where each part lives: the events and their defaults in :mod:`~spharm_mech.activity.events`,
steps 1–2 in :mod:`~spharm_mech.activity.signals`, step 3 in
:mod:`~spharm_mech.activity.thresholds` (and the dorsal band's width rule in
:mod:`~spharm_mech.activity.band`), step 4 and the entry points :func:`activity_map`,
:func:`apply_activity` here. ``from spharm_mech.activity import ...`` reaches all of them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from spharm_mech.activity.band import ap_axis, band_length, band_threshold
from spharm_mech.activity.events import ActivityEvent
from spharm_mech.activity.signals import event_signal, normalise_values
from spharm_mech.activity.thresholds import edge_widths, indicator, threshold_for_area
from spharm_mech.errors import InputError
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.shape import SHShape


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
            eps = band_threshold(signal, geometry, axis, width, widths)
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
