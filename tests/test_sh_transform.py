"""Fast transforms against the dense basis, exactness of analysis, adjoint identity."""

from __future__ import annotations

import numpy as np
import pytest

from spharm_mech.sh.basis import real_sh
from spharm_mech.sh.transform import DERIVATIVES, SHGrid, evaluate, grid_size

KEYS = {
    "value": "y",
    "theta": "y_t",
    "phi": "y_p",
    "theta2": "y_tt",
    "thetaphi": "y_tp",
    "phi2": "y_pp",
}


@pytest.fixture(scope="module")
def setup():
    lmax = 16
    grid = SHGrid(lmax)
    rng = np.random.default_rng(0)
    coeffs = rng.normal(size=((lmax + 1) ** 2, 3))
    theta, phi = grid.mesh()
    dense = real_sh(lmax, theta.ravel(), phi.ravel(), derivatives=2)
    return grid, coeffs, dense


@pytest.mark.parametrize("derivative", list(DERIVATIVES))
def test_synthesis_matches_dense(setup, derivative):
    grid, coeffs, dense = setup
    ref = (dense[KEYS[derivative]] @ coeffs).reshape(grid.n_theta, grid.n_phi, 3)
    assert np.abs(grid.synthesize(coeffs, derivative) - ref).max() < 1e-10 * np.abs(ref).max()


@pytest.mark.parametrize("derivative", list(DERIVATIVES))
def test_adjoint_is_transpose(setup, derivative):
    grid, coeffs, dense = setup
    g = np.random.default_rng(1).normal(size=(grid.n_theta, grid.n_phi, 3))
    ref = dense[KEYS[derivative]].T @ g.reshape(-1, 3)
    assert np.abs(grid.synthesize_adjoint(g, derivative) - ref).max() < 1e-10 * np.abs(ref).max()


@pytest.mark.parametrize("lmax", [1, 36, 150])
def test_analysis_inverts_synthesis(lmax):
    grid = SHGrid(lmax, n_theta=lmax + 1, n_phi=2 * lmax + 2)
    coeffs = np.random.default_rng(lmax).normal(size=((lmax + 1) ** 2, 2))
    assert np.abs(grid.analyze(grid.synthesize(coeffs)) - coeffs).max() < 1e-11


def test_lower_degree_series_is_padded():
    grid = SHGrid(10)
    c = np.zeros((4, 1))
    c[2] = 1.0  # y_10 = √3 cos θ
    values = grid.synthesize(c)[:, 0, 0]
    np.testing.assert_allclose(values, np.sqrt(3) * grid.cos_theta, atol=1e-14)


def test_evaluate_matches_dense():
    rng = np.random.default_rng(3)
    coeffs = rng.normal(size=(37**2, 4))
    theta, phi = rng.uniform(0, np.pi, 5000), rng.uniform(-np.pi, np.pi, 5000)
    ref = real_sh(36, theta, phi)["y"] @ coeffs
    assert np.abs(evaluate(coeffs, theta, phi) - ref).max() < 1e-11


def test_grid_size_and_weights():
    assert grid_size(36) == (111, 224)  # 2·112: an FFT length with factors 2 and 7 only
    grid = SHGrid(4)
    assert grid.n_theta >= 48
    assert np.isclose(grid.solid_angle_weights.sum(), 4 * np.pi, rtol=1e-14)
    with pytest.raises(ValueError, match="too small"):
        SHGrid(10, n_theta=5, n_phi=30)
