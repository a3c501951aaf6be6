"""The Snakemake workflow end to end on config/test.yaml, per rule, and its failure modes.

Runs ``python -m snakemake`` with the repository's Snakefile in temporary
folders (``--directory``); the numbers are checked against independent
computations (the synthetic truth rebuilt here, volumes re-measured from the
written files, displacements recomputed from the step shapes).
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import report_browser
import yaml
from _workflow_helpers import (
    ROOT,
    TEST_CONFIG,
    job_counts,
    new_workdir,
    overlay,
    snakemake,
)


@pytest.fixture(scope="module")
def run(test_workflow_run):
    """The session's finished run of config/test.yaml (tests/conftest.py)."""
    return test_workflow_run


@pytest.fixture(scope="module")
def test_config():
    return yaml.safe_load(TEST_CONFIG.read_text())


# ------------------------------------------------------------------------------ end to end
def test_every_target_exists_with_log_and_benchmark(run):
    res = snakemake(run, "-n")
    assert res.returncode == 0 and "Nothing to be done" in res.stdout + res.stderr
    results = run / "results" / "synthetic"
    for rel in [
        "shape.shp3",
        "shape.shp3.json",
        "measurements.csv",
        "mesh/shape.vtk",
        "figures/map_mean_curvature.png",
        "figures/view3d_mean_curvature.png",
        "input/truth_measurements.csv",
    ]:
        assert (results / rel).stat().st_size > 0, rel
    for scenario in ("vf", "meso"):
        for rel in [
            "summary.json",
            "steps.csv",
            "simulation.yaml",
            "activity.shp3",
            "step00_gamma2/shape.shp3",
            "mesh/undeformed.vtk",
            "mesh/step00_gamma2.vtk",
            "figures/activity.png",
            "figures/displacement.png",
        ]:
            assert (results / scenario / rel).stat().st_size > 0, f"{scenario}/{rel}"
    for scenario in ("vf", "meso"):
        for rel in [
            "predict/fields.csv",
            "predict/indicators.json",
            "predict/flow.png",
            "predict/anisotropy.png",
            "observations/synthetic/tracks.csv",
            "observations/synthetic/tracks_trackmate.csv",
            "observations/synthetic/cells.csv",
            "observations/synthetic/truth.json",
            *(
                f"compare/synthetic/tracks/{name}"
                for name in (
                    "metrics.csv",
                    "points.csv",
                    "report.json",
                    "regions.png",
                    "flow.png",
                    "speed_histograms.png",
                    "rose.png",
                    "observed_interpolated.png",
                )
            ),
            "compare/synthetic/cells/metrics.csv",
            "compare/synthetic/cells/cells.csv",
            "compare/synthetic/cells/anisotropy.png",
        ]:
            assert (results / scenario / rel).stat().st_size > 0, f"{scenario}/{rel}"
        assert not list((results / scenario).rglob(".reference_mirrored*"))
    for rel in ["replicates.csv", "summary.csv", "summary.json", "symmetry.png"]:
        assert (results / "symmetry" / rel).stat().st_size > 0, f"symmetry/{rel}"
    logs = list((run / "results" / "logs" / "synthetic").glob("*.log"))
    benchmarks = list((run / "results" / "benchmarks" / "synthetic").glob("*.tsv"))
    assert len(logs) == len(benchmarks) >= 15


def test_reconstruction_matches_the_synthetic_truth(run, test_config):
    from spharm_mech.io.shp3 import read_shp3
    from spharm_mech.synthetic.embryo import synthetic_embryo

    syn = test_config["synthetic"]
    truth = synthetic_embryo(lmax=syn["lmax"], n_nuclei=syn["n_nuclei"], seed=0, noise=0.0)
    t = truth.shape.measure()
    shape = read_shp3(run / "results" / "synthetic" / "shape.shp3")
    m = shape.measure()
    assert m["lmax"] == test_config["reconstruct"]["lmax"]
    assert abs(m["area"] - t["area"]) / t["area"] < 0.01
    assert abs(m["volume"] - t["volume"]) / t["volume"] < 0.015
    assert abs(m["total_gaussian_curvature"] - 1.0) < 1e-3
    table = pd.read_csv(run / "results" / "synthetic" / "measurements.csv")
    assert table["area"].iloc[0] == pytest.approx(m["area"], rel=1e-9)
    truth_table = pd.read_csv(run / "results" / "synthetic" / "input" / "truth_measurements.csv")
    assert truth_table["area"].iloc[0] == pytest.approx(t["area"], rel=1e-9)
    # the gene pattern came through: sna is high ventrally (-z) after alignment
    grid = shape.grid()
    pos = grid.synthesize(shape.coeffs)
    sna = grid.synthesize(shape.fields["sna"])
    assert sna[pos[..., 2] < -0.8 * np.abs(pos[..., 2]).max()].mean() > 0.6


