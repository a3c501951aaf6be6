"""Benchmark of the comparison stage on many tracked points (target: 100,000 points ≤ 5 s).

Times, on a synthetic egg outline at ``lmax`` with a known deformation:
projection of the track starts onto the outline (level-6 mesh, open3d), the
predicted flow at their material points, and all metrics with bootstrap
intervals per region (:func:`~spharm_mech.analysis.compare.compare_flow`).
Reading CSVs and figures are not included.

Run: ``python -m spharm_mech.analysis.bench [n_points]``.
"""

from __future__ import annotations

import sys
import time

import numpy as np


def bench_compare(n_points: int = 100_000, lmax: int = 36, n_boot: int = 200) -> dict[str, float]:
    """Wall times (s) of the comparison stage's parts; prints one line each."""
    from spharm_mech.analysis.compare import compare_flow
    from spharm_mech.analysis.observations import attach_to_surface, track_displacements
    from spharm_mech.analysis.synthetic import synthetic_tracks
    from spharm_mech.surface.shape import SHShape
    from spharm_mech.synthetic.embryo import egg_outline

    egg = SHShape(egg_outline(lmax))
    moved = egg.coeffs.copy()
    moved[:, 0] *= 1.01
    moved = SHShape(moved)
    tracks = synthetic_tracks(egg, moved, n_points, times=(0.0, 10.0), noise=0.2)
    times = {}
    t0 = time.perf_counter()
    obs = track_displacements(tracks, 0.0, 10.0)
    times["track_displacements"] = time.perf_counter() - t0
    t = time.perf_counter()
    mesh = egg.triangulate(6)
    times["triangulate_level6"] = time.perf_counter() - t
    t = time.perf_counter()
    obs = attach_to_surface(obs, egg, transform={"rotation": np.eye(3)}, mesh=mesh)
    times["project_to_surface"] = time.perf_counter() - t
    t = time.perf_counter()
    x_ext = (float(mesh.verts[:, 0].min()), float(mesh.verts[:, 0].max()))
    compare_flow(egg, moved, obs, n_boot=n_boot, x_extent=x_ext)
    times["compare_flow"] = time.perf_counter() - t
    times["total"] = time.perf_counter() - t0
    for k, v in times.items():
        print(f"bench_compare[{n_points} points, L={lmax}]: {k:22s} {v:7.2f} s")
    return times


if __name__ == "__main__":
    bench_compare(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
