"""The layers of docs/architecture.md ("Layers") hold: ``lint-imports`` with pyproject's contracts.

The contracts themselves are checked too: on a copy of the package with one
upward import added (inside a function, where a lazy import hides), with a
module importing the benchmarks, and with a cycle, ``lint-imports`` must fail.
And ``make test`` must fail when pytest collects no test.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT_IMPORTS = Path(sys.executable).parent / "lint-imports"

pytestmark = pytest.mark.skipif(
    not LINT_IMPORTS.is_file(), reason="lint-imports not installed (pip install -e '.[dev]')"
)


def _lint(root: Path) -> subprocess.CompletedProcess:
    """Run lint-imports on the package under ``root`` with ``root/pyproject.toml``."""
    # the copy shadows the editable install; wide columns keep each contract on one line
    env = {**os.environ, "PYTHONPATH": str(root), "COLUMNS": "250"}
    return subprocess.run(
        [str(LINT_IMPORTS), "--no-cache"], cwd=root, env=env, capture_output=True, text=True
    )


def _copy(tmp_path: Path) -> Path:
    shutil.copytree(
        ROOT / "spharm_mech",
        tmp_path / "spharm_mech",
        ignore=shutil.ignore_patterns("__pycache__", "data"),
    )
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def test_the_package_keeps_every_import_contract():
    run = _lint(ROOT)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "0 broken" in run.stdout


@pytest.mark.parametrize(
    ("module", "added", "broken"),
    [
        # a lazy upward import: the SH layer reaching for the stage wrappers
        ("sh/basis.py", "def _up():\n    from spharm_mech.stages import chain  # noqa\n", "Layers"),
        # an upward import between stage packages
        ("activity/__init__.py", "from spharm_mech import mechanics  # noqa\n", "Layers"),
        # a library module importing the benchmarks
        ("analysis/flow.py", "def _b():\n    import spharm_mech.bench.sh  # noqa\n", "Benchmarks"),
        # a cycle inside one package: mechanics.material <-> mechanics.energy
        (
            "mechanics/material.py",
            "def _c():\n    from spharm_mech.mechanics import energy  # noqa\n",
            "cycles",
        ),
    ],
)
def test_the_contracts_catch_a_violation(tmp_path, module, added, broken):
    root = _copy(tmp_path)
    path = root / "spharm_mech" / module
    path.write_text(path.read_text() + "\n\n" + added)
    run = _lint(root)
    assert run.returncode != 0, f"{module}: violation not caught\n{run.stdout}"
    broken_lines = [line for line in run.stdout.splitlines() if line.endswith("BROKEN")]
    assert any(broken in line for line in broken_lines), run.stdout


@pytest.mark.skipif(shutil.which("make") is None, reason="make not installed")
def test_make_test_fails_when_no_test_is_collected():
    # -o install: do not (re)install; a marker no test carries: pytest collects nothing (rc 5)
    run = subprocess.run(
        ["make", "-s", "-o", "install", "test", "TEST_ARGS=-m no_such_marker tests/test_layers.py"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert run.returncode != 0, run.stdout + run.stderr
    assert "no tests collected" in run.stdout
