"""One wrapper per stage under both faces: each rule's script calls one function of
spharm_mech.stages, the one a ``spharm-mech`` sub-command calls too, and both faces give
the same files (README, "What each face exposes"). By hand a script *is* its sub-command.

The script side of a comparison runs as its rule's job would (``run_as_rule``: a
``snakemake`` object injected), so what the rule passes is what is checked.
"""

from __future__ import annotations

import ast
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from _workflow_helpers import run_as_rule

from spharm_mech.conventions import coefficient_index
from spharm_mech.io.shp3 import write_shp3
from spharm_mech.surface.shape import SHShape

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "workflow" / "scripts"
CLI = ROOT / "spharm_mech" / "cli"  # the package: one module per group of sub-commands
CONFIG_MODULE = "spharm_mech.stages.config"  # parameter dataclasses, not stage functions

#: Scripts that do not (yet) call a stage function the command line exposes, and why.
KNOWN_GAPS: dict[str, str] = {}


def rule_scripts() -> dict[str, set[str]]:
    """Script name -> the rules that run it (from ``script:`` in workflow/rules/*.smk)."""
    out: dict[str, set[str]] = {}
    for smk in sorted((ROOT / "workflow" / "rules").glob("*.smk")):
        rule = None
        for line in smk.read_text().splitlines():
            m = re.match(r"\s*rule\s*(\w*)\s*:", line) or re.match(r"\s+f?\"(simulate_)", line)
            if m:
                rule = m.group(1) or "(unnamed)"
            m = re.search(r"\"\.\./scripts/(\w+)\.py\"", line)
            if m:
                out.setdefault(m.group(1), set()).add(f"{smk.name}:{rule}")
    return out


def stage_calls(path: Path) -> list[tuple[str, str]]:
    """``(module, function)`` of every call, in ``path``, of a name imported from
    ``spharm_mech.stages.<module>`` (the parameter dataclasses of stages.config excepted)."""
    tree = ast.parse(path.read_text())
    imported = {}
    for node in ast.walk(tree):
        module = node.module if isinstance(node, ast.ImportFrom) else None
        if (module or "").startswith("spharm_mech.stages.") and module != CONFIG_MODULE:
            for alias in node.names:
                imported[alias.asname or alias.name] = (module, alias.name)
    calls = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            if node.func.id in imported:
                calls.append(imported[node.func.id])
    return calls


def cli_stage_calls() -> set[tuple[str, str]]:
    """The stage functions the sub-commands call, over every module of the CLI package."""
    return {call for path in sorted(CLI.glob("*.py")) for call in stage_calls(path)}


def test_the_cli_package_calls_the_stage_functions_of_its_sub_commands():
    calls = cli_stage_calls()
    sweep = {("spharm_mech.stages.sweep", name) for name in ("run_point", "gather_sweep")}
    assert sweep <= calls
    assert ("spharm_mech.stages.shapes", "measure_shape") in calls and len(calls) >= 20, calls


def test_every_rule_runs_a_script_that_exists():
    scripts = rule_scripts()
    assert len(scripts) >= 15, scripts
    missing = [name for name in scripts if not (SCRIPTS / f"{name}.py").is_file()]
    assert not missing


@pytest.mark.parametrize("name", sorted(rule_scripts()))
def test_each_rule_script_calls_exactly_one_stage_function_the_cli_calls_too(name):
    calls = stage_calls(SCRIPTS / f"{name}.py")
    cli = cli_stage_calls()
    if name in KNOWN_GAPS:
        # still a gap? (when it is closed, drop it from KNOWN_GAPS)
        assert len(calls) != 1 or calls[0] not in cli, f"{name}: no longer a gap"
        return
    assert len(calls) == 1, f"{name}.py calls {calls}"
    assert calls[0] in cli, f"{name}.py calls {calls[0]}, which no spharm-mech sub-command calls"


def dispatch_by_name(source: str) -> list[str]:
    """Modules imported from spharm_mech whose members ``source`` looks up with getattr."""
    tree = ast.parse(source)
    modules = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("spharm_mech"):
            modules.update(alias.asname or alias.name for alias in node.names)
        elif isinstance(node, ast.Import):
            modules.update(a.asname or a.name for a in node.names if a.name.startswith("spharm"))
    return [
        node.args[0].id
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id == "getattr"
        and node.args
        and isinstance(node.args[0], ast.Name)
        and node.args[0].id in modules
    ]


