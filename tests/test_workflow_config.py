"""The workflow's config helpers and schema: defaults agree with the package's dataclasses."""

from __future__ import annotations

import dataclasses
import inspect
from pathlib import Path

import pytest
import yaml

from spharm_mech import workflow_config as wc

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())


def _defaults(block: dict) -> dict:
    return {k: v["default"] for k, v in block["properties"].items() if "default" in v}


def _dataclass_defaults(cls) -> dict:
    out = {}
    for f in dataclasses.fields(cls):
        if f.name.startswith("_"):
            continue
        if f.default is not dataclasses.MISSING:
            out[f.name] = f.default
    return out


def _same(a, b) -> bool:
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return list(a) == list(b)
    return a == b


def test_reconstruct_defaults_match_the_dataclass():
    from spharm_mech.fit.config import ReconstructConfig

    schema = _defaults(SCHEMA["properties"]["reconstruct"])
    code = _dataclass_defaults(ReconstructConfig)
    assert set(schema) == set(code)
    for key in code:
        assert _same(schema[key], code[key]), key


def test_simulation_defaults_match_the_dataclasses():
    from spharm_mech.mechanics.material import Material
    from spharm_mech.mechanics.simulate import SimulationConfig
    from spharm_mech.mechanics.solve import SolverSettings

    block = SCHEMA["properties"]["simulation"]
    schema = _defaults(block)
    code = {k: v for k, v in _dataclass_defaults(SimulationConfig).items()}
    code["gamma_steps"] = SimulationConfig().gamma_steps
    for key, value in code.items():
        assert key in schema, key
        assert _same(schema[key], value), key
    for name, cls in (("material", Material), ("solver", SolverSettings)):
        sub = _defaults(block["properties"][name])
        assert sub == _dataclass_defaults(cls), name
    # every SimulationConfig field is configurable (and nothing else)
    fields = {f.name for f in dataclasses.fields(SimulationConfig) if not f.name.startswith("_")}
    assert set(block["properties"]) == fields


def test_synthetic_defaults_match_the_generator():
    from spharm_mech.synthetic.embryo import synthetic_embryo

    sig = inspect.signature(synthetic_embryo).parameters
    for key, value in _defaults(SCHEMA["properties"]["synthetic"]).items():
        assert sig[key].default == value, key


def test_event_schema_covers_activity_event():
    from spharm_mech.activity import ActivityEvent

    props = set(SCHEMA["$defs"]["event"]["properties"])
    assert props == {f.name for f in dataclasses.fields(ActivityEvent)}


def test_copied_constants_match_the_package():
    from spharm_mech.activity.events import DEFAULT_GENES
    from spharm_mech.synthetic.embryo import GENES

    assert tuple(GENES) == wc.SYNTHETIC_GENES
    assert {k: tuple(v) for k, v in DEFAULT_GENES.items()} == wc.DEFAULT_EVENT_GENES


def test_default_config_is_valid_and_every_key_documented():
    import jsonschema

    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    jsonschema.Draft202012Validator(SCHEMA).validate(config)
    readme = (ROOT / "config" / "README.md").read_text()

    def keys(d, prefix=""):
        for k, v in d.items():
            yield prefix + k
            if isinstance(v, dict) and k != "scenarios":
                yield from keys(v, prefix + k + ".")

    missing = [k for k in keys(config) if f"`{k}`" not in readme]
    assert not missing, f"config/README.md does not document {missing}"


def test_gene_matching_follows_the_activity_stage():
    assert wc.gene_available("dl", ["x", "dorsal", "sna__6"])
    assert wc.gene_available("sna", ["sna__6", "twi__6"])
    assert not wc.gene_available("dl", ["sna", "twi"])
    assert not wc.gene_available("sna", ["sna__5", "sna__6"])  # ambiguous
    assert wc.event_genes({"name": "a", "kind": "mesoderm"}) == ["sna", "twi", "hkb"]
    assert wc.event_genes({"name": "a", "kind": "dorsal_band", "hkb_decay": 0}) == ["dl"]
    assert wc.event_genes({"name": "a", "genes": {"Dfd": 1}, "repressor": None}) == ["Dfd"]


def test_scenario_config_overlays_the_shared_block():
    config = {
        "simulation": {"gamma_steps": [2, 20], "material": {"thickness": 0.5}, "mirror": True},
        "scenarios": {"a": {"description": "doc", "events": [{"name": "a"}], "gamma_steps": [3]}},
    }
    out = wc.scenario_config(config, "a")
    assert out == {
        "gamma_steps": [3],
        "material": {"thickness": 0.5},
        "mirror": True,
        "events": [{"name": "a"}],
    }
    assert config["simulation"]["gamma_steps"] == [2, 20]  # not mutated


def test_step_folders_match_the_simulate_stage(tmp_path):
    import numpy as np

    from spharm_mech.mechanics.simulate import StepReport, write_step
    from spharm_mech.surface.shape import SHShape

    shape = SHShape(np.zeros((4, 3)))
    shape.coeffs[3, 0] = 1.0
    shape.coeffs[1, 1] = 1.0
    shape.coeffs[2, 2] = 1.0
    for i, g in enumerate([2.0, 20.0, 0.5]):
        report = StepReport(g, {"total": 0.0}, 0.0, 0.0, False, 1, "x", True, 0.0, shape.coeffs)
        assert write_step(report, shape, tmp_path, i).name == wc.step_folders([2, 20, 0.5])[i]


def test_check_samples_names_the_missing_file(tmp_path):
    rows = [{"sample": "a", "points": "{data_dir}/nope.csv"}]
    with pytest.raises(wc.WorkflowConfigError, match=r"points file .*nope.csv not found"):
        wc.check_samples(rows, tmp_path)
    (tmp_path / "p.csv").write_text("x,y,z,sna\n")
    rows = [{"sample": "a", "points": "{data_dir}/p.csv", "genes": ""}]
    assert wc.check_samples(rows, tmp_path)[0]["points"] == str(tmp_path / "p.csv")
    assert wc.sample_genes(wc.check_samples(rows, tmp_path)[0]) == ["sna"]
    with pytest.raises(wc.WorkflowConfigError, match="exactly one of"):
        wc.check_samples([{"sample": "a"}], tmp_path)
