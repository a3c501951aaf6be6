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
    spread,
    mu,
    bulk,
    orientation,
    with_strain,
    with_bending,
    with_gradient,
    scale,
    grads,
):  # pragma: no cover - compiled
    n = d.shape[2]
    strain = 0.0
    bending = 0.0
    inner = 0.0
    # the shell is y = c + scale (z − c): its derivative fields are scale × those of z in d
    for i in range(n):
        tx, ty, tz = scale * d[1, 0, i], scale * d[1, 1, i], scale * d[1, 2, i]
        px, py, pz = scale * d[2, 0, i], scale * d[2, 1, i], scale * d[2, 2, i]
        cx = ty * pz - tz * py
        cy = tz * px - tx * pz
        cz = tx * py - ty * px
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
            lx, ly, lz = scale * d[3, 0, i], scale * d[3, 1, i], scale * d[3, 2, i]
            mx, my, mz = scale * d[4, 0, i], scale * d[4, 1, i], scale * d[4, 2, i]
            nx, ny, nz = scale * d[5, 0, i], scale * d[5, 1, i], scale * d[5, 2, i]
            lp = lx * ax + ly * ay + lz * az
            mp = mx * ax + my * ay + mz * az
            np_ = nx * ax + ny * ay + nz * az
            inv_w = 1.0 / W
            H = -0.5 * (E * np_ + G * lp - 2.0 * F * mp) * inv_w * inv_w * inv_w
            diff = H - c0[i]
            k = bend_w[i]
            # spread: the shape-independent part of a node that mixes phases of different
            # C0 (mechanics.step_fields, "activity edge"); it scales with the area only
            t = spread[i]
            bending += 0.25 * k * (diff * diff + t) * W
            if with_gradient:
                g_num = -0.25 * k * diff * inv_w * inv_w  # ∂e/∂H · ∂H/∂num
                # ∂e/∂W · ∂W/∂det
                half_gw = (0.5 * k * diff * (0.25 * diff - 1.5 * H) + 0.125 * k * t) * inv_w
                dE += g_num * np_ + half_gw * G
                dF += -2.0 * (g_num * mp + half_gw * F)
                dG += g_num * lp + half_gw * E
                g_l = g_num * G
                g_m = -2.0 * g_num * F
                g_n = g_num * E
                gax = g_l * lx + g_m * mx + g_n * nx
                gay = g_l * ly + g_m * my + g_n * ny
                gaz = g_l * lz + g_m * mz + g_n * nz
                # Σ ∂E/∂(D y) · D y over the curvature slots: g_l a · S_θθ = g_l lp, ...
                inner += g_l * lp + g_m * mp + g_n * np_
                # written as ∂E/∂(D z) = scale ∂E/∂(D y)
                grads[3, 0, i] = scale * g_l * ax
                grads[3, 1, i] = scale * g_l * ay
                grads[3, 2, i] = scale * g_l * az
                grads[4, 0, i] = scale * g_m * ax
                grads[4, 1, i] = scale * g_m * ay
                grads[4, 2, i] = scale * g_m * az
                grads[5, 0, i] = scale * g_n * ax
                grads[5, 1, i] = scale * g_n * ay
                grads[5, 2, i] = scale * g_n * az
        if with_gradient:
            # a = s (S_θ × S_φ): ∂(g_a·a)/∂S_θ = s S_φ × g_a, ∂/∂S_φ = s g_a × S_θ
            s = orientation
            g0x = s * (py * gaz - pz * gay) + 2.0 * dE * tx + dF * px
            g0y = s * (pz * gax - px * gaz) + 2.0 * dE * ty + dF * py
            g0z = s * (px * gay - py * gax) + 2.0 * dE * tz + dF * pz
            g1x = s * (gay * tz - gaz * ty) + dF * tx + 2.0 * dG * px
            g1y = s * (gaz * tx - gax * tz) + dF * ty + 2.0 * dG * py
            g1z = s * (gax * ty - gay * tx) + dF * tz + 2.0 * dG * pz
            inner += g0x * tx + g0y * ty + g0z * tz + g1x * px + g1y * py + g1z * pz
            grads[1, 0, i] = scale * g0x
            grads[1, 1, i] = scale * g0y
            grads[1, 2, i] = scale * g0z
            grads[2, 0, i] = scale * g1x
            grads[2, 1, i] = scale * g1y
            grads[2, 2, i] = scale * g1z
    # inner = Σ ∂E/∂(D y)·(D y) = scale Σ ∂E/∂(D y)·(D z): the chain rule through the scale
    return strain, bending, inner


