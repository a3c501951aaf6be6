"""The simulate stage end to end on a small synthetic embryo, and config validation."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from spharm_mech.errors import InputError
from spharm_mech.io.shp3 import read_shp3, write_shp3
from spharm_mech.mechanics.config import load_simulation_config, simulation_from_dict
from spharm_mech.mechanics.energy import volume
from spharm_mech.mechanics.simulate import SimulationConfig, mirror_grid_values
from spharm_mech.surface.shape import SHShape
from spharm_mech.synthetic.embryo import synthetic_embryo


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sim")
    shape = write_shp3(synthetic_embryo(lmax=8, n_nuclei=600).shape, tmp / "embryo.shp3")
    config = tmp / "sim.yaml"
    config.write_text(
        "gamma_steps: [2.0, 6.0]\nmembrane_level: 4\nintersection_level: 4\n"
        "events:\n  - {name: vf, kind: dorsal_band}\n"
    )
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "spharm_mech.cli",
            "simulate",
            str(shape),
            "--config",
            str(config),
            "-o",
            str(tmp / "out"),
        ],
        capture_output=True,
        text=True,
    )
    return tmp, out


def test_simulate_writes_checked_steps(small_run):
    tmp, out = small_run
    assert out.returncode == 0, out.stderr
    assert "gamma=2:" in out.stderr  # progress and per-step report on the terminal
    summary = json.loads((tmp / "out" / "summary.json").read_text())
    assert summary["status"] == "ok" and len(summary["steps"]) == 2
    undeformed = read_shp3(tmp / "embryo.shp3")
    v0 = undeformed.measure()["volume"]
    energies = []
    for step in summary["steps"]:
        assert step["volume_error"] <= 1e-6
        assert step["max_membrane_penetration"] <= 0.01
        assert step["self_intersecting"] is False and step["converged"]
        shape = read_shp3(tmp / "out" / step["folder"] / "shape.shp3")
        grid = shape.grid()
        v = volume(shape.coeffs, grid, shape.geometry().orientation, gradient=False)[0]
        assert abs(v - v0) / v0 <= 1e-6  # independent re-measurement of the written file
        energies.append(step["energy"]["total"])
    assert energies[1] > energies[0] > 0  # more preferred curvature, more frustration
    assert "activity_vf" in read_shp3(tmp / "out" / "activity.shp3").fields


def test_config_validation_names_the_key(tmp_path):
    with pytest.raises(InputError, match="unknown keys \\['gama_steps'\\]"):
        simulation_from_dict({"gama_steps": [2]})
    with pytest.raises(InputError, match="material: unknown keys"):
        simulation_from_dict({"material": {"E": 1}})
    with pytest.raises(InputError, match="curvature_mode"):
        simulation_from_dict({"curvature_mode": "magic"})
    bad = tmp_path / "bad.yaml"
    bad.write_text("gamma_steps: [2\n")
    with pytest.raises(InputError, match="invalid YAML"):
        load_simulation_config(bad)
    config, events = load_simulation_config(None)
    assert isinstance(config, SimulationConfig) and events[0].kind == "dorsal_band"


def test_mirror_grid_values_is_sagittal_average():
    shape = SHShape(np.zeros((4, 3)))
    grid = shape.grid()
    theta, phi = grid.mesh()
    values = np.sin(phi) + np.cos(2 * phi) * np.cos(theta)
    np.testing.assert_allclose(
        mirror_grid_values(values), np.cos(2 * phi) * np.cos(theta), atol=1e-12
    )


@pytest.mark.parametrize("steps", ['[2, "x"]', '"12"', "5"])
def test_bad_gamma_steps_name_the_file_and_key(tmp_path, steps):
    path = tmp_path / "sim.yaml"
    path.write_text(f"gamma_steps: {steps}\n")
    with pytest.raises(InputError, match=r"sim\.yaml: gamma_steps must be a list of numbers"):
        load_simulation_config(path)
