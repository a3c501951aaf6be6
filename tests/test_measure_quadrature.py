"""`measure` refines its quadrature until converged: analytic ellipsoids, the original's files."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from scipy.special import elliprg

from spharm_mech import cli
from spharm_mech.io.shp3 import write_shp3
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.geometry import converged_measures, surface_geometry
from spharm_mech.surface.shape import SHShape

ORIGINAL = Path("../shared/data/spharm_mech_original")


def ellipsoid_coeffs(a: float, b: float, c: float) -> np.ndarray:
    """x = a sinθ cosφ, y = b sinθ sinφ, z = c cosθ as L = 1 coefficients (4π: y_1K = √3 ...)."""
    coeffs = np.zeros((4, 3))
    coeffs[3, 0], coeffs[1, 1], coeffs[2, 2] = np.array([a, b, c]) / np.sqrt(3.0)
    return coeffs


def ellipsoid_truth(a: float, b: float, c: float) -> dict[str, float]:
    """Closed forms (Carlson's R_G) and an independent tensor-product quadrature for ∮H².

    Area 4π abc R_G(a⁻², b⁻², c⁻²); ∮H dA = ∮ h dΩ = 4π R_G(a², b², c²) (h the support
    function: ∮H dA is 2π times the mean width); ∮K dA = 4π; volume 4π abc / 3. ∮H² dA from
    H = (a² + b² + c² − |x|²) p³ / (2a²b²c²), p = (x²/a⁴ + y²/b⁴ + z²/c⁴)^(-1/2), on a
    1000-node Gauss rule in θ ∈ (0, π) × 2000 uniform φ (no SH code involved).
    """
    t, wt = np.polynomial.legendre.leggauss(1000)
    t, wt = 0.5 * np.pi * (t + 1.0), 0.5 * np.pi * wt
    p = 2 * np.pi * np.arange(2000) / 2000
    T, P = np.meshgrid(t, p, indexing="ij")
    x, y, z = a * np.sin(T) * np.cos(P), b * np.sin(T) * np.sin(P), c * np.cos(T)
    st = np.sin(T)
    da = st * np.sqrt(
        (b * c * st * np.cos(P)) ** 2 + (a * c * st * np.sin(P)) ** 2 + (a * b * np.cos(T)) ** 2
    )
    support = 1.0 / np.sqrt(x**2 / a**4 + y**2 / b**4 + z**2 / c**4)
    h = (a * a + b * b + c * c - x * x - y * y - z * z) * support**3 / (2 * (a * b * c) ** 2)
    h2 = float(np.sum(wt[:, None] * h**2 * da) * (2 * np.pi / 2000))
    return {
        "area": 4 * np.pi * a * b * c * float(elliprg(a**-2, b**-2, c**-2)),
        "volume": 4 * np.pi * a * b * c / 3,
        "mean_curvature_integral": 4 * np.pi * float(elliprg(a * a, b * b, c * c)),
        "mean_curvature_squared_integral": h2,
        "total_gaussian_curvature": 1.0,
    }


@pytest.mark.parametrize("abc", [(3.0, 2.0, 1.0), (1.0, 1.0, 0.05), (5.0, 1.0, 0.2)])
def test_flat_ellipsoids_converge_to_the_analytic_measures(abc):
    coeffs = ellipsoid_coeffs(*abc)
    truth = ellipsoid_truth(*abc)
    result = converged_measures(coeffs, 1)
    assert result.converged and result.change <= 1e-10, result.reason
    for key, value in truth.items():
        assert result.measures[key] == pytest.approx(value, rel=1e-10, abs=1e-12), key
    if abc[2] < 0.5:  # the default grid is far off for the flat ones: refinement was needed
        default = surface_geometry(coeffs, SHGrid(1)).measures()
        assert abs(default["total_gaussian_curvature"] - 1.0) > 1e-3
        assert result.grid.n_theta > SHGrid(1).n_theta


def invaginated_l10() -> np.ndarray:
    """A sphere with a deep, narrow dimple pushed in at the south pole, fitted at L = 10."""
    grid = SHGrid(10, oversampling=20)
    theta, phi = grid.mesh()
    pos = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], -1)
    pos[..., 2] += 0.95 * np.exp(-(((np.pi - theta) / 0.5) ** 2))
    return grid.analyze(pos)


def test_invaginated_shape_total_curvature_is_one_after_refinement():
    coeffs = invaginated_l10()
    default = surface_geometry(coeffs, SHGrid(10)).measures()
    assert abs(default["total_gaussian_curvature"] - 1.0) > 1e-6  # off on the default grid
    result = SHShape(coeffs).measure_converged()
    assert result["quadrature"]["converged"]
    assert abs(result["total_gaussian_curvature"] - 1.0) <= 1e-8  # topology: genus 0


def test_refinement_says_why_it_stopped(tmp_path, capsys):
    coeffs = ellipsoid_coeffs(1.0, 1.0, 0.05)
    result = converged_measures(coeffs, 1, max_theta=100)
    assert not result.converged and "cap 100" in result.reason
    assert "total_gaussian_curvature" in result.reason or "mean_curvature" in result.reason
    path = write_shp3(SHShape(coeffs), tmp_path / "flat.shp3")
    assert cli.main(["measure", str(path), "--json", "--max-theta", "100"]) == 0
    out, err = capsys.readouterr()
    quadrature = json.loads(out)["quadrature"]
    assert quadrature["converged"] is False and quadrature["n_theta"] == 96
    assert "warning" in err and "not converged" in err


def _original_files() -> list[Path]:
    files = sorted(ORIGINAL.glob("*.shp3"))
    if not files:
        if os.environ.get("CI"):
            pytest.fail(f"{ORIGINAL} has no .shp3 files (real data required in CI)")
        pytest.skip(f"{ORIGINAL} is absent (real data)")
    return files


@pytest.mark.realdata
def test_every_original_file_has_total_curvature_one(capsys):
    for path in _original_files():
        assert cli.main(["measure", str(path), "--json"]) == 0
        result = json.loads(capsys.readouterr().out)
        q = result["quadrature"]
        assert q["converged"] and q["change"] <= 1e-10, (path.name, q)
        assert abs(result["total_gaussian_curvature"] - 1.0) <= 1e-8, path.name
        assert q["n_theta"] >= result["lmax"] + 1 and q["n_phi"] >= 2 * q["n_theta"]
        assert q["oversampling"] >= 3.0
