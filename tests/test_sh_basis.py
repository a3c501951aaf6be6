"""The real SH basis against scipy, analytic forms, finite differences and orthonormality."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import sph_harm_y

from spharm_mech.sh.basis import degree_order, legendre, real_sh
from spharm_mech.sh.transform import SHGrid


def scipy_real_4pi(lmax: int, theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Our convention built from scipy's complex orthonormal harmonics (with CS phase)."""
    degree, order = degree_order(lmax)
    out = np.empty((theta.size, degree.size))
    for j, (L, K) in enumerate(zip(degree, order, strict=True)):
        y = sph_harm_y(L, abs(K), theta, phi)
        cs = (-1.0) ** abs(K)  # remove the Condon–Shortley phase
        if K == 0:
            out[:, j] = np.sqrt(4 * np.pi) * y.real
        elif K > 0:
            out[:, j] = np.sqrt(8 * np.pi) * cs * y.real
        else:
            out[:, j] = np.sqrt(8 * np.pi) * cs * y.imag
    return out


def test_basis_matches_scipy_to_1e12_up_to_L36():
    rng = np.random.default_rng(1)
    theta = np.concatenate([rng.uniform(0, np.pi, 200), [1e-3, np.pi / 2, np.pi - 1e-3]])
    phi = rng.uniform(-np.pi, np.pi, theta.size)
    ours = real_sh(36, theta, phi)["y"]
    ref = scipy_real_4pi(36, theta, phi)
    assert np.abs(ours - ref).max() < 1e-12


def test_basis_spot_checks_at_L150():
    rng = np.random.default_rng(2)
    theta = rng.uniform(0.05, np.pi - 0.05, 20)
    phi = rng.uniform(-np.pi, np.pi, 20)
    (p,) = legendre(150, np.cos(theta))
    assert np.all(np.isfinite(p))
    for L, K in [(150, 0), (150, 1), (150, 75), (150, 149), (150, 150), (120, 37)]:
        ours = p[:, L, K] * np.cos(K * phi)
        factor = np.sqrt(4 * np.pi) if K == 0 else np.sqrt(8 * np.pi) * (-1.0) ** K
        ref = factor * sph_harm_y(L, K, theta, phi).real
        assert np.abs(ours - ref).max() < 1e-10 * max(1.0, np.abs(ref).max())


def test_low_degree_closed_forms():
    theta = np.linspace(0.1, 3.0, 7)
    p, dp, d2p = legendre(2, np.cos(theta), derivatives=2)
    s, c = np.sin(theta), np.cos(theta)
    np.testing.assert_allclose(p[:, 1, 1], np.sqrt(3) * s, atol=1e-14)
    np.testing.assert_allclose(p[:, 2, 1], np.sqrt(15) * s * c, atol=1e-14)
    np.testing.assert_allclose(dp[:, 2, 1], np.sqrt(15) * np.cos(2 * theta), atol=1e-13)
    np.testing.assert_allclose(d2p[:, 2, 1], -2 * np.sqrt(15) * np.sin(2 * theta), atol=1e-13)
    np.testing.assert_allclose(p[:, 2, 0], np.sqrt(5) * (3 * c**2 - 1) / 2, atol=1e-14)
    np.testing.assert_allclose(dp[:, 2, 0], -3 * np.sqrt(5) * s * c, atol=1e-13)
    np.testing.assert_allclose(p[:, 2, 2], np.sqrt(15) / 2 * s**2, atol=1e-14)


@pytest.mark.parametrize("lmax", [8, 36, 100])
def test_derivatives_match_finite_differences(lmax):
    rng = np.random.default_rng(lmax)
    theta = rng.uniform(0.2, np.pi - 0.2, 30)
    phi = rng.uniform(-np.pi, np.pi, 30)
    h = 1e-5
    y = real_sh(lmax, theta, phi, derivatives=2)
    plus_t, minus_t = (
        real_sh(lmax, theta + h, phi, derivatives=1),
        real_sh(lmax, theta - h, phi, derivatives=1),
    )
    plus_p, minus_p = (
        real_sh(lmax, theta, phi + h, derivatives=1),
        real_sh(lmax, theta, phi - h, derivatives=1),
    )
    scale = np.abs(y["y"]).max() * lmax**2
    checks = {
        "y_t": (plus_t["y"] - minus_t["y"]) / (2 * h),
        "y_p": (plus_p["y"] - minus_p["y"]) / (2 * h),
        "y_tt": (plus_t["y_t"] - minus_t["y_t"]) / (2 * h),
        "y_tp": (plus_p["y_t"] - minus_p["y_t"]) / (2 * h),
        "y_pp": (plus_p["y_p"] - minus_p["y_p"]) / (2 * h),
    }
    for key, fd in checks.items():
        assert np.abs(y[key] - fd).max() < 1e-6 * scale, key


@pytest.mark.parametrize("lmax", [36, 150])
def test_legendre_orthonormal_on_gauss_grid(lmax):
    grid = SHGrid(lmax, n_theta=lmax + 1, n_phi=2 * lmax + 2)
    (p,) = legendre(lmax, grid.cos_theta)
    for m in (0, 1, lmax // 2, lmax):
        block = p[:, m:, m]
        gram = block.T @ (grid.weights[:, None] * block)
        expected = 2.0 * (1.0 if m == 0 else 2.0) * np.eye(lmax + 1 - m)
        assert np.abs(gram - expected).max() < 1e-11


def test_full_basis_orthonormal_on_grid():
    grid = SHGrid(20)
    theta, phi = grid.mesh()
    y = real_sh(20, theta.ravel(), phi.ravel())["y"]
    gram = y.T @ (grid.solid_angle_weights.ravel()[:, None] * y) / (4 * np.pi)
    assert np.abs(gram - np.eye(gram.shape[0])).max() < 1e-12
