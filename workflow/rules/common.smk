# Shared helpers for the rules: config and samples validation, paths, parameters.
# No heavy imports here: every cluster job re-parses the Snakefile.
import csv
import os
from importlib.metadata import version as _pkg_version

from snakemake.utils import validate

from spharm_mech import workflow_config as wc

PACKAGE_VERSION = _pkg_version("spharm-mech")


wildcard_constraints:
    sample=r"[A-Za-z0-9_\-]+",
    scenario=r"[A-Za-z0-9_\-]+",
    step=r"step\d\d_gamma[0-9.e+\-]+",
    field=r"[A-Za-z0-9_]+",


def _fail(message):
    raise WorkflowError(f"config: {message}")


def _find(path):
    """A config path: relative to the working directory, else to the workflow's folder."""
    if os.path.isabs(path) or os.path.exists(path):
        return path
    alt = os.path.join(workflow.basedir, path)
    return alt if os.path.exists(alt) else path


# an overlay (--configfile) removes a scenario of config/config.yaml by setting it to null
if isinstance(config.get("scenarios"), dict):
    config["scenarios"] = {
        k: v for k, v in config["scenarios"].items() if v is not None
    }
validate(config, "../schemas/config.schema.yaml")
try:  # the schema's number bounds let NaN through (every comparison with NaN is false)
    wc.check_finite(config, "")
except wc.WorkflowConfigError as _exc:
    _fail(str(_exc))

SAMPLES_FILE = _find(config["samples"])
if not os.path.isfile(SAMPLES_FILE):
    _fail(f"samples: file {config['samples']} not found")
with open(SAMPLES_FILE, newline="") as _fh:
    _rows = list(csv.DictReader(_fh, delimiter="\t"))
_unknown = set(_rows[0] if _rows else []) - set(wc.SAMPLE_COLUMNS)
if _unknown:
    _fail(f"samples: {SAMPLES_FILE}: unknown columns {sorted(_unknown)}")
for _row in _rows:
    validate({k: v for k, v in _row.items() if v}, "../schemas/samples.schema.yaml")
try:
    SAMPLES = {
        r["sample"]: r for r in wc.check_samples(_rows, _find(config["data_dir"]))
    }
    wc.check_scenarios(config, list(SAMPLES.values()))
except wc.WorkflowConfigError as _exc:
    _fail(f"{SAMPLES_FILE}: {_exc}" if "samples table" in str(_exc) else str(_exc))

SCENARIOS = list(config["scenarios"])


def sample_row(wildcards):
    return SAMPLES[wildcards.sample]


def is_synthetic(sample):
    return SAMPLES[sample]["points"] == wc.SYNTHETIC


def scenario_params(scenario):
    """The scenario's full simulation config (a plain dict: a change reruns simulate)."""
    return wc.scenario_config(config, scenario)


def step_names(scenario):
    return wc.step_folders(scenario_params(scenario)["gamma_steps"])


def plot_fields(sample):
    """Fields of config plot.fields that this sample has, gene aliases allowed (sna for
    sna__6, as plot_shape reads them); derived quantities always."""
    genes = wc.sample_genes(SAMPLES[sample]) or []
    derived = ("mean_curvature", "gaussian_curvature", "x", "y", "z")
    return [
        f
        for f in config["plot"]["fields"]
        if f in derived or wc.gene_available(f, genes)
    ]


def reconstruct_input(wildcards):
    row = SAMPLES[wildcards.sample]
    if row["points"] == wc.SYNTHETIC:
        return {"points": f"results/{wildcards.sample}/input/nuclei.csv"}
    if row["mesh"]:
        return {"mesh": row["mesh"]}
    # an SH shape enters at the canonical pose; its sidecar too if it has one
    if row["shape"]:
        sidecar = row["shape"] + ".json"
        extra = {"sidecar": sidecar} if os.path.isfile(sidecar) else {}
        return {"shape": row["shape"], **extra}
    return {
        "points": row["points"],
        **({"genes": row["genes"]} if row["genes"] else {}),
    }