def test_simulations_conserve_volume_and_stay_inside(run):
    from spharm_mech.io.shp3 import read_shp3
    from spharm_mech.surface.align import symmetrize

    undeformed = read_shp3(run / "results" / "synthetic" / "shape.shp3")
    # mirror: true, so the simulation starts from the sagittal mirror projection
    v0 = symmetrize(undeformed).measure()["volume"]
    assert abs(v0 - undeformed.measure()["volume"]) / v0 < 1e-4
    for scenario, field in (("vf", "activity_vf"), ("meso", "activity_meso")):
        base = run / "results" / "synthetic" / scenario
        summary = json.loads((base / "summary.json").read_text())
        assert summary["status"] == "ok" and len(summary["steps"]) == 1
        assert field in read_shp3(base / "activity.shp3").fields
        step = read_shp3(base / "step00_gamma2" / "shape.shp3")
        v = step.measure()["volume"]
        assert abs(v - v0) / v0 < 1e-6  # re-measured independently of the stage's report
        table = pd.read_csv(base / "steps.csv")
        assert list(table["gamma"]) == [2.0]
        assert bool(table["converged"].iloc[0]) and not bool(table["self_intersecting"].iloc[0])
        assert table["max_membrane_penetration"].iloc[0] <= 0.01
        assert table["energy_total"].iloc[0] > 0
        config = yaml.safe_load((base / "simulation.yaml").read_text())
        assert config["membrane_level"] == 4 and config["gamma_steps"] == [2.0]


def test_step_mesh_carries_the_displacement(run):
    import meshio

    from spharm_mech.io.shp3 import read_shp3
    from spharm_mech.surface.align import symmetrize

    base = run / "results" / "synthetic" / "vf"
    mesh = meshio.read(base / "mesh" / "step00_gamma2.vtk")
    undeformed_mesh = meshio.read(base / "mesh" / "undeformed.vtk")
    assert "activity_vf" in undeformed_mesh.point_data
    d = mesh.point_data["displacement"]
    assert np.allclose(np.linalg.norm(d, axis=1), mesh.point_data["displacement_magnitude"])
    # recompute: deformed - undeformed at the vertices' parameter angles
    theta, phi = mesh.point_data["theta"], mesh.point_data["phi"]
    ref = symmetrize(read_shp3(base / "activity.shp3"))
    step = read_shp3(base / "step00_gamma2" / "shape.shp3")
    expected = step.positions(theta, phi) - ref.positions(theta, phi)
    assert np.allclose(d, expected, atol=1e-6)
    assert np.allclose(mesh.points, step.positions(theta, phi), atol=1e-6)
    assert np.abs(d).max() > 0.01  # the active band moved
    # the band moves most: mean displacement inside the active region exceeds outside
    act = undeformed_mesh.point_data["activity_vf"]
    mag = mesh.point_data["displacement_magnitude"]
    assert mag[act > 0.5].mean() > mag[act < 0.1].mean()


