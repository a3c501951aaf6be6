"""Gene signals of an event: normalised gene fields combined into ``Π Ī_g^{α_g} · exp(−γ_h Ī_hkb)``.

Steps 1–2 of :mod:`spharm_mech.activity.maps`: each gene's grid values are normalised to [0, 1]
over the surface (the SH field's true extremes over the sphere, :func:`sh_field_range`, or
area-weighted percentiles), then multiplied with their exponents.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from spharm_mech.activity.events import ActivityEvent
from spharm_mech.genes import find_field
from spharm_mech.sh.transform import SHGrid, evaluate
from spharm_mech.surface.geometry import SurfaceGeometry
from spharm_mech.surface.shape import SHShape

#: Floor applied to normalised gene values before a *negative* power, so
#: ``Ī^α`` stays finite where a gene is absent (largest factor ``1e-3^α``).
EXPONENT_FLOOR = 1e-3


# -- gene lookup ----------------------------------------------------------------------
def find_gene_field(shape: SHShape, gene: str) -> str:
    """The field of ``shape`` holding ``gene``, accepting aliases.

    Exact tags win; otherwise the tag's gene part (cohort suffix ``__N``
    dropped, case ignored) is matched against ``gene`` and its aliases
    (:data:`spharm_mech.genes.GENE_ALIASES`, e.g. dl ↔ dorsal).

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
