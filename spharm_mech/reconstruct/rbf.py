"""Partition-of-unity RBF implicit surfaces (Carr et al. 2001 constraints, local solves).

The implicit function follows Carr et al. (1997, 2001): ``f = 0`` at the
surface points, ``f = ±d`` at off-surface points displaced by ±d along the
outward normals (positive outside), interpolated with the biharmonic kernel
``φ(r) = r`` plus a linear polynomial, which minimises the thin-plate
bending energy of ``f`` and so gives the smoothest interpolant.

Why partition of unity rather than one global solve or centre reduction
-----------------------------------------------------------------------
A dense global fit on 3 × 6,078 centres is an 18k × 18k solve (~85 s here)
and a grid evaluation costs minutes. Greedy centre reduction (Carr 2001)
still needs a global solve per greedy round and a fast multipole method to
evaluate. Partition of unity (Ohtake et al. 2003; Tobor et al. 2006) keeps
Carr's kernel and constraints but solves them *locally*: the surface is
covered by overlapping balls of ~150 centres (``patch_size``); each ball gets its
own φ(r) = r + linear RBF (an exact interpolant of its centres, solved
densely with LAPACK), and the local functions are blended with normalised
Wendland C² weights ``w(t) = (1 − t)⁴(4t + 1)``, ``t = |x − c| / R``.
Because the weights are C² and form a partition of unity, the blend is as
smooth as the local interpolants and has no seams; near each data point it
inherits the interpolation property from every covering ball. Cost is
linear in the number of points (≈ n_patches × patch_size³) and each grid value needs
only the handful of balls that cover it, so the function is evaluated only
in a narrow slab around the surface: grid points where Hoppe's cheap
tangent-plane distance ``n_p · (x − p)`` to the nearest sample p is small.
The rest of the grid takes that distance's sign, which stays reliable across
gaps in the sampling.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from scipy import ndimage
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from spharm_mech.surface.mesh import median_spacing

__all__ = [
    "PUPatch",
    "PURBF",
    "ImplicitGrid",
    "off_surface_constraints",
    "fit_pu_rbf",
    "evaluate_pu_rbf",
    "rbf_implicit_surface",
    "wendland_c2",
]


def wendland_c2(t: np.ndarray) -> np.ndarray:
    """Wendland's compactly supported C² weight ``(1 − t)⁴ (4t + 1)`` for t < 1, else 0."""
    t = np.clip(t, 0.0, 1.0)
    return (1.0 - t) ** 4 * (4.0 * t + 1.0)


