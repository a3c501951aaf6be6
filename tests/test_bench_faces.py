"""The faces bench's arithmetic: ratios, per-round ratios and time outside the γ steps from
given per-round times (the runs themselves are `spharm-mech bench --stage faces`)."""

from __future__ import annotations

import pytest

import spharm_mech.bench.faces as faces


def test_ratios_and_time_outside_the_steps(monkeypatch, tmp_path):
    rounds = iter([(10.0, 11.0, 12.0), (20.0, 21.0, 26.0), (12.0, 14.0, 13.0)])

    def one_round(shape, activity, shape_path, data_dir, work, out):
        stage, cli, job = next(rounds)
        out.update(in_process_evaluations=[1], cli_evaluations=[1], workflow_job_evaluations=[1])
        return {
            "in_process_s": stage - 1.0,
            "stage_s": stage,
            "stage_cpu_s": stage,
            "stage_steps_s": stage - 3.0,
            "cli_s": cli,
            "cli_cpu_s": cli,
            "cli_steps_s": stage - 3.0,
            "workflow_s": job + 4.0,
            "workflow_job_s": job,
            "workflow_job_steps_s": stage - 3.0,
        }

    monkeypatch.setattr(faces, "_one_round", one_round)
    monkeypatch.setattr("spharm_mech.bench.mechanics.vfi_problem", lambda data_dir: (None, None))
    monkeypatch.setattr("spharm_mech.io.shp3.write_shp3", lambda shape, path: path)
    out = faces.bench_faces(tmp_path, rounds=3, print_line=lambda line: None)
    # medians: stage 12, CLI 14, job 13; solver 11
    assert out["cli_ratio"] == pytest.approx(14 / 12)
    assert out["workflow_job_ratio"] == pytest.approx(13 / 12)
    assert out["cli_solver_ratio"] == pytest.approx(14 / 11)
    # per round: CLI 1.1, 1.05, 14/12 -> median 1.1; job 1.2, 1.3, 13/12 -> median 1.2
    assert out["cli_paired_ratio"] == pytest.approx(1.1)
    assert out["workflow_job_paired_ratio"] == pytest.approx(1.2)
    assert out["cli_cpu_ratio"] == pytest.approx(14 / 12) and "workflow_job_cpu_ratio" not in out
    assert out["stage_outside_steps_s"] == pytest.approx(3.0)
    assert out["cli_outside_steps_s"] == pytest.approx(4.0)  # 4, 4, 5
    assert out["workflow_job_outside_steps_s"] == pytest.approx(5.0)  # 5, 9, 4
