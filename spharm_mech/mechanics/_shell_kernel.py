"""Compiled per-node shell energy (Eq. 2–4) and its grid gradient, in one pass over memory.

The numpy formulation of :meth:`ShellEnergy._grid_terms` made ~60 passes over (3, nθ, nφ)
temporaries; at L = 36 (111 × 224 nodes) that was 3.5 ms of the 8.9 ms energy + gradient
on this 2-core machine, more than the transforms. One fused numba loop reads the five
derivative fields once and writes the gradient once (1.7 ms against 3.5 ms in the same
process, see docs/architecture.md, "Solver"). The formulas are those of the module docstring of
:mod:`spharm_mech.mechanics.energy`; FD gradient tests and closed forms check them.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

# no 'nnan'/'ninf': a folded grid must still give a non-finite energy the solver can see
_FAST = {"nsz", "arcp", "contract", "reassoc"}


@numba.njit(cache=True, boundscheck=False, nogil=True, fastmath=_FAST)
def _shell_terms(
    d,
    inv_e,
    inv_f,
    inv_g,
    inv_det0,
    strain_w,
    bend_w,
    c0,
    mu,
    bulk,
    orientation,
    with_strain,
    with_bending,
    with_gradient,
    grads,
    cross,
):  # pragma: no cover - compiled
    n = d.shape[2]
    strain = 0.0
    bending = 0.0
    for i in range(n):
        tx, ty, tz = d[1, 0, i], d[1, 1, i], d[1, 2, i]
        px, py, pz = d[2, 0, i], d[2, 1, i], d[2, 2, i]
        cx = ty * pz - tz * py
        cy = tz * px - tx * pz
        cz = tx * py - ty * px
        cross[0, i] = cx
        cross[1, i] = cy
        cross[2, i] = cz
        E = tx * tx + ty * ty + tz * tz
        F = tx * px + ty * py + tz * pz
        G = px * px + py * py + pz * pz
        det = E * G - F * F
        dE = 0.0
        dF = 0.0
        dG = 0.0
        if with_strain:
            trace = inv_e[i] * E + inv_f[i] * F + inv_g[i] * G
            J = math.sqrt(det * inv_det0[i])
            root = np.cbrt(J)
            j23 = 1.0 / (root * root)
            i1 = j23 * (trace + 1.0)
            w = strain_w[i]
            strain += w * (0.5 * mu * (i1 - 3.0) + 0.5 * bulk * (J - 1.0) * (J - 1.0))
            if with_gradient:
                w_trace = 0.5 * mu * j23 * w
                w_j = ((-mu / 3.0) * i1 / J + bulk * (J - 1.0)) * w * J / (2.0 * det)
                dE = w_trace * inv_e[i] + w_j * G
                dF = w_trace * inv_f[i] - 2.0 * w_j * F
                dG = w_trace * inv_g[i] + w_j * E
        gax = 0.0
        gay = 0.0
        gaz = 0.0
        if with_bending:
            ax, ay, az = orientation * cx, orientation * cy, orientation * cz
            W = math.sqrt(det)
            lp = d[3, 0, i] * ax + d[3, 1, i] * ay + d[3, 2, i] * az
            mp = d[4, 0, i] * ax + d[4, 1, i] * ay + d[4, 2, i] * az
            np_ = d[5, 0, i] * ax + d[5, 1, i] * ay + d[5, 2, i] * az
            inv_w = 1.0 / W
            H = -0.5 * (E * np_ + G * lp - 2.0 * F * mp) * inv_w * inv_w * inv_w
            diff = H - c0[i]
            k = bend_w[i]
            bending += 0.25 * k * diff * diff * W
            if with_gradient:
                g_num = -0.25 * k * diff * inv_w * inv_w  # ∂e/∂H · ∂H/∂num
                half_gw = 0.5 * k * diff * (0.25 * diff - 1.5 * H) * inv_w  # ∂e/∂W · ∂W/∂det
                dE += g_num * np_ + half_gw * G
                dF += -2.0 * (g_num * mp + half_gw * F)
                dG += g_num * lp + half_gw * E
                g_l = g_num * G
                g_m = -2.0 * g_num * F
                g_n = g_num * E
                gax = g_l * d[3, 0, i] + g_m * d[4, 0, i] + g_n * d[5, 0, i]
                gay = g_l * d[3, 1, i] + g_m * d[4, 1, i] + g_n * d[5, 1, i]
                gaz = g_l * d[3, 2, i] + g_m * d[4, 2, i] + g_n * d[5, 2, i]
                grads[2, 0, i] = g_l * ax
                grads[2, 1, i] = g_l * ay
                grads[2, 2, i] = g_l * az
                grads[3, 0, i] = g_m * ax
                grads[3, 1, i] = g_m * ay
                grads[3, 2, i] = g_m * az
                grads[4, 0, i] = g_n * ax
                grads[4, 1, i] = g_n * ay
                grads[4, 2, i] = g_n * az
        if with_gradient:
            # a = s (S_θ × S_φ): ∂(g_a·a)/∂S_θ = s S_φ × g_a, ∂/∂S_φ = s g_a × S_θ
            s = orientation
            grads[0, 0, i] = s * (py * gaz - pz * gay) + 2.0 * dE * tx + dF * px
            grads[0, 1, i] = s * (pz * gax - px * gaz) + 2.0 * dE * ty + dF * py
            grads[0, 2, i] = s * (px * gay - py * gax) + 2.0 * dE * tz + dF * pz
            grads[1, 0, i] = s * (gay * tz - gaz * ty) + dF * tx + 2.0 * dG * px
            grads[1, 1, i] = s * (gaz * tx - gax * tz) + dF * ty + 2.0 * dG * py
            grads[1, 2, i] = s * (gax * ty - gay * tx) + dF * tz + 2.0 * dG * pz
    return strain, bending


def shell_terms(
    d: NDArray[np.float64],
    node_fields: tuple[NDArray[np.float64], ...],
    moduli: tuple[float, float],
    orientation: int,
    *,
    strain: bool,
    bending: bool,
    gradient: bool,
) -> tuple[float, float, NDArray[np.float64] | None, NDArray[np.float64]]:
    """Strain and bending energy, their grid gradients and ``S_θ × S_φ`` of one shell.

    Parameters
    ----------
    d : (6, 3, nθ, nφ) float
        Grid values of the derivatives ``(S, S_θ, S_φ, S_θθ, S_θφ, S_φφ)``.
    node_fields : tuple of seven (nθ, nφ) float
        ``ḡ⁻¹`` entries over det ḡ (Ḡ, −2F̄, Ē)/det ḡ, 1/det ḡ, the strain weights
        h·dA0·scale (µm³), the bending weights k_b·dθdφ (Pa·µm³) and C0 (1/µm).
    moduli : (float, float)
        μ and K (Pa).
    orientation : {+1, −1}
        Sign that makes ``S_θ × S_φ`` outward.
    strain, bending, gradient : bool
        Which terms, and whether to fill the gradient.

    Returns
    -------
    strain, bending : float
        Energies (Pa·µm³).
    grads : (5, 3, nθ, nφ) float or None
        ``∂E/∂(D S)`` for ``D`` in ``(θ, φ, θθ, θφ, φφ)``.
    cross : (3, nθ, nφ) float
        ``S_θ × S_φ`` (for the enclosed volume).
    """
    shape = d.shape[2:]
    flat = np.ascontiguousarray(d).reshape(6, 3, -1)
    n = flat.shape[2]
    fields = [np.ascontiguousarray(f, dtype=np.float64).reshape(n) for f in node_fields]
    # every slot is written when bending is on; without it the curvature slots stay zero
    if not gradient:
        grads = np.empty((5, 3, 1))
    else:
        grads = np.empty((5, 3, n)) if bending else np.zeros((5, 3, n))
    cross = np.empty((3, n))
    s, b = _shell_terms(
        flat,
        *fields,
        float(moduli[0]),
        float(moduli[1]),
        float(orientation),
        strain,
        bending,
        gradient,
        grads,
        cross,
    )
    out = grads.reshape(5, 3, *shape) if gradient else None
    return float(s), float(b), out, cross.reshape(3, *shape)
