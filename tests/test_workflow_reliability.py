"""Reliability of the workflow on config/test.yaml: an interrupted run resumes to the same
results, and two runs from scratch agree.

What "the same" means here (``assert_same_results``): every file under ``results/``
except ``logs/``, ``benchmarks/`` and the report is compared, and the two trees must
hold the same files. ``.shp3``, ``.vtk``, ``.html`` (viewer), ``.yaml`` and ``.csv``
without timing columns are compared **byte for byte**; figures (``.png``) by their
pixels, exactly; JSON files (summaries, sidecars) and CSV tables with a timing column
(``steps.csv``: ``wall_time``) exactly (floats bit-equal) after dropping every key or
column whose name contains ``time`` or ``timing`` (wall-clock timings, the only non-deterministic
content).
"""

from __future__ import annotations

import json
import subprocess
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from _workflow_helpers import finished_run, interrupted, new_workdir, snakemake, snakemake_command

SKIP_DIRS = ("logs", "benchmarks")


def _result_files(workdir: Path) -> dict[str, Path]:
    root = workdir / "results"
    out = {}
    for path in sorted(root.rglob("*")):
        rel = path.relative_to(root).as_posix()
        if path.is_file() and rel.split("/")[0] not in SKIP_DIRS and rel != "report.html":
            out[rel] = path
    return out


def _timing(name: str) -> bool:
    return "time" in name.lower() or "timing" in name.lower()


def _untimed(value):
    """JSON content without wall-clock timings (keys containing 'time' or 'timing')."""
    if isinstance(value, dict):
        return {k: _untimed(v) for k, v in value.items() if not _timing(k)}
    if isinstance(value, list):
        return [_untimed(v) for v in value]
    return value


def assert_same_results(a: Path, b: Path) -> dict[str, int]:
    """Compare the results of two runs (see the module docstring); counts per method."""
    import matplotlib.image as mpimg

    fa, fb = _result_files(a), _result_files(b)
    assert sorted(fa) == sorted(fb), set(fa) ^ set(fb)
    counts = {"bytes": 0, "pixels": 0, "untimed": 0}
    for rel, pa in fa.items():
        pb = fb[rel]
        if rel.endswith(".json"):
            ja, jb = json.loads(pa.read_text()), json.loads(pb.read_text())
            assert _untimed(ja) == _untimed(jb), rel
            counts["untimed"] += 1
        elif rel.endswith(".csv") and "time" in pa.open().readline():
            ta, tb = pd.read_csv(pa), pd.read_csv(pb)
            keep = [c for c in ta.columns if not _timing(c)]
            pd.testing.assert_frame_equal(ta[keep], tb[keep], check_exact=True, obj=rel)
            counts["untimed"] += 1
        elif rel.endswith(".png"):
            assert np.array_equal(mpimg.imread(pa), mpimg.imread(pb)), rel
            counts["pixels"] += 1
        else:
            assert pa.read_bytes() == pb.read_bytes(), rel
            counts["bytes"] += 1
    return counts


@pytest.fixture(scope="module")
def reference_run(test_workflow_run):
    """The session's finished run of config/test.yaml, the one tests/test_workflow.py reads
    (it only adds results/report.html, which the comparison leaves out)."""
    return test_workflow_run


def test_two_runs_from_scratch_give_identical_results(reference_run, tmp_path):
    work = finished_run(new_workdir(tmp_path / "again"))
    counts = assert_same_results(reference_run, work)
    # the numeric outputs are all there: shapes, meshes, tables, viewers, summaries
    names = set(_result_files(work))
    for rel in (
        "synthetic/shape.shp3",
        "synthetic/vf/step00_gamma2/shape.shp3",
        "synthetic/meso/mesh/step00_gamma2.vtk",
        "synthetic/vf/steps.csv",
        "synthetic/vf/summary.json",
        "synthetic/vf/viewer.html",
    ):
        assert rel in names, rel
    assert counts["bytes"] >= 15 and counts["untimed"] >= 8 and counts["pixels"] >= 4


def _wait_for_simulate(work: Path, proc: subprocess.Popen, timeout: float = 150.0) -> str:
    """Poll until a simulate job is solving in its shadow folder; return its scenario.

    ``reference.shp3`` is the last file the stage writes before the solver starts (then it
    builds the membrane and optimises for seconds), and ``summary.json`` the last of the
    job: between the two the job is certainly mid-run, with no guessed sleep.
    """
    shadow = work / ".snakemake" / "shadow"
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if proc.poll() is not None:
            pytest.fail(f"snakemake ended (rc {proc.returncode}) before simulate started")
        solving = list(shadow.glob("*/results/*/*/reference.shp3")) if shadow.is_dir() else []
        if solving:
            assert not (solving[0].parent / "summary.json").exists(), "simulate already done"
            return solving[0].parent.name
        time.sleep(0.05)  # polling interval, not a wait for an event
    pytest.fail("no simulate job started")


def test_interrupted_simulate_resumes_to_identical_results(reference_run, tmp_path):
    work = new_workdir(tmp_path / "interrupted")
    proc, scenario = interrupted(
        snakemake_command(work),
        tmp_path / "interrupted.log",
        lambda proc: _wait_for_simulate(work, proc),
    )
    text = (tmp_path / "interrupted.log").read_text()
    assert proc.returncode != 0, text[-3000:]
    assert f"Error in rule simulate_{scenario}" in text and "SIGTERM" in text, text[-3000:]
    # the interrupted scenario left nothing under results/ that looks complete
    base = work / "results" / "synthetic" / scenario
    assert not (base / "summary.json").exists()
    assert not list(base.glob("step*/shape.shp3"))
    # resume: the interrupted job (and what is left) runs again, to the same results
    res = snakemake(work, "--rerun-incomplete")
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-4000:]
    assert f"simulate_{scenario}" in res.stdout + res.stderr
    assert_same_results(reference_run, work)
    res = snakemake(work, "-n")
    assert res.returncode == 0 and "Nothing to be done" in res.stdout + res.stderr
