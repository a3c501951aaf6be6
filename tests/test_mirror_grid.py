"""Mirror-symmetric shells on half the φ grid: the same numbers as the full grid.

The half-grid transforms are checked against the full-grid ones (an independent code path:
one FFT per output, no pairing), by the adjoint identity, and the mirror energy against the
full energy with and without contact terms.
"""

from __future__ import annotations

import numpy as np
import pytest

from spharm_mech.mechanics.constraints import VitellineMembrane
from spharm_mech.mechanics.contact import ContactPenalty, SelfContact
from spharm_mech.mechanics.energy import DERIVS, ShellEnergy
from spharm_mech.mechanics.material import Material
from spharm_mech.mechanics.objective import membrane_weights
from spharm_mech.mechanics.step_fields import mirror_grid_values
from spharm_mech.sh.transform import DERIVATIVES, SHGrid
from spharm_mech.surface.align import MIRROR_COORDINATE_PARITY, mirror_mask
from spharm_mech.surface.shape import SHShape

PARITY = MIRROR_COORDINATE_PARITY


def _symmetric(lmax: int, seed: int, n_fields: int = 3, parity=PARITY) -> np.ndarray:
    """Random coefficients of a series with the given parity per field."""
    rng = np.random.default_rng(seed)
    even = mirror_mask(lmax)[:, 0]
    keep = np.column_stack([even if p else ~even for p in parity])
    return np.where(keep, rng.normal(size=((lmax + 1) ** 2, n_fields)), 0.0)


def _image_signs(parity) -> np.ndarray:
    """(6, F, 1, 1): +1 where a derivative of a field is even under φ → −φ, −1 where odd."""
    even = [[p == (DERIVATIVES[name][1] % 2 == 0) for p in parity] for name in DERIVS]
    return np.where(even, 1.0, -1.0)[:, :, None, None]


