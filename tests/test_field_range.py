"""Min–max normalisation: an SH field's extremes found to 1e-6 of its range.

The reference is a brute-force search independent of sh_field_range: a grid 4× finer
than the mechanics', then Nelder–Mead in (θ, φ) from each of its most extreme nodes.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize

from spharm_mech.activity.signals import sh_field_range
from spharm_mech.io.shp3 import read_shp3
from spharm_mech.sh.transform import SHGrid, evaluate

VFI = Path("../shared/data/spharm_mech_original/vfi_result.shp3")


def brute_force_range(coeffs: np.ndarray, lmax: int, starts: int = 12) -> tuple[float, float]:
    fine = SHGrid(lmax, oversampling=12)
    values = fine.synthesize(coeffs)
    out = []
    for sign in (1.0, -1.0):  # minimise sign·f: min, then −max
        order = np.argsort(sign * values.ravel())[:starts]
        best = np.inf
        for flat in order:
            j, k = np.unravel_index(flat, values.shape)

            def f(x, sign=sign):
                return sign * evaluate(coeffs, np.array([x[0]]), np.array([x[1]]))[0]

            res = minimize(
                f,
                [fine.theta[j], fine.phi[k]],
                method="Nelder-Mead",
                options={"xatol": 1e-10, "fatol": 1e-14, "maxiter": 2000},
            )
            best = min(best, res.fun)
        out.append(sign * best)
    return out[0], out[1]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_field_extremes_match_brute_force(seed):
    lmax = 12
    rng = np.random.default_rng(seed)
    degree = np.repeat(np.arange(lmax + 1), 2 * np.arange(lmax + 1) + 1)
    coeffs = rng.normal(size=(lmax + 1) ** 2) / (1.0 + degree)  # many comparable extrema
    lo, hi = sh_field_range(coeffs, SHGrid(lmax))
    true_lo, true_hi = brute_force_range(coeffs, lmax)
    span = true_hi - true_lo
    # never beyond the true extremes (they are values at real points) and within 1e-6
    assert true_lo - 1e-12 * span <= lo <= true_lo + 1e-6 * span
    assert true_hi - 1e-6 * span <= hi <= true_hi + 1e-12 * span


@pytest.mark.realdata
def test_dorsal_minimum_near_the_pole_is_found():
    """The BDTNP dorsal field's minimum sits in a trough by the posterior pole."""
    if not VFI.is_file():
        if os.environ.get("CI"):
            pytest.fail(f"{VFI} missing (real data required in CI)")
        pytest.skip(f"{VFI} is absent (real data)")
    shape = read_shp3(VFI)
    coeffs = shape.fields["dorsal"]
    grid = shape.grid()
    lo, hi = sh_field_range(coeffs, grid)
    true_lo, true_hi = brute_force_range(coeffs, shape.lmax, starts=4)
    span = true_hi - true_lo
    assert abs(lo - true_lo) <= 1e-6 * span and abs(hi - true_hi) <= 1e-6 * span
    # the grid's own minimum is off by more than the tolerance: refinement matters here
    assert grid.synthesize(coeffs).min() - true_lo > 1e-6 * span
