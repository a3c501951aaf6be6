# Parameter sweeps, parse time (config `sweep`, spharm_mech.sweep_config): the points of
# every sweep, checked like scenarios, and the helpers of workflow/rules/sweep.smk.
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
