"""The fast CSV writer of large tables (spharm_mech.io.tables)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from spharm_mech.io.tables import write_csv


def _mixed(n: int = 50, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    table = pd.DataFrame({"track_id": np.arange(n), "x": rng.normal(size=n) * 100})
    table["tiny"] = rng.normal(size=n) * 1e-12
    table["near_surface"] = rng.random(n) > 0.3
    table["angle"] = np.where(rng.random(n) > 0.8, np.nan, rng.uniform(-180, 180, n))
    table.loc[1, "angle"] = np.inf
    table["f32"] = rng.random(n).astype(np.float32)
    table["count"] = pd.array(np.where(rng.random(n) > 0.5, None, 3), dtype="Int64")
    table["source"] = "synthetic"
    table.loc[2, "source"] = 'a "quoted", text'
    table.loc[3, "source"] = None
    table["col, with comma"] = 1.5
    return table


def test_exact_mode_writes_what_pandas_writes(tmp_path):
    table = _mixed()
    write_csv(table, tmp_path / "fast.csv", float_format=None)
    table.to_csv(tmp_path / "pandas.csv", index=False)
    assert (tmp_path / "fast.csv").read_text() == (tmp_path / "pandas.csv").read_text()
    write_csv(table.iloc[:0], tmp_path / "empty.csv")
    assert (tmp_path / "empty.csv").read_text().splitlines() == [
        (tmp_path / "pandas.csv").read_text().splitlines()[0]
    ]


def test_default_format_reads_back_to_the_same_table(tmp_path):
    table = _mixed(500)
    write_csv(table, tmp_path / "fast.csv")
    table.to_csv(tmp_path / "pandas.csv", index=False)
    got, want = pd.read_csv(tmp_path / "fast.csv"), pd.read_csv(tmp_path / "pandas.csv")
    assert list(got.columns) == list(table.columns)
    assert (got.dtypes == want.dtypes).all()
    # 9 significant digits: float64 to 5e-9 relative, float32 exactly
    pd.testing.assert_frame_equal(
        got.drop(columns="f32"), want.drop(columns="f32"), check_exact=False, rtol=5e-9, atol=0
    )
    assert np.array_equal(got["f32"].to_numpy(np.float32), table["f32"].to_numpy())
    assert got["angle"].isna().sum() == table["angle"].isna().sum()  # empty fields
    assert got.loc[1, "angle"] == np.inf and got.loc[2, "source"] == 'a "quoted", text'
    first = (tmp_path / "fast.csv").read_text().splitlines()[1].split(",")
    assert all(len(v.lstrip("-").replace(".", "").split("e")[0]) <= 9 for v in first[1:3])
