"""Timing of :func:`~spharm_mech.parameterize.parameterize_sphere`, for ``spharm-mech bench``.

Run as a script to time two synthetic BDTNP-sized egg shapes (20,480
icosphere triangles; ~43,000 marching-cubes triangles) and any closed meshes
given on the command line::

    python -m spharm_mech.bench.parameterize [MESH.obj|MESH.ply ...]
"""

from __future__ import annotations

import json
import sys
import time
import tracemalloc

import numpy as np

from spharm_mech.parameterize import parameterize_sphere
from spharm_mech.parameterize._geometry import FloatArray, IntArray


def benchmark_parameterize(
    verts: FloatArray, faces: IntArray, *, measure_memory: bool = False, **kwargs
) -> dict:
    """Parameterise one mesh and report wall time and map quality.

    Parameters
    ----------
    verts : (V, 3) float
        Vertex positions (µm).
    faces : (F, 3) int
        Outward-oriented triangles of a closed genus-0 mesh.
    measure_memory : bool
        Also run a second, traced call to report the peak memory allocated
        through Python/numpy (tracing slows numpy down several-fold, so the
        timed call is never traced).
    **kwargs
        Passed to :func:`parameterize_sphere`.

    Returns
    -------
    dict
        ``wall_time_s`` (whole call, untraced), ``n_vertices``, ``n_faces``,
        ``quality`` (the map's quality dict, including per-stage times) and,
        if requested, ``peak_python_mb``; JSON-ready.
    """
    t0 = time.perf_counter()
    result = parameterize_sphere(verts, faces, **kwargs)
    wall = time.perf_counter() - t0
    out = {
        "wall_time_s": float(wall),
        "n_vertices": int(len(verts)),
        "n_faces": int(len(faces)),
        "quality": result.quality,
    }
    if measure_memory:
        tracemalloc.start()
        parameterize_sphere(verts, faces, **kwargs)
        out["peak_python_mb"] = float(tracemalloc.get_traced_memory()[1] / 2**20)
        tracemalloc.stop()
    return out


def _icosphere(subdivisions: int) -> tuple[FloatArray, IntArray]:
    """Unit icosphere by midpoint subdivision (20·4^n triangles, outward)."""
    t = (1.0 + 5**0.5) / 2.0
    v = np.array(
        [
            [-1, t, 0],
            [1, t, 0],
            [-1, -t, 0],
            [1, -t, 0],
            [0, -1, t],
            [0, 1, t],
            [0, -1, -t],
            [0, 1, -t],
            [t, 0, -1],
            [t, 0, 1],
            [-t, 0, -1],
            [-t, 0, 1],
        ],
        dtype=float,
    )
    f = np.array(
        [
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ],
        dtype=np.int64,
    )
    for _ in range(subdivisions):
        edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        uniq, inv = np.unique(edges, axis=0, return_inverse=True)
        mid = len(v) + inv.reshape(3, -1).T  # midpoints of edges 01, 12, 20
        v = np.vstack([v, 0.5 * (v[uniq[:, 0]] + v[uniq[:, 1]])])
        a, b, c = f.T
        ab, bc, ca = mid.T
        f = np.concatenate(
            [np.column_stack(x) for x in ([a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca])]
        )
    return v / np.linalg.norm(v, axis=1, keepdims=True), f


def _egg_icosphere(n_sub: int = 5) -> tuple[FloatArray, IntArray]:
    """BDTNP-sized egg (≈ 400 × 150 × 145 µm) on a radially deformed icosphere."""
    v, f = _icosphere(n_sub)
    x = v * np.array([200.0, 75.0, 72.0])
    x[:, 1:] *= 1.0 + 0.12 * v[:, :1]  # anterior-posterior asymmetry: egg, not ellipsoid
    return x, f


def _egg_marching_cubes(spacing: float = 3.2) -> tuple[FloatArray, IntArray]:
    """The same egg as an isosurface (irregular marching-cubes triangles), ~43k faces."""
    from skimage.measure import marching_cubes

    axes = [np.arange(-s, s + spacing, spacing) + 0.123 * spacing for s in (206.0, 96.0, 96.0)]
    x, y, z = np.meshgrid(*axes, indexing="ij")
    s = 1.0 + 0.12 * x / 200.0
    sdf = np.sqrt((x / 200.0) ** 2 + (y / (75.0 * s)) ** 2 + (z / (72.0 * s)) ** 2) - 1.0
    v, f, _, _ = marching_cubes(sdf, 0.0, spacing=(spacing,) * 3, method="lewiner")
    return v + np.array([a[0] for a in axes]), f.astype(np.int64)


def _main(argv: list[str]) -> None:
    cases: list[tuple[str, FloatArray, IntArray]] = [
        ("egg-icosphere", *_egg_icosphere(5)),
        ("egg-marching-cubes", *_egg_marching_cubes(3.2)),
    ]
    for path in argv:
        import open3d as o3d

        m = o3d.io.read_triangle_mesh(path)
        v, f = np.asarray(m.vertices), np.asarray(m.triangles, dtype=np.int64)
        if len(f) == 0:
            raise SystemExit(f"{path}: no triangles read (missing or unsupported file)")
        try:  # bench convenience only: close small holes (the light-sheet mesh has two)
            from spharm_mech.reconstruct import close_holes, orient_outward

            v, f = close_holes(v, f)
            f = orient_outward(v, f)
        except ImportError:
            pass
        cases.append((path, v, f))
    keys = (
        "flipped_triangles",
        "covering_degree",
        "area_log_ratio_abs_median",
        "area_log_ratio_abs_p95",
        "area_log_ratio_abs_max",
        "conformal_distortion_p95",
        "relax_iterations",
        "time_conformal_s",
        "time_relax_s",
    )
    for name, v, f in cases:
        res = benchmark_parameterize(v, f, measure_memory=True)
        q = res["quality"]
        row = {"mesh": name, "n_faces": res["n_faces"], "wall_time_s": res["wall_time_s"]}
        row.update({k: q[k] for k in keys})
        row["peak_python_mb"] = res["peak_python_mb"]
        print(json.dumps(row))


if __name__ == "__main__":
    _main(sys.argv[1:])
