"""Furrow read-outs on analytic shapes: an ellipsoid with a Gaussian dent of known depth/width."""

from __future__ import annotations

import numpy as np
import pytest

from spharm_mech.analysis.indicators import FurrowRegions, energy_split, furrow_indicators
from spharm_mech.conventions import coefficient_index
from spharm_mech.surface.shape import SHShape, default_grid

A, R = 250.0, 90.0  # a-p semi-axis; circular transverse sections of radius R sin θ (µm)
LMAX = 40


def ellipsoid(lmax: int = LMAX) -> SHShape:
    """x = A cos θ, y = R sin θ sin φ, z = R sin θ cos φ (ventral midline at φ = π)."""
    co = np.zeros(((lmax + 1) ** 2, 3))
    co[coefficient_index(1, 0), 0] = A / np.sqrt(3.0)
    co[coefficient_index(1, -1), 1] = R / np.sqrt(3.0)
    co[coefficient_index(1, 1), 2] = R / np.sqrt(3.0)
    return SHShape(co)


def dented(depth: float, sigma: float, sigma_ap: float = 100.0) -> SHShape:
    """The ellipsoid with each point moved inward along its normal by
    ``depth · exp(−x²/2σ_ap²) · exp(−s²/2σ²)``, s the arc length from the ventral midline
    along the transverse section (σ in µm); fitted at LMAX on the quadrature grid."""
    grid = default_grid(LMAX)
    theta, phi = grid.mesh()
    x = A * np.cos(theta)
    r = R * np.sin(theta)
    pos = np.stack([x, r * np.sin(phi), r * np.cos(phi)], axis=-1)
    normal = pos / np.array([A, R, R]) ** 2
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    dphi = np.angle(np.exp(1j * (phi - np.pi)))  # angle from the ventral midline, (−π, π]
    g = np.exp(-(x**2) / (2 * sigma_ap**2)) * np.exp(-((r * dphi) ** 2) / (2 * sigma**2))
    moved = pos - depth * g[..., None] * normal
    return SHShape(grid.analyze(moved))


@pytest.fixture(scope="module")
def reference():
    return ellipsoid()


def test_narrow_deep_dent_is_a_furrow_of_the_given_depth_and_width(reference):
    """Depth 15 µm, σ = 20 µm: depth/σ² = 0.0375 > 1/R, so the section is concave at the
    midline wherever the a-p factor exceeds 0.3 — over the whole middle 60 %."""
    out = furrow_indicators(reference, dented(15.0, 20.0))
    assert out["furrow_depth"] == pytest.approx(15.0, rel=0.02)
    assert out["furrow_depth_station"] == pytest.approx(0.5, abs=0.02)
    assert out["concave_fraction"] >= 0.9
    assert out["midline_dv_curvature"] < 0
    assert out["furrow"] is True
    # full width at half depth of the Gaussian in arc length: 2 σ sqrt(2 ln 2)
    assert out["furrow_width"] == pytest.approx(2 * 20.0 * np.sqrt(2 * np.log(2)), rel=0.08)


def test_wide_dent_is_deep_but_flattened_not_a_furrow(reference):
    """σ = 60 µm: depth/σ² = 0.0042 < 1/R = 0.011: deep enough but convex across."""
    out = furrow_indicators(reference, dented(15.0, 60.0))
    assert out["furrow_depth"] == pytest.approx(15.0, rel=0.02)
    assert out["concave_fraction"] == 0.0
    assert out["furrow"] is False
    # near the equator (a-p factor ≥ 0.99) the section ρ(φ) = R − D exp(−(Rφ)²/2σ²) has
    # curvature (ρ − ρ'')/ρ² = (R − D − D R²/σ²)/(R − D)² at the midline
    centre = furrow_indicators(reference, dented(15.0, 60.0), FurrowRegions(ap_span=0.1))
    expected = (R - 15.0 - 15.0 * R**2 / 60.0**2) / (R - 15.0) ** 2
    assert centre["midline_dv_curvature"] == pytest.approx(expected, rel=0.05)


def test_shallow_or_short_dents_are_not_furrows(reference):
    shallow = furrow_indicators(reference, dented(6.0, 10.0))  # concave, 6 µm < 10 µm
    assert shallow["furrow_depth"] == pytest.approx(6.0, rel=0.03)
    assert shallow["concave_fraction"] >= 0.9 and shallow["furrow"] is False
    # concave only where exp(−x²/2·30²) > 0.30 (|x| < 47 µm of ±150 µm): a dimple
    short = furrow_indicators(reference, dented(15.0, 20.0, sigma_ap=30.0))
    assert short["furrow_depth"] == pytest.approx(15.0, rel=0.03)
    assert 0.2 < short["concave_fraction"] < 0.45 and short["furrow"] is False


def test_undeformed_shape_has_no_furrow_and_a_sphere_curvature(reference):
    out = furrow_indicators(reference, reference, FurrowRegions(ap_span=0.1))
    assert out["furrow_depth"] == pytest.approx(0.0, abs=1e-9)
    assert np.isnan(out["furrow_width"]) and out["furrow"] is False
    # near the equator the transverse section is the circle of radius R
    assert out["midline_dv_curvature"] == pytest.approx(1 / R, rel=0.01)


def test_the_span_sets_the_concave_fraction_not_the_depth(reference):
    """A short dent (σ_ap = 20 µm) centred at x = 0: its depth is the same seen over the
    middle 20 % or 60 % of the a-p axis, but it is concave over more of the short span."""
    narrow_span = FurrowRegions(ap_span=0.2)  # |x| ≤ 50 µm
    out = furrow_indicators(reference, dented(15.0, 20.0, sigma_ap=20.0), narrow_span)
    wide = furrow_indicators(reference, dented(15.0, 20.0, sigma_ap=20.0))
    assert out["furrow_depth"] == pytest.approx(wide["furrow_depth"], rel=1e-9)
    assert out["concave_fraction"] > wide["concave_fraction"]


def test_energy_split():
    out = energy_split({"total": 10.0, "strain": 7.5, "bending": 2.5})
    assert out == {
        "energy_total": 10.0,
        "energy_strain": 7.5,
        "energy_bending": 2.5,
        "bending_fraction": 0.25,
    }
