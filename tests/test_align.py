"""Canonical alignment, parameter rotation, mirror symmetry and reduced outlines."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spharm_mech.conventions import coefficient_index
from spharm_mech.surface.align import (
    canonical_alignment,
    first_order_matrix,
    mirror_anterior_posterior,
    mirror_mask,
    reduced_outline,
    rotate_parameters,
    symmetrize,
    transform_object,
)
from spharm_mech.surface.shape import SHShape
from spharm_mech.synthetic.embryo import synthetic_embryo


@pytest.fixture(scope="module")
def embryo() -> SHShape:
    return synthetic_embryo(lmax=12, n_nuclei=500).shape


def test_parameter_rotation_keeps_the_surface(embryo):
    q = Rotation.random(random_state=3).as_matrix()
    rotated = rotate_parameters(embryo, q)
    # same point set: S'(u) = S(q u)
    u = np.random.default_rng(0).normal(size=(50, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    th, ph = np.arccos(u[:, 2]), np.arctan2(u[:, 1], u[:, 0])
    v = u @ q.T
    th2, ph2 = np.arccos(v[:, 2]), np.arctan2(v[:, 1], v[:, 0])
    np.testing.assert_allclose(rotated.positions(th, ph), embryo.positions(th2, ph2), atol=1e-9)
    np.testing.assert_allclose(
        rotated.field_values("sna", th, ph), embryo.field_values("sna", th2, ph2), atol=1e-10
    )


def test_alignment_recovers_canonical_pose(embryo):
    rot = Rotation.random(random_state=7).as_matrix()
    moved = rotate_parameters(
        transform_object(embryo, rot, [10.0, -4.0, 3.0]),
        Rotation.random(random_state=8).as_matrix(),
    )
    aligned, transform = canonical_alignment(moved, ventral_field="sna", anterior_field="Dfd")
    assert np.linalg.det(transform["rotation"]) == pytest.approx(1.0)  # never mirrored
    m = first_order_matrix(aligned.coeffs)
    expected = first_order_matrix(embryo.coeffs)
    np.testing.assert_allclose(m, expected, atol=1e-8)  # x = a u_z, y = b u_y, z = c u_x
    np.testing.assert_allclose(aligned.coeffs[0], 0.0, atol=1e-9)
    before, after = embryo.measure(), aligned.measure()
    assert after["area"] == pytest.approx(before["area"], rel=1e-10)
    assert after["volume"] == pytest.approx(before["volume"], rel=1e-10)


def test_mirror_mask_gives_mirror_symmetric_surface(embryo):
    rng = np.random.default_rng(1)
    noisy = embryo.copy(coeffs=embryo.coeffs + rng.normal(scale=0.5, size=embryo.coeffs.shape))
    sym = symmetrize(noisy)
    th = rng.uniform(0.1, 3.0, 40)
    ph = rng.uniform(-np.pi, np.pi, 40)
    np.testing.assert_allclose(
        sym.positions(th, -ph), sym.positions(th, ph) * [1, -1, 1], atol=1e-9
    )
    mask = mirror_mask(12, 1)
    assert mask.shape == (169, 4)
    # ~half of each column survives, as Note 7 says (≈40 % fewer parameters overall)
    assert 0.4 < 1 - mask[:, :3].mean() < 0.6


def test_reduced_outlines(embryo):
    sphere = reduced_outline(embryo, 0).measure()
    assert sphere["willmore"] == pytest.approx(1.0, abs=1e-10)
    assert sphere["volume"] == pytest.approx(embryo.measure()["volume"], rel=1e-10)
    spheroid = reduced_outline(embryo, 1)
    assert (
        spheroid.coeffs[coefficient_index(1, -1), 1] == spheroid.coeffs[coefficient_index(1, 1), 2]
    )
    # only the 4-coefficient outline breaks a-p symmetry: its point set differs from its mirror
    th, ph = np.linspace(0.2, 1.3, 12), np.linspace(-3, 3, 12)
    for n, symmetric in ((3, True), (4, False)):
        outline = reduced_outline(embryo, n)
        centred = outline.copy()
        centred.coeffs[0] = 0.0
        front = centred.positions(th, ph)
        back = centred.positions(np.pi - th, ph) * [-1, 1, 1]
        assert np.allclose(front, back, atol=1e-9) == symmetric, n


def test_ap_mirrored_outlines_are_symmetric(embryo):
    for keep in ("anterior", "posterior"):
        sym = mirror_anterior_posterior(embryo, keep)
        th = np.linspace(0.2, 1.2, 9)
        ph = np.linspace(-3, 3, 9)
        np.testing.assert_allclose(
            sym.positions(np.pi - th, ph), sym.positions(th, ph) * [-1, 1, 1], atol=1e-8
        )
