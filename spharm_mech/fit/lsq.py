"""Weighted, regularised least-squares SH fits at scattered points.

Problem (per column of ``values``)::

    minimise  Σ_n w_n (Σ_j y_j(θ_n, φ_n) c_j − f_n)²  +  λ Σ_j [L_j(L_j+1)]² c_j²

with weights ``w_n`` normalised to sum to 1 (vertex areas / total area). With
area-uniform samples the data term approximates ``(1/A)∮ (S − f)² dA``, which in
the 4π normalisation is ``Σ_j (c_j − ĉ_j)²`` (ĉ the exact projection), so the
penalty acts as the spectral filter ``c_j = ĉ_j / (1 + λ [L(L+1)]²)``: a
Tikhonov penalty on the surface Laplacian, ``∮ |Δ_S f|² dΩ / 4π``. ``λ`` is
dimensionless; ``λ = 1e-8`` damps degree 36 by 1.7 % and degree 10 by 0.01 %.

Solved through the normal equations: the Gram matrix of a near
area-preserving parameterisation is very well conditioned (condition number
~6 for 10k BDTNP vertices at Lmax = 36), so nothing is lost against QR and it
is several times cheaper. The normal equations are solved by Jacobi-
preconditioned conjugate gradients on all columns (x, y, z and every gene
field) at once — 8 iterations to 1e-13 on BDTNP — with a Cholesky fallback if
CG stalls. Why not Cholesky always: threaded LAPACK ``potrf`` of this size
collapses on a loaded 2-core machine (0.03 s idle, 2.8 s with one competing
process), whereas CG is a handful of large matrix products.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from spharm_mech.conventions import n_coefficients
from spharm_mech.fit.config import DEFAULT_SMOOTHING
from spharm_mech.fit.design import degree_of_rows, design_matrix_t, order_major_permutation


@dataclass(frozen=True)
class NormalEquations:
    """Weighted Gram matrix and right-hand sides of an SH fit, order-major.

    Attributes
    ----------
    lmax : int
    gram : (ncoef, ncoef) float
        ``Aᵀ W A`` (rows/columns in :func:`order_major_permutation` order).
    rhs : (ncoef, C) float
        ``Aᵀ W f``.
    weighted_norm2 : (C,) float
        ``Σ w f²`` (for residuals without re-evaluating the basis).
    design_w : (ncoef, N) float or None
        ``(W^½ A)ᵀ`` if kept (``keep_design=True``), for :func:`fitted_values`.
    sqrt_weights : (N,) float or None
        ``W^½`` (normalised weights), kept with the design.
    """

    lmax: int
    gram: NDArray[np.float64]
    rhs: NDArray[np.float64]
    weighted_norm2: NDArray[np.float64]
    design_w: NDArray[np.float64] | None = None
    sqrt_weights: NDArray[np.float64] | None = None


def normal_equations(
    lmax: int,
    theta: ArrayLike,
    phi: ArrayLike,
    values: ArrayLike,
    weights: ArrayLike | None = None,
    *,
    keep_design: bool = False,
) -> NormalEquations:
    """Assemble the weighted normal equations of an SH least-squares fit.

    Parameters
    ----------
    lmax : int
    theta, phi : (N,) float
        Parameter angles of the samples (radians).
    values : (N,) or (N, C) float
        Sampled values (e.g. x, y, z in µm, then gene fields).
    weights : (N,) float, optional
        Non-negative sample weights (e.g. vertex areas); normalised to sum 1.
        Default: uniform.
    keep_design : bool
        Keep the weighted design matrix (~110 MB for 10k samples at
        Lmax = 36) so :func:`fitted_values` can evaluate the fit at the samples.
    """
    values = np.asarray(values, dtype=float)
    values = values[:, None] if values.ndim == 1 else values
    n = values.shape[0]
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=float)
    if w.shape != (n,) or np.any(w < 0) or not np.isfinite(w).all() or w.sum() <= 0:
        raise ValueError("weights must be (N,) finite, non-negative and not all zero")
    w = w / w.sum()
    at = design_matrix_t(lmax, theta, phi)
    at *= np.sqrt(w)  # in place: A_w = W^½ A, so Aᵀ W A = A_wᵀ A_w
    gram = at @ at.T  # numpy dispatches a @ a.T to a symmetric rank-k update
    sqrt_w = np.sqrt(w)
    rhs = at @ (sqrt_w[:, None] * values)
    norm2 = (w[:, None] * values**2).sum(axis=0)
    if keep_design:
        return NormalEquations(lmax, gram, rhs, norm2, at, sqrt_w)
    return NormalEquations(lmax, gram, rhs, norm2)


def fitted_values(eq: NormalEquations, coeffs: NDArray[np.float64]) -> NDArray[np.float64]:
    """The fitted series at the samples, ``(N, C)``, from a kept design matrix.

    Parameters
    ----------
    eq : NormalEquations
        Assembled with ``keep_design=True``; all sample weights must be > 0.
    coeffs : ((eq.lmax+1)², C) float
        Standard order (as returned by :func:`solve_normal_equations`).
    """
    if eq.design_w is None or eq.sqrt_weights is None:
        raise ValueError("normal equations were assembled without keep_design=True")
    if np.any(eq.sqrt_weights <= 0):
        raise ValueError("fitted_values needs strictly positive sample weights")
    c_om = np.asarray(coeffs)[order_major_permutation(eq.lmax)]
    return (eq.design_w.T @ c_om) / eq.sqrt_weights[:, None]


def smoothing_penalty(lmax: int) -> NDArray[np.float64]:
    """``[L(L+1)]²`` for each order-major row, ``((Lmax+1)²,)`` float."""
    degree = degree_of_rows(lmax).astype(float)
    return (degree * (degree + 1.0)) ** 2


def solve_spd(
    matrix: NDArray[np.float64],
    rhs: NDArray[np.float64],
    *,
    rtol: float = 1e-13,
    maxiter: int = 200,
) -> NDArray[np.float64]:
    """Solve ``matrix @ X = rhs`` for a symmetric positive definite matrix.

    Jacobi-preconditioned conjugate gradients on every column at once; if any
    column has not reached ``‖r‖ ≤ rtol·‖b‖`` within ``maxiter`` iterations
    (an ill-conditioned system), falls back to a Cholesky solve.

    Parameters
    ----------
    matrix : (n, n) float
    rhs : (n, C) float

    Returns
    -------
    (n, C) float
    """
    dinv = 1.0 / np.diag(matrix)
    x = rhs * dinv[:, None]
    r = rhs - matrix @ x
    z = r * dinv[:, None]
    p = z.copy()
    rz = np.einsum("ic,ic->c", r, z)
    bnorm = np.maximum(np.linalg.norm(rhs, axis=0), np.finfo(float).tiny)
    for _ in range(maxiter):
        if np.all(np.linalg.norm(r, axis=0) <= rtol * bnorm):
            return x
        q = matrix @ p
        alpha = rz / np.where(rz == 0, 1.0, np.einsum("ic,ic->c", p, q))
        x += p * alpha
        r -= q * alpha
        z = r * dinv[:, None]
        rz_new = np.einsum("ic,ic->c", r, z)
        p = z + p * (rz_new / np.where(rz == 0, 1.0, rz))
        rz = rz_new
    if np.all(np.linalg.norm(r, axis=0) <= rtol * bnorm):
        return x
    factor = scipy.linalg.cho_factor(matrix, lower=False, check_finite=False)
    return scipy.linalg.cho_solve(factor, rhs, check_finite=False)


def solve_normal_equations(
    eq: NormalEquations, *, lmax: int | None = None, smoothing: float = DEFAULT_SMOOTHING
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Solve (a degree-truncated sub-problem of) assembled normal equations.

    Parameters
    ----------
    eq : NormalEquations
    lmax : int, optional
        Fit only degrees ≤ ``lmax`` ≤ ``eq.lmax`` (the Gram matrix of the
        truncated basis is a sub-block, so no re-assembly is needed).
    smoothing : float
        Tikhonov weight λ (≥ 0).

    Returns
    -------
    coeffs : ((lmax+1)², C) float
        In the standard order ``L² + L + K``.
    residual_rms : (C,) float
        Weighted RMS residual ``sqrt(Σ w (A c − f)²)`` (units of the values),
        from ``cᵀGc − 2cᵀb + Σ w f²``: cancellation limits it to ~1e-8 × the
        RMS of the values (use :func:`fitted_values` for exact residuals).
    """
    if smoothing < 0:
        raise ValueError(f"smoothing must be >= 0, got {smoothing}")
    lmax = eq.lmax if lmax is None else lmax
    if not 0 <= lmax <= eq.lmax:
        raise ValueError(f"lmax must be in 0..{eq.lmax}, got {lmax}")
    keep = degree_of_rows(eq.lmax) <= lmax
    gram = eq.gram[np.ix_(keep, keep)]
    rhs = eq.rhs[keep]
    penalty = smoothing * smoothing_penalty(eq.lmax)[keep]
    c_om = solve_spd(gram + np.diag(penalty), rhs)
    # Σ w (Ac − f)² = cᵀGc − 2cᵀb + Σ w f²
    res2 = np.einsum("ic,ic->c", c_om, gram @ c_om - 2.0 * rhs) + eq.weighted_norm2
    coeffs = np.empty((n_coefficients(lmax), rhs.shape[1]))
    coeffs[order_major_permutation(eq.lmax)[keep]] = c_om
    return coeffs, np.sqrt(np.clip(res2, 0.0, None))


def fit_sh(
    lmax: int,
    theta: ArrayLike,
    phi: ArrayLike,
    values: ArrayLike,
    weights: ArrayLike | None = None,
    *,
    smoothing: float = DEFAULT_SMOOTHING,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Least-squares SH coefficients of sampled values (see module docstring).

    Parameters
    ----------
    lmax : int
    theta, phi : (N,) float
        Parameter angles (radians).
    values : (N,) or (N, C) float
    weights : (N,) float, optional
        Sample weights, e.g. vertex areas (normalised internally).
    smoothing : float
        Tikhonov weight λ on ``[L(L+1)]² c²``.

    Returns
    -------
    coeffs : ((Lmax+1)², C) float
        Standard order ``L² + L + K``.
    residual_rms : (C,) float
        Weighted RMS residual at the samples.
    """
    eq = normal_equations(lmax, theta, phi, values, weights)
    return solve_normal_equations(eq, smoothing=smoothing)


__all__ = [
    "DEFAULT_SMOOTHING",
    "NormalEquations",
    "fit_sh",
    "fitted_values",
    "normal_equations",
    "smoothing_penalty",
    "solve_normal_equations",
    "solve_spd",
]
