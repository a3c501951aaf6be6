"""Area-equalising relaxation of a spherical map, fold-over free by construction.

Energy
    With ``Ω_t`` the signed solid angle of the geodesic triangle (Van
    Oosterom & Strackee: ``Ω = 2 atan2(det(a,b,c), 1 + a·b + b·c + c·a)``,
    positive iff ``det(a, b, c) > 0``), ``Ω = Σ Ω_t`` (4π for a bijection)
    and the mesh's relative areas ``w_t = A_t / Σ A``, we minimise the
    authalic energy

        E_area = Σ_t w_t · log²( (Ω_t / Ω) / w_t ),

    the area-weighted mean squared log area ratio: zero iff every triangle
    gets its mesh share of the sphere, symmetric in over/under-sampling, and
    a barrier (→ ∞) as any ``Ω_t → 0⁺``. The solid angle, not the chordal
    ``det`` (which *shrinks* again as a triangle grows past a hemisphere),
    is what the SH fit's sampling density depends on, and using it leaves
    the optimiser no way to hide area in a few huge triangles (with ``det``
    it did exactly that on a cube: two triangles took half the sphere each).
    A small multiple λ of the conformal energy ``½ tr(XᵀLX)/4π − 1``
    (cotangent Laplacian of the mesh; the PL Dirichlet energy minus the
    image area, zero iff conformal) keeps triangles from shearing needlessly:
    area-preserving maps form a huge family and pure area descent is free to
    wander among them. A per-triangle MIPS term was tried as well; it gave the
    same distortion on the test shapes at ~3× the cost per evaluation.

Optimiser
    Riemannian L-BFGS on the product of spheres: gradients are projected on
    each vertex's tangent plane, the retraction renormalises each vertex,
    and the initial inverse Hessian is a Sobolev preconditioner
    ``(L⁺ + M)⁻¹`` (clamped cotangent Laplacian plus normalised mass; LU
    factorised once) which moves whole regions at a time, so the global
    redistribution of area needed for elongated shapes takes tens to a few
    hundred iterations rather than thousands. One preconditioner solve per
    iteration (see :func:`_minimize`).

Continuation
    When the starting map is far from area preserving (a conformal map
    squeezes long or thin parts exponentially), the targets move from the
    current shares to the mesh's in stages; see :func:`relax_area`.

Fold-over guard
    Every trial step is accepted only if all ``det > 0`` (no flipped
    triangle) and the signed solid angles still sum to 4π (the covering
    degree stays 1, so the map stays a bijection), and the Armijo condition
    holds; otherwise the step is halved (backtracking). ``det`` keeps its sign
    under the retraction (row scaling by positive norms), so the test is
    exact. On embryo-like shapes flips are rarely even attempted; on a
    thin, strongly bent tube (a stress test) they cut many steps short and
    convergence slows, but the map stays bijective.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from spharm_mech.surface.mesh import FloatArray, IntArray, cross, face_areas, vertex_areas

from ._geometry import clamp_positive, corner_incidence, cotangent_weights, factor_spd, laplacian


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
        Of the last stage: "converged", "max iterations", "line search
        failed", "goal reached" or "iterations=0".
    stages : int
        Number of continuation stages.
    """

    iterations: int
    energy_initial: float
    energy_final: float
    area_energy_final: float
    backtracks: int
    rejected_for_flips: int
    stop_reason: str
    stages: int = 1


class _State(NamedTuple):
    """Per-triangle quantities of one iterate."""

    det: FloatArray  # (F,) det(a, b, c)
    den: FloatArray  # (F,) 1 + a·b + b·c + c·a
    omega: FloatArray  # (F,) signed solid angle, sr


