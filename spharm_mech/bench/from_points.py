"""Benchmark of ``from-points`` on the BDTNP nuclei: wall time and peak memory per stage.

Every stage runs in a fresh child process (``spawn``), so its peak resident
memory (``getrusage(RUSAGE_SELF).ru_maxrss``, which covers C/C++ allocations
in open3d, LAPACK, ... that ``tracemalloc`` does not see) belongs to that
stage alone; the import footprint of the child is reported beside it. The
whole chain runs once more in one child for its total time and peak. The
surfacing baselines (scipy's dense RBF, open3d screened Poisson) run in the
same benchmark via :func:`spharm_mech.bench.surfacing.benchmark_surfacing`
and are reported as ratios to our surfacing time.

Targets (issue 3, this 2-core machine): surfacing ≤ 10 s,
parameterisation ≤ 10 s, fit ≤ 2 s, whole from-points ≤ 25 s, peak ≤ 3 GB.
"""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from spharm_mech.bench.timing import peak_rss_mb

#: Targets per stage (s) and for the peak resident memory (MB).
TARGETS = {"surface": 10.0, "parameterize": 10.0, "fit": 2.0, "from_points": 25.0}
PEAK_TARGET_MB = 3072.0


def _load_points(geometry: str, dge: str | None):
    from spharm_mech.io.points import read_bdtnp

    return read_bdtnp(geometry, dge)


def _stage_worker(stage: str, geometry: str, dge: str | None, work: str, lmax: int) -> dict:
    """Run one stage in this (fresh) process; returns times (s) and peak RSS (MB)."""
    # import everything the stage needs first, so the import footprint is separate
    from spharm_mech.fit.config import ReconstructConfig
    from spharm_mech.fit.fields import transfer_fields
    from spharm_mech.fit.pipeline import fit_mesh
    from spharm_mech.parameterize import parameterize_sphere
    from spharm_mech.reconstruct import reconstruct_surface
    from spharm_mech.stages.chain import _finish, shape_from_points

    cloud = _load_points(geometry, dge)
    out: dict = {"stage": stage, "import_rss_mb": peak_rss_mb()}
    mesh_file, map_file = Path(work) / "mesh.npz", Path(work) / "map.npz"
    config = ReconstructConfig(lmax=lmax)
    t = time.perf_counter()
    if stage == "surface":
        surf = reconstruct_surface(cloud)
        out["wall_s"] = time.perf_counter() - t
        out["steps"] = surf.timings
        out["n_faces"] = int(len(surf.faces))
        np.savez(mesh_file, verts=surf.verts, faces=surf.faces)
    elif stage == "parameterize":
        mesh = np.load(mesh_file)
        smap = parameterize_sphere(mesh["verts"], mesh["faces"])
        out["wall_s"] = time.perf_counter() - t
        out["flipped_triangles"] = smap.quality["flipped_triangles"]
        out["area_log_ratio_abs_p95"] = smap.quality["area_log_ratio_abs_p95"]
        np.savez(map_file, theta=smap.theta, phi=smap.phi)
    elif stage == "fit":
        mesh, smap = np.load(mesh_file), np.load(map_file)
        verts, faces = mesh["verts"], mesh["faces"]
        fields, _ = transfer_fields(cloud.xyz, cloud.genes, verts)
        shape, report = fit_mesh(verts, faces, smap["theta"], smap["phi"], lmax=lmax, fields=fields)
        out["wall_s"] = time.perf_counter() - t
        out["n_fields"] = len(fields)
        timings = {"fit": out["wall_s"]}
        _finish(shape, config, timings, lambda _: None, points=cloud.xyz, verts=verts)
        out["fit_report_s"] = timings["fit_report"]
        out["align_s"] = timings["align"]
        out["point_distance"] = shape.metadata["fit"]["point_distance"]
    elif stage == "from_points":
        result = shape_from_points(cloud, config)
        out["wall_s"] = time.perf_counter() - t
        out["timings"] = result.timings
    elif stage == "baselines":
        from spharm_mech.bench.surfacing import benchmark_surfacing

        out.update(benchmark_surfacing(cloud.xyz))
        out["wall_s"] = time.perf_counter() - t
    else:
        raise ValueError(f"unknown stage {stage!r}")
    out["peak_rss_mb"] = peak_rss_mb()
    return out


