"""Each default is stated once: the stage dataclasses, checked against the hand-written
schema, config files and config/README.md, the command line's options, and the source.

Adding an analysis option means editing its dataclass (spharm_mech/analysis/config.py,
spharm_mech/stages/config.py), workflow/schemas/config.schema.yaml and config/README.md;
every test here fails if one of the three is missed.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest
import yaml

from spharm_mech.analysis.config import SYMMETRY_WORKFLOW_KEYS
from spharm_mech.stages.config import CONFIG_BLOCKS

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
BLOCKS = SCHEMA["properties"]

#: Fields of a dataclass that the workflow does not configure (a face's own option).
FACE_ONLY = {"synthetic": {"point_noise"}}  # spharm-mech synthetic --noise
#: Keys of a block that choose whether / how the workflow runs a stage, not its parameters.
WORKFLOW_ONLY = {"symmetry": SYMMETRY_WORKFLOW_KEYS}
#: Blocks holding no stage parameters: job resources, inputs, the scenario and sweep tables,
#: and the mechanics (checked by test_simulation_* below and tests/test_workflow_config.py).
NOT_STAGE_BLOCKS = {"samples", "data_dir", "threads", "simulation", "scenarios", "sweep"}
#: Values config/config.yaml sets on purpose to something else than the default.
CONFIG_YAML_OVERRIDES = {("symmetry", "replicates"): 3}  # the demo: 3 replicates (paper 6)


def _schema_defaults(block: dict) -> dict:
    return {k: v["default"] for k, v in block["properties"].items() if "default" in v}


def _field_defaults(cls) -> dict:
    return {f.name: f.default for f in dataclasses.fields(cls)}


def _same(a, b) -> bool:
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return list(a) == list(b)
    # 10 and 10.0 are the same default; True and 1 are not
    return type(a) is type(b) and a == b or (
        isinstance(a, int | float)
        and isinstance(b, int | float)
        and not isinstance(a, bool)
        and not isinstance(b, bool)
        and float(a) == float(b)
    )


def test_every_block_of_the_schema_has_its_dataclass():
    blocks = {k for k, v in BLOCKS.items() if v.get("type") == "object" and "properties" in v}
    assert blocks - NOT_STAGE_BLOCKS == set(CONFIG_BLOCKS)


@pytest.mark.parametrize("block", sorted(CONFIG_BLOCKS))
def test_schema_defaults_equal_the_dataclass(block):
    schema = _schema_defaults(BLOCKS[block])
    # every key of the block states its default (the workflow fills it in at parse time)
    assert set(schema) == set(BLOCKS[block]["properties"]), block
    code = _field_defaults(CONFIG_BLOCKS[block])
    face_only = FACE_ONLY.get(block, set())
    workflow_only = WORKFLOW_ONLY.get(block, {})
    assert set(schema) == (set(code) - face_only) | set(workflow_only), block
    for key, value in code.items():
        if key not in face_only:
            assert _same(schema[key], value), f"{block}.{key}: {schema[key]!r} vs {value!r}"
    for key, value in workflow_only.items():
        assert _same(schema[key], value), f"{block}.{key}"


@pytest.mark.parametrize("block", sorted(CONFIG_BLOCKS))
def test_config_yaml_states_the_defaults(block):
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    code = {**_field_defaults(CONFIG_BLOCKS[block]), **WORKFLOW_ONLY.get(block, {})}
    for key, value in config[block].items():
        expected = CONFIG_YAML_OVERRIDES.get((block, key), code[key])
        assert _same(value, expected), f"config.yaml {block}.{key}: {value!r} vs {expected!r}"


def _readme_defaults() -> dict[str, str]:
    """``key -> default column`` of config/README.md's table (`` `block.key` | default | ...``)."""
    rows = {}
    for line in (ROOT / "config" / "README.md").read_text().splitlines():
        m = re.match(r"\| `([a-z_.0-9]+)` \| ([^|]*) \|", line)
        if m:
            rows[m.group(1)] = m.group(2).strip()
    return rows


def _parse_readme(text: str):
    text = text.split(" (")[0].strip("`")  # "6 (config.yaml: 3)" -> 6
    try:
        return int(text) if text.isdigit() else float(text)  # YAML reads 1e-8 as a string
    except ValueError:
        return yaml.safe_load(text)


