"""Benchmarks: our code against a baseline run in the same process, as ratios.

Timings are medians over repeats (the machine is shared and noisy). Nothing
here asserts a time; ``spharm-mech bench`` prints the numbers.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from spharm_mech.sh.basis import real_sh
from spharm_mech.sh.transform import DERIVATIVES, SHGrid


def median_time(func: Callable[[], object], repeats: int = 7) -> float:
    """Median wall time (s) of ``repeats`` calls of ``func`` after one warm-up call."""
    func()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def bench_sh_transforms(lmax: int = 36, repeats: int = 7, seed: int = 0) -> dict:
    """Synthesis of x, y, z and all first/second derivatives plus analysis, fast vs dense.

    The dense baseline precomputes the (points × coefficients) basis matrices
    of value and the five derivatives on the same grid (setup not timed), then
    does six matrix products for synthesis and one weighted transpose product
    for analysis — what a straightforward numpy implementation does.

    Returns
    -------
    dict
        ``lmax``, ``grid``, ``fast_s``, ``dense_s``, ``speedup`` and the max
        difference between the two results (a correctness check).
    """
    grid = SHGrid(lmax)
    rng = np.random.default_rng(seed)
    coeffs = rng.normal(size=((lmax + 1) ** 2, 3)) / (1.0 + np.arange((lmax + 1) ** 2))[:, None]
    names = tuple(DERIVATIVES)

    def fast():
        out = grid.synthesize_many(coeffs, names)
        return out, grid.analyze(out["value"])

    theta, phi = grid.mesh()
    basis = real_sh(lmax, theta.ravel(), phi.ravel(), derivatives=2)
    keys = {
        "value": "y",
        "theta": "y_t",
        "phi": "y_p",
        "theta2": "y_tt",
        "thetaphi": "y_tp",
        "phi2": "y_pp",
    }
    weights = (grid.solid_angle_weights / (4.0 * np.pi)).ravel()

    def dense():
        out = {d: basis[keys[d]] @ coeffs for d in names}
        return out, basis["y"].T @ (weights[:, None] * out["value"])

    fast_out, fast_coeffs = fast()
    dense_out, dense_coeffs = dense()
    diff = max(float(np.abs(fast_out[d].reshape(-1, 3) - dense_out[d]).max()) for d in names)
    diff = max(diff, float(np.abs(fast_coeffs - dense_coeffs).max()))
    t_fast = median_time(fast, repeats)
    t_dense = median_time(dense, repeats)
    return {
        "lmax": lmax,
        "grid": [grid.n_theta, grid.n_phi],
        "fast_s": t_fast,
        "dense_s": t_dense,
        "speedup": t_dense / t_fast,
        "max_abs_difference": diff,
    }


#: The shared real-data folder (``../shared/data`` next to the project root).
DATA_DIR = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"


def run_benchmarks(stages: list[str], print_line: Callable[[str], None] = print) -> dict:
    """Run the named benchmark stages and print one line per result."""
    results: dict[str, dict] = {}
    if "sh" in stages:
        r = bench_sh_transforms()
        results["sh"] = r
        print_line(
            f"SH transforms L={r['lmax']} grid {r['grid'][0]}x{r['grid'][1]}: synthesis of x,y,z "
            f"+ 5 derivatives + analysis: fast {r['fast_s'] * 1e3:.2f} ms, dense "
            f"{r['dense_s'] * 1e3:.2f} ms -> {r['speedup']:.1f}x faster "
            f"(max |difference| {r['max_abs_difference']:.1e})"
        )
    if "reconstruct" in stages:
        bdtnp = DATA_DIR / "bdtnp"
        if not (bdtnp / "geometry.txt").is_file():
            print_line(f"reconstruct: skipped, BDTNP data not found in {bdtnp}")
        else:
            from spharm_mech.fit.bench import bench_from_points

            results["reconstruct"] = bench_from_points(
                bdtnp / "geometry.txt", bdtnp / "dge.txt", print_line=print_line
            )
    if "compare" in stages:
        from spharm_mech.analysis.bench import bench_compare

        results["compare"] = bench_compare(print_line=print_line)
    if "mechanics" in stages:
        original = DATA_DIR / "spharm_mech_original" / "vfi_result.shp3"
        if not original.is_file():
            print_line(f"mechanics: skipped, {original} not found")
        else:
            from spharm_mech.mechanics.bench import bench_mechanics

            results["mechanics"] = bench_mechanics(DATA_DIR, print_line=print_line)
    return results