@dataclass
class PUPatch:
    """One local RBF: ``f(x) = Σ w_i |x − x_i|/R + a·[1, (x − c)/R]`` for ``|x − c| < R``.

    Attributes
    ----------
    centre : (3,) float ndarray
        Ball centre, µm.
    radius : float
        Ball radius R, µm.
    nodes : (m, 3) float ndarray
        RBF centres inside the ball, scaled: ``(x_i − c) / R``.
    weights : (m,) float ndarray
        RBF coefficients (units of f).
    poly : (4,) float ndarray
        Coefficients of ``[1, u, v, w]`` in scaled coordinates.
    """

    centre: np.ndarray
    radius: float
    nodes: np.ndarray
    weights: np.ndarray
    poly: np.ndarray

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Evaluate at points ``x`` (n, 3) µm; returns (n,) values."""
        u = (x - self.centre) / self.radius
        return cdist(u, self.nodes) @ self.weights + self.poly[0] + u @ self.poly[1:]


@dataclass
class PURBF:
    """A fitted partition-of-unity RBF implicit function (f < 0 inside, µm)."""

    patches: list[PUPatch]
    centres: np.ndarray = field(repr=False)  # (P, 3) ball centres, µm
    radius: float = 0.0  # common ball radius, µm
    offset: float = 0.0  # off-surface displacement d used, µm (median)


@dataclass
class ImplicitGrid:
    """Samples of an implicit function on a regular grid.

    Attributes
    ----------
    values : (nx, ny, nz) float ndarray
        f at ``origin + spacing * (i, j, k)``; negative inside. Outside the
        evaluation band it is ``±band`` (sign of the tangent-plane distance).
    origin : (3,) float ndarray
        Position of voxel (0, 0, 0), µm.
    spacing : float
        Grid step, µm.
    band : (nx, ny, nz) bool ndarray
        Where f was actually evaluated.
    model : PURBF, optional
        The fitted function, for evaluation elsewhere.
    """

    values: np.ndarray
    origin: np.ndarray
    spacing: float
    band: np.ndarray
    model: PURBF | None = field(default=None, repr=False)


def off_surface_constraints(
    xyz: np.ndarray, normals: np.ndarray, offset: float, *, halvings: int = 4
) -> tuple[np.ndarray, np.ndarray]:
    """Carr-style constraint set: surface points (f=0) and points at ±d along normals (f=±d).

    An off-surface point must stay closer to its own surface point than to
    any other, otherwise it would contradict a neighbouring constraint (thin
    or strongly curved parts); where it is not, d is halved for that point
    (up to ``halvings`` times) and dropped if still invalid.

    Parameters
    ----------
    xyz : (N, 3) float ndarray
        Surface points, µm.
    normals : (N, 3) float ndarray
        Unit outward normals.
    offset : float
        Initial displacement d, µm.
    halvings : int
        Maximum number of halvings per point.

    Returns
    -------
    centres : (M, 3) float ndarray
        ``[xyz; xyz + d n; xyz − d n]`` (minus dropped points), µm.
    values : (M,) float ndarray
        ``[0; +d; −d]``.
    """
    tree = cKDTree(xyz)
    cs, vs = [xyz], [np.zeros(len(xyz))]
    for sign in (1.0, -1.0):
        d = np.full(len(xyz), float(offset))
        ok = np.zeros(len(xyz), dtype=bool)
        for _ in range(halvings + 1):
            todo = ~ok
            q = xyz[todo] + sign * d[todo, None] * normals[todo]
            dist, idx = tree.query(q)
            good = (idx == np.flatnonzero(todo)) | (dist >= 0.999 * d[todo])
            ok[np.flatnonzero(todo)[good]] = True
            d[np.flatnonzero(todo)[~good]] *= 0.5
            if ok.all():
                break
        cs.append(xyz[ok] + sign * d[ok, None] * normals[ok])
        vs.append(sign * d[ok])
    return np.concatenate(cs), np.concatenate(vs)


def _solve_patch(nodes: np.ndarray, values: np.ndarray, smoothing: float):
    """Dense φ(r) = r + linear solve on scaled nodes; returns (weights, poly)."""
    m = len(nodes)
    A = np.zeros((m + 4, m + 4))
    A[:m, :m] = cdist(nodes, nodes)
    if smoothing > 0:
        A[np.arange(m), np.arange(m)] += smoothing
    A[:m, m] = A[m, :m] = 1.0
    A[:m, m + 1 :] = nodes
    A[m + 1 :, :m] = nodes.T
    rhs = np.concatenate([values, np.zeros(4)])
    try:
        sol = scipy.linalg.solve(A, rhs, assume_a="sym", check_finite=False)
    except scipy.linalg.LinAlgError:
        sol = scipy.linalg.lstsq(A, rhs, check_finite=False)[0]
    return sol[:m], sol[m:]


def _greedy_cover(xyz: np.ndarray, step: float) -> np.ndarray:
    """Subset of ``xyz`` such that every point lies within ``step`` of one of them."""
    tree = cKDTree(xyz)
    covered = np.zeros(len(xyz), dtype=bool)
    chosen = []
    for i in range(len(xyz)):  # cheap: one KD query per chosen centre only
        if covered[i]:
            continue
        chosen.append(i)
        covered[tree.query_ball_point(xyz[i], step)] = True
    return xyz[np.asarray(chosen)]


def fit_pu_rbf(
    centres: np.ndarray,
    values: np.ndarray,
    surface_xyz: np.ndarray,
    *,
    patch_size: int = 150,
    overlap: float = 2.0,
    smoothing: float = 0.0,
    min_nodes: int = 30,
) -> PURBF:
    """Fit a partition-of-unity RBF to scattered constraints.

    Parameters
    ----------
    centres : (M, 3) float ndarray
        Constraint positions, µm (see :func:`off_surface_constraints`).
    values : (M,) float ndarray
        Target values of f.
    surface_xyz : (N, 3) float ndarray
        The on-surface points; the balls are centred on a voxel subsample of
        them and sized from their density.
    patch_size : int
        Target number of constraints per ball (a few hundred: the local
        solve costs O(patch_size³)).
    overlap : float
        Ball radius / cover step: the balls are centred on a greedy cover of
        the surface points, each point within ``R / overlap`` of a centre, so
        overlap ≥ 2 keeps every point well inside at least one ball and the
        blend never relies on vanishing weights.
    smoothing : float
        Ridge added to the kernel diagonal (Carr's smoothing spline, in units
        of f per unit scaled distance). 0 = exact interpolation.
    min_nodes : int
        Balls with fewer constraints are enlarged to their ``min_nodes``
        nearest ones.

    Returns
    -------
    PURBF
    """
    # Surface density from the 16-nearest-neighbour radius: a ball of radius R
    # then holds ≈ 3 × 16 (R / r16)² constraints (on-surface and ±d points).
    r16 = float(np.median(cKDTree(surface_xyz).query(surface_xyz, k=17)[0][:, -1]))
    radius = r16 * np.sqrt(patch_size / (3.0 * 16.0))
    ball_centres = _greedy_cover(surface_xyz, radius / overlap)

    tree = cKDTree(centres)
    patches = []
    for c, idx in zip(ball_centres, tree.query_ball_point(ball_centres, radius), strict=True):
        idx = np.asarray(idx, dtype=np.int64)
        r = radius
        if len(idx) < min_nodes:
            dist, idx = tree.query(c, k=min(min_nodes, len(centres)))
            r = float(dist.max()) * 1.01
        nodes = (centres[idx] - c) / r
        w, a = _solve_patch(nodes, values[idx], smoothing)
        patches.append(PUPatch(centre=c, radius=r, nodes=nodes, weights=w, poly=a))
    return PURBF(patches=patches, centres=ball_centres, radius=radius)


def evaluate_pu_rbf(model: PURBF, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Evaluate the blended function at points.

    Parameters
    ----------
    model : PURBF
    x : (n, 3) float ndarray
        Query points, µm.

    Returns
    -------
    f : (n,) float ndarray
        Blended value; NaN where no ball covers the point.
    wsum : (n,) float ndarray
        Sum of the (unnormalised) Wendland weights, 0 where uncovered.
    """
    x = np.asarray(x, dtype=float)
    num = np.zeros(len(x))
    den = np.zeros(len(x))
    tree = cKDTree(x)
    for p in model.patches:  # loop over balls; vectorised within each
        idx = np.asarray(tree.query_ball_point(p.centre, p.radius), dtype=np.int64)
        if len(idx) == 0:
            continue
        xi = x[idx]
        w = wendland_c2(np.linalg.norm(xi - p.centre, axis=1) / p.radius)
        num[idx] += w * p(xi)
        den[idx] += w
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(den > 0, num / den, np.nan)
    return f, den


