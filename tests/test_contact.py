"""Membrane distance and self-contact: exact values, gradients, contact at rest."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from spharm_mech.mechanics.contact import ContactPenalty, MembraneDistance, SelfContact
from spharm_mech.mechanics.energy import DERIVS, ShellEnergy
from spharm_mech.mechanics.material import Material
from spharm_mech.sh.transform import SHGrid


def _ellipsoid(a: float, b: float, c: float) -> np.ndarray:
    """Degree-1 coefficients of x = a sinθ cosφ, y = b sinθ sinφ, z = c cosθ."""
    grid = SHGrid(1)
    theta, phi = grid.mesh()
    xyz = np.stack(
        [a * np.sin(theta) * np.cos(phi), b * np.sin(theta) * np.sin(phi), c * np.cos(theta)], -1
    )
    return grid.analyze(xyz)


def _exact_ellipsoid_distance(p: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Signed distance to an ellipsoid: the foot point x = a² p / (a² + t) with Σ x²/a² = 1."""
    out = np.empty(len(p))
    for k, q in enumerate(p):

        def on_surface(t, q=q):
            return np.sum((axes * q / (axes**2 + t)) ** 2) - 1.0

        t = brentq(on_surface, -(axes.min() ** 2) + 1e-9, 1e6, xtol=1e-14, rtol=1e-15)
        foot = axes**2 * q / (axes**2 + t)
        out[k] = np.sign(t) * np.linalg.norm(q - foot)
    return out


def _directions(n: int, seed: int) -> np.ndarray:
    u = np.random.default_rng(seed).normal(size=(n, 3))
    return u / np.linalg.norm(u, axis=1, keepdims=True)


def test_membrane_distance_of_a_sphere_is_radius_minus_offset():
    """|p| − (R + gap) to 1e-3 µm (measured ~1e-5) over the valid band, gradient p/|p|."""
    radius, gap = 60.0, 5.0
    distance = MembraneDistance(_ellipsoid(radius, radius, radius), gap, spacing=2.5)
    u = _directions(5000, 1)
    r = radius + gap + np.random.default_rng(2).uniform(-1.0, 4.0, size=len(u))
    value, gradient = distance(u * r[:, None])
    assert np.max(np.abs(value - (r - radius - gap))) < 1e-3
    assert np.max(np.linalg.norm(gradient - u, axis=1)) < 1e-3


def test_membrane_distance_of_an_ellipsoid_matches_the_exact_foot_point():
    """Offset of an embryo-sized ellipsoid: d = d_ellipsoid − gap, exact by root finding."""
    axes = np.array([200.0, 80.0, 75.0])
    gap = 5.25
    distance = MembraneDistance(_ellipsoid(*axes), gap, spacing=2.5)
    u = _directions(300, 3)
    surface = u / np.sqrt(np.sum((u / axes) ** 2, axis=1))[:, None]
    normal = surface / axes**2
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    offset = gap + np.random.default_rng(4).uniform(-1.0, 4.0, size=len(u))
    points = surface + offset[:, None] * normal
    exact = _exact_ellipsoid_distance(points, axes) - gap
    value, gradient = distance(points)
    assert np.max(np.abs(value - exact)) < 1e-3
    assert np.max(np.linalg.norm(gradient - normal, axis=1)) < 1e-3
    # deeper inside the valid band: only "inside" is promised
    deep = distance(surface + (gap - 3.0) * normal)[0]
    assert np.all(deep <= -1.0 + 1e-3)


def test_membrane_distance_is_a_function_of_the_point_only():
    axes = np.array([50.0, 40.0, 30.0])
    distance = MembraneDistance(_ellipsoid(*axes), 3.0, spacing=2.0)
    u = _directions(200, 5)
    surface = u / np.sqrt(np.sum((u / axes) ** 2, axis=1))[:, None]
    a, b = surface * 1.05, surface * 1.1
    first = distance(a)[0]
    distance(b)
    assert np.array_equal(distance(a)[0], first)


def _directional_check(func, x, direction, steps=(1e-3, 5e-4)):
    """Central differences at two steps; returns (analytic, finite difference) of the finer."""
    value, grad = func(x)
    analytic = float(np.vdot(grad, direction))
    fd = []
    for h in steps:
        fd.append((func(x + h * direction)[0] - func(x - h * direction)[0]) / (2 * h))
    return analytic, fd[-1], fd[0]


