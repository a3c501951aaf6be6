"""Benchmark of the comparison stage on many tracked points (target: 100,000 points ≤ 5 s).

On a synthetic egg outline at ``lmax`` with a known deformation and synthetic
tracks (setup, not timed), two numbers are measured, each the median over
``repeats`` runs after a warm-up run:

*compute only* (``total_s``, ``parts``)
    The tracks' displacements between two time points (from the tracks table in
    memory), the projection mesh, registration (given transform) and projection
    of the track starts onto the outline, and the predicted flow at their
    material points with all metrics and ``n_boot`` bootstrap replicates per
    region (:func:`~spharm_mech.analysis.compare.compare_flow`). No files, no
    figures.
*full stage on files* (``stage_total_s``, ``stage_parts``)
    What a user of ``spharm-mech compare-tracks`` waits for once Python and the
    libraries are imported: :func:`~spharm_mech.stages.analysis.compare_tracks`
    from the reference and deformed ``.shp3`` files, a plain tracks CSV and a
    transform JSON (written to a temporary folder in the setup) to its outputs
    there. Parts: ``read`` (the two shapes, the tracks CSV, the transform),
    ``compute`` (the compute-only work above), ``write_tables`` (metrics.csv,
    points.csv, report.json) and ``figures`` (the five PNGs, with the interpolated
    observed flow); ``total`` is the whole call. A fresh process pays about 2 s
    more (imports of numpy, scipy, pandas, matplotlib and open3d); time the
    command line for that.

The first run in the process (``first_run_s``, ``stage_first_run_s``) also pays
the one-off open3d (and, for the stage, matplotlib) import. The baseline, in the
same process, is the previous implementation of the compute-only part: the
icosphere mesh of
:meth:`SHShape.triangulate <spharm_mech.surface.shape.SHShape.triangulate>`
(series summed per vertex), and Poisson-weight bootstrap sums
(:func:`_poisson_bootstrap_sums`, weights ~ Poisson(1) per point); its total is
the sum of its parts' medians, where the metrics part is ``compare_flow`` with
``n_boot = 0`` plus that bootstrap of every region.

Run: ``spharm-mech bench --stage compare`` or ``python -m spharm_mech.bench.compare [n_points]``.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from spharm_mech.analysis.config import DEFAULT_N_BOOT


def _poisson_bootstrap_sums(terms: np.ndarray, n_boot: int, seed: int) -> np.ndarray:
    """The previous bootstrap (baseline): sums under Poisson(1) weights, chunked."""
    rng = np.random.default_rng(seed)
    boots = []
    chunk = max(1, int(2e7 // max(len(terms), 1)))
    for start in range(0, n_boot, chunk):
        w = rng.poisson(1.0, size=(min(chunk, n_boot - start), len(terms))).astype(float)
        boots.append(w @ terms)
    return np.concatenate(boots)


def _median_parts(run: Callable[[], dict[str, float]], repeats: int) -> tuple[dict, float]:
    """Median of each part's time over ``repeats`` runs after a warm-up; warm-up total."""
    t0 = time.perf_counter()
    run()
    warm = time.perf_counter() - t0
    samples = [run() for _ in range(repeats)]
    return {k: float(np.median([s[k] for s in samples])) for k in samples[0]}, warm


def _bench_stage_on_files(egg, moved, tracks, n_boot: int, repeats: int) -> tuple[dict, float]:
    """Median parts of :func:`~spharm_mech.stages.analysis.compare_tracks` on files."""
    from spharm_mech.io.shp3 import write_shp3
    from spharm_mech.io.tables import write_csv
    from spharm_mech.stages.analysis import compare_tracks

    with tempfile.TemporaryDirectory(prefix="spharm-bench-compare-") as tmp:
        folder = Path(tmp)
        reference = write_shp3(egg, folder / "reference.shp3")
        deformed = write_shp3(moved, folder / "deformed.shp3")
        tracks_csv = write_csv(tracks, folder / "tracks.csv")
        transform = folder / "transform.json"
        transform.write_text(json.dumps({"rotation": np.eye(3).tolist(), "translation": [0, 0, 0]}))

        def run() -> dict[str, float]:
            parts: dict[str, float] = {}
            t = time.perf_counter()
            compare_tracks(
                reference,
                deformed,
                tracks_csv,
                folder / "out",
                t0=0.0,
                t1=10.0,
                transform_path=transform,
                n_boot=n_boot,
                mirror=False,
                timings=parts,
            )
            parts["total"] = time.perf_counter() - t
            return parts

        return _median_parts(run, repeats)


