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


# -- mirror-symmetric series: half the φ grid, two real series per FFT ------------------------
#
# Under the sagittal mirror φ → −φ each field is even (a cos series) or odd (a sin series),
# and so is each of its derivatives (a φ derivative flips the parity). An even series a and
# an odd series b share one half-spectrum X_K = s_K (a_K − i b_K); its irfft h is their sum,
# and h(φ) ± h(−φ) separates them again. So a mirror synthesis needs one FFT per pair of
# outputs instead of one per output, and only the nodes φ ∈ [0, π] are kept.


@numba.njit(cache=True, boundscheck=False, nogil=True)
def fill_mirror_spectrum(
    sums, pairs, slot, phi_order, field_even, scale, out
):  # pragma: no cover - compiled
    """Half-spectra of the output pairs of a mirror-symmetric synthesis.

    Parameters
    ----------
    sums : (T, K, nθ, F) float
        Legendre sums per θ-derivative slot of each field's cos (even field) or sin (odd
        field) coefficients.
    pairs : (P, 2) int
        Flat output indices ``i·F + f`` (derivative i, field f) of an even and an odd
        output sharing one spectrum (−1: none).
    slot, phi_order : (D,) int
        Row of ``sums`` and φ order of each derivative.
    field_even : (F,) bool
        Parity of each field's values.
    scale : (K,) float
    out : (P, nθ, M) complex, M ≥ K
    """
    n_pairs, n_theta, m = out.shape
    n_f = field_even.shape[0]
    n_k = scale.shape[0]
    for q in range(n_pairs):
        # each side's amplitude is c_K × (its sum): c = 1, ±K or −K² by the φ order, the
        # sign of a φ derivative's cos ↔ sin swap (d/dφ a cos = −K a sin, b sin → K b cos)
        factor = np.zeros((2, n_k))
        rows = np.zeros((2, 2), dtype=np.int64)  # (slot, field) per side
        for side in range(2):
            idx = pairs[q, side]
            if idx < 0:
                continue
            i = idx // n_f
            f = idx - i * n_f
            rows[side, 0] = slot[i]
            rows[side, 1] = f
            p = phi_order[i]
            for k in range(n_k):
                c = 1.0
                if p == 1:
                    c = -float(k) if field_even[f] else float(k)
                elif p == 2:
                    c = -float(k * k)
                # the irfft of X_K = s_K (a_K − i b_K) is Σ a cos + b sin
                factor[side, k] = c * scale[k] * (1.0 if side == 0 else -1.0)
        te, fe = rows[0, 0], rows[0, 1]
        to, fo = rows[1, 0], rows[1, 1]
        for j in range(n_theta):
            for k in range(n_k):
                a = factor[0, k] * sums[te, k, j, fe]
                b = factor[1, k] * sums[to, k, j, fo]
                out[q, j, k] = complex(a, b)
            for k in range(n_k, m):
                out[q, j, k] = 0.0


@numba.njit(cache=True, boundscheck=False, nogil=True)
def split_mirror_pairs(h, pairs, out):  # pragma: no cover - compiled
    """Even and odd outputs on φ ∈ [0, π] from the irfft ``h`` (P, nθ, n) of each pair.

    ``out`` is (D·F, nθ, n/2 + 1): ``(h(φ) + h(−φ))/2`` to the even output,
    ``(h(φ) − h(−φ))/2`` to the odd one (zero on the mirror plane).
    """
    n_pairs, n_theta, n = h.shape
    half = out.shape[2]
    for q in range(n_pairs):
        e = pairs[q, 0]
        o = pairs[q, 1]
        for j in range(n_theta):
            row = h[q, j]
            if e >= 0:
                target = out[e, j]
                target[0] = row[0]
                target[half - 1] = row[half - 1]
                for k in range(1, half - 1):
                    target[k] = 0.5 * (row[k] + row[n - k])
            if o >= 0:
                target = out[o, j]
                target[0] = 0.0
                target[half - 1] = 0.0
                for k in range(1, half - 1):
                    target[k] = 0.5 * (row[k] - row[n - k])


@numba.njit(cache=True, boundscheck=False, nogil=True)
def join_mirror_pairs(g, pairs, out):  # pragma: no cover - compiled
    """Transpose of :func:`split_mirror_pairs` after the half-grid weights: the full-period
    sequence ``u`` (P, nθ, n) whose rfft gives each pair's cos (even) and sin (odd) sums.

    ``g`` (D·F, nθ, n/2 + 1) are gradients on the half grid that already count each node
    off the mirror plane twice; ``u`` spreads them evenly (oddly) over φ and −φ.
    """
    n_pairs, n_theta, n = out.shape
    half = g.shape[2]
    for q in range(n_pairs):
        e = pairs[q, 0]
        o = pairs[q, 1]
        for j in range(n_theta):
            for k in range(half):
                plane = k == 0 or 2 * k == n
                ge = g[e, j, k] if e >= 0 else 0.0
                go = g[o, j, k] if o >= 0 and not plane else 0.0
                if plane:
                    out[q, j, k] = ge
                else:
                    out[q, j, k] = 0.5 * (ge + go)
                    out[q, j, n - k] = 0.5 * (ge - go)


@numba.njit(cache=True, boundscheck=False, nogil=True)
def gather_mirror_spectrum(
    spectrum, pairs, slot, phi_order, field_even, out
):  # pragma: no cover - compiled
    """Transpose of :func:`fill_mirror_spectrum` without the scale.

    ``spectrum`` (P, nθ, M) is the rfft of :func:`join_mirror_pairs`; ``out`` (T, K, nθ, F)
    is zeroed by the caller and accumulates each field's cos (even) or sin (odd) sums.
    """
    n_pairs, n_theta, _ = spectrum.shape
    n_f = field_even.shape[0]
    n_k = out.shape[1]
    for q in range(n_pairs):
        for side in range(2):
            idx = pairs[q, side]
            if idx < 0:
                continue
            i, f = idx // n_f, idx % n_f
            t = slot[i]
            p = phi_order[i]
            for j in range(n_theta):
                for k in range(n_k):
                    x = spectrum[q, j, k]
                    if side == 0:
                        a, b = _phi_derivative(x.real, 0.0, float(k), p, -1.0)
                    else:
                        a, b = _phi_derivative(0.0, -x.imag, float(k), p, -1.0)
                    out[t, k, j, f] += a if field_even[f] else b


def mirror_pairs(
    derivatives: tuple[tuple[int, int], ...], field_even: tuple[bool, ...]
) -> np.ndarray:
    """(P, 2) flat output indices ``i·F + f``: even outputs paired with odd ones (−1: none)."""
    n_f = len(field_even)
    even, odd = [], []
    for i, (_, p) in enumerate(derivatives):
        for f, is_even in enumerate(field_even):
            (even if is_even == (p % 2 == 0) else odd).append(i * n_f + f)
    n_pairs = max(len(even), len(odd))
    even += [-1] * (n_pairs - len(even))
    odd += [-1] * (n_pairs - len(odd))
    return np.array([even, odd], dtype=np.int64).T.copy()