class _Energy:
    """Energy, gradient and validity test on a fixed mesh (precomputed operators)."""

    def __init__(self, verts: FloatArray, faces: IntArray, conformal_weight: float) -> None:
        self.faces = faces
        area = face_areas(verts, faces)
        # Floor the targets so that a (near-)degenerate mesh triangle does not
        # demand a zero-area image (log → −∞).
        area = np.maximum(area, 1e-6 * area.mean())
        self.set_targets(area / area.sum())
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

    def set_targets(self, shares: FloatArray) -> None:
        """Target share of the sphere per triangle (positive, summing to 1)."""
        self.w = shares
        self.log_w = np.log(shares)

    def state(self, x: FloatArray) -> _State:
        f = self.faces
        a, b, c = x[f[:, 0]], x[f[:, 1]], x[f[:, 2]]
        det = np.einsum("ij,ij->i", a, cross(b, c))
        den = 1.0 + np.einsum("ij,ij->i", a, b + c) + np.einsum("ij,ij->i", b, c)
        return _State(det, den, 2.0 * np.arctan2(det, den))

    @staticmethod
    def valid(st: _State) -> bool:
        """No flipped triangle and covering degree 1 (solid angles sum to 4π)."""
        if st.det.min() <= 0:
            return False
        return abs(st.omega.sum() / (4 * np.pi) - 1.0) < 1e-3

    def _log_ratio(self, st: _State) -> FloatArray:
        return np.log(st.omega) - np.log(st.omega.sum()) - self.log_w

    def value(self, x: FloatArray, st: _State) -> tuple[float, float]:
        ell = self._log_ratio(st)
        e_area = _dot(self.w, ell**2)
        e = e_area
        if self.lap is not None:
            # ½ tr(XᵀLX) is the PL Dirichlet energy; it equals the image area
            # (≈ 4π) iff the map is conformal, so this term is ≥ 0.
            e += self.lam * (0.5 * float(np.sum(x * (self.lap @ x))) / (4 * np.pi) - 1.0)
        return e, e_area

    def grad(self, x: FloatArray, st: _State) -> FloatArray:
        f = self.faces
        ell = self._log_ratio(st)
        osum = st.omega.sum()
        # dE/dΩ_t; the second term is the normalisation by Σ Ω (≈ 4π).
        g_om = 2.0 * self.w * ell / st.omega - 2.0 * _dot(self.w, ell) / osum
        # Ω = 2 atan2(det, den) ⇒ dΩ = 2 (den·d det − det·d den) / (det² + den²)
        k = 2.0 * g_om / (st.det**2 + st.den**2)
        k_det, k_den = (k * st.den)[:, None], (k * st.det)[:, None]
        xa, xb, xc = x[f[:, 0]], x[f[:, 1]], x[f[:, 2]]
        s0, s1, s2 = self.scatter
        g = (
            s0 @ (k_det * cross(xb, xc) - k_den * (xb + xc))
            + s1 @ (k_det * cross(xc, xa) - k_den * (xc + xa))
            + s2 @ (k_det * cross(xa, xb) - k_den * (xa + xb))
        )
        if self.lap is not None:
            g += self.lam * (self.lap @ x) / (4 * np.pi)
        return _tangent(x, g)

    def precondition(self, g: FloatArray) -> FloatArray:
        """Apply ``P = (L⁺ + M)⁻¹`` to each coordinate column (SPD, linear)."""
        return self.pre_lu.solve(g)


def _dot(a: FloatArray, b: FloatArray) -> float:
    """Dot product without BLAS: on a busy 2-core machine OpenBLAS's threaded
    ``ddot`` took ~8 ms for 20k entries (thread hand-off), this ~20 µs."""
    return float(np.einsum("i,i->", a, b))


def _tangent(x: FloatArray, v: FloatArray) -> FloatArray:
    """Project each row of ``v`` onto the tangent plane of the unit sphere at ``x``."""
    return v - (v * x).sum(1, keepdims=True) * x


def _retract(x: FloatArray) -> FloatArray:
    return x / np.linalg.norm(x, axis=1, keepdims=True)


@dataclass
class _Counters:
    iterations: int = 0
    backtracks: int = 0
    rejected: int = 0