def test_scripts_call_stage_functions_directly_not_by_name():
    for path in SCRIPTS.glob("*.py"):
        assert not dispatch_by_name(path.read_text()), path.name
    # what it refuses: the dispatch the comparison scripts had
    old = "def run():\n    from spharm_mech.stages import analysis\n    getattr(analysis, name)()"
    assert dispatch_by_name(old) == ["analysis"]


#: Most lines a rule's script may have, docstring included: a call of one stage
#: function under Snakemake, its sub-command by hand (issue 12: "about 30 lines or fewer").
MAX_SCRIPT_LINES = 35

#: Options only the script face has (workflow/scripts/_common.py: script_parser).
SCRIPT_FACE_OPTIONS = {"--threads", "--log"}


@pytest.mark.parametrize("name", sorted(rule_scripts()))
def test_rule_scripts_are_short(name):
    lines = len((SCRIPTS / f"{name}.py").read_text().splitlines())
    assert lines <= MAX_SCRIPT_LINES, f"{name}.py: {lines} lines"


def script_command(path: Path) -> str | None:
    """The ``spharm-mech`` sub-command a script is by hand: the string argument of its
    module-level ``run_script(__doc__, "<sub-command>", _smk, globals())``."""
    for node in ast.parse(path.read_text()).body:
        call = node.value if isinstance(node, ast.Expr) else None
        if isinstance(call, ast.Call) and getattr(call.func, "id", None) == "run_script":
            command = call.args[1] if len(call.args) > 1 else None
            if isinstance(command, ast.Constant) and isinstance(command.value, str):
                return command.value
    return None