def bench_compare(
    n_points: int = 100_000,
    lmax: int = 36,
    n_boot: int = DEFAULT_N_BOOT,
    *,
    repeats: int = 3,
    baseline: bool = True,
    stage: bool = True,
    print_line: Callable[[str], None] = print,
) -> dict:
    """Median wall times (s) of the comparison stage and its parts; prints a summary.

    Returns
    -------
    dict
        ``n_points``, ``lmax``, ``n_boot``, ``repeats``, ``parts`` (median s per
        part of the compute-only run), ``total_s`` (median of its end-to-end time),
        ``first_run_s``; with ``baseline`` also ``baseline_parts``,
        ``baseline_total_s``, ``speedup`` and ``max_metric_difference`` (largest
        |difference| of a metric's value between the two, a correctness check); with
        ``stage`` also ``stage_parts`` (median s of ``read``, ``compute``,
        ``write_tables``, ``figures`` and ``total``), ``stage_total_s`` and
        ``stage_first_run_s`` of the full stage on files (see the module docstring).
    """
    from spharm_mech.analysis.compare import _per_point_terms, compare_flow
    from spharm_mech.analysis.flow import flow_at, projection_mesh
    from spharm_mech.analysis.observations import attach_to_surface, track_displacements
    from spharm_mech.analysis.regions import DEFAULT_REGIONS, embryo_coordinates, region_masks
    from spharm_mech.analysis.synthetic import synthetic_tracks
    from spharm_mech.surface.shape import SHShape
    from spharm_mech.synthetic.embryo import egg_outline

    egg = SHShape(egg_outline(lmax))
    moved = egg.coeffs.copy()
    moved[:, 0] *= 1.01
    moved = SHShape(moved)
    tracks = synthetic_tracks(egg, moved, n_points, times=(0.0, 10.0), noise=0.2)
    identity = {"rotation": np.eye(3)}
    tables = {}

    def compute(make_mesh, boot: int, key: str) -> dict[str, float]:
        parts = {}
        t = time.perf_counter()
        obs = track_displacements(tracks, 0.0, 10.0)
        parts["track_displacements"] = time.perf_counter() - t
        t = time.perf_counter()
        mesh = make_mesh()
        parts["projection_mesh"] = time.perf_counter() - t
        t = time.perf_counter()
        att = attach_to_surface(obs, egg, transform=identity, mesh=mesh)
        parts["register_project"] = time.perf_counter() - t
        t = time.perf_counter()
        x_ext = (float(mesh.verts[:, 0].min()), float(mesh.verts[:, 0].max()))
        result = compare_flow(egg, moved, att, n_boot=boot, x_extent=x_ext)
        parts["flow_metrics_bootstrap"] = time.perf_counter() - t
        parts["total"] = sum(parts.values())
        tables[key] = (result.table, att, x_ext)
        return parts

    parts, warm = _median_parts(
        lambda: compute(lambda: projection_mesh(egg), n_boot, "new"), repeats
    )
    out: dict = {
        "n_points": n_points,
        "lmax": lmax,
        "n_boot": n_boot,
        "repeats": repeats,
        "parts": parts,
        "total_s": parts["total"],
        "first_run_s": warm,
    }
    head = f"compare stage, {n_points} tracked points, L={lmax}, {n_boot} bootstraps/region"
    line = f"{head}, compute only: {parts['total']:.2f} s (median of {repeats})"
    if baseline:
        base, base_warm = _median_parts(
            lambda: compute(lambda: egg.triangulate(6), 0, "base"), repeats
        )
        # the baseline's bootstrap: Poisson weights over each region's per-point terms
        _, att, x_ext = tables["base"]
        pred = flow_at(egg, moved, att.projection.theta, att.projection.phi)
        sim_v = pred.tangential_velocity
        obs_v = att.velocity - np.einsum("nk,nk->n", att.velocity, pred.normal)[:, None] * (
            pred.normal
        )
        masks = region_masks(embryo_coordinates(pred.position, x_ext), DEFAULT_REGIONS)
        region_terms = [
            _per_point_terms(sim_v[m], obs_v[m], pred.normal[m], 1e-9)[0]
            for m in (mask & att.near_surface for mask in masks.values())
            if m.any()
        ]

        def poisson():
            t = time.perf_counter()
            for terms in region_terms:
                _poisson_bootstrap_sums(terms, n_boot, 0)
            return {"bootstrap": time.perf_counter() - t}

        boot, _ = _median_parts(poisson, repeats)
        base["flow_metrics_bootstrap"] += boot["bootstrap"]
        base["total"] += boot["bootstrap"]
        keys = ["region", "metric"]
        both = tables["new"][0].merge(tables["base"][0], on=keys, suffixes=("", "_base"))
        diff = np.abs(both["value"] - both["value_base"]).to_numpy(float)
        out.update(
            baseline_parts=base,
            baseline_total_s=base["total"],
            baseline_first_run_s=base_warm,
            speedup=base["total"] / parts["total"],
            max_metric_difference=float(np.nanmax(diff)),
        )
        line += (
            f"; baseline (icosphere mesh by per-vertex series sums, Poisson-weight bootstrap) "
            f"{base['total']:.2f} s -> {out['speedup']:.1f}x faster"
        )
    print_line(line)
    names = [k for k in parts if k != "total"]
    for k in names:
        extra = f" (baseline {out['baseline_parts'][k]:.3f} s)" if baseline else ""
        print_line(f"  {k:24s} {parts[k]:7.3f} s{extra}")
    print_line(
        f"  first run in the process: {warm:.2f} s (pays the open3d import)"
        + (
            f"; the baseline's {out['baseline_first_run_s']:.2f} s (builds the icosphere)"
            if baseline
            else ""
        )
    )
    if baseline:
        print_line(
            "  largest |difference| of a metric value, new vs baseline: "
            f"{out['max_metric_difference']:.2e}"
        )
    if stage:
        stage_parts, stage_warm = _bench_stage_on_files(egg, moved, tracks, n_boot, repeats)
        out.update(
            stage_parts=stage_parts,
            stage_total_s=stage_parts["total"],
            stage_first_run_s=stage_warm,
        )
        print_line(
            f"{head}, full stage on files (compare_tracks: read CSV, compute, write tables, "
            f"figures): {stage_parts['total']:.2f} s (median of {repeats}; target <= 5 s)"
        )
        for k in ("read", "compute", "write_tables", "figures"):
            print_line(f"  {k:24s} {stage_parts[k]:7.3f} s")
        print_line(f"  first run in the process: {stage_warm:.2f} s (pays the matplotlib import)")
    return out


if __name__ == "__main__":
    bench_compare(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
