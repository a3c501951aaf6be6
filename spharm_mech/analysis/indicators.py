"""Scalar read-outs of a predicted flow that the paper's claims are about (Figs. 3–5).

All are area-weighted averages over regions of the *undeformed* outline on its
quadrature grid (canonical frame: anterior −x, ventral −z; see
:mod:`spharm_mech.analysis.regions` for ``s``, ``α`` and the tangent frame).

``posterior_vz`` / ``anterior_vz``
    Mean z-component (µm/min) of the tangential velocity over the polar cap
    ``s ≥ 1 − pole_fraction`` (resp. ``s ≤ pole_fraction``); > 0 is dorsal flow.
    ``*_dorsal_fraction`` is the area fraction of the cap moving dorsally.
``lateral_ventral_flow``
    Mean ventral-ward (towards the furrow, ``−e_dv``) tangential velocity
    (µm/min) over the flanks ``s ∈ lateral_ap``, ``α ∈ lateral_dv``;
    ``lateral_ventral_fraction`` the area fraction flowing ventrally.
``ventral_ap_elongation``
    Area-weighted geometric mean of ``w_ap / w_⊥`` of ``B = F Fᵀ`` over the
    ventral band ``s ∈ lateral_ap``, ``α ≤ ventral_dv``; > 1 means cells
    elongate along a-p. ``ventral_ap_ratio`` the same for max/min (≥ 1),
    ``ventral_elongated_fraction`` the area fraction with elongation > 1,
    ``lateral_ap_elongation`` the flank value for contrast.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from spharm_mech.analysis.flow import DEFAULT_DT, flow_on_grid
from spharm_mech.analysis.regions import embryo_coordinates, tangent_frame
from spharm_mech.analysis.strain import strain_on_grid
from spharm_mech.surface.shape import SHShape


@dataclass(frozen=True)
class IndicatorRegions:
    """Where the indicators are measured (a-p fraction, d-v angle in degrees)."""

    pole_fraction: float = 0.1
    lateral_ap: tuple[float, float] = (0.2, 0.8)
    lateral_dv: tuple[float, float] = (45.0, 135.0)
    ventral_dv: float = 30.0


def flow_indicators(
    reference: SHShape,
    deformed: SHShape,
    dt: float = DEFAULT_DT,
    regions: IndicatorRegions | None = None,
) -> dict[str, float | str]:
    """The read-outs of the module docstring as a flat dict (velocities µm/min)."""
    regions = regions or IndicatorRegions()
    flow = flow_on_grid(reference, deformed, dt)
    lmax = max(reference.lmax, deformed.lmax)
    w = SHShape(reference.truncate(lmax).coeffs).geometry().area_weights.ravel()
    pos = flow.position.reshape(-1, 3)
    normal = flow.normal.reshape(-1, 3)
    v = flow.tangential_velocity.reshape(-1, 3)
    coords = embryo_coordinates(pos, (float(pos[:, 0].min()), float(pos[:, 0].max())))
    e_ap, e_dv = tangent_frame(pos, normal)

    def mean(values, mask):
        return float(np.sum(w[mask] * values[mask]) / np.sum(w[mask])) if mask.any() else np.nan

    out: dict[str, float | str] = {}
    pf = regions.pole_fraction
    for name, cap in (("posterior", coords.s >= 1 - pf), ("anterior", coords.s <= pf)):
        vz = mean(v[:, 2], cap)
        out[f"{name}_vz"] = vz
        out[f"{name}_direction"] = "dorsal" if vz > 0 else "ventral"
        out[f"{name}_dorsal_fraction"] = mean((v[:, 2] > 0).astype(float), cap)
    lat = (
        (coords.s >= regions.lateral_ap[0])
        & (coords.s <= regions.lateral_ap[1])
        & (coords.alpha >= regions.lateral_dv[0])
        & (coords.alpha <= regions.lateral_dv[1])
    )
    ventral_ward = -np.einsum("nk,nk->n", v, e_dv)
    out["lateral_ventral_flow"] = mean(ventral_ward, lat)
    out["lateral_ventral_fraction"] = mean((ventral_ward > 0).astype(float), lat)
    strain = strain_on_grid(reference, deformed)
    ratio, elong = strain.ap_anisotropy()
    ratio, elong = ratio.ravel(), elong.ravel()
    ven = (
        (coords.s >= regions.lateral_ap[0])
        & (coords.s <= regions.lateral_ap[1])
        & (coords.alpha <= regions.ventral_dv)
        & np.isfinite(elong)
    )
    lat_ok = lat & np.isfinite(elong)
    out["ventral_ap_elongation"] = float(np.exp(mean(np.log(elong), ven)))
    out["ventral_ap_ratio"] = float(np.exp(mean(np.log(ratio), ven)))
    out["ventral_elongated_fraction"] = mean((elong > 1).astype(float), ven)
    out["lateral_ap_elongation"] = float(np.exp(mean(np.log(elong), lat_ok)))
    out["max_speed"] = float(np.linalg.norm(v, axis=1).max())
    out["mean_speed"] = mean(np.linalg.norm(v, axis=1), np.ones(len(w), bool))
    out["max_inward_displacement"] = float(-flow.normal_displacement.min())
    out["dt"] = float(dt)
    out.update({f"region_{k}": str(val) for k, val in asdict(regions).items()})
    return out
