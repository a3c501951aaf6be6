"""Tests that pin the model's choices, not only its numerics (docs/architecture.md, "Mechanics").

Each test here fails when one modelling choice is changed, even where the numerics
stay self-consistent:

* the active region's preferred curvature is a *furrow* (C_ref = −⟨H0⟩ < 0): an active
  cap on a sphere moves inward;
* C0 follows the paper's formula ``(1 − a) H0 + a γ C_ref`` by default and the
  original code's ``H0 + a γ C_ref`` in the additive mode;
* the original's ``.shp3`` coefficients carry the Condon–Shortley phase and are
  converted at the file border (the legacy stiffness factor is pinned in
  tests/test_energy_closed_form.py).
"""

from __future__ import annotations

from math import factorial

import numpy as np
import pytest
from scipy.special import lpmv

from spharm_mech.conventions import coefficient_index
from spharm_mech.io.shp3 import read_shp3, write_shp3
from spharm_mech.mechanics.material import Material
from spharm_mech.mechanics.problem import build_problem
from spharm_mech.mechanics.simulate import SimulationConfig, preferred_curvature, simulate
from spharm_mech.mechanics.solve import SolverSettings
from spharm_mech.sh.basis import real_sh
from spharm_mech.surface.shape import SHShape

KB = 100.0 * 0.5**3 / (12 * (1 - 0.45**2))  # k_b of the paper's material (Eq. 4), Pa·µm³


def _sphere(radius: float, lmax: int) -> np.ndarray:
    coeffs = np.zeros(((lmax + 1) ** 2, 3))
    coeffs[coefficient_index(1, 1), 0] = radius / np.sqrt(3)
    coeffs[coefficient_index(1, -1), 1] = radius / np.sqrt(3)
    coeffs[coefficient_index(1, 0), 2] = radius / np.sqrt(3)
    return coeffs


def _cap(theta: np.ndarray, power: int) -> np.ndarray:
    """A smooth cap around the +z pole, ``a = ((1 + cos θ)/2)^n`` ∈ [0, 1] (1 at the pole)."""
    return ((1.0 + np.cos(theta)) / 2.0) ** power


# -- C0 in both modes ---------------------------------------------------------------------
@pytest.mark.parametrize("mode", ["paper", "additive"])
def test_preferred_curvature_formula_on_a_known_field(mode):
    rng = np.random.default_rng(4)
    h0 = rng.uniform(0.005, 0.03, size=(6, 12))
    a = rng.uniform(0.0, 1.0, size=(6, 12))
    a[0], a[1] = 0.0, 1.0  # passive and fully active rows
    gamma, c_ref = 20.0, -0.012
    c0 = preferred_curvature(h0, a, gamma, c_ref, mode)
    if mode == "paper":  # γ multiples of C_ref where active, H0 where passive, blended by a
        expected = (1 - a) * h0 + a * gamma * c_ref
        np.testing.assert_allclose(c0[1], gamma * c_ref, rtol=1e-15)
    else:  # the original code: H0 plus the activity term
        expected = h0 + a * gamma * c_ref
        np.testing.assert_allclose(c0[1], h0[1] + gamma * c_ref, rtol=1e-15)
    np.testing.assert_allclose(c0[0], h0[0], rtol=1e-15)  # plasticity: passive C0 = H0
    np.testing.assert_allclose(c0, expected, rtol=1e-14)


@pytest.mark.parametrize("mode", ["paper", "additive"])
def test_solver_c0_on_a_sphere_with_a_cap_is_the_closed_form(mode):
    """On a sphere H0 = 1/R, so C_ref = −⟨H0⟩_active = −1/R whatever the map (a furrow)."""
    r, gammas = 40.0, (2.0, 20.0)
    shape = SHShape(_sphere(r, 6))
    theta, _ = shape.grid().mesh()
    a = _cap(theta, 3)
    # the cap is a level (a continuous map): C0 interpolates, the linear edge rule
    config = SimulationConfig(gamma_steps=gammas, curvature_mode=mode, activity_edge="linear")
    problem = build_problem(shape, a, config)
    assert problem.c_ref == pytest.approx(-1 / r, rel=1e-9)
    for step, gamma in enumerate(gammas):
        if mode == "paper":
            expected = (1 - a) / r - a * gamma / r
        else:
            expected = 1 / r - a * gamma / r
        np.testing.assert_allclose(problem.preferred_curvatures[step], expected, atol=1e-9 / r)
    # the cap's pole prefers a concave shell at either mode and step
    assert np.all(problem.preferred_curvatures[:, 0, :] < 0)


