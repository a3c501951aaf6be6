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


# ------------------------------------------------------------------ gene aliases
def _field_on_sphere(tag_values: dict[str, float]) -> dict[str, np.ndarray]:
    """Fields that are c00 + (L=1) gradients: value a + b*z/R (b given per tag)."""
    n = (LMAX + 1) ** 2
    out = {}
    for tag, b in tag_values.items():
        f = np.zeros(n)
        f[0] = 1.0
        f[2] = b  # y_1,0 ~ cos(theta): highest where z is
        out[tag] = f
    return out


def test_align_takes_the_gene_alias_like_the_activity_maps(tmp_path, capsys):
    c = sphere_coeffs()
    c[3, 0] *= 1.5  # an ellipsoid, long along x, so the pose is defined
    c[1, 1] *= 1.1
    shape = write_shape(tmp_path / "s.shp3", c, _field_on_sphere({"sna__6": 0.5, "Dfd__6": 0.1}))
    out = tmp_path / "a.shp3"
    rc, _, err = run(["align", shape, "-o", out, "--ventral-field", "sna"], capsys)
    assert rc == 0, err
    from spharm_mech.io.shp3 import read_shp3

    aligned = read_shp3(out)
    # sna is highest at +z in the input; ventral is -z in the canonical frame
    g = aligned.grid()
    z = g.synthesize(aligned.coeffs[:, 2])
    sna = g.synthesize(aligned.fields["sna__6"])
    assert np.corrcoef(z.ravel(), sna.ravel())[0, 1] < -0.9
    rc, _, err = run(["align", shape, "-o", tmp_path / "b.shp3", "--ventral-field", "snoo"], capsys)
    assert_one_line_error(rc, err, "s.shp3", "no field 'snoo'", "sna__6")


def test_from_points_alignment_fields_take_aliases():
    from spharm_mech.errors import InputError
    from spharm_mech.fit.pipeline import resolve_field

    names = ["sna__6", "twi__6", "Dfd__6", "dorsal__6"]
    assert resolve_field(names, "snail", ("sna",), "d-v") == "sna__6"
    assert resolve_field(names, "dl", ("sna",), "d-v") == "dorsal__6"
    assert resolve_field(names, "Dfd__6", ("Dfd",), "a-p") == "Dfd__6"
    with pytest.raises(InputError, match="a-p axis: no field 'eve'"):
        resolve_field(names, "eve", ("Dfd",), "a-p")


def test_plot_takes_the_gene_alias(tmp_path, capsys):
    shape = write_shape(tmp_path / "s.shp3", sphere_coeffs(), _field_on_sphere({"sna__6": 0.5}))
    rc, _, err = run(
        ["plot", shape, "-o", tmp_path / "fig", "--field", "sna", "--level", "2"], capsys
    )
    assert rc == 0, err
    assert (tmp_path / "fig" / "map_sna.png").stat().st_size > 0
    rc, _, err = run(["plot", shape, "-o", tmp_path / "fig2", "--field", "eve"], capsys)
    assert_one_line_error(rc, err, "s.shp3", "no field 'eve'")
    assert not (tmp_path / "fig2").exists()


# ------------------------------------------------------------------ point clouds
def _ellipsoid_points(n: int, axes=(250.0, 90.0, 90.0), seed: int = 0) -> np.ndarray:
    u = np.random.default_rng(seed).normal(size=(n, 3))
    return u / np.linalg.norm(u, axis=1)[:, None] * np.asarray(axes)


def _write_points(path: Path, xyz: np.ndarray, header: str = "x,y,z") -> Path:
    np.savetxt(path, xyz, delimiter=",", header=header, comments="", fmt="%.6f")
    return path


def test_two_embryos_in_one_file_are_refused_with_the_cluster_sizes(tmp_path, capsys):
    one = _ellipsoid_points(1500)
    two = _ellipsoid_points(900, seed=1) + [1000.0, 0.0, 0.0]
    src = _write_points(tmp_path / "two.csv", np.vstack([one, two]))
    out = tmp_path / "s.shp3"
    rc, _, err = run(["from-points", src, "-o", out, "--no-align"], capsys)
    assert_one_line_error(rc, err, "two.csv", "2 separate clusters", "1500, 900 points")
    assert not out.exists()