def _in_child(stage: str, *args) -> dict:
    with ProcessPoolExecutor(max_workers=1, mp_context=get_context("spawn")) as pool:
        return pool.submit(_stage_worker, stage, *args).result()


def bench_from_points(
    geometry: str | os.PathLike,
    dge: str | os.PathLike | None = None,
    *,
    lmax: int = 36,
    baselines: bool = True,
    print_line: Callable[[str], None] = print,
) -> dict:
    """Time and measure memory of each from-points stage on a point cloud.

    Parameters
    ----------
    geometry, dge : path-like
        BDTNP ``geometry.txt`` (6,078 nuclei) and ``dge.txt`` (84 genes), or
        any points file / gene table :func:`spharm_mech.io.points.read_bdtnp` reads.
    lmax : int
    baselines : bool
        Also time scipy's dense RBF (extrapolated from a subset, see
        :func:`~spharm_mech.bench.surfacing.benchmark_surfacing`) and open3d
        Poisson, and print them as ratios to our surfacing.
    print_line : callable
        Receives one line per result.

    Returns
    -------
    dict
        Per stage (``surface``, ``parameterize``, ``fit``, ``from_points``,
        ``baselines``): ``wall_s``, ``peak_rss_mb``, ``import_rss_mb`` and
        stage details; ``targets_met`` (dict of bool).
    """
    geometry = str(geometry)
    dge = None if dge is None else str(dge)
    results: dict = {}
    with tempfile.TemporaryDirectory(prefix="spharm-bench-") as work:
        for stage in ("surface", "parameterize", "fit", "from_points"):
            r = _in_child(stage, geometry, dge, work, lmax)
            results[stage] = r
            extra = ""
            if stage == "fit":
                extra = (
                    f" ({r['n_fields']} gene fields; + distance report {r['fit_report_s']:.2f} s, "
                    f"align {r['align_s']:.2f} s)"
                )
            elif stage == "from_points":
                extra = " (" + ", ".join(f"{k} {v:.2f}" for k, v in r["timings"].items()) + ")"
            print_line(
                f"from-points {stage:<12} {r['wall_s']:6.2f} s (target <= "
                f"{TARGETS[stage]:.0f} s), peak RSS {r['peak_rss_mb']:6.0f} MB "
                f"(imports {r['import_rss_mb']:.0f} MB){extra}"
            )
        if baselines:
            r = _in_child("baselines", geometry, dge, work, lmax)
            results["baselines"] = r
            print_line(
                f"surfacing baselines, same run: ours {r['ours_s']:.2f} s, open3d Poisson "
                f"{r['poisson_s']:.2f} s (= {r['poisson_vs_ours']:.2f}x ours), dense scipy RBF "
                f"fit {r['dense_fit_full_s']:.1f} s + band evaluation "
                f"{r['dense_eval_band_s']:.1f} s (= {r['dense_vs_ours']:.1f}x ours; {r['note']})"
            )
    peak = max(r["peak_rss_mb"] for k, r in results.items() if k != "baselines")
    met = {k: results[k]["wall_s"] <= v for k, v in TARGETS.items()}
    met["peak_memory"] = peak <= PEAK_TARGET_MB
    results["targets_met"] = met
    results["peak_rss_mb"] = peak
    print_line(
        f"from-points peak RSS {peak:.0f} MB (target <= {PEAK_TARGET_MB:.0f} MB); targets met: "
        + ", ".join(f"{k} {'yes' if v else 'NO'}" for k, v in met.items())
    )
    return results


__all__ = ["PEAK_TARGET_MB", "TARGETS", "bench_from_points"]