def shell_terms(
    d: NDArray[np.float64],
    node_fields: tuple[NDArray[np.float64], ...],
    moduli: tuple[float, float],
    orientation: int,
    *,
    strain: bool,
    bending: bool,
    gradient: bool,
    scale: float = 1.0,
) -> tuple[float, float, NDArray[np.float64] | None, float]:
    """Strain and bending energy and their grid gradients of one shell.

    The shell is ``y = c + scale (z − c)`` for the surface ``z`` whose derivatives are ``d``
    (``scale`` = 1: ``z`` itself), so :meth:`ShellEnergy.at_volume` needs no scaled copy.

    Parameters
    ----------
    d : (6, 3, nθ, nφ) float
        Grid values of the derivatives ``(z, z_θ, z_φ, z_θθ, z_θφ, z_φφ)`` (the value slot
        is not read).
    node_fields : tuple of eight (nθ, nφ) float
        ``ḡ⁻¹`` entries over det ḡ (Ḡ, −2F̄, Ē)/det ḡ, 1/det ḡ, the strain weights
        h·dA0·scale (µm³), the bending weights k_b·dθdφ (Pa·µm³), C0 (1/µm) and the
        curvature spread t (1/µm²): the bending density is ``k/4 ((H − C0)² + t)``.
    moduli : (float, float)
        μ and K (Pa).
    orientation : {+1, −1}
        Sign that makes ``S_θ × S_φ`` outward.
    strain, bending, gradient : bool
        Which terms, and whether to fill the gradient.
    scale : float
        Factor of the derivative fields (see above).

    Returns
    -------
    strain, bending : float
        Energies of ``y`` (Pa·µm³).
    grads : (6, 3, nθ, nφ) float or None
        ``∂E/∂(D z)`` for ``D`` in ``(θ, φ, θθ, θφ, φφ)`` in slots 1–5; slot 0 (the value,
        on which E does not depend) is zero, for the caller to add to.
    inner : float
        ``Σ ∂E/∂(D y) · (D y)`` over nodes and slots (Pa·µm³): the derivative of E along
        the scale, times ``scale``.
    """
    shape = d.shape[2:]
    flat = np.ascontiguousarray(d).reshape(6, 3, -1)
    n = flat.shape[2]
    fields = [np.ascontiguousarray(f, dtype=np.float64).reshape(n) for f in node_fields]
    if not gradient:
        grads = np.empty((6, 3, 1))
    else:
        # every slot is written when bending is on; without it the curvature slots stay zero
        grads = np.empty((6, 3, n)) if bending else np.zeros((6, 3, n))
        grads[0] = 0.0
    s, b, inner = _shell_terms(
        flat,
        *fields,
        float(moduli[0]),
        float(moduli[1]),
        float(orientation),
        strain,
        bending,
        gradient,
        float(scale),
        grads,
    )
    out = grads.reshape(6, 3, *shape) if gradient else None
    return float(s), float(b), out, float(inner)


@numba.njit(cache=True, boundscheck=False, nogil=True, fastmath=_FAST)
def _volume_sum(d, centre, weights):  # pragma: no cover - compiled
    total = 0.0
    for i in range(d.shape[2]):
        tx, ty, tz = d[1, 0, i], d[1, 1, i], d[1, 2, i]
        px, py, pz = d[2, 0, i], d[2, 1, i], d[2, 2, i]
        ox, oy, oz = d[0, 0, i] - centre[0], d[0, 1, i] - centre[1], d[0, 2, i] - centre[2]
        total += weights[i] * (
            ox * (ty * pz - tz * py) + oy * (tz * px - tx * pz) + oz * (tx * py - ty * px)
        )
    return total


@numba.njit(cache=True, boundscheck=False, nogil=True, fastmath=_FAST)
def _add_volume_gradient(d, centre, scale, weights, grads):  # pragma: no cover - compiled
    for i in range(d.shape[2]):
        # y = c + scale (z − c) and its first derivatives
        vx = centre[0] + scale * (d[0, 0, i] - centre[0])
        vy = centre[1] + scale * (d[0, 1, i] - centre[1])
        vz = centre[2] + scale * (d[0, 2, i] - centre[2])
        tx, ty, tz = scale * d[1, 0, i], scale * d[1, 1, i], scale * d[1, 2, i]
        px, py, pz = scale * d[2, 0, i], scale * d[2, 1, i], scale * d[2, 2, i]
        w = weights[i]
        # ∂(y·(y_θ × y_φ))/∂y = y_θ × y_φ, /∂y_θ = y_φ × y, /∂y_φ = y × y_θ
        grads[0, 0, i] += w * (ty * pz - tz * py)
        grads[0, 1, i] += w * (tz * px - tx * pz)
        grads[0, 2, i] += w * (tx * py - ty * px)
        grads[1, 0, i] += w * (py * vz - pz * vy)
        grads[1, 1, i] += w * (pz * vx - px * vz)
        grads[1, 2, i] += w * (px * vy - py * vx)
        grads[2, 0, i] += w * (vy * tz - vz * ty)
        grads[2, 1, i] += w * (vz * tx - vx * tz)
        grads[2, 2, i] += w * (vx * ty - vy * tx)


def volume_sum(
    d: NDArray[np.float64], centre: NDArray[np.float64], weights: NDArray[np.float64]
) -> float:
    """``Σ w (z − c)·(z_θ × z_φ)`` over the nodes (µm³ up to the factor ±1/3).

    Parameters
    ----------
    d : (≥3, 3, nθ, nφ) float
        Value, θ and φ derivative of ``z`` in the first three slots.
    centre : (3,) float
    weights : (nθ, nφ) float
        Quadrature weights of dθ dφ.
    """
    n = d.shape[2] * d.shape[3]
    flat = np.ascontiguousarray(d[:3]).reshape(3, 3, n)
    return float(_volume_sum(flat, np.asarray(centre, dtype=float), weights.reshape(n)))


def add_volume_gradient(
    d: NDArray[np.float64],
    centre: NDArray[np.float64],
    scale: float,
    weights: NDArray[np.float64],
    grads: NDArray[np.float64],
) -> None:
    """Add ``w ∂(y·(y_θ × y_φ))/∂(y, y_θ, y_φ)`` of ``y = c + scale (z − c)`` to ``grads[:3]``.

    Parameters
    ----------
    d : (≥3, 3, nθ, nφ) float
        Value, θ and φ derivative of ``z``.
    centre : (3,) float
    scale : float
    weights : (nθ, nφ) float
        Per-node factors (the dθ dφ weights times the chain-rule coefficient).
    grads : (≥3, 3, nθ, nφ) float, C-contiguous
        Updated in place.
    """
    n = d.shape[2] * d.shape[3]
    flat = np.ascontiguousarray(d[:3]).reshape(3, 3, n)
    _add_volume_gradient(
        flat,
        np.asarray(centre, dtype=float),
        float(scale),
        weights.reshape(n),
        grads.reshape(-1, 3, n),
    )