def _minimize(
    en: _Energy,
    x: FloatArray,
    iterations: int,
    tol: float,
    memory: int,
    cnt: _Counters,
    area_goal: float = 0.0,
) -> tuple[FloatArray, str]:
    """Riemannian L-BFGS with the fold-over guard; returns the iterate and stop reason.

    Stops early once the authalic energy is below ``area_goal``.
    """
    st = en.state(x)
    e, _ = en.value(x, st)
    g = en.grad(x, st)
    pg = en.precondition(g)
    # Correction pairs (s, y, P y). With y = g_new − g (each gradient tangent at
    # its own point) and a linear P, P y = P g_new − P g, so the two-loop
    # recursion below needs just one preconditioner solve per iteration.
    pairs: list[tuple[FloatArray, FloatArray, FloatArray]] = []
    history = [e]
    for _ in range(iterations):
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
            st_new = en.state(x_new)
            if not en.valid(st_new):
                cnt.rejected += 1
            else:
                e_new, e_area = en.value(x_new, st_new)
                if e_new <= e + 1e-4 * step * slope:
                    accepted = True
                    break
            step *= 0.5
            cnt.backtracks += 1
        if not accepted:
            if pairs:  # retry once without curvature memory
                pairs.clear()
                continue
            return x, "line search failed"
        cnt.iterations += 1
        g_new = en.grad(x_new, st_new)
        pg_new = en.precondition(g_new)
        s_vec = x_new - x
        y_vec = g_new - g
        if float(np.sum(s_vec * y_vec)) > 1e-12 * float(np.sum(s_vec * s_vec)):
            pairs.append((s_vec, y_vec, pg_new - pg))
            if len(pairs) > memory:
                pairs.pop(0)
        x, st, g, pg, e = x_new, st_new, g_new, pg_new, e_new
        history.append(e)
        if e_area < area_goal:
            return x, "goal reached"
        if len(history) > 10 and history[-11] - e <= tol * max(abs(history[-11]), 1e-12):
            return x, "converged"
    return x, "max iterations"


def relax_area(
    verts: FloatArray,
    faces: IntArray,
    sphere: FloatArray,
    *,
    iterations: int = 400,
    conformal_weight: float = 0.0,
    tol: float = 1e-7,
    memory: int = 10,
    stage_log_step: float = 2.0,
) -> tuple[FloatArray, RelaxInfo]:
    """Relax a bijective spherical map toward the mesh's relative triangle areas.

    Large initial distortion (long or thin parts, which a conformal map
    shrinks exponentially) is removed by continuation: the target shares
    go from the current ones to the mesh's in stages,
    ``log target(s) = (1 − s) log(current share) + s log(mesh share)``, with
    ``s`` stepped so that each stage moves the 95th-percentile log ratio by at
    most ``stage_log_step``; intermediate stages stop once their rms log
    ratio is below 0.1. No stage then has to expand a region by more than a
    factor ~e². On the embryo-like test shapes this changes little (one or
    two stages); on a thin, strongly bent tube (a stress test) it was the
    difference between converging (95th percentile of ``|log ratio|`` 0.03)
    and stalling (1.8) within 300 iterations, although results on such
    extreme shapes remain sensitive to details of the descent path.

    Parameters
    ----------
    verts : (V, 3) float
        Mesh vertex positions (µm).
    faces : (F, 3) int
        Outward-oriented triangles.
    sphere : (V, 3) float
        Starting map: unit vectors with every ``det(a, b, c) > 0``.
    iterations : int
        Maximum number of accepted L-BFGS steps over all stages (0 returns
        the input).
    conformal_weight : float
        Weight λ of the conformal regulariser (0 = pure area equalisation).
    tol : float
        Stop a stage when the relative energy decrease over 10 steps is below
        ``tol`` (10 × ``tol`` for the intermediate stages).
    memory : int
        Number of L-BFGS correction pairs.
    stage_log_step : float
        Largest change of the 95th-percentile ``|log ratio|`` per stage.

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
    st = en.state(x)
    if not en.valid(st):
        raise ValueError("starting map has flipped triangles or is not a bijection")
    e0, e_area0 = en.value(x, st)
    if iterations <= 0:
        return x, RelaxInfo(0, e0, e0, e_area0, 0, 0, "iterations=0", 0)

    log_final = en.log_w.copy()
    log_start = np.log(st.omega / st.omega.sum())
    spread = float(np.percentile(np.abs(log_start - log_final), 95))
    n_stages = max(1, int(np.ceil(spread / stage_log_step)))
    cnt = _Counters()
    reason = "max iterations"
    for k in range(1, n_stages + 1):
        s = k / n_stages
        log_t = (1.0 - s) * log_start + s * log_final
        en.set_targets(np.exp(log_t - np.log(np.exp(log_t).sum())))
        final = k == n_stages
        budget = iterations - cnt.iterations if final else iterations // (2 * n_stages)
        # Intermediate stages stop early (rms log ratio 0.1 w.r.t. their own
        # targets): polishing a map toward interpolated targets that no
        # shape has lets it shear needlessly, which later stages then undo.
        goal = 0.0 if final else 0.01
        x, reason = _minimize(en, x, budget, tol if final else 10 * tol, memory, cnt, goal)
    e, e_area = en.value(x, en.state(x))
    return x, RelaxInfo(
        cnt.iterations, e0, e, e_area, cnt.backtracks, cnt.rejected, reason, n_stages
    )
