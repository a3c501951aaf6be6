"""Parameter sweeps: point expansion (spharm_mech.sweep_config) and a tiny 2 x 2 sweep through
the workflow (config/test.yaml + config/sweep_test.yaml): the table's schema, each point's
row reproduced by a separate run of its script, only changed points rerun, resume after kill.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import time

import pandas as pd
import pytest
import yaml
from _workflow_helpers import (
    ROOT,
    TEST_CONFIG,
    finished_run,
    interrupted,
    new_workdir,
    overlay,
    snakemake,
    snakemake_command,
)

from spharm_mech import sweep_config as swc
from spharm_mech.stages.sweep import PARAMETER_COLUMNS, RESULT_COLUMNS

SWEEP_CONFIG = ROOT / "config" / "sweep_test.yaml"
CONFIGS = (TEST_CONFIG, SWEEP_CONFIG)
TABLE = "results/synthetic/sweep/tiny/table.csv"
BASE = {
    "material": {"thickness": 0.5, "young_modulus": 100.0},
    "stiffness_ratio": 20.0,
    "legacy_stiffness": False,
    "gamma_steps": [2.0, 20.0],
    "events": [{"name": "vf", "kind": "dorsal_band", "band_cells": 8}],
}


# ------------------------------------------------------------------------ point expansion
def test_points_are_the_product_times_the_bundles_with_stable_ids():
    spec = {
        "axes": {"material.thickness": [0.5, 2.0], "events.vf.band_cells": [4, 8, 16]},
        "points": [{"legacy_stiffness": False}, {"legacy_stiffness": True}],
    }
    points = swc.sweep_points(BASE, spec, "s")
    assert len(points) == 2 * 2 * 3
    first = points[0]["simulation"]
    assert first["material"] == {"thickness": 0.5, "young_modulus": 100.0}
    assert first["events"][0]["band_cells"] == 4 and first["legacy_stiffness"] is False
    assert points[-1]["simulation"]["legacy_stiffness"] is True
    assert points[-1]["simulation"]["material"]["thickness"] == 2.0
    assert BASE["events"][0]["band_cells"] == 8  # the base is not modified
    # an id depends on the point's values only: adding an axis value keeps the others
    more = {**spec, "axes": {**spec["axes"], "events.vf.band_cells": [4, 8, 12, 16]}}
    ids, more_ids = {p["id"] for p in points}, {p["id"] for p in swc.sweep_points(BASE, more)}
    assert ids < more_ids and len(more_ids - ids) == 4
    assert len(ids) == len(points)


def test_whole_event_lists_and_gamma_paths_are_axes():
    meso = [{"name": "meso", "kind": "mesoderm", "target_fraction": 0.16}]
    spec = {"axes": {"events": [BASE["events"], meso], "gamma_steps": [[2, 20, 100]]}}
    points = swc.sweep_points(BASE, spec)
    assert [p["simulation"]["events"][0]["name"] for p in points] == ["vf", "meso"]
    assert points[1]["simulation"]["gamma_steps"] == [2, 20, 100]
    assert swc.value_label("events", meso) == "meso"
    assert swc.value_label("gamma_steps", [2.0, 20.0]) == "2-20"


def test_event_keys_are_those_of_activity_event():
    from dataclasses import fields

    from spharm_mech.activity import ActivityEvent

    assert set(swc.EVENT_KEYS) == {f.name for f in fields(ActivityEvent)}


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({"axes": {"thicknes": [1]}}, "no simulation key 'thicknes'"),
        ({"axes": {"material.h": [1]}}, "no simulation key 'material.h'"),
        ({"axes": {"material": [1]}}, "is a section"),
        ({"axes": {"events.cf.gamma": [1]}}, "no event 'cf'"),
        ({"axes": {"events.vf.colour": [1]}}, "not an event key"),
        ({"axes": {"stiffness_ratio": []}}, "non-empty list"),
        ({"axes": {"stiffness_ratio": [5, 5]}}, "given twice"),
        ({"axes": {"stiffness_ratio": [5]}, "points": [{"stiffness_ratio": 1}]}, "also axes"),
        ({}, "give axes and/or points"),
    ],
)
def test_bad_sweeps_name_the_sweep_and_key(spec, message):
    with pytest.raises(swc.SweepConfigError, match=message) as err:
        swc.sweep_points(BASE, spec, "mine")
    assert str(err.value).startswith("sweep.mine")


# ------------------------------------------------------------------------ the tiny sweep
@pytest.fixture(scope="module")
def sweep_run(tmp_path_factory):
    return finished_run(
        new_workdir(tmp_path_factory.mktemp("sweep") / "run"), TABLE, configfiles=CONFIGS
    )


def test_table_schema_and_numbers(sweep_run):
    table = pd.read_csv(sweep_run / TABLE)
    spec = yaml.safe_load(SWEEP_CONFIG.read_text())["sweep"]["tiny"]
    assert len(table) == 4  # 2 x 2 points, one gamma step each (config/test.yaml)
    expected = ["sample", "sweep", "point", "events.vf.band_cells"]
    assert list(table.columns[:4]) == expected
    assert set(PARAMETER_COLUMNS) | set(RESULT_COLUMNS) <= set(table.columns)
    # the point's own wall and CPU time (the job's whole run, not Snakemake's sampled one)
    assert (table["point_wall_time"] > 0).all() and (table["point_cpu_time"] > 0).all()
    assert table["point"].is_unique and table["point"].str.fullmatch(r"p[0-9a-f]{10}").all()
    assert sorted(table["stiffness_ratio"]) == sorted(spec["axes"]["stiffness_ratio"] * 2)
    assert sorted(table["band_cells"]) == sorted(spec["axes"]["events.vf.band_cells"] * 2)
    assert (table["reading"] == "corrected").all() and (table["gamma"] == 2.0).all()
    # the band's mean width is band_cells x the 5.3 um cell spacing (activity maps' definition)
    width = table["band_cells"] * 5.3
    assert ((table["active_width_um"] - width).abs() < 0.05 * width).all()
    # checks as the simulate stage defines them, re-read from each point's own summary
    for _, row in table.iterrows():
        run = sweep_run / f"results/synthetic/sweep/tiny/points/{row['point']}/run"
        step = json.loads((run / "summary.json").read_text())["steps"][0]
        assert row["energy_total"] == pytest.approx(step["energy"]["total"], rel=1e-9)
        assert row["energy_strain"] + row["energy_bending"] == pytest.approx(row["energy_total"])
        assert bool(row["converged"]) and row["volume_error"] <= 1e-6 and row["status"] == "ok"
        sim = yaml.safe_load((run / "simulation.yaml").read_text())
        assert sim["stiffness_ratio"] == row["stiffness_ratio"]
        assert sim["events"][0]["band_cells"] == row["band_cells"]
        assert (run / "step00_gamma2" / "shape.shp3").is_file()
    assert not table["furrow"].any()  # L = 8, gamma 2: sub-micron deformation
    assert (table["furrow_depth"] < 10).all()
    verdict = (sweep_run / "results/synthetic/sweep/tiny/verdict.txt").read_text()
    assert verdict.startswith("corrected: 0 of 4 points form a furrow")
    for name in ("heatmap.png", "depth_vs_width.png"):
        assert (sweep_run / "results/synthetic/sweep/tiny" / name).stat().st_size > 5000


def _untimed(frame: pd.DataFrame) -> pd.DataFrame:
    return frame[[c for c in frame.columns if "time" not in c]]


def test_a_point_rerun_by_hand_gives_the_same_row(sweep_run, tmp_path):
    table = pd.read_csv(sweep_run / TABLE)
    row = table.iloc[-1]
    run = sweep_run / f"results/synthetic/sweep/tiny/points/{row['point']}/run"
    labels = json.loads((run / "point.json").read_text())["labels"]
    out = tmp_path / "table.csv"
    # by hand the script is ``spharm-mech sweep-point``: the recorded config and labels
    res = subprocess.run(
        [
            sys.executable,
            str(ROOT / "workflow" / "scripts" / "sweep_point.py"),
            str(sweep_run / "results/synthetic/shape.shp3"),
            "--config",
            str(run / "simulation.yaml"),
            "-o",
            str(out),
            "--run",
            str(tmp_path / "run"),
            *(f"--label={key}={value}" for key, value in labels.items()),
        ],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    again = pd.read_csv(out)
    first = pd.read_csv(run.parent / "table.csv")  # the workflow's table of this point
    pd.testing.assert_frame_equal(_untimed(again), _untimed(first), check_exact=True)
    # and the gathered table holds that row unchanged
    gathered = table.iloc[[-1]].reset_index(drop=True)[first.columns]
    # same values exactly; a column that is 0 in every row of one point's CSV reads as
    # int64 there and as float64 in the gathered table when another point has 2e-16
    pd.testing.assert_frame_equal(
        _untimed(gathered), _untimed(first), check_exact=True, check_dtype=False
    )


def test_a_changed_axis_value_reruns_only_its_points(sweep_run, tmp_path):
    changed = overlay(
        tmp_path, "changed.yaml", {"sweep": {"tiny": {"axes": {"events.vf.band_cells": [6, 12]}}}}
    )
    res = snakemake(sweep_run, "-n", TABLE, configfiles=(*CONFIGS, changed))
    assert res.returncode == 0, res.stderr[-3000:]
    text = res.stdout + res.stderr
    assert "sweep_point              2" in text or "sweep_point 2" in " ".join(text.split())


def test_a_bad_sweep_key_fails_at_dry_run(tmp_path):
    bad = overlay(tmp_path, "bad.yaml", {"sweep": {"tiny": {"axes": {"stiffnes_ratio": [1]}}}})
    res = snakemake(new_workdir(tmp_path / "w"), "-n", configfiles=(*CONFIGS, bad))
    assert res.returncode != 0
    text = res.stdout + res.stderr
    assert "sweep.tiny: stiffnes_ratio: no simulation key 'stiffnes_ratio'" in text


def test_a_killed_sweep_resumes_and_keeps_finished_points(sweep_run, tmp_path):
    """Two points removed from a finished sweep; the rerun is killed inside the first one;
    the resumed run redoes only those two, to the same table."""
    work = tmp_path / "resume"
    shutil.copytree(sweep_run, work, symlinks=True)
    points = work / "results/synthetic/sweep/tiny/points"
    table = pd.read_csv(work / TABLE)
    removed = list(table["point"].iloc[:2])
    for pid in removed:
        shutil.rmtree(points / pid)
    (work / TABLE).unlink()
    kept = {pid: (points / pid / "table.csv").stat().st_mtime_ns for pid in table["point"][2:]}

    def point_started(proc) -> None:
        # reference.shp3 is written just before the solver starts (seconds of work follow):
        # the point is certainly mid-run then, with no guessed sleep
        t0 = time.monotonic()
        while not any((points / pid / "run" / "reference.shp3").exists() for pid in removed):
            assert proc.poll() is None, "snakemake ended before a point started"
            assert time.monotonic() - t0 < 120, "no sweep point started"
            time.sleep(0.05)  # polling interval

    cmd = snakemake_command(work, TABLE, configfiles=CONFIGS)
    proc, _ = interrupted(cmd, tmp_path / "killed.log", point_started)
    assert proc.returncode != 0
    assert not any((points / pid / "table.csv").exists() for pid in removed)
    res = snakemake(work, TABLE, "--rerun-incomplete", configfiles=CONFIGS)
    assert res.returncode == 0, res.stderr[-3000:]
    assert " ".join((res.stdout + res.stderr).split()).count("rule sweep_point:") <= 2
    for pid, mtime in kept.items():
        assert (points / pid / "table.csv").stat().st_mtime_ns == mtime, pid
    pd.testing.assert_frame_equal(
        _untimed(pd.read_csv(work / TABLE)), _untimed(table), check_exact=True
    )


def _sweep_points_of(work, configfiles, targets, data_dir) -> dict[str, set[str]]:
    """{sweep: point ids} of the sweep_point jobs a dry run of ``targets`` plans."""
    res = snakemake(
        work, "-n", *targets, "--config", f"data_dir={data_dir}", configfiles=configfiles
    )
    assert res.returncode == 0, res.stderr[-3000:]
    points: dict[str, set[str]] = {}
    for sweep, point in re.findall(r"sweep=(\w+), point=(p[0-9a-f]+)", res.stdout + res.stderr):
        points.setdefault(sweep, set()).add(point)
    return points


def test_the_regime_map_at_l36_runs_the_l20_maps_points(tmp_path, data_dir):
    """config/regime_L36.yaml is config/regime.yaml's map on the L = 36 sample, and
    config/regime_L48.yaml the same on the L = 48 one: the same 128 parameter points, with
    the same ids, which docs/validation/regime_resolution.py matches across L."""
    work = new_workdir(tmp_path / "w")
    paper = work / "config" / "paper.yaml"
    low = _sweep_points_of(
        work,
        (paper, work / "config" / "regime.yaml"),
        [f"results/paper_L20/sweep/{n}/table.csv" for n in ("regime", "regime_curvature")],
        data_dir,
    )
    high = _sweep_points_of(
        work,
        (paper, work / "config" / "regime_L36.yaml"),
        [f"results/paper/sweep/{n}/table.csv" for n in ("regime36", "regime36_curvature")],
        data_dir,
    )
    assert len(low["regime"]) == 112 and len(low["regime_curvature"]) == 16
    assert high["regime36"] == low["regime"]
    assert high["regime36_curvature"] == low["regime_curvature"]
    # config/regime_L48.yaml on top: the same points on the sample zero-padded to L = 48
    finest = _sweep_points_of(
        work,
        (paper, work / "config" / "regime_L36.yaml", work / "config" / "regime_L48.yaml"),
        [f"results/paper_L48/sweep/{n}/table.csv" for n in ("regime36", "regime36_curvature")],
        data_dir,
    )
    assert finest == high