def _tangent_plane_distance(
    xyz: np.ndarray, normals: np.ndarray, origin: np.ndarray, spacing: float, shape: tuple
) -> np.ndarray:
    """Hoppe's signed distance ``n_p · (x − p)`` to the nearest sample p, on a grid (flat).

    The nearest sample is found per voxel with an exact Euclidean distance
    transform of the voxelised samples (nearest *voxel*, so within half a
    voxel diagonal of the true nearest sample) — ~10× faster than a KD-tree
    query of every grid point.
    """
    ijk = np.clip(np.rint((xyz - origin) / spacing).astype(np.int64), 0, np.array(shape) - 1)
    owner = np.full(shape, -1, dtype=np.int64)
    owner[ijk[:, 0], ijk[:, 1], ijk[:, 2]] = np.arange(len(xyz))
    near = ndimage.distance_transform_edt(owner < 0, return_distances=False, return_indices=True)
    pid = owner[near[0], near[1], near[2]]
    del near
    # n·(x − p) with x = origin + spacing·(i, j, k), accumulated per axis to
    # avoid materialising the (nx·ny·nz, 3) coordinate array.
    nrm = normals[pid]
    f = np.einsum("...j,...j->...", nrm, origin - xyz[pid])
    for ax in range(3):
        idx = np.arange(shape[ax], dtype=float).reshape([-1 if a == ax else 1 for a in range(3)])
        f += spacing * nrm[..., ax] * idx
    return f.ravel()


