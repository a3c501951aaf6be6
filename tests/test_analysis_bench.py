"""The comparison-stage benchmark reports compute-only and full-stage (files) timings."""

from __future__ import annotations

from spharm_mech.analysis.bench import bench_compare


def test_bench_compare_reports_the_full_stage_on_files():
    lines: list[str] = []
    out = bench_compare(2000, lmax=8, n_boot=5, repeats=1, baseline=False, print_line=lines.append)
    assert set(out["stage_parts"]) == {"read", "compute", "write_tables", "figures", "total"}
    parts = out["stage_parts"]
    assert 0 < sum(v for k, v in parts.items() if k != "total") <= parts["total"]
    assert out["stage_total_s"] == parts["total"] and out["total_s"] > 0
    assert any("compute only" in line for line in lines)
    assert any("full stage on files" in line for line in lines)