def test_predicted_fields_are_the_displacement_from_the_mirrored_start(run):
    from spharm_mech.io.shp3 import read_shp3
    from spharm_mech.surface.align import symmetrize

    for scenario in ("vf", "meso"):
        base = run / "results" / "synthetic" / scenario
        fields = pd.read_csv(base / "predict" / "fields.csv")
        assert len(fields) == 10 * 4**4 + 2  # analysis.level 4 icosphere
        # recompute: the simulation started from the mirror projection (mirror: true)
        ref = symmetrize(read_shp3(base / "activity.shp3"))
        step = read_shp3(base / "step00_gamma2" / "shape.shp3")
        theta, phi = fields["theta"].to_numpy(), fields["phi"].to_numpy()
        d = step.positions(theta, phi) - ref.positions(theta, phi)
        assert np.allclose(fields[["dx", "dy", "dz"]].to_numpy(), d, atol=1e-6)
        v = fields[["vx", "vy", "vz"]].to_numpy()
        assert np.allclose(np.linalg.norm(v, axis=1), fields["speed"])
        # velocity = tangential displacement / dt (analysis.dt = 10 min)
        n = fields[["nx", "ny", "nz"]].to_numpy()
        assert np.allclose(np.einsum("ij,ij->i", v, n), 0, atol=1e-6)
        assert np.all(np.linalg.norm(v, axis=1) <= np.linalg.norm(d, axis=1) / 10 + 1e-9)
        indicators = json.loads((base / "predict" / "indicators.json").read_text())
        assert indicators["reference_mirrored"] is True and indicators["dt"] == 10.0
        assert indicators["posterior_direction"] in ("dorsal", "ventral")
        assert np.isfinite(indicators["lateral_ventral_flow"])


def test_comparisons_with_synthetic_observations_from_another_run(run):
    results = run / "results" / "synthetic"
    regions = {"all", "lateral-anterior", "ventro-lateral", "posterior"}
    for scenario in ("vf", "meso"):
        base = results / scenario
        truth = json.loads((base / "observations" / "synthetic" / "truth.json").read_text())
        # generated from a different run than the one compared with (its last step)
        assert truth["source"] == "synthetic"
        other = "meso" if scenario == "vf" else "vf"
        assert truth["truth"] == f"results/synthetic/{other}/step00_gamma2/shape.shp3"
        assert truth["n_tracks"] == 150 and truth["n_cells"] == 300
        plain = pd.read_csv(base / "observations" / "synthetic" / "tracks.csv")
        assert plain["track_id"].nunique() == 150
        flow = pd.read_csv(base / "compare" / "synthetic" / "tracks" / "metrics.csv")
        assert set(flow["source"]) == {"synthetic"}
        assert set(flow["region"]) == regions
        overall = flow[flow["region"] == "all"].set_index("metric")
        for metric in ("mean_angular_deviation", "inner_product", "fve"):
            assert np.isfinite(overall.loc[metric, "value"]), metric
        assert 0 <= overall.loc["mean_angular_deviation", "value"] <= 180
        assert -1 <= overall.loc["inner_product", "value"] <= 1
        assert 100 <= overall.loc["inner_product", "n"] <= 150  # the TrackMate file's tracks
        lo, hi = overall.loc["inner_product", ["ci_low", "ci_high"]]
        assert lo <= overall.loc["inner_product", "value"] <= hi
        cells = pd.read_csv(base / "compare" / "synthetic" / "cells" / "metrics.csv")
        assert set(cells["source"]) == {"synthetic"}
        r = cells[(cells["region"] == "all") & (cells["metric"] == "pearson_r")]["value"]
        assert len(r) == 1 and -1 <= float(r.iloc[0]) <= 1
        assert len(pd.read_csv(base / "compare" / "synthetic" / "cells" / "cells.csv")) > 250


