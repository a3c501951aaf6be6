"""A simulation run folder holds what the solver used: every step's energy rebuilt from it.

The rebuild below uses only the run folder (the input shape and config are deleted first)
and only public building blocks (SHGrid, Material, ShellEnergy), not
spharm_mech.mechanics.problem, so it checks the files, not the code that wrote them.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from spharm_mech import cli
from spharm_mech.io.shp3 import read_shp3, write_shp3
from spharm_mech.mechanics.energy import ShellEnergy, volume
from spharm_mech.mechanics.material import Material
from spharm_mech.sh.transform import SHGrid
from spharm_mech.stages import simulate as stage
from spharm_mech.surface.align import mirror_mask, symmetrize
from spharm_mech.synthetic.embryo import synthetic_embryo

CONFIG = (
    "gamma_steps: [2.0, 6.0]\nmembrane_level: 4\nintersection_level: 4\n"
    "events:\n  - {name: vf, kind: dorsal_band}\n"
)


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    """A two-step CLI run on a small synthetic embryo, moved away from its inputs."""
    tmp = tmp_path_factory.mktemp("repro")
    shape = synthetic_embryo(lmax=8, n_nuclei=600).shape
    # break the mirror symmetry a little, so the mirror projection is not a no-op
    shape.coeffs[~mirror_mask(shape.lmax)[:, :3]] += 0.3
    write_shp3(shape, tmp / "embryo.shp3")
    (tmp / "sim.yaml").write_text(CONFIG)
    args = ["simulate", str(tmp / "embryo.shp3"), "--config", str(tmp / "sim.yaml")]
    assert cli.main([*args, "-o", str(tmp / "out")]) == 0
    moved = tmp_path_factory.mktemp("elsewhere") / "run"
    shutil.move(tmp / "out", moved)
    shutil.rmtree(tmp)  # no access to the original inputs from here on
    return moved


def _energy_from_folder(run, step_index: int, step_shape) -> float:
    reference = read_shp3(run / "reference.shp3")
    with np.load(run / "solver_grid.npz", allow_pickle=False) as npz:
        d = {k: npz[k] for k in npz.files}
    grid = SHGrid(int(d["lmax"]), int(d["n_theta"]), int(d["n_phi"]))
    # the file's grid is the Gauss–Legendre grid it says it is
    np.testing.assert_allclose(d["theta"], grid.theta, rtol=0, atol=1e-14)
    np.testing.assert_allclose(d["weights"], grid.weights, rtol=0, atol=1e-14)
    np.testing.assert_allclose(d["phi"], 2 * np.pi * np.arange(grid.n_phi) / grid.n_phi)
    assert d["preferred_curvature"].shape == (d["gammas"].size, grid.n_theta, grid.n_phi)
    material = Material(float(d["young_modulus"]), float(d["poisson_ratio"]), float(d["thickness"]))
    energy = ShellEnergy(
        reference.coeffs,
        material,
        preferred_curvature=d["preferred_curvature"][step_index],
        bending_scale=d["bending_scale"],
        stretch_scale=d["stretch_scale"],
        # the activity edge's C0 spread t (bending density k/4 ((H - C0)^2 + t), see keys)
        curvature_spread=d["curvature_spread"][step_index],
        grid=grid,
    )
    return energy(step_shape.coeffs, gradient=False).total


def test_every_step_energy_rebuilt_from_the_run_folder(run_folder):
    summary = json.loads((run_folder / "summary.json").read_text())
    assert summary["status"] == "ok" and len(summary["steps"]) == 2
    for i, step in enumerate(summary["steps"]):
        shape = read_shp3(run_folder / step["folder"] / "shape.shp3")
        rebuilt = _energy_from_folder(run_folder, i, shape)
        reported = step["energy"]["total"]
        assert abs(rebuilt - reported) <= 1e-9 * abs(reported), (i, rebuilt, reported)


def test_reference_is_the_mirror_projection_and_keeps_the_volume(run_folder):
    activity = read_shp3(run_folder / "activity.shp3")
    reference = read_shp3(run_folder / "reference.shp3")
    mask = mirror_mask(reference.lmax)[:, :3]
    # the input was asymmetric (the fixture adds 0.3 µm to every odd coefficient); the
    # maps were built on its projection, which the steps deform: odd part zero, both equal
    assert np.abs(reference.coeffs[~mask]).max() == 0.0
    np.testing.assert_array_equal(reference.coeffs, activity.coeffs)
    assert np.abs(reference.coeffs[mask]).max() > 100.0
    assert reference.metadata["simulation"] == {"mirror": True, "role": "reference"}
    with np.load(run_folder / "solver_grid.npz") as npz:
        target, mirror = float(npz["target_volume"]), bool(npz["mirror"])
        act = npz["activity"]
    assert mirror
    grid = reference.grid()
    v_ref = volume(reference.coeffs, grid, reference.geometry().orientation, gradient=False)[0]
    assert abs(v_ref - target) <= 1e-12 * target
    # the solver's activity is mirror-symmetric on the grid and within [0, 1]
    n_phi = act.shape[1]
    np.testing.assert_allclose(act, act[:, (-np.arange(n_phi)) % n_phi], atol=1e-15)
    assert act.min() >= 0.0 and act.max() <= 1.0
    assert "viewing" in activity.metadata["activity_fields"]


def test_failed_cli_run_leaves_no_partial_folder(tmp_path, monkeypatch):
    shape = write_shp3(synthetic_embryo(lmax=6, n_nuclei=300).shape, tmp_path / "e.shp3")
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text('{"status": "ok", "from": "earlier run"}\n')

    def crash(*args, on_step=None, **kwargs):
        raise RuntimeError("solver crashed mid-run")

    monkeypatch.setattr(stage, "simulate", crash)
    with pytest.raises(RuntimeError, match="mid-run"):
        cli.main(["simulate", str(shape), "-o", str(out)])
    # the earlier result is untouched, and no temporary folder is left beside it
    assert json.loads((out / "summary.json").read_text())["from"] == "earlier run"
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["e.shp3", "e.shp3.json", "run"]
    # a bad input: one-line error, exit 2, and no output folder at all
    fresh = tmp_path / "fresh"
    bad = tmp_path / "bad.yaml"
    bad.write_text("events:\n  - {name: x, kind: expression, genes: {nosuchgene: 1}}\n")
    assert cli.main(["simulate", str(shape), "--config", str(bad), "-o", str(fresh)]) == 2
    assert not fresh.exists()
    assert not any(p.name.startswith(".fresh") for p in tmp_path.iterdir())
    # a folder with other work in it is never replaced (replacing deletes the old folder)
    config = out / "sim.yaml"
    config.write_text("gamma_steps: [2]\n")
    assert cli.main(["simulate", str(shape), "--config", str(config), "-o", str(out)]) == 2
    assert sorted(p.name for p in out.iterdir()) == ["sim.yaml", "summary.json"]


def test_load_problem_rebuilds_the_same_energies_and_refuses_a_foreign_grid(run_folder, tmp_path):
    from spharm_mech.errors import InputError
    from spharm_mech.mechanics.problem import load_problem

    problem = load_problem(run_folder / "reference.shp3", run_folder / "solver_grid.npz")
    summary = json.loads((run_folder / "summary.json").read_text())
    for i, step in enumerate(summary["steps"]):
        shape = read_shp3(run_folder / step["folder"] / "shape.shp3")
        total = problem.energy(i)(shape.coeffs, gradient=False).total
        assert total == pytest.approx(step["energy"]["total"], rel=1e-12)
    with np.load(run_folder / "solver_grid.npz") as npz:
        data = dict(npz)
    data["theta"] = data["theta"] + 1e-6  # another quadrature than the one it claims
    np.savez(tmp_path / "bad.npz", **data)
    with pytest.raises(InputError, match="theta differs"):
        load_problem(run_folder / "reference.shp3", tmp_path / "bad.npz")
    del data["activity"]
    np.savez(tmp_path / "missing.npz", **data)
    with pytest.raises(InputError, match="missing keys \\['activity'\\]"):
        load_problem(run_folder / "reference.shp3", tmp_path / "missing.npz")


def test_c0_at_any_gamma_is_the_paper_formula():
    """A bisection step's γ is not in the config: C0 = (1 − a) H0 + a γ C_ref there too."""
    from spharm_mech.mechanics.problem import build_problem
    from spharm_mech.mechanics.simulate import SimulationConfig

    shape = synthetic_embryo(lmax=6, n_nuclei=300).shape
    grid = shape.grid()
    theta, _ = grid.mesh()
    activity = (theta > 2.5).astype(float)  # a ventral cap
    problem = build_problem(shape, activity, SimulationConfig(gamma_steps=(2.0, 20.0)))
    geometry = symmetrize(shape).geometry(grid)  # mirror: true by default
    h0, weights, a = geometry.mean_curvature, geometry.area_weights, problem.activity
    c_ref = -np.sum(weights * a * h0) / np.sum(weights * a)
    np.testing.assert_allclose(problem.c_ref, c_ref, rtol=1e-12)
    c0 = problem.for_steps([2.0, 11.0]).preferred_curvatures
    np.testing.assert_allclose(c0[1], (1 - a) * h0 + a * 11.0 * c_ref, rtol=1e-9, atol=1e-14)
    np.testing.assert_array_equal(c0[0], problem.preferred_curvatures[0])