def test_membrane_penalty_gradient_in_contact_matches_finite_differences():
    """The penalty chained through the exact-volume scaling: ≤ 1e-6 relative."""
    reference = _ellipsoid(50.0, 40.0, 30.0)
    lmax = 6
    coeffs = np.zeros(((lmax + 1) ** 2, 3))
    coeffs[:4] = reference
    rng = np.random.default_rng(7)
    bulged = coeffs.copy()
    bulged[1:4] *= 1.08  # pushed through the membrane over much of the shell
    bulged[4:] += rng.normal(scale=0.3, size=bulged[4:].shape)
    energy = ShellEnergy(coeffs, Material())
    grid = energy.grid
    ref_pos = grid.synthesize_stack(coeffs, ("value",))[0]
    distance = MembraneDistance(coeffs, 3.0, spacing=2.0)
    weights = grid.solid_angle_weights
    penalty = ContactPenalty(distance, ref_pos, weights, energy.reference.area, 0.1)
    penalty.membrane_weight = 1e4
    target = energy(coeffs, gradient=False).volume

    def func(c):
        terms, _ = energy.at_volume(c, target, contact=penalty)
        return terms.penalty, terms.gradient

    direction = rng.normal(size=coeffs.shape)
    direction[0] = 0.0
    direction /= np.linalg.norm(direction)
    # only the penalty's share of the gradient: subtract the energy's own
    base = energy.at_volume(bulged, target)[0].gradient

    def penalty_only(c):
        terms, _ = energy.at_volume(c, target, contact=penalty)
        plain = energy.at_volume(c, target)[0]
        return terms.penalty, terms.gradient - plain.gradient

    assert func(bulged)[0] > 0
    assert penalty.max_distance > 0  # in contact: points beyond the membrane
    analytic, fd_fine, fd_coarse = _directional_check(penalty_only, bulged, direction)
    assert np.linalg.norm(base) > 0
    assert abs(fd_fine - fd_coarse) < 1e-6 * abs(fd_fine)  # the difference quotient converged
    assert analytic == pytest.approx(fd_fine, rel=1e-6)


def _pancake_problem():
    """A sphere squashed to a 2 µm thick pancake: top and bottom are close, far apart undeformed."""
    lmax = 4
    reference = np.zeros(((lmax + 1) ** 2, 3))
    reference[:4] = _ellipsoid(20.0, 20.0, 20.0)
    grid = SHGrid(lmax, oversampling=6.0)
    ref = grid.synthesize_stack(reference, ("value",))[0]
    energy = ShellEnergy(reference, Material(), grid=grid)
    contact = SelfContact(
        ref,
        energy.reference.area_weights,
        energy.orientation,
        contact_distance=3.0,
        radius=4.0,
        exclusion=12.0,
    )
    contact.weight = 1.0
    deformed = np.zeros_like(reference)
    deformed[:4] = _ellipsoid(20.0, 20.0, 1.0)
    deformed[4:] += np.random.default_rng(8).normal(scale=0.05, size=deformed[4:].shape)
    return grid, contact, deformed


def test_self_contact_gradient_matches_finite_differences():
    grid, contact, deformed = _pancake_problem()
    names = DERIVS[:3]

    def func(c):
        d = grid.synthesize_stack(c, names)
        value, grads = contact(d, True)
        return value, grid.synthesize_adjoint_stack(grads, names)

    value, _ = func(deformed)
    assert value > 0 and contact.n_pairs > 100
    direction = np.random.default_rng(9).normal(size=deformed.shape)
    direction /= np.linalg.norm(direction)
    analytic, fd_fine, fd_coarse = _directional_check(func, deformed, direction, (2e-4, 1e-4))
    assert abs(fd_fine - fd_coarse) < 1e-6 * abs(fd_fine)
    assert analytic == pytest.approx(fd_fine, rel=1e-6)


def test_an_undeformed_shell_has_no_self_contact():
    grid, contact, _ = _pancake_problem()
    positions = contact.reference.T.reshape(3, grid.n_theta, grid.n_phi)
    reference = grid.analyze(positions.transpose(1, 2, 0))
    value, grads = contact(grid.synthesize_stack(reference, DERIVS[:3]), True)
    assert value == 0.0 and grads is None and contact.n_pairs == 0


def _patch(n: int, spacing: float, height: float, facing_up: bool) -> np.ndarray:
    """Derivative stack (3, 3, n, n) of a flat square patch at z = height."""
    u = (np.arange(n) - (n - 1) / 2) * spacing
    x, y = np.meshgrid(u, u, indexing="ij")
    d = np.zeros((3, 3, n, n))
    d[0, 0], d[0, 1], d[0, 2] = x, (y if facing_up else -y), height
    d[1, 0] = spacing  # S_θ along x
    d[2, 1] = spacing if facing_up else -spacing  # S_φ along ±y: normal ±z
    return d