@pytest.mark.parametrize("block", sorted(CONFIG_BLOCKS))
def test_config_readme_documents_each_default(block):
    rows = _readme_defaults()
    code = {**_field_defaults(CONFIG_BLOCKS[block]), **WORKFLOW_ONLY.get(block, {})}
    for key, value in code.items():
        if key in FACE_ONLY.get(block, set()):
            continue
        name = f"{block}.{key}"
        assert name in rows, f"config/README.md does not document {name}"
        assert _same(_parse_readme(rows[name]), value), f"{name}: README {rows[name]!r}"


def test_the_readme_parser_reads_what_the_table_writes():
    assert _parse_readme("6 (config.yaml: 3)") == 6
    assert _parse_readme("`null`") is None and _parse_readme("`true`") is True
    assert _parse_readme("`[mean_curvature, sna]`") == ["mean_curvature", "sna"]
    assert _parse_readme("1e-8") == 1e-8 and _parse_readme("auto") == "auto"


# -- the mechanics: config/simulation.yaml and config.yaml's simulation block ------------
def _simulation_defaults():
    from spharm_mech.mechanics.config import simulation_from_dict

    return simulation_from_dict({})


def test_config_simulation_yaml_is_the_default_simulation():
    """config/simulation.yaml spells out SimulationConfig's defaults and the default event."""
    from spharm_mech.mechanics.config import load_simulation_config

    config, events = load_simulation_config(ROOT / "config" / "simulation.yaml")
    default, default_events = _simulation_defaults()
    assert config == default
    assert events == default_events


def test_config_simulation_yaml_keys_state_the_schema_defaults():
    data = yaml.safe_load((ROOT / "config" / "simulation.yaml").read_text())
    block = BLOCKS["simulation"]
    schema = _schema_defaults(block)
    for key, value in data.items():
        if key == "events":
            continue
        if isinstance(value, dict):
            sub = _schema_defaults(block["properties"][key])
            for k, v in value.items():
                assert _same(v, sub[k]), f"simulation.yaml {key}.{k}"
        else:
            assert _same(value, schema[key]), f"simulation.yaml {key}"


def test_config_yaml_simulation_block_is_the_default_simulation():
    from spharm_mech.mechanics.config import simulation_from_dict

    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    ours, _ = simulation_from_dict(config["simulation"])
    assert ours == _simulation_defaults()[0]


# -- the command line takes its options' defaults from the same dataclasses --------------
CLI_DEFAULTS = [
    # (sub-command, option dest, block, key)
    ("synthetic", "lmax", "synthetic", "lmax"),
    ("synthetic", "n_nuclei", "synthetic", "n_nuclei"),
    ("synthetic", "seed", "synthetic", "seed"),
    ("synthetic", "gene_noise", "synthetic", "noise"),
    ("synthetic", "noise", "synthetic", "point_noise"),
    ("export", "level", "export", "level"),
    ("plot", "level", "plot", "level"),
    ("plot-scenario", "level", "plot", "level"),
    ("viewer", "level", "plot", "level"),
    ("from-points", "lmax", "reconstruct", "lmax"),
    ("from-points", "smoothing", "reconstruct", "smoothing"),
    ("from-mesh", "max_hole_edges", "reconstruct", "max_hole_edges"),
    ("predict", "dt", "analysis", "dt"),
    ("predict", "level", "analysis", "level"),
    ("compare-tracks", "dt_sim", "analysis", "dt"),
    ("compare-tracks", "max_distance", "compare", "max_distance"),
    ("compare-tracks", "n_boot", "compare", "n_boot"),
    ("compare-tracks", "seed", "compare", "seed"),
    ("compare-tracks", "minutes_per_unit", "compare", "minutes_per_unit"),
    ("compare-cells", "max_distance", "compare", "max_distance"),
    ("compare-cells", "n_boot", "compare", "n_boot"),
    ("synthetic-observations", "n_tracks", "observations", "n_tracks"),
    ("synthetic-observations", "n_cells", "observations", "n_cells"),
    ("synthetic-observations", "noise", "observations", "noise"),
    ("synthetic-observations", "cell_noise", "observations", "cell_noise"),
    ("symmetry", "replicates", "symmetry", "replicates"),
    ("symmetry", "lmax", "symmetry", "lmax"),
    ("symmetry", "perturbation", "symmetry", "perturbation"),
    ("symmetry", "seed", "symmetry", "seed"),
    ("symmetry", "dt", "analysis", "dt"),
]


