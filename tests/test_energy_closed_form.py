"""Absolute shell energy (Eq. 2–4) against closed forms and independent quadrature.

The code's strain energy is ``h ∮_{S0} [μ/2 (Ī1 − 3) + K/2 (J − 1)²] dA0`` with
``Ī1 = J^(−2/3)(λ1² + λ2² + 1)`` (λ3 = 1) and ``J = λ1 λ2`` — Eq. 2–3 of the paper with
Supplementary Note 6's λ3 = 1 — and its bending energy is ``k_b/4 ∮ (H − C0)² dA``
(Eq. 4, ``k_b = E h³ / 12(1 − ν²)``) with ``H = (κ1 + κ2)/2 = +1/R`` on a sphere
(``spharm_mech.conventions``). The expected values below are worked out by hand from
those formulas (spheres) or integrated here with scipy's adaptive quadrature from the
closed-form ellipsoid metric (ellipsoids); none of them comes from our energy code.
The legacy option (the original code's stiffness handling: bending modulus μ and a
term ``(2H − 2C0)²``, 16× Eq. 4) is pinned by the same closed form.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate

from spharm_mech.conventions import coefficient_index
from spharm_mech.mechanics.energy import ShellEnergy
from spharm_mech.mechanics.material import Material
from spharm_mech.mechanics.problem import build_problem
from spharm_mech.mechanics.simulate import SimulationConfig, simulate
from spharm_mech.mechanics.solve import SolverSettings
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.shape import SHShape

MATERIAL = Material()  # the paper's E = 100 Pa, ν = 0.45, h = 0.5 µm
MU = 100.0 / (2 * 1.45)
BULK = 100.0 / (3 * (1 - 0.9))
KB = 100.0 * 0.5**3 / (12 * (1 - 0.45**2))
LMAX = 12  # degree-1 shapes padded: the default grid for L = 12 is 48 × 96 nodes


def _ellipsoid(a: float, b: float, c: float, lmax: int = LMAX) -> np.ndarray:
    """(x, y, z) = (a sinθ cosφ, b sinθ sinφ, c cosθ): coefficient a/√3 etc. (4π, no CS)."""
    coeffs = np.zeros(((lmax + 1) ** 2, 3))
    coeffs[coefficient_index(1, 1), 0] = a / np.sqrt(3)
    coeffs[coefficient_index(1, -1), 1] = b / np.sqrt(3)
    coeffs[coefficient_index(1, 0), 2] = c / np.sqrt(3)
    return coeffs


def _equibiaxial_strain(radius: float, stretch: float) -> float:
    """Eq. 3 for a sphere of radius R inflated to λR at fixed (θ, φ): λ1 = λ2 = λ, J = λ²."""
    i1 = stretch ** (-4 / 3) * (2 * stretch**2 + 1)
    density = MU / 2 * (i1 - 3) + BULK / 2 * (stretch**2 - 1) ** 2
    return 0.5 * 4 * np.pi * radius**2 * density  # h ∮ Φ dA0, h = 0.5 µm


def test_the_material_constants_used_here_are_the_papers():
    assert (MATERIAL.shear_modulus, MATERIAL.bulk_modulus) == pytest.approx((MU, BULK))
    assert MATERIAL.bending_modulus == pytest.approx(KB)


@pytest.mark.parametrize("stretch", [0.8, 1.05, 1.5])
def test_inflated_sphere_strain_and_bending_closed_form(stretch):
    r = 40.0
    energy = ShellEnergy(_ellipsoid(r, r, r), MATERIAL)
    terms = energy(_ellipsoid(r, r, r) * stretch, gradient=False)
    # reached: ~4e-15 (a constant density on a sphere); margin for other BLAS builds
    np.testing.assert_allclose(terms.strain, _equibiaxial_strain(r, stretch), rtol=1e-12)
    # C0 = H of the undeformed sphere (+1/R): k_b/4 (1/R′ − 1/R)² 4πR′²
    r1 = stretch * r
    expected_bending = KB / 4 * (1 / r1 - 1 / r) ** 2 * 4 * np.pi * r1**2
    np.testing.assert_allclose(terms.bending, expected_bending, rtol=1e-12)
    np.testing.assert_allclose(terms.total, terms.strain + terms.bending, rtol=1e-14)


@pytest.mark.parametrize("c0", [-0.05, 0.0, 0.02])
def test_inflated_sphere_bending_with_a_uniform_preferred_curvature(c0):
    """``k_b/4 · (1/R′ − C0)² · 4πR′²``, the issue's closed form, for C0 of either sign."""
    r, r1 = 30.0, 33.0
    grid = SHShape(_ellipsoid(r, r, r)).grid()
    energy = ShellEnergy(
        _ellipsoid(r, r, r),
        MATERIAL,
        preferred_curvature=np.full((grid.n_theta, grid.n_phi), c0),
        include_strain=False,
    )
    bending = energy(_ellipsoid(r1, r1, r1), gradient=False).bending
    np.testing.assert_allclose(bending, KB / 4 * (1 / r1 - c0) ** 2 * 4 * np.pi * r1**2, rtol=1e-12)
    # and with H = +1/R: a sphere at its own curvature costs nothing
    if c0 > 0:
        rest = energy(_ellipsoid(1 / c0, 1 / c0, 1 / c0), gradient=False).bending
        assert abs(rest) < 1e-12 * KB


