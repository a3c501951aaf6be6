"""Real spherical-harmonics basis: 4π-normalised associated Legendre functions.

Values and θ-derivatives up to second order of ``P̄_LK(cos θ)`` in the
convention of :mod:`spharm_mech.conventions` (4π / geodesy normalisation,
no Condon–Shortley phase).

Values use the standard forward column recursion for fully normalised
functions (sectoral seed ``P̄_mm`` then a three-term recursion in L), which is
stable to far beyond L = 150 in double precision; near the poles the sectoral
seed ``∝ sin^m θ`` may underflow to zero, which is the correct value to double
precision and never overflows. θ-derivatives use the recursions of
Supplementary Note 2, which are linear in the values with θ-independent
coefficients, so the second derivative is the same operator applied twice and
introduces no extra trigonometric evaluations.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spharm_mech.conventions import coefficient_index, n_coefficients


def degree_order(lmax: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Degree L and order K of every flat coefficient index ``L² + L + K``.

    Returns
    -------
    degree, order : ((Lmax+1)²,) int
    """
    degree = np.concatenate([np.full(2 * L + 1, L) for L in range(lmax + 1)])
    order = np.concatenate([np.arange(-L, L + 1) for L in range(lmax + 1)])
    return degree, order


def legendre(
    lmax: int, cos_theta: ArrayLike, *, sin_theta: ArrayLike | None = None, derivatives: int = 0
) -> tuple[NDArray[np.float64], ...]:
    """4π-normalised associated Legendre functions and their θ-derivatives.

    Parameters
    ----------
    lmax : int
        Largest degree L.
    cos_theta : (N,) float
        ``cos θ`` at the evaluation points, in [−1, 1].
    sin_theta : (N,) float, optional
        ``sin θ`` (≥ 0). Pass it when θ is known: ``sqrt(1 − cos²θ)`` loses
        digits near the poles (relative error ~1e-10 at θ = 1e-3).
    derivatives : {0, 1, 2}
        Highest θ-derivative to return.

    Returns
    -------
    p, [dp_dtheta, [d2p_dtheta2]] : (N, Lmax+1, Lmax+1) float
        ``p[n, L, K] = P̄_LK(cos θ_n)``; entries with K > L are zero.
    """
    if derivatives not in (0, 1, 2):
        raise ValueError("derivatives must be 0, 1 or 2")
    x = np.atleast_1d(np.asarray(cos_theta, dtype=float))
    if sin_theta is None:
        u = np.sqrt(np.clip(1.0 - x * x, 0.0, None))  # sin θ ≥ 0 on [0, π]
    else:
        u = np.abs(np.atleast_1d(np.asarray(sin_theta, dtype=float)))
    n_l = lmax + 1
    a, b = _recursion_weights(lmax)
    # built as [L, K, n] (contiguous rows per (L, K)), vectorised over K per degree
    q = np.zeros((n_l, n_l, x.size))
    sectoral = np.ones_like(x)
    for m in range(n_l):
        if m == 1:
            sectoral = np.sqrt(3.0) * u
        elif m >= 2:
            sectoral = np.sqrt((2.0 * m + 1.0) / (2.0 * m)) * u * sectoral
        q[m, m] = sectoral
    orders = np.arange(lmax)
    q[orders + 1, orders] = np.sqrt(2.0 * orders + 3.0)[:, None] * x * q[orders, orders]
    for L in range(2, n_l):
        q[L, : L - 1] = (
            a[L, : L - 1, None] * x * q[L - 1, : L - 1] - b[L, : L - 1, None] * q[L - 2, : L - 1]
        )
    p = q.transpose(2, 0, 1)  # [n, L, K] view
    if derivatives == 0:
        return (p,)
    dp = theta_derivative(p)
    if derivatives == 1:
        return p, dp
    return p, dp, theta_derivative(dp)


