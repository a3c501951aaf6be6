"""The benchmark package: the comparison stage's timings, and ``spharm-mech bench --json``."""

from __future__ import annotations

import functools
import json

import numpy as np

from spharm_mech import bench
from spharm_mech.bench import sh as bench_sh
from spharm_mech.bench.compare import bench_compare
from spharm_mech.cli import main


def test_bench_compare_reports_the_full_stage_on_files():
    lines: list[str] = []
    out = bench_compare(2000, lmax=8, n_boot=5, repeats=1, baseline=False, print_line=lines.append)
    assert set(out["stage_parts"]) == {"read", "compute", "write_tables", "figures", "total"}
    parts = out["stage_parts"]
    assert 0 < sum(v for k, v in parts.items() if k != "total") <= parts["total"]
    assert out["stage_total_s"] == parts["total"] and out["total_s"] > 0
    assert any("compute only" in line for line in lines)
    assert any("full stage on files" in line for line in lines)


def test_bench_json_to_a_file_holds_every_figure_with_its_ratio(tmp_path, monkeypatch, capsys):
    # a small transform so the test takes a second; the CLI path is the real one
    small = functools.partial(bench_sh.bench_sh_transforms, lmax=6, repeats=1)
    monkeypatch.setattr(bench_sh, "bench_sh_transforms", small)
    target = tmp_path / "bench.json"
    assert main(["bench", "--stage", "sh", "--json", str(target)]) == 0
    assert "SH transforms L=6" in capsys.readouterr().out  # lines still printed
    record = json.loads(target.read_text())
    assert record["stages"] == ["sh"]
    assert record["time"].endswith("Z") and record["machine"]["cpus"] >= 1
    sh = record["results"]["sh"]
    assert sh["lmax"] == 6 and sh["fast_s"] > 0 and sh["dense_s"] > 0
    assert np.isclose(sh["speedup"], sh["dense_s"] / sh["fast_s"])
    assert sh["max_abs_difference"] < 1e-10  # the two transforms agree


def test_bench_json_on_stdout_is_one_object_and_lines_go_to_stderr(monkeypatch, capsys):
    small = functools.partial(bench_sh.bench_sh_transforms, lmax=4, repeats=1)
    monkeypatch.setattr(bench_sh, "bench_sh_transforms", small)
    assert main(["bench", "--stage", "sh", "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["results"]["sh"]["lmax"] == 4
    assert "SH transforms L=4" in captured.err


def test_bench_json_writes_numpy_values_and_non_finite_numbers_as_strict_json(tmp_path):
    record = {"a": np.int64(3), "b": float("nan"), "c": [np.float64(2.5), float("inf")],
              "d": np.arange(2), "e": np.bool_(True)}
    bench.write_json(record, tmp_path / "r.json")
    text = (tmp_path / "r.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text) == {"a": 3, "b": None, "c": [2.5, None], "d": [0, 1], "e": True}


def test_every_benchmark_stage_is_offered_by_the_cli():
    """``spharm-mech bench --stage`` offers exactly the stages ``run_benchmarks`` knows."""
    from spharm_mech.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    stage = next(a for a in sub.choices["bench"]._actions if a.dest == "stage")
    assert set(stage.choices) == set(bench.STAGES)
