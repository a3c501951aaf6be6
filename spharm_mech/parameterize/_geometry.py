"""Small vectorised triangle-mesh helpers shared by the parameterisation modules.

Areas, volumes, edges and the Euler characteristic are in :mod:`spharm_mech.surface.mesh`;
this module holds what only the sphere maps need (angles, cotangent Laplacian, SPD
factorisation, solid angles, the genus-0 precondition).

All functions take ``verts : (V, 3) float`` and ``faces : (F, 3) int`` (vertex
indices, counter-clockwise when seen from outside) and never loop over
vertices or faces in Python.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee
from scipy.sparse.linalg import splu

from spharm_mech.surface.mesh import (
    FloatArray,
    IntArray,
    cross,
    edge_stats,
    euler_characteristic,
    n_components,
    signed_volumes,
)


def corner_angles(verts: FloatArray, faces: IntArray) -> FloatArray:
    """Interior angle of every triangle corner.

    Returns
    -------
    (F, 3) float
        ``angles[t, k]`` is the angle (rad) at vertex ``faces[t, k]``.
    """
    out = np.empty(faces.shape, dtype=float)
    for k in range(3):  # three corners, not a loop over the mesh
        p = verts[faces[:, k]]
        u = verts[faces[:, (k + 1) % 3]] - p
        v = verts[faces[:, (k + 2) % 3]] - p
        # atan2(|u×v|, u·v) is accurate for both tiny and near-π angles.
        out[:, k] = np.arctan2(np.linalg.norm(cross(u, v), axis=1), np.einsum("ij,ij->i", u, v))
    return out


def cotangent_weights(verts: FloatArray, faces: IntArray) -> sp.csr_matrix:
    """Symmetric edge-weight matrix of the cotangent Laplacian.

    ``W[i, j] = (cot α_ij + cot β_ij) / 2`` for the two angles opposite edge
    (i, j); this is the piecewise-linear Dirichlet energy
    ``E(f) = ½ Σ_ij W_ij |f_i − f_j|² / 2`` (each edge counted twice).

    Returns
    -------
    (V, V) scipy.sparse.csr_matrix
        Dimensionless weights (cotangents are scale invariant); may be
        negative on non-Delaunay edges.
    """
    n = len(verts)
    rows, cols, vals = [], [], []
    for k in range(3):  # corner k is opposite edge (k+1, k+2)
        i, j = faces[:, (k + 1) % 3], faces[:, (k + 2) % 3]
        p = verts[faces[:, k]]
        u, v = verts[i] - p, verts[j] - p
        cr = np.linalg.norm(cross(u, v), axis=1)
        cot = np.einsum("ij,ij->i", u, v) / np.maximum(cr, 1e-300)
        rows += [i, j]
        cols += [j, i]
        vals += [0.5 * cot, 0.5 * cot]
    w = sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    )
    return w.tocsr()  # duplicates (the two triangles of an edge) are summed here


def laplacian(weights: sp.spmatrix) -> sp.csr_matrix:
    """Graph Laplacian ``L = diag(W 1) − W`` (positive semi-definite for W ≥ 0)."""
    deg = np.asarray(weights.sum(axis=1)).ravel()
    return (sp.diags(deg) - weights).tocsr()


def clamp_positive(weights: sp.csr_matrix, rel_floor: float = 1e-3) -> sp.csr_matrix:
    """Replace non-positive edge weights by a small positive floor.

    Positive weights make the harmonic map with a convex boundary a Tutte
    embedding, which is guaranteed free of fold-overs; cotangent weights are
    negative only on non-Delaunay edges, where the clamp changes little.
    """
    w = weights.copy()
    floor = rel_floor * float(np.abs(w.data).mean())
    w.data = np.maximum(w.data, floor)
    return w


class SPDFactor:
    """Sparse LU of a symmetric positive-definite matrix, ordered for SPD.

    SuperLU with a symmetric minimum-degree ordering and no pivoting (safe
    for SPD matrices) has about half the fill of the default column ordering
    on mesh Laplacians. The matrix is first put in reverse Cuthill–McKee
    order: on very regular meshes (subdivided icospheres) SuperLU's
    minimum-degree ordering of the original numbering was 15× slower to
    factor.

    Parameters
    ----------
    matrix : (n, n) sparse SPD matrix
    """

    def __init__(self, matrix: sp.spmatrix) -> None:
        a = sp.csr_matrix(matrix)
        self.perm = reverse_cuthill_mckee(a, symmetric_mode=True)
        self.inv = np.empty_like(self.perm)
        self.inv[self.perm] = np.arange(len(self.perm))
        self.lu = splu(
            a[self.perm][:, self.perm].tocsc(),
            permc_spec="MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )

    def solve(self, b: FloatArray) -> FloatArray:
        """Solve ``A x = b`` for ``b`` of shape (n,) or (n, k)."""
        return self.lu.solve(np.ascontiguousarray(b[self.perm]))[self.inv]


def factor_spd(matrix: sp.spmatrix) -> SPDFactor:
    """Factor a sparse SPD matrix once for repeated solves (see :class:`SPDFactor`)."""
    return SPDFactor(matrix)


def solid_angles(points: FloatArray, faces: IntArray) -> FloatArray:
    """Signed solid angle (sr) of each geodesic triangle on the unit sphere.

    Van Oosterom & Strackee (1983): ``tan(Ω/2) = det(a,b,c) / (1 + a·b + b·c + c·a)``
    for unit vectors; the sign is that of ``det(a, b, c)``. The solid angles
    of a bijective, positively oriented map sum to 4π.

    Returns
    -------
    (F,) float
    """
    a, b, c = (points[faces[:, k]] for k in range(3))
    det = np.einsum("ij,ij->i", a, cross(b, c))
    den = (
        1.0
        + np.einsum("ij,ij->i", a, b)
        + np.einsum("ij,ij->i", b, c)
        + np.einsum("ij,ij->i", c, a)
    )
    return 2.0 * np.arctan2(det, den)


def corner_incidence(faces: IntArray, n_verts: int) -> tuple[sp.csr_matrix, ...]:
    """Three (V, F) 0/1 matrices ``S_k`` with ``S_k[faces[t, k], t] = 1``.

    ``S_k @ x`` scatter-adds per-face values of corner k onto vertices, a
    vectorised replacement for ``np.add.at``.
    """
    n_f = len(faces)
    cols = np.arange(n_f)
    ones = np.ones(n_f)
    return tuple(sp.csr_matrix((ones, (faces[:, k], cols)), shape=(n_verts, n_f)) for k in range(3))


def check_closed_genus0(verts: FloatArray, faces: IntArray) -> None:
    """Raise ``ValueError`` unless the mesh is a closed, oriented, genus-0 manifold.

    Checks, each with its own message: index range, every directed edge used
    exactly once and its reverse exactly once (closed, manifold along edges,
    consistently oriented), a single connected component, Euler
    characteristic V − E + F = 2, and a positive enclosed volume (outward
    orientation).
    """
    verts = np.asarray(verts, dtype=float)
    faces = np.asarray(faces)
    if verts.ndim != 2 or verts.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError("verts must be (V, 3) and faces (F, 3)")
    if not np.all(np.isfinite(verts)):
        raise ValueError("verts contain NaN or inf")
    n = len(verts)
    if faces.size == 0 or faces.min() < 0 or faces.max() >= n:
        raise ValueError("faces reference vertices outside 0..V-1 (or there are no faces)")
    if np.any(np.bincount(faces.ravel(), minlength=n) == 0):
        raise ValueError("some vertices are not used by any face; remove them first")
    es = edge_stats(faces)
    if es["n_misoriented"]:
        raise ValueError(
            "a directed edge is used by more than one face: "
            "non-manifold edge or inconsistent orientation"
        )
    if es["n_boundary"]:  # with no repeated half-edge, a missing reverse is a boundary edge
        raise ValueError("mesh is not closed (has boundary edges) or is inconsistently oriented")
    n_comp = n_components(n, faces)
    if n_comp != 1:
        raise ValueError(f"mesh has {n_comp} connected components; expected 1")
    chi = euler_characteristic(faces, len(es["edges"]))
    if chi != 2:
        raise ValueError(f"Euler characteristic is {chi}, not 2: the mesh is not genus 0")
    if signed_volumes(verts - verts.mean(axis=0), faces).sum() <= 0:
        raise ValueError("faces are oriented inward (negative enclosed volume); reverse them")
