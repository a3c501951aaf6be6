"""Predicted flow and strain on shapes with analytic deformations."""

from __future__ import annotations

import numpy as np
import pytest

from spharm_mech.analysis.flow import (
    flow_at,
    flow_at_points,
    flow_on_grid,
    flow_on_triangulation,
    project_to_surface,
)
from spharm_mech.analysis.indicators import flow_indicators
from spharm_mech.analysis.strain import strain_at, strain_on_grid
from spharm_mech.conventions import coefficient_index
from spharm_mech.surface.shape import SHShape
from spharm_mech.synthetic.embryo import egg_outline

S3 = np.sqrt(3.0)


def ellipsoid(a, b, c, lmax=4):
    """Canonical ellipsoid x = a u_z, y = b u_y, z = c u_x."""
    co = np.zeros(((lmax + 1) ** 2, 3))
    co[coefficient_index(1, 0), 0] = a / S3
    co[coefficient_index(1, -1), 1] = b / S3
    co[coefficient_index(1, 1), 2] = c / S3
    return SHShape(co)


def test_uniform_dilation_of_a_sphere():
    ref, big = ellipsoid(100, 100, 100), ellipsoid(105, 105, 105)
    f = flow_on_grid(ref, big, dt=10.0)
    assert f.normal_displacement == pytest.approx(5.0, abs=1e-9)
    assert np.abs(f.tangential_displacement).max() < 1e-9
    assert f.velocity == pytest.approx(f.displacement / 10.0)
    st = strain_on_grid(ref, big)
    assert st.stretches == pytest.approx(1.05, abs=1e-12)
    assert st.area_ratio == pytest.approx(1.05**2)


def test_ap_stretch_of_a_sphere():
    # x → k x: at the flank and the ventral side, a round cell becomes k times longer along a-p
    k = 1.2
    ref, long = ellipsoid(100, 100, 100), ellipsoid(100 * k, 100, 100)
    theta = np.array([np.pi / 2, np.pi / 2])
    phi = np.array([np.pi / 2, np.pi])  # u = +y (right flank), u = −x → z = −100 (ventral)
    st = strain_at(ref, long, theta, phi)
    assert st.stretches[:, 0] == pytest.approx(k) and st.stretches[:, 1] == pytest.approx(1.0)
    assert np.abs(st.directions_reference[:, 0, 0]) == pytest.approx(1.0)  # along x
    ratio, elong = st.ap_anisotropy()
    assert elong == pytest.approx(k) and ratio == pytest.approx(k)
    # F maps the undeformed tangent basis onto the deformed one
    f = flow_at(ref, long, theta, phi)
    assert f.displacement == pytest.approx(np.zeros((2, 3)), abs=1e-9)  # x = 0 there


def test_rigid_rotation_has_no_strain():
    egg = SHShape(egg_outline(6))
    c, s = np.cos(0.3), np.sin(0.3)
    rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    st = strain_on_grid(egg, SHShape(egg.coeffs @ rot.T))
    assert st.stretches == pytest.approx(1.0, abs=1e-9)


def test_projection_recovers_material_points():
    egg = SHShape(egg_outline(8))
    rng = np.random.default_rng(0)
    theta = np.arccos(rng.uniform(-0.95, 0.95, 200))
    phi = rng.uniform(-np.pi, np.pi, 200)
    f = flow_at(egg, egg, theta, phi)
    offset = rng.uniform(-4, 4, 200)
    proj = project_to_surface(egg, f.position + offset[:, None] * f.normal)
    assert proj.distance == pytest.approx(np.abs(offset), abs=0.02)
    back = egg.positions(proj.theta, proj.phi)
    assert np.linalg.norm(back - f.position, axis=1).max() < 0.1  # µm (cells are ~5 µm)


def test_grid_triangulation_and_points_agree():
    egg = SHShape(egg_outline(6))
    moved = egg.copy(
        coeffs=egg.coeffs * 1.01 + 0.5 * (np.arange(egg.coeffs.size) % 3 == 0).reshape(-1, 3)
    )
    ft, mesh = flow_on_triangulation(egg, moved, level=3)
    fp, proj = flow_at_points(egg, moved, mesh.verts[:50])
    assert fp.displacement == pytest.approx(ft.displacement[:50], abs=0.05)


def test_indicators_of_a_known_flow():
    # a rigid rotation about the l-r axis moves the posterior pole dorsally (+z) and the
    # anterior pole ventrally, and has no strain
    egg = SHShape(egg_outline(6))
    c, s = np.cos(0.01), np.sin(0.01)
    rot = np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])  # x>0 (posterior) → z>0
    ind = flow_indicators(egg, SHShape(egg.coeffs @ rot.T))
    assert ind["posterior_direction"] == "dorsal" and ind["anterior_direction"] == "ventral"
    assert ind["ventral_ap_elongation"] == pytest.approx(1.0, abs=1e-9)


def test_grid_method_matches_exact_evaluation():
    egg = SHShape(egg_outline(12))
    moved = SHShape(egg.coeffs * [1.02, 0.99, 1.0])
    rng = np.random.default_rng(3)
    theta = np.concatenate([np.arccos(rng.uniform(-1, 1, 500)), [1e-4, np.pi - 1e-4]])
    phi = rng.uniform(-np.pi, np.pi, 502)
    a = flow_at(egg, moved, theta, phi, method="exact")
    b = flow_at(egg, moved, theta, phi, method="grid")
    assert np.abs(a.position - b.position).max() < 0.05  # µm on a 460 µm egg
    assert np.abs(a.displacement - b.displacement).max() < 0.01
    assert np.abs(a.normal - b.normal).max() < 2e-3
