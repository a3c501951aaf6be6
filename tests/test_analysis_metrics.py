"""Comparison metrics against known truth (angles, inner products, FVE, anisotropy, frames)."""

from __future__ import annotations

import numpy as np
import pytest

from spharm_mech.analysis.compare import (
    anisotropy_metrics,
    circular_mean,
    flow_metrics,
    signed_angle,
    speed_metrics,
)
from spharm_mech.analysis.regions import Region, embryo_coordinates, flow_angles, tangent_frame
from spharm_mech.analysis.strain import tensor_ap_anisotropy
from spharm_mech.errors import InputError


def random_tangent_field(n, seed=0):
    """Random unit normals and tangent vectors (mean ≠ 0) in their planes."""
    rng = np.random.default_rng(seed)
    normals = rng.standard_normal((n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    t1 = np.cross(normals, [0.3, 0.5, 0.81])
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(normals, t1)
    a, b = rng.normal(1.0, 0.7, n), rng.normal(-0.5, 0.4, n)
    return a[:, None] * t1 + b[:, None] * t2, normals, t1, t2


def rotate_about(v, normals, degrees):
    """Rodrigues rotation of tangent vectors about their normals."""
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    return c * v + s * np.cross(normals, v)


def test_identical_fields():
    v, n, _, _ = random_tangent_field(1000)
    m = flow_metrics(v, v, n, n_boot=50)
    assert m["mean_angular_deviation"][0] == pytest.approx(0.0, abs=1e-6)
    assert m["inner_product"][0] == pytest.approx(1.0, abs=1e-12)
    assert m["fve"][0] == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("angle", [30.0, -30.0, 120.0])
def test_rotated_field_gives_rotation_angle(angle):
    v, n, _, _ = random_tangent_field(2000, seed=1)
    o = rotate_about(v, n, angle)
    m = flow_metrics(v, o, n, n_boot=0)
    assert m["mean_angular_deviation"][0] == pytest.approx(abs(angle), abs=1e-9)
    assert m["circular_mean_deviation"][0] == pytest.approx(angle, abs=1e-9)
    # a pure rotation keeps speeds: the inner product is cos(angle)
    assert m["inner_product"][0] == pytest.approx(np.cos(np.radians(angle)), abs=1e-12)
    assert signed_angle(v[:3], o[:3], n[:3]) == pytest.approx([angle] * 3)


def test_noise_of_known_size_gives_analytic_fve():
    # o = s + ε, ε isotropic in the tangent plane with σ² per component (2 components):
    # FVE → V / (V + 2σ²) with V = mean|s − s̄|²; inner product → sqrt(M / (M + 2σ²))
    n_pts, sigma = 200_000, 0.6
    rng = np.random.default_rng(7)
    t1 = np.tile([1.0, 0.0, 0.0], (n_pts, 1))
    t2 = np.tile([0.0, 1.0, 0.0], (n_pts, 1))
    normals = np.tile([0.0, 0.0, 1.0], (n_pts, 1))
    a, b = rng.normal(1.0, 0.7, n_pts), rng.normal(-0.5, 0.4, n_pts)
    s = a[:, None] * t1 + b[:, None] * t2
    variance = 0.7**2 + 0.4**2  # V
    mean_square = 1.0 + 0.25 + variance  # M
    noise = sigma * (
        rng.standard_normal(n_pts)[:, None] * t1 + rng.standard_normal(n_pts)[:, None] * t2
    )
    m = flow_metrics(s, s + noise, normals, n_boot=100, seed=3)
    expected_fve = variance / (variance + 2 * sigma**2)
    expected_ip = np.sqrt(mean_square / (mean_square + 2 * sigma**2))
    assert m["fve"][0] == pytest.approx(expected_fve, abs=0.005)
    assert m["inner_product"][0] == pytest.approx(expected_ip, abs=0.003)
    lo, hi = m["fve"][1:]
    assert lo < m["fve"][0] < hi and hi - lo < 0.02


def test_bootstrap_is_seeded():
    v, n, _, _ = random_tangent_field(500)
    o = rotate_about(v, n, 10.0) * 1.1
    a = flow_metrics(v, o + 0.1, n, n_boot=100, seed=5)
    b = flow_metrics(v, o + 0.1, n, n_boot=100, seed=5)
    assert a == b


def test_circular_mean_wraps():
    mean, r = circular_mean(np.array([350.0, 10.0]))
    assert mean == pytest.approx(0.0, abs=1e-9)
    assert r == pytest.approx(np.cos(np.radians(10.0)))
    mean, r = circular_mean(np.array([0.0, 180.0]))
    assert r == pytest.approx(0.0, abs=1e-12)


def test_speed_distances():
    x = np.random.default_rng(0).gamma(2.0, 1.0, 5000)
    same = speed_metrics(x, x)
    assert same["speed_ks"] == 0 and same["speed_wasserstein"] == 0
    shifted = speed_metrics(x, x + 0.25)
    assert shifted["speed_wasserstein"] == pytest.approx(0.25)


def test_anisotropy_metrics_perfect_correlation():
    x = np.exp(np.random.default_rng(1).normal(0, 0.3, 300))
    m = anisotropy_metrics(x, x**2, n_boot=50)
    assert m["pearson_r"][0] == pytest.approx(1.0)
    assert m["spearman_r"][0] == pytest.approx(1.0)


def test_tensor_anisotropy_of_known_ellipses():
    normal = np.array([[0.0, 0.0, -1.0]])  # ventral surface, tissue plane = x-y
    axes = np.array([[6.0, 0, 0], [0, 2.0, 0], [0, 0, 9.0]])  # 9: apico-basal height
    tensor = (axes.T @ axes)[None]
    ratio, elong = tensor_ap_anisotropy(tensor, normal)
    assert ratio[0] == pytest.approx(3.0) and elong[0] == pytest.approx(3.0)
    rot = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])  # elongated across a-p
    ratio, elong = tensor_ap_anisotropy(rot @ tensor @ rot.T, normal)
    assert ratio[0] == pytest.approx(3.0) and elong[0] == pytest.approx(1 / 3)
    ratio, elong = tensor_ap_anisotropy(tensor, np.array([[1.0, 0, 0]]))  # at a pole
    assert np.isnan(ratio[0]) and np.isnan(elong[0])