@pytest.mark.parametrize("parity", [PARITY, (True,), (False,), (False, False, True, True)])
def test_mirror_synthesis_is_the_full_synthesis_on_half_the_grid(parity):
    grid = SHGrid(9)
    coeffs = _symmetric(9, 1, len(parity), parity)
    full = grid.synthesize_stack(coeffs, DERIVS)
    half = grid.synthesize_stack_mirror(coeffs, DERIVS, parity)
    assert half.shape == (*full.shape[:3], grid.n_phi // 2 + 1)
    np.testing.assert_allclose(half, full[..., : grid.n_phi // 2 + 1], atol=1e-12 * abs(full).max())
    # and the half grid is all there is: the rest is the mirror image (y and φ-derivatives odd)
    image = (-np.arange(grid.n_phi)) % grid.n_phi
    sign = _image_signs(parity)
    np.testing.assert_allclose(full[..., image], sign * full, atol=1e-12 * abs(full).max())


@pytest.mark.parametrize("names", [DERIVS, DERIVS[1:], ("value", "theta", "phi"), ("phi",)])
def test_mirror_adjoint_is_the_transpose_of_the_mirror_synthesis(names):
    grid = SHGrid(11)
    coeffs = _symmetric(11, 2)
    rng = np.random.default_rng(3)
    values = rng.normal(size=(len(names), 3, grid.n_theta, grid.n_phi // 2 + 1))
    adjoint = grid.synthesize_adjoint_stack_mirror(values, names, PARITY)
    forward = grid.synthesize_stack_mirror(coeffs, names, PARITY)
    assert np.vdot(values, forward) == pytest.approx(np.vdot(adjoint, coeffs), rel=1e-12)
    assert not np.any(adjoint[~mirror_mask(11)])  # nothing at the excluded coefficients


def test_mirror_adjoint_equals_the_full_adjoint_of_a_symmetric_gradient():
    """A gradient field that is itself mirror-symmetric: the full-grid adjoint (18 FFTs)
    equals the half-grid one fed the half grid with its multiplicity."""
    grid = SHGrid(8)
    rng = np.random.default_rng(4)
    raw = rng.normal(size=(6, 3, grid.n_theta, grid.n_phi))
    image = (-np.arange(grid.n_phi)) % grid.n_phi
    sign = _image_signs(PARITY)
    symmetric = 0.5 * (raw + sign * raw[..., image])
    full = grid.synthesize_adjoint_stack(symmetric, DERIVS)
    half = symmetric[..., : grid.n_phi // 2 + 1] * grid.half_multiplicity
    mirror = grid.synthesize_adjoint_stack_mirror(half, DERIVS, PARITY)
    keep = mirror_mask(8)
    np.testing.assert_allclose(mirror[keep], full[keep], atol=1e-11 * abs(full).max())


def _ellipsoid_coeffs(lmax: int, axes=(50.0, 40.0, 30.0)) -> np.ndarray:
    """Coefficients of x = a sinθ cosφ, y = b sinθ sinφ, z = c cosθ (degree 1, padded)."""
    grid = SHGrid(1)
    theta, phi = grid.mesh()
    a, b, c = axes
    xyz = np.stack(
        [a * np.sin(theta) * np.cos(phi), b * np.sin(theta) * np.sin(phi), c * np.cos(theta)], -1
    )
    coeffs = np.zeros(((lmax + 1) ** 2, 3))
    coeffs[:4] = grid.analyze(xyz)
    return coeffs


def _energies(lmax: int = 8):
    reference = _ellipsoid_coeffs(lmax)
    grid = SHGrid(lmax)
    theta, phi = grid.mesh()
    band = mirror_grid_values(np.exp(-(((theta - 2.2) / 0.3) ** 2)) * (1.0 + 0.3 * np.cos(phi)))
    kw = {
        "bending_scale": 1.0 + 19.0 * band,
        "stretch_scale": 1.0 + band,
        "curvature_spread": 1e-3 * band * (1.0 - band),
        "preferred_curvature": 0.02 + 0.05 * band,
        "grid": grid,
    }
    full = ShellEnergy(reference, Material(), **kw)
    half = ShellEnergy(reference, Material(), mirror=True, **kw)
    return reference, full, half


def _assert_same(a, b, keep, rel=1e-12):
    assert b.total == pytest.approx(a.total, rel=rel)
    assert b.strain == pytest.approx(a.strain, rel=rel)
    assert b.penalty == pytest.approx(a.penalty, rel=rel, abs=1e-300)
    scale = abs(a.gradient).max()
    np.testing.assert_allclose(b.gradient[keep], a.gradient[keep], atol=rel * 10 * scale)
    assert not np.any(b.gradient[~keep])


def test_mirror_energy_equals_the_full_energy_and_gradient():
    reference, full, half = _energies()
    assert half.mirror
    keep = mirror_mask(8)
    deformed = reference + _symmetric(8, 5) * 0.5
    _assert_same(full(deformed), half(deformed), keep)
    assert half(deformed).volume == pytest.approx(full(deformed).volume, rel=1e-13)
    target = full(reference, gradient=False).volume
    (a, lam_a), (b, lam_b) = full.at_volume(deformed, target), half.at_volume(deformed, target)
    _assert_same(a, b, keep)
    assert lam_b == pytest.approx(lam_a, rel=1e-14)


@pytest.mark.parametrize("half_grid_penalty", [False, True])
def test_mirror_energy_with_contact_equals_the_full_energy(half_grid_penalty):
    """Membrane and self-contact see the whole shell (a fold meets its mirror image), both
    through the energy's generic mirroring of a full-grid term and through a penalty built
    for the half grid (``mirror=True``: the membrane queried on the half grid only)."""
    reference, full, half = _energies()
    keep = mirror_mask(8)
    grid = full.grid
    ref_pos = grid.synthesize_stack(reference, ("value",))[0]
    squashed = _ellipsoid_coeffs(8, (50.0, 1.5, 30.0))  # the two flanks press together
    squashed += _symmetric(8, 6) * 0.05
    contact = SelfContact(
        ref_pos,
        full.reference.area_weights,
        full.orientation,
        contact_distance=3.0,
        radius=4.0,
        exclusion=12.0,
    )
    contact.weight = 1.0
    membrane = VitellineMembrane(SHShape(reference), 1.0, level=4, spacing=2.0).distance

    def penalty(mirror: bool) -> ContactPenalty:
        # the membrane queried on half the grid (doubled weights) in both: the tabulated
        # distance is not exactly mirror-symmetric (its nodes need not be), so a full-grid
        # query would differ at the table's ~1e-5 µm accuracy
        weights = membrane_weights(grid, half_grid_penalty)
        term = ContactPenalty(
            membrane, ref_pos, weights, full.reference.area, 0.1, contact, mirror=mirror
        )
        term.membrane_weight = 1e3
        return term

    on_full, on_half = penalty(False), penalty(half_grid_penalty)
    bulged = squashed.copy()
    bulged[3, 0] *= 1.06  # and the a-p poles through the membrane
    a = full(bulged, contact=on_full)
    pairs = contact.n_pairs
    assert on_full.max_distance > 0.5  # through the membrane as well
    b = half(bulged, contact=on_half)
    assert a.penalty > 0 and pairs > 100 and contact.n_pairs == pairs
    _assert_same(a, b, keep, rel=1e-11)
    target = full(reference, gradient=False).volume
    (a, _), (b, _) = (
        full.at_volume(bulged, target, contact=on_full),
        half.at_volume(bulged, target, contact=on_half),
    )
    assert a.penalty > 0
    _assert_same(a, b, keep, rel=1e-11)


def test_a_half_grid_penalty_refuses_a_grid_it_was_not_built_for():
    _, full, _ = _energies()
    grid = full.grid
    ref_pos = grid.synthesize_stack(full.reference_coeffs, ("value",))[0]
    with pytest.raises(ValueError, match="must vanish beyond phi = pi"):
        ContactPenalty(None, ref_pos, grid.solid_angle_weights, 1.0, 0.1, mirror=True)
    term = ContactPenalty(None, ref_pos, grid.solid_angle_weights, 1.0, 0.1)
    half_stack = np.zeros((3, 3, grid.n_theta, grid.n_phi // 2 + 1))
    with pytest.raises(ValueError, match="got 49"):
        term(half_stack, True)


def test_a_mirror_energy_refuses_asymmetric_inputs():
    reference, full, _ = _energies()
    grid = full.grid
    theta, phi = grid.mesh()
    lopsided = 1.0 + (phi < 1.0)
    with pytest.raises(ValueError, match="bending_scale is not mirror-symmetric"):
        ShellEnergy(reference, Material(), bending_scale=lopsided, grid=grid, mirror=True)
    tilted = reference.copy()
    tilted[1, 0] = 3.0  # x gains a sin φ term
    with pytest.raises(ValueError, match="reference shape is not mirror-symmetric"):
        ShellEnergy(tilted, Material(), grid=grid, mirror=True)


def test_an_odd_phi_grid_keeps_the_full_grid():
    reference = _ellipsoid_coeffs(6)
    grid = SHGrid(6, n_theta=30, n_phi=61)
    energy = ShellEnergy(reference, Material(), grid=grid, mirror=True)
    assert not energy.mirror
    deformed = reference + _symmetric(6, 7) * 0.5
    plain = ShellEnergy(reference, Material(), grid=grid)(deformed)
    assert energy(deformed).total == plain.total