def rbf_implicit_surface(
    xyz: np.ndarray,
    normals: np.ndarray,
    *,
    spacing: float | None = None,
    offset: float | None = None,
    band: float | None = None,
    patch_size: int = 150,
    overlap: float = 2.0,
    smoothing: float = 0.0,
) -> ImplicitGrid:
    """Carr-style RBF implicit function of a point cloud, sampled on a grid.

    Parameters
    ----------
    xyz : (N, 3) float ndarray
        Surface points, µm.
    normals : (N, 3) float ndarray
        Unit outward normals (see :func:`~spharm_mech.reconstruct.normals.estimate_normals`).
    spacing : float, optional
        Grid step, µm. Default: longest bounding-box side / 200 (≈ 2 µm for
        a 400 µm embryo).
    offset : float, optional
        Off-surface displacement d, µm. Default: the median nearest-neighbour
        spacing of the points (≈ 4 µm for the BDTNP nuclei).
    band : float, optional
        Half-width, µm, of the slab around the tangent-plane zero set
        (|n_p · (x − p)| < band for the nearest sample p) in which the RBF is
        evaluated; elsewhere f is ``±band`` with the tangent-plane sign.
        Default: ``3 × spacing``.
    patch_size, overlap, smoothing
        See :func:`fit_pu_rbf`.

    Returns
    -------
    ImplicitGrid
        f < 0 inside; the grid covers the bounding box plus the band and two
        voxels.
    """
    xyz = np.asarray(xyz, dtype=float)
    h_pts = median_spacing(xyz)
    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    if spacing is None:
        spacing = float((hi - lo).max()) / 200.0
    if offset is None:
        offset = h_pts
    if band is None:
        band = 3.0 * spacing

    centres, values = off_surface_constraints(xyz, normals, offset)
    model = fit_pu_rbf(
        centres, values, xyz, patch_size=patch_size, overlap=overlap, smoothing=smoothing
    )

    pad = band + 2.0 * spacing
    origin = lo - pad
    shape = tuple(np.ceil((hi + pad - origin) / spacing).astype(int) + 1)
    f0 = _tangent_plane_distance(xyz, normals, origin, spacing, shape)
    # Evaluate the RBF only in a slab around the zero set of the cheap
    # tangent-plane distance; its sign is reliable outside the slab, even
    # across gaps in the sampling (unlike a distance-to-points band + flood fill).
    in_band = np.flatnonzero(np.abs(f0) < band)
    ijk = np.stack(np.unravel_index(in_band, shape), axis=1)
    f_band, wsum = evaluate_pu_rbf(model, origin + spacing * ijk)
    covered = wsum > 0
    values_grid = np.clip(f0, -band, band)
    values_grid[in_band[covered]] = f_band[covered]
    mask = np.zeros(f0.size, dtype=bool)
    mask[in_band[covered]] = True
    model.offset = float(offset)
    return ImplicitGrid(
        values=values_grid.reshape(shape),
        origin=origin,
        spacing=float(spacing),
        band=mask.reshape(shape),
        model=model,
    )
