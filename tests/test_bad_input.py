"""Bad input of issue 11: each case ends in one line ``spharm-mech: error: ...`` (exit 2)
naming the file or key, or in the right answer; never a traceback, NaN or partial output.

Every bad input is written here by hand; expected values are analytic.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from spharm_mech import cli
from spharm_mech.io.shp3 import write_shp3
from spharm_mech.surface.shape import SHShape

ROOT = Path(__file__).resolve().parents[1]
LMAX = 4
# real SH without Condon-Shortley phase, 4pi normalisation: y_1,1 = sqrt(3) sin(t) cos(p),
# y_1,-1 = sqrt(3) sin(t) sin(p), y_1,0 = sqrt(3) cos(t); flat index L^2 + L + K
R = 10.0


def sphere_coeffs(radius: float = R) -> np.ndarray:
    """((LMAX+1)^2, 3) coefficients of a sphere of ``radius`` um about the origin."""
    c = np.zeros(((LMAX + 1) ** 2, 3))
    c[3, 0] = c[1, 1] = c[2, 2] = radius / math.sqrt(3.0)
    return c


def write_shape(path: Path, coeffs: np.ndarray, fields: dict | None = None) -> Path:
    write_shp3(SHShape(coeffs, fields or {}), path, sidecar=False)
    return path


def run(argv: list[str], capsys) -> tuple[int, str, str]:
    """``spharm-mech ARGV`` in process: exit status, stdout, stderr."""
    rc = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def assert_one_line_error(rc: int, err: str, *needles: str) -> None:
    lines = err.strip().splitlines()
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].startswith("spharm-mech: error: "), err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


# ------------------------------------------------------------------ degenerate shapes
def _zero(c):
    return np.zeros_like(c)


def _point(c):
    out = np.zeros_like(c)
    out[0] = [1.0, 2.0, 3.0]  # only c00: every theta, phi maps to one point
    return out


def _disc(c):
    out = c.copy()
    out[2, 2] = 0.0  # z = 0: a flat disc of radius R
    return out


def _huge(c):
    return c * 1e300


DEGENERATE = {
    "zero": (_zero, "zero surface area"),
    "point": (_point, "zero surface area"),
    "disc": (_disc, "flat"),
    "huge": (_huge, "overflows"),
}


@pytest.mark.parametrize("kind", list(DEGENERATE))
@pytest.mark.parametrize("command", ["measure", "export", "simulate", "align", "plot"])
def test_degenerate_shape_is_refused_at_load_time(tmp_path, capsys, kind, command):
    make, needle = DEGENERATE[kind]
    shape = write_shape(tmp_path / f"{kind}.shp3", make(sphere_coeffs()))
    out = tmp_path / "out"
    argv = {
        "measure": ["measure", shape, "--json"],
        "export": ["export", shape, "-o", out / "mesh.vtk"],
        "simulate": ["simulate", shape, "-o", out],
        "align": ["align", shape, "-o", out / "a.shp3"],
        "plot": ["plot", shape, "-o", out],
    }[command]
    rc, stdout, err = run(argv, capsys)
    assert_one_line_error(rc, err, f"{kind}.shp3", "degenerate shape", needle)
    assert stdout == "" and not out.exists()


def test_measure_json_of_a_sphere_is_strict_json_with_the_analytic_values(tmp_path, capsys):
    shape = write_shape(tmp_path / "s.shp3", sphere_coeffs())
    rc, out, _ = run(["measure", shape, "--json"], capsys)
    assert rc == 0

    def refuse(name):
        raise AssertionError(f"bare {name} in the JSON")

    data = json.loads(out, parse_constant=refuse)
    assert data["area"] == pytest.approx(4 * math.pi * R**2, rel=1e-9)
    assert data["volume"] == pytest.approx(4 / 3 * math.pi * R**3, rel=1e-9)


def test_measure_json_writes_null_for_an_undefined_value(tmp_path, capsys, monkeypatch):
    # no degenerate shape gets this far any more; force an undefined measure
    from spharm_mech.surface.geometry import SurfaceGeometry

    shape = write_shape(tmp_path / "s.shp3", sphere_coeffs())
    real = SurfaceGeometry.measures
    monkeypatch.setattr(
        SurfaceGeometry, "measures", lambda self: {**real(self), "willmore": float("nan")}
    )
    rc, out, _ = run(["measure", shape, "--json"], capsys)
    assert rc == 0 and "NaN" not in out
    assert json.loads(out)["willmore"] is None


def test_a_directory_given_as_shape_file_says_so(tmp_path, capsys):
    folder = tmp_path / "results"
    folder.mkdir()
    rc, _, err = run(["measure", folder], capsys)
    assert_one_line_error(rc, err, str(folder), "is a directory")


def test_degenerate_shape_from_the_console_has_no_traceback(tmp_path):
    shape = write_shape(tmp_path / "zero.shp3", np.zeros(((LMAX + 1) ** 2, 3)))
    res = subprocess.run(
        [sys.executable, "-m", "spharm_mech.cli", "measure", str(shape), "--json"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.strip().splitlines() == [
        f"spharm-mech: error: {shape}: degenerate shape: zero surface area (all x, y, z "
        "coefficients but c00 are zero: a point)"
    ]


# ------------------------------------------------------------------ simulation configs
@pytest.fixture(scope="module")
def canonical_shape(tmp_path_factory) -> Path:
    """A small canonical shape with the genes of the default event (dl, hkb)."""
    from spharm_mech.synthetic.embryo import synthetic_embryo

    path = tmp_path_factory.mktemp("shape") / "embryo.shp3"
    write_shp3(synthetic_embryo(lmax=8, n_nuclei=500, seed=0).shape, path)
    return path


@pytest.mark.parametrize(
    "text, needles",
    [
        ("events: []\n", ["events must be a non-empty list"]),
        ("membrane_gap: -1\n", ["membrane_gap must be a number >= 0", "-1"]),
        ("lmax_fit: -2\n", ["lmax_fit must be an integer >= 1"]),
        ("solver:\n  algorithm: LD_FOO\n", ["solver", "algorithm 'LD_FOO'", "LD_LBFGS"]),
        ("gamma_steps: [.nan, 20]\n", ["gamma_steps[0] must be a finite number", "nan"]),
        ("gamma_steps: [2, .inf]\n", ["gamma_steps[1] must be a finite number"]),
        ("gamma_steps: [0, 2]\n", ["gamma_steps must be a number > 0"]),
        ("material:\n  young_modulus: .nan\n", ["material", "young_modulus", "finite"]),
        ("solver:\n  max_evaluations: 0\n", ["max_evaluations must be an integer >= 1"]),
        ("stiffness_ratio: .nan\n", ["stiffness_ratio must be a finite number"]),
        (
            "events:\n  - {name: vf, kind: dorsal_band, band_cells: .nan}\n",
            ["events[0]: band_cells must be a finite number"],
        ),
    ],
)
def test_bad_simulation_config_is_one_line_naming_file_and_key(
    tmp_path, capsys, canonical_shape, text, needles
):
    config = tmp_path / "sim.yaml"
    config.write_text(text)
    out = tmp_path / "run"
    rc, _, err = run(["simulate", canonical_shape, "--config", config, "-o", out], capsys)
    assert_one_line_error(rc, err, str(config), *needles)
    assert not out.exists()


def test_config_without_events_key_still_gets_the_default_event():
    from spharm_mech.mechanics.config import simulation_from_dict

    _, events = simulation_from_dict({"gamma_steps": [2.0]})
    assert [(e.name, e.kind) for e in events] == [("vf", "dorsal_band")]


def test_workflow_config_with_nan_gamma_fails_at_dry_run(tmp_path):
    import shutil

    import yaml

    work = tmp_path / "wf"
    shutil.copytree(ROOT / "config", work / "config")
    overlay = work / "nan.yaml"
    overlay.write_text(yaml.safe_dump({"simulation": {"gamma_steps": [2.0, float("nan")]}}))
    assert ".nan" in overlay.read_text()  # what a user would write
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "snakemake",
            "-n",
            "--snakefile",
            str(ROOT / "Snakefile"),
            "--directory",
            str(work),
            "--cores",
            "1",
            "--configfile",
            str(ROOT / "config" / "test.yaml"),
            str(overlay),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    message = res.stdout + res.stderr
    assert res.returncode != 0
    assert "simulation.gamma_steps[1]: must be a finite number, got nan" in message, message[-2000:]
    assert "gammanan" not in message


def test_check_finite_walks_nested_config():
    from spharm_mech.workflow_config import WorkflowConfigError, check_finite

    check_finite({"a": [1.0, {"b": 2}], "c": "nan"})  # a string "nan" is not a number here
    with pytest.raises(WorkflowConfigError, match=r"^scenarios\.vf\.events\[0\]\.gamma: "):
        check_finite({"scenarios": {"vf": {"events": [{"gamma": float("inf")}]}}}, "")
