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
import yaml

ROOT = Path(__file__).resolve().parents[1]
SNAKEFILE = ROOT / "Snakefile"
TEST_CONFIG = ROOT / "config" / "test.yaml"


def snakemake(workdir: Path, *args: str, configfiles=(TEST_CONFIG,), timeout=240):
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        *args,
        "--snakefile",
        str(SNAKEFILE),
        "--directory",
        str(workdir),
        "--cores",
        "2",
        "--configfile",
        *[str(c) for c in configfiles],
    ]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def job_counts(output: str) -> dict[str, int]:
    """The 'Job stats' table of a (dry) run as {rule: count}."""
    counts: dict[str, int] = {}
    block = output.split("Job stats:")[1] if "Job stats:" in output else ""
    for line in block.splitlines()[3:]:
        m = re.match(r"^(\S+)\s+(\d+)$", line.strip())
        if not m:
            break
        counts[m.group(1)] = int(m.group(2))
    counts.pop("total", None)
    return counts


def new_workdir(tmp: Path) -> Path:
    tmp.mkdir(parents=True, exist_ok=True)
    shutil.copytree(ROOT / "config", tmp / "config")
    return tmp


def overlay(tmp: Path, name: str, data: dict) -> Path:
    path = tmp / name
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    work = new_workdir(tmp_path_factory.mktemp("wf") / "run")
    res = snakemake(work)
    assert res.returncode == 0, res.stderr[-4000:]
    return work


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


def test_report_has_the_figures(run):
    res = snakemake(run, "--report", "results/report.html")
    assert res.returncode == 0, res.stderr[-3000:]
    html = (run / "results" / "report.html").read_text(errors="replace")
    assert len(html) > 100_000
    for name in ("displacement.png", "activity.png", "map_mean_curvature.png", "steps.csv"):
        assert name in html, name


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
        "all": 1,
    }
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
        [sys.executable, script, run / "results" / "synthetic" / "shape.shp3", "-o", out],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    assert out.read_text() == (run / "results" / "synthetic" / "measurements.csv").read_text()
    for name in ("reconstruct", "simulate", "export_mesh", "plot_shape", "synthetic_embryo"):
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
