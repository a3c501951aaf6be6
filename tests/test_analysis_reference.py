"""A mirrored simulation deforms the mirror projection of its shape: the analysis must too.

One real (small, one-step) run of the simulate stage on a mirror-asymmetric outline;
predictions and comparisons from the unprojected outline (the run's input, e.g. what a
user hands the analysis) must equal those from the projected one, whether the step's
sidecar says so or not. The run's own ``activity.shp3`` is that projection already (its
maps are built on the shell the solver deforms).
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pandas as pd
import pytest

from spharm_mech.analysis.reference import (
    ReferenceWarning,
    is_mirror_symmetric,
    simulation_reference,
)
from spharm_mech.analysis.synthetic import synthetic_cells, synthetic_tracks
from spharm_mech.io.shp3 import read_shp3, write_shp3
from spharm_mech.sh.basis import degree_order
from spharm_mech.stages.analysis import compare_cells, compare_tracks, predict_fields
from spharm_mech.stages.simulate import simulate_shape
from spharm_mech.surface.align import mirror_mask, symmetrize
from spharm_mech.synthetic.embryo import synthetic_embryo


@pytest.fixture(scope="module")
def mirrored_run(tmp_path_factory):
    """(the run's unprojected input, its projection, step shape.shp3) of a mirror: true
    run (~1 s)."""
    tmp = tmp_path_factory.mktemp("mirror")
    shape = synthetic_embryo(lmax=6, n_nuclei=400).shape
    degree, _ = degree_order(shape.lmax)
    odd = ~mirror_mask(shape.lmax) & ((degree >= 2) & (degree <= 3))[:, None]
    noise = np.random.default_rng(0).standard_normal(shape.coeffs.shape)
    write_shp3(shape.copy(coeffs=shape.coeffs + 1.5 * noise * odd), tmp / "embryo.shp3")
    (tmp / "sim.yaml").write_text(
        "gamma_steps: [2.0]\nmirror: true\nmembrane_level: 3\nintersection_level: 3\n"
        "events:\n  - {name: vf, kind: dorsal_band}\n"
    )
    summary = simulate_shape(
        tmp / "embryo.shp3", tmp / "out", config_path=tmp / "sim.yaml", log=lambda line: None
    )
    assert summary["mirror"] is True
    step = next((tmp / "out" / summary["steps"][0]["folder"]).glob("shape*.shp3"))
    # the run built its maps on the projection of its input and wrote it as activity.shp3
    written = read_shp3(tmp / "out" / "activity.shp3")
    outline = read_shp3(tmp / "embryo.shp3").coeffs
    np.testing.assert_array_equal(written.coeffs, symmetrize(written.copy(coeffs=outline)).coeffs)
    # the input outline with the run's maps: an unprojected reference (plots need the maps)
    unprojected = write_shp3(written.copy(coeffs=outline), tmp / "unprojected.shp3")
    sym = write_shp3(symmetrize(read_shp3(unprojected)), tmp / "unprojected_symmetrised.shp3")
    return unprojected, sym, step


def test_the_step_records_mirror_and_is_symmetric_unlike_its_reference(mirrored_run):
    activity, _, step = mirrored_run
    deformed = read_shp3(step)
    assert deformed.metadata["simulation"] == {"mirror": True}
    assert is_mirror_symmetric(deformed) and not is_mirror_symmetric(read_shp3(activity))


def _without_mirror_record(step, tmp_path):
    """A copy of the step as written before the simulate stage recorded the mirror flag."""
    shape = read_shp3(step)
    shape.metadata.pop("simulation")
    return write_shp3(shape, tmp_path / "old_step.shp3")


def test_predict_from_unsymmetrised_reference_equals_symmetrised(mirrored_run, tmp_path):
    activity, sym, step = mirrored_run
    predict_fields(sym, step, tmp_path / "sym", level=3)
    expected = pd.read_csv(tmp_path / "sym" / "fields.csv")
    ind_sym = json.loads((tmp_path / "sym" / "indicators.json").read_text())
    old = _without_mirror_record(step, tmp_path)
    for name, deformed, source in (("sidecar", step, "sidecar"), ("old", old, "inferred")):
        predict_fields(activity, deformed, tmp_path / name, level=3)
        got = pd.read_csv(tmp_path / name / "fields.csv")
        pd.testing.assert_frame_equal(got, expected, check_exact=False, atol=1e-9, rtol=0)
        ind = json.loads((tmp_path / name / "indicators.json").read_text())
        assert ind["reference"] == str(activity) and ind["reference_mirrored"] is True
        assert ind["mirror_source"] == source
        for key in ("posterior_vz", "lateral_ventral_flow", "ventral_ap_elongation"):
            assert ind[key] == pytest.approx(ind_sym[key], abs=1e-12)
    # the bug this guards against: displacements from the unprojected shape differ
    with pytest.warns(ReferenceWarning, match="sidecar says"):
        predict_fields(activity, step, tmp_path / "wrong", level=3, mirror=False)
    wrong = pd.read_csv(tmp_path / "wrong" / "fields.csv")
    assert np.abs(wrong["dy"] - expected["dy"]).max() > 0.5  # µm: the mirror-odd part


def test_comparisons_from_unsymmetrised_reference_equal_symmetrised(mirrored_run, tmp_path):
    activity, sym, step = mirrored_run
    ref, deformed = read_shp3(sym), read_shp3(step)
    tracks = synthetic_tracks(ref, deformed, 400, noise=0.2, seed=1)
    tracks.to_csv(tmp_path / "tracks.csv", index=False)
    synthetic_cells(ref, deformed, 300, seed=2).to_csv(tmp_path / "cells.csv", index=False)
    identity = tmp_path / "identity.json"
    identity.write_text(json.dumps({"rotation": np.eye(3).tolist(), "translation": [0, 0, 0]}))
    tables = {}
    for name, reference in (("sym", sym), ("activity", activity)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # synthetic-data warnings, the same for both
            tables[name] = (
                compare_tracks(
                    reference,
                    step,
                    tmp_path / "tracks.csv",
                    tmp_path / name / "tracks",
                    t0=0.0,
                    t1=10.0,
                    transform_path=identity,
                    n_boot=20,
                    figures=False,
                ),
                compare_cells(
                    reference,
                    step,
                    tmp_path / "cells.csv",
                    tmp_path / name / "cells",
                    transform_path=identity,
                    n_boot=20,
                ),
            )
    for got, expected in zip(tables["activity"], tables["sym"], strict=True):
        pd.testing.assert_frame_equal(got, expected, check_exact=False, atol=1e-9, rtol=0)
    report = json.loads((tmp_path / "activity" / "tracks" / "report.json").read_text())
    assert report["reference_mirrored"] is True and report["reference"] == str(activity)


def test_simulation_reference_without_any_mirror_evidence_keeps_the_reference(mirrored_run):
    activity, _, _ = mirrored_run
    reference = read_shp3(activity)
    unmirrored = reference.copy(coeffs=reference.coeffs * 1.01)  # asymmetric like its start
    same, info = simulation_reference(reference, unmirrored)
    assert same is reference and info == {
        "reference_mirrored": False,
        "mirror": False,
        "mirror_source": "inferred",
    }


@pytest.mark.parametrize("script", ["export_mesh", "viewer", "plot_scenario"])
def test_workflow_scripts_show_the_displacement_from_the_same_reference(
    mirrored_run, tmp_path, script
):
    """The mesh export, viewer and scenario figure decide the reference like predict does."""
    import subprocess
    import sys
    from pathlib import Path

    activity, sym, step = mirrored_run
    path = Path(__file__).resolve().parents[1] / "workflow" / "scripts" / f"{script}.py"

    def run(reference, *flags):
        out = tmp_path / f"{Path(reference).stem}{''.join(flags)}"
        out.mkdir()
        if script == "export_mesh":
            args = [step, "-o", out / "m.vtk", "--level", "3", "--reference", reference]
        elif script == "viewer":
            args = [reference, step, "-o", out / "v.html", "--level", "2"]
        else:
            args = [reference, step, "--level", "2", "-o", out]
        res = subprocess.run([sys.executable, path, *args, *flags], capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
        return {p.name: p.read_bytes() for p in out.iterdir() if p.name != "activity.png"}

    expected = run(sym)
    assert run(activity) == expected  # from the step's sidecar: mirror: true
    assert run(activity, "--mirror") == expected
    assert run(activity, "--no-mirror") != expected
