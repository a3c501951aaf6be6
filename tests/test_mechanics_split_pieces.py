"""The pieces of the mechanics driver (docs/architecture.md, "Layers": ``mechanics/``).

``minimise`` is joined from the objective, the optimiser set-up and the finishing step;
``simulate.py`` re-exports the step fields, checks and quadrature check it was split into,
and :class:`MechanicsProblem` is built by the same :func:`solver_inputs` as a simulation.
"""

from __future__ import annotations

import dataclasses
import importlib

import numpy as np
import pytest

from spharm_mech.mechanics import finishing, objective, settings
from spharm_mech.mechanics import simulate as simulate_module
from spharm_mech.mechanics import solve as solve_module
from spharm_mech.mechanics.energy import ShellEnergy
from spharm_mech.mechanics.material import Material
from spharm_mech.mechanics.problem import MechanicsProblem, build_problem
from spharm_mech.mechanics.step_fields import StepFields, solver_inputs, step_energy
from spharm_mech.mechanics.unknowns import FreeCoefficients
from spharm_mech.synthetic.embryo import egg_outline, synthetic_embryo


@pytest.mark.parametrize("module", [simulate_module, solve_module])
def test_the_driver_modules_still_offer_every_name_they_had(module):
    """Each re-exported name is its defining module's object (one definition, two paths)."""
    assert module.__all__
    for name in module.__all__:
        value = getattr(module, name)
        if isinstance(value, type) or callable(value):
            home = importlib.import_module(value.__module__)
            assert home.__name__.startswith("spharm_mech.mechanics."), name
            assert getattr(home, name) is value, name


def test_a_problem_is_the_step_fields_a_simulation_solves_with():
    shape = synthetic_embryo(lmax=6, n_nuclei=300).shape
    theta, _ = shape.grid().mesh()
    activity = (theta > 2.5).astype(float)
    config = settings.SimulationConfig(gamma_steps=(2.0, 20.0))
    problem = build_problem(shape, activity, config)
    assert isinstance(problem, StepFields) and isinstance(problem, MechanicsProblem)
    inputs = solver_inputs(shape, activity, config)
    for f in dataclasses.fields(StepFields):
        np.testing.assert_array_equal(getattr(problem, f.name), getattr(inputs.fields, f.name))
    assert problem.target_volume == inputs.target_volume
    np.testing.assert_array_equal(problem.reference.coeffs, inputs.reference.coeffs)
    # the energy of a step is the one simulate builds
    target = problem.bending_target_at(20.0)
    built = step_energy(
        inputs.fields,
        inputs.reference.coeffs,
        config.material,
        inputs.grid,
        target,
        mirror=config.mirror,
    )
    coeffs = inputs.reference.coeffs * 1.01
    assert problem.energy(1)(coeffs, gradient=False).total == built(coeffs, gradient=False).total


def test_the_objective_counts_every_evaluation_and_keeps_the_best_feasible_one():
    egg = egg_outline(4)
    energy = ShellEnergy(egg, Material())
    free = FreeCoefficients(egg)
    target = energy(egg, gradient=False).volume
    f = objective.PenalisedObjective(
        energy,
        free,
        target,
        contact=None,
        by_scaling=True,
        settings=settings.SolverSettings(progress_interval=0),
        label="",
        log=lambda line: None,
        show_membrane=False,
    )
    x0 = free.free(egg)
    rng = np.random.default_rng(1)
    bumped = x0 + 0.5 * rng.normal(size=x0.shape)
    grad = np.empty(free.size)
    high = f(bumped, grad)
    low = f(x0, np.empty(0))
    assert f.evals == 2 and f.f_trace == [high, low]
    assert low < high and f.best == low  # both are at the target volume by scaling
    np.testing.assert_array_equal(f.best_x, x0)
    assert np.linalg.norm(grad) > 0
    f.reset_best()
    assert f.best == np.inf and f.best_x is None and f.f_trace == [] and f.evals == 2
    # at the rest shape the gradient (one more evaluation) vanishes
    assert f.gradient_norm(x0) < 1e-6 and f.evals == 3


def test_penalty_growth_is_clipped():
    assert finishing.penalty_growth(1.0, 0.0) == finishing.PENALTY_GROWTH
    assert finishing.penalty_growth(np.inf, 1.0) == finishing.PENALTY_GROWTH
    assert finishing.penalty_growth(100.0, 1.0) == 200.0
    assert finishing.penalty_growth(1e9, 1.0) == finishing.PENALTY_GROWTH_MAX