def _subparser(command: str):
    import argparse

    from spharm_mech.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[command]


@pytest.mark.parametrize(("command", "dest", "block", "key"), CLI_DEFAULTS)
def test_cli_option_defaults_are_the_schema_defaults(command, dest, block, key):
    """Against the hand-written schema (or, for a face-only field, the dataclass)."""
    action = next(a for a in _subparser(command)._actions if a.dest == dest)
    if key in FACE_ONLY.get(block, set()):
        expected = _field_defaults(CONFIG_BLOCKS[block])[key]
    else:
        expected = _schema_defaults(BLOCKS[block])[key]
    assert _same(action.default, expected), f"{command} --{dest}: {action.default!r}"


def test_symmetry_cli_symmetrises_the_activity_by_default():
    action = next(a for a in _subparser("symmetry")._actions if a.dest == "asymmetric_activity")
    assert action.default is (not _schema_defaults(BLOCKS["symmetry"])["symmetric_activity"])


# -- the source: each literal once ------------------------------------------------------
LITERALS = {
    # the brief's grep (dt.*10.0, n_boot = 200), as assignments, keywords, dict and
    # params.get defaults and command-line option defaults, in any case
    "dt = 10.0": re.compile(
        r"(?i)dt[\w-]*[\"']?\s*(:[^=\n]*)?[=,]\s*10(\.0)?\b|--dt[\w-]*\".*default=10(\.0)?\b"
    ),
    "n_boot = 200": re.compile(
        r"(?i)n_boot[\"']?\s*(:[^=\n]*)?[=,]\s*200\b|--n-boot\".*default=200\b"
    ),
}


#: Copies left in files outside this change (issue 12): none (the sweep point's script
#: takes its ``dt`` default from PredictConfig).
NOT_YET: set[str] = set()


@pytest.mark.parametrize("name", sorted(LITERALS))
def test_each_default_is_written_once_in_the_code(name):
    pattern = LITERALS[name]
    hits = []
    for folder in ("spharm_mech", "workflow"):
        paths = [*(ROOT / folder).rglob("*.py"), *(ROOT / folder).rglob("*.smk")]
        for path in sorted(paths):
            for number, line in enumerate(path.read_text().splitlines(), 1):
                if pattern.search(line):
                    hits.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    stated = [h for h in hits if h.startswith("spharm_mech/analysis/config.py:")]
    left = [h for h in hits if h.split(":")[0] in NOT_YET]
    assert len(stated) == 1 and hits == stated + left, hits


def test_the_literal_patterns_find_what_they_look_for():
    dt, n_boot = LITERALS["dt = 10.0"], LITERALS["n_boot = 200"]
    for line in (
        "    dt: float = 10.0,",
        'dt=float(params.get("dt", 10.0))',
        'p.add_argument("--dt-sim", type=float, default=10.0, help="minutes")',
        "DEFAULT_DT = 10.0",
    ):
        assert dt.search(line), line
    for line in ("    dt: float = DEFAULT_DT,", "vmax = max(np.nanmax(x.astype(dtype=float)), 9)"):
        assert not dt.search(line), line
    assert n_boot.search("    n_boot: int = 200,") and n_boot.search("DEFAULT_N_BOOT = 200")
    assert n_boot.search('p.add_argument("--n-boot", type=int, default=200)')
    assert not n_boot.search("    n_boot: int = DEFAULT_N_BOOT,")


# -- lower layers take their keyword defaults from the dataclass, not a copy -------------
def test_lower_layer_defaults_are_the_dataclasses():
    """synthetic_embryo's keyword defaults are SyntheticConfig's fields themselves (the
    dataclass lives in the synthetic package, below the stages)."""
    import inspect

    from spharm_mech.stages.config import SyntheticConfig
    from spharm_mech.synthetic.embryo import synthetic_embryo

    # (observations.DEFAULT_MAX_DISTANCE is CompareConfig.max_distance itself now)
    signature = inspect.signature(synthetic_embryo).parameters
    source = inspect.getsource(synthetic_embryo)
    for key, value in _field_defaults(SyntheticConfig).items():
        if key not in FACE_ONLY["synthetic"]:
            assert signature[key].default == value, key
            assert f"{key}: {type(value).__name__} = SyntheticConfig.{key}," in source, key
