"""Timing of the surfacing step against the dense-RBF and open3d-Poisson baselines."""

from __future__ import annotations

import time

import numpy as np

from spharm_mech.bench.timing import peak_rss_mb
from spharm_mech.reconstruct.normals import estimate_normals
from spharm_mech.reconstruct.rbf import off_surface_constraints
from spharm_mech.reconstruct.surface import reconstruct_surface

__all__ = ["benchmark_surfacing"]


def _dense_rbf(xyz: np.ndarray, normals: np.ndarray, offset: float, n_eval: int, seed: int):
    """Fit scipy's dense RBFInterpolator (φ = r, linear polynomial); time fit and evaluation."""
    from scipy.interpolate import RBFInterpolator

    centres, values = off_surface_constraints(xyz, normals, offset)
    t = time.perf_counter()
    # scipy's "linear" kernel is −r: the biharmonic kernel, conditionally
    # positive definite of order 1, hence degree=1 (Carr et al. 1997).
    interp = RBFInterpolator(centres, values, kernel="linear", degree=1)
    t_fit = time.perf_counter() - t
    rng = np.random.default_rng(seed)
    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    q = rng.uniform(lo, hi, size=(n_eval, 3))
    t = time.perf_counter()
    interp(q)
    t_eval = time.perf_counter() - t
    return len(centres), t_fit, t_eval


def benchmark_surfacing(
    xyz: np.ndarray,
    *,
    dense_subset: int | None = 1500,
    n_eval: int = 20000,
    seed: int = 0,
) -> dict:
    """Time our surfacing, open3d screened Poisson, and scipy's dense RBF on one cloud.

    Parameters
    ----------
    xyz : (N, 3) float ndarray
        Points, µm (e.g. the 6,078 BDTNP nuclei).
    dense_subset : int or None
        Fit the dense RBF on a random subset of this many surface points
        (3× as many centres) and extrapolate the fit time as O(n³) and the
        evaluation time as O(n) per query point to the full cloud. None = fit
        the full cloud (≈ 85 s and several GB for 6,078 points).
    n_eval : int
        Query points used to time dense evaluation (extrapolated linearly to
        the number of grid values our method evaluates and to the full grid).
    seed : int
        For the subset and the query points.

    Returns
    -------
    dict
        ``n_points``; ``ours_s`` (total wall time of :func:`reconstruct_surface`,
        checks included) and ``ours_steps`` (per step); ``ours_peak_rss_mb``
        (process peak after our run — run this first in a fresh process for
        a meaningful value); ``ours_area``/``ours_volume``; ``poisson_s`` and
        ``poisson_area``/``poisson_volume``; ``dense_n_centres``,
        ``dense_fit_s``, ``dense_eval_s`` (as measured), ``dense_extrapolated``
        (bool), ``dense_fit_full_s``, ``dense_eval_grid_full_s`` (evaluating
        the whole marching-cubes grid), ``dense_eval_band_s`` (only as many
        values as ours); ratios ``dense_vs_ours`` (fit + band evaluation) and
        ``poisson_vs_ours``; ``note`` describing any extrapolation.
    """
    xyz = np.asarray(xyz, dtype=float)
    out: dict = {"n_points": int(len(xyz))}

    t = time.perf_counter()
    ours = reconstruct_surface(xyz)
    out["ours_s"] = time.perf_counter() - t
    out["ours_peak_rss_mb"] = peak_rss_mb()
    out["ours_steps"] = {k: round(v, 3) for k, v in ours.timings.items()}
    out["ours_area"], out["ours_volume"] = ours.checks["area"], ours.checks["volume"]
    out["ours_n_faces"] = int(len(ours.faces))

    t = time.perf_counter()
    poi = reconstruct_surface(xyz, method="poisson")
    out["poisson_s"] = time.perf_counter() - t
    out["poisson_area"], out["poisson_volume"] = poi.checks["area"], poi.checks["volume"]

    # Dense baseline on the same constraint construction (normals, offset).
    normals = estimate_normals(xyz)
    offset = float(ours.params.get("offset") or 1.0)
    n_grid = int(np.prod(ours.params["grid_shape"]))
    n_band = int(ours.params.get("n_evaluated", n_grid))
    n_full = 3 * len(xyz)
    sub = None
    if dense_subset is not None and dense_subset < len(xyz):
        sub = np.random.default_rng(seed).choice(len(xyz), dense_subset, replace=False)
    pts, nrm = (xyz, normals) if sub is None else (xyz[sub], normals[sub])
    n_c, t_fit, t_eval = _dense_rbf(pts, nrm, offset, n_eval, seed)
    out.update(dense_n_centres=n_c, dense_fit_s=t_fit, dense_eval_s=t_eval, dense_n_eval=n_eval)
    scale_fit = (n_full / n_c) ** 3
    per_value = t_eval / n_eval * (n_full / n_c)
    out["dense_extrapolated"] = sub is not None
    out["dense_fit_full_s"] = t_fit * scale_fit
    out["dense_eval_grid_full_s"] = per_value * n_grid
    out["dense_eval_band_s"] = per_value * n_band
    out["dense_vs_ours"] = (out["dense_fit_full_s"] + out["dense_eval_band_s"]) / out["ours_s"]
    out["poisson_vs_ours"] = out["poisson_s"] / out["ours_s"]
    out["note"] = (
        f"dense RBF fitted on {n_c} centres; fit time extrapolated x{scale_fit:.1f} as O(n^3) "
        f"and evaluation linearly in centres to {n_full} centres"
        if sub is not None
        else f"dense RBF fitted on all {n_c} centres; evaluation extrapolated from {n_eval} queries"
    )
    return out
