"""Compiled passes between the per-order Legendre sums and the FFT half-spectra.

:meth:`SHGrid.synthesize_stack` turns the Legendre sums ``(K, nθ, 2F)`` of each θ-derivative
order into the irfft half-spectrum ``(D, F, nθ, nφ/2+1)`` of each requested derivative (φ
derivatives are factors of K); the adjoint gathers an rfft half-spectrum back into sums per
θ order. In numpy that was a zero fill, a strided transpose into the real and imaginary
parts of each derivative and a scaling pass (1.0 ms of the 2.7 ms synthesis at L = 36, on
111 × 224 nodes, against 1.3 ms for the FFT itself); one loop writes each spectrum entry once
(docs/architecture.md, "Solver").
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def _phi_derivative(a, b, k, order, sign):  # pragma: no cover - compiled
    """(a, b) of order-``order`` φ derivative (sign 1) or of its transpose (sign −1)."""
    if order == 1:
        return sign * k * b, -sign * k * a
    if order == 2:
        return -k * k * a, -k * k * b
    return a, b


@numba.njit(cache=True, boundscheck=False, nogil=True)
def fill_spectrum(sums, slot, phi_order, scale, out):  # pragma: no cover - compiled
    """Half-spectra of the derivatives from the Legendre sums.

    Parameters
    ----------
    sums : (T, K, nθ, 2F) float
        Legendre sums per θ-derivative slot: cos amplitudes in ``[..., :F]``, sin in ``[..., F:]``.
    slot, phi_order : (D,) int
        Row of ``sums`` and φ-derivative order of each output derivative.
    scale : (K,) float
        irfft factors of the cos/sin amplitudes (``n`` for K = 0, ``n/2`` otherwise).
    out : (D, F, nθ, M) complex, M ≥ K
        Written in full (zero above K).
    """
    n_d, n_f, n_theta, m = out.shape
    n_k = scale.shape[0]
    for i in range(n_d):
        t = slot[i]
        p = phi_order[i]
        for f in range(n_f):
            for j in range(n_theta):
                for k in range(n_k):
                    a = sums[t, k, j, f]
                    b = sums[t, k, j, n_f + f]
                    # d/dφ (a cos Kφ + b sin Kφ) = K b cos Kφ − K a sin Kφ
                    a, b = _phi_derivative(a, b, float(k), p, 1.0)
                    # f = Σ a cos Kφ + b sin Kφ = irfft of X_K = s_K (a_K − i b_K)
                    out[i, f, j, k] = complex(a * scale[k], -b * scale[k])
                for k in range(n_k, m):
                    out[i, f, j, k] = 0.0


@numba.njit(cache=True, boundscheck=False, nogil=True)
def gather_spectrum(spectrum, slot, phi_order, out):  # pragma: no cover - compiled
    """Transpose of :func:`fill_spectrum` without the scale: rfft half-spectra → sums.

    Parameters
    ----------
    spectrum : (D, F, nθ, M) complex
        rfft of the grid gradients along φ; entries ``k < K`` are read.
    slot, phi_order : (D,) int
        As in :func:`fill_spectrum`.
    out : (T, K, nθ, 2F) float
        Zeroed by the caller; ``Σ_k g cos Kφ_k = Re X_K`` and ``Σ_k g sin Kφ_k = −Im X_K``
        accumulate per θ slot (cos in ``[..., :F]``, sin in ``[..., F:]``).
    """
    n_d, n_f, n_theta, _ = spectrum.shape
    n_k = out.shape[1]
    for i in range(n_d):
        t = slot[i]
        p = phi_order[i]
        for f in range(n_f):
            for j in range(n_theta):
                for k in range(n_k):
                    x = spectrum[i, f, j, k]
                    a = x.real
                    b = -x.imag
                    a, b = _phi_derivative(a, b, float(k), p, -1.0)  # its transpose
                    out[t, k, j, f] += a
                    out[t, k, j, n_f + f] += b


def slots(derivatives: tuple[tuple[int, int], ...]) -> tuple[list[int], np.ndarray, np.ndarray]:
    """θ orders in use, and the slot and φ order of each ``(θ order, φ order)`` pair."""
    orders = sorted({t for t, _ in derivatives})
    slot = np.array([orders.index(t) for t, _ in derivatives], dtype=np.int64)
    phi_order = np.array([p for _, p in derivatives], dtype=np.int64)
    return orders, slot, phi_order