def test_user_tracks_and_cells_are_registered_like_the_points(run, tmp_path):
    """Samples-table tracks/cells in the microscope frame: the alignment that put the
    points in the canonical frame registers them; the metrics then equal those of the
    same observations given in the canonical frame."""
    work = tmp_path / "observed"
    shutil.copytree(run, work, symlinks=True)
    base = work / "results" / "synthetic" / "vf"
    alignment = json.loads((work / "results" / "synthetic" / "shape.shp3.json").read_text())
    rot = np.array(alignment["alignment"]["rotation"])
    trans = np.array(alignment["alignment"]["translation"])
    assert np.linalg.norm(trans) > 1  # a real registration is needed

    def to_raw(table, cols, shift=True):  # x_raw = R^T (x_canonical - t)
        xyz = table[list(cols)].to_numpy()
        table[list(cols)] = (xyz - (trans if shift else 0)) @ rot
        return table

    tracks = pd.read_csv(base / "observations" / "synthetic" / "tracks.csv")
    to_raw(tracks, ("x", "y", "z")).to_csv(work / "tracks_raw.csv", index=False)
    cells = pd.read_csv(base / "observations" / "synthetic" / "cells.csv")
    to_raw(cells, ("x", "y", "z"))
    for k in (1, 2, 3):
        to_raw(cells, (f"axis{k}_x", f"axis{k}_y", f"axis{k}_z"), shift=False)
    cells.to_csv(work / "cells_raw.csv", index=False)
    (work / "config" / "samples.tsv").write_text(
        "sample\tpoints\tgenes\tmesh\ttracks\tcells\n"
        "synthetic\tsynthetic\t\t\ttracks_raw.csv\tcells_raw.csv\n"
    )
    targets = [
        "results/synthetic/vf/compare/observed/tracks/metrics.csv",
        "results/synthetic/vf/compare/observed/cells/metrics.csv",
    ]
    res = snakemake(work, *targets, "--allowed-rules", "compare_tracks", "compare_cells")
    assert res.returncode == 0, res.stderr[-3000:]
    for kind in ("tracks", "cells"):
        got = pd.read_csv(base / "compare" / "observed" / kind / "metrics.csv")
        want = pd.read_csv(base / "compare" / "synthetic" / kind / "metrics.csv")
        assert got[["region", "metric", "n"]].equals(want[["region", "metric", "n"]]), kind
        assert np.allclose(got["value"], want["value"], rtol=1e-6, atol=1e-9, equal_nan=True)
        report = json.loads((base / "compare" / "observed" / kind / "report.json").read_text())
        assert report["source"] == "synthetic"  # the file's own label is kept


def test_symmetry_study_has_the_replicates_per_outline(run):
    base = run / "results" / "synthetic" / "symmetry"
    summary = pd.read_csv(base / "summary.csv")
    outlines = {"sphere", "1-coef", "2-coef", "3-coef", "4-coef", "full"}
    outlines |= {"posterior-mirrored", "anterior-mirrored"}
    assert set(summary["outline"]) == outlines and len(summary) == len(outlines)
    assert (summary["n_replicates"] == 2).all()  # symmetry.replicates of config/test.yaml
    replicates = pd.read_csv(base / "replicates.csv")
    assert replicates.groupby("outline").size().to_dict() == dict.fromkeys(outlines, 2)
    assert replicates["seed"].nunique() == len(replicates)  # each replicate its own seed
    ok = replicates[~replicates["failed"].astype(bool)]
    by_outline = summary.set_index("outline")
    n_ok = ok.groupby("outline").size().reindex(by_outline.index, fill_value=0)
    # every outline simulated (counts over no replicate would check nothing), and each
    # count lies in [0, replicates simulated]
    assert (n_ok >= 1).all() and (n_ok == by_outline["n_replicates"]).all()
    assert by_outline["posterior_dorsal"].between(0, n_ok).all()
    # the read-out is the sign of the posterior cap's mean v_z, replicate by replicate
    assert ((ok["posterior_direction"] == "dorsal") == (ok["posterior_vz"] > 0)).all()
    np.testing.assert_allclose(
        by_outline["mean_posterior_vz"],
        ok.groupby("outline")["posterior_vz"].mean().reindex(by_outline.index),
        rtol=1e-12,
    )
    counts = ok.groupby("outline")["posterior_direction"].apply(lambda s: (s == "dorsal").sum())
    assert counts.reindex(summary["outline"]).fillna(0).to_numpy().tolist() == (
        summary["posterior_dorsal"].tolist()
    )
    # the study used the first scenario's mechanics, exactly as its simulation did
    used = yaml.safe_load((base / "simulation.yaml").read_text())
    vf = run / "results" / "synthetic" / "vf" / "simulation.yaml"
    assert used == yaml.safe_load(vf.read_text())
    symmetric = summary.set_index("outline")["ap_symmetric_base"]
    assert symmetric["sphere"] and symmetric["posterior-mirrored"] and not symmetric["full"]