def test_two_patches_pushed_together_rest_at_the_contact_distance_without_crossing():
    """A load presses patch B (outer face down) onto patch A (outer face up)."""
    import open3d as o3d

    n, spacing, delta, load = 12, 1.0, 0.5, 2.0
    lower = _patch(n, spacing, 0.0, True)
    upper_at = lambda z: _patch(n, spacing, z, False)  # noqa: E731
    both = lambda z: np.concatenate([lower, upper_at(z)], axis=3)  # noqa: E731
    reference = both(40.0)  # far apart when undeformed
    weights = np.full(reference.shape[2:], spacing**2)
    contact = SelfContact(
        reference[0], weights, +1, contact_distance=delta, radius=3.0, exclusion=9.0
    )

    def height_force(z: float) -> float:
        """dE/dz of E = P + load z (the upper patch's points are the last n columns)."""
        _, grads = contact(both(z), True)
        return (grads[0][2][:, n:].sum() if grads is not None else 0.0) + load

    z = 3.0
    for level in range(5):  # penalty continuation, as in the solver
        contact.weight = 1e4 * 10.0**level
        for _ in range(200):  # Newton on the one degree of freedom (the upper patch's height)
            force = height_force(z)
            h = 1e-7
            stiffness = (height_force(z + h) - force) / h
            if stiffness <= 0:
                z -= 0.1
                continue
            step = np.clip(force / stiffness, -0.1, 0.1)
            z -= step
            if abs(step) < 1e-12:
                break
    assert delta - 1e-3 < z <= delta  # at rest at the contact distance, from below
    assert contact.min_gap > 0  # the faces never crossed
    # the exact test on the two triangulated patches: no triangle crosses another
    d = both(z)
    pts = d[0].reshape(3, -1).T
    index = np.arange(n * 2 * n).reshape(n, 2 * n)
    faces = []
    for offset in (0, n):
        q = index[:-1, offset : offset + n - 1]
        faces.append(np.stack([q, q + 2 * n, q + 1], -1))
        faces.append(np.stack([q + 1, q + 2 * n, q + 2 * n + 1], -1))
    faces = np.concatenate([f.reshape(-1, 3) for f in faces])
    mesh = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(pts), o3d.utility.Vector3iVector(faces.astype(np.int32))
    )
    assert not mesh.is_self_intersecting()


def _smooth_cap(grid: SHGrid) -> np.ndarray:
    """A smooth activity cap around the −z pole, (1 layer, nθ, nφ)."""
    theta, _ = grid.mesh()
    return (0.5 * (1.0 - np.cos(theta)) ** 4)[None]


def test_quadrature_check_passes_a_resolved_step_and_flags_an_unresolved_one():
    """∮K dA/4π is 1 (Gauss–Bonnet) and a smooth problem agrees on the finer grid; a coarse
    grid under a sharp activity edge does not, and the step is flagged with advice."""
    from spharm_mech.mechanics.simulate import (
        QuadratureCheck,
        SimulationConfig,
        StepReport,
        step_fields,
    )
    from spharm_mech.mechanics.step_fields import step_bending_target, step_energy
    from spharm_mech.surface.shape import SHShape

    lmax = 6
    coeffs = np.zeros(((lmax + 1) ** 2, 3))
    coeffs[:4] = _ellipsoid(60.0, 40.0, 35.0)
    reference = SHShape(coeffs)
    config = SimulationConfig(mirror=False, gamma_steps=(2.0,))
    deformed = coeffs.copy()
    deformed[4:] += np.random.default_rng(11).normal(scale=0.5, size=deformed[4:].shape)

    def check(oversampling, activity_on, tolerance=1e-4):
        config.quadrature_tolerance = tolerance
        grid = SHGrid(lmax, oversampling=oversampling)
        probe = ShellEnergy(coeffs, config.material, grid=grid)
        fields = step_fields(probe, activity_on(grid), None, config)
        target = step_bending_target(fields, 2.0, "paper")
        energy = step_energy(fields, coeffs, config.material, grid, target)
        terms = energy(deformed, gradient=False)
        report = StepReport(
            gamma=2.0,
            energy={"total": terms.total, "strain": terms.strain, "bending": terms.bending},
            volume_error=0.0,
            max_membrane_penetration=0.0,
            self_intersecting=False,
            evaluations=0,
            termination="",
            converged=True,
            wall_time=0.0,
            coeffs=deformed,
        )
        lines = []
        out = QuadratureCheck(probe, reference, activity_on, None, config, fields)(
            report, energy, lines.append
        )
        return out, lines

    resolved, _ = check(24.0, _smooth_cap)
    assert resolved["ok"], resolved
    assert abs(resolved["gauss_total"] - 1.0) < 1e-10
    assert resolved["energy_relative_difference"] < 1e-6

    def sharp_cap(grid):
        theta, _ = grid.mesh()
        return (theta > 2.2).astype(float)[None]

    flagged, lines = check(8.0, sharp_cap, tolerance=1e-6)
    assert not flagged["ok"]
    assert flagged["energy_relative_difference"] > 1e-6
    assert "oversampling" in flagged["warning"] and "WARNING" in lines[0]
    # the same deformed shape without activity agrees on both grids: the edge is the cause
    assert flagged["energy_relative_difference_without_activity"] < 1e-6
    assert "activity map's edge" in flagged["warning"]


