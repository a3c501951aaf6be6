"""Shared fixtures: the real data folder (../shared/data), skipped with a reason when absent."""

from __future__ import annotations

from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """The shared real-data folder; tests that need it skip when it is missing."""
    if not DATA.is_dir():
        pytest.skip(f"real data folder {DATA} is absent (see README: shared data)")
    return DATA.resolve()


@pytest.fixture(scope="session")
def original_dir(data_dir: Path) -> Path:
    """The original SPHARM-MECH's .shp3 files."""
    path = data_dir / "spharm_mech_original"
    if not path.is_dir():
        pytest.skip(f"{path} is absent")
    return path
