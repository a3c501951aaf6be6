# Parameter sweeps (config `sweep`, spharm_mech.sweep_config): one job per point and sample,
# each simulating the point and writing one table row per gamma step; a gather rule makes
# results/<sample>/sweep/<name>/table.csv, its figures and its verdicts.
from spharm_mech import sweep_config as swc


def _sweep_base(name, spec):
    scenario = spec.get("scenario") or SCENARIOS[0]
    if scenario not in SCENARIOS:
        _fail(
            f"sweep.{name}.scenario: {scenario!r} is not one of the scenarios {SCENARIOS}"
        )
    return scenario_params(scenario)


def _sweep_samples(name, spec):
    names = spec.get("samples") or list(SAMPLES)
    unknown = [s for s in names if s not in SAMPLES]
    if unknown:
        _fail(
            f"sweep.{name}.samples: {unknown} not in the samples table {list(SAMPLES)}"
        )
    return names


def _check_point(name, point):
    """A point's simulation config must pass the schema like a scenario's."""
    sim = {k: v for k, v in point["simulation"].items() if k != "events"}
    probe = {
        "samples": config["samples"],
        "simulation": sim,
        "scenarios": {"point": {"events": point["simulation"]["events"]}},
    }
    try:
        validate(probe, "../schemas/config.schema.yaml", set_default=False)
    except Exception as exc:
        _fail(f"sweep.{name}: point {point['values']}: {str(exc).splitlines()[0]}")


SWEEPS = {}
if "sweep" in SCENARIOS:
    _fail("scenarios: 'sweep' is reserved for results/<sample>/sweep/")
for _name, _spec in config.get("sweep", {}).items():
    if _spec is None:  # an overlay removes a sweep by setting it to null
        continue
    try:
        _points = swc.sweep_points(_sweep_base(_name, _spec), _spec, _name)
    except swc.SweepConfigError as _exc:
        _fail(str(_exc))
    for _point in _points:
        _check_point(_name, _point)
    try:
        wc.check_scenarios(
            {
                "scenarios": {
                    f"sweep.{_name}": {"events": p["simulation"]["events"]}
                    for p in _points
                }
            },
            list(SAMPLES.values()),
        )
    except wc.WorkflowConfigError as _exc:
        _fail(str(_exc))
    SWEEPS[_name] = {
        "spec": _spec,
        "samples": _sweep_samples(_name, _spec),
        "points": {p["id"]: p for p in _points},
        "axes": list(dict.fromkeys(k for p in _points for k in p["values"])),
    }


def sweep_point(wildcards):
    try:
        return SWEEPS[wildcards.sweep]["points"][wildcards.point]
    except KeyError:
        raise WorkflowError(f"sweep {wildcards.sweep}: no point {wildcards.point}")


def sweep_labels(wildcards):
    """Leading table columns of a point: sample, sweep, point, one per axis key."""
    point = sweep_point(wildcards)
    labels = {
        "sample": wildcards.sample,
        "sweep": wildcards.sweep,
        "point": point["id"],
    }
    for key in SWEEPS[wildcards.sweep]["axes"]:
        labels[key] = swc.value_label(key, point["values"].get(key, ""))
    return labels


def sweep_tables(wildcards):
    return [
        f"results/{wildcards.sample}/sweep/{wildcards.sweep}/points/{pid}/table.csv"
        for pid in SWEEPS[wildcards.sweep]["points"]
    ]


def sweep_outputs():
    return [
        f"results/{sample}/sweep/{name}/{leaf}"
        for name, sweep in SWEEPS.items()
        for sample in sweep["samples"]
        for leaf in ("table.csv", "heatmap.png", "depth_vs_width.png", "verdict.txt")
    ]


wildcard_constraints:
    sweep=r"[A-Za-z0-9_\-]+",
    point=r"p[0-9a-f]{10}",


rule sweep_point:
    input:
        shape="results/{sample}/shape.shp3",
    output:
        table="results/{sample}/sweep/{sweep}/points/{point}/table.csv",
        run=directory("results/{sample}/sweep/{sweep}/points/{point}/run"),
    log:
        "results/logs/{sample}/sweep_{sweep}_{point}.log",
    benchmark:
        "results/benchmarks/{sample}/sweep_{sweep}_{point}.tsv"
    conda:
        "../envs/spharm-mech.yaml"
    threads: config["threads"]["simulate"]
    resources:
        mem_mb=4000,
        runtime=240,
    params:
        simulation=lambda wildcards: sweep_point(wildcards)["simulation"],
        labels=sweep_labels,
        dt=config["analysis"]["dt"],
        version=PACKAGE_VERSION,
    script:
        "../scripts/sweep_point.py"


rule sweep_gather:
    input:
        tables=sweep_tables,
    output:
        table=report(
            "results/{sample}/sweep/{sweep}/table.csv",
            caption="../report/sweep_table.rst",
            category="Sweeps",
            subcategory="{sweep}",
            labels={"sample": "{sample}", "sweep": "{sweep}", "table": "points"},
        ),
        heatmap=report(
            "results/{sample}/sweep/{sweep}/heatmap.png",
            caption="../report/sweep_heatmap.rst",
            category="Sweeps",
            subcategory="{sweep}",
            labels={
                "sample": "{sample}",
                "sweep": "{sweep}",
                "figure": "furrow depth map",
            },
        ),
        depth=report(
            "results/{sample}/sweep/{sweep}/depth_vs_width.png",
            caption="../report/sweep_depth.rst",
            category="Sweeps",
            subcategory="{sweep}",
            labels={
                "sample": "{sample}",
                "sweep": "{sweep}",
                "figure": "furrow depth vs active area",
            },
        ),
        verdict=report(
            "results/{sample}/sweep/{sweep}/verdict.txt",
            caption="../report/sweep_verdict.rst",
            category="Sweeps",
            subcategory="{sweep}",
            labels={"sample": "{sample}", "sweep": "{sweep}", "table": "verdicts"},
        ),
    log:
        "results/logs/{sample}/sweep_gather_{sweep}.log",
    benchmark:
        "results/benchmarks/{sample}/sweep_gather_{sweep}.tsv"
    conda:
        "../envs/spharm-mech.yaml"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=10,
    params:
        axes=lambda wildcards: SWEEPS[wildcards.sweep]["axes"],
        plot=lambda wildcards: SWEEPS[wildcards.sweep]["spec"].get("plot") or {},
        version=PACKAGE_VERSION,
    script:
        "../scripts/sweep_gather.py"