def test_tangent_frame_and_angles():
    pts = np.array([[0.0, 100.0, 0.0], [0.0, 0.0, -100.0], [0.0, -100.0, 0.0]])
    normals = pts / 100.0
    e_ap, e_dv = tangent_frame(pts, normals)
    assert e_ap == pytest.approx(np.tile([1.0, 0, 0], (3, 1)))
    assert e_dv[0] == pytest.approx([0, 0, 1.0])  # right flank: dorsal is +z
    assert e_dv[2] == pytest.approx([0, 0, 1.0])  # left flank too
    assert e_dv[1] == pytest.approx([0, 1.0, 0])  # ventral midline: away from it
    dorsal = np.array([[0, 0, 1.0], [0, 0, 1.0], [0, 0, -1.0]])
    assert flow_angles(dorsal, e_ap, e_dv) == pytest.approx([90.0, 0.0, -90.0], abs=1e-9)
    c = embryo_coordinates(np.array([[-50.0, 0, -10], [50.0, 10, 0]]), (-50.0, 50.0))
    assert c.s == pytest.approx([0.0, 1.0]) and c.alpha == pytest.approx([0.0, 90.0])


def test_region_validation():
    with pytest.raises(InputError):
        Region("bad", (0.5, 0.2))
    with pytest.raises(InputError):
        Region.from_dict({"name": "x"})
    r = Region.from_dict({"name": "p", "ap_range": [0.8, 1.0]})
    assert r.contains(np.array([0.9, 0.5]), np.array([10.0, 10.0])).tolist() == [True, False]