def sample_outputs(sample):
    out = [
        f"results/{sample}/shape.shp3",
        f"results/{sample}/measurements.csv",
        f"results/{sample}/mesh/shape.vtk",
    ]
    out += expand(
        "results/{sample}/figures/{kind}_{field}.png",
        sample=sample,
        kind=["map", "view3d"],
        field=plot_fields(sample),
    )
    if is_synthetic(sample):
        out.append(f"results/{sample}/input/truth_measurements.csv")
    for scenario in SCENARIOS:
        out += scenario_outputs(sample, scenario)
        out += analysis_outputs(sample, scenario)
    if config["symmetry"]["enabled"]:
        out += [f"results/{sample}/symmetry/summary.csv"]
    return out


def scenario_outputs(sample, scenario):
    base = f"results/{sample}/{scenario}"
    out = [
        f"{base}/summary.json",
        f"{base}/steps.csv",
        f"{base}/mesh/undeformed.vtk",
        f"{base}/figures/activity.png",
        f"{base}/figures/displacement.png",
    ]
    out += expand(f"{base}/mesh/{{step}}.vtk", step=step_names(scenario))
    return out


def final_outputs():
    return [path for sample in SAMPLES for path in sample_outputs(sample)]


# ------------------------------------------------------------------------- analysis
wildcard_constraints:
    source=r"synthetic|observed",


def final_step_shape(sample, scenario):
    return f"results/{sample}/{scenario}/{step_names(scenario)[-1]}/shape.shp3"


def synthetic_truth(sample, scenario):
    """The run the synthetic observations of ``scenario`` are generated from.

    Never the run they are compared with (its last gamma step): the first gamma step
    of the same scenario when it has several, else the last step of another scenario.
    """
    steps = step_names(scenario)
    if len(steps) > 1:
        return f"results/{sample}/{scenario}/{steps[0]}/shape.shp3"
    others = [s for s in SCENARIOS if s != scenario]
    if not others:
        _fail(
            f"scenarios: {scenario}: synthetic observations need a different truth run: "
            "give it two or more gamma_steps, or add another scenario"
        )
    return final_step_shape(sample, others[0])


def observation_file(wildcards, kind):
    """Tracks/cells compared with: the synthetic ones, or the samples-table file."""
    if wildcards.source == "synthetic":
        name = "tracks_trackmate.csv" if kind == "tracks" else "cells.csv"
        return f"results/{wildcards.sample}/{wildcards.scenario}/observations/synthetic/{name}"
    return SAMPLES[wildcards.sample][kind]


def observation_inputs(wildcards, kind):
    """The observations file; user files also the shape's sidecar (its alignment)."""
    out = {kind: observation_file(wildcards, kind)}
    if wildcards.source == "observed":
        out["sidecar"] = f"results/{wildcards.sample}/shape.shp3.json"
    return out


def track_figure(name):
    return report(
        f"results/{{sample}}/{{scenario}}/compare/{{source}}/tracks/{name}.png",
        caption=f"../report/compare_tracks_{name}.rst",
        category="Comparison",
        subcategory="{scenario}",
        labels={
            "sample": "{sample}",
            "scenario": "{scenario}",
            "source": "{source}",
            "figure": name.replace("_", " "),
        },
    )


def symmetry_scenario():
    return config["symmetry"]["scenario"] or SCENARIOS[0]


def observation_sources(sample):
    row = SAMPLES[sample]
    return {
        "tracks": (["synthetic"] if is_synthetic(sample) else [])
        + (["observed"] if row["tracks"] else []),
        "cells": (["synthetic"] if is_synthetic(sample) else [])
        + (["observed"] if row["cells"] else []),
    }


def analysis_outputs(sample, scenario):
    base = f"results/{sample}/{scenario}"
    out = [
        f"{base}/predict/fields.csv",
        f"{base}/predict/flow.png",
        f"{base}/predict/anisotropy.png",
    ]
    sources = observation_sources(sample)
    out += [f"{base}/compare/{src}/tracks/metrics.csv" for src in sources["tracks"]]
    out += [f"{base}/compare/{src}/cells/metrics.csv" for src in sources["cells"]]
    return out


if config["symmetry"]["scenario"] not in (None, *SCENARIOS):
    _fail(
        f"symmetry.scenario: {config['symmetry']['scenario']!r} is not one of the "
        f"scenarios {SCENARIOS}"
    )


def viewer_outputs():
    return expand(
        "results/{sample}/{scenario}/viewer.html", sample=SAMPLES, scenario=SCENARIOS
    )
