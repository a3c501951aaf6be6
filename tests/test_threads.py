"""BLAS threads: one by default, overridable by SPHARM_MECH_THREADS or --threads."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from spharm_mech.errors import InputError
from spharm_mech.threads import THREADS_ENV, thread_count

ROOT = Path(__file__).resolve().parents[1]
PROBE = (
    "import json, sys\n"
    "from spharm_mech.threads import limit_threads, blas_threads\n"
    "n = limit_threads(sys.argv[1] if len(sys.argv) > 1 else None)\n"
    "print(json.dumps({'n': n, 'blas': blas_threads()}))\n"
)


def _probe(*args: str, env_threads: str | None = None) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    env.pop(THREADS_ENV, None)
    if env_threads is not None:
        env[THREADS_ENV] = env_threads
    out = subprocess.run(
        [sys.executable, "-c", PROBE, *args], capture_output=True, text=True, env=env, check=True
    )
    return json.loads(out.stdout)


def test_thread_count_precedence(monkeypatch):
    monkeypatch.delenv(THREADS_ENV, raising=False)
    assert thread_count() == 1
    monkeypatch.setenv(THREADS_ENV, "3")
    assert thread_count() == 3 and thread_count(2) == 2
    monkeypatch.setenv(THREADS_ENV, "many")
    with pytest.raises(InputError, match=THREADS_ENV):
        thread_count()
    with pytest.raises(InputError, match="--threads"):
        thread_count(0)


def test_loaded_blas_is_limited():
    default = _probe()
    if not default["blas"]:
        pytest.skip("threadpoolctl sees no BLAS/OpenMP library in this numpy")
    # no thread variables in the environment: the package itself sets one thread
    assert default["n"] == 1 and set(default["blas"].values()) == {1}
    assert set(_probe(env_threads="2")["blas"].values()) == {2}
    assert set(_probe("2", env_threads="1")["blas"].values()) == {2}


def test_cli_threads_option_and_bad_value(tmp_path):
    script = ROOT / "workflow" / "scripts" / "measure.py"
    sphere = tmp_path / "s.shp3"
    import numpy as np

    from spharm_mech.io.shp3 import write_shp3
    from spharm_mech.surface.shape import SHShape

    coeffs = np.zeros((4, 3))
    coeffs[3, 0] = coeffs[1, 1] = coeffs[2, 2] = 1 / np.sqrt(3.0)
    write_shp3(SHShape(coeffs), sphere)
    res = subprocess.run(
        [sys.executable, "-m", "spharm_mech.cli", "--threads", "0", "measure", str(sphere)],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2 and "--threads: threads must be an integer >= 1" in res.stderr
    res = subprocess.run(
        [sys.executable, script, str(sphere), "--csv", str(tmp_path / "m.csv"), "--threads", "1"],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
