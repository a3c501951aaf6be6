"""The activity edge rule (mechanics.step_fields, "Activity edge") against closed forms.

A node of a thresholded map carries the covered fraction a of its cell. The mixture rule
reads it as passive tissue (1 − a) and active tissue (a) side by side, so the bending
energy of an undeformed sphere is k_b/4 · λ (H0 − C0_a)² times the *active area*, whatever
the grid; the linear rule (C0 interpolated) gives a² instead of a at the edge and so
underestimates it by an amount that shrinks only like the edge's share of the nodes.
"""

from __future__ import annotations

import numpy as np
import pytest

from spharm_mech.activity.thresholds import edge_widths, indicator
from spharm_mech.conventions import coefficient_index
from spharm_mech.errors import InputError
from spharm_mech.mechanics.config import simulation_from_dict
from spharm_mech.mechanics.problem import build_problem
from spharm_mech.mechanics.simulate import SimulationConfig
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.shape import SHShape

KB = 100.0 * 0.5**3 / (12 * (1 - 0.45**2))  # k_b of the paper's material (Eq. 4), Pa·µm³
R = 40.0


def _sphere(lmax: int) -> SHShape:
    coeffs = np.zeros(((lmax + 1) ** 2, 3))
    coeffs[coefficient_index(1, 1), 0] = R / np.sqrt(3)
    coeffs[coefficient_index(1, -1), 1] = R / np.sqrt(3)
    coeffs[coefficient_index(1, 0), 2] = R / np.sqrt(3)
    return SHShape(coeffs)


@pytest.mark.parametrize("mode", ["paper", "additive"])
def test_mixture_energy_of_a_covered_fraction_cap_is_the_closed_form(mode):
    """a = ((1 + cos θ)/2)^n read as covered fraction: E = k_b/4 λ (H0 − C0_a)² ∮ a dA,
    ∮ a dΩ = 4π/(n + 1); H0 − C0_a = (1 + γ)/R (paper: C0_a = γ C_ref = −γ/R) or γ/R
    (additive: C0_a = H0 + γ C_ref). Exact on the Gauss grid (a polynomial in cos θ)."""
    power, gamma, ratio = 3, 20.0, 20.0
    shape = _sphere(8)
    theta, _ = shape.grid().mesh()
    a = ((1.0 + np.cos(theta)) / 2.0) ** power
    config = SimulationConfig(
        gamma_steps=(gamma,), curvature_mode=mode, stiffness_ratio=ratio, mirror=False
    )
    problem = build_problem(shape, a, config)
    assert problem.activity_edge == "mixture" and problem.c_ref == pytest.approx(-1 / R)
    jump = (1.0 + gamma) / R if mode == "paper" else gamma / R
    expected = np.pi * KB * ratio * (jump * R) ** 2 / (power + 1)
    energy = problem.energy(0)(shape.coeffs, gradient=False)
    assert energy.strain == pytest.approx(0.0, abs=1e-9)
    assert energy.total == pytest.approx(expected, rel=1e-10)
    # the linear rule on the same map gives the level reading instead (a² (1 + (λ−1) a))
    linear = build_problem(
        shape, a, SimulationConfig(**{**vars(config), "activity_edge": "linear"})
    )
    level = np.pi * KB * (jump * R) ** 2 * (1 / (2 * power + 1) + (ratio - 1) / (3 * power + 1))
    assert linear.energy(0)(shape.coeffs, gradient=False).total == pytest.approx(level, rel=1e-10)


def test_mixture_of_equal_stiffness_keeps_the_linear_c0_and_adds_the_variance():
    """λ = 1: C̄0 is the linear C0 and t = a (1 − a) (C0_a − H0)², the variance."""
    shape = _sphere(6)
    theta, _ = shape.grid().mesh()
    a = np.clip(1.5 - theta, 0.0, 1.0)
    config = SimulationConfig(gamma_steps=(2.0,), stiffness_ratio=1.0, mirror=False)
    problem = build_problem(shape, a, config)
    c0, spread = problem.bending_target_at(2.0)
    c0_active = 2.0 * (-1.0 / R)
    np.testing.assert_allclose(c0, (1 - a) / R + a * c0_active, rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(spread, a * (1 - a) * (c0_active - 1 / R) ** 2, atol=1e-15)
    assert np.all(spread[a == 1.0] <= 1e-18) and np.all(spread[a == 0.0] == 0.0)


def _sharp_cap_energy(lmax: int, oversampling: float, rule: str) -> float:
    """Bending energy of the undeformed sphere with a cap θ < θc (cell-fraction edge)."""
    shape = _sphere(lmax)
    grid = SHGrid(lmax, oversampling=oversampling)
    theta, _ = grid.mesh()
    signal = np.cos(theta)
    a = indicator(signal, np.cos(1.0), edge_widths(signal, grid))
    config = SimulationConfig(
        gamma_steps=(2.0,),
        stiffness_ratio=20.0,
        mirror=False,
        reference_curvature=-1 / R,
        oversampling=oversampling,
        activity_edge=rule,
    )
    return build_problem(shape, a, config).energy(0)(shape.coeffs, gradient=False).total


def test_a_sharp_cap_converges_to_the_closed_form_under_the_mixture_not_the_linear_rule():
    """Cap θ < 1 rad, C0 = 2 C_ref = −2/R inside, λ = 20:
    E = k_b/4 · 20 (3/R)² · 2πR² (1 − cos 1)."""
    exact = 0.25 * KB * 20.0 * (3.0 / R) ** 2 * 2 * np.pi * R**2 * (1 - np.cos(1.0))
    for oversampling in (3.0, 4.5, 6.0):
        mixture = _sharp_cap_energy(12, oversampling, "mixture")
        linear = _sharp_cap_energy(12, oversampling, "linear")
        # the mixture is as good as the covered area (second order in the grid) ...
        assert abs(mixture / exact - 1) < 1e-3, (oversampling, mixture / exact)
        # ... the linear rule misses part of every edge node's energy
        assert linear < mixture and abs(linear / exact - 1) > 5 * abs(mixture / exact - 1)


def test_the_mixture_refuses_a_gradient_event_with_a_one_line_error():
    events = [{"name": "grad", "kind": "gradient"}]
    with pytest.raises(InputError, match="run.yaml: .*'grad' is a gradient.*activity_edge: linear"):
        simulation_from_dict({"events": events}, where="run.yaml")
    config, _ = simulation_from_dict({"events": events, "activity_edge": "linear"})
    assert config.activity_edge == "linear"
    with pytest.raises(InputError, match="activity_edge must be 'mixture' or 'linear'"):
        simulation_from_dict({"activity_edge": "smooth"})
