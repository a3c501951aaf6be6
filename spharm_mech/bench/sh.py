"""SH transforms benchmark: the Gauss–Legendre × FFT transforms against dense basis products."""

from __future__ import annotations

import numpy as np

from spharm_mech.bench.timing import median_time
from spharm_mech.sh.basis import real_sh
from spharm_mech.sh.transform import DERIVATIVES, SHGrid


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