def test_one_embryo_with_a_few_stray_points_is_one_cluster():
    from spharm_mech.io.points import cluster_sizes

    xyz = np.vstack([_ellipsoid_points(2000), [[900.0, 0, 0], [901.0, 0, 0]]])
    sizes, link = cluster_sizes(xyz)
    assert sizes.tolist() == [2000, 2]  # the stray pair is its own group, and small
    assert 0 < link < 100


def test_nan_row_is_reported_by_file_line_counting_header_and_blank_lines(tmp_path, capsys):
    lines = ["x,y,z,sna"] + [f"{x:.4f},{y:.4f},{z:.4f},1" for x, y, z in _ellipsoid_points(300)]
    lines.insert(4, "")  # a blank line 5: pandas skips it
    lines[9] = "1.0,nan,2.0,1"  # file line 10
    lines[12] = "1.0,2.0,3.0,"  # file line 13: an empty gene cell
    src = tmp_path / "p.csv"
    src.write_text("\n".join(lines) + "\n")
    rc, _, err = run(["from-points", src, "-o", tmp_path / "s.shp3"], capsys)
    assert_one_line_error(rc, err, "p.csv", "NaN/inf or empty coordinates", "first at line 10")
    lines[9] = "1.0,0.0,2.0,1"
    src.write_text("\n".join(lines) + "\n")
    rc, _, err = run(["from-points", src, "-o", tmp_path / "s.shp3"], capsys)
    assert_one_line_error(rc, err, "p.csv", "gene column 'sna'", "first at line 13")
    lines[12] = "abc,2.0,3.0,1"
    src.write_text("\n".join(lines) + "\n")
    rc, _, err = run(["from-points", src, "-o", tmp_path / "s.shp3"], capsys)
    assert_one_line_error(rc, err, "p.csv:13:", "non-numeric value 'abc'")


def test_needle_cloud_says_the_surface_did_not_close_and_suggests_a_spacing(tmp_path, capsys):
    # 500 um long, 8 um thick: the default grid (extent/200 = 2.5 um) spans it 3 times
    src = _write_points(tmp_path / "needle.csv", _ellipsoid_points(3000, (250.0, 4.0, 4.0)))
    out = tmp_path / "s.shp3"
    rc, _, err = run(["from-points", src, "-o", out, "--lmax", "4"], capsys)
    assert_one_line_error(
        rc, err, "needle.csv", "could not close the surface at spacing 2.5 um", "--spacing 0.8"
    )
    assert "holes" not in err and not out.exists()


def test_very_elongated_surface_is_one_line_not_a_traceback(tmp_path, capsys):
    src = _write_points(tmp_path / "rod.csv", _ellipsoid_points(3000, (250.0, 15.0, 15.0)))
    rc, _, err = run(["from-points", src, "-o", tmp_path / "s.shp3", "--lmax", "4"], capsys)
    assert_one_line_error(rc, err, "rod.csv", "could not map the surface onto the sphere", ":1)")


# ------------------------------------------------------------------ compare-tracks
@pytest.fixture(scope="module")
def small_embryo(tmp_path_factory) -> tuple[Path, Path]:
    """A small embryo shape (reference = deformed: zero simulated flow) and an identity
    transform file."""
    from spharm_mech.synthetic.embryo import synthetic_embryo

    folder = tmp_path_factory.mktemp("embryo")
    write_shp3(synthetic_embryo(lmax=8, n_nuclei=300, seed=0).shape, folder / "e.shp3")
    identity = folder / "identity.json"
    identity.write_text(json.dumps({"rotation": np.eye(3).tolist(), "translation": [0, 0, 0]}))
    return folder / "e.shp3", identity


