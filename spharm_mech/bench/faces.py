"""What a user runs against what the bench times: the VFI run in process, by CLI, by workflow.

The mechanics bench times :func:`~spharm_mech.mechanics.simulate.simulate` in process (the
solver alone). A user runs ``spharm-mech simulate`` or the workflow's ``simulate_vf`` job:
both call the stage :func:`~spharm_mech.stages.simulate.simulate_shape`, which also reads
the shape, builds the activity map and writes the run folder (about 1 s), and add the
interpreter start and imports (about 1 s, open3d's plotting stack included). This bench
runs, on the same canonical BDTNP embryo (``vfi_result.shp3``, L = 36, the paper's
corrected VFI run γ 2 → 20), in :data:`ROUNDS` interleaved rounds: the solver in process,
the stage in process, the CLI and the workflow. It prints the CLI's and the workflow job's
median wall times as ratios to the stage's in-process median (target: within 10 %: no
hidden slow-down such as threaded BLAS in what a user runs) and to the solver's.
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


#: Rounds of the four runs, interleaved: the shared machine's speed drifts by tens of
#: percent over minutes (one run of each gave ratios of 0.96–1.35 for the same code; the
#: same run 20.7–30.4 s within one round on 2026-12-15), hence medians of five.
ROUNDS = 5


def bench_faces(
    data_dir: Path, *, rounds: int = ROUNDS, print_line: Callable[[str], None] = print
) -> dict:
    """Wall times of the VFI run in process (solver, stage), by the CLI and by the workflow.

    Parameters
    ----------
    data_dir : Path
        The shared data folder (``spharm_mech_original/vfi_result.shp3``).
    rounds : int
        Each round runs the four one after the other; the ratios are of the medians.

    Returns
    -------
    dict
        Per round, as lists: ``in_process_s`` (the solver), ``stage_s`` (the stage function
        the CLI and the workflow call), ``cli_s``, ``workflow_job_s`` (the job's own
        benchmark file) and ``workflow_s`` (the whole snakemake call), the CPU times
        ``stage_cpu_s`` and ``cli_cpu_s`` and the sums of each run's
        γ-step wall times ``*_steps_s``; the median ``*_median_s`` of each. Per face
        (``cli``, ``workflow_job``): ``<face>_ratio`` (its median wall time over the
        stage's), ``<face>_paired_ratio`` (the median of the per-round ratios),
        ``cli_cpu_ratio``, ``<face>_solver_ratio`` (over the solver's median) and
        ``<face>_outside_steps_s`` (median wall time outside the γ steps; also
        ``stage_outside_steps_s``); evaluations per step of each face (last round).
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
    for key in [k for k in out if k.endswith("_s")]:
        out[key[: -len("_s")] + "_median_s"] = float(np.median(out[key]))
    base, solver = out["stage_median_s"], out["in_process_median_s"]
    faces = [("cli", "spharm-mech simulate")]
    if "workflow_job_s" in out:
        faces.append(("workflow_job", "workflow job simulate_vf"))
    line = (
        f"VFI run gamma 2 -> 20 (L=36) as a user runs it, medians of {rounds} interleaved "
        f"rounds: the stage in process {base:.1f} s (the solver alone {solver:.1f} s, "
        f"evaluations {out['in_process_evaluations']})"
    )
    for face, label in faces:
        wall = out[f"{face}_median_s"]
        out[f"{face}_ratio"] = wall / base
        out[f"{face}_solver_ratio"] = wall / solver
        # per round, against the stage of the same round: the machine's drift cancels
        paired = np.array(out[f"{face}_s"]) / np.array(out["stage_s"])
        out[f"{face}_paired_ratio"] = float(np.median(paired))
        # CPU time where it is measured whole: Snakemake's benchmark samples it (psutil),
        # which gave half the wall time for a one-thread job, so not for the job
        if f"{face}_cpu_median_s" in out:
            out[f"{face}_cpu_ratio"] = out[f"{face}_cpu_median_s"] / out["stage_cpu_median_s"]
        cpu = f", CPU time {out[f'{face}_cpu_ratio']:.2f}x" if f"{face}_cpu_ratio" in out else ""
        line += (
            f"; {label} {wall:.1f} s -> {out[f'{face}_ratio']:.2f}x the stage "
            f"(per round {out[f'{face}_paired_ratio']:.2f}x{cpu}), "
            f"{out[f'{face}_solver_ratio']:.2f}x the solver (evaluations "
            f"{out[f'{face}_evaluations']})"
        )
    for face in ["stage", *(face for face, _ in faces)]:
        # what is not a gamma step: start-up, imports, reading, the map, writing
        out[f"{face}_outside_steps_s"] = float(
            np.median(np.array(out[f"{face}_s"]) - np.array(out[f"{face}_steps_s"]))
        )
    if "workflow_s" in out:
        line += f"; the whole snakemake call {out['workflow_median_s']:.1f} s"
    print_line(line)
    print_line(
        "  outside the gamma steps (start-up, imports, reading, the map, writing; medians): "
        + ", ".join(
            f"{name} {out[f'{face}_outside_steps_s']:.1f} s"
            for face, name in [("stage", "stage in process"), *faces]
        )
    )
    job = out.get("workflow_job_s", [float("nan")] * rounds)
    rows = ", ".join(
        f"{a:.1f}/{b:.1f}/{c:.1f}/{d:.1f}"
        for a, b, c, d in zip(out["in_process_s"], out["stage_s"], out["cli_s"], job, strict=True)
    )
    print_line(f"  rounds (solver / stage in process / CLI / workflow job, s): {rows}")
    return out


def _one_round(shape, activity, shape_path: Path, data_dir: Path, work: Path, out: dict) -> dict:
    """The solver and the stage in process, one CLI run, one workflow run.

    Returns per face its wall time ``<face>_s``, CPU time ``<face>_cpu_s`` (stage and CLI)
    and the sum of its γ steps' own wall times ``<face>_steps_s`` (s).
    """
    import resource

    from spharm_mech.mechanics.simulate import SimulationConfig, simulate
    from spharm_mech.stages.simulate import simulate_shape

    def children_cpu() -> float:
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        return usage.ru_utime + usage.ru_stime

    times = {}
    t0 = time.perf_counter()
    reports = simulate(shape, activity, SimulationConfig(), log=lambda line: None)
    times["in_process_s"] = time.perf_counter() - t0
    out["in_process_evaluations"] = [r.evaluations for r in reports]
    # what the CLI and the workflow script call, with the same (default) config
    t0, c0 = time.perf_counter(), time.process_time()
    summary = simulate_shape(shape_path, work / "stage", log=lambda line: None)
    times["stage_s"] = time.perf_counter() - t0
    times["stage_cpu_s"] = time.process_time() - c0
    out["stage_evaluations"], times["stage_steps_s"] = _steps(summary)

    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    cli = [sys.executable, "-m", "spharm_mech.cli", "simulate", str(shape_path)]
    t0, c0 = time.perf_counter(), children_cpu()
    done = subprocess.run([*cli, "-o", str(work / "cli")], capture_output=True, text=True, env=env)
    times["cli_s"] = time.perf_counter() - t0
    times["cli_cpu_s"] = children_cpu() - c0
    if done.returncode != 0:
        raise RuntimeError(f"spharm-mech simulate failed: {done.stderr.strip()[-500:]}")
    out["cli_evaluations"], times["cli_steps_s"] = _steps(_summary(work / "cli" / "summary.json"))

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
        out["workflow_job_evaluations"], times["workflow_job_steps_s"] = _steps(
            _summary(flow / "results" / "paper" / "vf" / "summary.json")
        )
    return times


def _summary(path: Path) -> dict:
    import json

    return json.loads(Path(path).read_text())


def _steps(summary: dict) -> tuple[list[int], float]:
    """A run's evaluations per γ step and the sum of the steps' own wall times (s)."""
    steps = summary["steps"]
    return [int(step["evaluations"]) for step in steps], float(
        sum(step["wall_time"] for step in steps)
    )