def test_a_fold_that_closes_is_bisected_and_located():
    """Without self-contact a strong ventral band folds through itself at γ = 100; the run
    bisects γ back, keeps the clean steps and reports where the shell crossed: on the
    ventral midline (d-v 0°) in the middle of the band (a-p ~0.5)."""
    from spharm_mech.mechanics.simulate import ConstraintViolation, SimulationConfig, simulate
    from spharm_mech.mechanics.solve import SolverSettings
    from spharm_mech.surface.shape import SHShape
    from spharm_mech.synthetic.embryo import egg_outline

    shape = SHShape(egg_outline(8))
    pos = shape.grid().synthesize(shape.coeffs)
    band = (np.abs(pos[..., 1]) < 25) & (pos[..., 2] < 0) & (np.abs(pos[..., 0]) < 150)
    config = SimulationConfig(
        gamma_steps=(20.0, 100.0),
        legacy_stiffness=True,
        self_contact=False,
        bisection_steps=2,
        membrane_level=4,
        intersection_level=4,
        quadrature_check=False,
        solver=SolverSettings(progress_interval=0),
    )
    seen = []
    with pytest.raises(ConstraintViolation) as stopped:
        simulate(shape, band.astype(float), config, log=lambda line: None, on_step=seen.append)
    reports = stopped.value.reports
    assert reports == seen  # every step, bisection ones included, was handed over
    assert [r.bisection for r in reports] == [False, False, True, True]
    assert reports[1].self_intersecting and reports[1].gamma == 100.0
    fold = stopped.value.fold
    assert 20.0 <= fold["gamma_clean"] < fold["gamma_violated"] <= 100.0
    clean = [r for r in reports if r.gamma == fold["gamma_clean"]][0]
    assert not clean.violations and not clean.self_intersecting
    where = fold["intersection"] or reports[1].contact["intersection"]
    assert abs(where["dv_angle_deg"]) < 20.0
    assert 0.35 < where["ap_fraction"] < 0.65


def test_facing_pairs_equal_a_brute_force_search():
    """The compiled hash-grid broad phase finds exactly the pairs of the O(N²) definition."""
    from spharm_mech.mechanics._pairs import facing_pairs

    rng = np.random.default_rng(12)
    n = 600
    points = rng.uniform(0.0, 30.0, size=(n, 3))
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    reference = rng.uniform(0.0, 200.0, size=(n, 3))
    radius, exclusion = 4.0, 40.0
    queries = np.flatnonzero(rng.random(n) < 0.5)
    pairs = facing_pairs(points, normal, reference, queries, radius, exclusion)
    found = {tuple(p) for p in pairs}
    assert len(found) == len(pairs)  # each pair once
    assert np.all(np.diff(pairs[:, 0] * n + pairs[:, 1]) > 0)  # in lexicographic order
    d2 = np.sum((points[:, None] - points[None]) ** 2, axis=-1)
    s2 = np.sum((normal[:, None] + normal[None]) ** 2, axis=-1)
    e2 = np.sum((reference[:, None] - reference[None]) ** 2, axis=-1)
    ok = (d2 + radius**2 * s2 < 2 * radius**2) & (e2 > exclusion**2)
    is_query = np.zeros(n, dtype=bool)
    is_query[queries] = True
    ok &= is_query[:, None] | is_query[None, :]
    i, j = np.nonzero(np.triu(ok, 1))
    expected = set(zip(i.tolist(), j.tolist(), strict=True))
    assert len(expected) > 50
    assert found == expected


