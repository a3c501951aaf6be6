"""Shared fixtures: the real data folder (../shared/data).

A test that needs a real-data file calls :func:`require_data` (or takes the
``data_dir`` / ``original_dir`` fixture): when the file cannot be read it skips
with the reason, except in CI (environment variable ``CI`` set), where the data
is provided and a missing or unreadable file is a failure.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"


def _unreadable(path: Path) -> str | None:
    """Why ``path`` (a file or a folder) cannot be read, or None if it can."""
    try:
        if path.is_dir():
            next(iter(path.iterdir()), None)  # listing needs read permission
            return None
        with open(path, "rb") as fh:
            fh.read(1)
    except FileNotFoundError:
        return "is absent"
    except OSError as exc:
        return f"cannot be read ({exc.strerror or exc})"
    return None


def require_data(*paths: Path) -> None:
    """Skip the calling test unless every path is readable; in CI, fail instead.

    Parameters
    ----------
    *paths : Path
        Real-data files or folders (under ``../shared/data``) the test reads.
    """
    for path in paths:
        why = _unreadable(Path(path))
        if why is None:
            continue
        message = f"real data {path} {why} (see README: Data)"
        if os.environ.get("CI"):
            pytest.fail(f"{message}; in CI the data must be present", pytrace=False)
        pytest.skip(message)


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """The shared real-data folder (skips, or fails in CI, when it is missing)."""
    require_data(DATA)
    return DATA.resolve()


@pytest.fixture(scope="session")
def original_dir(data_dir: Path) -> Path:
    """The original SPHARM-MECH's .shp3 files."""
    path = data_dir / "spharm_mech_original"
    require_data(path)
    return path


@pytest.fixture(scope="session")
def test_workflow_run(tmp_path_factory) -> Path:
    """One finished run of the whole workflow on config/test.yaml (about 100 s).

    Shared by the workflow tests (which only read it or dry-run against it) and the
    reliability tests (which compare fresh runs with it): one run instead of two.
    """
    from _workflow_helpers import finished_run, new_workdir

    return finished_run(new_workdir(tmp_path_factory.mktemp("wf") / "run"))