# -- ellipsoids: independent adaptive quadrature of the closed-form metric ------------------
def _surface(a, b, c, t, p):
    """Position, first and second derivatives of the ellipsoid at (θ, φ) (analytic)."""
    st, ct, sp, cp = np.sin(t), np.cos(t), np.sin(p), np.cos(p)
    s = np.array([a * st * cp, b * st * sp, c * ct])
    s_t = np.array([a * ct * cp, b * ct * sp, -c * st])
    s_p = np.array([-a * st * sp, b * st * cp, 0.0])
    s_tt = -np.array([a * st * cp, b * st * sp, c * ct])
    s_tp = np.array([-a * ct * sp, b * ct * cp, 0.0])
    s_pp = np.array([-a * st * cp, -b * st * sp, 0.0])
    return s, s_t, s_p, s_tt, s_tp, s_pp


def _first_form(s_t, s_p):
    return s_t @ s_t, s_t @ s_p, s_p @ s_p


def _mean_curvature(s_t, s_p, s_tt, s_tp, s_pp):
    """H = −(E N − 2 F M + G L) / (2 (E G − F²)) with the outward unit normal (sphere: +1/R)."""
    n = np.cross(s_t, s_p)  # outward for this parameterisation (θ from +z, φ from +x)
    n = n / np.linalg.norm(n)
    e, f, g = _first_form(s_t, s_p)
    ll, mm, nn = s_tt @ n, s_tp @ n, s_pp @ n
    return -(e * nn - 2 * f * mm + g * ll) / (2 * (e * g - f * f))


def _quadrature_energies(ref_axes, def_axes):
    """Strain (Eq. 3) and bending (Eq. 4, C0 = H of the reference) by scipy.integrate."""

    def strain_density(p, t):
        _, r_t, r_p, *_ = _surface(*ref_axes, t, p)
        _, d_t, d_p, *_ = _surface(*def_axes, t, p)
        e0, f0, g0 = _first_form(r_t, r_p)
        e, f, g = _first_form(d_t, d_p)
        det0 = e0 * g0 - f0 * f0
        trace = (g0 * e - 2 * f0 * f + e0 * g) / det0  # λ1² + λ2² = tr(ḡ⁻¹ g)
        jac = np.sqrt((e * g - f * f) / det0)
        i1 = jac ** (-2 / 3) * (trace + 1)
        phi_density = MU / 2 * (i1 - 3) + BULK / 2 * (jac - 1) ** 2
        return MATERIAL.thickness * phi_density * np.sqrt(det0)  # over the undeformed dA0

    def bending_density(p, t):
        ref = _surface(*ref_axes, t, p)
        dfm = _surface(*def_axes, t, p)
        h0 = _mean_curvature(*ref[1:])
        h = _mean_curvature(*dfm[1:])
        e, f, g = _first_form(dfm[1], dfm[2])
        return KB / 4 * (h - h0) ** 2 * np.sqrt(e * g - f * f)  # over the deformed dA

    # both ellipsoids are axis-aligned, so each octant holds 1/8 of either integral
    opts = {"epsabs": 0.0, "epsrel": 1e-10}
    strain = integrate.dblquad(strain_density, 0, np.pi / 2, 0, np.pi / 2, **opts)[0]
    bending = integrate.dblquad(bending_density, 0, np.pi / 2, 0, np.pi / 2, **opts)[0]
    return 8 * strain, 8 * bending


