"""What the workflow tests share: running Snakemake on this repository's Snakefile in a
temporary folder, config overlays, job counts, interrupting a run, and running one
workflow script as a rule's job would.

Used by ``tests/test_workflow.py``, ``tests/test_workflow_reliability.py``,
``tests/test_sweep_workflow.py``, ``tests/test_wrappers.py`` and ``tests/test_cli_sweep.py``
(not collected itself: no ``test_`` prefix).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import yaml

ROOT = Path(__file__).resolve().parents[1]
SNAKEFILE = ROOT / "Snakefile"
TEST_CONFIG = ROOT / "config" / "test.yaml"

T = TypeVar("T")


def snakemake_command(workdir: Path, *args: str, configfiles=(TEST_CONFIG,)) -> list[str]:
    """``python -m snakemake ARGS`` on this repository's Snakefile in ``workdir``, 2 cores."""
    return [
        sys.executable,
        "-m",
        "snakemake",
        *args,
        "--snakefile",
        str(SNAKEFILE),
        "--directory",
        str(workdir),
        "--cores",
        "2",
        "--configfile",
        *[str(c) for c in configfiles],
    ]


def snakemake(workdir: Path, *args: str, configfiles=(TEST_CONFIG,), timeout=240):
    """Run :func:`snakemake_command`; the completed process (output captured as text)."""
    cmd = snakemake_command(workdir, *args, configfiles=configfiles)
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def job_counts(output: str) -> dict[str, int]:
    """The 'Job stats' table of a (dry) run as {rule: count}."""
    counts: dict[str, int] = {}
    block = output.split("Job stats:")[1] if "Job stats:" in output else ""
    for line in block.splitlines()[3:]:
        m = re.match(r"^(\S+)\s+(\d+)$", line.strip())
        if not m:
            break
        counts[m.group(1)] = int(m.group(2))
    counts.pop("total", None)
    return counts


def new_workdir(tmp: Path) -> Path:
    """``tmp`` created, with a copy of the repository's ``config/``."""
    tmp.mkdir(parents=True, exist_ok=True)
    shutil.copytree(ROOT / "config", tmp / "config")
    return tmp


def overlay(tmp: Path, name: str, data: dict) -> Path:
    """A config overlay ``tmp/name`` holding ``data`` (YAML)."""
    path = tmp / name
    path.write_text(yaml.safe_dump(data))
    return path


def finished_run(work: Path, *args: str, configfiles=(TEST_CONFIG,)) -> Path:
    """``work`` (a :func:`new_workdir`) after a successful run of ``args``."""
    res = snakemake(work, *args, configfiles=configfiles)
    assert res.returncode == 0, res.stderr[-4000:]
    return work


def interrupted(
    cmd: list[str], log: Path, wait_until: Callable[[subprocess.Popen], T]
) -> tuple[subprocess.Popen, T]:
    """Run ``cmd`` in a session of its own (output to ``log``), wait with ``wait_until``
    and stop the whole session with SIGTERM, as a terminal would.

    Parameters
    ----------
    wait_until : callable
        Called with the running process; returns once the moment to interrupt has come
        (it polls for a file the run writes, never a guessed delay).

    Returns
    -------
    proc : subprocess.Popen
        Ended (killed with SIGKILL if SIGTERM left it running for 60 s).
    value
        What ``wait_until`` returned.
    """
    with open(log, "w") as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            value = wait_until(proc)
            os.killpg(proc.pid, signal.SIGTERM)  # snakemake and its jobs
            proc.wait(timeout=60)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
    return proc, value


SCRIPTS = ROOT / "workflow" / "scripts"


def run_as_rule(monkeypatch, name: str, *, wildcards=None, threads: int = 1, **io) -> None:
    """Run ``workflow/scripts/<name>.py`` in this process as a rule's ``script:`` job: a
    ``snakemake`` object with ``input``, ``output``, ``params`` and ``log`` (mappings of
    the given names; ``log`` a list) injected, and the outputs' folders made, as
    Snakemake does.

    The script's Snakemake face, without a workflow: what the rule passes reaches the
    stage function (``tests/test_wrappers.py``).
    """
    import runpy
    from types import SimpleNamespace

    from snakemake.iocontainers import Namedlist

    def files(value):
        return [str(v) for v in value] if isinstance(value, list) else str(value)

    def named(mapping, convert=files) -> Namedlist:
        return Namedlist(fromdict={k: convert(v) for k, v in (mapping or {}).items()})

    smk = SimpleNamespace(
        input=named(io.get("input")),
        output=named(io.get("output")),
        params=named(io.get("params"), lambda v: v),
        log=Namedlist([str(p) for p in io.get("log") or []]),
        wildcards=named(wildcards),
        threads=threads,
    )
    for path in [*smk.output, *smk.log]:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
    monkeypatch.syspath_prepend(str(SCRIPTS))
    monkeypatch.setattr(sys, "argv", [f"{name}.py"])
    runpy.run_path(
        str(SCRIPTS / f"{name}.py"), init_globals={"snakemake": smk}, run_name="__main__"
    )
