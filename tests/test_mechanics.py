"""Shell mechanics: closed-form densities, gradients vs finite differences, vesicle minima."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from spharm_mech.conventions import coefficient_index
from spharm_mech.mechanics.constraints import VitellineMembrane
from spharm_mech.mechanics.energy import (
    ShellEnergy,
    area,
    neo_hookean_density,
    stretch_invariants,
    volume,
)
from spharm_mech.mechanics.material import Material
from spharm_mech.mechanics.simulate import max_membrane_penetration
from spharm_mech.mechanics.solve import FreeCoefficients, SolverSettings, minimise
from spharm_mech.surface.shape import SHShape
from spharm_mech.synthetic.embryo import egg_outline

MATERIAL = Material()


def _tangent_frames(rng, n=20):
    """Random undeformed tangent pairs T0 (n, 3, 2) in random planes, with their plane bases."""
    q, _ = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    coeffs = rng.normal(size=(n, 2, 2)) + 2 * np.eye(2)
    return q, q[:, :, :2] @ coeffs


def _first_form(t):
    """E, F, G of tangent pairs (n, 3, 2)."""
    a, b = t[:, :, 0], t[:, :, 1]
    return np.einsum("nk,nk->n", a, a), np.einsum("nk,nk->n", a, b), np.einsum("nk,nk->n", b, b)


@pytest.mark.parametrize("stretch", [1.0, 1.1, 1.7])
def test_pure_shear_density_closed_form(stretch):
    rng = np.random.default_rng(0)
    q, t0 = _tangent_frames(rng)
    # deformation: stretches (λ, 1/λ) along two orthogonal in-plane directions, identity normal
    angle = rng.uniform(0, np.pi, len(q))
    c, s = np.cos(angle), np.sin(angle)
    d1 = q[:, :, 0] * c[:, None] + q[:, :, 1] * s[:, None]
    d2 = -q[:, :, 0] * s[:, None] + q[:, :, 1] * c[:, None]
    m = (
        stretch * np.einsum("ni,nj->nij", d1, d1)
        + np.einsum("ni,nj->nij", d2, d2) / stretch
        + np.einsum("ni,nj->nij", q[:, :, 2], q[:, :, 2])
    )
    t = m @ t0
    trace, jac = stretch_invariants(*_first_form(t), *_first_form(t0))
    density = neo_hookean_density(trace, jac, MATERIAL.shear_modulus, MATERIAL.bulk_modulus)
    expected = MATERIAL.shear_modulus / 2 * (stretch**2 + stretch**-2 - 2)
    np.testing.assert_allclose(density, expected, rtol=1e-12, atol=1e-12)


def test_equibiaxial_density_closed_form():
    rng = np.random.default_rng(1)
    _, t0 = _tangent_frames(rng)
    lam = 1.3
    trace, jac = stretch_invariants(*_first_form(lam * t0), *_first_form(t0))
    mu, k = MATERIAL.shear_modulus, MATERIAL.bulk_modulus
    i1 = lam ** (-4 / 3) * (2 * lam**2 + 1)
    expected = mu / 2 * (i1 - 3) + k / 2 * (lam**2 - 1) ** 2
    np.testing.assert_allclose(neo_hookean_density(trace, jac, mu, k), expected, rtol=1e-12)


def test_material_moduli_from_paper_parameters():
    m = Material(100.0, 0.45, 0.5)
    assert m.shear_modulus == pytest.approx(100 / 2.9)
    assert m.bulk_modulus == pytest.approx(100 / 0.3)
    assert m.bending_modulus == pytest.approx(100 * 0.125 / (12 * (1 - 0.2025)))


@pytest.fixture(scope="module")
def egg():
    return egg_outline(8)


def _energies(egg):
    plain = ShellEnergy(egg, MATERIAL)
    h0 = plain.reference.mean_curvature
    active = (plain.reference.position[..., 2] < -50).astype(float)
    activated = ShellEnergy(
        egg,
        MATERIAL,
        preferred_curvature=h0 - 0.05 * active,
        bending_scale=1 + 19 * active,
        stretch_scale=1 + active,
    )
    # an activity edge under the mixture rule: the C0 spread t of the tissue a node covers
    z = plain.reference.position[..., 2]
    edge = np.clip(1.0 - np.abs(z + 50.0) / 30.0, 0.0, 1.0)
    mixed = ShellEnergy(
        egg,
        MATERIAL,
        preferred_curvature=h0 - 0.05 * active,
        bending_scale=1 + 19 * active,
        curvature_spread=4e-4 * edge,
    )
    return {"plain": plain, "active": activated, "edge": mixed}


@pytest.mark.parametrize("which", ["plain", "active", "edge"])
@pytest.mark.parametrize("mirror", [False, True])
def test_gradient_matches_finite_differences(egg, which, mirror):
    energy = _energies(egg)[which]
    free = FreeCoefficients(egg, mirror=mirror)
    rng = np.random.default_rng(3)
    x = free.free(egg) + rng.normal(scale=0.3, size=free.size) / (1 + np.arange(free.size) / 10)
    grad = free.restrict(energy(free.full(x)).gradient)
    for _ in range(4):
        direction = rng.normal(size=free.size)
        h = 1e-5
        fd = (
            energy(free.full(x + h * direction), False).total
            - energy(free.full(x - h * direction), False).total
        ) / (2 * h)
        analytic = grad @ direction
        assert abs(fd - analytic) <= 1e-6 * abs(analytic)


@pytest.mark.parametrize("which", ["plain", "active", "edge"])
def test_energy_at_volume_is_that_of_the_scaled_shape_with_its_gradient(egg, which):
    """at_volume(z) = E(y), y = c₀₀ + λ (z − c₀₀) enclosing V0 (built here from the
    coefficients, not through the grid), and its gradient w.r.t. z matches central
    differences to 1e-6 relative."""
    energy = _energies(egg)[which]
    target = energy(egg, gradient=False).volume
    rng = np.random.default_rng(11)
    z = egg + rng.normal(scale=0.4, size=egg.shape) / (1 + np.arange(egg.shape[0]))[:, None]
    terms, lam = energy.at_volume(z, target)
    y = z.copy()
    y[1:] *= lam  # c₀₀ is the centre: the other coefficients scale about it
    direct = energy(y, gradient=False)
    assert direct.volume == pytest.approx(target, rel=1e-12)
    assert terms.total == pytest.approx(direct.total, rel=1e-12)
    assert terms.strain == pytest.approx(direct.strain, rel=1e-12)
    for _ in range(3):
        direction = rng.normal(size=z.shape)
        direction[0] = 0.0
        h = 1e-5
        fd = (
            energy.at_volume(z + h * direction, target, gradient=False)[0].total
            - energy.at_volume(z - h * direction, target, gradient=False)[0].total
        ) / (2 * h)
        analytic = float(np.vdot(terms.gradient, direction))
        assert abs(fd - analytic) <= 1e-6 * abs(analytic)


def test_volume_and_area_gradients(egg):
    energy = ShellEnergy(egg, MATERIAL)
    rng = np.random.default_rng(4)
    c = egg + rng.normal(scale=0.5, size=egg.shape) / (1 + np.arange(egg.shape[0]))[:, None]
    for func in (
        lambda q, g=True: volume(q, energy.grid, energy.orientation, g),
        lambda q, g=True: area(q, energy.grid, g),
    ):
        value, grad = func(c)
        direction = rng.normal(size=c.shape)
        fd = (func(c + 1e-4 * direction, False)[0] - func(c - 1e-4 * direction, False)[0]) / 2e-4
        assert abs(fd - np.sum(grad * direction)) <= 1e-7 * abs(fd)
    assert volume(egg, energy.grid, energy.orientation, False)[0] == pytest.approx(
        SHShape(egg).measure()["volume"], rel=1e-12
    )


def test_undeformed_shape_is_a_minimum_that_stays_put(egg):
    energy = ShellEnergy(egg, MATERIAL)
    terms = energy(egg)
    scale = MATERIAL.shear_modulus * MATERIAL.thickness * energy.reference.area
    assert abs(terms.total) < 1e-12 * scale
    assert np.abs(terms.gradient).max() < 1e-9 * scale / 100.0
    free = FreeCoefficients(egg)
    result = minimise(
        energy,
        free,
        egg,
        target_volume=energy.reference.volume,
        settings=SolverSettings(progress_interval=0),
    )
    assert np.abs(result.coeffs - egg).max() < 1e-6
    assert result.volume_error < 1e-9


def _prolate(lmax, elongation):
    c = np.zeros(((lmax + 1) ** 2, 3))
    c[coefficient_index(1, 1), 0] = c[coefficient_index(1, -1), 1] = 1 / np.sqrt(3)
    c[coefficient_index(1, 0), 2] = elongation / np.sqrt(3)
    return c


@pytest.mark.parametrize(("reduced_volume", "expected"), [(0.9, 1.1896), (0.8, 1.3874)])
def test_vesicle_prolate_minimum(reduced_volume, expected):
    """Bending only, C0 = 0, fixed area and volume.

    Expected minima: docs/architecture.md, "Reference values" (an independent axisymmetric
    shape solver).
    """
    lmax = 10
    rng = np.random.default_rng(0)
    n_coef = (lmax + 1) ** 2
    noise = rng.normal(scale=0.01, size=(n_coef - 4, 3)) / (1 + np.arange(4, n_coef))[:, None]

    def perturbed(elongation):
        c = _prolate(lmax, elongation)
        c[4:] += noise  # off the axisymmetric shape, so the solver has to find it
        return c

    # the perturbed start itself at the reduced volume of the reference (the noise alone
    # moves v by 4e-4, which moves the minimum by 6e-4)
    elong = brentq(
        lambda e: SHShape(perturbed(e)).measure()["reduced_volume"] - reduced_volume,
        1.0001,
        5.0,
        xtol=1e-14,
    )
    start = perturbed(elong)
    m0 = SHShape(start).measure()
    grid_shape = SHShape(start).grid()
    energy = ShellEnergy(
        start,
        MATERIAL,
        include_strain=False,
        preferred_curvature=np.zeros((grid_shape.n_theta, grid_shape.n_phi)),
    )
    result = minimise(
        energy,
        FreeCoefficients(start),
        start,
        target_volume=m0["volume"],
        target_area=m0["area"],
        settings=SolverSettings(progress_interval=0),
    )
    m = SHShape(result.coeffs).measure()
    assert result.converged, result.termination
    assert m["reduced_volume"] == pytest.approx(m0["reduced_volume"], rel=1e-8)
    # (κ/2)∮(2H)² dA / 8πκ = ∮H² dA / 4π; the references carry 5 digits
    assert m["willmore"] == pytest.approx(expected, rel=1e-4)
    assert m["willmore"] < m0["willmore"]


def _sphere(r: float) -> np.ndarray:
    """L = 1 coefficients of a sphere of radius r (µm) about the origin."""
    sphere = np.zeros((4, 3))
    sphere[coefficient_index(1, 1), 0] = sphere[coefficient_index(1, -1), 1] = r / np.sqrt(3)
    sphere[coefficient_index(1, 0), 2] = r / np.sqrt(3)
    return sphere


def test_membrane_penetration_of_a_grown_sphere():
    r, gap = 50.0, 5.0
    sphere = _sphere(r)
    membrane = VitellineMembrane(SHShape(sphere), gap, level=5)
    inside = max_membrane_penetration(sphere * (r + 0.5 * gap) / r, membrane, 5)
    outside = max_membrane_penetration(sphere * (r + 2 * gap) / r, membrane, 5)
    assert inside == 0.0
    assert outside == pytest.approx(gap, abs=0.05)  # facet sagitta of the level-5 membrane


def test_smooth_membrane_distance_matches_the_analytic_sphere():
    """Facet-plane distances (the optimiser's) equal |p| − (r + gap) up to the facets' sagitta."""
    r, gap = 50.0, 5.0
    sphere = _sphere(r)
    membrane = VitellineMembrane(SHShape(sphere), gap, level=5)
    rng = np.random.default_rng(3)
    direction = rng.normal(size=(4000, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    radius = r + gap + rng.uniform(-1.0, 1.0, size=4000)
    points = direction * radius[:, None]
    dist, normal = membrane.signed_distance(points, smooth=True)
    # an inscribed level-5 icosphere of radius 55 µm: facets up to ~0.03 µm inside the sphere
    sagitta = 0.03
    assert np.all(dist >= radius - (r + gap) - 1e-9)
    assert np.all(dist <= radius - (r + gap) + sagitta)
    assert np.all(np.einsum("ij,ij->i", normal, direction) > 0.999)  # outward facet normals
    exact, _ = membrane.signed_distance(points)  # open3d's Euclidean distance
    assert np.max(np.abs(dist - exact)) < 1e-3
    # deterministic: the same points give the same distances
    again, _ = membrane.signed_distance(points, smooth=True)
    assert np.array_equal(dist, again)


def test_mirrored_membrane_penalty_equals_the_full_grid_one(egg):
    """Half the grid with doubled weights gives the full penalty and its gradient (mirror on)."""
    from spharm_mech.mechanics.contact import ContactPenalty
    from spharm_mech.mechanics.solve import membrane_weights
    from spharm_mech.sh.transform import SHGrid

    free = FreeCoefficients(egg, mirror=True)
    reference = free.base  # the mirror-symmetric egg
    membrane = VitellineMembrane(SHShape(reference), 5.0, level=5)
    grid = SHGrid(8, oversampling=6.0)
    ref_pos = grid.synthesize_stack(reference, ("value",))[0]
    rng = np.random.default_rng(5)
    bulge = free.full(free.free(reference) + rng.normal(scale=2.0, size=free.size))
    bulge[1:] *= 1.04  # pushed partly through the membrane
    names = ("value", "theta", "phi")
    d = grid.synthesize_stack(bulge, names)
    results = []
    for weights in (grid.solid_angle_weights, membrane_weights(grid, True)):
        penalty = ContactPenalty(membrane.distance, ref_pos, weights, 1e5, margin=0.1)
        penalty.membrane_weight = 1.0
        value, grads = penalty(d, True)
        results.append((value, free.restrict(grid.synthesize_adjoint_stack(grads, names))))
    (full_value, g_full), (half_value, g_half) = results
    assert full_value > 0
    # equal up to the tabulated distance's own asymmetry (~1e-5 µm)
    # (measured: value 3.7e-6, gradient 1.0e-3 relative; the old facet distance: 1e-4, 5e-3)
    assert half_value == pytest.approx(full_value, rel=1e-5)
    assert np.linalg.norm(g_half - g_full) < 2e-3 * np.linalg.norm(g_full)


def test_unconverged_steps_stop_the_run_unless_asked_to_go_on(egg):
    """A step that exhausts its budget is a violation; stop_on_violation=False runs all steps."""
    from spharm_mech.mechanics.simulate import ConstraintViolation, SimulationConfig, simulate

    shape = SHShape(egg)
    grid = shape.grid()
    theta, _ = grid.mesh()
    activity = (theta > 2.4).astype(float)  # a cap around the −z pole
    config = SimulationConfig(
        gamma_steps=(2.0, 4.0),
        membrane_level=3,
        intersection_level=3,
        solver=SolverSettings(max_evaluations=5, progress_interval=0, restarts=0),
    )
    with pytest.raises(ConstraintViolation) as stopped:
        simulate(shape, activity, config, log=lambda line: None)
    assert len(stopped.value.reports) == 1
    with pytest.raises(ConstraintViolation) as went_on:
        simulate(shape, activity, config, log=lambda line: None, stop_on_violation=False)
    reports = went_on.value.reports
    assert [r.gamma for r in reports] == [2.0, 4.0]
    assert all("did not converge" in v for r in reports for v in r.violations)


def test_a_shell_pressed_against_the_membrane_converges_inside_it(egg):
    """Membrane active over a large area (legacy stiffness, strong ventral cap): converged,
    touching the membrane (within 0.2 µm) but nowhere more than 0.01 µm outside it."""
    from spharm_mech.mechanics.simulate import SimulationConfig, simulate
    from spharm_mech.surface.align import symmetrize

    shape = SHShape(egg)
    pos = shape.grid().synthesize(egg)
    activity = (pos[..., 2] < -0.6 * np.abs(pos[..., 2]).max()).astype(float)
    config = SimulationConfig(
        gamma_steps=(20.0,),
        legacy_stiffness=True,
        membrane_level=5,
        intersection_level=4,
        solver=SolverSettings(progress_interval=0),
    )
    (report,) = simulate(shape, activity, config, log=lambda line: None)
    assert report.converged, report.termination
    assert report.max_membrane_penetration <= 0.01
    membrane = VitellineMembrane(symmetrize(shape), config.membrane_gap, level=5)
    tri = SHShape(report.coeffs).triangulate(5)
    distance, _ = membrane.signed_distance(tri.verts)
    assert distance.max() > -0.2  # in contact: the constraint is active, not idle
    assert report.volume_error <= 1e-9


def test_a_run_started_from_a_solution_stays_there(egg):
    """``start``: a step started from the converged shape of the same step ends at the same
    energy in a handful of evaluations; the default start is the undeformed shape."""
    from spharm_mech.mechanics.simulate import SimulationConfig, simulate

    shape = SHShape(egg)
    theta, _ = shape.grid().mesh()
    activity = (theta > 2.4).astype(float)  # a cap around the −z pole
    config = SimulationConfig(
        gamma_steps=(4.0,),
        membrane_level=3,
        intersection_level=3,
        quadrature_check=False,
        solver=SolverSettings(progress_interval=0),
    )
    (first,) = simulate(shape, activity, config, log=lambda line: None)
    (again,) = simulate(shape, activity, config, log=lambda line: None, start=first.coeffs)
    (default,) = simulate(shape, activity, config, log=lambda line: None, start=shape.coeffs)
    assert first.converged and again.converged
    assert again.energy["total"] == pytest.approx(first.energy["total"], rel=1e-7)
    assert again.evaluations < first.evaluations / 5
    assert default.evaluations == first.evaluations  # start = the reference: the same run
    assert default.energy["total"] == first.energy["total"]
