"""Per-event γ and λ (Fig. 2d: ventral + cephalic furrow, each with its own parameters)."""

from __future__ import annotations

import numpy as np
import pytest

from spharm_mech.activity import ActivityEvent
from spharm_mech.errors import InputError
from spharm_mech.mechanics.energy import ShellEnergy
from spharm_mech.mechanics.simulate import (
    SimulationConfig,
    combine_events,
    simulate,
)
from spharm_mech.mechanics.solve import SolverSettings
from spharm_mech.surface.shape import SHShape
from spharm_mech.synthetic.embryo import egg_outline

GAMMAS = (2.0, 6.0)


@pytest.fixture(scope="module")
def egg_caps():
    """A small egg with two disjoint caps: ventral (−z) and anterior (−x)."""
    shape = SHShape(egg_outline(6))
    pos = shape.grid().synthesize(shape.coeffs)
    x, z = pos[..., 0], pos[..., 2]
    ventral = (z < -0.7 * np.abs(z).max()).astype(float)
    anterior = (x < -0.75 * np.abs(x).max()).astype(float)
    assert ventral.sum() > 0 and anterior.sum() > 0 and not np.any(ventral * anterior)
    return shape, np.stack([ventral, anterior])


def _config(**changes):
    return SimulationConfig(
        gamma_steps=GAMMAS,
        mirror=False,
        membrane_level=3,
        intersection_level=3,
        solver=SolverSettings(progress_interval=0),
        **changes,
    )


def _run(shape, layers, events, **changes):
    return simulate(shape, layers, _config(**changes), log=lambda line: None, events=events)


def test_combine_events_weights_overlaps_and_shares():
    a = np.array([[1.0, 1.0, 0.0, 0.5]])
    b = np.array([[0.0, 1.0, 1.0, 0.25]])
    layers, share_e, lam_e = np.stack([a, b]), np.array([1.0, 0.5]), np.array([20.0, 10.0])
    activity, share, lam1 = combine_events(layers, share_e, lam_e)
    # overlap (node 1) saturates at 1 with equal weights; node 3 is a plain sum
    np.testing.assert_allclose(activity, [[1.0, 1.0, 1.0, 0.75]])
    np.testing.assert_allclose(share, [[1.0, 0.75, 0.5, (0.5 + 0.125) / 0.75]])
    np.testing.assert_allclose(lam1, [[19.0, 14.0, 9.0, 0.5 * 19 + 0.25 * 9]])


def test_single_event_without_parameters_is_the_one_map_model(egg_caps):
    """Same numbers whether the map comes as a plain 2-D array, as one event with no γ/λ of
    its own, or as an event whose γ is the last step's and λ the config's."""
    shape, layers = egg_caps
    plain = simulate(shape, layers[0], _config(), log=lambda line: None)
    none = _run(shape, layers[:1], [ActivityEvent("v")])
    same = _run(shape, layers[:1], [ActivityEvent("v", gamma=GAMMAS[-1], stiffness_ratio=20.0)])
    for a, b, c in zip(plain, none, same, strict=True):
        assert a.energy == b.energy == c.energy
        np.testing.assert_array_equal(a.coeffs, b.coeffs)
        np.testing.assert_array_equal(a.coeffs, c.coeffs)