def test_compiled_displacement_checks_match_numpy():
    """The membrane's and the self-contact's "who moved" tests equal their numpy forms."""
    from spharm_mech.mechanics._pairs import any_moved, moved_beyond

    rng = np.random.default_rng(21)
    reference = rng.normal(size=(3, 11, 24)) * 50.0
    points = reference + rng.normal(size=reference.shape) * 3.0
    weights = rng.uniform(-0.2, 1.0, size=(11, 24))  # some zero-weight (mirror half) nodes
    for reach2 in (-1.0, 0.0, 9.0, 25.0, 400.0):
        mask, count = moved_beyond(points, reference, weights, reach2)
        expected = (np.sum((points - reference) ** 2, axis=0) > reach2) & (weights > 0)
        assert np.array_equal(mask, expected) and count == int(expected.sum())
        flat_p, flat_r = points.reshape(3, -1).T.copy(), reference.reshape(3, -1).T.copy()
        moved = np.sum((flat_p - flat_r) ** 2, axis=1) >= reach2
        assert any_moved(flat_p, flat_r, reach2) == bool(moved.any())


def test_paraboloid_projection_equals_a_direct_minimisation():
    """The compiled Newton projection (mechanics/_paraboloid.py) finds the closest point of
    z = ½ wᵀQw to each query point, as scipy's minimiser of the squared distance does."""
    from scipy.optimize import minimize

    from spharm_mech.mechanics._paraboloid import project

    rng = np.random.default_rng(11)
    n = 25
    quad = rng.normal(scale=0.02, size=(n, 2, 2))
    quad = 0.5 * (quad + quad.transpose(0, 2, 1))  # a second fundamental form: symmetric
    # samples at random positions with random orthonormal frames
    frames = np.linalg.qr(rng.normal(size=(n, 3, 3)))[0]
    e1, e2, normal = (np.ascontiguousarray(frames[:, :, k]) for k in range(3))
    origin = rng.normal(scale=50.0, size=(n, 3))
    local = rng.normal(scale=[2.0, 2.0, 4.0], size=(n, 3))
    points = origin + local[:, :1] * e1 + local[:, 1:2] * e2 + local[:, 2:] * normal
    p, pz, w, qw, height = project(points, np.arange(n), origin, e1, e2, normal, quad)
    np.testing.assert_allclose(p, local[:, :2], atol=1e-9)
    np.testing.assert_allclose(pz, local[:, 2], atol=1e-9)
    for k in range(n):
        q = quad[k]

        def squared(v, k=k, q=q):
            return np.sum((v - local[k, :2]) ** 2) + (0.5 * v @ q @ v - local[k, 2]) ** 2

        best = minimize(squared, local[k, :2], method="BFGS", options={"gtol": 1e-12})
        np.testing.assert_allclose(w[k], best.x, atol=1e-6)
        np.testing.assert_allclose(qw[k], q @ w[k], atol=1e-12)
        np.testing.assert_allclose(height[k], 0.5 * w[k] @ q @ w[k], atol=1e-12)


def test_penetration_check_remembers_only_the_same_shell():
    """PenetrationCheck answers as max_membrane_penetration does: for the shell it saw last
    without measuring again, for any other shell anew."""
    from spharm_mech.mechanics.checks import PenetrationCheck, max_membrane_penetration
    from spharm_mech.mechanics.constraints import VitellineMembrane
    from spharm_mech.surface.shape import SHShape

    sphere = _ellipsoid(50.0, 50.0, 50.0)
    membrane = VitellineMembrane(SHShape(sphere), 2.0, level=4)  # a sphere of radius 52 µm
    check = PenetrationCheck(membrane, 4)
    bigger = 1.06 * sphere  # radius 53 µm: 1 µm beyond the membrane
    assert check(sphere) == max_membrane_penetration(sphere, membrane, 4) == 0.0
    first = check(bigger)
    assert first == pytest.approx(1.0, abs=0.01)
    assert first == max_membrane_penetration(bigger, membrane, 4)
    measured = []
    distance = membrane.signed_distance
    membrane.signed_distance = lambda points: measured.append(len(points)) or distance(points)
    assert check(bigger) == first and not measured  # the same shell: remembered
    assert check(1.04 * sphere) == pytest.approx(0.0, abs=0.01) and measured  # another: anew