def _tracks(path: Path, shape_path: Path, outside: tuple[int, ...] = (), frames=False) -> Path:
    """Three plain tracks on the surface (two time points, 1 um/min along x); the tracks
    in ``outside`` sit 50 % beyond it."""
    from spharm_mech.io.shp3 import read_shp3

    p = read_shp3(shape_path).positions(np.array([1.0, 1.3, 2.0]), np.array([0.5, 0.9, 2.0]))
    rows = ["TRACK_ID,FRAME,POSITION_X,POSITION_Y,POSITION_Z" if frames else "track_id,t,x,y,z"]
    for k in range(3):
        q = p[k] * (1.5 if k in outside else 1.0)
        rows += [f"{k},{t},{q[0] + t},{q[1]},{q[2]}" for t in (0, 5)]
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize(
    "options, needles",
    [
        (["--minutes-per-unit", "0"], ["minutes_per_unit (--minutes-per-unit)", "> 0", "0.0"]),
        (["--minutes-per-unit", "-2"], ["minutes_per_unit", "-2.0"]),
        (["--minutes-per-unit", "nan"], ["minutes_per_unit", "nan"]),
        (["--t0", "5", "--t1", "0"], ["t1 (--t1) = 0 must be after t0 (--t0) = 5"]),
        (["--n-boot", "-1"], ["n_boot (--n-boot) must be an integer >= 0"]),
        (["--dt-sim", "0"], ["dt_sim (--dt-sim)"]),
        (["--max-distance", "-1"], ["max_distance (--max-distance)"]),
    ],
)
def test_bad_comparison_options_are_one_line_and_write_nothing(
    tmp_path, capsys, small_embryo, options, needles
):
    shape, identity = small_embryo
    tracks = _tracks(tmp_path / "t.csv", shape)
    out = tmp_path / "cmp"
    argv = ["compare-tracks", shape, shape, tracks, "-o", out, "--t0", "0", "--t1", "5"]
    rc, _, err = run([*argv, "--transform", identity, *options], capsys)
    assert_one_line_error(rc, err, *needles)
    assert not out.exists()


def test_compare_tracks_with_a_single_usable_track_writes_its_figures(
    tmp_path, capsys, small_embryo
):
    shape, identity = small_embryo
    tracks = _tracks(tmp_path / "t.csv", shape, outside=(1, 2))
    out = tmp_path / "cmp"
    argv = ["compare-tracks", shape, shape, tracks, "-o", out, "--t0", "0", "--t1", "5"]
    rc, _, err = run([*argv, "--transform", identity, "--n-boot", "10"], capsys)
    assert rc == 0, err
    report = json.loads((out / "report.json").read_text())
    assert report["tracks_used"] == 3 and report["tracks_far_from_surface"] == 2
    assert (out / "flow.png").stat().st_size > 0


def test_compare_tracks_with_too_few_tracks_and_no_transform_asks_for_one(
    tmp_path, capsys, small_embryo
):
    """Registration by shape alone from a handful of points (3 tracks, 6 points): one line."""
    shape, _ = small_embryo
    tracks = _tracks(tmp_path / "t.csv", shape)
    out = tmp_path / "cmp"
    argv = ["compare-tracks", shape, shape, tracks, "-o", out, "--t0", "0", "--t1", "5"]
    rc, _, err = run([*argv, "--n-boot", "5"], capsys)
    assert_one_line_error(rc, err, "observed points to register by shape", "--transform")
    assert not out.exists()


def test_flow_figure_of_one_point(tmp_path):
    from spharm_mech.analysis.plots import figure_flow

    pos = np.array([[100.0, 20.0, 60.0]])
    vec = np.array([[0.5, 0.0, -0.2]])
    figure_flow(tmp_path / "flow.png", pos, [("observed", vec), ("simulated", vec * 0)])
    assert (tmp_path / "flow.png").stat().st_size > 0