@pytest.fixture(scope="module")
def report(run):
    res = snakemake(run, "--report", "results/report.html")
    assert res.returncode == 0, res.stderr[-3000:]
    return run / "results" / "report.html"


def test_report_has_the_figures(report):
    html = report.read_text(errors="replace")
    assert len(html) > 100_000
    for name in (
        "displacement.png",
        "activity.png",
        "map_mean_curvature.png",
        "steps.csv",
        "anisotropy.png",
        "rose.png",
        "speed_histograms.png",
        "symmetry.png",
        "metrics.csv",
    ):
        assert name in html, name


def _rgb(png: Path) -> np.ndarray:
    import matplotlib.image as mpimg

    img = mpimg.imread(png)
    if img.shape[-1] == 4:  # over white, as the page shows it
        img = img[..., :3] * img[..., 3:] + (1.0 - img[..., 3:])
    return img[..., :3]


def _resampled(img: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Nearest-neighbour resampling to the size the page displays the figure at."""
    rows = ((np.arange(shape[0]) + 0.5) * img.shape[0] / shape[0]).astype(int)
    cols = ((np.arange(shape[1]) + 0.5) * img.shape[1] / shape[1]).astype(int)
    return img[rows][:, cols]


@pytest.mark.skipif(
    report_browser.CHROMIUM is None,
    reason="headless Chromium absent (Debian: apt-get install chromium); "
    "the report's rendering in a browser is not checked",
)
def test_report_renders_the_figures_in_chromium(run, report, tmp_path):
    """The report in real headless Chromium: Mechanics > vf > displacement clicked, the
    embedded PNG decoded and painted (screenshot compared with the file), every embedded
    PNG decodable at its real size, no JavaScript error."""
    shot = tmp_path / "report.png"
    figure = report_browser.screenshot_report(
        report, shot, "Mechanics", "vf", "displacement", profile=tmp_path / "profile"
    )
    assert figure["page_errors"] == []
    fig = run / "results" / "synthetic" / "vf" / "figures" / "displacement.png"
    expected = _rgb(fig)
    assert figure["filename"] == fig.name
    assert tuple(figure["natural"]) == (expected.shape[1], expected.shape[0])
    # every PNG result was embedded and the browser decodes it at the file's size
    decoded = {path: (w, h) for path, w, h in figure["decoded"]}
    pngs = sorted(p.relative_to(run).as_posix() for p in (run / "results").rglob("*.png"))
    assert set(decoded) <= set(pngs) and len(decoded) >= 15
    for path, (w, h) in decoded.items():
        assert _rgb(run / path).shape[:2] == (h, w), path
    # the screenshot: the page, not blank, and the figure painted where the <img> is
    page = _rgb(shot)
    assert page.shape == (900, 1600, 3)
    x, y, w, h = (int(round(v)) for v in figure["rect"])
    assert w > 0.5 * min(expected.shape[1], 1600 - x) and x + w <= 1600 and y + h <= 900
    shown = page[y : y + h, x : x + w]
    assert shown.std() > 0.1 and 0.05 < (shown.min(axis=-1) < 0.9).mean() < 0.9
    diff = np.abs(shown - _resampled(expected, shown.shape[:2])).mean()
    other = _rgb(run / "results" / "synthetic" / "meso" / "figures" / "displacement.png")
    assert diff < 0.015 and diff < 0.5 * np.abs(shown - _resampled(other, shown.shape[:2])).mean()
    # the rest of the page: the dark navigation bar with the results table beside it
    navbar = page[:, : max(x - 40, 100)]
    assert navbar.mean() < 0.6 and navbar.std() > 0.05


# ------------------------------------------------------------------------------ reruns
def test_a_parameter_change_reruns_exactly_its_dependents(run, tmp_path):
    export = overlay(tmp_path, "export.yaml", {"export": {"level": 2}})
    res = snakemake(run, "-n", configfiles=(TEST_CONFIG, export))
    assert res.returncode == 0, res.stderr[-3000:]
    assert job_counts(res.stdout) == {
        "export_shape": 1,
        "export_undeformed": 2,
        "export_step": 2,
        "all": 1,
    }
    one = overlay(tmp_path, "vf.yaml", {"scenarios": {"vf": {"stiffness_ratio": 10.0}}})
    res = snakemake(run, "-n", configfiles=(TEST_CONFIG, one))
    assert job_counts(res.stdout) == {
        "simulate_vf": 1,
        "steps_table": 1,
        "plot_scenario": 1,
        "export_undeformed": 1,
        "export_step": 1,
        "viewer": 1,
        "predict": 1,
        # vf's observations: its start changed; meso's: generated from vf's last step
        "synthetic_observations": 2,
        "compare_tracks": 2,
        "compare_cells": 2,
        "symmetry_study": 1,  # it uses vf's mechanics (the first scenario)
        "all": 1,
    }
    sym = overlay(tmp_path, "sym.yaml", {"symmetry": {"replicates": 3}})
    res = snakemake(run, "-n", configfiles=(TEST_CONFIG, sym))
    assert job_counts(res.stdout) == {"symmetry_study": 1, "all": 1}
    t1 = overlay(tmp_path, "t1.yaml", {"compare": {"t1": 5.0}})
    res = snakemake(run, "-n", configfiles=(TEST_CONFIG, t1))
    assert job_counts(res.stdout) == {"compare_tracks": 2, "all": 1}
    fit = overlay(tmp_path, "fit.yaml", {"reconstruct": {"smoothing": 1e-7}})
    res = snakemake(run, "-n", configfiles=(TEST_CONFIG, fit))
    counts = job_counts(res.stdout)
    assert "synthetic_embryo" not in counts and "measure_truth" not in counts
    assert counts["reconstruct_shape"] == 1 and counts["simulate_vf"] == 1


# ------------------------------------------------------------------------------ per rule
@pytest.mark.parametrize(
    "target, rule, prepared",
    [
        ("results/synthetic/measurements.csv", "measure_shape", ["results/synthetic/shape.shp3"]),
        (
            "results/synthetic/vf/steps.csv",
            "steps_table",
            ["results/synthetic/vf/summary.json"],
        ),
        (
            "results/synthetic/vf/mesh/step00_gamma2.vtk",
            "export_step",
            ["results/synthetic/vf/step00_gamma2/shape.shp3", "results/synthetic/vf/activity.shp3"],
        ),
        (
            "results/synthetic/vf/predict/fields.csv",
            "predict",
            ["results/synthetic/vf/step00_gamma2/shape.shp3", "results/synthetic/vf/activity.shp3"],
        ),
    ],
)
def test_single_rule_on_prepared_inputs(run, tmp_path, target, rule, prepared):
    work = new_workdir(tmp_path / "one")
    for rel in prepared:
        (work / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(run / rel, work / rel)
    res = snakemake(work, target, "--allowed-rules", rule)
    assert res.returncode == 0, res.stderr[-3000:]
    assert job_counts(res.stdout + res.stderr) in ({rule: 1}, {})
    assert (work / target).read_bytes() == (run / target).read_bytes() or target.endswith(".vtk")
    if target.endswith(".vtk"):
        import meshio

        a, b = meshio.read(work / target), meshio.read(run / target)
        assert np.allclose(a.points, b.points)
    assert (work / "results" / "logs" / "synthetic").is_dir()


def test_scripts_run_by_hand(run, tmp_path):
    script = ROOT / "workflow" / "scripts" / "measure.py"
    res = subprocess.run([sys.executable, script, "--help"], capture_output=True, text=True)
    assert res.returncode == 0 and "measures" in res.stdout
    out = tmp_path / "m.csv"
    res = subprocess.run(
        [sys.executable, script, run / "results" / "synthetic" / "shape.shp3", "--csv", out],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    assert out.read_text() == (run / "results" / "synthetic" / "measurements.csv").read_text()
    for name in (
        "reconstruct",
        "simulate",
        "export_mesh",
        "plot_shape",
        "synthetic_embryo",
        "predict",
        "synthetic_observations",
        "compare_tracks",
        "compare_cells",
        "symmetry_study",
    ):
        res = subprocess.run(
            [sys.executable, ROOT / "workflow" / "scripts" / f"{name}.py", "--help"],
            capture_output=True,
            text=True,
        )
        assert res.returncode == 0 and "usage" in res.stdout, name


# ------------------------------------------------------------------------------ failures
def test_a_failing_stage_leaves_no_partial_output(run, tmp_path):
    work = tmp_path / "fail"
    shutil.copytree(run, work, symlinks=True)
    bad = overlay(
        tmp_path,
        "bad.yaml",
        {
            "scenarios": {"vf": {"events": [{"name": "vf", "kind": "dorsal_band"}]}},
            "simulation": {"solver": {"max_evaluations": 20}},
        },
    )
    res = snakemake(work, "results/synthetic/vf/summary.json", configfiles=(TEST_CONFIG, bad))
    assert res.returncode != 0
    vf = work / "results" / "synthetic" / "vf"
    assert not (vf / "summary.json").exists()
    assert not (vf / "activity.shp3").exists()
    assert not list(vf.glob("step*/shape*.shp3"))  # neither shape.shp3 nor shape_VIOLATED
    log = (work / "results" / "logs" / "synthetic" / "simulate_vf.log").read_text()
    assert "did not converge" in log
    # the shape it started from is untouched and a later run knows vf is not done
    assert (work / "results" / "synthetic" / "shape.shp3").exists()
    res = snakemake(work, "-n", configfiles=(TEST_CONFIG, bad))
    assert job_counts(res.stdout).get("simulate_vf") == 1


def _dry_run_error(tmp_path, data: dict | None = None, samples: str | None = None) -> str:
    import tempfile

    work = new_workdir(Path(tempfile.mkdtemp(dir=tmp_path)))
    files = [TEST_CONFIG]
    if data is not None:
        files.append(overlay(work, "overlay.yaml", data))
    if samples is not None:
        (work / "config" / "samples.tsv").write_text(samples)
    res = snakemake(work, "-n", configfiles=files, timeout=60)
    assert res.returncode != 0, res.stdout[-2000:]
    return res.stdout + res.stderr


@pytest.mark.parametrize(
    "data, expected",
    [
        (
            {"reconstruct": {"lmax": "eight"}},
            r"(?s)'eight' is not of type 'integer'.*\['reconstruct'\]\['lmax'\]",
        ),
        ({"simulation": {"material": {"poisson_ratio": 0.7}}}, r"poisson_ratio"),
        ({"export": {"level": 0}}, r"0 is less than the minimum of 1"),
        ({"simulaton": {"mirror": False}}, r"'simulaton' was unexpected"),
        ({"scenarios": {"vf": {"events": [{"name": "vf", "knd": "mesoderm"}]}}}, r"'knd'"),
        ({"simulation": {"gamma_steps": []}}, r"gamma_steps|should be non-empty"),
    ],
)
def test_invalid_config_fails_at_dry_run_naming_the_key(tmp_path, data, expected):
    message = _dry_run_error(tmp_path, data)
    assert re.search(expected, message), message[-3000:]


def test_missing_gene_of_an_event_fails_at_dry_run(tmp_path):
    data = {"scenarios": {"meso": {"events": [{"name": "m", "genes": {"sna": 1, "foo": 2}}]}}}
    message = _dry_run_error(tmp_path, data)
    assert re.search(r"scenarios\.meso\.events\[0\].*gene 'foo' not found in sample", message)


def test_missing_sample_file_fails_at_dry_run(tmp_path):
    rows = "sample\tpoints\tgenes\tmesh\ttracks\tcells\nemb1\tdata/nuclei.csv\t\t\t\t\n"
    message = _dry_run_error(tmp_path, samples=rows)
    assert "points file data/nuclei.csv not found" in message
    message = _dry_run_error(tmp_path, {"samples": "config/nope.tsv"})
    assert "samples: file config/nope.tsv not found" in message


def test_bad_samples_table_fails_at_dry_run(tmp_path):
    message = _dry_run_error(tmp_path, samples="sample\tpoints\nbad name!\tsynthetic\n")
    assert "bad name!" in message and "does not match" in message
    message = _dry_run_error(tmp_path, samples="sample\tpointz\nemb\tsynthetic\n")
    assert "unknown columns ['pointz']" in message