# -- an active cap furrows inward ---------------------------------------------------------
def test_an_active_cap_on_a_sphere_moves_inward():
    """Sign: the pole of the active cap moves towards the centre, the passive pole does not
    move in with it; bounds: the energy ends below the closed-form energy of the start, and
    nothing leaves the membrane (a sphere of radius R + gap) or changes the volume.

    The start's energy is all bending: H0 − C0 = a (1 + γ)/R, k_b scaled by 1 + a (λ − 1),
    so ``E0 = k_b/4 (1+γ)² ∮ a² (1 + (λ−1) a) dΩ = π k_b (1+γ)² [1/(2n+1) + (λ−1)/(3n+1)]``
    for ``a = ((1 + cos θ)/2)^n`` (exact on the Gauss grid: a polynomial in cos θ).
    """
    r, lmax, gamma, power, ratio = 50.0, 8, 2.0, 4, 20.0
    shape = SHShape(_sphere(r, lmax))
    grid = shape.grid()
    theta, _ = grid.mesh()
    config = SimulationConfig(
        gamma_steps=(gamma,),
        stiffness_ratio=ratio,
        activity_edge="linear",  # the closed form below reads a as a level
        membrane_level=4,
        intersection_level=3,
        solver=SolverSettings(progress_interval=0),
    )
    e_start = np.pi * KB * (1 + gamma) ** 2 * (1 / (2 * power + 1) + (ratio - 1) / (3 * power + 1))
    start = build_problem(shape, _cap(theta, power), config).energy(0)(shape.coeffs, False)
    assert start.total == pytest.approx(e_start, rel=1e-10)  # the solver starts there
    (report,) = simulate(shape, _cap(theta, power), config, log=lambda line: None)
    assert report.converged, report.termination
    poles = real_sh(lmax, np.array([0.0, np.pi]), np.array([0.0, 0.0]))["y"] @ report.coeffs
    radial = np.linalg.norm(grid.synthesize(report.coeffs), axis=-1) - r  # (nθ, nφ) µm
    # sign: the active pole (+z) moves in, by more than a thousandth of a micrometre
    active_pole, passive_pole = poles[0, 2] - r, -poles[1, 2] - r  # radial displacements
    assert active_pole < -1e-3
    assert active_pole < passive_pole  # the furrow is at the cap, not a uniform shrink
    assert radial[theta < 0.5].max() < 0  # the whole cap core is inside the old sphere
    # bounds (the relaxation is small: 58.05 from 58.08 Pa·µm³ here, a nearly inextensible
    # shell; the depth at the pole is 0.047 µm)
    assert 0 < report.energy["total"] < e_start
    assert radial.max() <= config.membrane_gap + config.membrane_tolerance
    assert report.volume_error <= 1e-9


