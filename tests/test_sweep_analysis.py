"""The sweep table's read-outs on hand-written tables: verdicts, resolution change, figures."""

from __future__ import annotations

import pandas as pd

from spharm_mech.analysis.sweep import (
    add_lmax_change,
    axis_values,
    planned_steps,
    plot_depth_vs_width,
    plot_heatmaps,
    verdicts,
)

AXES = ["legacy_stiffness", "material.thickness", "events"]


def _row(point, reading, thickness, kind, depth, furrow, gamma=20.0, status="ok", lmax=36):
    return {
        "point": point,
        "legacy_stiffness": str(reading == "legacy"),
        "material.thickness": thickness,
        "events": "band8" if kind == "dorsal_band" else "meso",
        "reading": reading,
        "activity_kind": kind,
        "active_fraction": 0.10 if kind == "dorsal_band" else 0.16,
        "band_cells": 8.0 if kind == "dorsal_band" else float("nan"),
        "step": f"step01_gamma{gamma:g}",
        "gamma": gamma,
        "furrow_depth": depth,
        "furrow": furrow,
        "status": status,
        "lmax": lmax,
    }


def _table():
    rows = [
        # corrected: at h = 2 the band folds, the mesoderm not -> the contrast holds there
        _row("p1", "corrected", 0.5, "dorsal_band", 4.9, False),
        _row("p2", "corrected", 0.5, "mesoderm", 5.0, False),
        _row("p3", "corrected", 2.0, "dorsal_band", 14.0, True),
        _row("p4", "corrected", 2.0, "mesoderm", 8.0, False),
        # legacy: both fold -> no contrast; one point failed its checks
        _row("p5", "legacy", 0.5, "dorsal_band", 30.1, True),
        _row("p6", "legacy", 0.5, "mesoderm", 31.0, True, status="violated"),
    ]
    return pd.DataFrame(rows)


def test_verdicts_count_furrows_and_the_contrast():
    lines = verdicts(_table(), AXES)
    assert lines[0].startswith("corrected: 1 of 4 points form a furrow")
    assert "holds in 1 of 2 parameter sets (material.thickness=2.0)" in lines[0]
    assert "with the 8-cell band in 1 of 2 (material.thickness=2.0)" in lines[0]
    assert lines[1].startswith("legacy: 2 of 2 points form a furrow")
    assert "(1 with failed checks)" in lines[1] and "holds in 0 of 1 parameter sets" in lines[1]


def test_the_last_step_decides_a_points_verdict():
    early = _row("p3", "corrected", 2.0, "dorsal_band", 3.0, False, gamma=2.0)
    table = pd.concat([pd.DataFrame([early]), _table()], ignore_index=True)
    assert verdicts(table, AXES)[0].startswith("corrected: 1 of 4 points")


def test_a_band_folding_at_an_earlier_step_counts_for_the_contrast():
    """The paper's band folds at γ = 20; a sweep going on to γ = 100 keeps that."""
    table = _table()
    late = _row("p1", "corrected", 0.5, "dorsal_band", 9.0, False, gamma=100.0)
    table.loc[0, "furrow"], table.loc[0, "furrow_depth"] = True, 11.0  # p1 at γ = 20
    table = pd.concat([table, pd.DataFrame([late])], ignore_index=True)
    line = verdicts(table, AXES)[0]
    assert line.startswith("corrected: 1 of 4 points")  # p1's last step: no furrow
    assert "holds in 2 of 2 parameter sets" in line
    assert "with the 8-cell band in 2 of 2" in line


def test_change_with_resolution_against_the_finest_point():
    axes = ["material.thickness", "lmax_fit"]
    rows = []
    for lmax, depth, furrow in ((20, 8.0, False), (36, 10.5, True), (48, 10.1, True)):
        row = _row(f"p{lmax}", "corrected", 0.5, "dorsal_band", depth, furrow, lmax=lmax)
        rows.append({**row, "lmax_fit": lmax})
    out = add_lmax_change(pd.DataFrame(rows), axes)
    assert list(out["furrow_depth_change_with_lmax"].round(6)) == [-2.1, 0.4, 0.0]
    assert list(out["furrow_class_changes_with_lmax"]) == ["True", "False", "False"]
    none = add_lmax_change(pd.DataFrame(rows), ["material.thickness"])
    assert none["furrow_depth_change_with_lmax"].isna().all()


def test_figures_are_written(tmp_path):
    table = _table()
    heat = plot_heatmaps(table, AXES, tmp_path / "h.png")
    depth = plot_depth_vs_width(table, AXES, tmp_path / "d.png")
    assert heat.stat().st_size > 5000 and depth.stat().st_size > 5000


def test_figures_draw_the_planned_steps_in_numeric_order():
    """A path 2 -> 20 -> 100 whose γ = 100 step failed and was bisected (60, 40): the
    figures' rows are the three planned steps; λ labels sort as numbers, not as text."""
    table = pd.DataFrame(
        {
            "gamma_steps": ["2-20-100"] * 5 + ["2.5"],
            "gamma": [2.0, 20.0, 100.0, 60.0, 40.0, 2.5],
        }
    )
    assert list(planned_steps(table)) == [True, True, True, False, False, True]
    assert planned_steps(table.drop(columns="gamma_steps")).all()
    assert axis_values(pd.Series([20.0, 5.0, 50.0, 1.0, 5.0])) == ["1.0", "5.0", "20.0", "50.0"]
    assert axis_values(pd.Series(["meso", "band8", "meso"])) == ["meso", "band8"]


def test_a_table_that_is_not_a_point_table_is_refused_by_name_before_anything_is_written(
    tmp_path,
):
    import pytest

    from spharm_mech.stages.sweep import gather_sweep

    good = tmp_path / "good.csv"
    pd.DataFrame([_row("p1", "corrected", 0.5, "dorsal_band", 3.0, False)]).to_csv(
        good, index=False
    )
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    out = tmp_path / "out"
    leaves = [out / name for name in ("table.csv", "heatmap.png", "depth.png", "verdict.txt")]
    with pytest.raises(ValueError, match=r"bad\.csv: not a sweep point table \(no column point"):
        gather_sweep([good, bad], *leaves, axes=AXES)
    assert not out.exists()
