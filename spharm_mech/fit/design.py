"""Dense SH design matrices for least-squares fits at scattered points, fast.

:func:`spharm_mech.sh.basis.real_sh` builds the same matrix in the flat
coefficient order ``L² + L + K``; it evaluates ``cos``/``sin`` on the full
``(N, (Lmax+1)²)`` array and gathers Legendre values with strided fancy
indexing, which costs ~1.5 s at Lmax = 36 on 10k points. Here the matrix is
built *transposed* and in **order-major** row order (all degrees of K = 0, then
K = +1, K = −1, ...), where every row block is one contiguous Legendre column
times one trigonometric row: ~50× less work. A least-squares problem does not
care about the order of its unknowns; :func:`order_major_permutation` maps
back to the project's order.

The basis is the project's (:mod:`spharm_mech.conventions`): 4π-normalised
``P̄_L|K|(cos θ)`` with ``cos(Kφ)`` for K ≥ 0 and ``sin(|K|φ)`` for K < 0, no
Condon–Shortley phase; tests check equality with ``real_sh``.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from spharm_mech.conventions import coefficient_index, n_coefficients


@lru_cache(maxsize=16)
def order_major_permutation(lmax: int) -> NDArray[np.int64]:
    """Flat index ``L² + L + K`` of each row of the order-major design matrix.

    Rows are ordered K = 0 (L = 0..Lmax), then for m = 1..Lmax: K = +m
    (L = m..Lmax) and K = −m (L = m..Lmax).

    Returns
    -------
    ((Lmax+1)²,) int
        ``perm[i]`` is the standard index of order-major row i, so
        ``c_standard[perm] = c_order_major``.
    """
    parts = [coefficient_index(np.arange(lmax + 1), 0)]
    for m in range(1, lmax + 1):
        degrees = np.arange(m, lmax + 1)
        parts += [coefficient_index(degrees, m), coefficient_index(degrees, -m)]
    perm = np.concatenate(parts).astype(np.int64)
    perm.setflags(write=False)
    return perm


def _legendre_blocks(
    lmax: int, cos_theta: NDArray[np.float64], sin_theta: NDArray[np.float64]
) -> list[NDArray[np.float64]]:
    """4π-normalised ``P̄_Lm`` per order m as contiguous ``(Lmax+1−m, N)`` blocks.

    Same recursions as :func:`spharm_mech.sh.basis.legendre` (sectoral seed,
    then the stable three-term recursion in L), in a cache-friendly layout.
    """
    x, u = cos_theta, sin_theta
    blocks = []
    sectoral = np.ones_like(x)
    for m in range(lmax + 1):
        if m == 1:
            sectoral = np.sqrt(3.0) * u
        elif m >= 2:
            sectoral = np.sqrt((2.0 * m + 1.0) / (2.0 * m)) * u * sectoral
        block = np.empty((lmax + 1 - m, x.size))
        block[0] = sectoral
        if m + 1 <= lmax:
            block[1] = np.sqrt(2.0 * m + 3.0) * x * sectoral
        for L in range(m + 2, lmax + 1):
            a = np.sqrt((2.0 * L - 1.0) * (2.0 * L + 1.0) / ((L - m) * (L + m)))
            b = np.sqrt(
                (2.0 * L + 1.0)
                * (L + m - 1.0)
                * (L - m - 1.0)
                / ((L - m) * (L + m) * (2.0 * L - 3.0))
            )
            block[L - m] = a * x * block[L - m - 1] - b * block[L - m - 2]
        blocks.append(block)
    return blocks


def design_matrix_t(lmax: int, theta: ArrayLike, phi: ArrayLike) -> NDArray[np.float64]:
    """Transposed SH design matrix in order-major row order.

    Parameters
    ----------
    lmax : int
    theta, phi : (N,) float
        Polar angle in [0, π] and azimuth (radians).

    Returns
    -------
    ((Lmax+1)², N) float
        Row i is ``y_LK`` at every point for ``L² + L + K = perm[i]`` with
        ``perm = order_major_permutation(lmax)``.
    """
    theta = np.ravel(np.asarray(theta, dtype=float))
    phi = np.ravel(np.asarray(phi, dtype=float))
    blocks = _legendre_blocks(lmax, np.cos(theta), np.sin(theta))
    out = np.empty((n_coefficients(lmax), theta.size))
    row = lmax + 1
    out[:row] = blocks[0]
    for m in range(1, lmax + 1):
        n = lmax + 1 - m
        np.multiply(blocks[m], np.cos(m * phi), out=out[row : row + n])
        np.multiply(blocks[m], np.sin(m * phi), out=out[row + n : row + 2 * n])
        row += 2 * n
    return out


def design_matrix(lmax: int, theta: ArrayLike, phi: ArrayLike) -> NDArray[np.float64]:
    """SH design matrix ``(N, (Lmax+1)²)`` in the standard order ``L² + L + K``.

    Equal to ``real_sh(lmax, theta, phi)["y"]``, built via :func:`design_matrix_t`.
    """
    at = design_matrix_t(lmax, theta, phi)
    out = np.empty((at.shape[1], at.shape[0]))
    out[:, order_major_permutation(lmax)] = at.T
    return out


def degree_of_rows(lmax: int) -> NDArray[np.int64]:
    """Degree L of each order-major row, ``((Lmax+1)²,)`` int."""
    perm = order_major_permutation(lmax)
    return np.floor(np.sqrt(perm)).astype(np.int64)


__all__ = ["degree_of_rows", "design_matrix", "design_matrix_t", "order_major_permutation"]