@pytest.mark.parametrize(
    ("ref_axes", "def_axes"),
    [
        # a spheroid stretched along its long axis and thinned: cylinder-like
        ((30.0, 30.0, 60.0), (27.0, 27.0, 75.0)),
        # a triaxial egg stretched along a-p, squeezed left-right
        ((60.0, 25.0, 22.0), (70.0, 21.0, 22.0)),
    ],
)
def test_stretched_ellipsoid_matches_independent_quadrature(ref_axes, def_axes):
    strain, bending = _quadrature_energies(ref_axes, def_axes)
    energy = ShellEnergy(_ellipsoid(*ref_axes, lmax=24), MATERIAL)
    terms = energy(_ellipsoid(*def_axes, lmax=24), gradient=False)
    assert strain > 0 and bending > 0
    # the spectral grid (75 × 160 at L = 24) against adaptive quadrature to 1e-10: both agree
    # to ~1e-14 here; the margin is the quadrature's requested accuracy × 10
    np.testing.assert_allclose(terms.strain, strain, rtol=1e-9)
    np.testing.assert_allclose(terms.bending, bending, rtol=1e-9)


def test_ellipsoid_energy_converges_with_the_grid_to_the_quadrature():
    """Not a grid artefact: a finer grid gets closer (or stays at roundoff)."""
    ref_axes, def_axes = (30.0, 30.0, 60.0), (27.0, 27.0, 75.0)
    strain, _ = _quadrature_energies(ref_axes, def_axes)
    errors = []
    for n_theta in (24, 48, 96):
        grid = SHGrid(12, n_theta=n_theta, n_phi=2 * n_theta)
        e = ShellEnergy(_ellipsoid(*ref_axes), MATERIAL, grid=grid)
        errors.append(abs(e(_ellipsoid(*def_axes), gradient=False).strain / strain - 1))
    assert errors[2] < 1e-9
    assert errors[0] > errors[2]


# -- the legacy stiffness option: 16× Eq. 4 with μ as the bending modulus -------------------
def _uniformly_active_sphere(radius: float, legacy: bool, gamma: float, ratio: float):
    """simulate() on a sphere whose whole surface is active: by symmetry it stays a sphere."""
    lmax = 4
    shape = SHShape(_ellipsoid(radius, radius, radius, lmax=lmax))
    grid = shape.grid()
    config = SimulationConfig(
        gamma_steps=(gamma,),
        stiffness_ratio=ratio,
        legacy_stiffness=legacy,
        membrane_level=3,
        intersection_level=3,
        solver=SolverSettings(progress_interval=0),
    )
    (report,) = simulate(shape, np.ones((grid.n_theta, grid.n_phi)), config, log=lambda s: None)
    return report


@pytest.mark.parametrize("legacy", [False, True])
def test_uniformly_active_sphere_energy_closed_form(legacy):
    """a = 1 everywhere, paper mode: C0 = γ C_ref with C_ref = −⟨H0⟩ = −1/R, so on the sphere
    ``(H − C0)² = (1 + γ)²/R²`` and the bending energy is R-independent:

    * corrected: ``λ k_b/4 (1 + γ)²/R² · 4πR² = π λ k_b (1 + γ)²``;
    * legacy (the original's ``μ λ ∮ (2H − 2C0)² dA``): ``16 π λ μ (1 + γ)²``.
    """
    r, gamma, ratio = 50.0, 2.0, 3.0
    report = _uniformly_active_sphere(r, legacy, gamma, ratio)
    modulus = 16 * MU if legacy else KB
    expected = np.pi * ratio * modulus * (1 + gamma) ** 2
    assert report.converged, report.termination
    # the sphere is a stationary point at fixed volume: it stays put, no strain
    np.testing.assert_allclose(report.coeffs[:4], _ellipsoid(r, r, r, lmax=1), atol=1e-6)
    assert abs(report.energy["strain"]) < 1e-9 * expected
    np.testing.assert_allclose(report.energy["bending"], expected, rtol=1e-12)  # reached: 7e-16


@pytest.mark.parametrize("legacy", [False, True])
def test_the_saved_problem_carries_the_same_closed_form(legacy):
    """The solver-input builder (run folders' ``solver_grid.npz``) gives the same energies."""
    r, gamma, ratio = 20.0, 20.0, 5.0
    shape = SHShape(_ellipsoid(r, r, r, lmax=4))
    grid = shape.grid()
    config = SimulationConfig(gamma_steps=(gamma,), stiffness_ratio=ratio, legacy_stiffness=legacy)
    problem = build_problem(shape, np.ones((grid.n_theta, grid.n_phi)), config)
    bending = problem.energy(0)(shape.coeffs, gradient=False).bending
    modulus = 16 * MU if legacy else KB
    np.testing.assert_allclose(bending, np.pi * ratio * modulus * (1 + gamma) ** 2, rtol=1e-12)