def imported_modules(path: Path) -> set[str]:
    """Top-level names of the modules ``path`` imports."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module.split(".")[0])
    return names


def listed_options(argv: list) -> set[str]:
    """The ``--xxx`` option strings ``argv --help`` lists (its lines ``  -o X, --output X``)."""
    res = subprocess.run([*map(str, argv), "--help"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    listed = [
        re.split(r"\s{2,}", line.strip())[0]
        for line in res.stdout.splitlines()
        if line.startswith("  -")
    ]
    return {option for text in listed for option in re.findall(r"--[a-z][\w-]*", text)}


@pytest.mark.parametrize("name", sorted(rule_scripts()))
def test_by_hand_each_rule_script_is_its_sub_command(name):
    """``python <script>.py --help`` lists the options of ``spharm-mech <sub-command>``,
    plus --threads and --log: the script's face is the sub-command's parser, not one of
    its own."""
    path = SCRIPTS / f"{name}.py"
    command = script_command(path)
    assert command, f"{name}.py: no run_script(__doc__, '<sub-command>', _smk, globals())"
    assert "argparse" not in imported_modules(path), f"{name}.py builds a parser of its own"
    cli_options = listed_options([sys.executable, "-m", "spharm_mech.cli", command])
    script_options = listed_options([sys.executable, path])
    assert "--help" in cli_options and len(cli_options) >= 2, cli_options
    assert script_options - SCRIPT_FACE_OPTIONS == cli_options, name


def test_the_rule_parser_finds_named_and_generated_rules():
    scripts = rule_scripts()
    assert "reconstruct.smk:reconstruct_shape" in scripts["reconstruct"]
    assert any("simulate" in rule for rule in scripts["simulate"])
    assert scripts["export_mesh"] >= {"export.smk:export_shape", "export.smk:export_step"}


# -- both faces write the same files -------------------------------------------------------
def sphere(radius: float, lmax: int = 3) -> SHShape:
    """x = r sinθ cosφ, y = r sinθ sinφ, z = r cosθ: degree 1 (4π: coefficient r/√3)."""
    co = np.zeros(((lmax + 1) ** 2, 3))
    co[coefficient_index(1, 1), 0] = radius / np.sqrt(3.0)
    co[coefficient_index(1, -1), 1] = radius / np.sqrt(3.0)
    co[coefficient_index(1, 0), 2] = radius / np.sqrt(3.0)
    return SHShape(co)


def cli(*args) -> subprocess.CompletedProcess:
    res = subprocess.run(
        [sys.executable, "-m", "spharm_mech.cli", *map(str, args)], capture_output=True, text=True
    )
    assert res.returncode == 0, res.stderr
    return res


@pytest.fixture(scope="module")
def inflated(tmp_path_factory):
    """A sphere of radius 10 µm and the same material points inflated to 12 µm."""
    tmp = tmp_path_factory.mktemp("inflated")
    return write_shp3(sphere(10.0), tmp / "ref.shp3"), write_shp3(sphere(12.0), tmp / "def.shp3")


def test_export_writes_the_displacement_like_the_workflow(inflated, tmp_path, monkeypatch):
    import meshio

    ref, deformed = inflated
    cli(
        "export",
        deformed,
        "-o",
        tmp_path / "cli.vtk",
        "--level",
        2,
        "--reference",
        ref,
        "--no-mirror",
    )
    run_as_rule(
        monkeypatch,
        "export_mesh",
        input={"shape": deformed, "reference": ref},
        output={"mesh": tmp_path / "wf.vtk"},
        params={"level": 2, "mirror": False},
    )
    assert (tmp_path / "cli.vtk").read_bytes() == (tmp_path / "wf.vtk").read_bytes()
    data = meshio.read(tmp_path / "cli.vtk").point_data
    # every material point moved 2 µm outward
    np.testing.assert_allclose(data["displacement_normal"], 2.0, atol=1e-9)
    np.testing.assert_allclose(data["displacement_magnitude"], 2.0, atol=1e-9)


def test_measure_csv_is_the_workflow_table(inflated, tmp_path, monkeypatch):
    ref, _ = inflated
    cli("measure", ref, "--csv", tmp_path / "cli.csv")
    run_as_rule(monkeypatch, "measure", input={"shape": ref}, output={"table": tmp_path / "wf.csv"})
    assert (tmp_path / "cli.csv").read_text() == (tmp_path / "wf.csv").read_text()
    row = pd.read_csv(tmp_path / "cli.csv").iloc[0]
    assert row["area"] == pytest.approx(4 * np.pi * 100, rel=1e-10)
    assert row["volume"] == pytest.approx(4 / 3 * np.pi * 1000, rel=1e-10)


def test_steps_table_from_a_hand_written_summary(tmp_path, monkeypatch):
    summary = {
        "steps": [
            {
                "folder": "step00_gamma2",
                "gamma": 2.0,
                "energy": {"total": 1.5, "bending": 1.0},
                "volume_error": 1e-9,
                "evaluations": 12,
                "converged": True,
            },
            {
                "folder": "step01_gamma20",
                "gamma": 20.0,
                "energy": {"total": 7.25, "bending": 5.0},
                "volume_error": 2e-9,
                "evaluations": 40,
                "converged": False,
            },
        ]
    }
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    cli("steps-table", tmp_path / "summary.json", "-o", tmp_path / "cli.csv")
    run_as_rule(
        monkeypatch,
        "steps_table",
        input={"summary": tmp_path / "summary.json"},
        output={"table": tmp_path / "wf.csv"},
    )
    assert (tmp_path / "cli.csv").read_text() == (tmp_path / "wf.csv").read_text()
    table = pd.read_csv(tmp_path / "cli.csv")
    assert list(table["step"]) == ["step00_gamma2", "step01_gamma20"]
    assert list(table["energy_total"]) == [1.5, 7.25]
    assert list(table["evaluations"]) == [12, 40] and list(table["converged"]) == [True, False]
    assert table["max_membrane_penetration"].isna().all()  # not recorded: empty


def test_synthetic_noise_moves_the_points_by_sigma_and_is_seeded(tmp_path):
    args = ("--lmax", 8, "--n-nuclei", 400)
    cli("synthetic", "-o", tmp_path / "clean", *args)
    cli("synthetic", "-o", tmp_path / "noisy", *args, "--noise", 0.5)
    cli("synthetic", "-o", tmp_path / "again", *args, "--noise", 0.5)
    clean, noisy = (pd.read_csv(tmp_path / n / "nuclei.csv") for n in ("clean", "noisy"))
    assert (tmp_path / "noisy" / "nuclei.csv").read_text() == (
        tmp_path / "again" / "nuclei.csv"
    ).read_text()
    d = (noisy[["x", "y", "z"]] - clean[["x", "y", "z"]]).to_numpy()
    # ~1,200 gaussian draws of SD 0.5: the sample SD within 10 % (>5 standard errors)
    assert d.std() == pytest.approx(0.5, rel=0.1) and abs(d.mean()) < 0.05
    genes = [c for c in clean.columns if c not in "xyz"]
    assert genes and clean[genes].equals(noisy[genes])  # only the positions change
    assert (tmp_path / "clean" / "embryo.shp3").read_bytes() == (
        tmp_path / "noisy" / "embryo.shp3"
    ).read_bytes()


def test_synthetic_without_noise_equals_the_workflow_script(tmp_path, monkeypatch):
    cli("synthetic", "-o", tmp_path, "--lmax", 8, "--n-nuclei", 300)
    outputs = {"shape": tmp_path / "wf.shp3", "nuclei": tmp_path / "wf.csv"}
    params = {"synthetic": {"lmax": 8, "n_nuclei": 300}}
    run_as_rule(monkeypatch, "synthetic_embryo", output=outputs, params=params)
    assert (tmp_path / "nuclei.csv").read_text() == (tmp_path / "wf.csv").read_text()


def test_a_negative_noise_is_one_line(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "spharm_mech.cli", "synthetic", "-o", tmp_path, "--noise", "-1"],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2 and res.stderr.startswith("spharm-mech: error: point_noise")


def test_an_unknown_params_key_names_the_block(inflated, tmp_path, monkeypatch, capsys):
    ref, deformed = inflated
    with pytest.raises(SystemExit) as exit:
        run_as_rule(
            monkeypatch,
            "predict",
            input={"reference": ref, "deformed": deformed},
            output={"fields": tmp_path / "fields.csv"},
            params={"analysis": {"dt": 5, "levle": 3}, "mirror": None},
        )
    err = capsys.readouterr().err
    assert exit.value.code == 2
    assert "unknown keys ['levle']" in err and "Traceback" not in err
    assert err.startswith("spharm-mech: error: ") and len(err.splitlines()) == 1


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """(activity.shp3 with an activity field, [two step shapes]) written by hand: a sphere
    of radius 10 µm inflated to 11 and 12 µm."""
    tmp = tmp_path_factory.mktemp("run")
    field = np.zeros(25)
    field[coefficient_index(0, 0)], field[coefficient_index(1, 0)] = 0.5, 0.3
    activity = write_shp3(sphere(10.0, 4).with_fields({"activity_vf": field}), tmp / "a.shp3")
    steps = []
    for i, (gamma, radius) in enumerate(((2, 11.0), (20, 12.0))):
        (tmp / f"step{i:02d}_gamma{gamma}").mkdir()
        steps.append(write_shp3(sphere(radius, 4), tmp / f"step{i:02d}_gamma{gamma}" / "s.shp3"))
    return activity, steps


def in_process(monkeypatch, name: str, *args) -> None:
    """Run ``spharm-mech`` (name None) or a workflow script in this process (no re-imports)."""
    import runpy

    from spharm_mech.cli import main

    argv = [str(a) for a in args]
    if name is None:
        assert main(argv) == 0
        return
    monkeypatch.syspath_prepend(str(SCRIPTS))
    monkeypatch.setattr(sys, "argv", [f"{name}.py", *argv])
    with pytest.raises(SystemExit) as exit:  # by hand a script exits as the CLI would
        runpy.run_path(str(SCRIPTS / f"{name}.py"), run_name="__main__")
    assert exit.value.code == 0


def test_scenario_figures_and_viewer_equal_the_workflow_scripts(small_run, tmp_path, monkeypatch):
    activity, steps = small_run
    in_process(
        monkeypatch,
        None,
        "plot-scenario",
        activity,
        steps[-1],
        "-o",
        tmp_path / "cli",
        "--level",
        2,
        "--no-mirror",
    )
    wf = tmp_path / "wf"
    run_as_rule(
        monkeypatch,
        "plot_scenario",
        input={"activity": activity, "final": steps[-1]},
        output={"activity": wf / "activity.png", "displacement": wf / "displacement.png"},
        params={"level": 2, "mirror": False},
    )
    for name in ("activity.png", "displacement.png"):
        assert (tmp_path / "cli" / name).read_bytes() == (wf / name).read_bytes(), name
    in_process(
        monkeypatch,
        None,
        "viewer",
        activity,
        *steps,
        "-o",
        tmp_path / "cli.html",
        "--level",
        2,
        "--title",
        "s / vf",
        "--no-mirror",
    )
    run_as_rule(
        monkeypatch,
        "viewer",
        input={"reference": activity, "steps": steps},
        output={"html": tmp_path / "wf.html"},
        params={"level": 2, "mirror": False},
        wildcards={"sample": "s", "scenario": "vf"},
    )
    page = (tmp_path / "cli.html").read_text()
    assert page == (tmp_path / "wf.html").read_text()
    assert "γ = 2 (step 0)" in page and "γ = 20 (step 1)" in page


def test_analysis_dt_and_the_mechanics_reach_the_symmetry_study(inflated, tmp_path, monkeypatch):
    """The rule passes analysis.dt; the script and stage hand it, and the scenario's
    mechanics (in memory, recorded as simulation.yaml), to the study."""
    import yaml

    from spharm_mech.analysis import symmetry

    rules = (ROOT / "workflow" / "rules" / "analysis.smk").read_text()
    rule = rules.split("rule symmetry_study")[1].split("script:")[0]
    assert (
        'dt=config["analysis"]["dt"]' in rule
        and '"dt": float(s.params.dt)' in (SCRIPTS / "symmetry_study.py").read_text()
    )
    seen = {}

    def fake_study(shape, event, config, replicates, lmax, out_dir, **kwargs):
        seen.update(kwargs, event=event, config=config, replicates=replicates, lmax=lmax)
        return pd.DataFrame(), pd.DataFrame({"outline": ["full"]})

    monkeypatch.setattr(symmetry, "symmetry_study", fake_study)
    ref, _ = inflated
    mechanics = {
        "gamma_steps": [3.0],
        "stiffness_ratio": 7.0,
        "events": [{"name": "m", "kind": "mesoderm", "target_fraction": 0.2}],
    }
    # the workflow's face: the mapping in memory
    from spharm_mech.stages.analysis import run_symmetry_study

    run_symmetry_study(ref, tmp_path / "mem", simulation=mechanics, dt=7.5, replicates=2)
    assert seen["dt"] == 7.5 and seen["replicates"] == 2 and seen["lmax"] == 8
    assert list(seen["config"].gamma_steps) == [3.0] and seen["config"].stiffness_ratio == 7.0
    assert seen["event"].name == "m"
    assert yaml.safe_load((tmp_path / "mem" / "simulation.yaml").read_text()) == mechanics
    # the script as the rule runs it: its symmetry block, dt and the mechanics in memory
    seen.clear()
    run_as_rule(
        monkeypatch,
        "symmetry_study",
        input={"shape": ref},
        output={"summary": tmp_path / "rule" / "summary.csv"},
        params={"symmetry": {"replicates": 1}, "dt": 2.5, "simulation": mechanics},
    )
    assert seen["dt"] == 2.5 and seen["replicates"] == 1 and seen["event"].name == "m"
    assert yaml.safe_load((tmp_path / "rule" / "simulation.yaml").read_text()) == mechanics
    # the script by hand (= spharm-mech symmetry): --dt, --replicates, the mechanics' file
    seen.clear()
    (tmp_path / "sim.yaml").write_text(yaml.safe_dump(mechanics))
    in_process(
        monkeypatch,
        "symmetry_study",
        ref,
        "-o",
        tmp_path / "f",
        "--config",
        tmp_path / "sim.yaml",
        "--dt",
        2.5,
        "--replicates",
        1,
    )
    assert seen["dt"] == 2.5 and seen["replicates"] == 1 and seen["event"].name == "m"


def test_reconstruct_from_a_shape_equals_the_workflow_script(tmp_path, monkeypatch):
    from spharm_mech.io.shp3 import read_shp3

    co = np.zeros((16, 3))  # an ellipsoid with semi-axes 14, 10, 8 µm at L = 3
    co[coefficient_index(1, 1), 0], co[coefficient_index(1, -1), 1] = 14 / 3**0.5, 10 / 3**0.5
    co[coefficient_index(1, 0), 2] = 8 / 3**0.5
    write_shp3(SHShape(co), tmp_path / "in.shp3")
    in_process(
        monkeypatch,
        None,
        "reconstruct",
        "--shape",
        tmp_path / "in.shp3",
        "-o",
        tmp_path / "cli.shp3",
        "--lmax",
        2,
    )
    run_as_rule(
        monkeypatch,
        "reconstruct",
        input={"shape": tmp_path / "in.shp3"},
        output={"shape": tmp_path / "wf.shp3"},
        params={"reconstruct": {"lmax": 2}},
    )
    assert (tmp_path / "cli.shp3").read_bytes() == (tmp_path / "wf.shp3").read_bytes()
    out = read_shp3(tmp_path / "cli.shp3")
    assert out.lmax == 2
    # the canonical pose puts the longest axis along x (a-p); the volume stays 4/3 π abc
    extent = np.ptp(out.triangulate(3).verts, axis=0)
    assert extent[0] == pytest.approx(28, rel=1e-6)
    np.testing.assert_allclose(sorted(extent[1:]), [16, 20], rtol=1e-6)
    assert out.measure()["volume"] == pytest.approx(4 / 3 * np.pi * 14 * 10 * 8, rel=1e-9)
