"""Scalar read-outs of a predicted flow that the paper's claims are about (Figs. 2–5).

:func:`furrow_indicators` (the ventral furrow: midline depth, concavity across the
midline, the furrow class, its width) and :func:`energy_split` are defined at their
functions below; the flow read-outs of :func:`flow_indicators` are these:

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


# -- furrow read-outs of one deformed shape (issue 13) -------------------------------------
#: Depth (µm) of the ventral-midline inward displacement from which a fold can be a furrow.
FURROW_DEPTH = 10.0
#: Fraction of the a-p span over which the surface must be concave across the midline.
FURROW_CONCAVE_FRACTION = 0.5


@dataclass(frozen=True)
class FurrowRegions:
    """Where the furrow read-outs look (canonical frame: a-p along x, ventral at −z).

    ``ap_span`` is the central fraction of the a-p length (0.6: the middle 60 %),
    ``half_width`` the |y| (µm) within which undeformed points count as on the
    ventral midline, ``n_bins`` the a-p stations the span is cut into, ``level``
    the icosphere level of the material points (level 6: ~2 µm apart on an embryo).
    """

    ap_span: float = 0.6
    half_width: float = 3.0
    n_bins: int = 24
    level: int = 6
    depth: float = FURROW_DEPTH
    concave_fraction: float = FURROW_CONCAVE_FRACTION


def _dv_normal_curvature(shape: SHShape, theta, phi) -> np.ndarray:
    """Normal curvature (1/µm, +1/R convention: convex > 0) across the a-p axis, ``(N,)``.

    The direction is the tangent perpendicular to x (``n × e_x``): the d-v direction of
    a transverse section; ``κ = −II(t, t) / I(t, t)`` with the outward normal (the
    project's sign, :mod:`spharm_mech.conventions`).
    """
    from spharm_mech.sh.transform import evaluate_many

    g = shape.local_geometry_at(theta, phi)
    eps = 1e-6
    theta = np.clip(np.ravel(theta), eps, np.pi - eps)
    d = evaluate_many(shape.coeffs, theta, np.ravel(phi), ("theta", "phi"))
    t = np.cross(g["normal"], np.array([1.0, 0.0, 0.0]))
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-300)
    # t = a S_θ + b S_φ in the tangent plane: solve the 2x2 normal equations
    t_theta = np.einsum("nk,nk->n", t, d["theta"])
    t_phi = np.einsum("nk,nk->n", t, d["phi"])
    det = g["E"] * g["G"] - g["F"] ** 2
    a = (g["G"] * t_theta - g["F"] * t_phi) / det
    b = (g["E"] * t_phi - g["F"] * t_theta) / det
    second = g["L"] * a * a + 2 * g["M"] * a * b + g["N"] * b * b
    first = g["E"] * a * a + 2 * g["F"] * a * b + g["G"] * b * b
    return -second / first


def furrow_indicators(
    reference: SHShape, deformed: SHShape, regions: FurrowRegions | None = None
) -> dict[str, float | bool]:
    """Ventral-furrow read-outs of a deformed shape against its undeformed one.

    Material points are those of an icosphere triangulation of ``reference`` (same
    parameters on both shapes). The ventral midline is ``|y| < half_width``, ``z < 0``
    over the central ``ap_span`` of the a-p length, cut into ``n_bins`` stations.

    Returns
    -------
    dict
        ``furrow_depth`` (µm): the largest inward displacement along the undeformed
        outward normal on the midline (≥ 0); ``furrow_depth_station`` its a-p fraction;
        ``concave_fraction``: fraction of stations where the deformed surface is
        concave across the midline (mean normal curvature in the d-v direction < 0);
        ``midline_dv_curvature`` (1/µm, median over stations); ``furrow`` (bool):
        depth ≥ ``regions.depth`` and concave fraction ≥ ``regions.concave_fraction``;
        ``furrow_width`` (µm): at the deepest station, the arc length across the midline
        (on the undeformed section) over which the inward displacement is at least half
        the midline's value there (full width at half depth; NaN without inward motion).
    """
    regions = regions or FurrowRegions()
    tri = SHShape(reference.coeffs).triangulate(regions.level)
    verts = tri.verts
    normal0 = SHShape(reference.coeffs).normals_at(tri.theta, tri.phi)
    moved = SHShape(deformed.coeffs).positions(tri.theta, tri.phi)
    inward = -np.einsum("nk,nk->n", moved - verts, normal0)  # > 0: moved inward
    x, y, z = verts.T
    x0, x1 = float(x.min()), float(x.max())
    s = (x - x0) / (x1 - x0)
    lo, hi = 0.5 - 0.5 * regions.ap_span, 0.5 + 0.5 * regions.ap_span
    midline = (np.abs(y) < regions.half_width) & (z < 0) & (s >= lo) & (s <= hi)
    if not midline.any():
        raise ValueError("no ventral-midline points: is the shape in the canonical frame?")
    idx = np.flatnonzero(midline)
    kappa = _dv_normal_curvature(SHShape(deformed.coeffs), tri.theta[idx], tri.phi[idx])
    station = ((s[idx] - lo) / (hi - lo) * regions.n_bins).astype(int)
    station = np.minimum(station, regions.n_bins - 1)
    filled = np.unique(station)
    per_station = np.array([kappa[station == k].mean() for k in filled])
    deepest = idx[np.argmax(inward[idx])]
    depth = float(max(inward[deepest], 0.0))
    concave = float(np.mean(per_station < 0))
    return {
        "furrow_depth": depth,
        "furrow_depth_station": float(s[deepest]),
        "concave_fraction": concave,
        "midline_dv_curvature": float(np.median(per_station)),
        "furrow": bool(depth >= regions.depth and concave >= regions.concave_fraction),
        "furrow_width": _half_depth_width(verts, inward, float(x[deepest]), depth),
    }


def _half_depth_width(verts, inward, x_station: float, depth: float, slab: float = 2.0) -> float:
    """Arc length across the ventral midline where ``inward ≥ depth / 2`` (µm), at one station.

    The undeformed points within ``slab`` µm of the plane ``x = x_station`` are binned by
    their angle about the a-p axis (0 = ventral) into 1° bins; the section's arc length
    is accumulated through the bin centroids and the half-depth crossings on both sides
    of the midline are interpolated linearly.
    """
    if depth <= 0:
        return float("nan")
    sel = np.abs(verts[:, 0] - x_station) < slab
    yz = verts[sel][:, 1:]
    angle = np.degrees(np.arctan2(yz[:, 0], -yz[:, 1]))  # 0 ventral, ±180 dorsal
    bins = np.floor(angle).astype(int)
    keys = np.unique(bins)
    cy = np.array([yz[bins == k, 0].mean() for k in keys])
    cz = np.array([yz[bins == k, 1].mean() for k in keys])
    val = np.array([inward[sel][bins == k].mean() for k in keys])
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(cy), np.diff(cz)))])
    centre = int(np.argmin(np.abs(keys + 0.5)))
    arc = arc - arc[centre]
    half = 0.5 * val[centre]
    if half <= 0:
        return float("nan")

    def crossing(step: int) -> float:
        i = centre
        while 0 <= i + step < len(keys) and val[i + step] >= half:
            i += step
        j = i + step
        if not 0 <= j < len(keys):
            return float(arc[i])
        f = (val[i] - half) / (val[i] - val[j])
        return float(arc[i] + f * (arc[j] - arc[i]))

    return crossing(+1) - crossing(-1)


def energy_split(energy: dict[str, float]) -> dict[str, float]:
    """Strain and bending parts of a step's energy (Pa·µm³) and the bending share of the total."""
    strain, bending = float(energy["strain"]), float(energy["bending"])
    total = float(energy.get("total", strain + bending))
    return {
        "energy_total": total,
        "energy_strain": strain,
        "energy_bending": bending,
        "bending_fraction": bending / total if total else float("nan"),
    }
