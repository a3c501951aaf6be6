"""The sweep's two faces: ``spharm-mech sweep-point`` / ``sweep-gather`` and the workflow's
``sweep_point.py`` / ``sweep_gather.py`` (run as their rules' jobs: ``run_as_rule``) call the
same stage functions and write the same files; the simulation config reaches
``simulate_shape`` in memory and is recorded as the run's ``simulation.yaml`` (README, "What
each face exposes")."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
import yaml
from _workflow_helpers import run_as_rule

from spharm_mech.cli import main

ROOT = Path(__file__).resolve().parents[1]

#: A point's full simulation config: L = 6, one γ step, coarse constraint meshes (~3 s).
SIMULATION = {
    "gamma_steps": [2.0],
    "stiffness_ratio": 20.0,
    "membrane_level": 3,
    "intersection_level": 3,
    "solver": {"progress_interval": 0},
    "events": [{"name": "vf", "kind": "dorsal_band"}],
}
LABELS = {"sample": "s", "sweep": "tiny", "point": "p1", "events.vf.band_cells": "8"}


def untimed(frame: pd.DataFrame) -> pd.DataFrame:
    return frame[[c for c in frame.columns if "time" not in c]]


@pytest.fixture(scope="module")
def points(tmp_path_factory):
    """The same sweep point through both faces: {face: (table, run folder)}, and the
    config file the command line read."""
    from spharm_mech.io.shp3 import write_shp3
    from spharm_mech.synthetic.embryo import synthetic_embryo

    tmp = tmp_path_factory.mktemp("sweep")
    shape = write_shp3(synthetic_embryo(lmax=6, n_nuclei=400).shape, tmp / "embryo.shp3")
    config = tmp / "point.yaml"
    config.write_text(yaml.safe_dump(SIMULATION, sort_keys=False))
    labels = [f"--label={key}={value}" for key, value in LABELS.items()]
    cli_args = [shape, "--config", config, "-o", tmp / "cli/table.csv", "--run", tmp / "cli/run"]
    assert main(["sweep-point", *map(str, cli_args), *labels, "--dt", "5"]) == 0
    with pytest.MonkeyPatch.context() as monkeypatch:
        run_as_rule(
            monkeypatch,
            "sweep_point",
            input={"shape": shape},
            output={"table": tmp / "wf/table.csv", "run": tmp / "wf/run"},
            params={"simulation": SIMULATION, "labels": LABELS, "dt": 5},
        )
    faces = {face: (tmp / face / "table.csv", tmp / face / "run") for face in ("cli", "wf")}
    return faces, shape, config


def test_sweep_point_cli_writes_the_workflow_scripts_table(points):
    faces, _, _ = points
    cli, wf = (pd.read_csv(faces[face][0]) for face in ("cli", "wf"))
    pd.testing.assert_frame_equal(untimed(cli), untimed(wf), check_exact=True)
    assert list(cli.columns[: len(LABELS)]) == list(LABELS)  # labels lead, in order
    assert list(cli["point"]) == ["p1"] and list(cli["gamma"]) == [2.0]
    assert cli["stiffness_ratio"].iloc[0] == 20.0 and cli["status"].iloc[0] == "ok"


def test_the_point_records_the_config_it_was_given_in_memory(points):
    faces, _, config = points
    for _, run in faces.values():
        record = run / "simulation.yaml"
        assert record.read_text() == config.read_text()  # the same YAML, byte for byte
        assert yaml.safe_load(record.read_text()) == SIMULATION
        assert json.loads((run / "summary.json").read_text())["config"] == str(record)


def test_simulate_from_the_file_equals_the_run_from_memory(points, tmp_path):
    """``spharm-mech simulate --config FILE`` (read from disk) and the sweep point's
    ``simulate_shape(simulation=...)`` (in memory) compute the same steps."""
    faces, shape, config = points
    assert main(["simulate", str(shape), "--config", str(config), "-o", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["config"] == str(config) and not (tmp_path / "simulation.yaml").exists()
    run = faces["wf"][1]
    for name in ("activity.shp3", "reference.shp3", "step00_gamma2/shape.shp3"):
        assert (tmp_path / name).read_bytes() == (run / name).read_bytes(), name


def test_sweep_gather_cli_writes_the_workflow_scripts_files(points, tmp_path, monkeypatch):
    faces, _, _ = points
    # two points: the second a copy of the first under another id
    first = pd.read_csv(faces["cli"][0])
    tables = [faces["cli"][0], tmp_path / "p2.csv"]
    first.assign(point="p2").to_csv(tables[1], index=False)
    axes = ["events.vf.band_cells"]
    assert (
        main(["sweep-gather", *map(str, tables), "-o", str(tmp_path / "cli"), "--axis", *axes]) == 0
    )
    from spharm_mech.stages.sweep import GATHERED  # the rule's outputs, by name

    outputs = {key: tmp_path / "wf" / name for key, name in GATHERED.items()}
    params = {"axes": axes, "plot": {}}
    run_as_rule(
        monkeypatch, "sweep_gather", input={"tables": tables}, output=outputs, params=params
    )
    for name in ("table.csv", "verdict.txt", "heatmap.png", "depth_vs_width.png"):
        assert (tmp_path / "cli" / name).read_bytes() == (tmp_path / "wf" / name).read_bytes()
    table = pd.read_csv(tmp_path / "cli" / "table.csv")
    assert list(table["point"]) == ["p1", "p2"]
    verdict = (tmp_path / "cli" / "verdict.txt").read_text()
    assert verdict.startswith("corrected: ") and verdict.endswith("\n")


def test_a_label_without_a_value_is_one_line(points, tmp_path, capsys):
    _, shape, config = points
    argv = [
        "sweep-point",
        shape,
        "--config",
        config,
        "-o",
        tmp_path / "t.csv",
        "--run",
        tmp_path / "r",
        "--label",
        "point",
    ]
    assert main(list(map(str, argv))) == 2
    assert capsys.readouterr().err.startswith("spharm-mech: error: --label 'point'")


def test_a_bad_point_config_is_one_line_naming_the_file(points, tmp_path, capsys):
    _, shape, _ = points
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({**SIMULATION, "stifness_ratio": 3}))
    argv = [
        "sweep-point",
        str(shape),
        "--config",
        str(bad),
        "-o",
        str(tmp_path / "t.csv"),
        "--run",
        str(tmp_path / "r"),
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"spharm-mech: error: {bad}: unknown keys ['stifness_ratio']")
    assert not (tmp_path / "r").exists() and not (tmp_path / "t.csv").exists()


def test_sweep_point_dt_defaults_to_the_schemas_analysis_dt():
    import argparse

    from spharm_mech.cli import build_parser

    schema = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    dt = next(a for a in sub.choices["sweep-point"]._actions if a.dest == "dt")
    assert dt.default == schema["properties"]["analysis"]["properties"]["dt"]["default"]
