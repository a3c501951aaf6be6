"""What a user runs against what the bench times: the VFI run in process, by CLI, by workflow.

The mechanics bench times :func:`~spharm_mech.mechanics.simulate.simulate` in process. A
user runs ``spharm-mech simulate`` or the workflow's ``simulate_vf`` job, which add the
interpreter start, the activity map, the thread set-up and the writing of the run folder.
This bench runs all three on the same canonical BDTNP embryo (``vfi_result.shp3``, L = 36,
the paper's corrected VFI run γ 2 → 20) one after the other, in :data:`ROUNDS` interleaved
rounds, and prints the two faces' median wall times as ratios to the in-process median
(target: within 10 %).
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


#: Rounds of the three runs, interleaved: the shared machine's speed drifts by tens of
#: percent over minutes, so one run of each gave ratios of 0.96–1.35 for the same code.
ROUNDS = 3


def bench_faces(
    data_dir: Path, *, rounds: int = ROUNDS, print_line: Callable[[str], None] = print
) -> dict:
    """Wall times of the VFI run in process, by ``spharm-mech simulate`` and by the workflow.

    Parameters
    ----------
    data_dir : Path
        The shared data folder (``spharm_mech_original/vfi_result.shp3``).
    rounds : int
        Each round runs the three one after the other; the ratios are of the medians.

    Returns
    -------
    dict
        Per round ``in_process_s``, ``cli_s``, ``workflow_job_s`` (the job's own benchmark
        file) and ``workflow_s`` (the whole snakemake call) as lists; their medians
        ``*_median_s``; the ratios ``cli_ratio`` and ``workflow_job_ratio`` of the medians
        to the in-process median; evaluations per step of each face (last round).
    """
    from spharm_mech.bench.mechanics import vfi_problem
    from spharm_mech.io.shp3 import write_shp3

    data_dir = Path(data_dir).resolve()
    shape, activity = vfi_problem(data_dir)
    out: dict = {"rounds": rounds}
    with tempfile.TemporaryDirectory(prefix="spharm-mech-faces-") as tmp:
        tmp = Path(tmp)
        shape_path = write_shp3(shape, tmp / "shape.shp3")
        for k in range(rounds):
            times = _one_round(shape, activity, shape_path, data_dir, tmp / f"round{k}", out)
            for key, value in times.items():
                out.setdefault(key, []).append(value)
    for key in ("in_process_s", "cli_s", "workflow_job_s", "workflow_s"):
        if key in out:
            out[key.replace("_s", "_median_s")] = float(np.median(out[key]))
    base = out["in_process_median_s"]
    out["cli_ratio"] = out["cli_median_s"] / base
    line = (
        f"VFI run gamma 2 -> 20 (L=36) as a user runs it, medians of {rounds} interleaved "
        f"rounds: in process {base:.1f} s (evaluations {out['in_process_evaluations']}); "
        f"spharm-mech simulate {out['cli_median_s']:.1f} s -> {out['cli_ratio']:.2f}x "
        f"(evaluations {out['cli_evaluations']})"
    )
    if "workflow_job_s" in out:
        out["workflow_job_ratio"] = out["workflow_job_median_s"] / base
        line += (
            f"; workflow job simulate_vf {out['workflow_job_median_s']:.1f} s -> "
            f"{out['workflow_job_ratio']:.2f}x (evaluations {out['workflow_evaluations']}; "
            f"the whole snakemake call {out['workflow_median_s']:.1f} s)"
        )
    print_line(line)
    rows = ", ".join(
        f"{a:.1f}/{b:.1f}/{c:.1f}"
        for a, b, c in zip(
            out["in_process_s"], out["cli_s"], out.get("workflow_job_s", out["cli_s"]), strict=True
        )
    )
    print_line(f"  rounds (in process / CLI / workflow job, s): {rows}")
    return out


def _one_round(shape, activity, shape_path: Path, data_dir: Path, work: Path, out: dict) -> dict:
    """One in-process run, one CLI run and one workflow run; their wall times (s)."""
    from spharm_mech.mechanics.simulate import SimulationConfig, simulate

    times = {}
    t0 = time.perf_counter()
    reports = simulate(shape, activity, SimulationConfig(), log=lambda line: None)
    times["in_process_s"] = time.perf_counter() - t0
    out["in_process_evaluations"] = [r.evaluations for r in reports]

    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    cli = [sys.executable, "-m", "spharm_mech.cli", "simulate", str(shape_path)]
    t0 = time.perf_counter()
    done = subprocess.run([*cli, "-o", str(work / "cli")], capture_output=True, text=True, env=env)
    times["cli_s"] = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f"spharm-mech simulate failed: {done.stderr.strip()[-500:]}")
    out["cli_evaluations"] = _evaluations(work / "cli" / "summary.json")

    snakefile = ROOT / "Snakefile"
    if snakefile.is_file():
        flow = work / "workflow"
        shutil.copytree(ROOT / "config", flow / "config")
        cmd = [
            sys.executable,
            "-m",
            "snakemake",
            "--snakefile",
            str(snakefile),
            "--directory",
            str(flow),
            "--cores",
            "1",
            "--configfile",
            str(flow / "config" / "paper.yaml"),
            "--config",
            f"data_dir={data_dir}",
            "--",
            "results/paper/vf/summary.json",
        ]
        t0 = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True, env=env)
        times["workflow_s"] = time.perf_counter() - t0
        if done.returncode != 0:
            raise RuntimeError(f"snakemake failed: {done.stderr.strip()[-800:]}")
        job = np.genfromtxt(
            flow / "results" / "benchmarks" / "paper" / "simulate_vf.tsv",
            names=True,
            delimiter="\t",
        )
        times["workflow_job_s"] = float(job["s"])
        out["workflow_evaluations"] = _evaluations(
            flow / "results" / "paper" / "vf" / "summary.json"
        )
    return times


def _evaluations(summary_path: Path) -> list[int]:
    import json

    summary = json.loads(Path(summary_path).read_text())
    return [int(step.get("evaluations", -1)) for step in summary.get("steps", [])]
