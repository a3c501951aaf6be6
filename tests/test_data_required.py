"""Real data: a missing file skips a test locally and fails it in CI (env ``CI`` set)."""

from __future__ import annotations

import pytest
from conftest import require_data


def test_missing_data_skips_outside_ci(tmp_path, monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="is absent"):
        require_data(tmp_path / "geometry.txt")


def test_missing_data_fails_in_ci(tmp_path, monkeypatch):
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="in CI the data must be present"):
        require_data(tmp_path, tmp_path / "geometry.txt")  # the folder is there, the file not


def test_readable_data_passes_in_ci(tmp_path, monkeypatch):
    monkeypatch.setenv("CI", "1")
    (tmp_path / "dge.txt").mkdir()
    require_data(tmp_path / "dge.txt")  # a readable folder is fine for folder arguments
    (tmp_path / "geometry.txt").write_text("x y z\n")
    require_data(tmp_path / "geometry.txt")  # a readable file passes, nothing raised
