"""Area-equalising relaxation of a spherical map, fold-over free by construction.

Energy
    With ``d_t = det(x_a, x_b, x_c)`` (six times the signed volume of the
    tetrahedron (0, a, b, c); for small triangles on the unit sphere twice
    their area), ``D = Σ d_t``, and the mesh's relative areas
    ``w_t = A_t / Σ A``, we minimise the authalic energy

        E_area = Σ_t w_t · log²( (d_t / D) / w_t ),

    the area-weighted mean squared log area ratio: zero iff every triangle
    gets its mesh share of the sphere, symmetric in over/under-sampling, and
    a barrier (→ ∞) as any ``d_t → 0⁺``. Optionally a small multiple of the
    conformal energy ``½ tr(XᵀLX)/4π − 1`` (cotangent Laplacian of the mesh;
    zero for a conformal map) keeps triangles from shearing, because the
    area-preserving maps form a huge family and pure area descent is free to
    wander among them.

Optimiser
    Riemannian L-BFGS on the product of spheres: gradients are projected on
    each vertex's tangent plane, the retraction renormalises each vertex,
    and the initial inverse Hessian is a Sobolev preconditioner
    ``(L⁺ + M)⁻¹`` (clamped cotangent Laplacian plus normalised mass; LU
    factorised once) which moves whole regions at a time, so the global
    redistribution of area needed for elongated shapes takes tens to a few
    hundred iterations rather than thousands.

Fold-over guard
    Every trial step is accepted only if all ``d_t > 0`` (no flipped
    triangle) and the signed solid angles still sum to 4π (the covering
    degree stays 1, so the map stays a bijection), and the Armijo condition
    holds; otherwise the step is halved (backtracking). The barrier makes
    ``d_t → 0`` expensive, so backtracking is rarely triggered by flips.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ._geometry import (
    FloatArray,
    IntArray,
    clamp_positive,
    corner_incidence,
    cotangent_weights,
    cross,
    face_areas,
    factor_spd,
    laplacian,
    solid_angles,
    vertex_areas,
)


@dataclass(frozen=True)
class RelaxInfo:
    """Diagnostics of :func:`relax_area`.

    Attributes
    ----------
    iterations : int
        Accepted L-BFGS steps.
    energy_initial, energy_final : float
        Total energy before and after.
    area_energy_final : float
        The authalic part ``E_area`` at the end.
    backtracks : int
        Total step halvings.
    rejected_for_flips : int
        Trial steps rejected because a triangle would flip or the covering
        degree would change.
    stop_reason : str
    """

    iterations: int
    energy_initial: float
    energy_final: float
    area_energy_final: float
    backtracks: int
    rejected_for_flips: int
    stop_reason: str


class _Energy:
    """Energy, gradient and validity test on a fixed mesh (precomputed operators)."""

    def __init__(self, verts: FloatArray, faces: IntArray, conformal_weight: float) -> None:
        self.faces = faces
        area = face_areas(verts, faces)
        self.w = area / area.sum()
        self.log_w = np.log(np.maximum(self.w, 1e-300))
        self.scatter = corner_incidence(faces, len(verts))
        self.lam = float(conformal_weight)
        w_cot = cotangent_weights(verts, faces)
        # Conformal term uses the true (possibly negative) cotangent weights:
        # the PL Dirichlet energy is positive semi-definite regardless.
        self.lap = laplacian(w_cot) if self.lam > 0 else None
        m = vertex_areas(verts, faces)
        # Mass normalised to the unit sphere's 4π, times ½: below the first
        # nonzero Laplace eigenvalue (2), so smooth, global modes stay cheap.
        pre = laplacian(clamp_positive(w_cot)) + sp.diags(m / m.sum() * 2.0 * np.pi)
        self.pre_lu = factor_spd(pre)

    def dets(self, x: FloatArray) -> FloatArray:
        f = self.faces
        return np.einsum("ij,ij->i", x[f[:, 0]], cross(x[f[:, 1]], x[f[:, 2]]))

    def valid(self, x: FloatArray, d: FloatArray) -> bool:
        """No flipped triangle and covering degree 1 (solid angles sum to 4π)."""
        if d.min() <= 0:
            return False
        return abs(solid_angles(x, self.faces).sum() / (4 * np.pi) - 1.0) < 1e-3

    def value(self, x: FloatArray, d: FloatArray) -> tuple[float, float]:
        dsum = d.sum()
        ell = np.log(d) - np.log(dsum) - self.log_w
        e_area = float(self.w @ ell**2)
        e = e_area
        if self.lap is not None:
            e += self.lam * (0.5 * float(np.sum(x * (self.lap @ x))) / (4 * np.pi) - 1.0)
        return e, e_area

    def grad(self, x: FloatArray, d: FloatArray) -> FloatArray:
        f = self.faces
        dsum = d.sum()
        ell = np.log(d) - np.log(dsum) - self.log_w
        # dE/dd_t; the second term is the normalisation by D = Σ d.
        g_d = 2.0 * self.w * ell / d - 2.0 * float(self.w @ ell) / dsum
        xa, xb, xc = x[f[:, 0]], x[f[:, 1]], x[f[:, 2]]
        s0, s1, s2 = self.scatter
        g = (
            s0 @ (g_d[:, None] * cross(xb, xc))
            + s1 @ (g_d[:, None] * cross(xc, xa))
            + s2 @ (g_d[:, None] * cross(xa, xb))
        )
        if self.lap is not None:
            g += self.lam * (self.lap @ x) / (4 * np.pi)
        return _tangent(x, g)

    def precondition(self, g: FloatArray) -> FloatArray:
        """Apply ``P = (L⁺ + M)⁻¹`` to each coordinate column (SPD, linear)."""
        return self.pre_lu.solve(g)


def _tangent(x: FloatArray, v: FloatArray) -> FloatArray:
    """Project each row of ``v`` onto the tangent plane of the unit sphere at ``x``."""
    return v - (v * x).sum(1, keepdims=True) * x


def _retract(x: FloatArray) -> FloatArray:
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def relax_area(
    verts: FloatArray,
    faces: IntArray,
    sphere: FloatArray,
    *,
    iterations: int = 400,
    conformal_weight: float = 0.0,
    tol: float = 1e-7,
    memory: int = 10,
) -> tuple[FloatArray, RelaxInfo]:
    """Relax a bijective spherical map toward the mesh's relative triangle areas.

    Parameters
    ----------
    verts : (V, 3) float
        Mesh vertex positions (µm).
    faces : (F, 3) int
        Outward-oriented triangles.
    sphere : (V, 3) float
        Starting map: unit vectors with every ``det(a, b, c) > 0``.
    iterations : int
        Maximum number of accepted L-BFGS steps (0 returns the input).
    conformal_weight : float
        Weight λ of the conformal regulariser (0 = pure area equalisation).
    tol : float
        Stop when the relative energy decrease over 10 steps is below ``tol``.
    memory : int
        Number of L-BFGS correction pairs.

    Returns
    -------
    sphere : (V, 3) float
        Relaxed unit vectors, still flip-free and bijective.
    info : RelaxInfo

    Raises
    ------
    ValueError
        If the starting map has a flipped triangle or is not a bijection.
    """
    faces = np.asarray(faces, dtype=np.int64)
    x = _retract(np.asarray(sphere, dtype=float))
    en = _Energy(np.asarray(verts, dtype=float), faces, conformal_weight)
    d = en.dets(x)
    if not en.valid(x, d):
        raise ValueError("starting map has flipped triangles or is not a bijection")
    e, e_area = en.value(x, d)
    e0 = e
    if iterations <= 0:
        return x, RelaxInfo(0, e0, e, e_area, 0, 0, "iterations=0")

    g = en.grad(x, d)
    pg = en.precondition(g)
    # Correction pairs (s, y, P y). With y = g_new − g (each gradient tangent at
    # its own point) and a linear P, P y = P g_new − P g, so the two-loop
    # recursion below needs just one preconditioner solve per iteration.
    pairs: list[tuple[FloatArray, FloatArray, FloatArray]] = []
    history = [e]
    backtracks = rejected = 0
    reason = "max iterations"
    it = 0
    for it in range(1, iterations + 1):  # noqa: B007 - reported
        # L-BFGS two-loop recursion with H0 = γ P (P the Sobolev preconditioner).
        q = g.copy()
        pq = pg.copy()
        alphas = []
        for s_v, y_v, py_v in reversed(pairs):
            rho = 1.0 / float(np.sum(y_v * s_v))
            a = rho * float(np.sum(s_v * q))
            alphas.append((rho, a))
            q -= a * y_v
            pq -= a * py_v
        r = pq
        if pairs:
            s_v, y_v, py_v = pairs[-1]
            r *= float(np.sum(s_v * y_v)) / max(float(np.sum(y_v * py_v)), 1e-300)
        for (rho, a), (s_v, y_v, _) in zip(reversed(alphas), pairs, strict=True):
            b = rho * float(np.sum(y_v * r))
            r += (a - b) * s_v
        p = -_tangent(x, r)
        slope = float(np.sum(g * p))
        if slope >= 0:  # not a descent direction: restart from the preconditioned gradient
            pairs.clear()
            p = -_tangent(x, pg)
            slope = float(np.sum(g * p))
        # Never move a vertex by more than ~0.5 rad in one trial step.
        step = min(1.0, 0.5 / max(float(np.linalg.norm(p, axis=1).max()), 1e-300))
        accepted = False
        for _ in range(40):
            x_new = _retract(x + step * p)
            d_new = en.dets(x_new)
            if not en.valid(x_new, d_new):
                rejected += 1
            else:
                e_new, e_area_new = en.value(x_new, d_new)
                if e_new <= e + 1e-4 * step * slope:
                    accepted = True
                    break
            step *= 0.5
            backtracks += 1
        if not accepted:
            if pairs:  # retry once without curvature memory
                pairs.clear()
                continue
            reason = "line search failed"
            break
        g_new = en.grad(x_new, d_new)
        pg_new = en.precondition(g_new)
        s_vec = x_new - x
        y_vec = g_new - g
        if float(np.sum(s_vec * y_vec)) > 1e-12 * float(np.sum(s_vec * s_vec)):
            pairs.append((s_vec, y_vec, pg_new - pg))
            if len(pairs) > memory:
                pairs.pop(0)
        x, d, g, pg, e, e_area = x_new, d_new, g_new, pg_new, e_new, e_area_new
        history.append(e)
        if len(history) > 10 and history[-11] - e <= tol * max(abs(history[-11]), 1e-12):
            reason = "converged"
            break
    return x, RelaxInfo(it, e0, e, e_area, backtracks, rejected, reason)
