"""What a user runs against what the bench times: the VFI run in process, by CLI, by workflow.

The mechanics bench times :func:`~spharm_mech.mechanics.simulate.simulate` in process. A
user runs ``spharm-mech simulate`` or the workflow's ``simulate_vf`` job, which add the
interpreter start, the activity map, the thread set-up and the writing of the run folder.
This bench runs all three on the same canonical BDTNP embryo (``vfi_result.shp3``, L = 36,
the paper's corrected VFI run γ 2 → 20) one after the other in one call and prints the
two faces' wall times as ratios to the in-process figure (target: within 10 %).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

#: The repository root (the Snakefile and config/ live there in a checkout).
ROOT = Path(__file__).resolve().parents[2]


def bench_faces(data_dir: Path, *, print_line: Callable[[str], None] = print) -> dict:
    """Wall times of the VFI run in process, by ``spharm-mech simulate`` and by the workflow.

    Parameters
    ----------
    data_dir : Path
        The shared data folder (``spharm_mech_original/vfi_result.shp3``).

    Returns
    -------
    dict
        ``in_process_s``, ``cli_s``, ``workflow_job_s`` (the job's own benchmark file),
        ``workflow_s`` (the whole snakemake call), and the ratios ``cli_ratio`` and
        ``workflow_job_ratio`` to ``in_process_s``; evaluations per step of each.
    """
    from spharm_mech.bench.mechanics import vfi_problem
    from spharm_mech.io.shp3 import write_shp3
    from spharm_mech.mechanics.simulate import SimulationConfig, simulate

    data_dir = Path(data_dir).resolve()
    shape, activity = vfi_problem(data_dir)
    out: dict = {}
    with tempfile.TemporaryDirectory(prefix="spharm-mech-faces-") as tmp:
        tmp = Path(tmp)
        shape_path = write_shp3(shape, tmp / "shape.shp3")
        t0 = time.perf_counter()
        reports = simulate(shape, activity, SimulationConfig(), log=lambda line: None)
        out["in_process_s"] = time.perf_counter() - t0
        out["in_process_evaluations"] = [r.evaluations for r in reports]

        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        cli = [sys.executable, "-m", "spharm_mech.cli", "simulate", str(shape_path)]
        t0 = time.perf_counter()
        done = subprocess.run(
            [*cli, "-o", str(tmp / "cli")], capture_output=True, text=True, env=env
        )
        out["cli_s"] = time.perf_counter() - t0
        if done.returncode != 0:
            raise RuntimeError(f"spharm-mech simulate failed: {done.stderr.strip()[-500:]}")
        out["cli_evaluations"] = _evaluations(tmp / "cli" / "summary.json")

        snakefile = ROOT / "Snakefile"
        if snakefile.is_file():
            work = tmp / "workflow"
            shutil.copytree(ROOT / "config", work / "config")
            cmd = [
                sys.executable,
                "-m",
                "snakemake",
                "--snakefile",
                str(snakefile),
                "--directory",
                str(work),
                "--cores",
                "1",
                "--configfile",
                str(work / "config" / "paper.yaml"),
                "--config",
                f"data_dir={data_dir}",
                "--",
                "results/paper/vf/summary.json",
            ]
            t0 = time.perf_counter()
            done = subprocess.run(cmd, capture_output=True, text=True, env=env)
            out["workflow_s"] = time.perf_counter() - t0
            if done.returncode != 0:
                raise RuntimeError(f"snakemake failed: {done.stderr.strip()[-800:]}")
            job = np.genfromtxt(
                work / "results" / "benchmarks" / "paper" / "simulate_vf.tsv",
                names=True,
                delimiter="\t",
            )
            out["workflow_job_s"] = float(job["s"])
            out["workflow_evaluations"] = _evaluations(
                work / "results" / "paper" / "vf" / "summary.json"
            )
    base = out["in_process_s"]
    out["cli_ratio"] = out["cli_s"] / base
    line = (
        f"VFI run gamma 2 -> 20 (L=36) as a user runs it: in process {base:.1f} s "
        f"(evaluations {out['in_process_evaluations']}); spharm-mech simulate {out['cli_s']:.1f} s "
        f"-> {out['cli_ratio']:.2f}x (evaluations {out['cli_evaluations']})"
    )
    if "workflow_job_s" in out:
        out["workflow_job_ratio"] = out["workflow_job_s"] / base
        line += (
            f"; workflow job simulate_vf {out['workflow_job_s']:.1f} s -> "
            f"{out['workflow_job_ratio']:.2f}x (evaluations {out['workflow_evaluations']}; "
            f"the whole snakemake call {out['workflow_s']:.1f} s)"
        )
    print_line(line)
    return out


def _evaluations(summary_path: Path) -> list[int]:
    import json

    summary = json.loads(Path(summary_path).read_text())
    return [int(step.get("evaluations", -1)) for step in summary.get("steps", [])]
