"""Triangle-mesh utilities: loading, cleaning, hole filling and genus-0 checks.

Meshes are passed around as plain arrays: ``verts`` (V, 3) float in µm and
``faces`` (F, 3) int vertex indices, counter-clockwise seen from outside
(outward normals, positive signed volume).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from scipy import sparse

from spharm_mech.errors import InputError

# the measures are stated once in surface/mesh.py; their names stay importable from here
from spharm_mech.surface.mesh import (
    edge_stats,
    euler_characteristic,
    mesh_area,
    n_components,
    signed_volume,
    triangle_quality,
)

__all__ = [
    "MeshCheckError",
    "load_mesh",
    "to_open3d",
    "from_open3d",
    "mesh_area",
    "signed_volume",
    "edge_stats",
    "boundary_loops",
    "close_holes",
    "clean_mesh",
    "orient_outward",
    "check_genus0",
    "triangle_quality",
    "relax_tangential",
    "repair_mesh",
]


class MeshCheckError(InputError):
    """A mesh failed a topology/geometry check.

    Attributes
    ----------
    check : str
        Name of the failed check (a key of :func:`check_genus0`'s report).
    report : dict
        The checks evaluated so far.
    """

    def __init__(self, message: str, check: str, report: dict | None = None):
        super().__init__(message)
        self.check = check
        self.report = dict(report or {})


# --------------------------------------------------------------------------- conversion / IO


def to_open3d(verts: np.ndarray, faces: np.ndarray):
    """Wrap arrays as an ``open3d.geometry.TriangleMesh``."""
    import open3d as o3d

    return o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(np.ascontiguousarray(verts, dtype=np.float64)),
        o3d.utility.Vector3iVector(np.ascontiguousarray(faces, dtype=np.int32)),
    )


def from_open3d(mesh) -> tuple[np.ndarray, np.ndarray]:
    """Arrays ``(verts (V, 3) float64, faces (F, 3) int64)`` of an open3d mesh."""
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.triangles, dtype=np.int64)


def load_mesh(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read a triangle mesh (PLY, OBJ, STL, OFF — whatever open3d reads).

    Parameters
    ----------
    path : path-like
        Mesh file, coordinates in µm.

    Returns
    -------
    verts : (V, 3) float ndarray
        Vertex positions, µm, as stored (no merging or reordering).
    faces : (F, 3) int ndarray
        Triangle vertex indices.

    Raises
    ------
    InputError
        Missing file, no triangles, or non-finite vertices.
    """
    import open3d as o3d

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: file not found")
    if p.suffix.lower() == ".ply":
        from spharm_mech.io.mesh import read_ply

        read_ply(p)  # a malformed PLY can crash open3d's reader: refuse it first
    mesh = o3d.io.read_triangle_mesh(str(p))
    verts, faces = from_open3d(mesh)
    if len(faces) == 0:
        raise InputError(f"{p}: no triangles could be read")
    if not np.isfinite(verts).all():
        raise InputError(f"{p}: mesh has NaN/inf vertex coordinates")
    if faces.min() < 0 or faces.max() >= len(verts):
        raise InputError(f"{p}: a face refers to a vertex index outside 0..{len(verts) - 1}")
    return verts, faces


# --------------------------------------------------------------------------- measures


# --------------------------------------------------------------------------- holes


def boundary_loops(faces: np.ndarray) -> list[np.ndarray]:
    """Closed boundary loops of a mesh, each following the faces' winding.

    Returns
    -------
    list of (k,) int ndarray
        Vertex indices ``v0, v1, …`` such that each half-edge ``v_i → v_{i+1}``
        belongs to a face and has no opposite half-edge.

    Raises
    ------
    MeshCheckError
        ``boundary_manifold`` if a vertex starts two boundary half-edges
        (pinched boundary), which a fan fill cannot close.
    """
    he = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    n = int(he.max()) + 1
    key = he[:, 0] * n + he[:, 1]
    rkey = he[:, 1] * n + he[:, 0]
    bnd = he[~np.isin(key, rkey)]
    if len(bnd) == 0:
        return []
    if len(np.unique(bnd[:, 0])) != len(bnd):
        raise MeshCheckError(
            "mesh check 'boundary_manifold' failed: a vertex lies on two boundary loops",
            "boundary_manifold",
        )
    nxt = dict(zip(bnd[:, 0].tolist(), bnd[:, 1].tolist(), strict=True))
    loops, seen = [], set()
    for start in bnd[:, 0].tolist():  # loops over boundary vertices only (few)
        if start in seen:
            continue
        loop, v = [], start
        while v not in seen:
            seen.add(v)
            loop.append(v)
            v = nxt[v]
        loops.append(np.asarray(loop, dtype=np.int64))
    return loops


def close_holes(
    verts: np.ndarray, faces: np.ndarray, *, max_loop: int | None = None, relax: int = 10
) -> tuple[np.ndarray, np.ndarray]:
    """Close every boundary loop with a fan of triangles around a new centre vertex.

    A centre fan is robust for small, roughly planar holes like the two in
    the light-sheet mesh (34 boundary edges in total). For holes of more than
    ~8 edges a second, inner ring of vertices is inserted halfway between the
    loop and the centre so that the fill triangles stay reasonably shaped;
    the new vertices are then relaxed (``relax`` Laplacian steps with the
    original vertices fixed) so the patch is smooth.

    Parameters
    ----------
    verts : (V, 3) float ndarray
        Vertex positions, µm.
    faces : (F, 3) int ndarray
        Triangles, consistently wound.
    max_loop : int, optional
        Refuse (``MeshCheckError('hole_size')``) to close loops longer than
        this many edges, to avoid papering over a missing half of an embryo.
    relax : int
        Laplacian smoothing steps on the added vertices.

    Returns
    -------
    verts : (V', 3) float ndarray
    faces : (F', 3) int ndarray
        The input followed by the fill vertices/triangles, with the same winding.
    """
    loops = boundary_loops(faces)
    if not loops:
        return verts, faces
    new_v, new_f = [verts], [faces]
    nv = len(verts)
    for loop in loops:  # a handful of loops
        k = len(loop)
        if max_loop is not None and k > max_loop:
            raise MeshCheckError(
                f"mesh check 'hole_size' failed: boundary loop of {k} edges > max_loop={max_loop}",
                "hole_size",
            )
        ring = verts[loop]
        c = ring.mean(axis=0)
        a, b = loop, np.roll(loop, -1)  # boundary half-edges a -> b; fill uses b -> a
        if k <= 8:
            new_v.append(c[None])
            new_f.append(np.column_stack([b, a, np.full(k, nv)]))
            nv += 1
            continue
        inner = 0.5 * (ring + c)
        ii = nv + np.arange(k)  # inner ring, one per boundary vertex
        ic = nv + k  # centre
        ib = np.roll(ii, -1)
        new_v += [inner, c[None]]
        new_f += [
            np.column_stack([b, a, ii]),
            np.column_stack([b, ii, ib]),
            np.column_stack([ib, ii, np.full(k, ic)]),
        ]
        nv += k + 1
    V = np.concatenate(new_v)
    F = np.concatenate(new_f).astype(np.int64)
    if relax > 0 and nv > len(verts):
        V = _relax_new_vertices(V, F, len(verts), relax)
    return V, F


def _relax_new_vertices(V: np.ndarray, F: np.ndarray, n_fixed: int, steps: int) -> np.ndarray:
    """Uniform Laplacian smoothing of vertices ``n_fixed:`` with the rest fixed."""
    he = F[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    n = len(V)
    A = sparse.coo_matrix((np.ones(len(he)), (he[:, 0], he[:, 1])), shape=(n, n)).tocsr()
    A = ((A + A.T) > 0).astype(float)
    deg = np.maximum(np.asarray(A.sum(axis=1)).ravel(), 1.0)
    V = V.copy()
    for _ in range(steps):
        avg = (A @ V) / deg[:, None]
        V[n_fixed:] = avg[n_fixed:]
    return V


# --------------------------------------------------------------------------- cleaning


def orient_outward(verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Flip the winding of a closed, consistently wound mesh if its volume is negative."""
    return faces[:, ::-1].copy() if signed_volume(verts, faces) < 0 else faces


def clean_mesh(
    verts: np.ndarray,
    faces: np.ndarray,
    *,
    target_triangles: int | None = None,
    taubin_iterations: int = 10,
    keep_largest: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Tidy a marching-cubes/Poisson mesh into a compact, smooth triangle mesh.

    Steps (open3d): merge duplicated vertices, drop degenerate/duplicated
    triangles and unreferenced vertices, keep the largest connected component,
    optionally quadric-decimate to ``target_triangles`` (QEM keeps the shape
    while merging marching-cubes slivers into well-shaped triangles), then a
    few Taubin λ/μ smoothing steps (smoothing without shrinkage).

    Parameters
    ----------
    verts : (V, 3) float ndarray
    faces : (F, 3) int ndarray
    target_triangles : int, optional
        Decimate to about this many triangles (only if the mesh has more).
    taubin_iterations : int
        Taubin smoothing iterations (0 = none).
    keep_largest : bool
        Keep only the connected component with the most triangles.

    Returns
    -------
    verts : (V', 3) float ndarray
    faces : (F', 3) int ndarray
        Outward oriented if the result is closed.
    """
    m = to_open3d(verts, faces)
    m.remove_duplicated_vertices()
    m.remove_degenerate_triangles()
    m.remove_duplicated_triangles()
    m.remove_unreferenced_vertices()
    if keep_largest:
        labels, counts, _ = m.cluster_connected_triangles()
        labels = np.asarray(labels)
        if len(counts) > 1:
            m.remove_triangles_by_mask(labels != int(np.argmax(counts)))
            m.remove_unreferenced_vertices()
    if target_triangles is not None and len(m.triangles) > target_triangles:
        m = m.simplify_quadric_decimation(target_number_of_triangles=int(target_triangles))
        m.remove_degenerate_triangles()
        m.remove_unreferenced_vertices()
    if taubin_iterations > 0:
        m = m.filter_smooth_taubin(number_of_iterations=int(taubin_iterations))
    v, f = from_open3d(m)
    return v, orient_outward(v, f)


# --------------------------------------------------------------------------- checks


def check_genus0(
    verts: np.ndarray,
    faces: np.ndarray,
    *,
    self_intersection: bool = True,
    raise_on_fail: bool = True,
    name: str = "mesh",
) -> dict:
    """Check that a mesh is one closed, manifold, outward, non-self-intersecting sphere.

    Checks, in order (cheap first): ``finite``, ``unreferenced_vertices``,
    ``connected`` (one component), ``closed`` (no boundary edges),
    ``edge_manifold`` (no edge in > 2 faces), ``oriented`` (consistent
    winding), ``vertex_manifold`` (one fan of faces per vertex), ``euler``
    (V − E + F = 2), ``outward`` (positive signed volume),
    ``self_intersection`` (open3d's exact triangle-triangle test, about
    quadratic in size: ~1 s at 20k triangles).

    Parameters
    ----------
    verts : (V, 3) float ndarray
    faces : (F, 3) int ndarray
    self_intersection : bool
        Run the (slowest) self-intersection test.
    raise_on_fail : bool
        Raise :class:`MeshCheckError` on the first failed check; otherwise
        run them all and return the report with ``ok = False``.
    name : str
        Name of the mesh for messages.

    Returns
    -------
    dict
        Measured values (``n_vertices``, ``n_faces``, ``n_components``,
        ``n_boundary_edges``, ``n_nonmanifold_edges``, ``n_misoriented_edges``,
        ``euler``, ``area`` µm², ``volume`` µm³, ``min_quality``, ...), one
        boolean per check under ``checks`` and ``ok``.
    """
    verts = np.asarray(verts, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    rep: dict = {"n_vertices": int(len(verts)), "n_faces": int(len(faces)), "checks": {}}
    checks = rep["checks"]

    def record(check: str, passed: bool, detail: str) -> None:
        checks[check] = bool(passed)
        if not passed and raise_on_fail:
            rep["ok"] = False
            raise MeshCheckError(f"{name}: mesh check '{check}' failed: {detail}", check, rep)

    if len(faces) == 0:
        record("nonempty", False, "no triangles")
    record("finite", bool(np.isfinite(verts).all()), "NaN/inf vertex coordinates")
    n_unref = int(len(verts) - len(np.unique(faces)))
    rep["n_unreferenced_vertices"] = n_unref
    record("unreferenced_vertices", n_unref == 0, f"{n_unref} vertices not used by any face")
    rep["n_components"] = n_components(len(verts), faces)
    record("connected", rep["n_components"] == 1, f"{rep['n_components']} connected components")
    es = edge_stats(faces)
    rep["n_edges"] = int(len(es["edges"]))
    rep["n_boundary_edges"] = es["n_boundary"]
    rep["n_nonmanifold_edges"] = es["n_nonmanifold"]
    rep["n_misoriented_edges"] = es["n_misoriented"]
    record("closed", es["n_boundary"] == 0, f"{es['n_boundary']} boundary edges (holes)")
    record("edge_manifold", es["n_nonmanifold"] == 0, f"{es['n_nonmanifold']} edges in >2 faces")
    record(
        "oriented", es["n_misoriented"] == 0, f"{es['n_misoriented']} inconsistently wound edges"
    )
    m = to_open3d(verts, faces)
    record("vertex_manifold", bool(m.is_vertex_manifold()), "a vertex has more than one face fan")
    rep["euler"] = euler_characteristic(faces, rep["n_edges"])
    record("euler", rep["euler"] == 2, f"Euler characteristic {rep['euler']} != 2 (not genus 0)")
    rep["area"] = mesh_area(verts, faces)
    rep["volume"] = signed_volume(verts, faces)
    record("outward", rep["volume"] > 0, f"signed volume {rep['volume']:.6g} <= 0 (inward faces)")
    q = triangle_quality(verts, faces)
    rep["min_quality"] = float(q.min())
    rep["median_quality"] = float(np.median(q))
    if self_intersection:
        si = bool(m.is_self_intersecting())
        record("self_intersection", not si, "triangles intersect each other")
    rep["ok"] = all(checks.values())
    return rep


def relax_tangential(
    verts: np.ndarray, faces: np.ndarray, *, iterations: int = 5, step: float = 0.5
) -> np.ndarray:
    """Even out triangle shapes by moving vertices within their tangent planes.

    Each step moves every vertex a fraction ``step`` toward the mean of its
    neighbours, with the component along the vertex normal removed, so the
    surface shape is kept (to second order in the move) while triangles
    become closer to equilateral.

    Parameters
    ----------
    verts : (V, 3) float ndarray
    faces : (F, 3) int ndarray
        Closed or open mesh (boundary vertices are held fixed).
    iterations : int
    step : float
        In (0, 1].

    Returns
    -------
    (V, 3) float ndarray
        Relaxed vertex positions; connectivity unchanged.
    """
    n = len(verts)
    he = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    A = sparse.coo_matrix((np.ones(len(he)), (he[:, 0], he[:, 1])), shape=(n, n)).tocsr()
    A = ((A + A.T) > 0).astype(float)
    deg = np.maximum(np.asarray(A.sum(axis=1)).ravel(), 1.0)
    es = edge_stats(faces)
    fixed = np.zeros(n, dtype=bool)
    fixed[es["edges"][es["counts"] == 1].ravel()] = True
    V = np.asarray(verts, dtype=float).copy()
    for _ in range(iterations):
        v = V[faces]
        fn = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])  # area-weighted face normals
        vn = np.zeros_like(V)
        for k in range(3):
            np.add.at(vn, faces[:, k], fn)
        vn /= np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-300)
        d = (A @ V) / deg[:, None] - V
        d -= np.einsum("ij,ij->i", d, vn)[:, None] * vn
        d[fixed] = 0.0
        V += step * d
    return V


def repair_mesh(
    verts: np.ndarray,
    faces: np.ndarray,
    *,
    max_loop: int | None = 200,
    self_intersection: bool = True,
    name: str = "mesh",
) -> tuple[np.ndarray, np.ndarray, dict]:
    """Make an input mesh (e.g. a segmented light-sheet surface) a checked genus-0 sphere.

    Merges duplicated vertices, drops degenerate/duplicated triangles and
    unused vertices, closes holes (:func:`close_holes`), orients faces
    outward and runs :func:`check_genus0`.

    Parameters
    ----------
    verts : (V, 3) float ndarray
        µm.
    faces : (F, 3) int ndarray
    max_loop : int, optional
        Largest hole (boundary edges per loop) that will be closed.
    self_intersection : bool
        Include the self-intersection test.
    name : str
        Used in error messages (e.g. the file name).

    Returns
    -------
    verts : (V', 3) float ndarray
    faces : (F', 3) int ndarray
    report : dict
        :func:`check_genus0` report plus ``n_holes_closed`` and
        ``n_boundary_edges_in``.

    Raises
    ------
    MeshCheckError
        Naming the failed check.
    """
    m = to_open3d(verts, faces)
    m.remove_duplicated_vertices()
    m.remove_degenerate_triangles()
    m.remove_duplicated_triangles()
    m.remove_unreferenced_vertices()
    v, f = from_open3d(m)
    loops = boundary_loops(f)
    n_bnd = int(sum(len(lp) for lp in loops))
    v, f = close_holes(v, f, max_loop=max_loop)
    f = orient_outward(v, f)
    rep = check_genus0(v, f, self_intersection=self_intersection, name=name)
    rep.update(n_holes_closed=len(loops), n_boundary_edges_in=n_bnd)
    return v, f, rep
