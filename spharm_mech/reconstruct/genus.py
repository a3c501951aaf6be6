"""The genus-0 check of a triangle mesh: one closed, manifold, outward sphere.

:func:`check_genus0` measures and checks, cheapest first; a failure is a
:class:`MeshCheckError` naming the check (or, without raising, ``ok = False``).
"""

from __future__ import annotations

import numpy as np

from spharm_mech.errors import InputError
from spharm_mech.reconstruct.mesh_io import to_open3d
from spharm_mech.surface.mesh import (
    edge_stats,
    euler_characteristic,
    mesh_area,
    n_components,
    signed_volume,
    triangle_quality,
)

__all__ = ["MeshCheckError", "check_genus0"]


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