# -- the Condon–Shortley border of .shp3 files --------------------------------------------
def _original_basis(lmax: int, theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """The original's real SH, computed independently: scipy's ``lpmv`` (which carries the
    Condon–Shortley phase (−1)^m) with the 4π normalisation, cos(Kφ) for K ≥ 0 and
    sin(|K|φ) for K < 0, flat index L² + L + K. Returns (N, (lmax+1)²)."""
    out = np.zeros((theta.size, (lmax + 1) ** 2))
    x = np.cos(theta)
    for deg in range(lmax + 1):
        for order in range(-deg, deg + 1):
            m = abs(order)
            norm = np.sqrt((2 - (m == 0)) * (2 * deg + 1) * factorial(deg - m) / factorial(deg + m))
            trig = np.cos(m * phi) if order >= 0 else np.sin(m * phi)
            out[:, deg * deg + deg + order] = norm * lpmv(m, deg, x) * trig
    return out


def _write_original(path, rows: np.ndarray) -> None:
    """A .shp3 file as the original writes it (3-digit exponents, tab separated)."""
    lmax = int(np.sqrt(len(rows))) - 1

    def number(v: float) -> str:
        return f"{v:.6e}".replace("e-0", "e-00").replace("e+0", "e+00")

    body = "\n".join("\t".join(number(v) for v in row) for row in rows)
    path.write_text(f"n_shapes = 1\nL_max = {lmax}\nn_components = 3\nx\ty\tz\n{body}\n")


def test_a_hand_written_degree_one_file_reads_to_the_ellipsoid_it_describes(tmp_path):
    """In the original's basis Y_11 = −√3 sinθ cosφ and Y_1,−1 = −√3 sinθ sinφ (the CS
    phase), Y_10 = √3 cosθ: the ellipsoid (a sinθ cosφ, b sinθ sinφ, c cosθ) is the file
    rows x: −a/√3 at L=1,K=1; y: −b/√3 at K=−1; z: c/√3 at K=0. Ours has no phase, so the
    same ellipsoid at the same (θ, φ) has +a/√3, +b/√3, +c/√3."""
    a, b, c = 3.0, 2.0, 1.5
    rows = np.zeros((4, 3))
    rows[3, 0], rows[1, 1], rows[2, 2] = -a / np.sqrt(3), -b / np.sqrt(3), c / np.sqrt(3)
    _write_original(tmp_path / "ellipsoid.shp3", rows)
    shape = read_shp3(tmp_path / "ellipsoid.shp3")
    expected = np.zeros((4, 3))
    expected[3, 0], expected[1, 1], expected[2, 2] = a / np.sqrt(3), b / np.sqrt(3), c / np.sqrt(3)
    np.testing.assert_allclose(shape.coeffs, expected, rtol=1e-6)  # 7 digits in the file
    # the point at (θ, φ) = (π/2, 0) is (a, 0, 0) in both programs
    point = real_sh(1, np.array([np.pi / 2]), np.array([0.0]))["y"] @ shape.coeffs
    np.testing.assert_allclose(point[0], [a, 0.0, 0.0], atol=1e-6)
    # and written back, the file holds the original's signs
    write_shp3(shape, tmp_path / "back.shp3", sidecar=False)
    back = np.loadtxt(tmp_path / "back.shp3", skiprows=4)
    np.testing.assert_allclose(back, rows, rtol=1e-6)


def test_read_shp3_keeps_every_point_where_the_original_put_it(tmp_path):
    """Random degree-4 coefficients in a file: our surface at (θ, φ) equals the original's
    surface at the same (θ, φ), evaluated with the independent CS basis above."""
    lmax = 4
    rng = np.random.default_rng(7)
    rows = rng.normal(size=((lmax + 1) ** 2, 3)) * 0.1
    rows[1:4] += _sphere(10.0, 1)[1:4] * np.array([[-1.0], [1.0], [-1.0]])  # stay sphere-like
    _write_original(tmp_path / "random.shp3", rows)
    written = np.loadtxt(tmp_path / "random.shp3", skiprows=4)  # the rounded file values
    shape = read_shp3(tmp_path / "random.shp3")
    theta = rng.uniform(0.05, np.pi - 0.05, 200)
    phi = rng.uniform(0.0, 2 * np.pi, 200)
    original = _original_basis(lmax, theta, phi) @ written
    ours = real_sh(lmax, theta, phi)["y"] @ shape.coeffs
    np.testing.assert_allclose(ours, original, atol=1e-12)
    assert np.abs(original).max() > 5.0  # a real surface, not zeros


def test_the_material_bending_modulus_is_the_one_used_above():
    assert Material().bending_modulus == pytest.approx(KB, rel=1e-14)