def test_per_event_gamma_and_lambda_change_the_result_as_written(egg_caps):
    """Two events, the second with γ = 3 at the last step (half of 6) and λ = 5: the result
    differs from both events at the step's γ, and its reported energy is that of the
    model written out by hand (C0 = (1−a)H0 + γ C_ref (a_v + ½ a_a), k_b (1 + 19 a_v + 4 a_a))."""
    shape, layers = egg_caps
    ventral, anterior = layers
    both = [ActivityEvent("v"), ActivityEvent("a")]
    common = _run(shape, layers, both)
    own_events = [ActivityEvent("v"), ActivityEvent("a", gamma=3.0, stiffness_ratio=5.0)]
    own = _run(shape, layers, own_events)
    assert not np.allclose(common[-1].coeffs, own[-1].coeffs, atol=1e-3)
    assert own[-1].energy["total"] != pytest.approx(common[-1].energy["total"], rel=1e-3)

    probe = ShellEnergy(shape.coeffs, _config().material)
    h0, w = probe.reference.mean_curvature, probe.reference.area_weights
    union = ventral + anterior
    c_ref = -float(np.sum(w * union * h0) / np.sum(w * union))
    for gamma, report in zip(GAMMAS, own, strict=True):
        c0 = (1 - union) * h0 + gamma * c_ref * (ventral + 0.5 * anterior)
        by_hand = ShellEnergy(
            shape.coeffs,
            _config().material,
            preferred_curvature=c0,
            bending_scale=1 + 19 * ventral + 4 * anterior,
            grid=probe.grid,
        )(report.coeffs, gradient=False)
        assert report.energy["total"] == pytest.approx(by_hand.total, rel=1e-10)
    # an event's λ alone (same γ) also changes the shape
    stiff = _run(shape, layers, [ActivityEvent("v"), ActivityEvent("a", stiffness_ratio=2.0)])
    assert not np.allclose(common[-1].coeffs, stiff[-1].coeffs, atol=1e-3)


def test_event_parameters_are_validated():
    with pytest.raises(InputError, match="gamma must be > 0"):
        ActivityEvent("x", gamma=0.0)
    with pytest.raises(InputError, match="stiffness_ratio must be > 0"):
        ActivityEvent("x", stiffness_ratio=-1.0)
    with pytest.raises(ValueError, match="2 activity maps but 1 events"):
        simulate(
            SHShape(egg_outline(4)),
            np.zeros((2, *SHShape(egg_outline(4)).grid().mesh()[0].shape)),
            _config(),
            events=[ActivityEvent("x")],
            log=lambda line: None,
        )


@pytest.mark.slow  # two simulations through the stage: 47 s on the loaded 2-core machine
def test_two_furrow_config_runs_through_the_simulate_stage(tmp_path):
    """Fig. 2d's config (ventral band + cephalic furrow from Dfd with γ 10, λ 10) read from
    YAML by the stage: both maps stored, the events' parameters recorded, and the result
    differs from the same maps at the step's γ and the config's λ."""
    import json

    import yaml

    from spharm_mech.io.shp3 import read_shp3, write_shp3
    from spharm_mech.stages.simulate import simulate_shape
    from spharm_mech.synthetic.embryo import synthetic_embryo

    shape = write_shp3(synthetic_embryo(lmax=6, n_nuclei=600).shape, tmp_path / "e.shp3")
    cf = {"name": "cf", "kind": "expression", "genes": {"Dfd": 1.0}, "repressor": None}
    base = {
        "gamma_steps": [4.0],
        "membrane_level": 3,
        "intersection_level": 3,
        "solver": {"progress_interval": 0},
    }
    runs = {}
    for name, extra in (("own", {"gamma": 2.0, "stiffness_ratio": 10.0}), ("common", {})):
        config = tmp_path / f"{name}.yaml"
        events = [{"name": "vf", "kind": "dorsal_band"}, {**cf, **extra}]
        config.write_text(yaml.safe_dump({**base, "events": events}))
        summary = simulate_shape(shape, tmp_path / name, config_path=config, log=lambda s: None)
        assert summary["status"] == "ok", summary["error"]
        runs[name] = summary
    assert runs["own"]["events"][1]["gamma"] == 2.0
    assert runs["own"]["events"][1]["stiffness_ratio"] == 10.0
    assert {"activity_vf", "activity_cf"} <= set(read_shp3(tmp_path / "own/activity.shp3").fields)
    own = read_shp3(tmp_path / "own" / runs["own"]["steps"][0]["folder"] / "shape.shp3")
    common = read_shp3(tmp_path / "common" / runs["common"]["steps"][0]["folder"] / "shape.shp3")
    assert not np.allclose(own.coeffs, common.coeffs, atol=1e-3)
    step = json.loads((tmp_path / "own" / "summary.json").read_text())["steps"][0]
    assert step["converged"]
