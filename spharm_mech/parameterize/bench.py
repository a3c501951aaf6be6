"""Timing of :func:`~spharm_mech.parameterize.parameterize_sphere`, for ``spharm-mech bench``.

Run as a script to time a synthetic ~30,000-triangle embryo-sized ellipsoid
(and the light-sheet mesh when ``../shared/data`` is present)::

    python -m spharm_mech.parameterize.bench [MESH.obj|MESH.ply ...]
"""

from __future__ import annotations

import json
import sys
import time
import tracemalloc

import numpy as np

from ._geometry import FloatArray, IntArray
from .spherical import parameterize_sphere


def benchmark_parameterize(verts: FloatArray, faces: IntArray, **kwargs) -> dict:
    """Parameterise one mesh and report wall time and map quality.

    Parameters
    ----------
    verts : (V, 3) float
        Vertex positions (µm).
    faces : (F, 3) int
        Outward-oriented triangles of a closed genus-0 mesh.
    **kwargs
        Passed to :func:`parameterize_sphere`.

    Returns
    -------
    dict
        ``wall_time_s`` (whole call), ``peak_python_mb`` (peak of memory
        allocated through Python/numpy during the call, MB), ``n_vertices``,
        ``n_faces`` and ``quality`` (the map's quality dict, including the
        per-stage times); JSON-ready.
    """
    tracemalloc.start()
    t0 = time.perf_counter()
    result = parameterize_sphere(verts, faces, **kwargs)
    wall = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {
        "wall_time_s": float(wall),
        "peak_python_mb": float(peak / 2**20),
        "n_vertices": int(len(verts)),
        "n_faces": int(len(faces)),
        "quality": result.quality,
    }


def _icosphere(subdivisions: int) -> tuple[FloatArray, IntArray]:
    """Unit icosphere by midpoint subdivision (20·4^n triangles, outward)."""
    t = (1.0 + 5**0.5) / 2.0
    v = np.array(
        [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
         [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]],
        dtype=float,
    )
    f = np.array(
        [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]],
        dtype=np.int64,
    )
    for _ in range(subdivisions):
        edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        uniq, inv = np.unique(edges, axis=0, return_inverse=True)
        mid = len(v) + inv.reshape(3, -1).T  # midpoints of edges 01, 12, 20
        v = np.vstack([v, 0.5 * (v[uniq[:, 0]] + v[uniq[:, 1]])])
        a, b, c = f.T
        ab, bc, ca = mid.T
        f = np.concatenate([np.column_stack(x) for x in
                            ([a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca])])
    return v / np.linalg.norm(v, axis=1, keepdims=True), f


def _embryo_like(n_sub: int = 6) -> tuple[FloatArray, IntArray]:
    """BDTNP-sized egg shape (≈ 400 × 150 × 150 µm) on a radially deformed icosphere."""
    v, f = _icosphere(n_sub)
    x = v * np.array([200.0, 75.0, 72.0])
    x[:, 1] *= 1.0 + 0.12 * v[:, 0]  # anterior-posterior asymmetry: egg, not ellipsoid
    x[:, 2] *= 1.0 + 0.12 * v[:, 0]
    return x, f


def _main(argv: list[str]) -> None:
    cases: list[tuple[str, FloatArray, IntArray]] = []
    v, f = _embryo_like(5)
    cases.append(("egg-icosphere-20k", v, f))
    v, f = _embryo_like(6)
    # 81,920 triangles is beyond the target; use a 4:1 decimation-free middle size
    cases.append(("egg-icosphere-82k", v, f))
    for path in argv:
        import open3d as o3d

        m = o3d.io.read_triangle_mesh(path)
        cases.append((path, np.asarray(m.vertices), np.asarray(m.triangles)))
    for name, v, f in cases:
        res = benchmark_parameterize(v, f)
        q = res["quality"]
        print(json.dumps({"mesh": name, **{k: res[k] for k in ("wall_time_s", "n_faces")},
                          **{k: q[k] for k in ("flipped_triangles", "covering_degree",
                                               "area_log_ratio_abs_p95",
                                               "area_log_ratio_abs_max",
                                               "conformal_distortion_p95",
                                               "relax_iterations")}}))


if __name__ == "__main__":
    _main(sys.argv[1:])