def _recursion_weights(lmax: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Weights ``a_LK, b_LK`` of ``P̄_LK = a x P̄_L−1,K − b P̄_L−2,K`` (zero where undefined)."""
    L, K = np.meshgrid(np.arange(lmax + 1.0), np.arange(lmax + 1.0), indexing="ij")
    valid = K <= L - 2
    denom = np.where(valid, (L - K) * (L + K), 1.0)
    a = np.sqrt(np.where(valid, (2.0 * L - 1.0) * (2.0 * L + 1.0), 0.0) / denom)
    b = np.sqrt(
        np.where(valid, (2.0 * L + 1.0) * (L + K - 1.0) * (L - K - 1.0), 0.0)
        / (denom * np.where(valid, 2.0 * L - 3.0, 1.0))
    )
    return a, b


def _derivative_weights(lmax: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Weights of ``d/dθ P̄_LK = w_lower P̄_L,K−1 + w_upper P̄_L,K+1`` (Note 2, normalised)."""
    L, K = np.meshgrid(np.arange(lmax + 1.0), np.arange(lmax + 1.0), indexing="ij")
    valid = K <= L
    # ratio of normalisations N_LK / N_L,K±1 includes the (2 − δ_K0) factor
    lower = 0.5 * np.sqrt(np.clip((L + K) * (L - K + 1.0), 0.0, None))
    lower = np.where(K == 1, lower * np.sqrt(2.0), lower)
    lower = np.where(K == 0, 0.0, lower)
    upper = -0.5 * np.sqrt(np.clip((L + K + 1.0) * (L - K), 0.0, None))
    # K = 0: dP̄_L0/dθ = −sqrt(L(L+1)/2) P̄_L1 (Note 2's special case, no factor 1/2)
    upper = np.where(K == 0, -np.sqrt(L * (L + 1.0) / 2.0), upper)
    return np.where(valid, lower, 0.0), np.where(valid, upper, 0.0)


def theta_derivative(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """Apply ``d/dθ`` to an array of normalised Legendre values (or derivatives).

    Parameters
    ----------
    p : (N, Lmax+1, Lmax+1) float
        Values (or a derivative) indexed ``[n, L, K]``.

    Returns
    -------
    (N, Lmax+1, Lmax+1) float
    """
    lmax = p.shape[1] - 1
    lower, upper = _derivative_weights(lmax)
    q = np.moveaxis(p, 0, -1)  # [L, K, n]: contiguous rows when p came from legendre()
    out = np.zeros(q.shape)
    out[:, 1:] = lower[:, 1:, None] * q[:, :-1]
    out[:, :-1] += upper[:, :-1, None] * q[:, 1:]
    return np.moveaxis(out, -1, 0)


def real_sh(
    lmax: int, theta: ArrayLike, phi: ArrayLike, *, derivatives: int = 0
) -> dict[str, NDArray[np.float64]]:
    """Dense real SH basis matrix (and derivatives) at scattered points.

    This is the *dense* path: ``(N, (Lmax+1)²)`` matrices, for least-squares
    fits at scattered points, tests and the dense benchmark baseline. Grid
    work goes through :class:`spharm_mech.sh.transform.SHGrid`.

    Parameters
    ----------
    lmax : int
    theta, phi : (N,) float
        Polar angle in [0, π] and azimuth (radians).
    derivatives : {0, 1, 2}

    Returns
    -------
    dict of (N, (Lmax+1)²) float
        Keys ``"y"``; with derivatives ≥ 1 also ``"y_t"``, ``"y_p"``; with 2 also
        ``"y_tt"``, ``"y_tp"``, ``"y_pp"`` (t = θ, p = φ).
    """
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    phi = np.atleast_1d(np.asarray(phi, dtype=float))
    legendre_out = legendre(lmax, np.cos(theta), sin_theta=np.sin(theta), derivatives=derivatives)
    degree, order = degree_order(lmax)
    absk = np.abs(order)
    mphi = phi[:, None] * absk[None, :]
    cos_part = np.where(order >= 0, np.cos(mphi), np.sin(mphi))
    # d/dφ of cos(Kφ) is −K sin(Kφ); of sin(|K|φ) is |K| cos(|K|φ)
    dcos_part = np.where(order >= 0, -absk * np.sin(mphi), absk * np.cos(mphi))
    ddcos_part = -(absk**2) * cos_part
    pick = [lo[:, degree, absk] for lo in legendre_out]
    out = {"y": pick[0] * cos_part}
    if derivatives >= 1:
        out["y_t"] = pick[1] * cos_part
        out["y_p"] = pick[0] * dcos_part
    if derivatives >= 2:
        out["y_tt"] = pick[2] * cos_part
        out["y_tp"] = pick[1] * dcos_part
        out["y_pp"] = pick[0] * ddcos_part
    return out


__all__ = [
    "coefficient_index",
    "degree_order",
    "legendre",
    "n_coefficients",
    "real_sh",
    "theta_derivative",
]