def test_frames_only_assumption_is_printed_on_stderr(tmp_path, capsys, small_embryo):
    shape, identity = small_embryo
    tracks = _tracks(tmp_path / "t.csv", shape, frames=True)
    out = tmp_path / "cmp"
    argv = ["compare-tracks", shape, shape, tracks, "-o", out, "--t0", "0", "--t1", "5"]
    rc, stdout, err = run([*argv, "--frames", "--transform", identity, "--n-boot", "5"], capsys)
    if rc == 2 and "--scale" in err:  # TrackMate without units: the length scale is asked for
        rc, stdout, err = run(
            [*argv, "--frames", "--transform", identity, "--n-boot", "5", "--scale", "1"], capsys
        )
    assert rc == 0, err
    assert "assuming 1 min per frame" in err and "assuming" not in stdout
    assert "assuming 1 min per frame" in (out / "report.json").read_text()


def test_workflow_script_prints_bad_input_as_one_line(tmp_path, small_embryo):
    """What a samples-table tracks file with bad content gives in a job: one line, no
    traceback, in the log and on the console."""
    shape, identity = small_embryo
    tracks = tmp_path / "bad.csv"
    tracks.write_text("track_id,t,x,y,z\n1,0,1,2,3\n1,zero,1,2,3\n")
    log = tmp_path / "job.log"
    res = subprocess.run(
        [
            sys.executable,
            str(ROOT / "workflow" / "scripts" / "compare_tracks.py"),
            str(shape),
            str(shape),
            str(tracks),
            "-o",
            str(tmp_path / "cmp"),
            "--t0",
            "0",
            "--t1",
            "5",
            "--transform",
            str(identity),
            "--log",
            str(log),
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("spharm-mech: error: "), res.stderr
    assert "bad.csv" in lines[0] and "Traceback" not in log.read_text()
    assert lines[0] in log.read_text()


def test_unreadable_transform_leaves_no_comparison_folder(tmp_path, capsys, small_embryo):
    shape, _ = small_embryo
    tracks = _tracks(tmp_path / "t.csv", shape)
    folder = tmp_path / "not_a_file.json"
    folder.mkdir()
    out = tmp_path / "cmp"
    argv = ["compare-tracks", shape, shape, tracks, "-o", out, "--t0", "0", "--t1", "5"]
    rc, _, err = run([*argv, "--transform", folder], capsys)
    assert_one_line_error(rc, err, "not_a_file.json")
    assert not out.exists()


@pytest.mark.parametrize("command", ["from-points", "simulate"])
def test_a_directory_given_as_input_file_says_so(tmp_path, capsys, canonical_shape, command):
    folder = tmp_path / "inputs"
    folder.mkdir()
    argv = {
        "from-points": ["from-points", folder, "-o", tmp_path / "s.shp3"],
        "simulate": ["simulate", canonical_shape, "--config", folder, "-o", tmp_path / "run"],
    }[command]
    rc, _, err = run(argv, capsys)
    assert_one_line_error(rc, err, str(folder), "is a directory")


def test_activity_maps_and_commands_share_one_alias_rule():
    from spharm_mech.activity.signals import find_gene_field
    from spharm_mech.errors import InputError
    from spharm_mech.genes import find_field

    shape = SHShape(sphere_coeffs(), _field_on_sphere({"sna__6": 0.5, "dorsal__6": 0.1}))
    for gene in ("sna", "snail", "sna__6", "dl", "dorsal"):
        assert find_gene_field(shape, gene) == find_field(gene, shape.fields)
    for rule in (lambda g: find_gene_field(shape, g), lambda g: find_field(g, shape.fields)):
        with pytest.raises(InputError, match="no field 'twi'"):
            rule("twi")


@pytest.mark.parametrize(
    "data, key",
    [
        ({"mirror": "maybe"}, "mirror"),
        ({"legacy_stiffness": 1}, "legacy_stiffness"),
        ({"solver": {"precondition": "no"}}, "precondition"),
    ],
)
def test_a_switch_that_is_not_a_boolean_is_refused(data, key):
    """A YAML string or number given for a true/false key is named, not read as truthy."""
    from spharm_mech.errors import InputError
    from spharm_mech.mechanics.config import simulation_from_dict

    with pytest.raises(InputError, match=f"run.yaml.*{key} must be true or false, got"):
        simulation_from_dict(data, where="run.yaml")
